import numpy as np
from scipy.spatial import cKDTree
from sklearn.cluster import DBSCAN

from pipeline.lidar.refine import RefineConfig, refine
from pipeline.lidar.taxonomy import BUILDING, NOISE, VEGETATION, VEHICLE


def wall(rng, n=3000, x=10.0, length=20.0, height=6.0):
    """Points on the plane x = const (a building facade) with 1 cm noise."""
    return np.c_[np.full(n, x) + rng.normal(0, 0.01, n), rng.uniform(0, length, n), rng.uniform(0, height, n)]


def canopy(rng, n=3000, centre=(0.0, 0.0, 4.0), radius=2.5):
    """Points filling a ball (a porous tree crown)."""
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.asarray(centre) + d * radius * rng.random((n, 1)) ** (1 / 3)


def reference(xyz, labels, cfg):
    """Algorithm 1 written as its loops (per cluster, per vegetation point), for comparison."""
    lab = labels.copy()
    veg = np.flatnonzero(lab == VEGETATION)
    if veg.size >= cfg.min_samples:
        cl = DBSCAN(eps=cfg.eps_m, min_samples=cfg.min_samples).fit_predict(xyz[veg])
        for c in set(cl.tolist()) - {-1}:
            members = xyz[veg[cl == c]]
            if len(members) < cfg.min_cluster_points:
                continue
            lo, hi = members.min(0) + cfg.aabb_margin_m, members.max(0) - cfg.aabb_margin_m
            for k in range(len(lab)):
                if labels[k] in cfg.aabb_relabel and np.all(xyz[k] >= lo) and np.all(xyz[k] <= hi):
                    lab[k] = VEGETATION
    tree = cKDTree(xyz)
    after_aabb = lab.copy()
    for p in np.flatnonzero(after_aabb == VEGETATION):
        nb = tree.query_ball_point(xyz[p], cfg.radius_m)
        if len(nb) <= cfg.min_neighbours:
            continue
        s = np.linalg.svd(xyz[nb] - xyz[nb].mean(0), compute_uv=False)
        if s[0] > 0 and (s[1] / s[0] < cfg.linear_ratio or s[2] / s[1] < cfg.planar_ratio):
            for q in nb:
                if after_aabb[q] == VEGETATION:
                    lab[q] = BUILDING
    return lab


def test_vectorised_refinement_equals_the_loops():
    rng = np.random.default_rng(0)
    xyz = np.vstack([wall(rng, 600), canopy(rng, 600), rng.uniform(-5, 15, (200, 3))])
    labels = rng.choice([NOISE, VEHICLE, VEGETATION, BUILDING], len(xyz), p=[0.2, 0.1, 0.4, 0.3]).astype(np.uint8)
    cfg = RefineConfig(eps_m=0.8, min_cluster_points=20, radius_m=0.8, min_neighbours=8, linear_ratio=0.2,
                       planar_ratio=0.15, aabb_margin_m=0.1)
    ours, stats = refine(xyz, labels, cfg)
    assert np.array_equal(ours, reference(xyz, labels, cfg))
    assert stats.to_building > 0 and stats.to_vegetation > 0


def test_building_patch_labelled_vegetation_is_repaired():
    rng = np.random.default_rng(1)
    xyz = wall(rng)
    truth = np.full(len(xyz), BUILDING, np.uint8)
    labels = truth.copy()
    patch = np.linalg.norm(xyz[:, 1:] - [8.0, 3.0], axis=1) < 2.0
    labels[patch] = VEGETATION
    out, _ = refine(xyz, labels, RefineConfig())
    assert patch.sum() > 100
    assert (out[patch] == BUILDING).mean() > 0.98


def test_building_labels_scattered_in_a_tree_are_repaired_and_vehicles_kept():
    rng = np.random.default_rng(2)
    tree = canopy(rng)
    car = np.c_[rng.uniform(-1, 1, 300), rng.uniform(-0.8, 0.8, 300), rng.uniform(2.0, 2.5, 300)]  # inside the crown box
    xyz = np.vstack([tree, car])
    labels = np.r_[np.full(len(tree), VEGETATION), np.full(len(car), VEHICLE)].astype(np.uint8)
    scattered = np.zeros(len(xyz), bool)
    scattered[: len(tree)] = rng.random(len(tree)) < 0.1
    labels[scattered] = BUILDING
    out, stats = refine(xyz, labels, RefineConfig())
    assert stats.boxes >= 1
    assert (out[scattered] == VEGETATION).mean() > 0.95
    assert np.all(out[len(tree):] == VEHICLE)
    # the crown is not a plane or a line: no vegetation becomes building
    assert (out[: len(tree)] == VEGETATION).mean() > 0.99


def test_mask_limits_the_points_and_empty_input_passes():
    rng = np.random.default_rng(4)
    xyz = wall(rng, 3000, length=10.0)
    labels = np.full(3000, VEGETATION, np.uint8)
    mask = xyz[:, 1] < 5
    out, _ = refine(xyz, labels, RefineConfig(), mask=mask)
    assert np.all(out[~mask] == VEGETATION) and (out[mask] == BUILDING).mean() > 0.9
    out, stats = refine(np.zeros((0, 3)), np.zeros(0, np.uint8))
    assert out.shape == (0,) and stats.tested == 0
    out, _ = refine(xyz, labels, RefineConfig(), mask=np.zeros(3000, bool))
    assert np.array_equal(out, labels)


def test_ball_blocks_give_the_tree_query_neighbourhoods():
    """The blocked dense test finds exactly cKDTree's neighbours, each query once, however the rows are split."""
    from pipeline.lidar.refine import ball_blocks

    rng = np.random.default_rng(3)
    xyz = np.vstack([wall(rng, 400), canopy(rng, 400), rng.uniform(-20, 20, (300, 3))])
    queries = rng.choice(len(xyz), 350, replace=False)
    expected = cKDTree(xyz).query_ball_point(xyz[queries], 1.3)
    for block_m, max_rows in ((0.65, 512), (2.0, 7), (100.0, 1000)):
        seen = np.zeros(len(queries), dtype=int)
        for rows, cand, within in ball_blocks(xyz, queries, 1.3, block_m, max_rows):
            seen[rows] += 1
            for r, w in zip(rows, within, strict=True):
                assert sorted(cand[w].tolist()) == sorted(expected[r])
        assert np.all(seen == 1)
