"""A tiny moving-ego world for the radar segmentation tests and bench: Boreas folder + labels.zarr.

Objects are discs (vegetation), small boxes (vehicles) and large boxes (buildings) in a local
ENU frame; LiDAR points lie on their outlines at several heights, with per-point times of a
10 Hz spin; radar power is bright inside objects plus speckle, with per-azimuth times.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image

from pipeline.io.boreas import PoseTable, rpy_from_rot, write_calib, write_lidar_bin, write_poses_csv
from pipeline.io.radar_png import RadarScan, azimuth_to_encoder, write_radar_png
from pipeline.radarseg.se3 import inverse
from pipeline.store import atomic_store, write_ragged

T0 = 1_600_000_000_000_000  # old Boreas resolution (0.0596 m)
E0, N0 = 620_000.0, 4_848_000.0
T_RADAR_LIDAR = np.array([[1.0, 0, 0, 0.1], [0, -1, 0, 0], [0, 0, -1, 0.2], [0, 0, 0, 1]])
OBJECTS = [  # class, kind, cx, cy, size a, size b (box: half lengths; disc: radius)
    (3, "box", 15.0, 14.0, 8.0, 3.0), (3, "box", 25.0, -16.0, 6.0, 4.0), (2, "disc", 5.0, -9.0, 2.5, 0),
    (2, "disc", 30.0, 9.0, 3.0, 0), (1, "box", 12.0, -4.0, 2.2, 0.9), (1, "box", -8.0, 4.0, 2.2, 0.9),
    (3, "box", -20.0, -12.0, 5.0, 3.0), (2, "disc", -12.0, 12.0, 2.0, 0),
]
POWER = {1: 200, 2: 130, 3: 240}


def T_enu_lidar(t_us: np.ndarray, speed: float = 6.0, yaw_rate: float = 0.15) -> np.ndarray:
    s = (np.asarray(t_us, dtype=np.int64) - T0) * 1e-6
    yaw = yaw_rate * s
    T = np.tile(np.eye(4), (len(s), 1, 1))
    c, si = np.cos(yaw), np.sin(yaw)
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -si, si, c
    T[:, 0, 3] = E0 + speed * np.sin(yaw_rate * s) / yaw_rate
    T[:, 1, 3] = N0 + speed * (1 - np.cos(yaw_rate * s)) / yaw_rate
    T[:, 2, 3] = 100.0
    return T


def T_enu_radar(t_us: np.ndarray) -> np.ndarray:
    return T_enu_lidar(t_us) @ inverse(T_RADAR_LIDAR)


def inside(xy_local: np.ndarray) -> np.ndarray:
    """[N] bitmask (1 vehicle, 2 vegetation, 4 building) of points in the local (E0, N0) frame."""
    out = np.zeros(len(xy_local), dtype=np.uint8)
    for c, kind, cx, cy, a, b in OBJECTS:
        dx, dy = xy_local[:, 0] - cx, xy_local[:, 1] - cy
        hit = (dx**2 + dy**2 <= a**2) if kind == "disc" else ((np.abs(dx) <= a) & (np.abs(dy) <= b))
        out[hit] |= 1 << (c - 1)
    return out


def outline_points(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    pts, cls = [], []
    for c, kind, cx, cy, a, b in OBJECTS:
        n = 300
        if kind == "disc":
            th = rng.uniform(0, 2 * np.pi, n)
            xy = np.stack([cx + a * np.cos(th), cy + a * np.sin(th)], 1)
        else:
            u = rng.uniform(-1, 1, n)
            side = rng.integers(0, 4, n)
            xy = np.stack([np.where(side < 2, u * a, np.where(side == 2, a, -a)),
                           np.where(side < 2, np.where(side == 0, b, -b), u * b)], 1) + [cx, cy]
        z = rng.uniform(-1.0, 2.0, n)
        pts.append(np.column_stack([xy, z]))
        cls.append(np.full(n, c, np.uint8))
    return np.concatenate(pts), np.concatenate(cls)


def write_world(root: Path, labels_path: Path, radar_scans: int = 4, azimuths: int = 64, bins: int = 640,
                seed: int = 0) -> tuple[Path, Path]:
    """Write ``root`` (Boreas layout, with groundtruth/radar) and the ``labels_path`` zarr store; returns both."""
    rng = np.random.default_rng(seed)
    radar_t = T0 + 125_000 + np.arange(radar_scans) * 250_000
    lidar_t = T0 + np.arange(radar_scans * 5 // 2 + 3) * 100_000
    res = 0.0596
    for t in radar_t:
        az = np.arange(azimuths) * 2 * np.pi / azimuths
        az_t = t - 125_000 + (np.arange(azimuths) * 250_000) // azimuths
        r = (np.arange(bins) + 0.5) * res
        T = T_enu_radar(az_t)  # [A, 4, 4]
        p = np.stack([np.cos(az)[:, None] * r, np.sin(az)[:, None] * r, np.zeros((azimuths, bins))], -1)
        enu = np.einsum("aij,arj->ari", T[:, :3, :3], p) + T[:, None, :3, 3]
        bits = inside((enu[..., :2] - [E0, N0]).reshape(-1, 2)).reshape(azimuths, bins)
        power = rng.integers(0, 60, (azimuths, bins)).astype(np.int64)
        for c, v in POWER.items():
            power = np.where(bits & (1 << (c - 1)), v - rng.integers(0, 30, power.shape), power)
        scan = RadarScan(t_us=int(t), azimuth_t_us=az_t.astype(np.int64), encoder=azimuth_to_encoder(az),
                         valid=np.ones(azimuths, bool), power=power.astype(np.uint8), resolution_m=res)
        write_radar_png(root / "radar" / f"{t}.png", scan)
        (root / "groundtruth" / "radar").mkdir(parents=True, exist_ok=True)
        Image.fromarray(bits).save(root / "groundtruth" / "radar" / f"{t}.png")
    labels, keeps = [], []
    for t in lidar_t:
        world, cls = outline_points(rng)
        noise = np.column_stack([rng.uniform(-30, 30, (100, 2)), rng.uniform(-1, 1, 100)])
        world = np.concatenate([world, noise])
        cls = np.concatenate([cls, np.zeros(100, np.uint8)])
        # point time from its azimuth in the lidar at scan time, then the point seen from the lidar then
        T_l = T_enu_lidar(np.array([t]))[0]
        enu = np.column_stack([world[:, :2] + [E0, N0], world[:, 2] + 100.0])
        loc = (inverse(T_l) @ np.column_stack([enu, np.ones(len(enu))]).T).T[:, :3]
        off_s = (np.mod(np.arctan2(loc[:, 1], loc[:, 0]), 2 * np.pi) / (2 * np.pi) - 0.5) * 0.1
        T_p = inverse(T_enu_lidar(t + np.round(off_s * 1e6).astype(np.int64)))
        xyz = np.einsum("nij,nj->ni", T_p[:, :3, :3], enu) + T_p[:, :3, 3]
        pts = np.column_stack([xyz, np.zeros((len(xyz), 2)), off_s]).astype(np.float32)
        write_lidar_bin(root / "lidar" / f"{t}.bin", pts)
        labels.append(cls)
        keeps.append(np.abs(xyz[:, 2]) < 5.0)
    for name, times in (("radar", radar_t), ("lidar", lidar_t)):
        T = T_enu_radar(times) if name == "radar" else T_enu_lidar(times)
        roll, pitch, head = rpy_from_rot(T[:, :3, :3])
        write_poses_csv(root / "applanix" / f"{name}_poses.csv", PoseTable(
            t_us=times.astype(np.int64), xyz_enu_m=T[:, :3, 3], vel_enu_mps=np.zeros((len(times), 3)),
            rpy_rad=np.stack([roll, pitch, head], 1), angvel_sensor_rps=np.zeros((len(times), 3))))
    write_calib(root / "calib" / "T_radar_lidar.txt", T_RADAR_LIDAR)
    write_calib(root / "calib" / "T_applanix_lidar.txt", np.eye(4))
    with atomic_store(labels_path) as g:
        g.create_array("t_us", data=lidar_t.astype(np.int64), chunks=(len(lidar_t),))
        write_ragged(g, "label", labels)
        write_ragged(g, "keep", keeps)
    return root, labels_path
