"""Scan-to-keyframes registration: recovers a known planar motion; robust losses; the rotation prior."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.odometry import se2
from pipeline.odometry.registration import (
    RegistrationConfig,
    make_keyframe,
    register,
    robust_cost,
    robust_weight,
)
from pipeline.odometry.surfels import compute_surfels


def _wall_points(rng: np.random.Generator, n_walls: int = 25, per_wall: int = 120) -> np.ndarray:
    pts = []
    for _ in range(n_walls):
        c = rng.uniform(-40, 40, 2)
        ang = rng.uniform(0, np.pi)
        t = rng.uniform(-6, 6, per_wall)
        pts.append(c + t[:, None] * [np.cos(ang), np.sin(ang)] + rng.normal(0, 0.03, (per_wall, 2)))
    return np.concatenate(pts)


def _setup(seed: int, true_pose: np.ndarray, moved: int = 0):
    rng = np.random.default_rng(seed)
    world = _wall_points(rng)
    tgt = compute_surfels(world, rng.uniform(80, 200, len(world)), resolution_m=3.0, z_min=60.0)
    # the source scan sees the same walls (resampled) from true_pose; the first `moved` walls
    # (vehicles, say) have moved by 1 m in x between the scans
    world2 = world + rng.normal(0, 0.03, world.shape)
    world2[: 120 * moved, 0] += 1.0
    R = se2.rot(true_pose[2])
    local = (world2 - true_pose[:2]) @ R  # R^T (p - t)
    src = compute_surfels(local, rng.uniform(80, 200, len(local)), resolution_m=3.0, z_min=60.0)
    return src, [make_keyframe(tgt, np.zeros(3))]


@pytest.mark.parametrize(
    "cost,loss", [("p2l", "cauchy"), ("p2l", "huber"), ("p2d", "cauchy"), ("p2d", "huber")]
)
def test_recovers_known_motion(cost, loss):
    true = np.array([1.2, -0.7, np.deg2rad(3.0)])
    src, kfs = _setup(0, true)
    res = register(src, kfs, np.zeros(3), RegistrationConfig(cost=cost, loss=loss))
    assert res.correspondences > 50
    assert np.hypot(*(res.pose[:2] - true[:2])) < 0.03
    assert abs(res.pose[2] - true[2]) < np.deg2rad(0.1)
    assert res.rounds <= 8


def test_outliers_hurt_least_squares_more_than_robust_losses():
    true = np.array([0.8, 0.5, np.deg2rad(-2.0)])
    src, kfs = _setup(1, true, moved=6)
    err = {}
    for loss in ("none", "cauchy"):
        res = register(src, kfs, np.zeros(3), RegistrationConfig(loss=loss))
        err[loss] = np.hypot(*(res.pose[:2] - true[:2]))
    assert err["cauchy"] < 0.05
    assert err["cauchy"] < err["none"]


def test_rotation_prior_pulls_theta():
    true = np.array([0.5, 0.0, np.deg2rad(2.0)])
    src, kfs = _setup(2, true)
    prior = np.deg2rad(5.0)
    free = register(src, kfs, np.zeros(3), RegistrationConfig())
    tight = register(src, kfs, np.zeros(3), RegistrationConfig(prior_sigma_rad=1e-6), prior_theta=prior)
    assert abs(tight.pose[2] - prior) < 1e-4
    assert abs(free.pose[2] - true[2]) < abs(tight.pose[2] - true[2])


def test_too_few_correspondences_is_reported():
    src, kfs = _setup(3, np.array([200.0, 0.0, 0.0]))  # nothing overlaps
    res = register(src, kfs, np.zeros(3), RegistrationConfig())
    assert res.correspondences < 10 and not res.converged


def test_robust_weights_and_costs():
    e = np.array([0.0, 0.05, 0.1, 1.0])
    np.testing.assert_allclose(robust_weight(e, "huber", 0.1), [1, 1, 1, 0.1])
    np.testing.assert_allclose(robust_weight(e, "cauchy", 0.1), 1 / (1 + (e / 0.1) ** 2))
    # the IRLS weight is rho'(e) / e
    h = 1e-7
    for loss in ("huber", "cauchy"):
        d = (robust_cost(e[1:] + h, loss, 0.1) - robust_cost(e[1:] - h, loss, 0.1)) / (2 * h)
        np.testing.assert_allclose(d / e[1:], robust_weight(e[1:], loss, 0.1), rtol=1e-5)
    with pytest.raises(ValueError):
        robust_weight(e, "tukey", 0.1)
