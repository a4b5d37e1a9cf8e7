"""How much two trained models' building masks agree, inside LiDAR range and beyond it.

Part of the issue-13 diagnosis in ``docs/odometry.md`` ("Without the gyro"): the semantic odometry without
the gyro takes its yaw from far walls, beyond the LiDAR's supervision. This bench runs each model over the
validation drives' pooled radar (``render_bev`` stores) as ``segment_radar`` does (window, overlap,
precision) and compares the first model's building mask (probability >= ``segment_radar.mask_threshold``)
with each other model's, on the bins CFEAR-3 can use (power >= ``odometry.z_min``), separately inside and
beyond ``render_bev.max_range_m``. Only ``data.val`` (never the test drives).

    python bench/diag_mask_agreement.py data/models/unet /tmp/unet_seed1 [--every 4]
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
from pipeline.radarseg.sliding import predict_scan  # noqa: E402
from pipeline.radarseg.train import load_model  # noqa: E402
from pipeline.radarseg.unet import FrozenInference  # noqa: E402
from stages.common import load_params  # noqa: E402


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("models", nargs="+", type=Path, help="model folders (with model.pt); the first is the reference")
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--every", type=int, default=4, help="every N-th validation scan")
    args = ap.parse_args(argv)
    if len(args.models) < 2:
        ap.error("give at least two models")
    import torch

    p = load_params(args.params)
    if not p.data.val:
        sys.exit("data.val is empty: this bench compares models on the validation drives only")
    sr = p.segment_radar
    torch.set_num_threads(sr.threads or 2)
    models = [FrozenInference(load_model(m / "model.pt")[0], sr.precision) for m in args.models]
    b = CLASSES.index("building")
    thr = sr.mask_threshold if sr.mask_threshold is not None else sr.threshold
    inter: dict[tuple[int, str], int] = {}
    union: dict[tuple[int, str], int] = {}
    for s in p.data.val:
        bev = open_bev(p.data.store("bev", s))
        inside = bev.grid.range_m() < p.render_bev.max_range_m
        for i in range(0, len(bev), args.every):
            power, _, _ = bev.read(i)
            strong = power >= p.odometry.z_min
            masks = [predict_scan(m, power, window=sr.window_bins, overlap=sr.overlap, batch=sr.batch)[b] >= thr
                     for m in models]
            for j in range(1, len(masks)):
                for region, sel in (("inside", inside), ("beyond", ~inside)):
                    a, c = masks[0] & strong & sel[None], masks[j] & strong & sel[None]
                    k = (j, region)
                    inter[k] = inter.get(k, 0) + int(np.count_nonzero(a & c))
                    union[k] = union.get(k, 0) + int(np.count_nonzero(a | c))
    print(f"drives {', '.join(p.data.val)} (every {args.every}th scan); building mask >= {thr}, bins >= z_min "
          f"{p.odometry.z_min}; IoU with {args.models[0]}")
    print(f"{'model':40s} {'inside LiDAR range':>19s} {'beyond':>8s}")
    out = {}
    for j in range(1, len(models)):
        iou = {r: inter[(j, r)] / max(union[(j, r)], 1) for r in ("inside", "beyond")}
        out[str(args.models[j])] = iou
        print(f"{str(args.models[j]):40s} {iou['inside']:19.3f} {iou['beyond']:8.3f}")
    return out


if __name__ == "__main__":
    main()
