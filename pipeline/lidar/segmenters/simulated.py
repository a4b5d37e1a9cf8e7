"""Synthetic world only: ground-truth classes with model-like errors, standing in for a network.

Reads ``<sequence>/<groundtruth_dir>/<t_us>.label`` (SemanticKITTI raw ids, instance ids in the upper
16 bits) and corrupts it the way a LiDAR segmentation network errs, among every plausible pair of
classes, with errors that are spatially coherent and grow with range and sparsity:

- **difficulty** of a point: ``(1 + range_gain * r / range_ref_m) * (1 + sparsity_gain * s)`` with
  ``r`` the horizontal range and ``s = max(0, 1 - n / dense_neighbours)``, ``n`` the number of
  non-ground points within ``density_radius_m`` (far and isolated points are hard). Every rate below
  is the rate of an easy (near, dense) point or segment and is multiplied by the difficulty (capped
  at ``max_rate``); a segment's or patch's difficulty is the mean over its points.
- **whole segments** (an instance id of the truth; points without one are split into connected
  pieces ``segment_link_m`` apart): a vehicle labelled building or noise (``vehicle_whole_rate``,
  ``vehicle_to_building_share``), part of a vehicle — its top labelled building or its bottom noise
  (``vehicle_part_rate``, ``vehicle_part_fraction``) —, a fence or low structure labelled vegetation
  (``fence_to_vegetation_rate``), a low vegetation segment (hedge) labelled fence
  (``hedge_to_fence_rate``), a pole / sign / person / other object labelled as the class of the
  nearest other object (``noise_object_rate``), e.g. a pole beside a wall as building.
- **patches** (Voronoi cells of one random seed point per ``patch_m`` voxel): building patches
  labelled vegetation (``building_to_vegetation_rate``), vegetation patches labelled building
  (``vegetation_to_building_rate``), building / vegetation patches labelled noise
  (``object_to_noise_rate``); and at the ``fine_patch_m`` scale: building clusters inside vegetation
  (``vegetation_fine_to_building_rate``) and boundary bleeding, a fine patch taking the class of the
  other object it touches within ``boundary_m`` (``boundary_rate``).
- a few isolated point flips to a random other class (``point_noise_rate``).

Only finite non-ground points are touched. Seeded by the params seed and the scan time, so every run
gives the same errors.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.io.semantickitti import RAW_IDS, read_label
from pipeline.lidar.segmenters import ScanInput
from pipeline.lidar.taxonomy import BUILDING, NOISE, VEGETATION, VEHICLE, class_lut, to_classes

VEGETATION_ID = RAW_IDS["vegetation"]
BUILDING_ID = RAW_IDS["building"]
FENCE_ID = RAW_IDS["fence"]
VEHICLE_ID = RAW_IDS["car"]
NOISE_ID = RAW_IDS["other-object"]
CLASS_ID = np.array([NOISE_ID, VEHICLE_ID, VEGETATION_ID, BUILDING_ID], dtype=np.int64)  # 4-class -> raw id
NOISE_OBJECTS = ("person", "bicyclist", "motorcyclist", "pole", "traffic-sign", "other-object")


def _table() -> dict[str, str]:
    from pipeline.lidar.taxonomy import DEFAULT_TABLES

    return DEFAULT_TABLES["semantickitti"]


def difficulty(xyz: np.ndarray, tree, cfg) -> np.ndarray:
    """[N] >= 1: how hard each of the points [N, 3] is (range and sparsity), see the module doc."""
    r = np.linalg.norm(xyz[:, :2], axis=1)
    n = tree.query_ball_point(xyz, cfg.density_radius_m, return_length=True) if len(xyz) else np.zeros(0)
    sparse = np.clip(1.0 - np.asarray(n, dtype=np.float64) / cfg.dense_neighbours, 0.0, 1.0)
    return (1.0 + cfg.range_gain * r / cfg.range_ref_m) * (1.0 + cfg.sparsity_gain * sparse)


def voronoi_patches(xyz: np.ndarray, size_m: float, rng: np.random.Generator) -> np.ndarray:
    """[N] patch index: each point joins the nearest of one random seed point per ``size_m`` voxel
    (the voxel grid randomly offset), so patches are irregular blobs about ``size_m`` across."""
    from scipy.spatial import cKDTree

    if len(xyz) == 0:
        return np.zeros(0, dtype=np.int64)
    key = np.floor((xyz + rng.uniform(0, size_m, 3)) / size_m).astype(np.int64)
    order = rng.permutation(len(xyz))
    _, first = np.unique(key[order], axis=0, return_index=True)
    seeds = order[first]
    return cKDTree(xyz[seeds]).query(xyz)[1].astype(np.int64)


def segments(xyz: np.ndarray, cls: np.ndarray, inst: np.ndarray, link_m: float) -> np.ndarray:
    """[N] segment index: points of one truth class and instance id; points of instance 0 are split
    into connected pieces (voxels of ``link_m`` touching)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    seg = np.full(len(xyz), -1, dtype=np.int64)
    if len(xyz) == 0:
        return seg
    named = inst > 0
    _, seg[named] = np.unique(np.c_[cls[named], inst[named]], axis=0, return_inverse=True)
    nxt = int(seg.max()) + 1
    for c in np.unique(cls[~named]):
        idx = np.flatnonzero(~named & (cls == c))
        vox, inv = np.unique(np.floor(xyz[idx] / link_m).astype(np.int64), axis=0, return_inverse=True)
        pairs = cKDTree(vox).query_pairs(1.75, output_type="ndarray")  # 26-neighbour voxels
        graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(vox), len(vox)))
        k, comp = connected_components(graph, directed=False)
        seg[idx] = nxt + comp[inv.ravel()]
        nxt += k
    return seg


