"""Choose the weighting of the gyro yaw prior (``odometry.gyro_prior``, ``odometry.gyro_sigma_rad``) on the
validation split, by the KITTI drift of the raw ``imu`` variant.

For each setting it runs CFEAR-3 with the gyro prior (``pipeline.odometry.cfear``, the library, as
``run_odometry`` configures it from ``params.yaml``) on every ``data.val`` sequence and prints, per
sequence, the translational drift (%), the rotational drift (deg/100 m) and the final and largest yaw
error (deg, against the ground-truth heading relative to the first scan; a drive shorter than the
shortest KITTI segment gets its end-point errors per metre travelled instead); ``cfear3`` (no gyro) is run
once for reference. The score is the mean translational drift over the sequences (lower is better); the
grid of ``gyro_sigma_rad`` is extended while the best value lies on an edge (``bench/tuning.py``).
The gyro bias comes from the IMU alone (``pipeline.odometry.gyro``), never from the registration.
Neither the training drives nor the test drives are touched.

    python bench/tune_gyro.py                       # every mode, then sigma of the best mode
    python bench/tune_gyro.py --only gyro_sigma_rad --grid gyro_sigma_rad=0.001,0.002
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NamedTuple

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from tuning import add_search_args, coordinate_search, grids_from_args, val_split  # noqa: E402

from pipeline.io.sequence import open_sequence  # noqa: E402
from pipeline.metrics.drift import planar_ground_truth, segment_errors, summarize  # noqa: E402
from stages.common import load_params  # noqa: E402

GRID = {"gyro_prior": ["scan", "window", "heading"], "gyro_sigma_rad": [0.0005, 0.001, 0.002, 0.005]}
BOUNDS = {"gyro_sigma_rad": (1e-5, 0.1)}


def yaw_errors_deg(T_gt: np.ndarray, T: np.ndarray) -> np.ndarray:
    """[S] heading error (deg) of ``T`` [S, 4, 4] against ``T_gt`` [S, 4, 4], both relative to their first pose."""
    E = np.linalg.inv(np.linalg.inv(T_gt[0]) @ T_gt) @ (np.linalg.inv(T[0]) @ T)
    return np.rad2deg(np.arctan2(E[:, 1, 0], E[:, 0, 0]))


class ValDrive(NamedTuple):
    """One validation sequence held in memory: decoded scans, gyro priors and planar ground truth at the scans."""

    name: str
    scans: list
    priors: np.ndarray  # [S] rad, gyro rotation from the previous scan
    T_gt: np.ndarray  # [S, 4, 4] planar ground truth at the scan times


def load_drive(p, name: str) -> ValDrive:
    from pipeline.odometry.gyro import gyro_priors

    o = p.odometry
    seq = open_sequence(p.data.sequence_dir(name), p.data.dataset)
    t = seq.radar_times_us
    imu = seq.imu()
    if imu is None:
        raise SystemExit(f"{name}: no applanix/imu.csv; tune_gyro needs the IMU")
    priors = gyro_priors(imu, seq.T_radar_lidar(), seq.T_applanix_lidar(), t,
                         estimate_bias_from_start=o.gyro_bias_from_start, min_still_s=o.gyro_min_still_s,
                         bias_prior_rps=o.gyro_bias_prior_rps)
    gt = seq.radar_poses()
    T_all = planar_ground_truth(gt.rpy_rad, gt.xyz_enu_m)
    _, i_gt, i_scan = np.intersect1d(gt.t_us, t, return_indices=True)
    if len(i_scan) != len(t):
        raise SystemExit(f"{name}: {len(t) - len(i_scan)} radar scans without a ground-truth pose")
    return ValDrive(name, [seq.radar(i) for i in range(len(t))], priors, T_all[i_gt[np.argsort(i_scan)]])


def evaluate(drive: ValDrive, cfg, use_gyro: bool, step: int) -> dict:
    """Drift and yaw figures of one run of CFEAR-3 over ``drive`` (with the gyro prior when ``use_gyro``)."""
    from pipeline.odometry.cfear import run_sequence

    _, T, steps = run_sequence(drive.scans, cfg, drive.priors if use_gyro else None)
    d = summarize(segment_errors(drive.T_gt, T, step=step, planar_2d=True))
    yaw = yaw_errors_deg(drive.T_gt, T)
    trans, rot = float(d.trans_pct), float(d.rot_deg_per_100m)
    if not np.isfinite(trans):  # shorter than the shortest KITTI segment: end-point error per metre travelled
        length = float(np.sum(np.linalg.norm(np.diff(drive.T_gt[:, :3, 3], axis=0), axis=1)))
        E = np.linalg.inv(np.linalg.inv(drive.T_gt[0]) @ drive.T_gt[-1]) @ (np.linalg.inv(T[0]) @ T[-1])
        trans = 100.0 * float(np.linalg.norm(E[:2, 3])) / max(length, 1e-9)
        rot = 100.0 * abs(float(yaw[-1])) / max(length, 1e-9)
    return {"trans_pct": trans, "rot_deg_per_100m": rot,
            "final_yaw_deg": float(yaw[-1]), "max_yaw_deg": float(np.max(np.abs(yaw))),
            "degraded": sum(s.degraded for s in steps)}


def _row(label: str, name: str, r: dict) -> str:
    return (f"    {label:<34} {name}: drift {r['trans_pct']:.4f} %  rot {r['rot_deg_per_100m']:.4f} deg/100m  "
            f"final yaw {r['final_yaw_deg']:+.3f} deg  max |yaw| {r['max_yaw_deg']:.3f} deg  "
            f"degraded {r['degraded']}")


def main(argv: list[str] | None = None) -> dict:
    from stages.run_odometry import cfear_config

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    add_search_args(ap)
    args = ap.parse_args(argv)
    p = load_params(args.params)
    seqs = val_split(p, "tune_gyro")
    grids = grids_from_args(args, GRID)
    step = p.evaluate_odometry.step
    drives = [load_drive(p, s) for s in seqs]
    print(f"validation split {seqs}: {sum(len(d.scans) for d in drives)} scans; score: -(mean translational "
          "drift %) of the raw imu variant, higher is better")
    for d in drives:
        print(_row("cfear3 (no gyro, reference)", d.name, evaluate(d, cfear_config(p.odometry), False, step)),
              flush=True)

    def score(setting: dict) -> float:
        o = p.odometry.model_copy(update=setting)
        label = "imu " + ", ".join(f"{k}={v}" for k, v in setting.items())
        rows = []
        for d in drives:
            r = evaluate(d, cfear_config(o), True, step)
            rows.append(r["trans_pct"])
            print(_row(label, d.name, r), flush=True)
        return -float(np.mean(rows))

    start = {k: getattr(p.odometry, k) for k in GRID}
    best, final = coordinate_search(start, grids, score, rounds=args.rounds, bounds=BOUNDS,
                                    max_extend=args.max_extend)
    print("chosen: " + ", ".join(f"odometry.{k}={best[k]}" for k in grids) + f"   (mean drift {-final:.4f} %)")
    return best


if __name__ == "__main__":
    main()
