"""Bench: the render_bev and segment_radar *stages* end to end (PNG read, compute, zarr writes), in scans/s,
at the params.yaml defaults (targets: render_bev >= 50, segment_radar >= 12 full scans/s on 2 cores), segment_radar
for each ``--precision`` (float32, the default, and bfloat16).

By default on the tests' moving world at Boreas size (400 azimuths x 3360 raw bins), written to a temporary
folder; ``--sequence NAME`` times the stages on a real sequence of ``data/raw`` instead (its labels from
``data/work/labels``), writing to a temporary work folder. segment_radar uses an untrained model of the
default architecture (speed does not depend on the weights).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.radarseg.train import save_model  # noqa: E402
from pipeline.radarseg.unet import RadarUNet, UNetSpec  # noqa: E402
from stages import render_bev, segment_radar  # noqa: E402
from tests.radarseg_world import write_world  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sequence", help="time the stages on this real sequence (data/raw/<sequence>)")
    ap.add_argument("--scans", type=int, default=48, help="scans of the synthetic moving world")
    ap.add_argument("--precision", nargs="+", default=["float32", "bfloat16"],
                    help="segment_radar.precision values to time (float32 is the default)")
    ap.add_argument("--workers", nargs="+", type=int, default=[0],
                    help="compute.workers values to time segment_radar with (0: every core); several print the scaling")
    args = ap.parse_args()
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        work = d / "work"
        if args.sequence:
            seq = args.sequence
            raw = ROOT / params["data"]["raw_dir"]
            (work / "labels").mkdir(parents=True)
            (work / "labels" / f"{seq}.zarr").symlink_to(ROOT / params["data"]["work_dir"] / "labels" / f"{seq}.zarr")
        else:
            seq, raw = "bench", d / "raw"
            write_world(raw / seq, work / "labels" / f"{seq}.zarr", radar_scans=args.scans, azimuths=400, bins=3360)
        params["data"].update(raw_dir=str(raw), work_dir=str(work), sequences=[seq], train=[seq], val=[], test=[])
        if not args.sequence:
            params["render_bev"]["max_range_m"] = 80.0
        pfile = d / "params.yaml"
        pfile.write_text(yaml.safe_dump(params))
        n = len(list((raw / seq / "radar").glob("*.png")))

        t0 = time.perf_counter()
        render_bev.main(sequence=seq, params_path=pfile)
        dt = time.perf_counter() - t0
        pool = params["render_bev"]["range_pool"]
        print(f"render_bev stage: {n / dt:.1f} scans/s ({n} scans of {seq}, pool {pool}, with PNG read + zarr write)")

        tp = params["train"]
        spec = UNetSpec(tp["width"], tp["depth"])
        mdir = d / "model"
        mdir.mkdir()
        save_model(mdir / "model.pt", RadarUNet(spec), spec, {"range_pool": pool, "window_bins": tp["window_bins"]})
        sp = params["segment_radar"]
        cores = os.cpu_count() or 1
        for precision in args.precision:
            rates = {}
            for w in args.workers:
                sp["precision"] = precision
                params["compute"]["workers"] = w
                pfile.write_text(yaml.safe_dump(params))
                t0 = time.perf_counter()
                segment_radar.main(sequence=seq, params_path=pfile, model_dir=mdir)
                rates[w] = n / (time.perf_counter() - t0)
                who = f"all cores ({cores} workers)" if w == 0 else f"{w} worker{'s' if w > 1 else ''}"
                print(f"segment_radar stage, {precision}, {who}: {rates[w]:.1f} full scans/s ({n} scans, width "
                      f"{spec.width}, depth {spec.depth}, window {sp['window_bins']}, overlap {sp['overlap']}, with PNG "
                      "read + 3 masked images + zarr write)", flush=True)
            if len(rates) > 1:
                lo, hi = min(rates, key=lambda w: w or cores), max(rates, key=lambda w: w or cores)
                print(f"segment_radar, {precision}: {lo or cores} -> {hi or cores} workers speed-up "
                      f"x{rates[hi] / rates[lo]:.2f}")
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
