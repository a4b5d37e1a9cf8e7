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
    import numpy as np
    from tqdm import tqdm

    from pipeline.errors import DataFormatError
    from pipeline.io.sequence import open_sequence
    from pipeline.radarseg.bev import PolarGrid, PoseTrack, SequenceRenderer
    from pipeline.radarseg.data import create_bev_arrays
    from pipeline.radarseg.pipelining import BatchWriter, prefetch
    from pipeline.store import Ragged, atomic_store, open_store

    params = load_params(params_path)
    cfg = params.render_bev
    seq = open_sequence(Path(params.data.raw_dir) / sequence, params.data.dataset)
    labels_path = params.data.store("labels", sequence)
    lab = open_store(labels_path)
    if "t_us" not in lab:
        raise DataFormatError(labels_path, "labels store has no t_us array (written by refine_labels)")
    lab_t = np.asarray(lab["t_us"][:], dtype=np.int64)
    label, keep = Ragged(lab, "label"), Ragged(lab, "keep")
    if not len(label) == len(keep) == len(lab_t):
        raise DataFormatError(
            labels_path, f"t_us has {len(lab_t)} scans but label {len(label)} and keep {len(keep)}"
        )
    if len(lab_t) > 1 and np.any(np.diff(lab_t) <= 0):
        raise DataFormatError(labels_path, "t_us is not strictly increasing")
    lidar_index = {int(t): i for i, t in enumerate(seq.lidar_times_us)}
    unknown = [int(t) for t in lab_t if int(t) not in lidar_index]
    if unknown:
        raise DataFormatError(
            labels_path, f"{len(unknown)} labelled scan time(s) have no lidar/<t_us>.bin, first {unknown[0]}"
        )

    # one read of each ragged array (a few MB) instead of two zarr reads per LiDAR scan
    label_all, keep_all = label.all(), keep.all()
    if label.offsets[-1] != keep.offsets[-1] or not np.array_equal(label.offsets, keep.offsets):
        raise DataFormatError(labels_path, "label and keep have different per-scan point counts")
    offsets = label.offsets

    def read_labels(j: int):
        lj, kj = label_all[offsets[j] : offsets[j + 1]], keep_all[offsets[j] : offsets[j + 1]]
        if lj.shape != kj.shape:
            raise DataFormatError(
                labels_path, f"scan {lab_t[j]}: label has {lj.shape} entries, keep {kj.shape}"
            )
        return lj.astype(np.uint8), kj.astype(bool)

    def read_lidar(t_us: int):
        pts = seq.lidar(lidar_index[t_us])
        j = int(np.searchsorted(lab_t, t_us))
        n_lab = int(offsets[j + 1] - offsets[j])
        if len(pts) != n_lab:
            raise DataFormatError(
                labels_path, f"scan {t_us}: {n_lab} labels but the .bin has {len(pts)} points"
            )
        return pts

    rp, lp = seq.radar_poses(), seq.lidar_poses()
    if rp is None or lp is None:
        raise DataFormatError(seq.root / "applanix", "render_bev needs radar_poses.csv and lidar_poses.csv")
    first = seq.radar(0)
    grid = PolarGrid(
        num_bins_raw=first.num_bins,
        resolution_m=first.resolution_m,
        range_pool=cfg.range_pool,
        min_range_m=cfg.min_range_m,
        max_range_m=cfg.max_range_m,
    )
    renderer = SequenceRenderer(
        grid,
        PoseTrack(rp.t_us, rp.T_enu_sensor(), cfg.time_quantum_us),
        PoseTrack(lp.t_us, lp.T_enu_sensor(), cfg.time_quantum_us),
        lab_t,
        read_labels,
        read_lidar,
        max_gap_us=int(cfg.max_gap_ms * 1000),
        footprint_rows=int(round(cfg.label_azimuth_halfwidth_deg / (360.0 / first.num_azimuths))),
        footprint_bins=int(round(cfg.label_range_halfwidth_m / grid.bin_size_m)),
    )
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
    save_resolved(out, data=params.data, render_bev=cfg)  # bev.zarr/config.json


if __name__ == "__main__":
    typer.run(main)
