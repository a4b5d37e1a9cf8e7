"""Choose ``segment_radar.mask_threshold`` (the probability above which a bin stays in the masked radar
images odometry reads) and ``segment_radar.mask_dilate_m`` (how far along range each kept run is widened)
on the validation split, by the drift of one semantic odometry variant.

For each value it runs the real ``segment_radar`` and ``run_odometry`` stages on every ``data.val``
sequence into a temporary work folder (the trained model of ``--model-dir``) and scores the mean KITTI
translational drift (%) over the sequences (for a sequence shorter than the shortest KITTI segment: its
end-point error per metre travelled, %, and it says so). The grid is extended while the best threshold
lies on an edge (``bench/tuning.py``). Neither the training drives (the U-Net's own, in-sample) nor the
test drives are touched.

    python bench/tune_mask_threshold.py --grid mask_threshold=0.5,0.7,0.9 --variant only_building_imu
    python bench/tune_mask_threshold.py --only mask_dilate_m --grid mask_dilate_m=0,0.25,0.5

Keys are searched one after the other (the best value of one is kept for the next).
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

from tuning import add_search_args, grids_from_args, quiet_stages, search_1d, val_split  # noqa: E402

from pipeline.io.odometry_format import read_boreas_odometry  # noqa: E402
from pipeline.io.sequence import open_sequence  # noqa: E402
from pipeline.metrics.drift import planar_ground_truth, segment_errors, summarize  # noqa: E402
from stages.common import load_params  # noqa: E402

GRID = {"mask_threshold": [0.5, 0.7, 0.9], "mask_dilate_m": [0.0, 0.25, 0.5]}
BOUNDS = {"mask_threshold": (0.05, 0.99), "mask_dilate_m": (0.0, 5.0)}


def drift_pct(raw: Path, dataset: str, seq: str, odom: Path, step: int, planar: bool) -> tuple[float, str]:
    """(translational error %, kind): KITTI drift as evaluate_odometry computes it, or the end-point
    error per metre travelled when the drive is shorter than the shortest KITTI segment."""
    gt = open_sequence(raw / seq, dataset).radar_poses()
    T_gt = planar_ground_truth(gt.rpy_rad, gt.xyz_enu_m) if planar else gt.T_enu_sensor()
    t, T = read_boreas_odometry(odom)
    _, i_gt, i_pr = np.intersect1d(gt.t_us, t, return_indices=True)
    T_gt, T = T_gt[i_gt], T[i_pr]
    d = summarize(segment_errors(T_gt, T, step=step, planar_2d=planar)).trans_pct
    if np.isfinite(d):
        return float(d), "kitti"
    length = float(np.sum(np.linalg.norm(np.diff(T_gt[:, :3, 3], axis=0), axis=1)))
    E = np.linalg.inv(np.linalg.inv(T[0]) @ T[-1]) @ (np.linalg.inv(T_gt[0]) @ T_gt[-1])
    return 100.0 * float(np.linalg.norm(E[:3, 3])) / max(length, 1e-9), "endpoint"


def main(argv: list[str] | None = None) -> dict[str, float]:
    from stages.run_odometry import main as run_odometry
    from stages.segment_radar import main as segment_radar

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--variant", default="only_building_imu", help="a semantic odometry variant")
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--model-dir", type=Path, default=ROOT / "data/models/unet")
    add_search_args(ap)
    args = ap.parse_args(argv)
    p = load_params(args.params)
    seqs = val_split(p, "tune_mask_threshold")
    grids = grids_from_args(args, GRID)
    raw = Path(p.data.raw_dir).resolve()
    base = yaml.safe_load(Path(args.params).read_text())
    ev = p.evaluate_odometry
    print(f"validation split {seqs}; score: mean translational drift (%) of {args.variant}, lower is better")
    best: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as d:
        for key, values in grids.items():

            def drift(value: float, key: str = key) -> float:
                tag = f"{key}{value}"
                q = yaml.safe_load(yaml.safe_dump(base))
                q["data"].update(raw_dir=str(raw), work_dir=f"{d}/work{tag}")
                q["odometry"]["out_dir"] = f"{d}/odom{tag}"
                q["segment_radar"].update(best)
                q["segment_radar"][key] = value
                pfile = Path(d) / f"params{tag}.yaml"
                pfile.write_text(yaml.safe_dump(q))
                row = []
                for s in seqs:
                    with quiet_stages(f"segment_radar / run_odometry on {s}"):
                        segment_radar(sequence=s, params_path=pfile, model_dir=args.model_dir)
                        run_odometry(sequence=s, variants=args.variant, params=pfile)
                    v, kind = drift_pct(raw, p.data.dataset, s, Path(f"{d}/odom{tag}/{args.variant}/{s}.txt"),
                                        ev.step, ev.planar)
                    row.append(v)
                    print(f"    {key} {value}: {s} {v:.4f} %" + ("" if kind == "kitti" else
                          " (end-point error per metre: shorter than the shortest KITTI segment)"), flush=True)
                return -float(np.mean(row))

            res = search_1d(key, values, drift, first=getattr(p.segment_radar, key), bounds=BOUNDS[key],
                            max_extend=args.max_extend)
            print(f"grid of {key} (score = -drift %):")
            print(res.table())
            print(f"chosen: segment_radar.{key}={res.best}   (mean drift {-res.scores[res.best]:.4f} %)")
            best[key] = res.best
    return best


if __name__ == "__main__":
    main()
