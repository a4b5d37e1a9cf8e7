"""Bench: how well the rendered LiDAR supervision matches the radar ground truth, per class, for a grid of
``render_bev`` settings (static-class accumulation window x range footprint), on real sequences of ``data/``.

Needs a finished ``refine_labels`` (``data/work/labels``) and the synthetic world's radar ground truth. It scores
what ``evaluate_segmentation`` calls ``labels_vs_gt``: IoU of the label channels vs ``groundtruth/radar`` inside the
supervision mask, at raw range resolution. It also prints the labelled share of the mask (label density) and the
render speed. Ground truth is used here to *choose* the defaults, on the validation split (``data.val``, the
default of ``--sequence``), never by a stage.

    python bench/bev_label_quality.py --accumulate 0 250 500 --every 4
    python bench/bev_label_quality.py --doppler 0 0.049 --range-halfwidth 0.5 0.5/0.5/0.25
    python bench/bev_label_quality.py --accumulate 500 --vote-window 0 8000 --vote-cell 0.5 1 --range-behind 0 0/0.5/0

A range half-width (or the extra range behind) is one value for every class or ``vehicle/vegetation/building``
values (m). Besides IoU it prints each class's precision and recall against the truth.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.config import Params  # noqa: E402
from pipeline.io.groundtruth import read_radar_mask_png  # noqa: E402
from pipeline.io.sequence import open_sequence  # noqa: E402
from pipeline.radarseg import CLASSES  # noqa: E402
from pipeline.radarseg.bev import unpool_range  # noqa: E402
from pipeline.radarseg.evaluate import gt_channels  # noqa: E402
from pipeline.radarseg.metrics import IoUAccumulator  # noqa: E402
from pipeline.radarseg.render_sequence import open_renderer  # noqa: E402
from stages.common import load_params  # noqa: E402


def score(params: Params, sequence: str, every: int) -> tuple[np.ndarray, np.ndarray, float]:
    """([3, classes] IoU, precision, recall; labelled share of the mask per class; scans/s) of one sequence at
    ``params``."""
    seq = open_sequence(Path(params.data.raw_dir) / sequence, params.data.dataset)
    renderer, _ = open_renderer(seq, params.data.store("labels", sequence), params.render_bev)
    grid = renderer.grid
    acc = IoUAccumulator(len(CLASSES))
    share = np.zeros(len(CLASSES))
    n_mask = 0
    gt_dir = seq.root / "groundtruth" / "radar"
    elapsed = 0.0
    idx = range(0, len(seq.radar_times_us), every)
    for i in idx:
        scan = seq.radar(i)
        t0 = time.perf_counter()
        _, labels, mask = renderer.render(scan)
        elapsed += time.perf_counter() - t0
        gt = gt_channels(read_radar_mask_png(gt_dir / f"{int(scan.t_us)}.png"))
        R = gt.shape[2]
        m = unpool_range(mask.astype(bool), grid.range_pool, R)
        acc.add(unpool_range(labels.astype(bool), grid.range_pool, R), gt, m)
        share += labels.reshape(len(CLASSES), -1).sum(1)
        n_mask += int(mask.sum())
    pred = acc.union - acc.gt + acc.inter
    prf = np.stack([acc.iou(), acc.inter / np.maximum(pred, 1), acc.inter / np.maximum(acc.gt, 1)])
    return prf, share / max(n_mask, 1), len(idx) / elapsed


def _halfwidth(text: str) -> float | dict[str, float]:
    """``0.5`` (every class) or ``0.5/0.5/0.25`` (vehicle/vegetation/building), metres."""
    parts = [float(v) for v in text.split("/")]
    if len(parts) == 1:
        return parts[0]
    if len(parts) != len(CLASSES):
        raise argparse.ArgumentTypeError(f"{text!r}: one value or {len(CLASSES)} separated by '/'")
    return dict(zip(CLASSES, parts, strict=True))


def _fmt(hw: float | dict[str, float]) -> str:
    return f"{hw:.2f}" if not isinstance(hw, dict) else "/".join(f"{hw[c]:.2f}" for c in CLASSES)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sequence", nargs="+", default=None,
                    help="sequences of data/raw with groundtruth/radar (default: data.val)")
    ap.add_argument("--accumulate", nargs="+", type=float, default=[0.0, 250.0, 500.0, 1000.0],
                    help="render_bev.accumulate_static_ms values")
    ap.add_argument("--range-halfwidth", nargs="+", type=_halfwidth, default=None,
                    help="render_bev.label_range_halfwidth_m values: m, or vehicle/vegetation/building m "
                         "(default: params.yaml's)")
    ap.add_argument("--doppler", nargs="+", type=float, default=None,
                    help="render_bev.doppler_beta_s values (default: params.yaml's)")
    ap.add_argument("--azimuth-halfwidth", nargs="+", type=float, default=None,
                    help="render_bev.label_azimuth_halfwidth_deg values (default: params.yaml's)")
    ap.add_argument("--vote", nargs="+", type=int, default=None, help="render_bev.static_vote values (0/1)")
    ap.add_argument("--vote-window", nargs="+", type=float, default=None,
                    help="render_bev.vote_window_ms values (default: params.yaml's)")
    ap.add_argument("--vote-cell", nargs="+", type=float, default=None,
                    help="render_bev.vote_cell_m values (default: params.yaml's)")
    ap.add_argument("--range-behind", nargs="+", type=_halfwidth, default=None,
                    help="render_bev.label_range_behind_m values, like --range-halfwidth (default: params.yaml's)")
    ap.add_argument("--every", type=int, default=4, help="score every n-th radar scan")
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    args = ap.parse_args()
    base = load_params(args.params)
    args.sequence = args.sequence or base.data.val
    if not args.sequence:
        raise SystemExit(f"{args.params}: data.val is empty; name the sequences with --sequence")
    print(f"scored on {', '.join(args.sequence)} (every {args.every}th radar scan)")
    rhw = args.range_halfwidth or [base.render_bev.label_range_halfwidth_m]
    ahw = args.azimuth_halfwidth or [base.render_bev.label_azimuth_halfwidth_deg]
    votes = args.vote if args.vote is not None else [int(base.render_bev.static_vote)]
    dopplers = args.doppler if args.doppler is not None else [base.render_bev.doppler_beta_s]
    windows = args.vote_window if args.vote_window is not None else [base.render_bev.vote_window_ms]
    behinds = args.range_behind or [base.render_bev.label_range_behind_m]
    cells = args.vote_cell or [base.render_bev.vote_cell_m]
    head = (f"{'accumulate_ms':>13} {'range_hw_m':>14} {'behind_m':>14} {'az_hw_deg':>9} {'vote':>4} "
            f"{'window_ms':>9} {'cell_m':>6} {'beta_s':>6} | ")
    head += " ".join(f"{'IoU/P/R ' + c[:4]:>16}" for c in CLASSES) + " | "
    print(head + " ".join(f"{'share ' + c[:4]:>10}" for c in CLASSES) + " | scans/s")
    for acc_ms, hw, back, ah, vote, window, cell, beta in itertools.product(
        args.accumulate, rhw, behinds, ahw, votes, windows, cells, dopplers
    ):
        p = base.model_copy(deep=True)
        p.render_bev.vote_cell_m = cell
        p.render_bev.label_range_behind_m = back
        p.render_bev.vote_window_ms = window
        p.render_bev.accumulate_static_ms = acc_ms
        p.render_bev.label_range_halfwidth_m = hw
        p.render_bev.label_azimuth_halfwidth_deg = ah
        p.render_bev.static_vote = bool(vote)
        p.render_bev.doppler_beta_s = beta
        ious, shares, rates = [], [], []
        for s in args.sequence:
            iou, share, rate = score(p, s, args.every)
            ious.append(iou)
            shares.append(share)
            rates.append(rate)
        prf, share = np.mean(ious, 0), np.mean(shares, 0)
        print(f"{acc_ms:>13.0f} {_fmt(hw):>14} {_fmt(back):>14} {ah:>9.2f} {vote:>4d} {window:>9.0f} {cell:>6.2f} {beta:>6.3f} | "
              + " ".join(f"{prf[0, c]:>6.3f}/{prf[1, c]:.2f}/{prf[2, c]:.2f}" for c in range(len(CLASSES)))
              + " | " + " ".join(f"{v:>10.4f}" for v in share) + f" | {np.mean(rates):7.1f}", flush=True)


if __name__ == "__main__":
    main()
