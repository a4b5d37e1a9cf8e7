"""Bench: the paper's Table 1 metric (radar IoU vs the rendered LiDAR labels inside the supervision mask) of
one or more trained models, straight from the ``render_bev`` stores, without rerunning segment_radar and
the odometry that depends on it. Compare training settings (``train --params other.yaml --out-dir M``)
on the validation split (``data.val``; the tails of the training sequences only while it is empty).
The test sequences are scored only with ``--test``, to report a setting already chosen, never to choose one.
``--truth`` also scores them against the synthetic world's radar ground truth (whole range and inside LiDAR
range): that figure does not depend on the labels, so it compares models trained on different labels.

It slides the model over each scan's pooled power exactly as ``segment_radar`` does (its window, overlap
and threshold from params.yaml), so on the test sequences it reproduces ``evaluate_segmentation``'s
``lidar_iou_*``.

    python bench/eval_model.py data/models/unet /tmp/unet_lr1e-4
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.io.groundtruth import read_radar_mask_png  # noqa: E402
from pipeline.radarseg import CLASSES  # noqa: E402
from pipeline.radarseg.data import load_sets, open_bev  # noqa: E402
from pipeline.radarseg.evaluate import SequenceEvaluation  # noqa: E402
from pipeline.radarseg.sliding import predict_scan  # noqa: E402
from pipeline.radarseg.train import load_model  # noqa: E402
from pipeline.radarseg.unet import FrozenInference  # noqa: E402
from stages.common import load_params  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="+", type=Path, help="model folders (with model.pt)")
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--test", action="store_true", help="also score the test sequences (reporting only)")
    ap.add_argument("--truth", action="store_true",
                    help="also score against groundtruth/radar (synthetic world only; evaluation, never training)")
    args = ap.parse_args()
    import torch

    params = load_params(args.params)
    sr = params.segment_radar
    torch.set_num_threads(sr.threads or 2)
    sets = {}

    def truth(s: str, bev) -> list:
        if not args.truth:
            return [None] * len(bev)
        gt_dir = Path(params.data.raw_dir) / s / "groundtruth" / "radar"
        return [read_radar_mask_png(gt_dir / f"{int(t)}.png") for t in bev.t_us]  # names a missing file

    for s in params.data.val:
        bev = open_bev(params.data.store("bev", s))
        sets[f"val {s}"] = (bev.grid, [bev.read(i) for i in range(len(bev))], truth(s, bev))
    if not params.data.val:
        print("data.val is empty: validating on the tails of the training sequences (train.val_fraction)")
        stores = [open_bev(params.data.store("bev", s)) for s in params.data.train]
        _, val = load_sets(stores, params.train.val_fraction)
        if args.truth:
            raise SystemExit("--truth needs data.val (the train tails' scans are not matched to ground truth)")
        sets["validation (train tails)"] = (stores[0].grid, [(val.power[i], val.labels[i], val.mask[i])
                                                             for i in range(len(val))], [None] * len(val))
    for s in params.data.test if args.test else []:
        bev = open_bev(params.data.store("bev", s))
        sets[s] = (bev.grid, [bev.read(i) for i in range(len(bev))], truth(s, bev))
    kinds = ("lidar", "gt_all", "gt_inside") if args.truth else ("lidar",)
    print(f"{'model':<28} {'set':<26} {'vs':<10}" + " ".join(f"{c:>10}" for c in CLASSES) + "   scans/s")
    for mdir in args.models:
        model, payload = load_model(mdir / "model.pt")
        model = FrozenInference(model, sr.precision)  # the network as segment_radar runs it
        for name, (grid, scans, gts) in sets.items():
            ev = SequenceEvaluation()
            t0 = time.perf_counter()
            for (power, labels, mask), gt in zip(scans, gts, strict=True):
                prob = predict_scan(model, power, window=sr.window_bins, overlap=sr.overlap, batch=sr.batch)
                prob_u8 = np.round(prob * 255.0).astype(np.uint8)  # as segment_radar stores it
                ev.add(prob_u8, labels, mask, grid, sr.threshold, gt)
            rate = len(scans) / (time.perf_counter() - t0)
            iou = ev.metrics()
            for k in kinds:
                vs = {"lidar": "labels", "gt_all": "truth", "gt_inside": "truth<80m"}[k]
                print(f"{str(mdir):<28} {name:<26} {vs:<10}"
                      + " ".join(f"{iou[f'{k}_iou_{c}']:>10.3f}" for c in CLASSES) + f"   {rate:7.1f}", flush=True)


if __name__ == "__main__":
    main()
