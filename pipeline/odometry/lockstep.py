"""Several odometry variants of one sequence in lock-step: each scan is decoded once and fed to all of them.

A variant (``pipeline.odometry.variants``) runs CFEAR-3 on the raw radar or on a masked copy of it
(``source``), with or without the gyro prior. Variants are independent: :func:`run_variants` keeps one
``CfearOdometry`` per variant, reads each source's power and selects its k strongest returns once per scan
(shared by ``<mask>`` and ``<mask>_imu``) and, for the masked sources, the k-strongest MSE against the raw
scan once per scan.
Each variant's result is exactly what a run of that variant alone gives.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from pipeline.io.radar_png import RadarScan
from pipeline.odometry.cfear import CfearConfig, CfearOdometry, ScanSelection, StepInfo, select_returns
from pipeline.odometry.kstrongest import kstrongest_image, min_bin_for
from pipeline.odometry.variants import Variant

MaskedPower = Callable[[str, RadarScan], np.ndarray]  # (source, raw scan) -> [A, R] uint8 masked power


@dataclass
class VariantResult:
    """One variant over a sequence: ``t_us`` [S] int64, ``T_world_radar`` [S, 4, 4], the per-scan log and,
    for a masked source, the per-scan k-strongest MSE against the raw scan (empty for the raw radar)."""

    t_us: np.ndarray
    T_world_radar: np.ndarray
    steps: list[StepInfo]
    kstrongest_mse: list[float]


def kstrongest_mse(raw_kept: np.ndarray, masked: np.ndarray, cfg: CfearConfig, resolution_m: float) -> float:
    """Mean squared difference between ``raw_kept`` (k-strongest image of the raw scan) and that of ``masked``.

    In integers: every square and partial sum is an integer below 2**53, so this equals the float64 mean exactly.
    The reference of :func:`kstrongest_mse_of`, which ``run_variants`` uses.
    """
    b = kstrongest_image(masked, cfg.k, cfg.z_min, min_bin_for(cfg.min_range_m, resolution_m))
    d = raw_kept.astype(np.int32) - b
    return float(np.square(d).sum(dtype=np.int64) / d.size)


def kstrongest_mse_of(raw: np.ndarray, raw_sel: ScanSelection, masked: np.ndarray, masked_sel: ScanSelection) -> float:
    """:func:`kstrongest_mse` from the two selections, without building either image: the squared differences
    sum to sum(raw^2) + sum(masked^2) - 2 sum(raw * masked) over the kept bins (the product only where both
    kept a bin), in int64, divided by the image size as there: the same float."""
    width = raw.shape[1]
    ri = raw_sel.rows * width + raw_sel.cols  # sorted: selections are in (row, bin) order
    mi = masked_sel.rows * width + masked_sel.cols
    rv = raw.reshape(-1)[ri].astype(np.int64)
    mv = masked.reshape(-1)[mi].astype(np.int64)
    pos = np.minimum(np.searchsorted(ri, mi), max(len(ri) - 1, 0))
    both = (ri[pos] == mi) if len(ri) else np.zeros(len(mi), bool)
    total = int(rv @ rv) + int(mv @ mv) - 2 * int(rv[pos[both]] @ mv[both])
    return float(total / raw.size)


def run_variants(
    scans: Iterable[RadarScan],
    variants: Sequence[Variant],
    cfg: CfearConfig,
    priors: np.ndarray | None = None,
    masked_power: MaskedPower | None = None,
    progress: bool = False,
) -> dict[str, VariantResult]:
    """Odometry of every variant in ``variants`` over the time-ordered ``scans``, each scan read once.

    ``priors`` [S]: gyro rotation from the previous scan (NaN: none), used by the ``imu`` variants only
    (required when there is one). ``masked_power`` gives the masked power of a scan for a masked source
    (required when a variant has one).
    """
    from tqdm import tqdm

    if any(v.imu for v in variants) and priors is None:
        raise ValueError("gyro variants need priors")
    sources = sorted({v.source for v in variants if v.semantic})
    if sources and masked_power is None:
        raise ValueError(f"variants on masked radar ({', '.join(sources)}) need masked_power")
    odos = {v.name: CfearOdometry(cfg) for v in variants}
    poses: dict[str, list[np.ndarray]] = {v.name: [] for v in variants}
    mse: dict[str, list[float]] = {s: [] for s in sources}
    t_us: list[int] = []
    for i, scan in enumerate(tqdm(scans, disable=not progress, desc="odometry", unit="scan")):
        # each source's power is read and its returns selected once per scan, for every variant fed it
        fed = {"raw": scan}
        sel = {"raw": select_returns(scan.power, scan.resolution_m, cfg)}
        for s in sources:
            power = masked_power(s, scan)
            sel[s] = select_returns(power, scan.resolution_m, cfg)
            mse[s].append(kstrongest_mse_of(scan.power, sel["raw"], power, sel[s]))
            fed[s] = dataclasses.replace(scan, power=power)
        prior = None if priors is None or not np.isfinite(priors[i]) else float(priors[i])
        for v in variants:
            poses[v.name].append(odos[v.name].step(fed[v.source], prior if v.imu else None, sel[v.source]))
        t_us.append(int(scan.t_us))
    t = np.asarray(t_us, np.int64)
    return {
        v.name: VariantResult(t, np.asarray(poses[v.name]).reshape(-1, 4, 4), odos[v.name].log,
                              list(mse[v.source]) if v.semantic else [])
        for v in variants
    }


def split_variants(variants: Sequence[Variant], parts: int) -> list[list[Variant]]:
    """``variants`` in at most ``parts`` contiguous, balanced chunks, those of one source kept next to each other
    (so that a chunk reads each masked source it needs once)."""
    order = sorted(variants, key=lambda v: (v.source != "raw", v.source, v.imu))
    parts = max(1, min(parts, len(order)))
    bounds = np.linspace(0, len(order), parts + 1).round().astype(int)
    return [order[a:b] for a, b in zip(bounds[:-1], bounds[1:], strict=True) if b > a]
