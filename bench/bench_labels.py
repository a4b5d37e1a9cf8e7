"""Speed of the lidar label stages on 64-beam ray-cast scans, one core.

Prints scans/s for segment_ground (Patchwork++ + FOV filter), label_lidar with the geometric
segmenter, and refine_labels (Algorithm 1, on simulated-segmenter labels; both refinement scopes),
with the settings of params.yaml.
Targets (issue 4): segment_ground >= 20, refine >= 5, geometric >= 5 scans/s.
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.lidar.fov import in_radar_fov  # noqa: E402
from pipeline.lidar.ground import GroundSegmenter, finite_mask  # noqa: E402
from pipeline.lidar.refine import refine  # noqa: E402
from pipeline.lidar.segmenters import ScanInput, get_segmenter  # noqa: E402
from pipeline.lidar.segmenters.simulated import add_errors  # noqa: E402
from pipeline.lidar.taxonomy import class_lut, to_classes  # noqa: E402
from pipeline.lidar.testscene import cast, random_scene  # noqa: E402
from stages.common import load_params  # noqa: E402
from stages.refine_labels import refine_config  # noqa: E402

T_RADAR_LIDAR = np.array([[1.0, 0, 0, 0], [0, -1.0, 0, 0], [0, 0, -1.0, -0.3], [0, 0, 0, 1]])


def rate(fn, items) -> float:
    fn(items[0])  # warm-up
    t = time.perf_counter()
    for it in items:
        fn(it)
    return len(items) / (time.perf_counter() - t)


def main(n: int = 6) -> None:
    p = load_params(Path(__file__).resolve().parents[1] / "params.yaml")
    for azimuths in (1024, 2048):
        run(p, n, azimuths)


def run(p, n: int, azimuths: int) -> None:
    rng = np.random.default_rng(0)
    scans = [cast(random_scene(rng), rng, beams=64, azimuths=azimuths) for _ in range(n)]
    print(f"== {n} scans of {np.mean([len(s[0]) for s in scans]):.0f} points (64 beams x {azimuths} azimuths)")
    pw = GroundSegmenter()
    fov_cfg = p.segment_ground.fov

    def seg_ground(s):
        fin = finite_mask(s[0])
        return pw(s[0], fin), in_radar_fov(s[0], T_RADAR_LIDAR, fov_cfg.half_vfov_deg, fov_cfg.max_range_m or 147.0) & fin

    print(f"segment_ground: {rate(seg_ground, scans):6.1f} scans/s (target >= 20)")
    flags = [seg_ground(s) for s in scans]
    inputs = [ScanInput(s[0], finite_mask(s[0]), f[0], 0, Path(".")) for s, f in zip(scans, flags, strict=True)]
    geo = get_segmenter("geometric", p.label_lidar.geometric)
    print(f"label_lidar geometric: {rate(geo, inputs):6.1f} scans/s (target >= 5)")
    lut = class_lut("semantickitti", p.label_lidar.class_map.semantickitti)
    sim = p.label_lidar.simulated
    labels = [to_classes(add_errors(s[0][:, :3].astype(float), s[1], rng, sim, usable=~f[0]), lut)
              for s, f in zip(scans, flags, strict=True)]
    rcfg = refine_config(p.refine_labels)
    for scope in ("fov", "nonground"):
        items = [(s[0], lab, (~f[0] & f[1]) if scope == "fov" else ~f[0])
                 for s, f, lab in zip(scans, flags, labels, strict=True)]
        mark = " <- params.yaml" if scope == p.refine_labels.scope else ""
        print(f"refine_labels scope={scope}: {rate(lambda it: refine(it[0][:, :3], it[1], rcfg, it[2]), items):6.1f}"
              f" scans/s (target >= 5; {np.mean([it[2].sum() for it in items]):.0f} points/scan take part){mark}")


if __name__ == "__main__":
    main()
