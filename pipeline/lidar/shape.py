"""Vectorised neighbourhood shape features and voxel helpers shared by the geometric segmenter."""

from __future__ import annotations

import numpy as np


def voxelize(xyz: np.ndarray, size_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Voxel keys of points [N, 3]: (unique keys [V, 3] int64, inverse [N] voxel index of each point)."""
    keys = np.floor(xyz / size_m).astype(np.int64)
    if keys.shape[0] == 0:
        return keys, np.zeros(0, dtype=np.int64)
    lo = keys.min(0)
    span = keys.max(0) - lo + 1
    code = ((keys[:, 0] - lo[0]) * span[1] + (keys[:, 1] - lo[1])) * span[2] + (keys[:, 2] - lo[2])
    _, first, inverse = np.unique(code, return_index=True, return_inverse=True)  # 1-D: faster than axis=0
    return keys[first], inverse.reshape(-1)


def voxel_means(xyz: np.ndarray, inverse: np.ndarray, num_voxels: int) -> np.ndarray:
    """[V, 3] centroid of each voxel."""
    count = np.bincount(inverse, minlength=num_voxels).astype(np.float64)
    return np.stack([np.bincount(inverse, xyz[:, k], minlength=num_voxels) for k in range(3)], 1) / count[:, None]


def shape_features(xyz: np.ndarray, i: np.ndarray, j: np.ndarray, weight: np.ndarray | None = None) -> dict:
    """Eigen features of each point's neighbourhood given by pairs (i, j).

    Returns dict of [M] arrays: ``count``, ``s1 >= s2 >= s3`` (singular-value scale, sqrt of the
    covariance eigenvalues), ``linearity`` (s1-s2)/s1, ``planarity`` (s2-s3)/s1, ``scatter`` s3/s1,
    ``normal_z`` |z| of the smallest-eigenvalue direction.
    """
    m = xyz.shape[0]
    w = np.ones(i.size) if weight is None else weight[j]
    d = xyz[j] - xyz[i]
    n = np.bincount(i, w, minlength=m)
    mean = np.stack([np.bincount(i, w * d[:, k], minlength=m) for k in range(3)], 1) / np.maximum(n, 1e-12)[:, None]
    cov = np.empty((m, 3, 3))
    for a in range(3):
        for b in range(a, 3):
            cov[:, a, b] = cov[:, b, a] = np.bincount(i, w * d[:, a] * d[:, b], minlength=m) / np.maximum(n, 1e-12)
    cov -= mean[:, :, None] * mean[:, None, :]
    lam, vec = np.linalg.eigh(cov)
    s = np.sqrt(np.clip(lam, 0.0, None))
    s3, s2, s1 = s[:, 0], s[:, 1], s[:, 2]
    safe = np.where(s1 > 0, s1, 1.0)
    return {
        "count": np.bincount(i, minlength=m),
        "s1": s1, "s2": s2, "s3": s3,
        "linearity": np.where(s1 > 0, (s1 - s2) / safe, 0.0),
        "planarity": np.where(s1 > 0, (s2 - s3) / safe, 0.0),
        "scatter": np.where(s1 > 0, s3 / safe, 0.0),
        "normal_z": np.abs(vec[:, 2, 0]),
    }


def radius_pairs(xyz: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """All (i, j) with |xyz[i] - xyz[j]| <= radii[i] (a per-point radius), i == j included.

    Queries are grouped by radius (levels a factor sqrt(2) apart), one tree search per level.
    """
    from scipy.spatial import cKDTree

    tree = cKDTree(xyz)
    radii = np.asarray(radii, dtype=np.float64)
    level = np.ceil(2 * np.log2(radii / radii.min())).astype(np.int64) if radii.size else radii.astype(np.int64)
    out_i, out_j = [], []
    for lv in np.unique(level):
        q = np.flatnonzero(level == lv)
        pairs = cKDTree(xyz[q]).sparse_distance_matrix(tree, float(radii[q].max()), output_type="ndarray")
        i, j = q[pairs["i"]], pairs["j"].astype(np.int64)
        ok = pairs["v"] <= radii[i]
        out_i.append(i[ok])
        out_j.append(j[ok])
    if not out_i:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(out_i), np.concatenate(out_j)


def components(num: int, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    """[num] connected-component id of each node of the undirected graph with edges (i, j)."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    order = np.argsort(i, kind="stable")
    indptr = np.concatenate([[0], np.cumsum(np.bincount(i, minlength=num))])
    graph = csr_matrix((np.ones(i.size, dtype=np.int8), j[order], indptr), shape=(num, num))
    return connected_components(graph, directed=False)[1].astype(np.int64)
