"""Small ray-cast LiDAR scenes with per-point truth, for tests and benchmarks (not the simulator).

A spinning lidar at ``sensor_height_m`` above flat ground casts ``beams x azimuths`` rays into
axis-aligned boxes (buildings, vehicles, fences, trunks, poles) and porous spheres (tree
canopies: a ray crossing one stops inside it with probability ``porosity_hit`` at a random depth).
Points are in the lidar frame ([N, 6] float32 like a Boreas ``.bin``); truth is SemanticKITTI raw ids.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.io.semantickitti import RAW_IDS


@dataclass
class Scene:
    boxes: list[tuple[np.ndarray, np.ndarray, int]] = field(default_factory=list)  # (lo [3], hi [3], raw id)
    spheres: list[tuple[np.ndarray, float, int]] = field(default_factory=list)  # (centre [3], radius, raw id)
    ground_z: float = 0.0


def random_scene(rng: np.random.Generator, extent_m: float = 60.0, buildings: int = 8, cars: int = 10,
                 trees: int = 20) -> Scene:
    """A street-like scene around the origin (ground at z = 0; the road along x is kept clear)."""
    sc = Scene()
    for _ in range(buildings):
        side = rng.choice([-1, 1])
        x0 = rng.uniform(-extent_m, extent_m - 20)
        y0 = side * rng.uniform(12, 25)
        lo = np.array([x0, min(y0, y0 + side * 12), 0.0])
        hi = np.array([x0 + rng.uniform(8, 20), max(y0, y0 + side * 12), rng.uniform(4, 15)])
        sc.boxes.append((lo, hi, RAW_IDS["building"]))
    slots = rng.permutation(int(2 * extent_m // 8))[:cars]  # 8 m parking slots, both sides
    for k in range(cars):
        x0 = -extent_m + 8.0 * (slots[k] // 2) * 2 + rng.uniform(0, 2)
        y0 = (1 if slots[k] % 2 else -1) * 3.5 - (2.0 if slots[k] % 2 == 0 else 0.0)
        length, width, height = rng.uniform(3.8, 5.0), rng.uniform(1.7, 2.0), rng.uniform(1.4, 1.8)
        sc.boxes.append((np.array([x0, y0, 0.15]), np.array([x0 + length, y0 + width, height]), RAW_IDS["car"]))
    for _ in range(trees):
        x0, y0 = rng.uniform(-extent_m, extent_m), rng.choice([-1, 1]) * rng.uniform(9, 12)
        r = rng.uniform(2.0, 3.5)
        trunk_h = rng.uniform(2.0, 3.0)
        sc.boxes.append((np.array([x0 - 0.15, y0 - 0.15, 0.0]), np.array([x0 + 0.15, y0 + 0.15, trunk_h]),
                         RAW_IDS["trunk"]))
        sc.spheres.append((np.array([x0, y0, trunk_h + r * 0.8]), r, RAW_IDS["vegetation"]))
    sc.boxes.append((np.array([-extent_m, 28.0, 0.0]), np.array([extent_m, 28.1, 1.5]), RAW_IDS["fence"]))
    sc.boxes.append((np.array([5.0, -6.5, 0.0]), np.array([5.15, -6.35, 6.0]), RAW_IDS["pole"]))
    return sc


def cast(scene: Scene, rng: np.random.Generator, beams: int = 64, azimuths: int = 2048,
         elev_deg: tuple[float, float] = (-24.9, 2.0), sensor_height_m: float = 1.73,
         max_range_m: float = 100.0, range_noise_m: float = 0.02, porosity_hit: float = 0.6
         ) -> tuple[np.ndarray, np.ndarray]:
    """Ray-cast the scene: points [N, 6] float32 (lidar frame) and truth [N] int32 raw ids."""
    el = np.radians(np.linspace(elev_deg[0], elev_deg[1], beams))
    az = np.linspace(0, 2 * np.pi, azimuths, endpoint=False)
    el_g, az_g = np.meshgrid(el, az, indexing="ij")
    d = np.stack([np.cos(el_g) * np.cos(az_g), np.cos(el_g) * np.sin(az_g), np.sin(el_g)], -1).reshape(-1, 3)
    o = np.array([0.0, 0.0, sensor_height_m])
    best = np.full(d.shape[0], np.inf)
    label = np.zeros(d.shape[0], dtype=np.int32)
    with np.errstate(divide="ignore", invalid="ignore"):
        tg = (scene.ground_z - o[2]) / d[:, 2]
    hit = (tg > 0) & (tg < best)
    best[hit], label[hit] = tg[hit], RAW_IDS["road"]
    inv = 1.0 / np.where(d == 0, 1e-12, d)
    for lo, hi, rid in scene.boxes:
        t1, t2 = (lo - o) * inv, (hi - o) * inv
        tn, tf = np.minimum(t1, t2).max(1), np.maximum(t1, t2).min(1)
        hit = (tf >= tn) & (tn > 0) & (tn < best)
        best[hit], label[hit] = tn[hit], rid
    for c, r, rid in scene.spheres:
        oc = o - c
        b = d @ oc
        disc = b * b - (oc @ oc - r * r)
        ok = disc > 0
        sq = np.sqrt(np.where(ok, disc, 0.0))
        t0, t1 = -b - sq, -b + sq
        stop = ok & (t0 > 0) & (rng.random(d.shape[0]) < porosity_hit)
        t = t0 + rng.random(d.shape[0]) * (t1 - t0)
        hit = stop & (t < best)
        best[hit], label[hit] = t[hit], rid
    keep = best < max_range_m
    t = best[keep] + rng.normal(0, range_noise_m, keep.sum())
    xyz = o + d[keep] * t[:, None] - np.array([0.0, 0.0, sensor_height_m])  # lidar frame: origin at the sensor
    beam = np.repeat(np.arange(beams), azimuths)[keep]
    pts = np.zeros((xyz.shape[0], 6), dtype=np.float32)
    pts[:, :3] = xyz
    pts[:, 3] = rng.uniform(0, 1, xyz.shape[0])
    pts[:, 4] = beam
    pts[:, 5] = np.tile(np.linspace(0, 0.1, azimuths, endpoint=False), beams)[keep]
    return pts, label[keep]
