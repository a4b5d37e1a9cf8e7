"""Small synthetic radar scenes for tests and benchmarks of the odometry (not the ``simulate`` stage).

A world of wall segments (2-D, radar world frame), a planar trajectory with a piecewise-constant
speed and yaw-rate profile, and a renderer of motion-distorted polar scans: each azimuth is cast
from the pose at its own time, hits the nearest wall, and gets a blurred return over a noise floor
with a little speckle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.io.radar_png import ENCODER_SIZE, RadarScan
from pipeline.odometry import se2


@dataclass
class Trajectory:
    """Planar poses sampled every ``dt_s``; :meth:`pose` interpolates linearly."""

    t0_us: int
    dt_s: float
    poses: np.ndarray  # [T, 3] x, y, theta (theta unwrapped)

    @staticmethod
    def from_profile(
        t0_us: int,
        duration_s: float,
        segments: list[tuple[float, float, float]],
        dt_s: float = 0.002,
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> Trajectory:
        """``segments`` = [(duration_s, speed_mps, yaw_rate_rps), ...]; the last one extends to the end."""
        n = int(np.ceil(duration_s / dt_s)) + 2
        t = np.arange(n) * dt_s
        v = np.full(n, segments[-1][1])
        w = np.full(n, segments[-1][2])
        edge = 0.0
        for d, sp, yr in segments:
            sel = (t >= edge) & (t < edge + d)
            v[sel], w[sel] = sp, yr
            edge += d
        theta = start[2] + np.concatenate([[0.0], np.cumsum(w[:-1] * dt_s)])
        x = start[0] + np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(theta[:-1] + 0.5 * w[:-1] * dt_s) * dt_s)])
        y = start[1] + np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(theta[:-1] + 0.5 * w[:-1] * dt_s) * dt_s)])
        return Trajectory(t0_us, dt_s, np.stack([x, y, theta], 1))

    def pose(self, t_us: np.ndarray | int) -> np.ndarray:
        """[..., 3] poses at times ``t_us`` (clamped to the sampled span)."""
        s = (np.asarray(t_us, np.float64) - self.t0_us) * 1e-6 / self.dt_s
        s = np.clip(s, 0, len(self.poses) - 1.000001)
        i = np.floor(s).astype(np.int64)
        f = (s - i)[..., None]
        return self.poses[i] * (1 - f) + self.poses[i + 1] * f


def random_city(
    rng: np.random.Generator,
    traj: Trajectory,
    n_boxes: int = 60,
    extent_m: float = 80.0,
    clearance_m: float = 6.0,
) -> np.ndarray:
    """Walls [W, 2, 2] of rectangular buildings scattered around the trajectory, clear of its path."""
    path = traj.poses[::25, :2]
    lo, hi = path.min(0) - extent_m, path.max(0) + extent_m
    walls = []
    tries = 0
    while len(walls) < 4 * n_boxes and tries < 50 * n_boxes:
        tries += 1
        c = rng.uniform(lo, hi)
        half = rng.uniform([2.0, 2.0], [12.0, 8.0])
        ang = rng.uniform(0, np.pi)
        if np.min(np.linalg.norm(path - c, axis=1)) < np.hypot(*half) + clearance_m:
            continue
        corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * half
        corners = corners @ se2.rot(ang).T + c
        for k in range(4):
            walls.append([corners[k], corners[(k + 1) % 4]])
    return np.asarray(walls, np.float64)


def ray_cast(origins: np.ndarray, dirs: np.ndarray, walls: np.ndarray) -> np.ndarray:
    """Range to the nearest wall along each ray (inf where none): origins, dirs [A, 2]; walls [W, 2, 2]."""
    p0, p1 = walls[:, 0], walls[:, 1]
    e = p1 - p0  # [W, 2]
    # origin + r d = p0 + u e  ->  r d - u e = p0 - origin
    w0 = p0[None] - origins[:, None]  # [A, W, 2]
    den = dirs[:, None, 0] * (-e[None, :, 1]) - dirs[:, None, 1] * (-e[None, :, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (w0[..., 0] * (-e[None, :, 1]) - w0[..., 1] * (-e[None, :, 0])) / den
        u = (dirs[:, None, 0] * w0[..., 1] - dirs[:, None, 1] * w0[..., 0]) / den
    hit = (np.abs(den) > 1e-12) & (r > 0.5) & (u >= 0) & (u <= 1)
    return np.where(hit, r, np.inf).min(axis=1)


def render_scan(
    walls: np.ndarray,
    traj: Trajectory,
    t_us: int,
    rng: np.random.Generator,
    *,
    azimuths: int = 400,
    bins: int = 3360,
    resolution_m: float = 0.0438,
    sweep_s: float = 0.25,
    wall_power: float = 180.0,
    noise_mean: float = 25.0,
    noise_std: float = 10.0,
    speckle_prob: float = 2e-4,
) -> RadarScan:
    """One motion-distorted polar scan; ``t_us`` is the time of the middle azimuth."""
    a = np.arange(azimuths)
    az_t = (t_us + np.round((a - azimuths // 2) * sweep_s / azimuths * 1e6)).astype(np.int64)
    encoder = np.round(a * ENCODER_SIZE / azimuths).astype(np.uint16)
    az = encoder.astype(np.float64) / ENCODER_SIZE * 2 * np.pi
    poses = traj.pose(az_t)
    phi = poses[:, 2] + az
    dirs = np.stack([np.cos(phi), np.sin(phi)], 1)
    rng_m = ray_cast(poses[:, :2], dirs, walls)
    power = rng.normal(noise_mean, noise_std, size=(azimuths, bins))
    ok = np.isfinite(rng_m) & (rng_m < bins * resolution_m)
    centre = rng_m / resolution_m - 0.5
    cols = np.arange(-4, 5)
    rr = np.flatnonzero(ok)
    cc = np.round(centre[rr])[:, None].astype(np.int64) + cols[None]
    prof = wall_power * np.exp(-0.5 * ((cc - centre[rr][:, None]) / 1.2) ** 2) * rng.uniform(0.7, 1.2, (len(rr), 1))
    inside = (cc >= 0) & (cc < bins)
    rows = np.broadcast_to(rr[:, None], cc.shape)
    power[rows[inside], cc[inside]] += prof[inside]
    speck = rng.random((azimuths, bins)) < speckle_prob
    power[speck] += rng.uniform(50, 110, int(speck.sum()))
    power = np.clip(np.round(power), 0, 255).astype(np.uint8)
    return RadarScan(
        t_us=int(t_us),
        azimuth_t_us=az_t,
        encoder=encoder,
        valid=np.ones(azimuths, bool),
        power=power,
        resolution_m=resolution_m,
    )


# Boreas-like calibration: lidar x forward, y left, z up; radar z down; applanix x right, y forward, z up.
T_RADAR_LIDAR = np.diag([1.0, -1.0, -1.0, 1.0])
T_APPLANIX_LIDAR = np.array([[0.0, -1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0, 0, 0, 1.0]])
ENU_ORIGIN = np.array([620000.0, 4840000.0, 80.0])


def T_enu_world() -> np.ndarray:
    """The radar world of :class:`Trajectory` (z down) placed in ENU."""
    T = np.diag([1.0, -1.0, -1.0, 1.0])
    T[:3, 3] = ENU_ORIGIN
    return T


def write_sequence(
    root,
    traj: Trajectory,
    walls: np.ndarray,
    scan_t_us: np.ndarray,
    rng: np.random.Generator,
    *,
    bins: int = 1200,
    gyro_bias_rps: float = 0.003,
    gyro_noise_rps: float = 0.002,
    imu_rate_hz: float = 100.0,
    **render_kw,
) -> None:
    """Write a Boreas-layout sequence folder: radar PNGs, radar poses (ground truth), IMU and calibration.

    Radar resolution follows the Boreas date rule of ``scan_t_us``.
    """
    from pathlib import Path

    from pipeline.io.boreas import (
        ImuTable,
        PoseTable,
        rpy_from_rot,
        write_calib,
        write_imu_csv,
        write_poses_csv,
    )
    from pipeline.io.radar_png import boreas_resolution_m, write_radar_png

    root = Path(root)
    res = boreas_resolution_m(int(scan_t_us[0]))
    for t in scan_t_us:
        write_radar_png(
            root / "radar" / f"{int(t)}.png",
            render_scan(walls, traj, int(t), rng, bins=bins, resolution_m=res, **render_kw),
        )
    poses = traj.pose(scan_t_us)
    T_w_r = np.stack([se2.to_matrix(p) for p in poses])
    T_enu_r = T_enu_world() @ T_w_r
    roll, pitch, heading = rpy_from_rot(T_enu_r[:, :3, :3])
    n = len(scan_t_us)
    write_poses_csv(
        root / "applanix" / "radar_poses.csv",
        PoseTable(
            np.asarray(scan_t_us, np.int64),
            T_enu_r[:, :3, 3],
            np.zeros((n, 3)),
            np.stack([roll, pitch, heading], 1),
            np.zeros((n, 3)),
        ),
    )
    t_imu = np.arange(int(scan_t_us[0]) - 500_000, int(scan_t_us[-1]) + 500_000, int(1e6 / imu_rate_hz))
    p = traj.pose(t_imu)
    dt = 1.0 / imu_rate_hz
    yaw_rate = np.gradient(np.unwrap(p[:, 2]), dt)
    speed = np.hypot(*np.gradient(p[:, :2], dt, axis=0).T)
    accel_fwd = np.gradient(speed, dt)
    w_radar = np.stack([np.zeros_like(yaw_rate), np.zeros_like(yaw_rate), yaw_rate], 1)
    R_ar = T_APPLANIX_LIDAR[:3, :3] @ T_RADAR_LIDAR[:3, :3].T
    w_app = w_radar @ R_ar.T
    w_app[:, 2] += gyro_bias_rps + rng.normal(0, gyro_noise_rps, len(t_imu))
    acc = np.stack([speed * yaw_rate, accel_fwd, np.full_like(speed, 9.81)], 1) + rng.normal(0, 0.02, (len(t_imu), 3))
    write_imu_csv(root / "applanix" / "imu.csv", ImuTable(t_imu.astype(np.int64), w_app, acc))
    write_calib(root / "calib" / "T_radar_lidar.txt", T_RADAR_LIDAR)
    write_calib(root / "calib" / "T_applanix_lidar.txt", T_APPLANIX_LIDAR)
    (root / "lidar").mkdir(parents=True, exist_ok=True)
