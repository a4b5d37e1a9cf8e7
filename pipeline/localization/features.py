"""Radar features for map registration: per-azimuth peaks, scan stacking, oriented surface points.

Frames: the radar frame of Boreas has z down, so its 2-D (x, y) has y to the vehicle's right. The
localization works in the *vehicle plane frame*: x forward, y **left**, z up, obtained from the
radar's (x, y) by ``flip`` (-1 when the radar z axis points down, +1 otherwise): ``(x, flip * y)``.
Every point array here is [N, 2] float64 metres in that frame unless a name says otherwise.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from pipeline.config.localization import PeakFeatureParams, SurfaceParams
from pipeline.odometry.cfear import motion_compensate


def window_max(a: np.ndarray, k: int) -> np.ndarray:
    """[A, R] the maximum of each row of ``a`` over bins ``i - k .. i + k``, the window cut at the row's ends
    (``scipy.ndimage.maximum_filter1d(a, 2 k + 1, axis=1)`` for values >= 0 with ``mode="constant", cval=0``).

    By doubling: ``m`` holds the maximum over ``w`` bins from each bin on; the window's ``2 k + 1`` bins are
    covered by two such runs that overlap. About log2(2 k + 1) ``np.maximum`` passes, where scipy's
    filter took 60 % of the peak detection's time on a 400 x 2285 scan (bench/bench_localization.py).
    """
    if k < 1:
        return a.copy()
    L = 2 * k + 1
    A, R = a.shape
    m = np.zeros((A, R + 2 * k), a.dtype)  # zero padding: k bins before the row, k after
    m[:, k:k + R] = a
    w = 1
    while 2 * w <= L:
        m[:, :-w] = np.maximum(m[:, :-w], m[:, w:])  # now the maximum over 2 w bins from each bin on
        w *= 2
    # bin i's window starts at padded index i and ends at i + 2k: runs from i and from i + L - w
    return np.maximum(m[:, :R], m[:, L - w:L - w + R])


def peak_points(
    power: np.ndarray, azimuth_rad: np.ndarray, resolution_m: float, cfg: PeakFeatureParams, flip: float = -1.0,
    with_rows: bool = False,
) -> tuple[np.ndarray, ...]:
    """Per-azimuth peaks of ``power`` [A, R] uint8 as (points [N, 2] vehicle plane frame, intensity [N]), and with
    ``with_rows`` their azimuth rows [N] too (for each point's time).

    A peak is a local maximum of its beam with no higher bin within ``min_spacing_m`` (d bins) either
    side, a prominence >= ``prominence`` (scipy ``peak_prominences`` with ``wlen`` = 2 d + 1: with no
    higher bin in that window it is the peak minus the larger of the two side minima), above the
    beam's mean + std_factor * std and ``min_intensity``, between ``min_range_m`` and
    ``max_range_m``; at most ``max_per_beam`` (the strongest) per beam. Vectorised over beams.
    """
    from scipy.signal import peak_prominences

    A, R = power.shape
    lo = int(np.ceil(cfg.min_range_m / resolution_m))
    hi = min(R, int(cfg.max_range_m / resolution_m))
    if hi - lo < 3:
        return np.zeros((0, 2)), np.zeros(0)
    p = np.ascontiguousarray(power[:, lo:hi])
    pf = p.astype(np.float32)
    thr = np.maximum(pf.mean(axis=1) + cfg.std_factor * pf.std(axis=1), cfg.min_intensity)  # [A]
    k = max(1, int(round(cfg.min_spacing_m / resolution_m)))  # spacing in bins, either side
    cand = np.zeros(p.shape, bool)
    cand[:, 1:-1] = (p[:, 1:-1] > p[:, :-2]) & (p[:, 1:-1] >= p[:, 2:])
    cand &= pf > thr[:, None]
    cand &= p >= window_max(p, k)
    row, col = np.nonzero(cand)
    if len(row):
        import warnings

        # prominence within +-k bins; rows padded with their edge values so no window reaches another beam
        padded = np.pad(pf, ((0, 0), (k, k)), mode="edge")
        flat = padded.ravel()
        with warnings.catch_warnings():  # plateau bins have prominence 0; they are dropped below
            warnings.simplefilter("ignore")
            prom = peak_prominences(flat, row * padded.shape[1] + col + k, wlen=2 * k + 1)[0]
        keep = prom >= cfg.prominence
        row, col = row[keep], col[keep]
    val = p[row, col].astype(np.float64)
    if len(row) and cfg.max_per_beam < p.shape[1]:
        order = np.lexsort((-val, row))  # by row, strongest first
        row, col, val = row[order], col[order], val[order]
        start = np.searchsorted(row, row, side="left")
        keep = (np.arange(len(row)) - start) < cfg.max_per_beam
        row, col, val = row[keep], col[keep], val[keep]
    r = (col + lo + 0.5) * resolution_m
    az = azimuth_rad[row]
    pts = np.column_stack([r * np.cos(az), flip * r * np.sin(az)])
    return (pts, val, row) if with_rows else (pts, val)


def undo_doppler(xy: np.ndarray, velocity: np.ndarray, doppler_beta_s: float) -> np.ndarray:
    """Points ``xy`` [N, 2] of a radar at the origin moving at ``velocity`` (vx, vy, ...) whose chirp shows a return
    at ``r - beta v_r`` (``v_r = u . (vx, vy)``, u the ray's unit vector): each moved back out by ``beta v_r``
    along its ray."""
    u = xy / np.maximum(np.linalg.norm(xy, axis=1, keepdims=True), 1e-9)
    return xy + doppler_beta_s * (u @ np.asarray(velocity[:2], float))[:, None] * u


def deskew(xy: np.ndarray, dt_s: np.ndarray, velocity: np.ndarray, doppler_beta_s: float = 0.0,
           motion: bool = True) -> np.ndarray:
    """Points ``xy`` [N, 2] (vehicle plane frame at their measurement times) measured ``dt_s`` [N] after the scan's
    time, in the frame at the scan's time, for the vehicle moving at ``velocity`` = (vx, vy, omega) of that frame
    (m/s, rad/s; constant over the sweep; the radar at the frame's origin).

    First the Doppler shift (:func:`undo_doppler`), then, with ``motion``, CFEAR-3's first-order motion
    compensation (``pipeline.odometry.cfear.motion_compensate``): the frame at dt is the scan's frame moved by
    (vx dt, vy dt) and turned by omega dt.
    """
    out = np.asarray(xy, float)
    if len(out) == 0:
        return out.copy()
    if doppler_beta_s > 0:
        out = undo_doppler(out, velocity, doppler_beta_s)
    if motion:
        out = motion_compensate(out, np.asarray(dt_s, float), np.asarray(velocity, float))
    return out


def cell_size(range_m: np.ndarray, cfg: SurfaceParams) -> np.ndarray:
    """[N] grid cell size of points at ``range_m``: cell_near_m up to near_m, linear to cell_far_m at far_m,
    quantised to ``cell_levels`` sizes."""
    f = np.clip((range_m - cfg.near_m) / (cfg.far_m - cfg.near_m), 0.0, 1.0)
    if cfg.cell_levels > 1:
        f = np.round(f * (cfg.cell_levels - 1)) / (cfg.cell_levels - 1)
    else:
        f = np.zeros_like(f)
    return cfg.cell_near_m + f * (cfg.cell_far_m - cfg.cell_near_m)


@dataclass
class SurfacePoints:
    """Oriented surface points: ``xy`` [M, 2] cell means, ``normal`` [M, 2] unit normals facing the
    sensor, ``count`` [M] points per cell; vehicle plane frame."""

    xy: np.ndarray
    normal: np.ndarray
    count: np.ndarray

    def __len__(self) -> int:
        return len(self.xy)

    @staticmethod
    def empty() -> SurfacePoints:
        return SurfacePoints(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, np.int64))


def surface_points(points: np.ndarray, cfg: SurfaceParams) -> SurfacePoints:
    """Cell means and normals of ``points`` [N, 2] (vehicle frame, sensor at the origin) on a
    range-dependent grid; a cell needs ``min_points`` and a line-like spread (``max_flatness``)."""
    if len(points) < cfg.min_points:
        return SurfacePoints.empty()
    size = cell_size(np.linalg.norm(points, axis=1), cfg)
    ij = np.floor(points / size[:, None]).astype(np.int64) + (1 << 20)  # cell indices, offset positive
    level = np.round((size - cfg.cell_near_m) / max(cfg.cell_far_m - cfg.cell_near_m, 1e-9) * 1000).astype(np.int64)
    key = (level << 42) | (ij[:, 0] << 21) | ij[:, 1]  # one int64 per (size, cell)
    _, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
    good = cnt >= cfg.min_points
    if not good.any():
        return SurfacePoints.empty()
    remap = np.cumsum(good) - 1
    sel = good[inv]
    inv, pts = remap[inv[sel]], points[sel]
    m = int(good.sum())
    n = np.bincount(inv, minlength=m).astype(np.float64)
    mean = np.column_stack([np.bincount(inv, pts[:, 0], m), np.bincount(inv, pts[:, 1], m)]) / n[:, None]
    d = pts - mean[inv]
    sxx = np.bincount(inv, d[:, 0] ** 2, m) / n
    syy = np.bincount(inv, d[:, 1] ** 2, m) / n
    sxy = np.bincount(inv, d[:, 0] * d[:, 1], m) / n
    # eigen-decomposition of [[sxx, sxy], [sxy, syy]] in closed form
    tr, det = sxx + syy, sxx * syy - sxy**2
    disc = np.sqrt(np.maximum(tr**2 / 4 - det, 0.0))
    lmax, lmin = tr / 2 + disc, np.maximum(tr / 2 - disc, 0.0)
    ang = 0.5 * np.arctan2(2 * sxy, sxx - syy)  # direction of the largest eigenvector (the line)
    normal = np.column_stack([-np.sin(ang), np.cos(ang)])
    flat = np.sqrt(lmin / np.maximum(lmax, 1e-12))
    ok = (lmax > 0) & (flat <= cfg.max_flatness)
    # normals face the sensor (the origin): a wall seen from the street shows its outward side
    away = np.sum(normal * mean, axis=1) > 0
    normal[away] *= -1
    return SurfacePoints(mean[ok], normal[ok], n[ok].astype(np.int64))


class ScanStack:
    """The last ``size`` scans' points, re-expressed in the newest scan's frame with odometry."""

    def __init__(self, size: int):
        self.size = size
        self._scans: deque[tuple[np.ndarray, np.ndarray]] = deque(maxlen=size)  # (points, pose in odom)

    def add(self, points: np.ndarray, pose_odom: np.ndarray) -> np.ndarray:
        """Add ``points`` [N, 2] of a scan at ``pose_odom`` (x, y, yaw; vehicle plane odometry frame);
        returns [M, 2] the stacked points in this scan's frame."""
        from pipeline.odometry import se2

        self._scans.append((points, np.asarray(pose_odom, float)))
        out = []
        for pts, pose in self._scans:
            rel = se2.between(pose_odom, pose)  # that scan's pose in this scan's frame
            out.append(pts @ se2.rot(rel[2]).T + rel[:2])
        return np.concatenate(out) if out else np.zeros((0, 2))
