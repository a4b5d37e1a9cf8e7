"""The paper's label refinement (Algorithm 1), vectorised.

Step 1 (AABB): DBSCAN over the vegetation points; each cluster with at least
``min_cluster_points`` points gets its axis-aligned box (shrunk by ``aabb_margin_m`` on every
side) and the points inside it, of the classes in ``aabb_relabel``, become vegetation.

Step 2 (structure): for every point p that is vegetation after step 1, its neighbourhood P is
all points (any label, p included) within ``radius_m``. If |P| > ``min_neighbours``, the
singular values s1 >= s2 >= s3 of the centred P decide: linear if s2/s1 < ``linear_ratio``,
planar if s3/s2 < ``planar_ratio``; if either holds, the vegetation points of P become building.
The loop of Algorithm 1 runs over the vegetation set fixed after step 1 and the structure test
depends only on positions, so evaluating every p at once gives the same result as the loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import chain

import numpy as np

from pipeline.lidar.taxonomy import BUILDING, NOISE, VEGETATION


@dataclass
class RefineConfig:
    eps_m: float = 1.5  # DBSCAN neighbourhood radius
    min_samples: int = 5  # DBSCAN core-point count
    min_cluster_points: int = 10  # clusters smaller than this get no box
    aabb_margin_m: float = 0.0  # shrink each box by this much on every side
    aabb_relabel: tuple[int, ...] = field(default=(NOISE, BUILDING))  # classes a box may turn into vegetation
    radius_m: float = 1.6  # neighbourhood radius r of the structure test
    min_neighbours: int = 10  # n: the test runs when |P| > n
    linear_ratio: float = 0.05  # linear if s2/s1 below this
    planar_ratio: float = 0.1  # planar if s3/s2 below this
    aabb: bool = True  # run step 1
    structure: bool = True  # run step 2


@dataclass
class RefineStats:
    boxes: int = 0
    to_vegetation: int = 0
    tested: int = 0
    structured: int = 0
    to_building: int = 0


def aabb_step(xyz: np.ndarray, labels: np.ndarray, cfg: RefineConfig, stats: RefineStats) -> np.ndarray:
    """Step 1 on [N, 3] points and [N] uint8 labels; returns new labels."""
    from sklearn.cluster import DBSCAN

    out = labels.copy()
    veg = np.flatnonzero(labels == VEGETATION)
    if veg.size < max(cfg.min_cluster_points, cfg.min_samples):
        return out
    cluster = DBSCAN(eps=cfg.eps_m, min_samples=cfg.min_samples).fit_predict(xyz[veg])
    # per-cluster box corners by sorting once (no loop over points); label -1 is DBSCAN noise
    order = np.argsort(cluster, kind="stable")
    sorted_c = cluster[order]
    ids, starts, sizes = np.unique(sorted_c, return_index=True, return_counts=True)
    big = (ids >= 0) & (sizes >= cfg.min_cluster_points)
    cand = np.flatnonzero(np.isin(labels, cfg.aabb_relabel))
    if not big.any() or cand.size == 0:
        return out
    pts = xyz[veg][order]
    lo = np.stack([np.minimum.reduceat(pts[:, k], starts) for k in range(3)], 1)[big] + cfg.aabb_margin_m
    hi = np.stack([np.maximum.reduceat(pts[:, k], starts) for k in range(3)], 1)[big] - cfg.aabb_margin_m
    valid = np.all(hi >= lo, axis=1)
    lo, hi = lo[valid], hi[valid]
    stats.boxes += int(valid.sum())
    cxyz = xyz[cand]
    inside = np.zeros(cand.size, dtype=bool)
    for b in range(lo.shape[0]):  # one vectorised test per box
        inside |= np.all((cxyz >= lo[b]) & (cxyz <= hi[b]), axis=1)
    out[cand[inside]] = VEGETATION
    stats.to_vegetation += int(inside.sum())
    return out


def structure_step(xyz: np.ndarray, labels: np.ndarray, cfg: RefineConfig, stats: RefineStats) -> np.ndarray:
    """Step 2 on [N, 3] points and [N] uint8 labels; returns new labels.

    The neighbourhood means and second moments of every vegetation point come from one sparse
    product A [V, N] @ moments [N, 9]; the rows that are tested and the points they relabel are
    picked by masks over A's column array, never by sparse row indexing (which copied A twice and
    took a third of the step on 124k-point scans).
    """
    from scipy.sparse import csr_matrix
    from scipy.spatial import cKDTree

    out = labels.copy()
    veg = np.flatnonzero(labels == VEGETATION)
    if veg.size == 0:
        return out
    # A [V, N]: A[q, j] = 1 where point j lies within r of vegetation point q (q itself included)
    nbrs = cKDTree(xyz).query_ball_point(xyz[veg], cfg.radius_m, return_sorted=False)  # grouped by query: CSR order
    count = np.fromiter(map(len, nbrs), dtype=np.int64, count=veg.size)
    idx = np.int32 if max(len(xyz), int(count.sum())) < 2**31 else np.int64  # scipy's index dtype: no copy
    cols = np.fromiter(chain.from_iterable(nbrs), dtype=idx, count=int(count.sum()))
    del nbrs
    tested = count > cfg.min_neighbours
    stats.tested += int(tested.sum())
    if not tested.any():
        return out
    indptr = np.concatenate([[0], np.cumsum(count)]).astype(idx)
    A = csr_matrix((np.ones(cols.size), cols, indptr), shape=(veg.size, len(xyz)))
    c = xyz - xyz.mean(0)  # centred for precision
    moments = np.column_stack([c, c[:, [0, 0, 0, 1, 1, 2]] * c[:, [0, 1, 2, 1, 2, 2]]])  # [N, 9]
    sel = np.flatnonzero(tested)
    sums = np.asarray(A @ moments)[sel] / count[sel, None]  # per-neighbourhood means of x, y, z, xx, xy, ...
    mean = sums[:, :3]
    second = sums[:, [3, 4, 5, 4, 6, 7, 5, 7, 8]].reshape(-1, 3, 3)
    cov = second - mean[:, :, None] * mean[:, None, :]
    lam = np.clip(np.linalg.eigvalsh(cov), 0.0, None)  # ascending: lam3 <= lam2 <= lam1
    s3, s2, s1 = np.sqrt(lam[:, 0]), np.sqrt(lam[:, 1]), np.sqrt(lam[:, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        linear = s2 < cfg.linear_ratio * s1
        planar = s3 < cfg.planar_ratio * s2
    structured = np.zeros(veg.size, dtype=bool)
    structured[sel] = (linear | planar) & (s1 > 0)
    stats.structured += int(structured.sum())
    hit = np.unique(cols[np.repeat(structured, count)])
    hit = hit[labels[hit] == VEGETATION]
    out[hit] = BUILDING
    stats.to_building += int(hit.size)
    return out


def refine(xyz: np.ndarray, labels: np.ndarray, cfg: RefineConfig | None = None,
           mask: np.ndarray | None = None) -> tuple[np.ndarray, RefineStats]:
    """Algorithm 1 on points [N, 3] (any metric frame) with 4-class labels [N] uint8.

    Only points where ``mask`` is True take part (are clustered, boxed, neighbours, relabelled);
    the others keep their labels. Returns (refined labels [N] uint8, counts of what changed).
    """
    cfg = cfg or RefineConfig()
    stats = RefineStats()
    labels = np.asarray(labels, dtype=np.uint8)
    out = labels.copy()
    idx = np.arange(len(labels)) if mask is None else np.flatnonzero(mask)
    if idx.size == 0:
        return out, stats
    p = np.asarray(xyz[idx, :3], dtype=np.float64)
    lab = labels[idx]
    if cfg.aabb:
        lab = aabb_step(p, lab, cfg, stats)
    if cfg.structure:
        lab = structure_step(p, lab, cfg, stats)
    out[idx] = lab
    return out, stats
