"""Which mask errors cost semantic odometry: CFEAR-3 (+ gyro) on building-only radar under masks of known quality.

Issue 13 asks why a model with a higher IoU gave a semantic odometry that gained less. This diagnostic
runs the ``only_building_imu`` odometry (CFEAR-3 with the gyro prior, params.yaml settings) on the
validation drives with the radar masked by:

- ``network``: the U-Net's building mask as ``segment_radar`` writes it (run here on the drive, into a
  temporary folder, at ``segment_radar.mask_threshold``);
- ``truth``: the synthetic world's radar ground truth (``groundtruth/radar``, building bit): a perfect
  segmenter. Diagnostic only: no stage reads it;
- ``truth, inside LiDAR range`` / ``network, inside LiDAR range``: the same with every bin beyond
  ``render_bev.max_range_m`` removed (what the far range contributes);
- ``network without its false positives`` (network AND truth) and ``network without its misses``
  (network OR truth): which kind of error costs drift;
- ``truth, edges widened``: the truth dilated by one azimuth and one pooled range cell each way (masks
  whose edges spill onto the side lobes and the clutter beside a wall);
- ``network without true vehicles``: the network's mask less every truly vehicle bin; ``network without its
  own vehicles``: less every bin the network itself calls vehicle (at the same threshold): a fix real data
  can use;
- ``truth, building or vegetation`` / ``truth, all but vehicles``: perfect masks that keep more than buildings
  (all static structure; everything but vehicles, as ``vehicle_removed`` would with a perfect segmenter);
- ``raw radar``: no mask at all (the ``imu`` variant).

For each it prints the mask's building IoU against the truth (raw bins, whole range), the share of
the scan's k strongest returns it keeps, and the KITTI translational drift (%) as ``evaluate_odometry``
computes it. ``--no-gyro`` runs ``only_building`` instead (no gyro prior: the rotation comes from the
registration alone). Only ``data.val`` drives (or ``--drives``); never the test drives.

    PYTHONPATH=$PWD python bench/diag_masks.py [--drives SEQ ...] [--max-scans N] [--no-gyro]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from tune_mask_threshold import drift_pct  # noqa: E402
from tuning import quiet_stages  # noqa: E402

from pipeline.radarseg.segment import dilate_range  # noqa: E402
from stages.common import load_params  # noqa: E402

VEHICLE_BIT, VEGETATION_BIT, BUILDING_BIT = 1, 2, 4  # the groundtruth/radar bitmask

MASKS = ["raw radar", "network", "truth", "network, inside LiDAR range", "truth, inside LiDAR range",
         "network without its false positives", "network without its misses", "truth, edges widened",
         "network without true vehicles", "network without its own vehicles", "truth, building or vegetation",
         "truth, all but vehicles"]


def dilate(mask: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """Binary dilation of [A, R] ``mask`` by ``rows`` azimuths (circularly) and ``cols`` range bins."""
    out = mask.copy()
    for d in range(1, rows + 1):
        out |= np.roll(mask, d, 0) | np.roll(mask, -d, 0)
    return dilate_range(out, cols)


def masks_of(net: np.ndarray, truth: np.ndarray, inside: np.ndarray, pool: int, bits: np.ndarray,
             net_vehicle: np.ndarray) -> dict:
    """Every mask of MASKS for one scan ([A, R] bool each); ``bits`` the ground-truth bitmask [A, R],
    ``net_vehicle`` the bins the network calls vehicle."""
    vehicle, vegetation = (bits & VEHICLE_BIT) > 0, (bits & VEGETATION_BIT) > 0
    return {
        "raw radar": np.ones_like(truth),
        "network": net,
        "truth": truth,
        "network, inside LiDAR range": net & inside,
        "truth, inside LiDAR range": truth & inside,
        "network without its false positives": net & truth,
        "network without its misses": net | truth,
        "truth, edges widened": dilate(truth, 1, pool),
        "network without true vehicles": net & ~vehicle,
        "network without its own vehicles": net & ~net_vehicle,
        "truth, building or vegetation": truth | vegetation,
        "truth, all but vehicles": ~vehicle,
    }


def main(argv: list[str] | None = None) -> dict:
    import zarr
    from PIL import Image

    from pipeline.io.odometry_format import write_boreas_odometry
    from pipeline.io.radar_seg import MaskedRadar
    from pipeline.io.sequence import open_sequence
    from pipeline.odometry.cfear import CfearOdometry
    from pipeline.odometry.gyro import gyro_priors
    from pipeline.odometry.kstrongest import kstrongest_indices, min_bin_for
    from pipeline.radarseg.bev import unpool_range
    from stages.run_odometry import cfear_config
    from stages.segment_radar import main as segment_radar

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--model-dir", type=Path, default=ROOT / "data/models/unet")
    ap.add_argument("--drives", nargs="+", help="drives to use (default: data.val)")
    ap.add_argument("--max-scans", type=int, default=0, help="first N scans of each drive (0: all)")
    ap.add_argument("--masks", nargs="+", choices=MASKS, metavar="MASK", help=f"only these masks (default: all of {MASKS})")
    ap.add_argument("--no-gyro", action="store_true", help="the only_building variant: CFEAR-3 without the gyro prior")
    args = ap.parse_args(argv)
    p = load_params(args.params)
    drives = args.drives or list(p.data.val)
    if not drives:
        sys.exit("data.val is empty: pass --drives")
    bad = [d for d in drives if d in p.data.test]
    if bad:
        sys.exit(f"{bad} are test drives: they report, they do not diagnose")
    raw_dir = Path(p.data.raw_dir).resolve()
    cfg = cfear_config(p.odometry)
    o = p.odometry
    ev = p.evaluate_odometry
    masks = [m for m in MASKS if m in (args.masks or MASKS)]
    results: dict[str, dict[str, list]] = {m: {"iou": [], "kept": [], "drift": []} for m in masks}
    with tempfile.TemporaryDirectory() as d:
        base = yaml.safe_load(Path(args.params).read_text())
        base["data"].update(raw_dir=str(raw_dir), work_dir=f"{d}/work")
        pfile = Path(d) / "params.yaml"
        pfile.write_text(yaml.safe_dump(base))
        for s in drives:
            print(f"{s}: segment_radar, then odometry on {len(masks)} masks in lock-step ...", file=sys.stderr,
                  flush=True)
            with quiet_stages(f"segment_radar on {s}"):
                segment_radar(sequence=s, params_path=pfile, model_dir=args.model_dir)
            store = Path(d) / "work" / "radar_seg" / f"{s}.zarr"
            net_masked = MaskedRadar(store, "only_building")
            g = zarr.open_group(str(store), mode="r")
            pool = int(g.attrs["range_pool"])
            classes, thr = list(g.attrs["classes"]), float(g.attrs["mask_threshold"])

            def net_bins(i: int, shape: tuple[int, int], cls: str = "building", g=g, thr=thr, pool=pool,
                         classes=classes) -> np.ndarray:
                """[A, R] bool: bins the network calls ``cls`` (probability stored as round(p * 255))."""
                return unpool_range(np.asarray(g["prob"][i, classes.index(cls)]) >= thr * 255.0, pool, shape[1])
            seq = open_sequence(raw_dir / s, p.data.dataset)
            times = seq.radar_times_us
            n = len(times) if not args.max_scans else min(args.max_scans, len(times))
            priors = gyro_priors(seq.imu(), seq.T_radar_lidar(), seq.T_applanix_lidar(), times,
                                 estimate_bias_from_start=o.gyro_bias_from_start, min_still_s=o.gyro_min_still_s,
                                 bias_prior_rps=o.gyro_bias_prior_rps)[:n]
            odos = {m: CfearOdometry(cfg) for m in masks}  # in lock-step: each scan decoded once
            poses: dict[str, list] = {m: [] for m in masks}
            inter = {m: 0 for m in masks}
            union = {m: 0 for m in masks}
            kept = {m: [] for m in masks}
            for i in range(n):
                scan = seq.radar(i)
                power = scan.power
                truth_png = raw_dir / s / "groundtruth" / "radar" / f"{int(times[i])}.png"
                bits = np.asarray(Image.open(truth_png))
                truth = (bits & BUILDING_BIT) > 0
                # where the radar has power, the stored masked image says exactly which bins the network kept;
                # where it has none, the mask (which matters for the IoU only) comes from the stored probability
                net = (net_masked.power(int(times[i]), power.shape) > 0) | ((power == 0) & net_bins(i, power.shape))
                r_m = (np.arange(power.shape[1]) + 0.5) * scan.resolution_m
                inside = np.broadcast_to(r_m < p.render_bev.max_range_m, power.shape)
                rows, cols = kstrongest_indices(power, cfg.k, cfg.z_min, min_bin_for(cfg.min_range_m, scan.resolution_m))
                every = masks_of(net, truth, inside, pool, bits, net_bins(i, power.shape, "vehicle"))
                prior = float(priors[i]) if np.isfinite(priors[i]) and not args.no_gyro else None
                for m in masks:
                    mask = every[m]
                    inter[m] += int(np.count_nonzero(mask & truth))
                    union[m] += int(np.count_nonzero(mask | truth))
                    kept[m].append(float(mask[rows, cols].mean()) if len(rows) else float("nan"))
                    poses[m].append(odos[m].step(dataclasses.replace(scan, power=power * mask), prior))
            for m in masks:
                out = Path(d) / "odom" / m.replace(" ", "_").replace(",", "") / f"{s}.txt"
                write_boreas_odometry(out, np.asarray(times[:n], np.int64), np.asarray(poses[m]))
                v, kind = drift_pct(raw_dir, p.data.dataset, s, out, ev.step, ev.planar)
                results[m]["iou"].append(inter[m] / max(union[m], 1))
                results[m]["kept"].append(float(np.nanmean(kept[m])))
                results[m]["drift"].append(v)
    variant = "only_building odometry (CFEAR-3, no gyro)" if args.no_gyro else "only_building_imu odometry (CFEAR-3 + gyro prior)"
    print(f"drives: {', '.join(drives)}; {variant} on building-masked radar")
    print(f"{'mask':40s} {'building IoU':>12s} {'k-strongest kept':>17s} {'drift %':>9s}   (per drive)")
    for m in masks:
        r = results[m]
        print(f"{m:40s} {np.mean(r['iou']):12.3f} {np.mean(r['kept']):17.3f} {np.mean(r['drift']):9.4f}   "
              + ", ".join(f"{v:.4f}" for v in r["drift"]))
    return results


if __name__ == "__main__":
    main()
