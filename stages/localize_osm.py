"""radseg localize_osm: localization of one test sequence against the OSM wall map, for its variants.

One DVC stage per test sequence runs every ``localization.variants`` (``--variant`` picks some, for a quick
look); each variant's outputs are its own files. Variants that read the same features (peaks of the raw
radar, or of the building radar) run in one process that decodes each scan and finds its peaks once;
the groups run in ``compute.workers`` processes.

Reads the wall map ``<build_map.out_dir>/<seq>.npz`` (``build_map``), the odometry
``<localization.odometry_dir>/<odometry variant>/<seq>.txt``, the radar scans (peak features) or
the masked radar of ``<data.work_dir>/radar_seg/<seq>.zarr`` (semantic features), and the
**first row only** of ``applanix/radar_poses.csv`` (the initial pose). Each peak keeps its azimuth's time, so
``localization.deskew`` can move it to the scan's time (the sweep's motion, the Doppler shift). Writes, under
``<localization.out_dir>/<variant>/``: ``<seq>.tum`` (t_s, radar position and orientation in the
map frame: UTM easting/northing/altitude), ``<seq>.txt`` (Boreas odometry format) and ``<seq>/``
with ``log.csv`` (one row per scan) and ``config.json``. Nothing is written when an input is bad.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, SequenceOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.localize_osm")


def feature_source(seq, variant, cfg, work_dir: Path, sequence: str):
    """``features(i, flip)`` for the variant: peaks of the raw radar, or of the building-only radar."""
    from pipeline.localization.features import peak_points

    masked = None
    if variant.features == "semantic":
        from pipeline.io.radar_seg import MaskedRadar

        masked = MaskedRadar(work_dir / "radar_seg" / f"{sequence}.zarr", cfg.semantic_source)
    times = seq.radar_times_us

    def features(i: int, flip: float):
        scan = seq.radar(i)
        power = scan.power if masked is None else masked.power(int(times[i]), scan.power.shape)
        power = power * scan.valid[:, None]
        pts, _, row = peak_points(power, scan.azimuth_rad, scan.resolution_m, cfg.peaks, flip, with_rows=True)
        return pts, (scan.azimuth_t_us[row] - scan.t_us) * 1e-6  # each point's time after the scan's (deskew)

    return features


@cli_errors
def main(
    sequence: SequenceOpt,
    variant: Annotated[list[str] | None, typer.Option(
        help="a name in localization.definitions (repeat for several); default: every localization.variants")] = None,
    params: ParamsOpt = DEFAULT_PARAMS,
) -> None:
    """Localize one sequence against its OSM wall map with each variant; write trajectories and per-scan logs."""
    from pipeline.errors import ConfigError

    setup_logging()
    cfg = load_params(params)
    p = cfg.localization
    names = [variant] if isinstance(variant, str) else list(variant or p.variants)
    unknown = [v for v in names if v not in p.definitions]
    if unknown:
        raise ConfigError(f"{params}: localization variant(s) {unknown} not defined (known: {sorted(p.definitions)})")
    if not names:
        raise ConfigError(f"{params}: localization.variants is empty: nothing to localize")
    inputs = {name: _inputs(cfg, sequence, name) for name in names}  # all checked before the first variant writes
    groups = feature_groups(p, names)
    workers = min(cfg.compute.resolved(), len(groups))
    if workers <= 1:
        with one_blas_thread():
            for group in groups:
                _localize_group(cfg, sequence, group, inputs)
        return
    del inputs  # each worker process opens its variants' inputs itself
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:  # one feature group per process
        list(pool.map(_localize_worker, [str(params)] * len(groups), [sequence] * len(groups), groups))


class SharedFeatures:
    """``features(i, flip)`` of one feature source, computed once per scan for all the variants that read it
    (each call returns its own copy: the localizer keeps the points in its scan stack)."""

    def __init__(self, source):
        self.source, self.cache = source, {}

    def __call__(self, i: int, flip: float):
        if (i, flip) not in self.cache:
            self.cache[(i, flip)] = self.source(i, flip)
        pts, dt = self.cache[(i, flip)]
        return pts.copy(), dt.copy()


def feature_groups(p, names: list[str]) -> list[list[str]]:
    """``names`` grouped by the features they read (peaks of the raw radar, of the building radar, none),
    heaviest groups first: a group's scans are decoded and their peaks found once for all its variants."""
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(p.definitions[name].features, []).append(name)
    return sorted(groups.values(), key=lambda g: (p.definitions[g[0]].features == "none", -len(g)))


def one_blas_thread():
    """A context in which numpy's BLAS runs one thread. The filter's matrices (pose, offset and up to ~150
    building states) are too small to gain from threads, and with the variants in parallel processes the
    threads only oversubscribe the cores (one drive, building memory 200: 14 scans/s against 20); one thread
    also gives the same arithmetic on every machine, whatever its core count."""
    import numpy  # noqa: F401  (loads the BLAS first: a fresh worker process has none for the limit to find)
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def _localize_worker(params_path: str, sequence: str, names: list[str]) -> None:
    setup_logging()
    with one_blas_thread():
        _localize_group(load_params(params_path), sequence, names)


