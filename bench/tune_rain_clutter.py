"""The rain volume-clutter level against CFEAR-3 on the tiny rain drive (simulator calibration, no test drive).

For each ``simulate.weather.clutter_db`` given, simulates the ``tiny`` profile's rain drive (5 mm/h) and runs
raw CFEAR-3 on it, printing the end-point error (% of the distance driven) and the degraded scans.
``python bench/tune_rain_clutter.py -65 -68 -70 -72 -80``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.io.sequence import open_sequence  # noqa: E402
from pipeline.metrics.drift import planar_ground_truth  # noqa: E402
from pipeline.odometry.cfear import run_sequence  # noqa: E402
from pipeline.sim import simulate_dataset  # noqa: E402
from pipeline.sim.profiles import tiny_profile  # noqa: E402
from stages.common import load_params  # noqa: E402
from stages.run_odometry import cfear_config  # noqa: E402


def main(argv: list[str] | None = None) -> dict[float, float]:
    """{clutter_db: end-point error % of the distance driven}, printed with the degraded scans."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("clutter_db", type=float, nargs="+")
    ap.add_argument("--params", default="params.yaml")
    args = ap.parse_args(argv)
    odo = cfear_config(load_params(args.params).odometry)
    result = {}
    for c in args.clutter_db:
        cfg = tiny_profile(num_sequences=2)
        cfg = cfg.model_copy(update={"sequences": cfg.sequences[1:],
                                     "weather": cfg.weather.model_copy(update={"clutter_db": c})})
        with tempfile.TemporaryDirectory() as out:
            simulate_dataset(cfg, out, progress=False)
            seq = open_sequence(Path(out) / cfg.sequences[0].name)
            _, T, steps = run_sequence((seq.radar(i) for i in range(len(seq.radar_times_us))), odo, None, progress=False)
            gt = seq.radar_poses()
            Tg = planar_ground_truth(gt.rpy_rad, gt.xyz_enu_m)
        E = np.linalg.inv(np.linalg.inv(T[0]) @ T[-1]) @ (np.linalg.inv(Tg[0]) @ Tg[-1])
        length = np.sum(np.linalg.norm(np.diff(Tg[:, :2, 3], axis=0), axis=1))
        result[c] = float(100 * np.linalg.norm(E[:2, 3]) / length)
        print(f"clutter_db {c:6.1f}: end error {result[c]:6.2f} % of {length:.1f} m, "
              f"{sum(s.degraded for s in steps)} of {len(steps)} scans degraded", flush=True)
    return result


if __name__ == "__main__":
    main()