def _group_mean(group: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    return np.bincount(group, values, minlength=n) / np.maximum(np.bincount(group, minlength=n), 1)


def add_errors(xyz: np.ndarray, raw_ids: np.ndarray, rng: np.random.Generator, cfg,
               instance_ids: np.ndarray | None = None, usable: np.ndarray | None = None) -> np.ndarray:
    """Corrupt raw SemanticKITTI ids [N] of points [N, 3] (``cfg``: the ``label_lidar.simulated``
    rates); ``instance_ids`` [N] (0: none) and ``usable`` [N] (the points that may change) are
    optional. Returns the corrupted copy."""
    from scipy.spatial import cKDTree

    ids = np.asarray(raw_ids).astype(np.int64)
    out = ids.copy()
    usable = np.ones(len(ids), dtype=bool) if usable is None else np.asarray(usable, dtype=bool)
    idx = np.flatnonzero(usable)
    if idx.size == 0:
        return out.astype(raw_ids.dtype)
    p = np.asarray(xyz, dtype=np.float64)[idx]
    src = ids[idx]
    cls = to_classes(src, class_lut("semantickitti", _table())).astype(np.int64)
    inst = np.zeros(idx.size, np.int64) if instance_ids is None else np.asarray(instance_ids, np.int64)[idx]
    new = src.copy()
    tree = cKDTree(p)
    diff = difficulty(p, tree, cfg)

    def rate(base: float, d: np.ndarray) -> np.ndarray:
        return np.minimum(base * d, cfg.max_rate)

    # isolated flips to a random other class
    flip = rng.random(idx.size) < rate(cfg.point_noise_rate, diff)
    new[flip] = CLASS_ID[(cls[flip] + rng.integers(1, 4, int(flip.sum()))) % 4]

    # fine patches: boundary bleeding, and building clusters inside vegetation
    fine = voronoi_patches(p, cfg.fine_patch_m, rng)
    nf = int(fine.max()) + 1
    fine_d = _group_mean(fine, diff, nf)
    bleed = (rng.random(nf) < rate(cfg.boundary_rate, fine_d))[fine]
    if bleed.any():
        k = min(8, idx.size)
        dist, nb = tree.query(p[bleed], k=k, distance_upper_bound=cfg.boundary_m)
        nb = nb.reshape(-1, k)
        ok = np.isfinite(dist.reshape(-1, k))
        other = np.where(ok, cls[np.where(ok, nb, 0)], -1)
        other = np.where(other == cls[bleed][:, None], -1, other)
        first = np.argmax(other >= 0, axis=1)  # the nearest neighbour of another class, if any
        take = other[np.arange(len(first)), first]
        rows = np.flatnonzero(bleed)[take >= 0]
        new[rows] = CLASS_ID[take[take >= 0]]
    fine_veg = (rng.random(nf) < rate(cfg.vegetation_fine_to_building_rate, fine_d))[fine] & (cls == VEGETATION)
    new[fine_veg] = BUILDING_ID

    # patches: building <-> vegetation, objects -> noise
    patch = voronoi_patches(p, cfg.patch_m, rng)
    npt = int(patch.max()) + 1
    patch_d = _group_mean(patch, diff, npt)
    for c, target, base in ((BUILDING, VEGETATION_ID, cfg.building_to_vegetation_rate),
                            (VEGETATION, BUILDING_ID, cfg.vegetation_to_building_rate),
                            (BUILDING, NOISE_ID, cfg.object_to_noise_rate),
                            (VEGETATION, NOISE_ID, cfg.object_to_noise_rate)):
        hit = (rng.random(npt) < rate(base, patch_d))[patch] & (cls == c)
        new[hit] = target

    # whole segments and parts of segments
    seg = segments(p, cls, inst, cfg.segment_link_m)
    ns = int(seg.max()) + 1
    seg_d = _group_mean(seg, diff, ns)
    seg_cls = np.zeros(ns, np.int64)
    seg_cls[seg] = cls
    seg_src = np.zeros(ns, np.int64)
    seg_src[seg] = src
    zmin = np.full(ns, np.inf)
    zmax = np.full(ns, -np.inf)
    np.minimum.at(zmin, seg, p[:, 2])
    np.maximum.at(zmax, seg, p[:, 2])
    u_whole, u_kind, u_part, u_frac = (rng.random(ns) for _ in range(4))
    vehicle = seg_cls == VEHICLE
    # part of a vehicle: the top (roof of a van or bus) as building, or the bottom (wheels) as noise
    part = vehicle & (u_part < rate(cfg.vehicle_part_rate, seg_d))
    top = u_kind < 0.5
    frac = cfg.vehicle_part_fraction * (0.5 + u_frac)  # share of the height, about vehicle_part_fraction
    height = zmax - zmin
    z = p[:, 2]
    upper = part[seg] & top[seg] & (z > (zmax - frac * height)[seg])
    lower = part[seg] & ~top[seg] & (z < (zmin + frac * height)[seg])
    new[upper] = BUILDING_ID
    new[lower] = NOISE_ID
    # a whole vehicle as building or noise
    whole = vehicle & (u_whole < rate(cfg.vehicle_whole_rate, seg_d))
    new[whole[seg]] = np.where(u_kind < cfg.vehicle_to_building_share, BUILDING_ID, NOISE_ID)[seg[whole[seg]]]
    # a fence as vegetation; a low vegetation segment (hedge) as fence
    fence = (seg_src == FENCE_ID) & (u_whole < rate(cfg.fence_to_vegetation_rate, seg_d))
    new[fence[seg]] = VEGETATION_ID
    hedge = ((seg_cls == VEGETATION) & (height < cfg.hedge_max_height_m)
             & (u_whole < rate(cfg.hedge_to_fence_rate, seg_d)))
    new[hedge[seg]] = FENCE_ID
    # a pole, sign or person as the class of the nearest other object
    objects = np.isin(seg_src, [RAW_IDS[n] for n in NOISE_OBJECTS])
    obj = objects & (u_whole < rate(cfg.noise_object_rate, seg_d))
    objects_pts = cls != NOISE
    if obj.any() and objects_pts.any():
        centre = np.stack([_group_mean(seg, p[:, k], ns) for k in range(3)], 1)[obj]
        near = cls[objects_pts][cKDTree(p[objects_pts]).query(centre)[1]]
        lab = np.zeros(ns, np.int64)
        lab[np.flatnonzero(obj)] = CLASS_ID[near]
        new[obj[seg]] = lab[seg[obj[seg]]]
    out[idx] = new
    return out.astype(raw_ids.dtype)


class SimulatedSegmenter:
    taxonomy = "semantickitti"

    def __init__(self, cfg):
        self.cfg = cfg

    def __call__(self, scan: ScanInput) -> np.ndarray:
        path = Path(scan.sequence_root) / self.cfg.groundtruth_dir / f"{scan.t_us}.label"
        raw, inst = read_label(path, scan.points.shape[0])
        rng = np.random.default_rng([int(self.cfg.seed), int(scan.t_us)])
        xyz = np.where(scan.finite[:, None], scan.points[:, :3], 0.0).astype(np.float64)
        return add_errors(xyz, raw.astype(np.int32), rng, self.cfg, instance_ids=inst,
                          usable=scan.finite & ~scan.ground)


def build(cfg) -> SimulatedSegmenter:
    return SimulatedSegmenter(cfg)
