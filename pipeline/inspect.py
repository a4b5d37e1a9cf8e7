"""A trustworthy summary of a sequence: counts, rates, coverage, gaps and the first problems."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.errors import DataFormatError
from pipeline.io.sequence import Sequence


@dataclass
class SequenceReport:
    name: str
    dataset: str
    radar_scans: int = 0
    lidar_scans: int = 0
    radar_rate_hz: float = float("nan")
    lidar_rate_hz: float = float("nan")
    time_span_s: float = 0.0
    radar_resolution_m: float = float("nan")
    radar_azimuths: int = 0
    radar_bins: int = 0
    radar_max_range_m: float = float("nan")
    lidar_points_first: int = 0
    radar_pose_coverage: float = 0.0
    lidar_pose_coverage: float = 0.0
    imu_samples: int = 0
    imu_rate_hz: float = float("nan")
    imu_coverage: float = 0.0
    radar_gaps: list[tuple[int, float]] = field(default_factory=list)  # (index, gap seconds)
    lidar_gaps: list[tuple[int, float]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)

    @property
    def usable(self) -> bool:
        return not self.problems


def _rate(t_us: np.ndarray) -> float:
    return float(1e6 / np.median(np.diff(t_us))) if len(t_us) > 1 else float("nan")


def _gaps(t_us: np.ndarray, factor: float = 1.8) -> list[tuple[int, float]]:
    if len(t_us) < 3:
        return []
    d = np.diff(t_us)
    med = np.median(d)
    return [(int(i), float(d[i] * 1e-6)) for i in np.flatnonzero(d > factor * med)]


def _coverage(query_us: np.ndarray, table_t_us: np.ndarray | None, tol_us: int = 1) -> float:
    if table_t_us is None or len(query_us) == 0:
        return 0.0
    idx = np.clip(np.searchsorted(table_t_us, query_us), 0, len(table_t_us) - 1)
    prev = np.clip(idx - 1, 0, len(table_t_us) - 1)
    near = np.minimum(np.abs(table_t_us[idx] - query_us), np.abs(table_t_us[prev] - query_us))
    return float(np.mean(near <= tol_us))


def inspect_sequence(seq: Sequence, max_problems: int = 10, sample_scans: int = 3) -> SequenceReport:
    """Summarise ``seq``; a report whose ``problems`` is non-empty marks the sequence unusable.

    Reads the first, middle and last radar and lidar scans in full (``sample_scans``) and the
    pose and IMU tables; everything else comes from file names.
    """
    rep = SequenceReport(name=seq.name, dataset=seq.dataset)
    rt, lt = seq.radar_times_us, seq.lidar_times_us
    rep.radar_scans, rep.lidar_scans = len(rt), len(lt)
    rep.radar_rate_hz, rep.lidar_rate_hz = _rate(rt), _rate(lt)
    all_t = np.concatenate([rt, lt]) if len(lt) else rt
    rep.time_span_s = float((all_t.max() - all_t.min()) * 1e-6) if len(all_t) else 0.0
    rep.radar_gaps, rep.lidar_gaps = _gaps(rt), _gaps(lt)
    if rep.radar_scans < 2:
        rep.problems.append(f"only {rep.radar_scans} radar scan(s)")
    for i, gap in rep.radar_gaps[:3]:
        rep.warnings.append(f"radar gap of {gap:.2f} s after scan {i}")

    def pick(n: int) -> list[int]:
        return sorted({0, n // 2, n - 1})[:sample_scans] if n else []

    for i in pick(len(rt)):
        try:
            scan = seq.radar(i)
        except DataFormatError as exc:
            rep.problems.append(str(exc))
            continue
        if i == 0:
            rep.radar_resolution_m = scan.resolution_m
            rep.radar_azimuths, rep.radar_bins = scan.num_azimuths, scan.num_bins
            rep.radar_max_range_m = scan.num_bins * scan.resolution_m
        elif (scan.num_azimuths, scan.num_bins) != (rep.radar_azimuths, rep.radar_bins):
            rep.problems.append(f"radar scan {i} is {scan.num_azimuths}x{scan.num_bins}, scan 0 is "
                                f"{rep.radar_azimuths}x{rep.radar_bins}")
        if not scan.valid.any():
            rep.warnings.append(f"radar scan {i} has no valid azimuth")
    for i in pick(len(lt)):
        try:
            pts = seq.lidar(i)
        except DataFormatError as exc:
            rep.problems.append(str(exc))
            continue
        if i == 0:
            rep.lidar_points_first = len(pts)
        if not np.all(np.isfinite(pts[:, :3])):
            rep.warnings.append(f"lidar scan {i} has {int((~np.isfinite(pts[:, :3])).any(1).sum())} non-finite points")
    for label, getter, times, attr in (("radar", seq.radar_poses, rt, "radar_pose_coverage"),
                                       ("lidar", seq.lidar_poses, lt, "lidar_pose_coverage")):
        try:
            table = getter()
        except DataFormatError as exc:
            rep.problems.append(str(exc))
            continue
        setattr(rep, attr, _coverage(times, None if table is None else table.t_us))
        if table is None:
            rep.warnings.append(f"no {label} poses")
        elif getattr(rep, attr) < 1.0 and len(times):
            rep.warnings.append(f"{label} poses cover {100 * getattr(rep, attr):.1f} % of {label} scans")
    try:
        imu = seq.imu()
    except DataFormatError as exc:
        rep.problems.append(str(exc))
        imu = None
    if imu is not None and len(imu):
        rep.imu_samples, rep.imu_rate_hz = len(imu), _rate(imu.t_us)
        inside = (rt >= imu.t_us[0]) & (rt <= imu.t_us[-1])
        rep.imu_coverage = float(inside.mean()) if len(rt) else 0.0
    else:
        rep.warnings.append("no IMU")
    try:
        seq.T_radar_lidar()
    except DataFormatError as exc:
        rep.problems.append(str(exc))
    del rep.problems[max_problems:]
    return rep
