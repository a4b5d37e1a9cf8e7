"""Coordinate search of the refinement thresholds on the training split (data.train) only.

Reads what segment_ground and label_lidar wrote for the training sequences, scores each setting
by vegetation + building IoU (inside the radar FOV, vs groundtruth/lidar) and prints the best
setting found, then the same setting on data.test for reference. Run from a project folder:
``python bench/tune_refine.py [--params params.yaml] [--every 3]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.io.semantickitti import read_label  # noqa: E402
from pipeline.io.sequence import open_sequence  # noqa: E402
from pipeline.lidar.metrics import confusion, iou_from_confusion  # noqa: E402
from pipeline.lidar.refine import refine  # noqa: E402
from pipeline.lidar.taxonomy import class_lut, to_classes  # noqa: E402
from pipeline.store import Ragged, open_store  # noqa: E402
from stages.common import load_params  # noqa: E402
from stages.label_lidar import open_ground  # noqa: E402
from stages.refine_labels import refine_config  # noqa: E402

GRID = {
    "scope": ["fov", "nonground"],
    "radius_m": [0.8, 1.2, 1.6, 2.0, 2.5],
    "min_neighbours": [4, 6, 10, 15],
    "planar_ratio": [0.05, 0.1, 0.2, 0.3],
    "linear_ratio": [0.05, 0.1, 0.2],
    "eps_m": [0.7, 1.0, 1.5, 2.0, 2.5],
    "min_cluster_points": [5, 10, 20, 30],
    "aabb_margin_m": [0.0, 0.2, 0.5],
}


def load(p, sequences, every):
    gt_lut = class_lut("semantickitti", p.label_lidar.class_map.semantickitti)
    scans = []
    for name in sequences:
        seq = open_sequence(Path(p.data.raw_dir) / name, p.data.dataset)
        t_us, finite, ground, fov = open_ground(Path(p.data.work_dir), name, seq.lidar_times_us)
        raw = Ragged(open_store(Path(p.data.work_dir) / name / "labels_raw.zarr"), "label")
        for i in range(0, len(t_us), every):
            keep = finite[i] & ~ground[i] & fov[i]
            gt = to_classes(read_label(seq.root / p.evaluate_labels.groundtruth_dir / f"{t_us[i]}.label")[0], gt_lut)
            scans.append((seq.lidar(i)[:, :3], raw[i], keep, finite[i] & ~ground[i], gt))
    return scans


def score(scans, rp):
    cfg = refine_config(rp)
    cm = np.zeros((4, 4), np.int64)
    cm_raw = np.zeros((4, 4), np.int64)
    for xyz, raw, keep, nonground, gt in scans:
        out, _ = refine(xyz, raw, cfg, mask=keep if rp.scope == "fov" else nonground)
        cm += confusion(out[keep], gt[keep])
        cm_raw += confusion(raw[keep], gt[keep])
    return iou_from_confusion(cm), iou_from_confusion(cm_raw)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--every", type=int, default=3, help="use every n-th scan")
    ap.add_argument("--rounds", type=int, default=2)
    args = ap.parse_args()
    p = load_params(args.params)
    train = load(p, p.data.train, args.every)
    best = p.refine_labels
    iou, raw = score(train, best)
    obj = iou[2] + iou[3]
    print(f"train scans {len(train)}; raw IoU veh/veg/bld {raw[1]:.3f}/{raw[2]:.3f}/{raw[3]:.3f}; "
          f"params.yaml setting {iou[1]:.3f}/{iou[2]:.3f}/{iou[3]:.3f}")
    for _ in range(args.rounds):
        for key, values in GRID.items():
            for v in values:
                cand = best.model_copy(update={key: v})
                ci, _ = score(train, cand)
                if ci[2] + ci[3] > obj + 1e-4 and ci[1] >= raw[1] - 1e-9:
                    best, obj, iou = cand, ci[2] + ci[3], ci
            print(f"  after {key:18s}: veh/veg/bld {iou[1]:.3f}/{iou[2]:.3f}/{iou[3]:.3f}  {key}={getattr(best, key)}")
    print("best on train:", best.model_dump())
    if p.data.test:
        test = load(p, p.data.test, args.every)
        ti, traw = score(test, best)
        print(f"test: raw {traw[1]:.3f}/{traw[2]:.3f}/{traw[3]:.3f} -> refined {ti[1]:.3f}/{ti[2]:.3f}/{ti[3]:.3f}")


if __name__ == "__main__":
    main()
