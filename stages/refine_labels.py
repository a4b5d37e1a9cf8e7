"""radseg refine-labels: the paper's Algorithm 1 on every scan's raw labels.

Writes ``<work_dir>/labels/<sequence>.zarr``: ``t_us`` [L] int64, ragged ``label`` (uint8, 4-class)
and ``keep`` (bool = finite & ~ground & in_radar_fov), in the raw ``.bin`` point order.
"""

from __future__ import annotations

import logging

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, SequenceOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.refine_labels")


def refine_config(cfg):
    """pipeline.lidar.refine.RefineConfig from the refine_labels params section."""
    from pipeline.lidar.refine import RefineConfig
    from pipeline.lidar.taxonomy import CLASSES

    d = cfg.model_dump(exclude={"scope", "enabled"})
    d["aabb_relabel"] = tuple(CLASSES.index(c) for c in cfg.aabb_relabel)
    return RefineConfig(**d)


_W: dict = {}  # one worker's inputs (pipeline.parallel.map_scans)


def _init(params_path: str, sequence: str) -> None:
    import numpy as np

    from pipeline.errors import DataFormatError
    from pipeline.io.sequence import open_sequence
    from pipeline.store import Ragged, open_store
    from stages.label_lidar import open_ground

    p = load_params(params_path)
    seq = open_sequence(p.data.sequence_dir(sequence), p.data.dataset)
    t_us, finite, ground, fov = open_ground(p.data.store("ground", sequence), seq.lidar_times_us)
    raw_path = p.data.store("labels_raw", sequence)
    raw_store = open_store(raw_path)
    if not np.array_equal(np.asarray(raw_store["t_us"][:]), t_us):
        raise DataFormatError(raw_path, "scan times differ from ground.zarr; rerun label_lidar")
    _W.update(cfg=p.refine_labels, rcfg=refine_config(p.refine_labels), seq=seq, t_us=t_us, finite=finite,
              ground=ground, fov=fov, raw=Ragged(raw_store, "label"))


def _one(i: int):
    """(refined labels, keep mask, RefineStats) of scan i."""
    import numpy as np

    from pipeline.lidar.refine import RefineStats, refine

    w = _W
    pts = w["seq"].lidar(i)
    keep = w["finite"][i] & ~w["ground"][i] & w["fov"][i]
    scope = keep if w["cfg"].scope == "fov" else w["finite"][i] & ~w["ground"][i]
    if w["cfg"].enabled:
        lab, st = refine(pts[:, :3], w["raw"][i], w["rcfg"], mask=scope)
    else:  # ablation: no refinement
        lab, st = np.asarray(w["raw"][i]).copy(), RefineStats()
    return lab, keep, st


@cli_errors
def main(
    sequence: SequenceOpt,
    params: ParamsOpt = DEFAULT_PARAMS,
) -> None:
    """Repair vegetation/building confusions (AABB of vegetation clusters, then the SVD line/plane test)."""
    from pipeline.lidar.refine import RefineStats
    from pipeline.parallel import map_scans
    from pipeline.store import atomic_store, write_dense, write_ragged

    setup_logging()
    p = load_params(params)
    cfg = p.refine_labels
    _init(str(params), sequence)  # checks the inputs here, before any worker starts
    t_us = _W["t_us"]
    results = map_scans(_init, (str(params), sequence), _one, len(t_us), p.compute.resolved(),
                        f"refine_labels {sequence}")
    labels = [r[0] for r in results]
    keeps = [r[1] for r in results]
    total = RefineStats()
    for _, _, st in results:
        for k in vars(total):
            setattr(total, k, getattr(total, k) + getattr(st, k))
    log.info("%s: %d scans; %d boxes turned %d points into vegetation; %d of %d tested vegetation "
             "neighbourhoods were lines/planes, %d points turned building", sequence, len(labels), total.boxes,
             total.to_vegetation, total.structured, total.tested, total.to_building)
    out = p.data.store("labels", sequence)
    with atomic_store(out) as g:
        write_dense(g, "t_us", t_us)
        write_ragged(g, "label", labels)
        write_ragged(g, "keep", keeps)
    save_resolved(out, sequence, data=p.data, refine_labels=cfg)


if __name__ == "__main__":
    typer.run(main)
