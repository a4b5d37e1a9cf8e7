"""Choose the per-class decision thresholds of the radar segmentation (``segment_radar.threshold``) on the
validation split, by the paper's Table 1 metric (IoU against the rendered LiDAR labels inside the
supervision mask).

The trained model slides over every ``data.val`` scan once, exactly as ``segment_radar`` runs it (window,
overlap, precision from params.yaml; probabilities rounded to uint8 as stored); the IoU of each class is
then counted at every threshold of the grid from those probabilities. A class's threshold only decides
which bins ``evaluate_segmentation`` counts as that class: the masked radar images odometry reads use
``segment_radar.mask_threshold`` (chosen by drift, ``bench/tune_mask_threshold.py``). The training drives
(in-sample) and the test drives are never scored.

    python bench/tune_class_threshold.py --model-dir data/models/unet
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.radarseg import CLASSES  # noqa: E402
from pipeline.radarseg.data import open_bev  # noqa: E402
from pipeline.radarseg.metrics import iou_counts, iou_from_counts  # noqa: E402
from pipeline.radarseg.sliding import predict_scan  # noqa: E402
from pipeline.radarseg.train import load_model  # noqa: E402
from pipeline.radarseg.unet import FrozenInference  # noqa: E402
from stages.common import load_params  # noqa: E402

GRID = np.round(np.arange(0.20, 0.801, 0.05), 2)


def sweep(model, scans, sr, grid=GRID) -> np.ndarray:
    """[T, C] IoU at each threshold of ``grid`` over the (power, labels, mask) scans."""
    counts = np.zeros((len(grid), 3, len(CLASSES)), dtype=np.int64)
    for power, labels, mask in scans:
        prob = predict_scan(model, power, window=sr.window_bins, overlap=sr.overlap, batch=sr.batch)
        prob_u8 = np.round(prob * 255.0).astype(np.uint8)  # as segment_radar stores it
        target = labels.astype(bool)
        for t, thr in enumerate(grid):
            counts[t] += np.stack(iou_counts(prob_u8 >= thr * 255.0, target, mask))
    return np.stack([iou_from_counts(*c) for c in counts])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model-dir", type=Path, default=ROOT / "data/models/unet")
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--max-scans", type=int, default=0, help="evenly spaced scans per sequence (0: all)")
    args = ap.parse_args(argv)
    import torch

    params = load_params(args.params)
    if not params.data.val:
        sys.exit("data.val is empty: the thresholds are chosen on validation drives only")
    sr = params.segment_radar
    torch.set_num_threads(sr.threads or 2)
    model, _ = load_model(args.model_dir / "model.pt")
    model = FrozenInference(model, sr.precision)
    scans = []
    for s in params.data.val:
        bev = open_bev(params.data.store("bev", s))
        idx = range(len(bev)) if not args.max_scans else np.linspace(0, len(bev) - 1, args.max_scans).astype(int)
        scans += [bev.read(int(i)) for i in idx]
    iou = sweep(model, scans, sr)
    print(f"val IoU per class against the LiDAR labels ({len(scans)} scans of {', '.join(params.data.val)})")
    print(f"{'threshold':>10} " + " ".join(f"{c:>11}" for c in CLASSES))
    for thr, row in zip(GRID, iou, strict=True):
        print(f"{thr:>10.2f} " + " ".join(f"{v:>11.4f}" for v in row))
    best = GRID[np.nanargmax(iou, axis=0)]
    print("best " + ", ".join(f"{c} {b:.2f} ({np.nanmax(iou[:, k]):.4f})" for k, (c, b) in enumerate(
        zip(CLASSES, best, strict=True))))


if __name__ == "__main__":
    main()
