"""radseg render_bev --sequence SEQ: polar BEV supervision (labels + mask + pooled power) -> bev.zarr."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, cli_errors, load_params, save_resolved

log = logging.getLogger(__name__)


@cli_errors
def main(
    sequence: Annotated[str, typer.Option(help="sequence name (a folder under data.raw_dir)")],
    params_path: Annotated[Path, typer.Option("--params", help="params file")] = DEFAULT_PARAMS,
) -> None:
    """Project each sequence's refined LiDAR labels into every radar scan's polar grid."""
    from tqdm import tqdm

    from pipeline.errors import DataFormatError
    from pipeline.io.sequence import open_sequence
    from pipeline.radarseg.data import create_bev_arrays
    from pipeline.radarseg.pipelining import BatchWriter, prefetch
    from pipeline.radarseg.render_sequence import open_renderer
    from pipeline.store import atomic_store

    params = load_params(params_path)
    cfg = params.render_bev
    seq = open_sequence(Path(params.data.raw_dir) / sequence, params.data.dataset)
    renderer, first = open_renderer(seq, params.data.store("labels", sequence), cfg)
    grid = renderer.grid
    t_us = seq.radar_times_us
    unsupervised = 0
    out = params.data.store("bev", sequence)
    scans = prefetch(lambda i: first if i == 0 else seq.radar(i), len(t_us))
    with atomic_store(out) as g:
        arr = create_bev_arrays(g, t_us, first.num_azimuths, grid, level=cfg.compress_level)
        with BatchWriter(arr, batch=16) as writer:
            for i, scan in enumerate(tqdm(scans, total=len(t_us), desc=f"render_bev {sequence}", unit="scan")):
                if scan.power.shape != first.power.shape:
                    raise DataFormatError(
                        getattr(seq, "radar_path", lambda k: seq.root)(i),
                        f"radar scan shape {scan.power.shape} differs from the first scan's "
                        f"{first.power.shape}",
                    )
                power, labels, mask = renderer.render(scan)
                unsupervised += int(not mask.any())
                writer.add(i, {"power": power, "labels": labels, "mask": mask})
    if unsupervised:
        log.warning(
            "%s: %d of %d radar scans have no LiDAR scan within %.0f ms (unsupervised)",
            sequence,
            unsupervised,
            len(t_us),
            cfg.max_gap_ms,
        )
    save_resolved(out, sequence, data=params.data, render_bev=cfg)  # bev.zarr/config.json


if __name__ == "__main__":
    typer.run(main)
