"""The CFEAR-3 frame loop: filter, motion-compensate, surface points, scan-to-keyframes registration.

``CfearOdometry(cfg).step(scan, prior=None)`` returns ``T_world_radar`` (4x4) of each scan at its
file-name time, where the world is the radar frame of the first scan (z down, planar motion).
``prior`` is the rotation (rad, about the radar z axis) from the previous scan to this one, e.g.
the integrated gyro; it is the initial guess of theta and a prior in the registration. What the
prior (of std ``registration.prior_sigma_rad``) constrains is ``gyro_prior``:

- ``scan``: the heading increment from the previous (registered) scan. The registration's own yaw
  errors add up scan after scan; the prior only damps each step.
- ``window``: the heading increment since the oldest keyframe of the window (the gyro rotation
  integrated from that keyframe's scan to this one).
- ``heading``: the heading itself, the gyro integrated alone since the first scan: yaw is bounded by
  the gyro's own drift (bias residual and scale error), not by the registration's.

Scans that cannot be registered continue on the motion prior and are marked degraded in
``CfearOdometry.log``: no (or too few) returns above ``z_min``, a saturated scan, a failed or
diverged registration (motion beyond physical limits). A gap in time is marked too; that scan is
still registered, from the prior stretched over the gap.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from pipeline.io.radar_png import RadarScan
from pipeline.odometry import se2
from pipeline.odometry.kstrongest import FilteredPoints, kstrongest_points, kstrongest_with_counts, min_bin_for
from pipeline.odometry.registration import Keyframe, RegistrationConfig, make_keyframe, register
from pipeline.odometry.surfels import Surfels, compute_surfels, neighbourhoods

log = logging.getLogger(__name__)


@dataclass
class CfearConfig:
    k: int = 12
    z_min: float = 60.0
    min_range_m: float = 2.5
    resolution_m: float = 3.0
    min_points: int = 6
    max_condition: float = 1e5
    keyframes: int = 10
    keyframe_dist_m: float = 1.5
    keyframe_rot_deg: float = 5.0
    motion_compensation: bool = True
    compensation_passes: int = 2
    max_speed_mps: float = 40.0
    max_yaw_rate_rps: float = 2.0
    max_accel_mps2: float = 20.0
    saturated_row_fraction: float = 0.5
    saturated_scan_fraction: float = 0.5
    gap_factor: float = 1.5
    min_surfels: int = 10
    gyro_prior: str = "scan"  # scan | window | heading: what the gyro prior constrains (module docstring)
    registration: RegistrationConfig = field(default_factory=RegistrationConfig)


@dataclass
class StepInfo:
    """What happened to one scan (one row of the odometry log)."""

    t_us: int
    degraded: bool = False
    reason: str = ""
    points: int = 0
    surfels: int = 0
    correspondences: int = 0
    rounds: int = 0
    converged: bool = False
    filter_s: float = 0.0
    surfels_s: float = 0.0
    registration_s: float = 0.0


@dataclass(frozen=True)
class ScanSelection:
    """What CFEAR-3 takes from a scan's power before any odometry state: the k strongest bins (``rows``,
    ``cols``; no row mask applied) and the saturated azimuths ``saturated`` [A]: rows where more than
    ``saturated_row_fraction`` of the bins exceed ``z_min`` (receiver streaks). Variants fed the same power
    may share one (``pipeline.odometry.lockstep``); it is exactly what :meth:`CfearOdometry.step` computes."""

    rows: np.ndarray
    cols: np.ndarray
    saturated: np.ndarray


def select_returns(power: np.ndarray, resolution_m: float, cfg: CfearConfig) -> ScanSelection:
    """The :class:`ScanSelection` of ``power`` [A, R] (bins of ``resolution_m``) under ``cfg``."""
    rows, cols, above = kstrongest_with_counts(power, cfg.k, cfg.z_min, min_bin_for(cfg.min_range_m, resolution_m))
    return ScanSelection(rows, cols, above > cfg.saturated_row_fraction * power.shape[1])


def motion_compensate(xy_m: np.ndarray, dt_s: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Points measured at times ``dt_s`` [N] after the scan time, expressed in the frame at the scan time.

    ``velocity`` = (vx, vy, omega) in the radar frame, constant over the sweep (first order in dt).
    """
    th = velocity[2] * dt_s
    c, s = np.cos(th), np.sin(th)
    x, y = xy_m[:, 0], xy_m[:, 1]
    return np.stack([c * x - s * y + velocity[0] * dt_s, s * x + c * y + velocity[1] * dt_s], 1)


