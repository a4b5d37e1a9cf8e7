"""radseg label-lidar: per-point source-taxonomy ids from the chosen segmenter, mapped to the four classes.

Writes ``<work_dir>/labels_raw/<sequence>.zarr``: ``t_us`` [L] int64, ragged ``source_id`` (int32)
and ``label`` (uint8: 0 noise, 1 vehicle, 2 vegetation, 3 building), in the raw ``.bin`` point order.
"""

from __future__ import annotations

import logging
from pathlib import Path

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, SequenceOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.label_lidar")


def open_ground(path: Path, lidar_times_us):
    """(t_us, finite, ground, in_radar_fov) of ``ground.zarr``, checked against the sequence's lidar times."""
    import numpy as np

    from pipeline.errors import DataFormatError
    from pipeline.store import Ragged, open_store

    g = open_store(path)
    t_us = np.asarray(g["t_us"][:], dtype=np.int64)
    if not np.array_equal(t_us, np.asarray(lidar_times_us)):
        raise DataFormatError(path, f"its {len(t_us)} scan times differ from the sequence's "
                              f"{len(lidar_times_us)} lidar files; rerun segment_ground")
    return t_us, Ragged(g, "finite"), Ragged(g, "ground"), Ragged(g, "in_radar_fov")


_W: dict = {}  # one worker's inputs (pipeline.parallel.map_scans)


def _init(params_path: str, sequence: str) -> None:
    from pipeline.io.sequence import open_sequence
    from pipeline.lidar.segmenters import get_segmenter
    from pipeline.lidar.taxonomy import class_lut

    p = load_params(params_path)
    cfg = p.label_lidar
    seq = open_sequence(p.data.sequence_dir(sequence), p.data.dataset)
    t_us, finite, ground, _ = open_ground(p.data.store("ground", sequence), seq.lidar_times_us)
    seg = get_segmenter(cfg.segmenter, getattr(cfg, cfg.segmenter, None))
    _W.update(seq=seq, t_us=t_us, finite=finite, ground=ground, seg=seg,
              lut=class_lut(seg.taxonomy, getattr(cfg.class_map, seg.taxonomy)))


def _one(i: int):
    """(source-taxonomy ids int32, 4-class labels uint8) of scan i."""
    import numpy as np

    from pipeline.lidar.segmenters import ScanInput
    from pipeline.lidar.taxonomy import to_classes

    w = _W
    fin = w["finite"][i]
    scan = ScanInput(points=w["seq"].lidar(i), finite=fin, ground=w["ground"][i], t_us=int(w["t_us"][i]),
                     sequence_root=w["seq"].root)
    ids = np.asarray(w["seg"](scan), dtype=np.int32)
    ids[~fin] = 0
    lab = to_classes(ids, w["lut"])
    lab[~fin] = 0
    return ids, lab.astype(np.uint8)


@cli_errors
def main(
    sequence: SequenceOpt,
    params: ParamsOpt = DEFAULT_PARAMS,
) -> None:
    """Label every lidar point with the segmenter named in label_lidar.segmenter."""
    import numpy as np

    from pipeline.parallel import map_scans
    from pipeline.store import atomic_store, write_dense, write_ragged

    setup_logging()
    p = load_params(params)
    cfg = p.label_lidar
    _init(str(params), sequence)  # checks the inputs here, before any worker starts
    t_us, seg = _W["t_us"], _W["seg"]
    # a torchscript network uses every core itself: one process
    workers = 1 if cfg.segmenter == "torchscript" else p.compute.resolved()
    results = map_scans(_init, (str(params), sequence), _one, len(t_us), workers,
                        f"label_lidar {sequence} ({cfg.segmenter})")
    source, labels = [r[0] for r in results], [r[1] for r in results]
    counts = np.bincount(np.concatenate(labels), minlength=4) if labels else np.zeros(4, int)
    log.info("%s: %d scans labelled by %s; class counts noise/vehicle/vegetation/building = %s",
             sequence, len(labels), cfg.segmenter, counts.tolist())
    out = p.data.store("labels_raw", sequence)
    with atomic_store(out) as g:
        write_dense(g, "t_us", t_us)
        write_ragged(g, "source_id", source)
        write_ragged(g, "label", labels)
        g.attrs["segmenter"] = cfg.segmenter
        g.attrs["taxonomy"] = seg.taxonomy
    save_resolved(out, sequence, data=p.data, label_lidar=cfg)


if __name__ == "__main__":
    typer.run(main)