def _localize_group(cfg, sequence: str, names: list[str], inputs: dict | None = None) -> None:
    """Localize with each variant of ``names`` (one feature kind), the features of each scan computed once."""
    p = cfg.localization
    features = None
    for name in names:
        var = p.definitions[name]
        got = inputs[name] if inputs is not None else _inputs(cfg, sequence, name)
        if var.features != "none" and features is None:
            features = SharedFeatures(feature_source(got[0], var, p, Path(cfg.data.work_dir), sequence))
        _localize_one(cfg, sequence, name, got, features)


def _inputs(cfg, sequence: str, variant: str):
    """Open and check one variant's inputs (map, odometry, first pose, coverage)."""
    import numpy as np

    from pipeline.io.sequence import open_sequence
    from pipeline.localization.inputs import check_coverage, load_odometry, read_first_pose
    from pipeline.localization.localizer import odometry_planar, planar_from_radar
    from pipeline.localization.walls import WallMap
    from pipeline.odometry import se2

    p = cfg.localization
    var = p.definitions[variant]
    seq = open_sequence(cfg.data.sequence_dir(sequence), cfg.data.dataset)
    times = np.asarray(seq.radar_times_us, np.int64)
    map_path = cfg.build_map.walls_path(sequence)
    walls = WallMap.load(map_path)
    odom_path = Path(p.odometry_dir) / var.odometry / f"{sequence}.txt"
    T_odom = load_odometry(odom_path, times)
    _, T0 = read_first_pose(seq.root / "applanix" / "radar_poses.csv")
    # the map must cover the dead-reckoned trajectory (what the filter starts from)
    x0, flip, _ = planar_from_radar(T0)
    odo = odometry_planar(T_odom, flip)
    dead = np.array([se2.compose(x0, se2.between(odo[0], o)) for o in odo])
    check_coverage(walls, dead[:, :2], p.map_margin_m, map_path)
    return seq, times, walls, T_odom, T0


def _localize_one(cfg, sequence: str, variant: str, inputs=None, features=None) -> None:
    """Localize with one variant; ``inputs`` is what ``_inputs`` returned for it (opened here when None),
    ``features`` its ``feature_source`` (made here when None; shared by the variants of one feature kind)."""
    import time

    from pipeline.atomic import write_text_atomic
    from pipeline.io.odometry_format import write_boreas_odometry, write_tum
    from pipeline.localization.localizer import localize, log_rows

    p = cfg.localization
    var = p.definitions[variant]
    seq, times, walls, T_odom, T0 = inputs if inputs is not None else _inputs(cfg, sequence, variant)
    feats = None
    if var.features != "none":
        feats = features or feature_source(seq, var, p, Path(cfg.data.work_dir), sequence)

    t0 = time.perf_counter()
    T, logs = localize(walls, p, var, T0, times, T_odom, feats)
    dt = time.perf_counter() - t0
    reg = sum(r.registered for r in logs)
    rej = sum(r.rejected for r in logs)
    log.info("%s %s: %d scans in %.1f s (%.1f scans/s), %d registered, %d rejected, %d on odometry only",
             sequence, variant, len(logs), dt, len(logs) / max(dt, 1e-9), reg, rej, sum(r.odometry_only for r in logs))
    if var.continuity:
        changed = [r.continuity_changed for r in logs]
        log.info("%s %s: continuity changed %d associations in %d of %d scans, and weighed down %d whose side "
                 "contradicted their wall's track", sequence, variant, sum(changed), sum(c > 0 for c in changed),
                 len(logs), sum(r.continuity_down for r in logs))
    fp = p.filter.for_variant(var)
    if fp.offset_init_sigma_m > 0 and var.features != "none" and logs:
        log.info("%s %s: the map's offset estimated at (%+.2f, %+.2f) m (easting, northing) at the last scan",
                 sequence, variant, logs[-1].offset_x_m, logs[-1].offset_y_m)
    if fp.building_sigma_m > 0 and var.features != "none" and logs:
        n = [r.building_states for r in logs]
        log.info("%s %s: buildings' own shifts as filter states: %.1f per scan on average, at most %d", sequence,
                 variant, sum(n) / len(n), max(n))
        if fp.building_store:
            log.info("%s %s: buildings given back their stored shift: %d times", sequence, variant,
                     sum(r.buildings_restored for r in logs))

    out = Path(p.out_dir) / variant
    aux = out / sequence
    write_text_atomic(aux / "log.csv", log_rows(logs))
    save_resolved(aux, sequence, data=cfg.data, localization=p)
    write_boreas_odometry(out / f"{sequence}.txt", times, T)
    write_tum(out / f"{sequence}.tum", times, T)


if __name__ == "__main__":
    typer.run(main)
