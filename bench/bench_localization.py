"""Localization speed on one core (localize_osm's loop: peak features, stacking, surface points,
point-to-wall registration, continuity, EKF), map building and PNG decoding excluded.

Synthetic motion-distorted 400 x 3360 scans (0.0438 m bins) of a random city whose walls are also
the map; the settings of params.yaml ``localization``, continuity on. Prints scans/s by wall
clock and by CPU time (the per-core figure on a shared machine) and per-part times.
Target (issue 11): >= 20 scans/s per core, aim 40. Run: python bench/bench_localization.py [--profile]
Also prints the filter's building states per scan (the test drives hold 56-68 on average, at most 124).
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from pipeline.config.localization import LocalizationVariant  # noqa: E402
from pipeline.localization.features import peak_points  # noqa: E402
from pipeline.localization.localizer import localize  # noqa: E402
from pipeline.localization.walls import WallMap  # noqa: E402
from pipeline.odometry import se2  # noqa: E402
from pipeline.odometry.synthetic import Trajectory, random_city, render_scan  # noqa: E402

T0 = 1_633_082_400_000_000


def wall_map(boxes: np.ndarray) -> WallMap:
    """Walls [4 B, 2, 2] of rectangles (the simulator's world frame used as the map frame), outward normals."""
    centre = np.repeat(boxes.reshape(-1, 8, 2).mean(axis=1), 4, axis=0)
    d = boxes[:, 1] - boxes[:, 0]
    n = np.column_stack([d[:, 1], -d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
    n[np.sum((boxes.mean(axis=1) - centre) * n, axis=1) < 0] *= -1
    return WallMap(boxes[:, 0].copy(), boxes[:, 1].copy(), n, np.repeat(np.arange(len(boxes) // 4), 4))


def main(n_scans: int = 80, profile: bool = False) -> None:
    rng = np.random.default_rng(0)
    traj = Trajectory.from_profile(T0, n_scans / 4 + 1, [(6, 10.0, 0.0), (6, 10.0, 0.2), (60, 12.0, -0.03)])
    boxes = random_city(rng, traj, n_boxes=150, extent_m=120)
    t = T0 + 125_000 + np.arange(n_scans) * 250_000
    scans = [render_scan(boxes, traj, int(ti), rng, bins=3360, noise_mean=35.0, noise_std=14.0, speckle_prob=1e-3)
             for ti in t]
    walls = wall_map(boxes)
    walls.tree()
    poses = traj.pose(t)
    T_odo = np.stack([se2.to_matrix(p) for p in poses])  # the simulator's world is z-up here: flip = +1
    from stages.common import load_params

    cfg = load_params(Path(__file__).resolve().parents[1] / "params.yaml").localization  # the pipeline's settings
    var = LocalizationVariant(features="peaks", odometry="cfear3", continuity=True)
    spent = {"features": 0.0}

    def features(i: int, flip: float) -> tuple[np.ndarray, np.ndarray]:
        c = time.process_time()
        s = scans[i]
        pts, _, row = peak_points(s.power, s.azimuth_rad, s.resolution_m, cfg.peaks, flip, with_rows=True)
        spent["features"] += time.process_time() - c
        return pts, (s.azimuth_t_us[row] - s.t_us) * 1e-6

    peak_points(scans[0].power, scans[0].azimuth_rad, scans[0].resolution_m, cfg.peaks)  # imports, not timed
    prof = None
    if profile:
        import cProfile

        prof = cProfile.Profile()
        prof.enable()
    w0, c0 = time.perf_counter(), time.process_time()
    T, logs = localize(walls, cfg, var, T_odo[0], t, T_odo, features)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    if prof is not None:
        import pstats

        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
    err = np.linalg.norm(T[:, :2, 3] - poses[:, :2], axis=1)
    print(f"{n_scans} scans: {n_scans / wall:.1f} scans/s wall, {n_scans / cpu:.1f} scans/s per core (CPU time); "
          f"features {1e3 * spent['features'] / n_scans:.1f} ms/scan, rest {1e3 * (cpu - spent['features']) / n_scans:.1f} "
          f"ms/scan; registered {sum(r.registered for r in logs)}/{n_scans}, mean error {err.mean():.3f} m; "
          f"building states {np.mean([r.building_states for r in logs]):.1f} per scan, at most "
          f"{max(r.building_states for r in logs)}")


if __name__ == "__main__":
    main(profile="--profile" in sys.argv)
