"""A segmenter without weights: clusters of non-ground points classified by shape.

1. Height above ground: z minus the z of the nearest ground point (in x, y); points lower than
   ``low_height_m`` (curbs, ground remnants) are other-object.
2. Clusters: connected components of ``voxel_m`` voxel centroids closer than ``cluster_voxel_m``,
   a radius that grows in proportion to range beyond ``ref_range_m`` (scans thin out with range).
3. Whole clusters: too few points -> other-object; a footprint (oriented by PCA in x, y),
   top and bottom like a vehicle -> car (truck if longer than 7 m); thin and tall -> pole.
4. The rest, per voxel, from the eigen features of its ``feature_radius_m`` neighbourhood (growing
   beyond ``feature_ref_range_m``): scattered, or sparse (few neighbour voxels) and high ->
   vegetation; vertical surface -> building, or fence where its x, y column is lower than
   ``building_min_height_m``; high horizontal surface -> building; linear -> pole; anything
   else -> building in a tall column, other-object otherwise. One weighted majority vote over the
   same neighbourhood smooths the result.
Output: SemanticKITTI raw ids, lidar frame z up.
"""

from __future__ import annotations

import numpy as np

from pipeline.io.semantickitti import RAW_IDS
from pipeline.lidar.segmenters import ScanInput
from pipeline.lidar.shape import components, radius_pairs, shape_features, voxel_means, voxelize

CAR, TRUCK, BUILDING, FENCE = RAW_IDS["car"], RAW_IDS["truck"], RAW_IDS["building"], RAW_IDS["fence"]
VEGETATION, POLE, OTHER = RAW_IDS["vegetation"], RAW_IDS["pole"], RAW_IDS["other-object"]


