"""One-picture preview of a sequence at one radar scan: radar, its ground truth, LiDAR BEV, map.

All bird's-eye panels are drawn in the LiDAR frame at the scan time (x forward up the page, y left),
so radar and LiDAR are compared through ``T_radar_lidar`` exactly as the conventions define the
radar bin positions; the map panel is in UTM (easting, northing).
"""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np

from pipeline.io.radar_png import RadarScan

CLASS_COLOURS = {1: (1.0, 0.25, 0.2), 2: (0.2, 0.9, 0.3), 4: (0.3, 0.55, 1.0)}  # vehicle, vegetation, building


@dataclass
class BevGrid:
    """A square bird's-eye grid in the LiDAR frame: ``half_m`` either side, ``pixel_m`` per pixel."""

    half_m: float
    pixel_m: float

    @property
    def size(self) -> int:
        return int(round(2 * self.half_m / self.pixel_m))

    def lidar_xy(self) -> tuple[np.ndarray, np.ndarray]:
        """Pixel centres (x forward, y left) with row 0 at the top (+x) and column 0 at the left (+y)."""
        c = (np.arange(self.size) + 0.5) * self.pixel_m - self.half_m
        return np.meshgrid(-c, -c, indexing="ij")  # x down the rows decreasing, y across decreasing


def _pool_bins(a: np.ndarray, k: int, op) -> np.ndarray:
    """Reduce groups of ``k`` range bins with ``op`` (np.maximum or np.bitwise_or)."""
    if k <= 1:
        return a
    n = a.shape[1] // k * k
    return op.reduce(a[:, :n].reshape(a.shape[0], -1, k), axis=2)


def polar_to_bev(scan: RadarScan, values: np.ndarray, T_radar_lidar: np.ndarray, grid: BevGrid,
                 op=np.maximum) -> np.ndarray:
    """Sample a polar [A, R] image onto ``grid``; bin (a, b) sits at x = r cos az, y = r sin az in the radar frame.

    Range bins are first pooled with ``op`` to about the pixel size so thin returns stay visible.
    """
    k = max(1, int(grid.pixel_m / scan.resolution_m))
    pooled = _pool_bins(values, k, op)
    X, Y = grid.lidar_xy()
    o = np.linalg.inv(T_radar_lidar)[:3, 3]  # radar origin in the lidar frame
    p = np.stack([X, Y, np.full_like(X, o[2])], -1) @ T_radar_lidar[:3, :3].T + T_radar_lidar[:3, 3]
    r = np.hypot(p[..., 0], p[..., 1])
    az = np.mod(np.arctan2(p[..., 1], p[..., 0]), 2 * np.pi)
    order = np.argsort(scan.azimuth_rad)
    a_sorted = scan.azimuth_rad[order]
    j = np.searchsorted(a_sorted, az)
    lo, hi = np.mod(j - 1, len(order)), np.mod(j, len(order))
    d_lo = np.abs(np.angle(np.exp(1j * (az - a_sorted[lo]))))
    d_hi = np.abs(np.angle(np.exp(1j * (az - a_sorted[hi]))))
    row = order[np.where(d_lo < d_hi, lo, hi)]
    col = (r / (scan.resolution_m * k)).astype(np.int64)
    ok = col < pooled.shape[1]
    out = np.zeros(X.shape, dtype=values.dtype)
    out[ok] = pooled[row[ok], col[ok]]
    return out


def mask_rgb(mask: np.ndarray, background: np.ndarray | None = None) -> np.ndarray:
    """Bitmask [H, W] (1 vehicle, 2 vegetation, 4 building) as RGB, over a dimmed grey background."""
    rgb = np.zeros(mask.shape + (3,))
    if background is not None:
        rgb[:] = (0.35 * background / 255.0)[..., None]
    for bit in (4, 2, 1):  # vehicles drawn last (on top)
        rgb[(mask & bit) > 0] = CLASS_COLOURS[bit]
    return rgb


