"""Purpose-made validation drives for localization (docs/localization.md): drives shaped like the test drives
(1250 m, at least two left and two right turns, one street driven twice) but with seeds no drive of
``simulate.sequences`` uses, in the same city, sensors and map. They are neither trained on nor reported:
``bench/localization_map_models.py --raw-dir OUT --sequences ...`` chooses or diagnoses on them.

Each drive is written to ``<out>/<name>``, with the city's ``map.osm`` beside them, in the Boreas layout.

    PYTHONPATH=$PWD python bench/sim_localization_drives.py --out /tmp/locdrives            # rain and clear
    PYTHONPATH=$PWD python bench/sim_localization_drives.py --out /tmp/locdrives --drives rain:101
    PYTHONPATH=$PWD python bench/sim_localization_drives.py --out /tmp/locdrives --drives rain:141:1.2   # traffic 1.2

A drive is ``weather:seed[:traffic_density[:vegetation_density]]`` (both 1.0 when left out); the test drives'
own densities are in ``simulate.sequences`` (the rain test drive: traffic 1.2).
"""

from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import stages  # noqa: E402,F401  the stages' CPU code paths, pinned before numpy loads (stages/cpu_pins.py)

DEFAULT = "rain:101,clear:102"  # weather:seed
NAMES = ("boreas-2024-06-09-10-00", "boreas-2024-06-10-14-00", "boreas-2024-06-11-09-30", "boreas-2024-06-12-16-15")


def _one(args: tuple[str, dict, dict, str]) -> str:
    from pipeline.config.sim import SimSequenceParams, SimulateParams
    from pipeline.sim.dataset import simulate_sequence

    _, cfg, seq, out = args
    return str(simulate_sequence(SimulateParams(**cfg), SimSequenceParams(**seq), out, progress=False))


def parse_drives(spec: str) -> list[dict]:
    """``weather:seed[:traffic_density[:vegetation_density]],...`` -> one dict per drive (densities 1.0 if left out)."""
    drives = []
    for d in (d for d in spec.split(",") if d):
        parts = d.split(":")
        if not 2 <= len(parts) <= 4:
            raise SystemExit(f"sim_localization_drives: {d!r} is not weather:seed[:traffic[:vegetation]]")
        weather, seed, traffic, vegetation = (*parts, "1.0", "1.0")[:4]
        try:
            drives.append({"weather": weather, "seed": int(seed), "traffic_density": float(traffic),
                           "vegetation_density": float(vegetation)})
        except ValueError as e:
            raise SystemExit(f"sim_localization_drives: {d!r}: {e}") from None
    return drives


def main(argv: list[str] | None = None) -> list[str]:
    from pipeline.config.sim import SimSequenceParams
    from pipeline.sim.dataset import city
    from pipeline.sim.osm import write_osm
    from pipeline.sim.profiles import resolve
    from stages.common import load_params

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--drives", default=DEFAULT,
                    help="weather:seed[:traffic_density[:vegetation_density]],... (at most four)")
    ap.add_argument("--length-m", type=float, default=1250.0)
    args = ap.parse_args(argv)
    p = load_params(args.params)
    cfg = resolve(p.simulate)
    used = {s.seed for s in cfg.sequences}
    drives = parse_drives(args.drives)
    if len(drives) > len(NAMES):
        raise SystemExit(f"sim_localization_drives: at most {len(NAMES)} drives")
    seqs = []
    for name, drive in zip(NAMES, drives, strict=False):
        if drive["seed"] in used:
            raise SystemExit(f"sim_localization_drives: seed {drive['seed']} is a drive of simulate.sequences")
        if name in p.data.sequences:
            raise SystemExit(f"sim_localization_drives: {name} is a pipeline sequence")
        seqs.append(SimSequenceParams(name=name, route_length_m=args.length_m, **drive,
                                      min_left_turns=2, min_right_turns=2, repeat_street=True))
    args.out.mkdir(parents=True, exist_ok=True)
    write_osm(args.out / "map.osm", city(cfg.world_seed, cfg.world_size_m), cfg.world_seed, cfg.osm)
    jobs = [(s.name, cfg.model_dump(), s.model_dump(), str(args.out)) for s in seqs]
    with ProcessPoolExecutor(max_workers=min(2, len(jobs))) as pool:
        paths = list(pool.map(_one, jobs))
    for s, path in zip(seqs, paths, strict=True):
        print(f"{s.name} ({s.weather}, seed {s.seed}, {s.route_length_m:g} m, traffic {s.traffic_density:g}, "
              f"vegetation {s.vegetation_density:g}): wrote {path}", flush=True)
    return paths


if __name__ == "__main__":
    main()
