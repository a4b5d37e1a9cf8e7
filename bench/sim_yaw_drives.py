"""Purpose-made drives for the yaw-error diagnosis (bench/diag_yaw.py, docs/odometry.md): one drive of
``simulate.sequences`` (default: the first training drive) re-simulated with one cause taken away.

- ``lane0``: the ego vehicle on the street's centre line (``DriveStyle.lane_offset_m`` 0, not a
  params key: patched here) instead of 1.75 m right of it.
- ``notrees``: the city without its trees (trunks and canopies; ``vegetation_density`` would not do:
  it thins the LiDAR's leaves only, the radar sees every canopy as a solid mass).
- ``nodoppler``: the radar's Doppler range shift off (``simulate.radar.doppler_beta_s`` 0).

Each is written to ``<out>/<variant>/<sequence>``, same seed, route, weather and sensors.

    PYTHONPATH=$PWD python bench/sim_yaw_drives.py --params params.yaml --out /tmp/yawdrives [--variants lane0]
"""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

VARIANTS = ("lane0", "notrees", "nodoppler")


def main(argv: list[str] | None = None) -> None:
    import dataclasses

    import pipeline.sim.dataset as dataset
    import pipeline.sim.writer as writer
    from pipeline.sim.dataset import simulate_sequence
    from pipeline.sim.trajectory import DriveStyle
    from stages.common import load_params

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--sequence", default="", help="a simulate.sequences name (default: data.train[0])")
    ap.add_argument("--variants", default=",".join(VARIANTS))
    args = ap.parse_args(argv)
    p = load_params(args.params)
    name = args.sequence or p.data.train[0]
    if name in p.data.test:
        raise SystemExit("sim_yaw_drives: never a test drive")
    (seq,) = [s for s in p.simulate.sequences if s.name == name]
    for v in [v for v in args.variants.split(",") if v]:
        cfg, s = p.simulate, seq
        if v == "nodoppler":
            cfg = cfg.model_copy(update={"radar": cfg.radar.model_copy(update={"doppler_beta_s": 0.0})})
        elif v not in ("lane0", "notrees"):
            raise SystemExit(f"unknown variant {v!r}; known: {', '.join(VARIANTS)}")
        plain, plain_city = writer.DriveStyle, dataset.city
        if v == "lane0":
            writer.DriveStyle = functools.partial(DriveStyle, lane_offset_m=0.0)
        if v == "notrees":
            dataset.city = lambda seed, size, c=plain_city: dataclasses.replace(c(seed, size), trees=[])
        dataset.city_parts.cache_clear()
        try:
            path = simulate_sequence(cfg, s, args.out / v, progress=False)
        finally:
            writer.DriveStyle, dataset.city = plain, plain_city
            dataset.city_parts.cache_clear()
        print(f"{v}: wrote {path}", flush=True)


if __name__ == "__main__":
    main()
