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


@cli_errors
def main(
    sequence: SequenceOpt,
    params: ParamsOpt = DEFAULT_PARAMS,
) -> None:
    """Label every lidar point with the segmenter named in label_lidar.segmenter."""
    import numpy as np
    from tqdm import tqdm

    from pipeline.io.sequence import open_sequence
    from pipeline.lidar.segmenters import ScanInput, get_segmenter
    from pipeline.lidar.taxonomy import class_lut, to_classes
    from pipeline.store import atomic_store, write_dense, write_ragged

    setup_logging()
    p = load_params(params)
    cfg = p.label_lidar
    seq = open_sequence(p.data.sequence_dir(sequence), p.data.dataset)
    t_us, finite, ground, _ = open_ground(p.data.store("ground", sequence), seq.lidar_times_us)
    seg = get_segmenter(cfg.segmenter, getattr(cfg, cfg.segmenter, None))
    lut = class_lut(seg.taxonomy, getattr(cfg.class_map, seg.taxonomy))
    source, labels = [], []
    for i in tqdm(range(len(t_us)), desc=f"label_lidar {sequence} ({cfg.segmenter})", unit="scan"):
        fin = finite[i]
        scan = ScanInput(points=seq.lidar(i), finite=fin, ground=ground[i], t_us=int(t_us[i]), sequence_root=seq.root)
        ids = np.asarray(seg(scan), dtype=np.int32)
        ids[~fin] = 0
        lab = to_classes(ids, lut)
        lab[~fin] = 0
        source.append(ids)
        labels.append(lab.astype(np.uint8))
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
    save_resolved(out, data=p.data, label_lidar=cfg)


if __name__ == "__main__":
    typer.run(main)
