"""Synthetic world only: ground-truth classes with model-like errors, standing in for a network.

Reads ``<sequence>/<groundtruth_dir>/<t_us>.label`` (SemanticKITTI raw ids) and adds the two
failure modes the paper repairs: (1) patches of building points labelled vegetation (whole
discs of radius ``patch_radius_m`` around random building points, until about
``building_patch_fraction`` of the building points are hit); (2) building labels scattered
inside vegetation (a random ``veg_scatter_fraction`` of the vegetation points). Seeded by the
params seed and the scan time, so every run gives the same errors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.io.semantickitti import RAW_IDS, read_label
from pipeline.lidar.segmenters import ScanInput
from pipeline.lidar.taxonomy import BUILDING, VEGETATION, class_lut, to_classes

VEGETATION_ID = RAW_IDS["vegetation"]
BUILDING_ID = RAW_IDS["building"]


def add_errors(xyz: np.ndarray, raw_ids: np.ndarray, rng: np.random.Generator, building_patch_fraction: float,
               patch_radius_m: float, veg_scatter_fraction: float, usable: np.ndarray | None = None) -> np.ndarray:
    """Corrupt raw SemanticKITTI ids [N] of points [N, 3]; returns the corrupted copy."""
    from scipy.spatial import cKDTree

    ids = raw_ids.copy()
    cls = to_classes(raw_ids, class_lut("semantickitti", _table()))
    usable = np.ones(len(ids), dtype=bool) if usable is None else usable
    building = np.flatnonzero((cls == BUILDING) & usable)
    vegetation = np.flatnonzero((cls == VEGETATION) & usable)
    if building.size and building_patch_fraction > 0:
        tree = cKDTree(xyz[building])
        hit = np.zeros(building.size, dtype=bool)
        target = building_patch_fraction * building.size
        for _ in range(10_000):  # one disc per iteration; stops when enough points are hit
            if hit.sum() >= target:
                break
            centre = xyz[building[rng.integers(building.size)]]
            hit[tree.query_ball_point(centre, patch_radius_m)] = True
        ids[building[hit]] = VEGETATION_ID
    if vegetation.size and veg_scatter_fraction > 0:
        pick = rng.random(vegetation.size) < veg_scatter_fraction
        ids[vegetation[pick]] = BUILDING_ID
    return ids


def _table() -> dict[str, str]:
    from pipeline.lidar.taxonomy import DEFAULT_TABLES

    return DEFAULT_TABLES["semantickitti"]


class SimulatedSegmenter:
    taxonomy = "semantickitti"

    def __init__(self, cfg):
        self.cfg = cfg

    def __call__(self, scan: ScanInput) -> np.ndarray:
        path = Path(scan.sequence_root) / self.cfg.groundtruth_dir / f"{scan.t_us}.label"
        raw, _ = read_label(path, scan.points.shape[0])
        rng = np.random.default_rng([int(self.cfg.seed), int(scan.t_us)])
        xyz = np.where(scan.finite[:, None], scan.points[:, :3], 0.0).astype(np.float64)
        return add_errors(xyz, raw, rng, self.cfg.building_patch_fraction, self.cfg.patch_radius_m,
                          self.cfg.veg_scatter_fraction, usable=scan.finite & ~scan.ground)


def build(cfg) -> SimulatedSegmenter:
    return SimulatedSegmenter(cfg)
