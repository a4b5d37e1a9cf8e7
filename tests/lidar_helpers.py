"""Tiny Boreas-layout sequences with lidar ground truth, written with pipeline.io (for the label tests)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.io.boreas import write_calib, write_lidar_bin
from pipeline.io.radar_png import RadarScan, azimuth_to_encoder, write_radar_png
from pipeline.io.semantickitti import write_label
from pipeline.lidar.testscene import cast, random_scene

# Boreas-like: radar 0.3 m below the lidar, radar z down (x forward, y right, z down)
T_RADAR_LIDAR = np.array([[1.0, 0, 0, 0], [0, -1.0, 0, 0], [0, 0, -1.0, -0.3], [0, 0, 0, 1]])


def write_tiny_sequence(root: Path, seed: int = 0, scans: int = 3, beams: int = 32, azimuths: int = 512,
                        t0_us: int = 1_600_000_000_000_000, extra: dict[int, np.ndarray] | None = None) -> list[int]:
    """Write ``scans`` ray-cast lidar scans (+ truth, one radar scan, calibration); returns the scan times.

    ``extra`` maps a scan index to an [N, 6] array that replaces that scan (truth all "road").
    """
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, extent_m=35.0, buildings=5, cars=5, trees=10)
    times = [t0_us + 100_000 * i for i in range(scans)]
    for i, t in enumerate(times):
        if extra and i in extra:
            pts = np.asarray(extra[i], dtype=np.float32)
            truth = np.full(len(pts), 40, dtype=np.int32)
        else:
            pts, truth = cast(scene, rng, beams=beams, azimuths=azimuths)
        write_lidar_bin(root / "lidar" / f"{t}.bin", pts)
        write_label(root / "groundtruth" / "lidar" / f"{t}.label", truth, np.zeros_like(truth))
    a, r = 16, 2000  # 2000 bins of 0.0596 m: the radar reaches 119.2 m
    az = np.arange(a) / a * 2 * np.pi
    scan = RadarScan(t_us=times[0], azimuth_t_us=times[0] + np.arange(a, dtype=np.int64) * 1000,
                     encoder=azimuth_to_encoder(az), valid=np.ones(a, bool),
                     power=rng.integers(0, 255, (a, r)).astype(np.uint8), resolution_m=0.0596)
    write_radar_png(root / "radar" / f"{times[0]}.png", scan)
    write_calib(root / "calib" / "T_radar_lidar.txt", T_RADAR_LIDAR)
    write_calib(root / "calib" / "T_applanix_lidar.txt", np.eye(4))
    return times
