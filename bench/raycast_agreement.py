"""Does Embree's first hit agree with an independent float64 ray-triangle intersection?

The synthetic world's LiDAR and radar are ray-cast with Embree (``pipeline/sim/raycast.py``), which picks its
AVX2 or AVX-512 kernels from the CPU and cannot be capped through embreex (README "Reproducible on other
machines"), and the kernels round the float32 hit distance differently. ``RayScene.cast`` therefore keeps only
Embree's hit triangle and recomputes the distance in float64 from that triangle's plane. This probe measures, on
the default synthetic city's LiDAR scene, how Embree compares with a second implementation of the same
intersection: a brute-force float64 Moller-Trumbore test over every triangle, on rays from street-level points in
LiDAR-like directions.

It prints how many rays' raw Embree float32 distances differ bit for bit from the reference's, how many hit another
triangle (or hit where the other misses), how many of ``RayScene.cast``'s distances differ from the same plane
distance taken on the reference's triangle (nonzero only where the triangles differ), and the largest gap between
``RayScene.cast`` and the reference's own distance.

    PYTHONPATH=$PWD python bench/raycast_agreement.py            # 1200 rays, about 2-3 min on one core
    PYTHONPATH=$PWD python bench/raycast_agreement.py --rays 300
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import stages  # noqa: E402,F401  the stages' CPU code paths, pinned before numpy loads (stages/cpu_pins.py)

# isort: split
import numpy as np  # noqa: E402


def first_hits_float64(origins: np.ndarray, dirs: np.ndarray, tris: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distance, triangle index; inf / -1 for a miss) of each ray's first hit, by a float64 Moller-Trumbore test
    against every triangle (brute force: the reference, not a ray caster)."""
    v0, e1, e2 = tris[:, 0], tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    dist = np.full(len(origins), np.inf)
    index = np.full(len(origins), -1)
    for i, (o, d) in enumerate(zip(origins, dirs, strict=True)):
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-12
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = o - v0
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ d) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
        if hit.any():
            j = np.flatnonzero(hit)[np.argmin(t[hit])]
            dist[i], index[i] = t[j], j
    return dist, index


def street_rays(n: int, world_size_m: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` rays (origins, unit directions) from 1.8 m above points in the middle two thirds of the city, in
    LiDAR-like directions (any azimuth, elevation -25 to 15 degrees)."""
    rng = np.random.default_rng(seed)
    half = 0.33 * world_size_m
    origins = np.c_[rng.uniform(-half, half, (n, 2)), np.full(n, 1.8)]
    az, el = rng.uniform(0, 2 * np.pi, n), np.deg2rad(rng.uniform(-25, 15, n))
    return origins, np.c_[np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]


def main(argv: list[str] | None = None) -> dict:
    from pipeline.sim.dataset import city_parts
    from pipeline.sim.raycast import RayScene
    from stages.common import load_params

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--rays", type=int, default=1200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    cfg = load_params(args.params).simulate
    tris = city_parts(cfg.world_seed, cfg.world_size_m, 1.0)[0].arrays()[0]
    tris = tris.astype(np.float32).astype(np.float64)  # the vertices Embree is given
    origins, dirs = street_rays(args.rays, cfg.world_size_m, args.seed)
    origins, dirs = (a.astype(np.float32).astype(np.float64) for a in (origins, dirs))  # what Embree is given
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)

    scene = RayScene(tris)
    t0 = time.perf_counter()
    d_e, i_e = scene.cast(origins, dirs)
    t_e = time.perf_counter() - t0
    raw_d, _ = scene.embree_hits(origins, dirs)
    t0 = time.perf_counter()
    d_r, i_r = first_hits_float64(origins, dirs, tris)
    t_r = time.perf_counter() - t0
    hit_r = i_r >= 0
    p_r = np.full(len(origins), np.inf)  # the recomputation of RayScene.cast, on the reference's triangle
    p_r[hit_r] = scene.plane_distance(origins[hit_r], dirs[hit_r], i_r[hit_r], d_r[hit_r])
    both = np.isfinite(d_e) & np.isfinite(d_r)
    out = {"triangles": len(tris), "rays": args.rays, "hits": int(np.isfinite(d_e).sum()),
           "float32_distance_differs": int(np.sum(raw_d.astype(np.float32) != d_r.astype(np.float32))),
           "hit_or_miss_differs": int(np.sum(np.isfinite(d_e) != np.isfinite(d_r))),
           "triangle_differs": int(np.sum(i_e != i_r)),
           "plane_distance_differs": int(np.sum(d_e != p_r)),
           "max_gap_to_reference_m": float(np.max(np.abs(d_e[both] - d_r[both]), initial=0.0))}
    print(f"default city, LiDAR scene: {out['triangles']} triangles; {out['rays']} rays from street level, "
          f"{out['hits']} hits (Embree {t_e:.2f} s, float64 reference {t_r:.0f} s)")
    print(f"  Embree's own float32 hit distance differs bit for bit: {out['float32_distance_differs']} rays")
    print(f"  hit where the other misses: {out['hit_or_miss_differs']}; another triangle: {out['triangle_differs']}")
    print(f"  RayScene.cast's float64 plane distance differs from the same on the reference's triangle: "
          f"{out['plane_distance_differs']} rays")
    print(f"  largest gap between RayScene.cast and the reference's distance: {out['max_gap_to_reference_m']:.2e} m")
    return out


if __name__ == "__main__":
    main()
