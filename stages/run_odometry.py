"""radseg run_odometry: CFEAR-3 radar odometry of one sequence for several variants in one process (DVC stage).

``--variants raw`` runs ``odometry.raw_variants`` (DVC stage ``run_odometry``), ``--variants semantic`` the
masked ``odometry.semantic_variants`` (``run_odometry_semantic``, after ``segment_radar``); a comma-separated
list names variants directly. The variants run in lock-step (``pipeline.odometry.lockstep``): each radar PNG
is decoded once per worker process, not once per variant; ``odometry.workers`` processes (0: every core)
each take a contiguous share of the variants. Results do not depend on the number of workers.

Reads the radar scans (and, for ``*_imu`` variants, ``applanix/imu.csv`` and the calibration; for
semantic variants ``<work_dir>/radar_seg/<seq>.zarr``). Never reads the ground-truth poses.
Writes, per variant, ``<out_dir>/<variant>/<seq>.txt`` (Boreas benchmark format) and ``<out_dir>/<variant>/<seq>/``
with ``<seq>.kitti``, ``<seq>.tum``, ``log.csv`` (one row per scan, degraded scans marked),
``kstrongest_mse.json`` (semantic variants) and ``config.json``, each file atomically.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, SequenceOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.run_odometry")


def cfear_config(p):  # p: pipeline.config.OdometryParams
    from pipeline.odometry.cfear import CfearConfig
    from pipeline.odometry.registration import RegistrationConfig

    reg = RegistrationConfig(
        cost=p.cost,
        loss=p.loss,
        loss_scale=p.loss_scale,
        radius_m=p.radius_m,
        radius_first_m=p.radius_first_m,
        max_normal_angle_deg=p.max_normal_angle_deg,
        max_rounds=p.max_rounds,
        iterations_per_round=p.iterations_per_round,
        prior_sigma_rad=p.gyro_sigma_rad,
    )
    return CfearConfig(
        k=p.k,
        z_min=p.z_min,
        min_range_m=p.min_range_m,
        resolution_m=p.resolution_m,
        min_points=p.min_points,
        max_condition=p.max_condition,
        keyframes=p.keyframes,
        keyframe_dist_m=p.keyframe_dist_m,
        keyframe_rot_deg=p.keyframe_rot_deg,
        motion_compensation=p.motion_compensation,
        compensation_passes=p.compensation_passes,
        max_speed_mps=p.max_speed_mps,
        max_yaw_rate_rps=p.max_yaw_rate_rps,
        max_accel_mps2=p.max_accel_mps2,
        saturated_row_fraction=p.saturated_row_fraction,
        saturated_scan_fraction=p.saturated_scan_fraction,
        gap_factor=p.gap_factor,
        min_surfels=p.min_surfels,
        gyro_prior=p.gyro_prior,
        registration=reg,
    )


def resolve_variants(spec: str, p) -> list[str]:  # p: pipeline.config.OdometryParams
    """Variant names of ``spec``: raw | semantic | all | a comma-separated list of names."""
    from pipeline.errors import ConfigError
    from pipeline.odometry.variants import parse_variant

    groups = {"raw": p.raw_variants, "semantic": p.semantic_variants, "all": p.raw_variants + p.semantic_variants}
    names = list(groups[spec]) if spec in groups else [n.strip() for n in spec.split(",") if n.strip()]
    try:
        for n in names:
            parse_variant(n)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    if not names or len(set(names)) != len(names):
        raise ConfigError(f"--variants {spec!r}: give raw, semantic, all or distinct variant names")
    return names


def worker_count(workers: int, jobs: int) -> int:
    """Processes to use: ``workers`` (0: the cores this process may run on), at most one per job."""
    import os

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(workers or cores, jobs))


def run_chunk(job: dict) -> dict:
    """Run a chunk of variants over one sequence (in this process or a worker); returns their results.

    ``job``: seq_dir, dataset, names, cfg (CfearConfig), priors ([S] or None), masked_path, progress.
    """
    from pipeline.io.sequence import open_sequence
    from pipeline.odometry.lockstep import run_variants
    from pipeline.odometry.variants import parse_variant

    seq = open_sequence(job["seq_dir"], job["dataset"])
    variants = [parse_variant(n) for n in job["names"]]
    readers = {}
    if any(v.semantic for v in variants):
        from pipeline.io.radar_seg import MaskedRadar

        readers = {s: MaskedRadar(job["masked_path"], s) for s in sorted({v.source for v in variants if v.semantic})}

    def masked_power(source, scan):
        return readers[source].power(scan.t_us, scan.power.shape)

    scans = (seq.radar(i) for i in range(len(seq.radar_times_us)))
    return run_variants(scans, variants, job["cfg"], job["priors"], masked_power, progress=job["progress"])


def run_all(jobs: list[dict], workers: int) -> dict:
    """Results of every job, in ``workers`` processes when more than one."""
    if workers <= 1 or len(jobs) <= 1:
        return {k: v for job in jobs for k, v in run_chunk(job).items()}
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        return {k: v for part in pool.map(run_chunk, jobs) for k, v in part.items()}


@cli_errors
def main(
    sequence: SequenceOpt,
    variants: Annotated[str, typer.Option(
        "--variants", "--variant",
        help="raw | semantic | all | comma-separated names (cfear3, imu, none_removed, vehicle_removed, only_building, "
             "<mask>_imu)")] = "all",
    params: ParamsOpt = DEFAULT_PARAMS,
) -> None:
    """Run CFEAR-3 odometry on one sequence for several variants and write each variant's trajectory."""
    import numpy as np

    from pipeline.errors import DataFormatError
    from pipeline.io.odometry_format import write_boreas_odometry, write_kitti, write_tum
    from pipeline.io.sequence import open_sequence
    from pipeline.odometry.lockstep import split_variants
    from pipeline.odometry.variants import parse_variant

    setup_logging()
    cfg = load_params(params)
    p = cfg.odometry
    names = resolve_variants(variants, p)
    parsed = [parse_variant(n) for n in names]
    seq_dir = cfg.data.sequence_dir(sequence)
    seq = open_sequence(seq_dir, cfg.data.dataset)
    times = seq.radar_times_us

    priors = None
    if any(v.imu for v in parsed):
        imu = seq.imu()
        if imu is None or not hasattr(seq, "T_applanix_lidar"):
            raise DataFormatError(
                seq.root / "applanix" / "imu.csv",
                f"variants {[v.name for v in parsed if v.imu]} need IMU data and calib/T_applanix_lidar.txt",
            )
        from pipeline.odometry.gyro import gyro_priors

        priors = gyro_priors(
            imu,
            seq.T_radar_lidar(),
            seq.T_applanix_lidar(),
            times,
            estimate_bias_from_start=p.gyro_bias_from_start,
            min_still_s=p.gyro_min_still_s,
            bias_prior_rps=p.gyro_bias_prior_rps,
        )

    masked_path = Path(cfg.data.work_dir) / "radar_seg" / f"{sequence}.zarr"
    if any(v.semantic for v in parsed):
        from pipeline.io.radar_seg import MaskedRadar

        for s in sorted({v.source for v in parsed if v.semantic}):
            MaskedRadar(masked_path, s)  # fail here, before any work, if the store lacks a variant
    n_workers = worker_count(p.workers, len(parsed))
    chunks = split_variants(parsed, n_workers)
    jobs = [dict(seq_dir=seq_dir, dataset=cfg.data.dataset, names=[v.name for v in c], cfg=cfear_config(p),
                 priors=priors, masked_path=masked_path, progress=k == 0) for k, c in enumerate(chunks)]
    log.info("%s: %d variants (%s) in %d process(es)", sequence, len(names), ", ".join(names), len(jobs))
    results = run_all(jobs, n_workers)

    from pipeline.atomic import write_text_atomic

    for v in parsed:
        res = results[v.name]
        steps, T, t_us = res.steps, res.T_world_radar, res.t_us
        log.info("%s %s: %d scans, %d degraded", sequence, v.name, len(steps), sum(s.degraded for s in steps))
        out_dir = Path(p.out_dir) / v.name
        aux = out_dir / sequence
        write_kitti(aux / f"{sequence}.kitti", T)
        write_tum(aux / f"{sequence}.tum", t_us, T)
        # wall-clock timings stay out of the outputs (byte-identical reruns); bench/ measures speed
        fields = [f.name for f in dataclasses.fields(steps[0]) if not f.name.endswith("_s")] if steps else []
        rows = [",".join(fields)] + [",".join(str(getattr(s, f)).replace(",", ";") for f in fields) for s in steps]
        write_text_atomic(aux / "log.csv", "\n".join(rows) + "\n")
        if v.semantic:
            mse = res.kstrongest_mse
            write_text_atomic(
                aux / "kstrongest_mse.json",
                json.dumps({"kstrongest_mse": float(np.mean(mse)) if mse else float("nan"), "scans": len(mse)},
                           indent=2) + "\n",
            )
        save_resolved(aux, sequence, data=cfg.data, odometry=p)
        write_boreas_odometry(out_dir / f"{sequence}.txt", t_us, T)


if __name__ == "__main__":
    typer.run(main)
