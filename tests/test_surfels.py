"""Oriented surface points: weighted statistics against numpy, normals, validity."""

from __future__ import annotations

import numpy as np

from pipeline.odometry.surfels import compute_surfels, eig2x2


def test_eig2x2_matches_numpy_eigh():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(200, 2, 2))
    C = A @ np.transpose(A, (0, 2, 1))
    C[:5, 0, 1] = C[:5, 1, 0] = 0.0  # already diagonal
    lo, hi, v = eig2x2(C)
    w, V = np.linalg.eigh(C)
    np.testing.assert_allclose(lo, w[:, 0], atol=1e-10)
    np.testing.assert_allclose(hi, w[:, 1], atol=1e-10)
    np.testing.assert_allclose(np.abs(np.sum(v * V[:, :, 0], axis=1)), 1.0, atol=1e-8)


def test_weighted_mean_and_covariance_of_one_cluster():
    rng = np.random.default_rng(1)
    xy = rng.normal([1.4, 1.6], [0.3, 0.05], size=(40, 2))  # elongated along x, inside one 3 m cell
    inten = rng.uniform(61, 250, 40)
    s = compute_surfels(xy, inten, resolution_m=3.0, z_min=60.0)
    assert len(s) == 1
    w = inten - 60.0
    np.testing.assert_allclose(s.mean_m[0], np.average(xy, axis=0, weights=w), atol=1e-12)
    np.testing.assert_allclose(s.cov_m2[0], np.cov(xy.T, aweights=w, bias=True), atol=1e-12)
    assert abs(s.normal[0, 1]) > 0.99  # normal across the elongation
    assert s.count[0] == 40


def test_wall_normals_and_validity():
    rng = np.random.default_rng(2)
    t = rng.uniform(0, 30, 300)
    wall = np.stack([t, 2.0 * t + 5], 1) + rng.normal(0, 0.05, (300, 2))
    sparse = np.array([[100.0, 100.0], [100.5, 100.2], [101.0, 99.8]])  # 3 points: too few
    s = compute_surfels(np.r_[wall, sparse], np.full(303, 120.0), resolution_m=3.0, z_min=60.0)
    assert len(s) > 5
    assert np.all(np.linalg.norm(s.mean_m - [100, 100], axis=1) > 10)
    d = np.array([1.0, 2.0]) / np.sqrt(5)
    assert np.all(np.abs(s.normal @ d) < 0.1)  # normals perpendicular to the wall
    assert np.all(s.count >= 6)


def test_degenerate_neighbourhood_is_invalid():
    xy = np.tile([[1.0, 1.0]], (10, 1))  # all points identical: no shape
    assert len(compute_surfels(xy, np.full(10, 100.0), resolution_m=3.0, z_min=60.0)) == 0
    assert len(compute_surfels(np.zeros((0, 2)), np.zeros(0), resolution_m=3.0, z_min=60.0)) == 0