class CfearOdometry:
    """Radar odometry state over one sequence; feed scans in time order with :meth:`step`."""

    def __init__(self, cfg: CfearConfig | None = None):
        self.cfg = cfg or CfearConfig()
        self.keyframes: list[Keyframe] = []
        self.pose = np.zeros(3)  # (x, y, theta) of the last scan in the world
        self.velocity = np.zeros(3)  # (vx, vy, omega) in the radar frame, per second
        self.last_t_us: int | None = None
        self.period_us: float | None = None
        self.registered_steps = 0
        self._first: tuple[FilteredPoints, int] | None = None
        # the gyro alone: heading integrated from the priors since the first scan (None after a scan
        # without a prior: re-anchored on the odometry heading at the next prior), and its value at
        # each keyframe's scan (kept in step with self.keyframes)
        self.gyro_heading: float | None = 0.0
        self._kf_gyro: list[float | None] = []
        if self.cfg.gyro_prior not in ("scan", "window", "heading"):
            raise ValueError(f"unknown gyro_prior {self.cfg.gyro_prior!r} (scan | window | heading)")
        self.log: list[StepInfo] = []

    # ------------------------------------------------------------------ helpers
    def _points(self, scan: RadarScan, info: StepInfo, sel: ScanSelection | None = None) -> FilteredPoints | None:
        """k strongest returns of the usable azimuths, or None (degraded) if there are none."""
        cfg = self.cfg
        t0 = time.perf_counter()
        if sel is None:
            sel = select_returns(scan.power, scan.resolution_m, cfg)
        sat = sel.saturated
        rows_ok = np.asarray(scan.valid, bool) & ~sat
        pts = None
        if sat.mean() > cfg.saturated_scan_fraction:
            info.degraded, info.reason = True, f"saturated ({int(sat.sum())} of {len(sat)} azimuths)"
        else:
            pts = kstrongest_points(scan, cfg.k, cfg.z_min, cfg.min_range_m, row_mask=rows_ok, indices=(sel.rows, sel.cols))
            info.points = len(pts)
            if len(pts) == 0:
                info.degraded, info.reason, pts = True, f"no returns above z_min={cfg.z_min:g}", None
        info.filter_s += time.perf_counter() - t0
        return pts

    def _surfels(
        self, pts: FilteredPoints, scan_t_us: int, velocity: np.ndarray, info: StepInfo, nbh: dict | None = None
    ) -> Surfels | None:
        """Motion-compensated surface points of ``pts``, or None (degraded) if too few.

        ``nbh`` caches the neighbourhoods of the first compensation of these points for later passes.
        """
        cfg = self.cfg
        t0 = time.perf_counter()
        xy = pts.xy_m
        if cfg.motion_compensation:
            xy = motion_compensate(xy, (pts.t_us - scan_t_us) * 1e-6, velocity)
        if nbh is not None and "pairs" not in nbh and len(xy) >= cfg.min_points:
            nbh["pairs"] = neighbourhoods(xy, cfg.resolution_m)
        s = compute_surfels(
            xy,
            pts.intensity,
            resolution_m=cfg.resolution_m,
            z_min=cfg.z_min,
            min_points=cfg.min_points,
            max_condition=cfg.max_condition,
            neighbourhood=None if nbh is None else nbh.get("pairs"),
        )
        info.surfels = len(s)
        info.surfels_s += time.perf_counter() - t0
        if len(s) < cfg.min_surfels:
            info.degraded, info.reason = True, f"too few surface points ({len(s)} < {cfg.min_surfels})"
            return None
        return s

    def _physical(self, rel: np.ndarray, rel_pred: np.ndarray, dt_s: float) -> str:
        """Empty string if the relative motion ``rel`` over ``dt_s`` is physically plausible, else why not.

        Speed and yaw rate are always checked; the change of velocity against the prediction only once
        the motion is known and the previous scan was registered (so that odometry can re-acquire).
        """
        cfg = self.cfg
        speed = np.hypot(rel[0], rel[1]) / dt_s
        if speed > cfg.max_speed_mps:
            return f"speed {speed:.1f} m/s > {cfg.max_speed_mps:g}"
        yaw_rate = abs(rel[2]) / dt_s
        if yaw_rate > cfg.max_yaw_rate_rps:
            return f"yaw rate {yaw_rate:.2f} rad/s > {cfg.max_yaw_rate_rps:g}"
        if self.registered_steps >= 2 and not (self.log and self.log[-1].degraded):
            accel = np.hypot(rel[0] - rel_pred[0], rel[1] - rel_pred[1]) / dt_s**2
            if accel > cfg.max_accel_mps2:
                return f"acceleration {accel:.1f} m/s^2 > {cfg.max_accel_mps2:g}"
        return ""

    # ------------------------------------------------------------------ the loop
    def step(self, scan: RadarScan, prior: float | None = None, selection: ScanSelection | None = None) -> np.ndarray:
        """Process the next scan; returns T_world_radar (4x4) at the scan's file-name time.

        ``selection``: ``select_returns(scan.power, scan.resolution_m, cfg)`` when already computed."""
        cfg = self.cfg
        info = StepInfo(t_us=int(scan.t_us))
        pts = self._points(scan, info, selection)
        if self.last_t_us is None:
            s = None if pts is None else self._surfels(pts, scan.t_us, np.zeros(3), info)
            if s is not None:
                self.keyframes.append(make_keyframe(s, self.pose))
                self._kf_gyro.append(self.gyro_heading)
                self._first = (pts, int(scan.t_us))
            self.last_t_us = int(scan.t_us)
            self._finish(info)
            return se2.to_matrix(self.pose)

        dt_us = int(scan.t_us) - self.last_t_us
        if dt_us <= 0:
            raise ValueError(f"scan at {scan.t_us} us is not after the previous one ({self.last_t_us} us)")
        dt_s = dt_us * 1e-6
        gap = self.period_us is not None and dt_us > cfg.gap_factor * self.period_us
        if self.period_us is None or not gap:
            self.period_us = float(dt_us) if self.period_us is None else 0.9 * self.period_us + 0.1 * dt_us

        rel_pred = self.velocity * dt_s
        if prior is not None:
            rel_pred[2] = prior  # bias already removed from the IMU alone (pipeline.odometry.gyro)
            base = self.pose[2] if self.gyro_heading is None else self.gyro_heading
            self.gyro_heading = base + prior
        else:
            self.gyro_heading = None
        pose_pred = se2.compose(self.pose, rel_pred)
        pose, accepted, s = pose_pred, False, None
        if pts is not None and not self.keyframes:
            info.degraded, info.reason = True, "no keyframe to register against"
        elif pts is not None:
            prior_theta = None if prior is None else self._prior_theta(float(pose_pred[2]))
            velocity = rel_pred / dt_s
            guess = pose_pred
            passes = cfg.compensation_passes if cfg.motion_compensation else 1
            nbh: dict = {}
            for k in range(passes):
                s = self._surfels(pts, scan.t_us, velocity, info, nbh)
                if s is None:
                    break
                if k > 0 and self._first is not None:
                    self._rebuild_first_keyframe(velocity)
                t0 = time.perf_counter()
                res = register(s, self.keyframes, guess, cfg.registration, prior_theta, coarse=k == 0)
                info.registration_s += time.perf_counter() - t0
                info.correspondences, info.converged = res.correspondences, res.converged
                info.rounds += res.rounds
                if res.correspondences < cfg.registration.min_correspondences:
                    info.degraded, info.reason = True, f"too few correspondences ({res.correspondences})"
                    break
                rel = se2.between(self.pose, res.pose)
                why = self._physical(rel, rel_pred, dt_s)
                if why:
                    info.degraded, info.reason = True, f"registration diverged ({why}); kept the prior"
                    break
                pose, accepted, guess = res.pose, True, res.pose
                velocity = rel / dt_s
            if info.degraded:
                pose, accepted = pose_pred, False
        if gap:
            info.degraded = True
            info.reason = "; ".join(r for r in (f"time gap {dt_s:.3f} s", info.reason) if r)

        if accepted:
            self.velocity = se2.between(self.pose, pose) / dt_s
            self.registered_steps += 1
            if self._first is not None:  # the first keyframe, now with the motion known
                self._rebuild_first_keyframe(self.velocity)
                self._first = None
            self._maybe_keyframe(s, pose)
        self.pose = pose
        self.last_t_us = int(scan.t_us)
        self._finish(info)
        return se2.to_matrix(pose)

    def _prior_theta(self, scan_theta: float) -> float:
        """World heading the gyro prior pulls this scan towards (``cfg.gyro_prior``); ``scan_theta`` is the
        previous heading plus the gyro increment (the ``scan`` mode, and the fallback of the others when
        the gyro track was interrupted)."""
        mode, g = self.cfg.gyro_prior, self.gyro_heading
        if mode == "heading" and g is not None:
            return g
        if mode == "window" and g is not None and self._kf_gyro and self._kf_gyro[0] is not None:
            return float(self.keyframes[0].pose[2]) + g - self._kf_gyro[0]
        return scan_theta

    def _rebuild_first_keyframe(self, velocity: np.ndarray) -> None:
        """Re-compensate the first scan's keyframe (taken before any motion was known) with ``velocity``."""
        fp, ft = self._first
        s0 = self._surfels(fp, ft, velocity, StepInfo(t_us=ft))
        if s0 is not None:
            self.keyframes[0] = make_keyframe(s0, self.keyframes[0].pose)

    def _maybe_keyframe(self, s: Surfels | None, pose: np.ndarray) -> None:
        if s is None:
            return
        last = self.keyframes[-1].pose
        rel = se2.between(last, pose)
        if np.hypot(rel[0], rel[1]) >= self.cfg.keyframe_dist_m or abs(rel[2]) >= np.deg2rad(self.cfg.keyframe_rot_deg):
            self.keyframes.append(make_keyframe(s.transformed(*pose), pose))
            self._kf_gyro.append(self.gyro_heading)
            if len(self.keyframes) > self.cfg.keyframes:
                self.keyframes.pop(0)
                self._kf_gyro.pop(0)

    def _finish(self, info: StepInfo) -> None:
        if info.degraded:
            log.info("scan %d degraded: %s", info.t_us, info.reason)
        self.log.append(info)


def run_sequence(
    scans, cfg: CfearConfig, priors: np.ndarray | None = None, progress: bool = False
) -> tuple[np.ndarray, np.ndarray, list[StepInfo]]:
    """Odometry over an iterable of scans: (t_us [S], T_world_radar [S, 4, 4], per-scan log).

    ``priors`` [S]: gyro rotation from the previous scan (NaN or None: no prior for that scan).
    """
    from tqdm import tqdm

    odo = CfearOdometry(cfg)
    t_us, poses = [], []
    for i, scan in enumerate(tqdm(scans, disable=not progress, desc="odometry", unit="scan")):
        p = None if priors is None or not np.isfinite(priors[i]) else float(priors[i])
        poses.append(odo.step(scan, p))
        t_us.append(int(scan.t_us))
    return np.asarray(t_us, np.int64), np.asarray(poses).reshape(-1, 4, 4), odo.log
