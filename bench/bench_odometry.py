"""CFEAR-3 odometry speed on one core at Boreas defaults (k 12, z_min 60, r 3 m, 10 keyframes).

Synthetic motion-distorted 400 x 3360 scans (0.0438 m bins, 147 m range) of a random city; the
noise floor is set so that a few % of bins exceed z_min, as in real Navtech scans. Prints scans/s
and per-stage wall times (filter, surface points, registration). Target (issue 5): >= 40 scans/s.
Run: python bench/bench_odometry.py [--profile]
"""

from __future__ import annotations

import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from pipeline.odometry.cfear import CfearConfig, CfearOdometry  # noqa: E402
from pipeline.odometry.synthetic import Trajectory, random_city, render_scan  # noqa: E402

T0 = 1_633_082_400_000_000


def main(n_scans: int = 80, profile: bool = False) -> None:
    rng = np.random.default_rng(0)
    traj = Trajectory.from_profile(T0, n_scans / 4 + 1, [(6, 10.0, 0.0), (6, 10.0, 0.2), (60, 12.0, -0.03)])
    walls = random_city(rng, traj, n_boxes=150, extent_m=120)
    scans = [
        render_scan(walls, traj, T0 + 125_000 + i * 250_000, rng, bins=3360, noise_mean=35.0, noise_std=14.0, speckle_prob=1e-3)
        for i in range(n_scans)
    ]
    above = np.mean([np.mean(s.power > 60) for s in scans])
    odo = CfearOdometry(CfearConfig())
    prof = None
    if profile:
        import cProfile

        prof = cProfile.Profile()
        prof.enable()
    t0, c0 = time.perf_counter(), time.process_time()
    for s in scans:
        odo.step(s)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if prof is not None:
        import pstats

        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
    log = odo.log[1:]
    ms = {k: 1e3 * np.mean([getattr(s, k) for s in log]) for k in ("filter_s", "surfels_s", "registration_s")}
    print(f"scans: {n_scans} x {scans[0].power.shape}, {100 * above:.1f} % of bins above z_min=60")
    print(
        f"points/scan {np.mean([s.points for s in log]):.0f}, surface points/scan "
        f"{np.mean([s.surfels for s in log]):.0f}, correspondences {np.mean([s.correspondences for s in log]):.0f},"
        f" rounds {np.mean([s.rounds for s in log]):.1f}, degraded {sum(s.degraded for s in odo.log)}"
    )
    print(
        f"per scan: filter {ms['filter_s']:.2f} ms, surface points {ms['surfels_s']:.2f} ms, "
        f"registration {ms['registration_s']:.2f} ms, total {1e3 * wall / n_scans:.2f} ms"
    )
    print(f"cfear3 throughput: {n_scans / wall:.1f} scans/s wall clock, {n_scans / cpu:.1f} scans/s of CPU time "
          "(one thread; the CPU figure is the one unaffected by other load on the machine; target >= 40)")


if __name__ == "__main__":
    main(profile="--profile" in sys.argv)
