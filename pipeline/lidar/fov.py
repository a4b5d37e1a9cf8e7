"""Radar field-of-view filter: which lidar points the radar's narrow vertical beam can see."""

from __future__ import annotations

import numpy as np


def to_radar_frame(points_lidar: np.ndarray, T_radar_lidar: np.ndarray) -> np.ndarray:
    """[N, 3] float64 radar-frame points from lidar-frame points [N, >=3] (radar z points down)."""
    xyz = np.asarray(points_lidar[:, :3], dtype=np.float64)
    return xyz @ T_radar_lidar[:3, :3].T + T_radar_lidar[:3, 3]


def elevation_deg(points_radar: np.ndarray) -> np.ndarray:
    """[N] elevation above the radar's horizontal plane in degrees (positive = up, i.e. -z_radar)."""
    horiz = np.hypot(points_radar[:, 0], points_radar[:, 1])
    return np.degrees(np.arctan2(-points_radar[:, 2], horiz))


def in_radar_fov(points_lidar: np.ndarray, T_radar_lidar: np.ndarray, half_vfov_deg: float,
                 max_range_m: float) -> np.ndarray:
    """[N] bool: inside the radar's vertical FOV (|elevation| <= half_vfov_deg) and within
    ``max_range_m`` horizontal range of the radar. Non-finite points are outside."""
    p = to_radar_frame(points_lidar, T_radar_lidar)
    with np.errstate(invalid="ignore"):
        inside = (np.abs(elevation_deg(p)) <= half_vfov_deg) & (np.hypot(p[:, 0], p[:, 1]) <= max_range_m)
    return inside & np.all(np.isfinite(p), axis=1)
