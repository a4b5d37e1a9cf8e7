"""Applanix IMU samples: gyro with bias, scale error and noise; specific force with noise.

Rates and accelerations come from ``body_rates`` on the drive's smooth pose, which is defined (at
rest) before the drive and runs on past its end, so the first and last samples are as physical as
the others: at rest the gyro reads its bias plus noise and the accelerometer ``g`` plus noise.
"""

from __future__ import annotations

import numpy as np

from pipeline.io.boreas import ImuTable
from pipeline.sim.trajectory import Drive, body_rates

GRAVITY_MPS2 = 9.80665


def draw_gyro_errors(rng: np.random.Generator, gyro_bias_rps: float, gyro_scale_error: float
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(constant bias [3] rad/s, scale factor [3]) of one IMU: the first draws ``simulate_imu`` takes."""
    return rng.normal(0, gyro_bias_rps, 3), 1 + rng.normal(0, gyro_scale_error, 3)


def simulate_imu(drive: Drive, T_lidar_applanix: np.ndarray, t0_us: int, duration_s: float, rate_hz: float,
                 gyro_bias_rps: float, gyro_noise_rps: float, gyro_scale_error: float, accel_noise_mps2: float,
                 rng: np.random.Generator) -> ImuTable:
    """IMU in the applanix frame (``T_w_applanix = T_w_lidar @ T_lidar_applanix``) from 0 to ``duration_s``."""
    n = int(np.floor(duration_s * rate_hz)) + 1
    t_us = t0_us + np.round(np.arange(n) * 1e6 / rate_hz).astype(np.int64)
    t_s = (t_us - t0_us) * 1e-6
    T, _vel, w, acc = body_rates(drive, t_s, T_lidar_applanix)
    bias, scale = draw_gyro_errors(rng, gyro_bias_rps, gyro_scale_error)
    gyro = w * scale + bias + rng.normal(0, gyro_noise_rps, w.shape)
    f_w = acc + np.array([0.0, 0.0, GRAVITY_MPS2])
    f_a = np.einsum("nji,nj->ni", T[:, :3, :3], f_w) + rng.normal(0, accel_noise_mps2, acc.shape)
    return ImuTable(t_us=t_us, angvel_rps=gyro, accel_mps2=f_a)
