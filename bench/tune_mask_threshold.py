"""Bench: choose ``segment_radar.mask_threshold`` (the probability above which a bin stays in the masked
radar images odometry reads) on the *training* sequences, by the KITTI drift of one semantic odometry variant.

For each threshold it runs the real ``segment_radar`` and ``run_odometry`` stages on every ``data.train``
sequence into a temporary work folder (the trained model of ``data/models/unet``), and prints the drift per
sequence and the mean. The test sequences are never touched.

    python bench/tune_mask_threshold.py --thresholds 0.5 0.7 0.9 --variant only_building_imu
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.io.odometry_format import read_boreas_odometry  # noqa: E402
from pipeline.io.sequence import open_sequence  # noqa: E402
from pipeline.metrics.drift import planar_ground_truth, segment_errors, summarize  # noqa: E402


def drift_pct(raw: Path, dataset: str, seq: str, odom: Path, step: int, planar: bool) -> float:
    """KITTI translational drift (%) of one trajectory file, as evaluate_odometry computes it."""
    gt = open_sequence(raw / seq, dataset).radar_poses()
    T_gt = planar_ground_truth(gt.rpy_rad, gt.xyz_enu_m) if planar else gt.T_enu_sensor()
    t, T = read_boreas_odometry(odom)
    _, i_gt, i_pr = np.intersect1d(gt.t_us, t, return_indices=True)
    return summarize(segment_errors(T_gt[i_gt], T[i_pr], step=step, planar_2d=planar)).trans_pct


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--thresholds", nargs="+", type=float, default=[0.5, 0.7, 0.9])
    ap.add_argument("--variant", default="only_building_imu", help="a semantic odometry variant")
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    args = ap.parse_args()
    base = yaml.safe_load(args.params.read_text())
    seqs, raw = base["data"]["train"], ROOT / base["data"]["raw_dir"]
    print(f"{'mask_threshold':>14} " + " ".join(f"{s[-11:]:>12}" for s in seqs) + f" {'mean':>8}   [{args.variant}, %]")
    with tempfile.TemporaryDirectory() as d:
        for thr in args.thresholds:
            p = yaml.safe_load(args.params.read_text())
            p["data"]["raw_dir"] = str(raw)
            p["data"]["work_dir"] = f"{d}/work{thr}"
            p["odometry"]["out_dir"] = f"{d}/odom{thr}"
            p["segment_radar"]["mask_threshold"] = thr
            pfile = Path(d) / f"params{thr}.yaml"
            pfile.write_text(yaml.safe_dump(p))
            row = []
            for s in seqs:
                for cmd in (["stages.segment_radar", "--sequence", s, "--model-dir", str(ROOT / "data/models/unet")],
                            ["stages.run_odometry", "--sequence", s, "--variant", args.variant]):
                    subprocess.run([sys.executable, "-m", *cmd, "--params", str(pfile)], cwd=ROOT, check=True,
                                   capture_output=True)
                ev = p["evaluate_odometry"]
                odom = Path(f"{d}/odom{thr}/{args.variant}/{s}.txt")
                row.append(drift_pct(raw, p["data"]["dataset"], s, odom, ev["step"], ev["planar"]))
            print(f"{thr:>14.2f} " + " ".join(f"{v:>12.3f}" for v in row) + f" {np.mean(row):>8.3f}", flush=True)


if __name__ == "__main__":
    main()
