"""Localization errors against ground truth (the pyboreas localization figures) and their report.

Errors are 2-D, per scan: the estimated radar position minus the true one in the map frame,
split into longitudinal (along the true heading) and lateral parts, and the yaw difference.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from pipeline.atomic import atomic_path

# the paper's Table 5 (Boreas): mean position error (m), Hong et al. 2023 -> ours
PAPER_TABLE5 = {"hong": "3.4–5.4", "semantic_odometry": "3.0–4.5"}
LABELS = {
    "odometry_only": "Odometry only (CFEAR-3)",
    "hong": "Hong et al. 2023",
    "hong_continuity": "Hong + continuity",
    "hong_pose_only": "Hong, pose-only EKF (Radar-OSM's states)",
    "hong_pose_only_continuity": "Hong, pose-only EKF + continuity",
    "hong_radar_osm": "Hong, pose-only EKF, Radar-OSM's noise",
    "semantic_data": "Semantic data + continuity",
    "semantic_odometry": "Semantic data + odometry (ours)",
    "semantic_odometry_pose_only": "Semantic data + odometry, pose-only EKF",
}


@dataclass
class LocError:
    mean_error_m: float
    median_error_m: float
    p95_error_m: float
    max_error_m: float
    end_error_m: float
    lateral_rmse_m: float
    longitudinal_rmse_m: float
    yaw_rmse_deg: float
    p95_first_half_m: float
    p95_second_half_m: float
    offset_removed_mean_m: float  # mean error once the drive's constant 2-D offset is removed (see summarize)
    scans: int


def per_scan_errors(T_est: np.ndarray, T_gt: np.ndarray) -> dict[str, np.ndarray]:
    """[N] arrays: ``error_m`` (2-D distance), ``east_north_m`` [N, 2] (the error vector), ``lateral_m``,
    ``longitudinal_m``, ``yaw_rad``,
    ``distance_m`` (driven along the truth) of poses ``T_enu_radar`` [N, 4, 4] against the truth."""
    d = T_est[:, :2, 3] - T_gt[:, :2, 3]
    head = np.arctan2(T_gt[:, 1, 0], T_gt[:, 0, 0])  # true radar x axis in the map plane
    c, s = np.cos(head), np.sin(head)
    lon = c * d[:, 0] + s * d[:, 1]
    lat = -s * d[:, 0] + c * d[:, 1]
    yaw = np.arctan2(T_est[:, 1, 0], T_est[:, 0, 0]) - head
    yaw = (yaw + np.pi) % (2 * np.pi) - np.pi
    step = np.linalg.norm(np.diff(T_gt[:, :2, 3], axis=0), axis=1)
    return {"error_m": np.hypot(d[:, 0], d[:, 1]), "east_north_m": d, "lateral_m": lat, "longitudinal_m": lon, "yaw_rad": yaw,
            "distance_m": np.concatenate([[0.0], np.cumsum(step)])}


def summarize(e: dict[str, np.ndarray]) -> LocError:
    """The figures of one drive. ``offset_removed_mean_m`` is the mean distance of the error vectors from
    their own mean: a map drawn a constant offset away from the true buildings (OSM's georeferencing error)
    pulls every map-based estimate by that offset, which no localizer can see; this figure separates how
    well a variant follows the map from where the map lies (an evaluation diagnostic, not a result)."""
    err = e["error_m"]
    d = e["east_north_m"]
    half = len(err) // 2
    rms = lambda v: float(np.sqrt(np.mean(v**2)))  # noqa: E731
    return LocError(
        mean_error_m=float(err.mean()), median_error_m=float(np.median(err)), p95_error_m=float(np.percentile(err, 95)),
        max_error_m=float(err.max()), end_error_m=float(err[-1]), lateral_rmse_m=rms(e["lateral_m"]),
        longitudinal_rmse_m=rms(e["longitudinal_m"]), yaw_rmse_deg=math.degrees(rms(e["yaw_rad"])),
        p95_first_half_m=float(np.percentile(err[:half], 95)) if half else float("nan"),
        p95_second_half_m=float(np.percentile(err[half:], 95)),
        offset_removed_mean_m=float(np.linalg.norm(d - d.mean(axis=0), axis=1).mean()), scans=len(err))


def mean_of(errors: list[LocError]) -> LocError:
    """Per-field mean over sequences (scans summed)."""
    d = {k: float(np.mean([asdict(e)[k] for e in errors])) for k in asdict(errors[0])}
    d["scans"] = int(sum(e.scans for e in errors))
    return LocError(**d)


def table5_markdown(res: dict[str, dict[str, LocError]], variants: list[str], sequences: list[str],
                    baseline: str) -> str:
    """Mean position error (m) per variant (rows) and sequence, the mean, the change against
    ``baseline`` and the paper's figure, laid out like the paper's Table 5."""
    head = ["Method", *sequences, "mean", f"vs {baseline}", "paper (Boreas)", "mean, offset removed"]
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join(["---"] + ["---:"] * (len(head) - 1)) + "|"]
    best = min((res[v]["mean"].mean_error_m for v in variants), default=float("nan"))
    base = res[baseline]["mean"].mean_error_m if baseline in res else float("nan")
    for v in variants:
        m = res[v]["mean"].mean_error_m
        cells = [f"{res[v][s].mean_error_m:.2f}" for s in sequences]
        mc = f"**{m:.2f}**" if m == best else f"{m:.2f}"
        rel = f"{100 * (m - base) / base:+.1f} %" if v != baseline and math.isfinite(base) else ""
        off = f"{res[v]['mean'].offset_removed_mean_m:.2f}"
        lines.append("| " + " | ".join([LABELS.get(v, v), *cells, mc, rel, PAPER_TABLE5.get(v, ""), off]) + " |")
    lines.append("")
    lines.append("Mean 2-D position error per scan (m) against `applanix/radar_poses.csv`; the paper's column is its"
                 " Table 5 range over Boreas drives (−20.55 % for the full method). The last column is the mean error"
                 " once each drive's constant offset is removed (the map's own misplacement, which no variant can"
                 " see; a diagnostic of how closely a variant follows the map).")
    return "\n".join(lines) + "\n"


def plot_localization(path: str | Path, title: str, walls, xy_gt: np.ndarray, xy_by_variant: dict[str, np.ndarray]) -> Path:
    """Trajectories over the map's walls (metres from the start), one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    o = xy_gt[0]
    fig, ax = plt.subplots(figsize=(7, 7))
    segs = np.stack([walls.p0 - o, walls.p1 - o], axis=1)
    ax.add_collection(LineCollection(segs, colors="0.55", linewidths=0.8, label="OSM building walls"))
    ax.plot(xy_gt[:, 0] - o[0], xy_gt[:, 1] - o[1], "k-", lw=2.5, label="ground truth (INS)")
    for v, xy in xy_by_variant.items():
        ax.plot(xy[:, 0] - o[0], xy[:, 1] - o[1], lw=1.2, label=LABELS.get(v, v))
    allxy = np.concatenate([xy_gt, *xy_by_variant.values()]) - o
    pad = 40.0
    ax.set_xlim(allxy[:, 0].min() - pad, allxy[:, 0].max() + pad)
    ax.set_ylim(allxy[:, 1].min() - pad, allxy[:, 1].max() + pad)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east from start [m]")
    ax.set_ylabel("north from start [m]")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)
    return path
