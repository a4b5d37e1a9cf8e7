"""Dataset I/O speed on one core: Boreas radar PNGs (400 x 3360) and 128-beam lidar .bin scans.

Targets (issue 2): radar >= 100 scans/s, lidar >= 200 scans/s. Run: python bench/bench_io.py

Radar decode speed depends on the PNG row filters the writer chose for the content: rows filtered
None/Sub/Up take the libdeflate fast path, Paeth rows go through OpenCV (libpng). Pillow picks Sub/Up
for this bench's synthetic noise image but Paeth for most rows of the default world's scans, so the
default world's own files are timed too when ``data/raw`` holds them (they are the honest figure).
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from pipeline.io.boreas import read_lidar_bin, write_lidar_bin  # noqa: E402
from pipeline.io.radar_png import RadarScan, azimuth_to_encoder, read_radar_png, write_radar_png  # noqa: E402

T0 = 1_717_400_000_000_000


def realistic_power(rng: np.random.Generator, a: int = 400, r: int = 3360) -> np.ndarray:
    """Speckled noise floor with a few bright returns, like a Navtech scan (compresses like one)."""
    p = rng.rayleigh(12.0, size=(a, r))
    for _ in range(300):
        i, j = rng.integers(0, a), rng.integers(0, r)
        p[i, j: j + 20] += rng.uniform(60, 200)
    return np.clip(p, 0, 255).astype(np.uint8)


def main(n_radar: int = 40, n_lidar: int = 40) -> None:
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        for i in range(n_radar):
            t = T0 + i * 250_000
            scan = RadarScan(t_us=t, azimuth_t_us=t + np.arange(400, dtype=np.int64) * 625,
                             encoder=azimuth_to_encoder(np.arange(400) * 2 * np.pi / 400),
                             valid=np.ones(400, bool), power=realistic_power(rng), resolution_m=0.04381)
            write_radar_png(d / f"{t}.png", scan)
        radar_sets = {"bench image (Sub/Up rows: fast path)": sorted(d.glob("*.png"))}
        raw = Path(__file__).resolve().parents[1] / "data" / "raw"
        world = sorted(raw.glob("*/radar/*.png"))[:n_radar] if raw.is_dir() else []
        if world:
            radar_sets["default world (mostly Paeth rows: OpenCV)"] = world
        for name, radar_files in radar_sets.items():
            size_mb = sum(p.stat().st_size for p in radar_files) / len(radar_files) / 1e6
            t0 = time.perf_counter()
            for p in radar_files:
                read_radar_png(p)
            dt = time.perf_counter() - t0
            n = len(radar_files)
            print(f"radar PNG 400x3360 read, {name}: {n / dt:.1f} scans/s ({1e3 * dt / n:.2f} ms/scan, "
                  f"{size_mb:.2f} MB/file) [target >= 100]")

        pts = rng.normal(size=(128 * 1800, 6)).astype(np.float32)
        for i in range(n_lidar):
            write_lidar_bin(d / f"{T0 + i * 100_000}.bin", pts)
        lidar_files = sorted(d.glob("*.bin"))
        t0 = time.perf_counter()
        for p in lidar_files:
            read_lidar_bin(p)
        dt = time.perf_counter() - t0
        print(f"lidar .bin 128 beams x 1800 steps (230k points) read: {n_lidar / dt:.1f} scans/s "
              f"({1e3 * dt / n_lidar:.2f} ms/scan) [target >= 200]")


if __name__ == "__main__":
    main()
