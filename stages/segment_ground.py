"""radseg segment-ground: Patchwork++ ground flags and the radar-FOV filter for every lidar scan of a sequence.

Writes ``<work_dir>/ground/<sequence>.zarr``: ``t_us`` [L] int64 and ragged per-scan bool arrays
``finite``, ``ground``, ``in_radar_fov`` aligned with the raw ``.bin`` point order.
"""

from __future__ import annotations

import logging

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, SequenceOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.segment_ground")


_W: dict = {}  # the sequence's inputs and its one Patchwork++ instance (set by _init, used by _one)


def _init(params_path: str, sequence: str) -> None:
    from pipeline.errors import DataFormatError
    from pipeline.io.sequence import open_sequence
    from pipeline.lidar.ground import GroundConfig, GroundSegmenter

    p = load_params(params_path)
    cfg = p.segment_ground
    seq = open_sequence(p.data.sequence_dir(sequence), p.data.dataset)
    if len(seq.lidar_times_us) == 0:
        raise DataFormatError(seq.root, "sequence has no lidar scans to segment")
    max_range_m = cfg.fov.max_range_m
    if max_range_m is None:
        radar = seq.radar(0)
        max_range_m = radar.num_bins * radar.resolution_m
    _W.update(cfg=cfg, seq=seq, T_radar_lidar=seq.T_radar_lidar(), max_range_m=max_range_m,
              ground_seg=GroundSegmenter(GroundConfig(**cfg.patchwork.model_dump())))


def _one(i: int):
    """(finite, ground, in radar FOV) flags of scan i."""
    from pipeline.lidar.fov import in_radar_fov
    from pipeline.lidar.ground import finite_mask

    w = _W
    pts = w["seq"].lidar(i)
    fin = finite_mask(pts)
    half_vfov = w["cfg"].fov.half_vfov_deg if w["cfg"].fov.enabled else 90.0  # ablation: every elevation is inside
    return fin, w["ground_seg"](pts, fin), in_radar_fov(pts, w["T_radar_lidar"], half_vfov, w["max_range_m"]) & fin


@cli_errors
def main(
    sequence: SequenceOpt,
    params: ParamsOpt = DEFAULT_PARAMS,
) -> None:
    """Flag ground points (Patchwork++) and points outside the radar's field of view."""
    import numpy as np
    from tqdm import tqdm

    from pipeline.store import atomic_store, write_dense, write_ragged

    setup_logging()
    p = load_params(params)
    cfg = p.segment_ground
    _init(str(params), sequence)  # checks the inputs
    seq, max_range_m = _W["seq"], _W["max_range_m"]
    # one process, scans in order: Patchwork++ adapts its elevation and flatness thresholds from scan to scan, so
    # a scan's flags depend on every scan before it; split over worker processes, they depended on which worker
    # happened to take which chunk (three runs gave three results). Sequential costs ~5 s per sequence.
    results = [_one(i) for i in tqdm(range(len(seq.lidar_times_us)), desc=f"segment_ground {sequence}", unit="scan")]
    finite, ground, fov = ([r[k] for r in results] for k in range(3))
    dropped = int(sum((~f).sum() for f in finite))
    total = sum(len(f) for f in finite)
    log.info("%s: %d scans, %d points, %d non-finite points dropped, %.1f %% ground, %.1f %% in radar FOV "
             "(+-%.1f deg, %.1f m)", sequence, len(finite), total, dropped, 100 * sum(g.sum() for g in ground) / max(total, 1),
             100 * sum(f.sum() for f in fov) / max(total, 1), cfg.fov.half_vfov_deg, max_range_m)
    out = p.data.store("ground", sequence)
    with atomic_store(out) as g:
        write_dense(g, "t_us", np.asarray(seq.lidar_times_us, dtype=np.int64))
        write_ragged(g, "finite", finite)
        write_ragged(g, "ground", ground)
        write_ragged(g, "in_radar_fov", fov)
        g.attrs["non_finite_points_dropped"] = dropped
        g.attrs["radar_max_range_m"] = float(max_range_m)
    save_resolved(out, sequence, data=p.data, segment_ground=cfg)


if __name__ == "__main__":
    typer.run(main)
