"""A sequence's :class:`SequenceRenderer`: its radar/LiDAR INS poses and the refined labels store."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.config.radar import RenderBevParams
from pipeline.errors import DataFormatError
from pipeline.io.radar_png import RadarScan
from pipeline.radarseg import CLASSES
from pipeline.radarseg.bev import PolarGrid, PoseTrack, SequenceRenderer
from pipeline.store import Ragged, open_store


def range_footprint_bins(halfwidth_m: float | dict[str, float], bin_size_m: float) -> int | tuple[int, ...]:
    """``render_bev.label_range_halfwidth_m`` (or ``label_range_behind_m``) in pooled bins: one count, or one per
    class in channel order."""
    if isinstance(halfwidth_m, dict):
        return tuple(int(round(halfwidth_m[c] / bin_size_m)) for c in CLASSES)
    return int(round(halfwidth_m / bin_size_m))


def open_renderer(seq, labels_path: Path, cfg: RenderBevParams) -> tuple[SequenceRenderer, RadarScan]:
    """The renderer of ``seq`` (a :class:`pipeline.io.sequence.Sequence`) from the ``refine_labels``
    store at ``labels_path``, and the sequence's first radar scan (it sets the polar grid).

    Raises :class:`DataFormatError` naming the store or file when labels and LiDAR scans disagree.
    """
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
        footprint_bins=range_footprint_bins(cfg.label_range_halfwidth_m, grid.bin_size_m),
        behind_bins=range_footprint_bins(cfg.label_range_behind_m, grid.bin_size_m),
        accumulate_us=int(cfg.accumulate_static_ms * 1000),
        vote=cfg.static_vote,
        vote_us=int(cfg.vote_window_ms * 1000),
        vote_cell_m=cfg.vote_cell_m,
        doppler_beta_s=cfg.doppler_beta_s,
    )
    return renderer, first
