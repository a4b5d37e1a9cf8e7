"""Gyro yaw prior: frames (radar z down), bias from a stationary start, integration between scans."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.io.boreas import ImuTable
from pipeline.odometry.gyro import estimate_bias, gyro_priors, integrate_between, radar_yaw_rate
from pipeline.odometry.synthetic import T_APPLANIX_LIDAR, T_RADAR_LIDAR

T0 = 1_633_082_400_000_000


def _imu(rate_z_applanix: np.ndarray, accel: np.ndarray | None = None, hz: float = 100.0) -> ImuTable:
    n = len(rate_z_applanix)
    t = T0 + np.arange(n, dtype=np.int64) * int(1e6 / hz)
    w = np.zeros((n, 3))
    w[:, 2] = rate_z_applanix
    acc = np.tile([0.0, 0.0, 9.81], (n, 1)) if accel is None else accel
    return ImuTable(t, w, acc)


def test_radar_yaw_rate_flips_sign_of_an_up_gyro():
    imu = _imu(np.full(10, 0.2))
    np.testing.assert_allclose(radar_yaw_rate(imu, T_RADAR_LIDAR, T_APPLANIX_LIDAR), -0.2)
    # a radar mounted z-up (identity calibrations) keeps the sign
    np.testing.assert_allclose(radar_yaw_rate(imu, np.eye(4), np.eye(4)), 0.2)


def test_integration_of_a_constant_rate():
    rate = np.full(1000, 0.3)
    imu = _imu(rate)
    q = T0 + 100_000 + np.arange(30) * 250_000
    d = integrate_between(imu.t_us, rate, q, bias=0.1)
    assert d[0] == 0.0
    np.testing.assert_allclose(d[1:], 0.2 * 0.25, rtol=1e-9)
    outside = integrate_between(imu.t_us, rate, np.array([T0 - 10, T0 + 100_000]))
    assert np.isnan(outside[1])


def test_bias_from_a_stationary_start_only():
    rng = np.random.default_rng(0)
    n_still, n = 300, 1500
    bias = 0.004
    rate = bias + rng.normal(0, 0.001, n)
    rate[n_still:] += 0.2 * np.sin(np.arange(n - n_still) / 50.0)
    acc = np.tile([0.0, 0.0, 9.81], (n, 1)) + rng.normal(0, 0.02, (n, 3))
    acc[n_still:, 1] += 1.5  # the vehicle pulls away
    acc[0] = [30.0, 5.0, 40.0]  # one glitched first sample
    imu = _imu(rate, acc)
    assert estimate_bias(imu, rate) == pytest.approx(bias, abs=3e-4)
    # no stationary start: bias 0
    moving = acc.copy()
    moving[:, 1] += 1.5 * np.sin(np.arange(n) / 20.0)
    assert estimate_bias(_imu(rate, moving), rate) == 0.0


def test_priors_in_the_radar_frame_with_bias_removed():
    n = 1200
    rate_app = np.full(n, 0.002)  # bias only: still for the first 4 s
    rate_app[400:] += 0.25  # then a left turn (applanix z up)
    acc = np.tile([0.0, 0.0, 9.81], (n, 1))
    acc[400:, 1] += 1.0
    imu = _imu(rate_app, acc)
    q = T0 + 4_200_000 + np.arange(10) * 250_000
    pri = gyro_priors(imu, T_RADAR_LIDAR, T_APPLANIX_LIDAR, q)
    np.testing.assert_allclose(pri[1:], -0.25 * 0.25, rtol=1e-6)  # radar z down: negative


def test_bias_prior_shrinks_a_noisy_start_towards_zero():
    """A 3 s start of a gyro with 1e-3 rad/s white noise per sample measures its mean to ~4e-5 rad/s; a
    tactical-grade bias of 1.5e-5 rad/s is mostly buried in that, so the posterior mean is shrunk by
    prior^2 / (prior^2 + noise^2 / n) (hand-computed here from the drawn samples)."""
    rng = np.random.default_rng(3)
    n = 600
    rate = 1.5e-5 + rng.normal(0, 1e-3, n)
    imu = _imu(rate, hz=200.0)
    plain = estimate_bias(imu, rate)
    assert plain == pytest.approx(np.mean(rate), rel=1e-12)
    shrunk = estimate_bias(imu, rate, bias_prior_rps=1.5e-5)
    expected = np.mean(rate) * 1.5e-5**2 / (1.5e-5**2 + np.var(rate, ddof=1) / n)
    assert shrunk == pytest.approx(expected, rel=1e-9)
    assert abs(shrunk) < 0.2 * abs(plain)
    # a large prior (a MEMS gyro's bias) leaves the mean nearly as it is
    assert estimate_bias(imu, rate, bias_prior_rps=0.002) == pytest.approx(plain, rel=1e-3)
    assert estimate_bias(imu, rate, bias_prior_rps=0.0) == 0.0


@pytest.fixture(scope="module")
def still_then_drive():
    """A synthetic drive that stands still 2 s, then drives and turns; the IMU (applanix frame, z up) has
    a yaw bias of 0.003 rad/s and white noise."""
    from pipeline.odometry.synthetic import Trajectory, random_city, render_scan

    rng = np.random.default_rng(5)
    traj = Trajectory.from_profile(T0, 9, [(2, 0.0, 0.0), (3, 8.0, 0.0), (4, 8.0, 0.12)])
    walls = random_city(rng, traj, n_boxes=70, extent_m=40)
    t_scan = T0 + 125_000 + np.arange(34) * 250_000
    scans = [render_scan(walls, traj, int(t), rng, bins=900) for t in t_scan]
    t_imu = np.arange(T0, T0 + 9_000_000, 10_000, dtype=np.int64)
    p = traj.pose(t_imu)
    yaw_rate_radar = np.gradient(np.unwrap(p[:, 2]), 0.01)
    speed = np.hypot(*np.gradient(p[:, :2], 0.01, axis=0).T)
    w_app = -yaw_rate_radar + 0.003 + rng.normal(0, 0.001, len(t_imu))  # radar z down, applanix z up
    acc = np.stack([speed * yaw_rate_radar, np.gradient(speed, 0.01), np.full_like(speed, 9.81)], 1)
    imu = ImuTable(t_imu, np.stack([np.zeros_like(w_app), np.zeros_like(w_app), w_app], 1),
                   acc + rng.normal(0, 0.02, acc.shape))
    return traj, scans, t_scan, imu


def _final_yaw_error(traj, t_scan, T) -> float:
    from pipeline.odometry import se2

    gt = traj.pose(t_scan)
    return abs(se2.wrap(se2.from_matrix(T[-1])[2] - (gt[-1, 2] - gt[0, 2])))


def test_a_biased_registration_moves_neither_the_bias_nor_the_gyro_heading(still_then_drive, monkeypatch):
    """The gyro bias comes from the IMU's stationary start alone: a registration that adds 0.004 rad of yaw
    to every scan on purpose changes neither the bias estimate nor the priors nor the gyro-only heading the
    odometry tracks, and with the prior on the heading itself (gyro_prior=heading) the yaw stays bounded
    by the gyro while the per-scan prior lets the registration's error pile up."""
    import pipeline.odometry.cfear as cfear
    from pipeline.odometry.cfear import CfearConfig, CfearOdometry
    from pipeline.odometry.registration import RegistrationConfig

    traj, scans, t_scan, imu = still_then_drive
    rate = radar_yaw_rate(imu, T_RADAR_LIDAR, T_APPLANIX_LIDAR)
    bias_before = estimate_bias(imu, rate)
    assert bias_before == pytest.approx(-0.003, abs=2e-4)  # radar z down
    priors = gyro_priors(imu, T_RADAR_LIDAR, T_APPLANIX_LIDAR, t_scan)
    priors_before = priors.copy()

    true_register = cfear.register

    def biased_register(*a, **kw):
        res = true_register(*a, **kw)
        res.pose[2] += 0.004  # a registration that turns left on every scan
        return res

    monkeypatch.setattr(cfear, "register", biased_register)
    errors = {}
    for mode in ("scan", "heading"):
        cfg = CfearConfig(gyro_prior=mode, registration=RegistrationConfig(prior_sigma_rad=0.0005))
        odo = CfearOdometry(cfg)
        T = np.stack([odo.step(s, float(priors[i]) if i else None) for i, s in enumerate(scans)])
        errors[mode] = _final_yaw_error(traj, t_scan, T)
        # the gyro-only heading is the sum of the priors: nothing of the registration leaks into it
        assert odo.gyro_heading == pytest.approx(float(np.sum(priors[1:])), abs=1e-12)
    np.testing.assert_array_equal(priors, priors_before)
    assert estimate_bias(imu, rate) == bias_before
    np.testing.assert_array_equal(gyro_priors(imu, T_RADAR_LIDAR, T_APPLANIX_LIDAR, t_scan), priors_before)
    assert errors["heading"] < 0.01  # one scan's 0.004 rad, not 33 of them
    assert errors["scan"] > 3 * errors["heading"]
