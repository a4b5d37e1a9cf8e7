"""How good the ``simulated`` LiDAR segmenter is, raw and after refinement, on the validation split.

Runs the segmenter of ``label_lidar.simulated`` (its rates as in the params file) on every ``--every``-th
LiDAR scan of the ``data.val`` sequences (default every 10th: refinement is the slow part), refines the
labels with ``refine_labels`` through the library (as ``evaluate_labels`` and ``bench/tune_refine.py``
do), and prints the per-class point IoU inside the radar FOV (``segment_ground``'s in-FOV non-ground
points, as ``evaluate_labels`` counts them), raw and refined, both confusion matrices (rows truth,
columns predicted), and the raw error rate per range band. Needs ``segment_ground`` of the val drive.
Run from the project folder:

    python bench/sim_segmenter_quality.py [--params params.yaml] [--every 10] [--max-scans 0]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from tuning import labelled_lidar_scans, val_split  # noqa: E402

from pipeline.lidar.metrics import confusion, format_confusion, iou_from_confusion  # noqa: E402
from pipeline.lidar.refine import refine  # noqa: E402
from pipeline.lidar.segmenters import ScanInput, get_segmenter  # noqa: E402
from pipeline.lidar.taxonomy import CLASSES, class_lut, to_classes  # noqa: E402
from stages.common import load_params  # noqa: E402
from stages.refine_labels import refine_config  # noqa: E402

RANGE_BANDS_M = (0.0, 10.0, 20.0, 40.0, 80.0, np.inf)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--every", type=int, default=10, help="use every n-th scan")
    ap.add_argument("--max-scans", type=int, default=0, help="at most this many scans per sequence (0: all)")
    args = ap.parse_args(argv)
    p = load_params(args.params)
    seqs = val_split(p, "sim_segmenter_quality")
    seg = get_segmenter("simulated", p.label_lidar.simulated)
    lut = class_lut(seg.taxonomy, p.label_lidar.class_map.semantickitti)
    rcfg = refine_config(p.refine_labels)
    cm_raw = np.zeros((4, 4), np.int64)
    cm_ref = np.zeros((4, 4), np.int64)
    band_err = np.zeros((len(RANGE_BANDS_M) - 1, 2), np.int64)  # [band, (wrong, all)] raw, object points
    n, t_seg, t_ref = 0, 0.0, 0.0
    for _name, seq, i, fin, gnd, keep, nonground, gt in labelled_lidar_scans(p, seqs, args.every, args.max_scans,
                                                                           "sim_segmenter_quality"):
        pts = seq.lidar(i)
        t0 = time.perf_counter()
        lab = to_classes(seg(ScanInput(pts, fin, gnd, int(seq.lidar_times_us[i]), seq.root)), lut)
        lab[~fin] = 0
        t1 = time.perf_counter()
        ref, _ = refine(pts[:, :3], lab, rcfg, mask=keep if p.refine_labels.scope == "fov" else nonground)
        t_seg, t_ref = t_seg + t1 - t0, t_ref + time.perf_counter() - t1
        cm_raw += confusion(lab[keep], gt[keep])
        cm_ref += confusion(ref[keep], gt[keep])
        r = np.linalg.norm(pts[:, :2], axis=1)
        band = np.digitize(r, RANGE_BANDS_M[1:-1])
        obj = nonground & (gt > 0)
        band_err[:, 0] += np.bincount(band[obj & (lab != gt)], minlength=len(band_err))
        band_err[:, 1] += np.bincount(band[obj], minlength=len(band_err))
        n += 1
    raw_iou, ref_iou = iou_from_confusion(cm_raw), iou_from_confusion(cm_ref)
    print(f"validation split {seqs}: {n} scans (every {args.every}-th scan), {int(cm_raw.sum())} in-FOV non-ground "
          f"points; segmenter {t_seg / max(n, 1) * 1e3:.0f} ms/scan, refinement {t_ref / max(n, 1) * 1e3:.0f} ms/scan")
    print("IoU per class        " + "  ".join(f"{c:>10}" for c in CLASSES))
    print("  raw                " + "  ".join(f"{v:10.3f}" for v in raw_iou))
    print("  refined            " + "  ".join(f"{v:10.3f}" for v in ref_iou))
    print("raw confusion (rows truth, columns predicted):\n" + format_confusion(cm_raw))
    print("refined confusion (rows truth, columns predicted):\n" + format_confusion(cm_ref))
    print("raw error rate of non-ground object points (truth not noise, all of the scan) by range:")
    for k in range(len(band_err)):
        lo, hi = RANGE_BANDS_M[k], RANGE_BANDS_M[k + 1]
        w, a = band_err[k]
        print(f"  {lo:4.0f}-{hi:<4.0f} m  {w / max(a, 1):6.3f}  ({a} points)")
    return {"raw_iou": raw_iou, "refined_iou": ref_iou, "raw_confusion": cm_raw, "refined_confusion": cm_ref,
            "scans": n}


if __name__ == "__main__":
    main()
