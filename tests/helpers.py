"""Small data builders shared by the tests (no ground truth, no network)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.io.boreas import ImuTable, PoseTable, write_calib, write_imu_csv, write_lidar_bin, write_poses_csv
from pipeline.io.radar_png import RadarScan, azimuth_to_encoder, boreas_resolution_m, write_radar_png

T0_US = 1_717_400_000_000_000  # 2024-06-03, after the Boreas resolution upgrade


def make_radar_scan(t_us: int = T0_US, azimuths: int = 400, bins: int = 500, seed: int = 0) -> RadarScan:
    rng = np.random.default_rng(seed)
    sweep = 250_000
    az_t = t_us - sweep // 2 + (np.arange(azimuths) * sweep) // azimuths
    enc = azimuth_to_encoder(np.arange(azimuths) * 2 * np.pi / azimuths)
    power = rng.integers(0, 256, size=(azimuths, bins), dtype=np.uint8)
    valid = np.ones(azimuths, bool)
    valid[rng.integers(0, azimuths, 3)] = False
    return RadarScan(t_us=t_us, azimuth_t_us=az_t.astype(np.int64), encoder=enc, valid=valid, power=power,
                     resolution_m=boreas_resolution_m(t_us))


def make_poses(times_us: np.ndarray, seed: int = 0) -> PoseTable:
    rng = np.random.default_rng(seed)
    n = len(times_us)
    s = (times_us - times_us[0]) * 1e-6
    xyz = np.stack([620_000 + 8 * s, 4_848_000 + 0.5 * s ** 2, 100 + 0.01 * s], 1)
    rpy = np.stack([rng.normal(0, 0.01, n), rng.normal(0, 0.01, n), np.unwrap(0.1 * s)], 1)
    return PoseTable(t_us=np.asarray(times_us, np.int64), xyz_enu_m=xyz, vel_enu_mps=rng.normal(size=(n, 3)),
                     rpy_rad=rpy, angvel_sensor_rps=rng.normal(0, 0.1, (n, 3)))


def write_tiny_boreas(root: Path, radar_scans: int = 4, lidar_scans: int = 6, bins: int = 300) -> Path:
    """A minimal Boreas folder: radar PNGs, lidar bins, poses, IMU and calibration."""
    radar_t = T0_US + np.arange(radar_scans) * 250_000
    lidar_t = T0_US + np.arange(lidar_scans) * 100_000
    rng = np.random.default_rng(1)
    for i, t in enumerate(radar_t):
        write_radar_png(root / "radar" / f"{t}.png", make_radar_scan(int(t), bins=bins, seed=i))
    for t in lidar_t:
        pts = rng.normal(size=(1000, 6)).astype(np.float32)
        pts[:, 5] = np.linspace(-0.05, 0.05, 1000)
        write_lidar_bin(root / "lidar" / f"{t}.bin", pts)
    write_poses_csv(root / "applanix" / "radar_poses.csv", make_poses(radar_t))
    write_poses_csv(root / "applanix" / "lidar_poses.csv", make_poses(lidar_t, seed=1))
    imu_t = T0_US + np.arange(0, radar_scans * 250_000, 10_000)
    write_imu_csv(root / "applanix" / "imu.csv",
                  ImuTable(t_us=imu_t, angvel_rps=rng.normal(0, 0.1, (len(imu_t), 3)),
                           accel_mps2=rng.normal(0, 1, (len(imu_t), 3))))
    T = np.diag([1.0, -1.0, -1.0, 1.0])
    T[2, 3] = 0.21
    write_calib(root / "calib" / "T_radar_lidar.txt", T)
    write_calib(root / "calib" / "T_applanix_lidar.txt", np.eye(4))
    return root
