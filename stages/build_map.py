"""radseg build_map: a sequence's OpenStreetMap buildings -> wall segments for localization (DVC foreach stage).

Reads the map file ``build_map.osm`` (``{raw_dir}`` and ``{sequence}`` filled in; the synthetic world
has one ``<raw_dir>/map.osm`` for every drive, ``fetch_map`` writes ``<raw_dir>/<sequence>/map.osm``).
Writes ``<build_map.out_dir>/<sequence>.npz`` (``pipeline.localization.walls.WallMap``) and
``<build_map.out_dir>/<sequence>/`` with ``summary.json`` (walls, buildings, party walls dropped) and
``config.json``. Never reads poses.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, SequenceOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.build_map")


@cli_errors
def main(sequence: SequenceOpt, params: ParamsOpt = DEFAULT_PARAMS) -> None:
    """Turn the sequence's .osm buildings into wall segments with outward normals (party walls dropped)."""
    from pipeline.atomic import write_text_atomic
    from pipeline.localization.map import build_wall_map

    setup_logging()
    cfg = load_params(params)
    p = cfg.build_map
    osm = p.osm_path(cfg.data.raw_dir, sequence)
    t0 = time.perf_counter()
    walls, summary = build_wall_map(osm, p.crs, p.party_wall_tol_m, p.party_wall_angle_deg, p.min_wall_m, p.inner_rings)
    seconds = time.perf_counter() - t0
    aux = Path(p.out_dir) / sequence
    info = {"sequence": sequence, "osm": str(osm), "crs": p.crs, **summary.as_dict(),
            "bounds_m": [round(b, 3) for b in walls.bounds]}
    write_text_atomic(aux / "summary.json", json.dumps(info, indent=2) + "\n")
    save_resolved(aux, sequence, data=cfg.data, build_map=p)
    walls.save(p.walls_path(sequence))
    log.info("%s: %d walls of %d buildings from %s (%d party walls cut, %.1f m; %d short pieces dropped) in %.2f s",
             sequence, summary.walls, summary.buildings, osm, summary.party_walls, summary.party_wall_length_m,
             summary.short_walls_dropped, seconds)


if __name__ == "__main__":
    typer.run(main)
