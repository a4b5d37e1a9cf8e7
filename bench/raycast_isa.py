"""Do Embree's instruction sets change radseg's ray casting? SSE4.2 against AVX2 (and AVX-512 where the CPU has it).

Embree picks its widest kernels from the CPU, and embreex, which the simulator uses, gives no way to cap them, so a
machine with AVX-512 and one with AVX2 only run different kernels (README "Reproducible on other machines").
Embree's own C API does take a cap (``max_isa`` in the device configuration): ``pipeline.sim.embree_isa.IsaScene``
opens the Embree library that embreex ships through ctypes with that cap. On one machine, then, the kernels can be
compared directly, which is the difference two machines see.

Two checks, for each capped instruction set against AVX2 (the kernels of this repository's reference machine):
1. rays from street level on the default synthetic city's LiDAR scene: how many of Embree's own float32 hit
   distances differ bit for bit, how many hit another triangle, and how many of ``RayScene.cast``'s float64
   distances (recomputed from the hit triangle's plane) differ;
2. a short synthetic sequence (the tests' tiny world, 3 s at rest and 14 m driven) written through each instruction
   set, with the float64 distance and with Embree's own: how many of its files differ from the AVX2 run's bytes.

    PYTHONPATH=$PWD python bench/raycast_isa.py             # about 30 s on one core
    PYTHONPATH=$PWD python bench/raycast_isa.py --rays 50000 --no-sequence
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import sys
import tempfile
import time
from pathlib import Path
from unittest import mock

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import stages  # noqa: E402,F401  the stages' CPU code paths, pinned before numpy loads (stages/cpu_pins.py)

# isort: split
import numpy as np  # noqa: E402
from raycast_agreement import street_rays  # noqa: E402  (bench/, beside this script)

from pipeline.sim.embree_isa import cpu_isas  # noqa: E402

REFERENCE = "avx2"


def compare_rays(tris: np.ndarray, origins: np.ndarray, dirs: np.ndarray, isas: list[str]) -> dict[str, dict]:
    """Per instruction set, against AVX2: hits, Embree's own distance, triangle and RayScene.cast's distance."""
    from pipeline.sim.raycast import RayScene

    runs = {}
    for isa in [REFERENCE, *isas]:
        scene = RayScene(tris, embree_config=f"max_isa={isa}")
        raw, _ = scene.embree_hits(origins, dirs)
        runs[isa] = (raw, *scene.cast(origins, dirs))
    ref_raw, ref_d, ref_t = runs[REFERENCE]
    out = {}
    for isa in isas:
        raw, d, t = runs[isa]
        out[isa] = {"rays": len(origins), "hits": int(np.isfinite(d).sum()),
                    "embree_distance_differs": int(np.sum(raw != ref_raw)),
                    "triangle_differs": int(np.sum(t != ref_t)),
                    "float64_distance_differs": int(np.sum(d != ref_d))}
    return out


def _digests(folder: Path) -> dict[str, str]:
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def compare_sequence(isas: list[str]) -> dict[str, dict]:
    """A tiny sequence written through each instruction set, with and without the float64 distance: how many of
    its files differ from the AVX2 run's (same distance mode)."""
    from pipeline.sim import simulate_sequence
    from pipeline.sim.profiles import tiny_profile
    from pipeline.sim.raycast import RayScene

    cfg = tiny_profile(num_sequences=1)
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for exact in (True, False):
            digests = {}
            for isa in [REFERENCE, *isas]:
                scene = functools.partial(RayScene, embree_config=f"max_isa={isa}", float64_distance=exact)
                folder = Path(tmp) / f"{isa}-{exact}"
                folder.mkdir()
                with mock.patch("pipeline.sim.writer.RayScene", scene):
                    seq = simulate_sequence(cfg, cfg.sequences[0], folder, progress=False)
                digests[isa] = _digests(seq)
            for isa in isas:
                differ = sorted(k for k, v in digests[isa].items() if digests[REFERENCE].get(k) != v)
                kinds = sorted({k.split("/")[0] for k in differ})
                out.setdefault(isa, {})["float64" if exact else "embree"] = {
                    "files": len(digests[isa]), "differ": len(differ), "folders": kinds}
    return out


def main(argv: list[str] | None = None) -> dict:
    from pipeline.sim.dataset import city_parts
    from stages.common import load_params

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--rays", type=int, default=200_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-sequence", action="store_true", help="skip the tiny sequence (check 2)")
    args = ap.parse_args(argv)
    available = cpu_isas()
    if REFERENCE not in available:
        raise SystemExit("this CPU has no AVX2: nothing to compare with")
    isas = [i for i in available if i != REFERENCE]
    cfg = load_params(args.params).simulate
    tris = city_parts(cfg.world_seed, cfg.world_size_m, 1.0)[0].arrays()[0]
    origins, dirs = street_rays(args.rays, cfg.world_size_m, args.seed)
    print(f"instruction sets compared with {REFERENCE}: {', '.join(isas)}"
          + ("" if "avx512" in isas else " (this CPU has no AVX-512)"))
    t0 = time.perf_counter()
    rays = compare_rays(tris, origins, dirs, isas)
    print(f"1. default city, LiDAR scene ({len(tris)} triangles), {args.rays} rays from street level "
          f"({time.perf_counter() - t0:.0f} s):")
    for isa, r in rays.items():
        print(f"   {isa} vs {REFERENCE}: {r['hits']} hits; Embree's own float32 distance differs on "
              f"{r['embree_distance_differs']}, the triangle on {r['triangle_differs']}, RayScene.cast's float64 "
              f"distance on {r['float64_distance_differs']}")
    result = {"rays": rays}
    if not args.no_sequence:
        t0 = time.perf_counter()
        result["sequence"] = seq = compare_sequence(isas)
        print(f"2. tiny sequence written through each instruction set ({time.perf_counter() - t0:.0f} s):")
        for isa, r in seq.items():
            for mode, label in (("embree", "Embree's own distance"), ("float64", "the float64 distance")):
                m = r[mode]
                print(f"   {isa} vs {REFERENCE}, {label}: {m['differ']} of {m['files']} files differ"
                      + (f" (in {', '.join(m['folders'])})" if m["folders"] else ""))
    return result


if __name__ == "__main__":
    main()
