"""How fast an odometry's error grows, per axis: the figures to set the localization filter's process noise by.

For every drive (``data.val``, or purpose-made drives with ``--raw-dir``/``--sequences``; never a test drive)
it runs ``run_odometry`` (and ``segment_radar`` first when a variant runs on the masked radar) into a
temporary folder, then compares the odometry's increments over a lag of L seconds with the INS's: the error
of each increment in the vehicle frame at its start (longitudinal, lateral, yaw). For a random walk the
variance grows linearly with L, so each is printed per ``localization.filter.q_period_s`` (1.25 s), the unit
of ``q_longitudinal_m2``, ``q_lateral_m2`` and ``q_yaw_rad2``; the same figure at several lags shows whether
the error does grow like a random walk (docs/localization.md, stop 28).

    python bench/odometry_noise.py
    python bench/odometry_noise.py --raw-dir /tmp/locdrives --sequences boreas-2024-06-09-10-00,boreas-2024-06-10-14-00
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from tune_localization import add_drive_args, drives_of, make_inputs, read_with_ins  # noqa: E402

from stages.common import load_params  # noqa: E402


def increment_errors(T_odo: np.ndarray, T_ins: np.ndarray, lag: int) -> np.ndarray:
    """(n - lag, 3): longitudinal, lateral (m) and yaw (rad) error of every ``lag``-scan increment of the
    odometry poses ``T_odo`` against the INS poses ``T_ins`` (both (n, 4, 4), the same scans), in the frame
    of the increment's start."""
    if len(T_odo) != len(T_ins):
        raise ValueError(f"{len(T_odo)} odometry poses against {len(T_ins)} INS poses")
    d_odo = np.linalg.inv(T_odo[:-lag]) @ T_odo[lag:]
    d_ins = np.linalg.inv(T_ins[:-lag]) @ T_ins[lag:]
    E = np.linalg.inv(d_ins) @ d_odo
    return np.stack([E[:, 0, 3], E[:, 1, 3], np.arctan2(E[:, 1, 0], E[:, 0, 0])], axis=1)


def per_period(err: np.ndarray, lag_s: float, period_s: float) -> np.ndarray:
    """Variance of each column of ``err`` scaled to one ``period_s`` (a random walk's variance grows as the lag)."""
    return err.var(axis=0) * period_s / lag_s


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--model-dir", type=Path, default=ROOT / "data/models/unet")
    ap.add_argument("--variants", default="cfear3,only_building_imu", help="odometry variants (comma-separated)")
    ap.add_argument("--lags-s", default="1.25,5,20", help="increment lengths in seconds (comma-separated)")
    add_drive_args(ap)
    args = ap.parse_args(argv)
    p, seqs = drives_of(load_params(args.params), args, "odometry_noise")
    variants = [v for v in args.variants.split(",") if v]
    known = set(p.odometry.raw_variants) | set(p.odometry.semantic_variants)
    if set(variants) - known:
        raise SystemExit(f"odometry_noise: unknown odometry variant(s) {sorted(set(variants) - known)}")
    lags_s = [float(x) for x in args.lags_s.split(",") if x]
    period = p.localization.filter.q_period_s
    segment = bool(set(variants) & set(p.odometry.semantic_variants))
    base = yaml.safe_load(Path(args.params).read_text())
    print(f"error variance per {period} s of each odometry's increments against the INS (longitudinal m^2, "
          f"lateral m^2, yaw rad^2), at lags {lags_s} s")
    out = {}
    with tempfile.TemporaryDirectory() as d:
        make_inputs(base, p, seqs, d, variants, args.model_dir if segment else None)
        for s in seqs:
            for v in variants:
                t, T, G = read_with_ins(p, s, Path(d) / "odometry" / v / f"{s}.txt")
                dt = float(np.median(np.diff(t))) / 1e6
                cells = []
                for lag_s in lags_s:
                    lag = max(1, round(lag_s / dt))
                    if lag >= len(t):
                        continue
                    var = per_period(increment_errors(T, G, lag), lag * dt, period)
                    out[(s, v, lag_s)] = var
                    cells.append(f"{lag * dt:5.2f} s: {var[0]:.2e} {var[1]:.2e} {var[2]:.2e}")
                print(f"  {s} {v:18s} " + " | ".join(cells), flush=True)
    return out


if __name__ == "__main__":
    main()
