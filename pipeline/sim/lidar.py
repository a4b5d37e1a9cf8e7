"""Velodyne-like LiDAR: per-firing poses (motion distortion), range noise, dropouts, intensity, weather.

A scan is ``azimuth_steps`` firings of all beams over 0.1 s; the file-name time is mid-sweep and
each point carries its time offset in seconds from it. Points are in the lidar frame at their
own firing time, as a real spinning sensor records them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.sim.meshes import LIDAR_REFLECTIVITY
from pipeline.sim.raycast import RayScene, nearest_of

SWEEP_S = 0.1
# weather -> (spurious near-return probability, attenuation length m)
WEATHER_LIDAR = {"clear": (0.0, np.inf), "rain": (0.012, 160.0), "snow": (0.03, 90.0), "fog": (0.02, 45.0)}
OUTLIER_ID = 1  # SemanticKITTI raw "outlier"


@dataclass
class LidarModel:
    beams: int
    azimuth_steps: int
    elevation_min_deg: float
    elevation_max_deg: float
    max_range_m: float
    range_noise_m: float
    dropout: float

    def elevations_rad(self) -> np.ndarray:
        """Beam elevations, denser near the horizon like a Velodyne Alpha Prime ([beams], increasing)."""
        u = np.linspace(0, 1, self.beams)
        lo, hi = self.elevation_min_deg, self.elevation_max_deg
        knots = [lo, max(lo, -8.0), min(4.0, hi), hi]
        return np.deg2rad(np.interp(u, [0, 0.25, 0.8, 1.0], knots))

    def firing_offsets_s(self) -> np.ndarray:
        """[steps] time of each firing relative to the file-name (mid-sweep) time."""
        return (np.arange(self.azimuth_steps) + 0.5) / self.azimuth_steps * SWEEP_S - SWEEP_S / 2

    def firing_azimuths_rad(self) -> np.ndarray:
        """[steps] azimuth of each firing; the head spins clockwise seen from above, starting behind."""
        return np.pi - 2 * np.pi * (np.arange(self.azimuth_steps) + 0.5) / self.azimuth_steps


@dataclass
class SceneAttrs:
    """A ray scene with per-face attributes (class, object, material)."""

    scene: RayScene
    cls: np.ndarray
    obj: np.ndarray
    mat: np.ndarray


def simulate_lidar(model: LidarModel, T_w_lidar: np.ndarray, static: SceneAttrs, dynamic: SceneAttrs,
                   weather: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """One sweep. ``T_w_lidar`` [steps, 4, 4] is the lidar pose at each firing time.

    Returns (points [N, 6] float32: x, y, z, intensity, laser id, time offset s; labels [N] uint32
    SemanticKITTI raw id | object id << 16).
    """
    el = model.elevations_rad()
    az = model.firing_azimuths_rad()
    ce, se = np.cos(el), np.sin(el)
    # local directions [steps, beams, 3]
    d_loc = np.stack([np.cos(az)[:, None] * ce[None], np.sin(az)[:, None] * ce[None],
                      np.broadcast_to(se[None], (len(az), len(el)))], -1)
    R, o = T_w_lidar[:, :3, :3], T_w_lidar[:, :3, 3]
    d_w = np.einsum("sij,sbj->sbi", R, d_loc).reshape(-1, 3)
    o_w = np.repeat(o, len(el), axis=0)
    d1, i1 = static.scene.cast(o_w, d_w, model.max_range_m)
    d2, i2 = dynamic.scene.cast(o_w, d_w, model.max_range_m)
    dist, tri, dyn = nearest_of(d1, i1, d2, i2)
    hit = tri >= 0
    n_rays = len(dist)
    cls = np.zeros(n_rays, np.uint32)
    obj = np.zeros(n_rays, np.uint32)
    mat = np.zeros(n_rays, np.int64)
    cos_inc = np.ones(n_rays)
    for sel, sa in ((hit & ~dyn, static), (hit & dyn, dynamic)):
        t = tri[sel]
        cls[sel], obj[sel], mat[sel] = sa.cls[t], sa.obj[t], sa.mat[t]
        cos_inc[sel] = np.abs(np.sum(sa.scene.normals[t] * d_w[sel], axis=1))
    refl = LIDAR_REFLECTIVITY[mat]
    # dropouts: random, more for dark far grazing surfaces; weather attenuation
    p_near, att = WEATHER_LIDAR[weather]
    rng_r = np.where(hit, dist, model.max_range_m)
    p_drop = model.dropout + 0.4 * (rng_r / model.max_range_m) ** 2 * (1 - refl) + 0.1 * (cos_inc < 0.1)
    keep = hit & (rng.random(n_rays) > p_drop)
    if np.isfinite(att):
        keep &= rng.random(n_rays) < np.exp(-2 * rng_r / att)
    rng_m = dist + rng.normal(0, model.range_noise_m, n_rays) * (1 + rng_r / 60.0)
    intensity = 255 * refl * (0.25 + 0.75 * cos_inc ** 0.8) * rng.uniform(0.85, 1.15, n_rays)
    # weather: spurious returns from drops/flakes close to the sensor
    if p_near > 0:
        spur = rng.random(n_rays) < p_near
        rng_m = np.where(spur, 1.0 + rng.exponential(4.0, n_rays), rng_m)
        keep |= spur
        cls[spur], obj[spur] = OUTLIER_ID, 0
        intensity[spur] = rng.uniform(1, 25, int(spur.sum()))
    keep &= rng_m > 0.5
    idx = np.flatnonzero(keep)
    xyz = d_loc.reshape(-1, 3)[idx] * rng_m[idx, None]
    laser = np.tile(np.arange(len(el)), len(az))[idx]
    toff = np.repeat(model.firing_offsets_s(), len(el))[idx]
    pts = np.column_stack([xyz, np.clip(intensity[idx], 0, 255), laser, toff]).astype(np.float32)
    labels = (cls[idx] & 0xFFFF) | (obj[idx] << 16)
    return pts, labels.astype(np.uint32)