def height_above_ground(xyz: np.ndarray, ground_xyz: np.ndarray, fallback_z: float) -> np.ndarray:
    """[N] z above the nearest ground point in (x, y); ``z - fallback_z`` when there is no ground."""
    from scipy.spatial import cKDTree

    if ground_xyz.shape[0] == 0:
        return xyz[:, 2] - fallback_z
    step = max(1, ground_xyz.shape[0] // 20000)
    g = ground_xyz[::step]
    _, k = cKDTree(g[:, :2]).query(xyz[:, :2])
    return xyz[:, 2] - g[k, 2]


def _cluster_boxes(xy: np.ndarray, cluster: np.ndarray, num: int) -> tuple[np.ndarray, np.ndarray]:
    """Footprint long and short side [C] of each cluster, along its principal axes in x, y."""
    cnt = np.maximum(np.bincount(cluster, minlength=num), 1).astype(np.float64)
    mean = np.stack([np.bincount(cluster, xy[:, k], minlength=num) for k in range(2)], 1) / cnt[:, None]
    d = xy - mean[cluster]
    sxx = np.bincount(cluster, d[:, 0] ** 2, minlength=num)
    syy = np.bincount(cluster, d[:, 1] ** 2, minlength=num)
    sxy = np.bincount(cluster, d[:, 0] * d[:, 1], minlength=num)
    theta = 0.5 * np.arctan2(2 * sxy, sxx - syy)
    c, s = np.cos(theta)[cluster], np.sin(theta)[cluster]
    u = d[:, 0] * c + d[:, 1] * s
    v = -d[:, 0] * s + d[:, 1] * c
    ext = []
    for a in (u, v):
        hi = np.full(num, -np.inf)
        lo = np.full(num, np.inf)
        np.maximum.at(hi, cluster, a)
        np.minimum.at(lo, cluster, a)
        ext.append(hi - lo)
    return np.maximum(ext[0], ext[1]), np.minimum(ext[0], ext[1])


class GeometricSegmenter:
    taxonomy = "semantickitti"

    def __init__(self, cfg, sensor_height_m: float = 1.723):
        self.cfg = cfg
        self.sensor_height_m = sensor_height_m

    def __call__(self, scan: ScanInput) -> np.ndarray:
        n = scan.points.shape[0]
        out = np.zeros(n, dtype=np.int32)  # ground and non-finite points stay "unlabeled"
        sel = np.flatnonzero(scan.finite & ~scan.ground)
        if sel.size == 0:
            return out
        out[sel] = self.classify(scan.points[sel, :3].astype(np.float64),
                                 scan.points[scan.finite & scan.ground, :3].astype(np.float64))
        return out

    def classify(self, xyz: np.ndarray, ground_xyz: np.ndarray) -> np.ndarray:
        """SemanticKITTI raw ids [M] for non-ground points [M, 3] given ground points [G, 3]."""
        cfg = self.cfg
        hag = height_above_ground(xyz, ground_xyz, -self.sensor_height_m)
        ids = np.full(xyz.shape[0], OTHER, dtype=np.int32)  # low points: curbs, ground remnants
        up = hag >= cfg.low_height_m
        if up.any():
            ids[up] = self._classify_raised(xyz[up], hag[up])
        return ids

    def _classify_raised(self, xyz: np.ndarray, hag: np.ndarray) -> np.ndarray:
        cfg = self.cfg
        # --- voxels, with neighbourhoods that widen beyond ref_range_m (scans thin out with range)
        fkeys, finv = voxelize(xyz, cfg.voxel_m)
        centre = voxel_means(xyz, finv, fkeys.shape[0])
        weight = np.bincount(finv, minlength=fkeys.shape[0]).astype(np.float64)
        rng_m = np.hypot(centre[:, 0], centre[:, 1])
        ci, cj = radius_pairs(centre, cfg.cluster_voxel_m * np.maximum(1.0, rng_m / cfg.ref_range_m))
        cluster = components(fkeys.shape[0], ci, cj)[finv]
        i, j = radius_pairs(centre, cfg.feature_radius_m * np.maximum(1.0, rng_m / cfg.feature_ref_range_m))
        f = shape_features(centre, i, j, weight)
        # --- clusters
        num = int(cluster.max()) + 1
        size = np.bincount(cluster, minlength=num)
        top = np.full(num, -np.inf)
        bottom = np.full(num, np.inf)
        np.maximum.at(top, cluster, hag)
        np.minimum.at(bottom, cluster, hag)
        length, width = _cluster_boxes(xyz[:, :2], cluster, num)
        small = size < cfg.min_cluster_points
        vehicle = (~small & (length >= cfg.vehicle_length_m[0]) & (length <= cfg.vehicle_length_m[1])
                   & (width >= cfg.vehicle_width_m[0]) & (width <= cfg.vehicle_width_m[1])
                   & (top >= cfg.vehicle_height_m[0]) & (top <= cfg.vehicle_height_m[1]) & (bottom < 0.8))
        pole = ~small & ~vehicle & (length <= cfg.pole_max_width_m) & (top > 2.0)
        vhag = np.zeros(fkeys.shape[0])
        np.maximum.at(vhag, finv, hag)
        # local top: highest point of the voxel's x, y column (cluster_voxel_m cells)
        col = np.floor(centre[:, :2] / cfg.cluster_voxel_m).astype(np.int64)
        _, cinv2 = np.unique(col, axis=0, return_inverse=True)
        cinv2 = cinv2.reshape(-1)
        coltop = np.full(cinv2.max() + 1, -np.inf)
        np.maximum.at(coltop, cinv2, vhag)
        tall = coltop[cinv2] >= cfg.building_min_height_m
        surface = f["planarity"] > cfg.planar_thr
        lab = np.where(tall, BUILDING, OTHER).astype(np.int32)  # neither surface nor scatter
        lab[surface & (f["normal_z"] < 0.5)] = FENCE
        lab[surface & (f["normal_z"] < 0.5) & tall] = BUILDING
        lab[surface & (f["normal_z"] >= 0.5) & (vhag > 2.5)] = BUILDING
        lab[(f["linearity"] > 0.8) & ~surface] = POLE
        lab[f["scatter"] > cfg.scatter_thr] = VEGETATION
        lab[~surface & (f["count"] <= cfg.sparse_max_neighbours) & (vhag > 2.0)] = VEGETATION  # porous crowns
        lab = _majority(lab, i, j, weight)
        ids = lab[finv]
        ids[vehicle[cluster]] = np.where(length[cluster] > 7.0, TRUCK, CAR)[vehicle[cluster]]
        ids[pole[cluster]] = POLE
        ids[small[cluster]] = OTHER
        return ids


def _majority(lab: np.ndarray, i: np.ndarray, j: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Weighted majority label over each voxel's neighbourhood (pairs i, j)."""
    uniq, code = np.unique(lab, return_inverse=True)
    k = uniq.size
    votes = np.bincount(i * k + code[j], weight[j], minlength=lab.size * k).reshape(lab.size, k)
    return uniq[votes.argmax(1)]


def build(cfg, sensor_height_m: float = 1.723) -> GeometricSegmenter:
    return GeometricSegmenter(cfg, sensor_height_m)