def render_preview(scan: RadarScan, T_radar_lidar: np.ndarray, lidar_pts: np.ndarray | None,
                   radar_gt: np.ndarray | None, traj_enu: np.ndarray | None, pose_index: int,
                   T_enu_lidar: np.ndarray | None, osm_rings: list[np.ndarray], title: str,
                   half_m: float = 80.0, pixel_m: float = 0.2, dpi: int = 72) -> bytes:
    """The 2 x 2 preview as PNG bytes (palette PNG, small)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    grid = BevGrid(half_m, pixel_m)
    ext = (half_m, -half_m, -half_m, half_m)  # imshow extent: left=+y ... shown with y to the left
    fig, axes = plt.subplots(2, 2, figsize=(13, 13), dpi=dpi, facecolor="white")
    radar = polar_to_bev(scan, scan.power, T_radar_lidar, grid)
    ax = axes[0, 0]
    ax.imshow(radar, cmap="gray", vmin=0, vmax=255, extent=ext, interpolation="nearest")
    ax.set_title(f"radar (Cartesian, {scan.num_azimuths} az x {scan.num_bins} bins of {scan.resolution_m:.4f} m)")
    ax = axes[0, 1]
    if radar_gt is not None:
        gt = polar_to_bev(scan, radar_gt, T_radar_lidar, grid, op=np.bitwise_or)
        ax.imshow(mask_rgb(gt, radar), extent=ext, interpolation="nearest")
        ax.set_title("radar ground truth: vehicle red, vegetation green, building blue")
    else:
        ax.set_title("radar ground truth: none (real data)")
    ax = axes[1, 0]
    ax.set_facecolor("black")
    if lidar_pts is not None and len(lidar_pts):
        p = lidar_pts
        inside = (np.abs(p[:, 0]) < half_m) & (np.abs(p[:, 1]) < half_m)
        p = p[inside]
        ax.scatter(p[:, 1], p[:, 0], c=np.clip(p[:, 2], -2.5, 6.0), s=0.4, cmap="turbo", vmin=-2.5, vmax=6.0,
                   linewidths=0, rasterized=True)
        ax.set_title(f"LiDAR bird's-eye view ({len(lidar_pts)} points, colour = height)")
    ax.set_xlim(half_m, -half_m)
    ax.set_ylim(-half_m, half_m)
    for a in (axes[0, 0], axes[0, 1], axes[1, 0]):
        a.set_xlabel("y left (m)")
        a.set_ylabel("x forward (m)")
        a.set_aspect("equal")
    ax = axes[1, 1]
    for ring in osm_rings:
        ax.plot(ring[:, 0], ring[:, 1], color="0.35", lw=0.7)
    if T_enu_lidar is not None and lidar_pts is not None and len(lidar_pts):
        q = lidar_pts[::3, :3] @ T_enu_lidar[:3, :3].T + T_enu_lidar[:3, 3]
        high = lidar_pts[::3, 2] > 0.5  # above the ground: walls, trees, cars
        ax.scatter(q[high, 0], q[high, 1], s=0.3, c="tab:orange", linewidths=0, rasterized=True,
                   label="LiDAR above 0.5 m")
    if traj_enu is not None and len(traj_enu):
        ax.plot(traj_enu[:, 0], traj_enu[:, 1], color="tab:blue", lw=1.5, label="trajectory")
        c = traj_enu[pose_index]
        ax.plot(c[0], c[1], "o", color="tab:red", ms=7, label=f"scan {pose_index}")
        lo, hi = traj_enu[:, :2].min(0) - 60, traj_enu[:, :2].max(0) + 60
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.ticklabel_format(useOffset=False, style="plain")
    ax.set_xlabel("easting (m, UTM 17N)")
    ax.set_ylabel("northing (m)")
    ax.set_title("OSM building outlines, trajectory, LiDAR in ENU")
    ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    buf.seek(0)
    with Image.open(buf) as im:
        # a fixed palette: 200 greys (radar, axes) plus the class and plot colours, so rare colours survive
        pal = im.convert("RGB").quantize(palette=_palette_image(), dither=Image.Dither.NONE)
        out = io.BytesIO()
        pal.save(out, format="PNG", optimize=True)
    return out.getvalue()


def _palette_image():
    """A P-mode image holding the preview's palette: greys, class colours, matplotlib's tab and turbo colours."""
    from matplotlib import colormaps
    from PIL import Image

    cols = [(v, v, v) for v in np.linspace(0, 255, 160).astype(int)]
    for rgb in CLASS_COLOURS.values():
        for k in (1.0, 0.7):
            cols.append(tuple(int(255 * c * k) for c in rgb))
    for name in ("tab10",):
        cols += [tuple(int(255 * c) for c in colormaps[name](i)[:3]) for i in range(10)]
    turbo = colormaps["turbo"]
    cols += [tuple(int(255 * c) for c in turbo(x)[:3]) for x in np.linspace(0, 1, 256 - len(cols))]
    flat = [c for rgb in cols[:256] for c in rgb]
    img = Image.new("P", (1, 1))
    img.putpalette(flat)
    return img
