"""How the localization variants fare on synthetic OSM maps of different quality, on the validation split.

The map is the one input of localization the radar never sees: ``simulate.osm`` draws its flaws (a constant
shift, a per-building jitter, roof traces of off-nadir imagery, missing and invented buildings). This script
writes the city's ``map.osm`` once per map model (the params' ``simulate.osm`` with the overrides of
``--model``), builds its walls and runs ``localize_osm`` with every ``localization.variants`` entry on each
``data.val`` drive, with the inputs (``segment_radar``, ``run_odometry``) made once into a temporary folder,
as ``bench/tune_localization.py`` does. It prints, per model, the mean displacement of the map's outlines
from their buildings and each variant's mean 2-D position error against the INS (and with the drive's
constant offset removed), plus each map variant against ``hong``. Nothing under ``data/`` is written. With the
default ``--split val`` neither the training nor the test drives are touched; ``--split test`` runs the same on
the test drives to report (how often a variant loses the map), never to choose a setting or a map model.

``--draws N`` draws each model's map N times (seeds ``world_seed + 1000 k``, k = 0 the default map) and
adds, per variant, the mean over the draws and how many drives lost the map: a maximum error over
``--lost-m`` (10 m, beyond the default map's 90th-percentile outline displacement of 6 m).

    python bench/localization_map_models.py                                   # the default models below
    python bench/localization_map_models.py --model roofs=roof_traced:0.5 --model none=roof_traced:0
    python bench/localization_map_models.py --model "default=" --draws 8      # how often a variant loses the map
    python bench/localization_map_models.py --model "default=" --draws 8 --split test   # the same, reported on
                                                                                # the test drives (choose nothing)
    python bench/localization_map_models.py --model "default=" --draws 8 --raw-dir /tmp/locdrives \
        --sequences boreas-2024-06-09-10-00,boreas-2024-06-10-14-00   # purpose-made validation drives
                                                                      # (bench/sim_localization_drives.py)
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

from tune_localization import add_drive_args, draw_seed, drive_errors, drives_of, inputs_of, make_inputs, map_draw  # noqa: E402
from tuning import quiet_stages  # noqa: E402

from stages.common import load_params  # noqa: E402

MODELS = {  # name -> simulate.osm overrides
    "no roof traces (stop-24 map)": {"roof_traced": 0.0},
    "no roof traces, no offset": {"roof_traced": 0.0, "offset_m": 0.0},
    "no roof traces, jitter 0.6 m": {"roof_traced": 0.0, "building_sigma_m": 0.6},
    "no roof traces, jitter 1.0 m": {"roof_traced": 0.0, "building_sigma_m": 1.0},
    "roof traces 50 % (default)": {},
    "roof traces 100 %": {"roof_traced": 1.0},
}


def _model(text: str) -> tuple[str, dict]:
    name, _, body = text.partition("=")
    over = {}
    for item in filter(None, body.split(",")):
        key, _, value = item.partition(":")
        over[key] = float(value)
    return name, over


def displacement_m(world, seed: int, cfg) -> float:
    """Mean distance (m) of each mapped outline's centroid from its building's (missing ones left out; the
    simplification barely moves a centroid)."""
    from pipeline.sim.osm import flawed_footprints

    fps = flawed_footprints(world, seed, cfg.model_copy(update={"invented": 0.0}))
    true = np.array([b.footprint.centroid.coords[0] for b in world.buildings])
    got = np.array([fp.centroid.coords[0] for fp in fps])
    d = np.linalg.norm(got[:, None] - true[None], axis=2)
    return float(d.min(axis=1).mean())


def main(argv: list[str] | None = None) -> dict:
    from pipeline.sim.dataset import city
    from stages.build_map import main as build_map
    from stages.localize_osm import main as localize_osm

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--model-dir", type=Path, default=ROOT / "data/models/unet")
    ap.add_argument("--model", action="append", default=[], metavar="NAME=KEY:VALUE,..",
                    help="a map model: simulate.osm overrides (repeat; default: the models in this file)")
    ap.add_argument("--draws", type=int, default=1, help="maps drawn per model (seeds world_seed + 1000 k)")
    ap.add_argument("--split", choices=["val", "test"], default="val",
                    help="val: choose on it; test: report only (no setting may be chosen from these figures)")
    add_drive_args(ap)
    ap.add_argument("--lost-m", type=float, default=10.0, help="a drive whose maximum error exceeds this lost the map")
    args = ap.parse_args(argv)
    p = load_params(args.params)
    if args.split == "test" and args.raw_dir is None:
        seqs = list(p.data.test)
    else:
        p, seqs = drives_of(p, args, "localization_map_models")
    models = dict(_model(m) for m in args.model) if args.model else MODELS
    variants = list(p.localization.variants)
    odometries, segment = inputs_of(p, variants)
    base = yaml.safe_load(Path(args.params).read_text())
    world = city(p.simulate.world_seed, p.simulate.world_size_m)
    results: dict = {}
    with tempfile.TemporaryDirectory() as d:
        q = make_inputs(base, p, seqs, d, odometries, args.model_dir if segment else None)
        split = "validation" if args.split == "val" else "test (report only)"
        print(f"{split} split {seqs}; mean 2-D position error m / with the drive's constant offset removed",
              flush=True)
        for k, (name, over) in enumerate(models.items()):
            cfg = p.simulate.osm.model_copy(update=over)
            summary: dict[str, list] = {v: [] for v in variants}
            for draw in range(args.draws):
                seed = draw_seed(p, draw)
                tag = f"{k}_{draw}"
                osm = map_draw(Path(d) / f"map{tag}.osm", world, p, draw, cfg)
                r = yaml.safe_load(yaml.safe_dump(q))
                r["build_map"].update(osm=str(osm), out_dir=f"{d}/map{tag}")
                r["localization"]["out_dir"] = out = f"{d}/loc{tag}"
                mfile = Path(d) / f"params{tag}.yaml"
                mfile.write_text(yaml.safe_dump(r))
                disp = displacement_m(world, seed, cfg)
                label = name if args.draws == 1 else f"{name}, draw {draw}"
                print(f"{label} {over}: outlines {disp:.2f} m from their buildings on average", flush=True)
                for s in seqs:
                    with quiet_stages(f"build_map / localize_osm on {s} ({label})"):
                        build_map(sequence=s, params=mfile)
                        localize_osm(sequence=s, variant=variants, params=mfile)
                    row = {v: drive_errors(p, s, Path(out) / v / f"{s}.txt") for v in variants}
                    results[(name, draw, s)] = row
                    for v, e in row.items():
                        summary[v].append(e)
                    hong = row["hong"].mean_error_m if "hong" in row else np.nan
                    print(f"  {s}: " + "  ".join(
                        f"{v} {e.mean_error_m:.3f} / {e.offset_removed_mean_m:.3f}"
                        + (f" ({100 * (e.mean_error_m / hong - 1):+.1f} %)" if v not in ("hong", "odometry_only")
                           else "") for v, e in row.items()), flush=True)
            if args.draws > 1:
                print(f"{name}: over {args.draws} draws x {len(seqs)} drives, mean error m (lost the map: max error "
                      f"> {args.lost_m:g} m)", flush=True)
                for v, es in summary.items():
                    lost = sum(e.max_error_m > args.lost_m for e in es)
                    print(f"  {v}: {np.mean([e.mean_error_m for e in es]):.3f} m, median over drives "
                          f"{np.median([e.mean_error_m for e in es]):.3f} m, lost {lost} of {len(es)}", flush=True)
    return results


if __name__ == "__main__":
    main()
