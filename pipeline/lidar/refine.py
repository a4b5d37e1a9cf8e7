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


def _blocks(q: np.ndarray, size_m: float, max_rows: int, min_rows: int = 64) -> list[np.ndarray]:
    """Indices of the query points [Q, 3] in compact groups: split at the median of the widest axis
    until a group has at most ``max_rows`` points and spans at most ``size_m``, or has ``min_rows`` or
    fewer (sparse points stay together, so a sparse scan is a few dense tests, not hundreds of tiny ones)."""
    out, todo = [], [np.arange(len(q))]
    while todo:
        idx = todo.pop()
        if idx.size == 0:
            continue
        ext = np.ptp(q[idx], axis=0)
        if idx.size <= max_rows and (ext.max() <= size_m or idx.size <= min_rows):
            out.append(idx)
            continue
        axis = int(np.argmax(ext))
        order = idx[np.argsort(q[idx, axis], kind="stable")]
        half = order.size // 2
        todo += [order[half:], order[:half]]
    return out


def ball_blocks(xyz: np.ndarray, queries: np.ndarray, radius_m: float, block_m: float | None = None,
                max_rows: int = 256):
    """Yield (rows, cand, within) for the query points xyz[queries], a block of nearby ones at a time.

    ``rows`` index ``queries``, ``cand`` index ``xyz`` and ``within`` [len(rows), len(cand)] bool
    is |xyz[queries[rows]] - xyz[cand]| <= radius_m, computed as (dx² + dy²) + dz², which gives
    cKDTree.query_ball_point's neighbour sets (a test compares). Candidates are the points inside the
    block's bounding box grown by the radius: on dense lidar scans most of them are neighbours, so
    the dense test wastes little and, unlike a tree query, builds no Python lists (refinement of
    124k-point scans 2.4x faster, ``bench/bench_labels.py``).
    """
    block_m = radius_m if block_m is None else block_m
    q = xyz[queries]
    by_x = np.argsort(xyz[:, 0], kind="stable")
    xs = xyz[by_x, 0]
    r2 = radius_m * radius_m
    for rows in _blocks(q, block_m, max_rows):
        qq = q[rows]
        lo, hi = qq.min(0) - radius_m, qq.max(0) + radius_m
        cand = by_x[np.searchsorted(xs, lo[0], side="left"):np.searchsorted(xs, hi[0], side="right")]
        pc = xyz[cand]
        box = np.all((pc >= lo) & (pc <= hi), axis=1)
        cand, pc = cand[box], pc[box]
        d = qq[:, 0, None] - pc[None, :, 0]
        d2 = d * d
        d = qq[:, 1, None] - pc[None, :, 1]
        d2 += d * d
        d = qq[:, 2, None] - pc[None, :, 2]
        d2 += d * d
        yield rows, cand, d2 <= r2


def structure_step(xyz: np.ndarray, labels: np.ndarray, cfg: RefineConfig, stats: RefineStats) -> np.ndarray:
    """Step 2 on [N, 3] points and [N] uint8 labels; returns new labels.

    The neighbourhood means and second moments of a block of nearby vegetation points come from
    one product within [B, C] @ moments [C, 9] (``ball_blocks``); the test runs per block and the
    vegetation neighbours of the structured rows are relabelled.
    """
    out = labels.copy()
    is_veg = labels == VEGETATION
    veg = np.flatnonzero(is_veg)
    if veg.size == 0:
        return out
    c = xyz - xyz.mean(0)  # centred for precision
    moments = np.column_stack([c, c[:, [0, 0, 0, 1, 1, 2]] * c[:, [0, 1, 2, 1, 2, 2]]])  # [N, 9]
    hit = np.zeros(len(xyz), dtype=bool)
    for _, cand, within in ball_blocks(xyz, veg, cfg.radius_m):
        count = within.sum(1)
        tested = count > cfg.min_neighbours
        stats.tested += int(tested.sum())
        if not tested.any():
            continue
        sub = within[tested]
        sums = (sub.astype(np.float64) @ moments[cand]) / count[tested, None]  # means of x, y, z, xx, xy, ...
        mean = sums[:, :3]
        second = sums[:, [3, 4, 5, 4, 6, 7, 5, 7, 8]].reshape(-1, 3, 3)
        cov = second - mean[:, :, None] * mean[:, None, :]
        lam = np.clip(np.linalg.eigvalsh(cov), 0.0, None)  # ascending: lam3 <= lam2 <= lam1
        s3, s2, s1 = np.sqrt(lam[:, 0]), np.sqrt(lam[:, 1]), np.sqrt(lam[:, 2])
        with np.errstate(divide="ignore", invalid="ignore"):
            structured = ((s2 < cfg.linear_ratio * s1) | (s3 < cfg.planar_ratio * s2)) & (s1 > 0)
        stats.structured += int(structured.sum())
        if structured.any():
            hit[cand[sub[structured].any(0)]] = True
    hit &= is_veg
    out[hit] = BUILDING
    stats.to_building += int(hit.sum())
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
