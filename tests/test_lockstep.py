"""Variants run in lock-step give exactly what each variant gives alone; chunks keep sources together."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pipeline.odometry.cfear import CfearConfig, StepInfo, run_sequence
from pipeline.odometry.lockstep import run_variants, split_variants
from pipeline.odometry.synthetic import Trajectory, random_city, render_scan
from pipeline.odometry.variants import ALL_VARIANTS, parse_variant

T0 = 1_633_082_400_000_000
NOT_TIMING = [f.name for f in dataclasses.fields(StepInfo) if not f.name.endswith("_s")]


@pytest.fixture(scope="module")
def scans():
    rng = np.random.default_rng(2)
    traj = Trajectory.from_profile(T0, 8, [(2, 6.0, 0.0), (6, 6.0, 0.15)])
    walls = random_city(rng, traj, n_boxes=40, extent_m=30)
    return [render_scan(walls, traj, T0 + 125_000 + i * 250_000, rng, bins=600) for i in range(24)]


def _masked(source, scan):
    p = scan.power.copy()
    p[p < {"none_removed": 0, "vehicle_removed": 80, "only_building": 100}[source]] = 0
    return p


def test_lockstep_equals_each_variant_alone(scans):
    cfg = CfearConfig()
    priors = np.full(len(scans), np.nan)
    priors[1:] = 0.15 * 0.25  # a gyro that reads the turn rate (rad per scan)
    variants = [parse_variant(n) for n in ("cfear3", "imu", "only_building", "only_building_imu")]
    got = run_variants(iter(scans), variants, cfg, priors, _masked)
    for v in variants:
        fed = [dataclasses.replace(s, power=_masked(v.source, s)) if v.semantic else s for s in scans]
        t, T, steps = run_sequence(fed, cfg, priors if v.imu else None)
        np.testing.assert_array_equal(got[v.name].t_us, t)
        np.testing.assert_array_equal(got[v.name].T_world_radar, T)
        assert [[getattr(s, f) for f in NOT_TIMING] for s in got[v.name].steps] == [
            [getattr(s, f) for f in NOT_TIMING] for s in steps]
        assert len(got[v.name].kstrongest_mse) == (len(scans) if v.semantic else 0)
    assert not np.array_equal(got["cfear3"].T_world_radar, got["imu"].T_world_radar)  # the prior is used
    assert got["only_building"].kstrongest_mse == got["only_building_imu"].kstrongest_mse
    assert np.mean(got["only_building"].kstrongest_mse) > 0


def test_missing_inputs_are_errors(scans):
    with pytest.raises(ValueError, match="priors"):
        run_variants(iter(scans[:2]), [parse_variant("imu")], CfearConfig())
    with pytest.raises(ValueError, match="masked_power"):
        run_variants(iter(scans[:2]), [parse_variant("only_building")], CfearConfig())


@pytest.mark.parametrize("parts", [1, 2, 3, 8, 20])
def test_split_variants(parts):
    variants = [parse_variant(n) for n in ALL_VARIANTS]
    chunks = split_variants(variants, parts)
    assert len(chunks) == min(parts, 8)
    assert sorted(v.name for c in chunks for v in c) == sorted(ALL_VARIANTS)
    sizes = [len(c) for c in chunks]
    assert max(sizes) - min(sizes) <= 1
    for c in chunks:  # a source's variants are adjacent: no source is split into more chunks than needed
        srcs = [v.source for v in c]
        assert srcs == sorted(srcs, key=lambda s: (s != "raw", s))


def test_kstrongest_mse_equals_the_float_mean(scans):
    from pipeline.odometry.cfear import select_returns
    from pipeline.odometry.kstrongest import kstrongest_image, min_bin_for
    from pipeline.odometry.lockstep import kstrongest_mse, kstrongest_mse_of

    cfg = CfearConfig()
    for s in scans[:4]:
        mb = min_bin_for(cfg.min_range_m, s.resolution_m)
        a = kstrongest_image(s.power, cfg.k, cfg.z_min, mb)
        m = _masked("only_building", s)
        want = float(np.mean((a.astype(np.float64) - kstrongest_image(m, cfg.k, cfg.z_min, mb).astype(np.float64)) ** 2))
        assert kstrongest_mse(a, m, cfg, s.resolution_m) == want > 0
        # what run_variants computes, from the two selections without images: the same float
        sel_raw, sel_m = (select_returns(x, s.resolution_m, cfg) for x in (s.power, m))
        assert kstrongest_mse_of(s.power, sel_raw, m, sel_m) == want
        assert kstrongest_mse_of(s.power, sel_raw, s.power, sel_raw) == 0.0
        empty = select_returns(np.zeros_like(m), s.resolution_m, cfg)
        assert kstrongest_mse_of(s.power, sel_raw, np.zeros_like(m), empty) == float(np.mean(a.astype(float) ** 2))
