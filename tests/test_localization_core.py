"""Unit tests of the localization core: features, registration, degenerate case, continuity, EKF."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config.localization import (
    ContinuityParams,
    FilterParams,
    PeakFeatureParams,
    RegistrationParams,
    SurfaceParams,
)
from pipeline.localization.continuity import ContinuityTracker, point_sides, wall_sides
from pipeline.localization.ekf import PoseEkf
from pipeline.localization.features import ScanStack, peak_points, surface_points, window_max
from pipeline.localization.registration import candidate_pairs, register
from tests.localization_helpers import box, sample_points, street, walls_from_rings


def test_peaks_find_beam_maxima_with_spacing_and_gate():
    A, R, res = 8, 1000, 0.1
    power = np.full((A, R), 5, np.uint8)
    power[:, 200] = 200  # 20 m: a strong peak on every beam
    power[:, 220] = 150  # 2 m further: closer than the 4 m spacing, dropped
    power[:, 600] = 40   # below the intensity gate of 50
    power[:, 10] = 250   # 1 m: inside the cleared first 3 m
    az = np.linspace(0, 2 * np.pi, A, endpoint=False)
    pts, val = peak_points(power, az, res, PeakFeatureParams(), flip=-1.0)
    assert len(pts) == A and np.all(val == 200)
    r = np.linalg.norm(pts, axis=1)
    assert np.allclose(r, 20.05)
    # radar y (z down) points right; the vehicle frame's y points left: azimuth 90 deg is on the right
    k = int(np.argmin(np.abs(az - np.pi / 2)))
    assert pts[k, 1] < -19


def test_peaks_keep_the_strongest_per_beam():
    power = np.zeros((2, 2000), np.uint8)
    power[:, 100:1900:60] = np.arange(30, 30 + len(range(100, 1900, 60))) + 60
    cfg = PeakFeatureParams(max_per_beam=5, min_spacing_m=1.0)
    pts, val = peak_points(power, np.array([0.0, 1.0]), 0.05, cfg)  # all within 100 m
    assert len(pts) == 10
    assert val.min() >= power.max() - 4


@pytest.mark.parametrize("shape,k", [((3, 1), 1), ((4, 5), 3), ((6, 16), 8), ((6, 17), 8), ((5, 400), 91), ((2, 9), 0)])
def test_window_max_matches_scipys_maximum_filter(shape, k):
    from scipy.ndimage import maximum_filter1d

    a = np.random.default_rng(k).integers(0, 256, shape, dtype=np.uint8)
    ref = maximum_filter1d(a, size=2 * k + 1, axis=1, mode="constant", cval=0)
    assert np.array_equal(window_max(a, k), ref)


def test_surface_points_normals_face_the_sensor():
    rng = np.random.default_rng(0)
    x = rng.uniform(-10, 10, 400)
    pts = np.column_stack([x, np.full_like(x, 15.0) + rng.normal(0, 0.05, 400)])  # a wall 15 m left
    sp = surface_points(pts, SurfaceParams())
    assert len(sp) > 3
    assert np.allclose(sp.normal, [0, -1], atol=0.05)


def test_scan_stack_moves_old_points_into_the_new_frame():
    st = ScanStack(2)
    st.add(np.array([[10.0, 0.0]]), np.array([0.0, 0.0, 0.0]))
    out = st.add(np.zeros((0, 2)), np.array([2.0, 0.0, np.pi / 2]))
    assert np.allclose(out, [[0.0, -8.0]])


@pytest.mark.parametrize("error", [(1.2, -0.8, 0.04), (-0.6, 0.9, -0.03)])
def test_registration_recovers_offset_and_rotation(error):
    from pipeline.odometry import se2

    rng = np.random.default_rng(1)
    rings = street(200) + [box(100, 40, 20, 10), box(60, -45, 10, 20)]  # walls in both directions
    walls = walls_from_rings(rings)
    true = np.array([80.0, 1.0, 0.1])
    sp = surface_points(sample_points(walls, true, rng), SurfaceParams())
    pred = true + np.array(error)  # the points placed with a wrong pose
    R = se2.rot(pred[2])
    res = register(walls, sp.xy @ R.T + pred[:2], sp.normal @ R.T, pred[:2], RegistrationParams())
    assert res.ok and res.observable == 3
    assert np.allclose(res.delta[:2], -np.array(error[:2]), atol=0.1)
    assert abs(res.delta[2] + error[2]) < 0.005
    assert np.all(np.linalg.eigvalsh(res.cov) > 0)


def test_degenerate_single_wall_corrects_only_its_normal():
    rng = np.random.default_rng(2)
    walls = walls_from_rings([box(0, 20, 400, 10)])  # one long wall y = 15, normal (0, -1)
    pose = np.array([0.0, 0.0, 0.0])
    sp = surface_points(sample_points(walls, pose, rng, max_range=60), SurfaceParams())
    shift = np.array([1.5, 0.7])  # along the wall 1.5 m (unobservable), across 0.7 m
    res = register(walls, sp.xy + shift, sp.normal, pose[:2] + shift, RegistrationParams())
    assert res.ok and res.observable == 2
    assert abs(res.delta[1] + 0.7) < 0.1  # the normal direction is corrected
    assert abs(res.delta[0]) < 1e-6       # the wall direction is left alone
    ev, V = np.linalg.eigh(res.cov)
    assert ev[-1] > 1e4 and abs(V[0, -1]) > 0.99  # the unobservable direction is along x


def test_continuity_side_rule():
    from pipeline.localization.registration import Association

    walls = walls_from_rings([box(0, 20, 100, 10), box(0, -20, 100, 10)])
    cfg = ContinuityParams()
    tr = ContinuityTracker(cfg, len(walls))
    # scan 0: a point on the left wall (y = 15, its wall index has normal (0, -1)) is registered
    left_wall = int(np.argmin(np.abs(walls.p0[:, 1] - 15) + np.abs(walls.normal[:, 1] + 1)))
    tr.update(Association(np.array([0]), np.array([left_wall]), np.array([0.1])), np.array([1], np.int8))
    assert tr.tracked()[left_wall] and tr.side[left_wall] == 1
    reg = RegistrationParams()
    xy = np.array([[0.0, 14.5], [5.0, 14.6]])
    nrm = np.array([[0.0, -1.0], [0.0, -1.0]])
    # same side: up-weighted; a point measured on the right that pairs with it: down-weighted
    a, w = tr.associate(walls, xy, nrm, np.array([1, -1], np.int8), reg)
    assert list(a.wall) == [left_wall, left_wall]
    assert w[0] == cfg.up_weight and w[1] == cfg.down_weight
    assert point_sides(np.array([[1.0, 2.0], [1.0, -2.0]])).tolist() == [1, -1]
    # after memory_scans without use the track is gone
    for _ in range(cfg.memory_scans + 1):
        tr.update(None, np.zeros(0, np.int8))
    assert not tr.tracked()[left_wall]


def test_continuity_side_of_the_wall_leaves_a_wall_ahead_unweighted():
    from pipeline.localization.registration import Association

    # a facade on the left (y = 15, normal (0, -1)) and a wall across the street ahead (x = 35, normal (-1, 0))
    walls = walls_from_rings([box(0, 20, 100, 10), box(40, 0, 10, 40)])
    left = int(np.argmin(np.abs(walls.p0[:, 1] - 15) + np.abs(walls.normal[:, 1] + 1)))
    ahead = int(np.argmin(np.abs(walls.p0[:, 0] - 35) + np.abs(walls.normal[:, 0] + 1)))
    pose = np.array([0.0, 0.0, 0.0])
    ws = wall_sides(walls, pose)
    assert ws[left] == 1 and ws[ahead] == 0
    assert wall_sides(walls, np.array([0.0, 0.0, np.pi]))[left] == -1  # turned round, the facade lies to the right
    xy = np.array([[0.0, 14.8], [35.2, 5.0], [35.2, -5.0]])  # points on the facade and both halves of the wall ahead
    nrm = np.array([[0.0, -1.0], [-1.0, 0.0], [-1.0, 0.0]])
    sides = point_sides(xy)  # the vehicle at the origin, heading +x: the map frame is its frame
    reg = RegistrationParams()
    weights = {}
    for side_of in ("points", "wall"):
        cfg = ContinuityParams(side_of=side_of, confirm_scans=1, up_weight=1.0, down_weight=0.3)
        tr = ContinuityTracker(cfg, len(walls))
        # registered once, two of the wall's three points on the left: the points' majority says left
        first = Association(np.array([0, 1, 1]), np.array([left, ahead, ahead]), np.zeros(3))
        tr.update(first, np.array([1, 1, -1], np.int8), ws if side_of == "wall" else None)
        a, w = tr.associate(walls, xy, nrm, sides, reg)
        weights[side_of] = dict(zip(a.point.tolist(), w.tolist(), strict=True))
        assert tr.contradicted == (1 if side_of == "points" else 0)
    assert weights["points"] == {0: 1.0, 1: 1.0, 2: 0.3}  # the wall ahead's right half weighs down
    assert weights["wall"] == {0: 1.0, 1: 1.0, 2: 1.0}  # a wall across the heading line has no side
    # the facade keeps its side under both rules: a point measured on the right that pairs with it weighs down
    tr = ContinuityTracker(ContinuityParams(side_of="wall", confirm_scans=1, down_weight=0.3), len(walls))
    tr.update(Association(np.array([0]), np.array([left]), np.zeros(1)), np.array([1], np.int8), ws)
    _, w = tr.associate(walls, xy[:1], nrm[:1], np.array([-1], np.int8), reg)
    assert w.tolist() == [0.3]
    with pytest.raises(ValueError, match="wall_sides"):
        tr.update(Association(np.array([0]), np.array([left]), np.zeros(1)), np.array([1], np.int8))


def test_continuity_changes_an_ambiguous_association():
    from pipeline.localization.registration import Association

    # two parallel walls 1 m apart, both facing the street: the point is nearer the untracked one
    walls = walls_from_rings([box(0, 20, 100, 10), box(0, 21, 100, 10)])
    near = int(np.argmin(np.abs(walls.p0[:, 1] - 15) + np.abs(walls.normal[:, 1] + 1)))
    far = int(np.argmin(np.abs(walls.p0[:, 1] - 16) + np.abs(walls.normal[:, 1] + 1)))
    tr = ContinuityTracker(ContinuityParams(bonus_m=1.0), len(walls))
    tr.update(Association(np.array([0]), np.array([far]), np.array([0.0])), np.array([1], np.int8))
    a, _ = tr.associate(walls, np.array([[0.0, 15.3]]), np.array([[0.0, -1.0]]), np.array([1], np.int8),
                        RegistrationParams())
    assert a.wall[0] == far and tr.changed == 1 and near != far


def test_continuity_reach_keeps_a_tracked_wall_beyond_the_gate():
    from pipeline.localization.registration import Association

    walls = walls_from_rings([box(0, 20, 100, 10)])  # one street-facing wall at y = 15, normal (0, -1)
    wall = int(np.argmin(np.abs(walls.p0[:, 1] - 15) + np.abs(walls.normal[:, 1] + 1)))
    xy, nrm = np.array([[10.0, 12.0], [20.0, 12.2]]), np.array([[0.0, -1.0], [0.0, -1.0]])  # 3 m short of it
    reg = RegistrationParams()
    assert reg.max_distance_m < 2.9
    for reach, expect in ((0.0, 0), (2.0, 2)):
        tr = ContinuityTracker(ContinuityParams(reach_m=reach), len(walls))
        a, _ = tr.associate(walls, xy, nrm, np.array([1, 1], np.int8), reg)
        assert len(a) == 0  # untracked: the gate alone decides, whatever the reach
        tr.update(Association(np.array([0]), np.array([wall]), np.array([0.0])), np.array([1], np.int8))
        a, _ = tr.associate(walls, xy, nrm, np.array([1, 1], np.int8), reg)
        assert len(a) == expect and tr.changed == expect and set(a.wall.tolist()) <= {wall}
        # a point measured on the other side gets no reach from the tracked wall
        a, _ = tr.associate(walls, xy, nrm, np.array([-1, -1], np.int8), reg)
        assert len(a) == 0


def test_continuity_tracks_a_wall_once_confirmed():
    from pipeline.localization.registration import Association

    walls = walls_from_rings([box(0, 20, 100, 10)])
    wall = int(np.argmin(np.abs(walls.p0[:, 1] - 15) + np.abs(walls.normal[:, 1] + 1)))
    used = Association(np.array([0]), np.array([wall]), np.array([0.0]))
    cfg = ContinuityParams(confirm_scans=3, memory_scans=2)
    tr = ContinuityTracker(cfg, len(walls))
    side = np.array([1], np.int8)
    tr.update(used, side)
    tr.update(used, side)
    assert not tr.tracked()[wall]  # used in two scans: not yet a track
    tr.update(used, side)
    assert tr.tracked()[wall]
    # the track lapses after memory_scans without use, and a new use starts the count again
    for _ in range(cfg.memory_scans + 1):
        tr.update(None, np.zeros(0, np.int8))
    assert not tr.tracked()[wall]
    tr.update(used, side)
    assert not tr.tracked()[wall]
    # uses within memory_scans of each other count on: a gap of one scan does not reset it
    tr.update(None, np.zeros(0, np.int8))
    tr.update(used, side)
    tr.update(used, side)
    assert tr.tracked()[wall]


def test_a_variant_can_run_its_own_filter():
    from pydantic import ValidationError

    from pipeline.config.localization import LocalizationParams
    from pipeline.localization.localizer import OsmLocalizer

    p = LocalizationParams.model_validate({"filter": {"offset_init_sigma_m": 6.0, "building_sigma_m": 1.0}, "definitions": {
        "ours": {"features": "peaks", "odometry": "cfear3"},
        "pose_only": {"features": "peaks", "odometry": "cfear3",
                      "filter": {"offset_init_sigma_m": 0.0, "building_sigma_m": 0.0}}}, "variants": ["ours", "pose_only"]})
    walls = walls_from_rings(street())
    ours, pose = (OsmLocalizer(walls, p, p.definitions[v], np.zeros(3)) for v in ("ours", "pose_only"))
    assert len(ours.ekf.s) == 5 and len(pose.ekf.s) == 3  # the map offset is a state of one only
    assert ours.fcfg.building_sigma_m == 1.0 and pose.fcfg.building_sigma_m == 0.0
    assert p.filter.building_sigma_m == 1.0  # the section itself is untouched
    for bad, says in (({"building_sigmaa_m": 0.0}, "building_sigmaa_m"), ({"gate_m": -1.0}, "gate_m")):
        with pytest.raises(ValidationError, match=says):
            LocalizationParams.model_validate({"definitions": {"x": {"features": "peaks", "odometry": "cfear3",
                                                                    "filter": bad}}, "variants": ["x"]})


def test_hong_as_published_keeps_radar_osms_noise_whatever_our_filter_is():
    """The report row ``hong_radar_osm`` runs Radar-OSM's pose-only EKF with its published noise (SPEC section 5),
    in params.yaml and in the code's defaults, even where our own filter settings differ."""
    from pathlib import Path

    from pipeline.config.localization import LocalizationParams
    from stages.common import load_params

    published = {"offset_init_sigma_m": 0.0, "building_sigma_m": 0.0, "q_longitudinal_m2": 0.4,
                 "q_lateral_m2": 0.17, "q_yaw_rad2": 0.017, "sigma_lateral_m": 0.8, "sigma_yaw_rad": 0.1,
                 "normal_yaw_sigma_rad": 0.0}  # Radar-OSM measures no heading from the normals
    ours = load_params(Path(__file__).resolve().parents[1] / "params.yaml").localization
    other = {**ours.filter.model_dump(), "sigma_yaw_rad": 0.3, "sigma_lateral_m": 2.0, "q_yaw_rad2": 1e-6,
             "normal_yaw_sigma_rad": 0.05}
    for loc in (ours, LocalizationParams.model_validate({"filter": other})):  # params.yaml; the code's definitions
        f = loc.filter.for_variant(loc.definitions["hong_radar_osm"])
        assert {k: getattr(f, k) for k in published} == published


def test_ekf_predict_and_update():
    cfg = FilterParams()
    f = PoseEkf(np.array([0.0, 0.0, np.pi / 2]), cfg)
    f.predict(np.array([1.0, 0.0, 0.0]), 1.25)
    assert np.allclose(f.x, [0.0, 1.0, np.pi / 2])
    # heading north: the longitudinal noise 0.4 lies along y, the lateral 0.17 along x
    P0 = np.diag([cfg.init_sigma_m**2, cfg.init_sigma_m**2, cfg.init_sigma_rad**2])
    assert f.P[1, 1] > P0[1, 1] + 0.39 and f.P[0, 0] > P0[0, 0] + 0.17 + 1.0**2 * cfg.init_sigma_rad**2 - 1e-9
    before = f.P.copy()
    f.update(np.array([0.5, 1.0, np.pi / 2]), np.diag([0.1, 0.1, 0.01]))
    assert 0 < f.x[0] < 0.5
    assert np.all(np.diag(f.P) < np.diag(before))


def test_ekf_process_noise_per_distance_driven_when_q_distance_m_is_set():
    def growth(cfg, u, dt):
        f = PoseEkf(np.zeros(3), cfg)
        before = f.P[:3, :3].copy()
        f.predict(np.asarray(u, float), dt)
        return f.P[:3, :3] - before

    per_time = FilterParams(q_offset_m2=0.0)
    per_metre = FilterParams(q_offset_m2=0.0, q_distance_m=10.0)
    # heading east, a straight step: the yaw variance grows by q_yaw times time or distance, not both
    assert np.isclose(growth(per_time, [20.0, 0, 0], 1.25)[2, 2], per_time.q_yaw_rad2)
    assert np.isclose(growth(per_metre, [20.0, 0, 0], 1.25)[2, 2], 2 * per_metre.q_yaw_rad2)
    assert np.isclose(growth(per_metre, [5.0, 0, 0], 1.25)[2, 2], 0.5 * per_metre.q_yaw_rad2)
    # the same 10 m over 1.25 s gives the time model's noise, at rest none at all
    assert np.allclose(growth(per_metre, [10.0, 0, 0], 1.25), growth(per_time, [10.0, 0, 0], 1.25))
    assert np.allclose(growth(per_metre, [0.0, 0, 0], 5.0), 0.0)
    assert growth(per_time, [0.0, 0, 0], 5.0)[2, 2] > 0


def test_a_variants_odometry_can_have_its_own_yaw_noise():
    from pipeline.config.localization import LocalizationParams, LocalizationVariant
    from pipeline.localization.localizer import OsmLocalizer

    p = LocalizationParams.model_validate({"filter": {"q_yaw_rad2": 1e-5,
                                                      "q_yaw_by_odometry_rad2": {"only_building_imu": 1e-7}}})
    walls = walls_from_rings([box(0, 10, 4, 20)])
    grown = {}
    for odometry in ("cfear3", "only_building_imu"):
        loc = OsmLocalizer(walls, p, LocalizationVariant(features="peaks", odometry=odometry), np.zeros(3))
        before = loc.ekf.P[2, 2]
        loc.ekf.predict(np.zeros(3), 1.25)
        grown[odometry] = loc.ekf.P[2, 2] - before
    assert grown["cfear3"] == pytest.approx(1e-5) and grown["only_building_imu"] == pytest.approx(1e-7)
    with pytest.raises(ValueError, match=r"odometry \['cfear_3'\] is used by no variant"):
        LocalizationParams.model_validate({"filter": {"q_yaw_by_odometry_rad2": {"cfear_3": 1e-7}}})
    with pytest.raises(ValueError, match="greater than or equal to 0"):
        LocalizationParams.model_validate({"filter": {"q_yaw_by_odometry_rad2": {"cfear3": -1.0}}})


def test_a_variants_features_can_have_their_own_measurement_sigma():
    from pipeline.config.localization import LocalizationParams, LocalizationVariant

    p = LocalizationParams.model_validate({"filter": {"sigma_lateral_m": 0.4,
                                                      "sigma_lateral_by_features_m": {"semantic": 0.3}}})
    sigma = {f: p.filter.for_variant(LocalizationVariant(features=f, odometry="cfear3")).sigma_lateral_m
             for f in ("peaks", "semantic")}
    assert sigma == {"peaks": 0.4, "semantic": 0.3}
    # a variant's own filter values still win (Radar-OSM's published sigma on a semantic variant)
    own = LocalizationVariant(features="semantic", odometry="cfear3", filter={"sigma_lateral_m": 0.8})
    assert p.filter.for_variant(own).sigma_lateral_m == 0.8
    # and the odometry's own yaw noise applies beside it
    q = LocalizationParams.model_validate({"filter": {"q_yaw_by_odometry_rad2": {"only_building_imu": 1e-7},
                                                      "sigma_lateral_by_features_m": {"semantic": 0.3}}})
    f = q.filter.for_variant(LocalizationVariant(features="semantic", odometry="only_building_imu"))
    assert (f.q_yaw_rad2, f.sigma_lateral_m) == (1e-7, 0.3)
    with pytest.raises(ValueError, match="sigma_lateral_by_features_m"):
        LocalizationParams.model_validate({"filter": {"sigma_lateral_by_features_m": {"lidar": 0.3}}})
    with pytest.raises(ValueError, match="greater than 0"):
        LocalizationParams.model_validate({"filter": {"sigma_lateral_by_features_m": {"semantic": 0.0}}})
    only_peaks = {"hong": {"features": "peaks", "odometry": "cfear3"}}
    with pytest.raises(ValueError, match=r"features \['semantic'\] are used by no variant"):
        LocalizationParams.model_validate({"variants": ["hong"], "definitions": only_peaks,
                                           "filter": {"sigma_lateral_by_features_m": {"semantic": 0.3}}})


def test_a_variant_can_opt_out_of_the_per_feature_and_per_odometry_maps():
    """``{}`` in a variant's own filter: it follows ``sigma_lateral_m`` / ``q_yaw_rad2`` as they change (the
    pose-only semantic row keeps the pose-only filter's sigma without writing the number down)."""
    from pipeline.config.localization import LocalizationParams, LocalizationVariant

    out = LocalizationVariant(features="semantic", odometry="only_building_imu",
                              filter={"sigma_lateral_by_features_m": {}, "q_yaw_by_odometry_rad2": {}})
    stays = LocalizationVariant(features="semantic", odometry="only_building_imu")
    for sigma, q_yaw in ((0.4, 1e-5), (0.6, 3e-5)):
        p = LocalizationParams.model_validate({"filter": {
            "sigma_lateral_m": sigma, "q_yaw_rad2": q_yaw, "sigma_lateral_by_features_m": {"semantic": 0.05},
            "q_yaw_by_odometry_rad2": {"only_building_imu": 1e-7}}})
        f = p.filter.for_variant(out)
        assert (f.sigma_lateral_m, f.q_yaw_rad2) == (sigma, q_yaw)
        g = p.filter.for_variant(stays)
        assert (g.sigma_lateral_m, g.q_yaw_rad2) == (0.05, 1e-7)
    # a variant's own map may give its own value, for its own features only
    mine = LocalizationVariant(features="semantic", odometry="cfear3",
                               filter={"sigma_lateral_by_features_m": {"semantic": 0.2}})
    assert LocalizationParams().filter.for_variant(mine).sigma_lateral_m == 0.2
    with pytest.raises(ValueError, match=r"names \['peaks'\], not its own 'semantic'"):
        LocalizationVariant(features="semantic", odometry="cfear3",
                            filter={"sigma_lateral_by_features_m": {"peaks": 0.2}})
    with pytest.raises(ValueError, match=r"names \['cfear3'\], not its own 'only_building_imu'"):
        LocalizationVariant(features="semantic", odometry="only_building_imu",
                            filter={"q_yaw_by_odometry_rad2": {"cfear3": 1e-7}})


def test_radar_frames_z_down_round_trip_and_dead_reckoning():
    from pipeline.io.boreas import rot_from_rpy
    from pipeline.localization.localizer import odometry_planar, planar_from_radar, radar_from_planar

    # Boreas-like radar poses in ENU (radar z down: roll pi), heading changing, driving forward
    heading = np.linspace(0.3, 1.2, 6)
    T = np.tile(np.eye(4), (6, 1, 1))
    T[:, :3, :3] = rot_from_rpy(np.full(6, np.pi), np.zeros(6), heading)
    assert np.all(T[:, 2, 2] < -0.99)
    xy = np.cumsum(np.column_stack([np.cos(0.5), np.sin(0.5)]) * np.ones((6, 1)) * 3.0, axis=0)
    T[:, :2, 3] = xy + [620000.0, 4840000.0]
    T[:, 2, 3] = 80.0
    x0, flip, alt = planar_from_radar(T[0])
    assert flip == -1.0 and alt == 80.0
    assert np.allclose(radar_from_planar(x0, flip, alt)[0], T[0], atol=1e-9)
    # odometry in the first radar frame (z down), as run_odometry writes it
    T_odo = np.linalg.inv(T[0]) @ T
    odo = odometry_planar(T_odo, flip)
    from pipeline.odometry import se2

    dead = np.array([se2.compose(x0, se2.between(odo[0], o)) for o in odo])
    assert np.allclose(radar_from_planar(dead, flip, alt), T, atol=1e-6)
    # a point 10 m to the radar's +y (z down: the vehicle's right) lies to the right of the heading in ENU
    p_enu = (T[0] @ np.array([0.0, 10.0, 0.0, 1.0]))[:2] - T[0, :2, 3]
    fwd = T[0, :2, 0]
    assert fwd[0] * p_enu[1] - fwd[1] * p_enu[0] < 0  # cross product negative: clockwise, i.e. right


def _drive_on_shifted_map(offset_sigma_m: float, shift=(1.0, -0.8)):
    """Localize a perfect-odometry drive along a street whose map lies ``shift`` away from the buildings the
    radar sees: (final pose error m, final estimated offset, logs)."""
    from pipeline.config.localization import LocalizationParams, LocalizationVariant
    from pipeline.localization.localizer import OsmLocalizer

    rings = street(length=300.0)
    seen = walls_from_rings(rings)
    mapped = walls_from_rings([r + np.asarray(shift) for r in rings])
    p = LocalizationParams.model_validate({"filter": {
        "q_longitudinal_m2": 0.001, "q_lateral_m2": 0.01, "q_yaw_rad2": 1e-5,
        "offset_init_sigma_m": offset_sigma_m, "q_offset_m2": 1e-4}})
    loc = OsmLocalizer(mapped, p, LocalizationVariant(features="peaks", odometry="cfear3"), np.zeros(3))
    rng = np.random.default_rng(3)
    logs = []
    for i in range(100):
        truth = np.array([2.0 * i, 0.0, 0.0])
        x, row = loc.step(250_000 * i, truth, sample_points(seen, truth, rng, spacing=1.0))
        logs.append(row)
    return float(np.hypot(*(x[:2] - truth[:2]))), loc.ekf.offset, logs


def test_the_filter_learns_the_maps_offset_from_the_first_pose():
    # Radar-OSM's EKF (no offset state) follows the map: it ends about the map's shift away from the truth
    err_plain, off_plain, _ = _drive_on_shifted_map(0.0)
    assert err_plain > 0.8 and np.all(off_plain == 0)
    # with the offset state the registrations, starting from the true first pose, teach the filter the shift
    err, off, logs = _drive_on_shifted_map(3.0)
    assert err < 0.3 < err_plain
    assert np.allclose(off, [1.0, -0.8], atol=0.3)
    assert logs[-1].offset_x_m == pytest.approx(off[0]) and sum(r.registered for r in logs) > 80


def test_registration_reports_how_each_buildings_outline_moves_it():
    from pipeline.odometry import se2

    rng = np.random.default_rng(4)
    rings = street(200) + [box(100, 40, 20, 10), box(60, -45, 10, 20)]
    true = np.array([80.0, 1.0, 0.1])
    sp = surface_points(sample_points(walls_from_rings(rings), true, rng), SurfaceParams())
    R = se2.rot(true[2])
    xy, nrm = sp.xy @ R.T + true[:2], sp.normal @ R.T

    def fit(rings):
        return register(walls_from_rings(rings), xy, nrm, true[:2], RegistrationParams())

    base = fit(rings)
    assert base.ok and base.observable == 3 and len(base.buildings) > 3
    # the whole map shifted moves the result by that shift: the sensitivities sum to [I2; 0]
    assert np.allclose(base.sensitivity.sum(axis=0), np.eye(3, 2), atol=1e-3)
    # one building's outline moved by o: the result moves by about A_b o (linearised)
    b = len(rings) - 2  # the box north of the street, its walls in both directions
    o = np.array([0.3, -0.25])
    moved = fit([r + o if k == b else r for k, r in enumerate(rings)])
    A = base.sensitivity[list(base.buildings).index(b)]
    assert np.linalg.norm(A @ o) > 0.02  # the building matters ...
    assert np.allclose(moved.delta - base.delta, A @ o, atol=0.01)  # ... as predicted


def _stand_before_a_misplaced_building(building_sigma_m: float, scans: int, moves_walls: bool = False,
                                       off_m: float = 1.5, loc_out: list | None = None) -> float:
    """A vehicle standing in a street whose map has the nearest northern building moved ``off_m`` north; the
    filter (no process noise to speak of) registers ``scans`` scans: its lateral pose error, m. ``loc_out``
    receives the localizer and the misplaced building's id."""
    from pipeline.config.localization import LocalizationParams, LocalizationVariant
    from pipeline.localization.localizer import OsmLocalizer

    rings = street(length=200.0)
    truth = np.array([100.0, 0.0, 0.0])
    bad = int(np.argmin([np.hypot(*(r[:-1].mean(axis=0) - truth[:2])) + 1e3 * (r[:, 1].min() < 0) for r in rings]))
    mapped = walls_from_rings([r + [0.0, off_m] if k == bad else r for k, r in enumerate(rings)])
    p = LocalizationParams.model_validate({"filter": {
        "q_longitudinal_m2": 1e-9, "q_lateral_m2": 1e-9, "q_yaw_rad2": 1e-12, "sigma_lateral_m": 0.8,
        "building_sigma_m": building_sigma_m, "building_memory_scans": 8, "building_moves_walls": moves_walls},
        "registration": {"loss_scale_m": 5.0}})
    loc = OsmLocalizer(mapped, p, LocalizationVariant(features="peaks", odometry="cfear3"), truth)
    rng = np.random.default_rng(5)
    for i in range(scans):
        x, row = loc.step(250_000 * i, truth, sample_points(walls_from_rings(rings), truth, rng, spacing=1.0))
        assert row.registered and row.building_states == (len(loc.ekf.buildings) if building_sigma_m else 0)
    if loc_out is not None:
        loc_out += [loc, bad]
    return abs(x[1])


def _leave_and_return(store: bool) -> tuple[float, float, int, float]:
    """Stand 30 scans before the misplaced building, then 12 scans without features (the building states leave the
    filter after 8), then one scan with features again: (the misplaced building's north shift as it left, and at
    the return scan, the buildings given back, the lateral pose error at the return)."""
    got: list = []
    _stand_before_a_misplaced_building(1.5, 30, loc_out=got)
    loc, bad = got
    loc.fcfg = loc.fcfg.model_copy(update={"building_store": store})
    left = float(loc.ekf.building_shift(bad)[1])
    truth, rng = np.array([100.0, 0.0, 0.0]), np.random.default_rng(6)
    for i in range(30, 42):
        _, row = loc.step(250_000 * i, truth, None)
    assert row.building_states == 0
    _, row = loc.step(250_000 * 42, truth, sample_points(walls_from_rings(street(length=200.0)), truth, rng, spacing=1.0))
    assert row.registered
    return left, float(loc.ekf.building_shift(bad)[1]), row.buildings_restored, abs(loc.ekf.x[1])


def test_stored_building_shifts_come_back_when_the_drive_does():
    left, back, restored, err = _leave_and_return(store=True)
    assert left > 0.1 and restored > 0 and back > 0.8 * left  # the building returns with what was learnt
    left0, back0, restored0, err0 = _leave_and_return(store=False)
    assert left0 == left and restored0 == 0 and back0 < 0.3 * left  # without the store it starts again from zero
    assert err < err0  # and the misplaced building pulls the pose less


def test_building_states_count_a_misplaced_building_once_not_every_scan():
    # white measurement noise: every scan of the same misplaced building is new evidence, the pose creeps north
    white = [_stand_before_a_misplaced_building(0.0, n) for n in (1, 40)]
    assert white[1] > 2.5 * white[0] and white[1] > 0.15
    # as filter states the buildings' shifts absorb what repeats: the pose moves less, and creeps less
    held = [_stand_before_a_misplaced_building(2.0, n) for n in (1, 40)]
    assert held[1] < 0.45 * white[1] and held[1] - held[0] < 0.5 * (white[1] - white[0])


def test_building_weights_fit_each_outlines_shift():
    from pipeline.localization.registration import building_weights

    # building 1: two wall directions, its points 1 m out along x and 0.5 m along y; building 2 fits; building 3
    # shows one wall direction (normal y) with points 0.5 m out: no shift is fitted along its wall
    building = np.array([1, 1, 1, 1, 2, 2, 3, 3])
    wn = np.array([[1, 0], [1, 0], [0, 1], [0, 1], [1, 0], [0, 1], [0, 1], [0, 1]], float)
    r = np.array([1.0, 1.0, 0.5, 0.5, 0.0, 0.0, 0.5, 0.5])
    w = building_weights(building, wn, r, np.ones(8), 0.5)
    np.testing.assert_allclose(w[:4], 1 / (1 + 1.25 / 0.25), rtol=1e-2)
    np.testing.assert_allclose(w[4:6], 1.0)
    np.testing.assert_allclose(w[6:], 0.5, rtol=1e-2)  # |o| = 0.5 m along the normal: 1 / (1 + 1)


def test_a_building_level_loss_counts_misplaced_outlines_as_outliers():
    from pipeline.config.localization import LocalizationParams, LocalizationVariant
    from pipeline.localization.localizer import OsmLocalizer

    # a street of twelve buildings; the map has the two nearest moved 1.5 m north (and 0.6 m along the street)
    rings = street(length=200.0)
    truth = np.array([100.0, 0.0, 0.0])
    near = np.argsort([np.hypot(*(r[:-1].mean(axis=0) - truth[:2])) for r in rings])[:2]
    mapped = walls_from_rings([r + [0.6, 1.5] if k in near else r for k, r in enumerate(rings)])

    def lateral_error(scale_m: float) -> float:
        p = LocalizationParams.model_validate({"filter": {
            "q_longitudinal_m2": 1e-9, "q_lateral_m2": 1e-9, "q_yaw_rad2": 1e-12, "sigma_lateral_m": 0.01,
            "init_sigma_m": 5.0}, "registration": {"loss_scale_m": 5.0, "building_loss_scale_m": scale_m}})
        loc = OsmLocalizer(mapped, p, LocalizationVariant(features="peaks", odometry="cfear3"), truth)
        rng = np.random.default_rng(5)
        for i in range(6):
            x, row = loc.step(250_000 * i, truth, sample_points(walls_from_rings(rings), truth, rng, spacing=1.0))
            assert row.registered
        return abs(x[1] - truth[1])

    off, on = lateral_error(0.0), lateral_error(0.5)
    assert off > 0.3 and on < 0.3 * off  # the point loss follows the two outlines; the building loss does not


@pytest.mark.parametrize("bias", [0.0, 2e-4], ids=["pose_offset_buildings", "and_heading_bias"])
def test_ekf_structured_predict_and_update_equal_the_full_matrix_products(bias):
    # the filter skips the n x n products (O(n^2) in the state size); the textbook forms must agree
    from pipeline.odometry import se2

    cfg = FilterParams(building_sigma_m=1.5, offset_init_sigma_m=3.0, q_offset_m2=1e-3,
                       heading_bias_sigma_rad_m=bias, q_heading_bias=1e-9)
    f = PoseEkf(np.array([3.0, -2.0, 0.4]), cfg)
    if bias:
        f.s[f.ib] = 1e-4
    rng = np.random.default_rng(5)
    for _ in range(6):
        u, dt = rng.normal(size=3) * [2.0, 0.2, 0.05], 0.25
        th, P, n = f.s[2], f.P.copy(), len(f.s)
        F = np.eye(n)
        F[0, 2], F[1, 2] = -np.sin(th) * u[0] - np.cos(th) * u[1], np.cos(th) * u[0] - np.sin(th) * u[1]
        G = np.eye(n)[:, :3]
        G[:2, :2] = se2.rot(th)
        Q = G @ np.diag([cfg.q_longitudinal_m2, cfg.q_lateral_m2, cfg.q_yaw_rad2]) @ G.T * dt / cfg.q_period_s
        Q[3:5, 3:5] += np.eye(2) * cfg.q_offset_m2 * dt / cfg.q_period_s
        yaw = f.s[2] + u[2]
        if bias:  # yaw' = yaw + u_yaw - b |u_xy|
            F[2, 5] = -np.hypot(u[0], u[1])
            Q[5, 5] += cfg.q_heading_bias * dt / cfg.q_period_s
            yaw -= f.s[f.ib] * np.hypot(u[0], u[1])
        f.predict(u, dt)
        assert np.isclose(f.s[2], se2.wrap(yaw))
        assert np.allclose(f.P, F @ P @ F.T + Q, rtol=0, atol=1e-12)
        ids = rng.choice(9, 3, replace=False)
        f.add_buildings(ids)
        A = rng.normal(size=(3, 3, 2)) * 0.3
        H = f._measurement(ids, A)
        P, R = f.P.copy(), np.diag([0.5, 0.4, 0.01])
        K = P @ H.T @ np.linalg.inv(H @ P @ H.T + R)
        I_K = np.eye(len(f.s)) - K @ H
        f.update(f.map_pose + rng.normal(size=3) * [0.5, 0.5, 0.02], R, ids, A)
        assert np.allclose(f.P, I_K @ P @ I_K.T + K @ R @ K.T, rtol=0, atol=1e-12)


def test_ekf_heading_bias_state_learns_an_odometry_that_turns_on_straights():
    # the odometry reports a turn of 1e-3 rad per metre on a straight road east; positions measured along it
    # (north = 0) teach the filter the bias, and its heading stays east where the plain filter's turns away
    def run(sigma):
        cfg = FilterParams(q_yaw_rad2=1e-6, heading_bias_sigma_rad_m=sigma, q_heading_bias=0.0)
        f = PoseEkf(np.zeros(3), cfg)
        for _ in range(60):
            f.predict(np.array([10.0, 0.0, 1e-2]), 1.25)
            f.update(np.array([f.x[0], 0.0, f.x[2]]), np.diag([1.0, 0.25, 1e6]))
        return f

    plain, biased = run(0.0), run(2e-3)
    assert biased.s[biased.ib] == pytest.approx(1e-3, rel=0.1)
    assert abs(biased.x[2]) < 0.2 * abs(plain.x[2])


def test_ekf_building_states_enter_and_leave():
    cfg = FilterParams(building_sigma_m=2.0)
    f = PoseEkf(np.zeros(3), cfg)
    f.add_buildings([7, 3, 7])
    assert f.buildings == [7, 3] and f.P.shape == (7, 7) and f.P[5, 5] == pytest.approx(4.0)
    A = np.array([np.eye(3, 2), np.zeros((3, 2))])
    f.update(np.array([1.0, 0.0, 0.0]), np.eye(3) * 1e-4, buildings=[7, 3], sensitivity=A)
    # the pose (sigma 0.5) and building 7 (sigma 2) share the 1 m by their variances
    assert f.x[0] == pytest.approx(0.25 / 4.25, abs=1e-3)
    assert f.building_shift(7)[0] == pytest.approx(4.0 / 4.25, abs=1e-3) and np.all(f.building_shift(3) == 0)
    f.drop_buildings([7])
    assert f.buildings == [3] and f.P.shape == (5, 5) and len(f.s) == 5 and np.all(f.building_shift(7) == 0)


def test_moved_walls_reach_points_beyond_the_maps_outline():
    walls = walls_from_rings([box(0.0, 10.0, 20.0, 10.0), box(40.0, 10.0, 20.0, 10.0)])  # south walls at y = 5
    pt, up = np.array([[0.0, 2.0], [40.0, 2.0]]), np.array([[0.0, -1.0], [0.0, -1.0]])  # 3 m south of both
    cfg = RegistrationParams()
    assert len(candidate_pairs(walls, pt, up, cfg)[0]) == 0  # beyond the 2 m gate
    shift = np.where(walls.building[:, None] == 0, [0.0, -2.5], 0.0)  # building 0 moved 2.5 m south
    moved = walls.shifted(shift)
    assert moved.tree_pad_m == pytest.approx(2.5) and np.all(moved.p0 == walls.p0 + shift)
    pi, wi, dist = candidate_pairs(moved, pt, up, cfg)
    assert list(pi) == [0] and walls.building[wi[0]] == 0 and dist[0] == pytest.approx(0.5)
    with pytest.raises(ValueError, match="shape"):
        walls.shifted(shift[:3])


def test_registering_against_moved_walls_changes_where_not_what_the_filter_measures():
    # Where every point stays associated, moving the walls back by the building states' shifts and adding
    # sum A_b d_b back is the same measurement: the same pose and shifts (a wrong sign doubles the shift).
    runs = {}
    for moves in (False, True):
        out: list = []
        err = _stand_before_a_misplaced_building(2.0, 20, moves_walls=moves, off_m=1.0, loc_out=out)
        loc, bad = out
        runs[moves] = (err, loc.ekf.building_shift(bad))
        assert runs[moves][1][1] > 0.05  # the misplaced building's state has learnt part of its 1 m
    assert runs[True][0] == pytest.approx(runs[False][0], abs=2e-3)
    assert np.allclose(runs[True][1], runs[False][1], atol=5e-3)


def test_the_normals_measure_the_heading_where_moved_outlines_turn_the_fit():
    from pipeline.odometry import se2

    rng = np.random.default_rng(4)
    rings = street(200)
    true = np.array([100.0, 0.0, 0.0])
    sp = surface_points(sample_points(walls_from_rings(rings), true, rng), SurfaceParams())
    # the map's outlines moved in a twist (ahead north and behind south moved out, the others in), none turned
    twisted = [r + [0.0, 1.5 * np.sign(r[:-1, 0].mean() - 100) * np.sign(r[:-1, 1].mean())] for r in rings]
    for yaw_err in (0.0, 0.03):
        x = true + [0.0, 0.0, yaw_err]
        R = se2.rot(x[2])
        xy, nrm = sp.xy @ R.T + x[:2], sp.normal @ R.T
        straight = register(walls_from_rings(rings), xy, nrm, x[:2], RegistrationParams(loss_scale_m=5.0))
        res = register(walls_from_rings(twisted), xy, nrm, x[:2], RegistrationParams(loss_scale_m=5.0))
        assert abs(res.delta[2] - straight.delta[2]) > 1e-3  # the moved outlines turn the point fit ...
        assert res.delta[2] + res.normal_dyaw_rad == pytest.approx(-yaw_err, abs=3e-4)  # ... not the normals
        assert 0 < res.normal_dyaw_se_rad < 0.02


def _stand_with_a_wrong_heading(normal_sigma: float) -> float:
    """A vehicle standing in a street while the filter starts 0.05 rad off in heading and the registration's own
    heading is all but ignored (sigma_yaw_rad 3): the final heading error, rad."""
    from pipeline.config.localization import LocalizationParams, LocalizationVariant
    from pipeline.localization.localizer import OsmLocalizer

    walls = walls_from_rings(street(length=200.0))
    truth = np.array([100.0, 0.0, 0.0])
    p = LocalizationParams.model_validate({"filter": {
        "init_sigma_rad": 0.1, "q_longitudinal_m2": 1e-4, "q_lateral_m2": 1e-4, "q_yaw_rad2": 1e-8,
        "sigma_yaw_rad": 3.0, "normal_yaw_sigma_rad": normal_sigma}})
    loc = OsmLocalizer(walls, p, LocalizationVariant(features="peaks", odometry="cfear3"), truth + [0.0, 0.0, 0.05])
    rng = np.random.default_rng(9)
    for i in range(10):
        x, row = loc.step(250_000 * i, truth, sample_points(walls, truth, rng, spacing=1.0))
        assert row.registered and (row.normal_dyaw_rad != 0) == (normal_sigma > 0)
    return abs(float(x[2]))


def test_the_normals_heading_corrects_a_filter_the_point_fit_cannot_turn():
    assert _stand_with_a_wrong_heading(0.0) > 0.04
    assert _stand_with_a_wrong_heading(0.02) < 0.005


def test_ekf_heading_update_equals_the_general_update_with_a_heading_row():
    rng = np.random.default_rng(2)
    cfg = FilterParams(offset_init_sigma_m=2.0, building_sigma_m=1.0)
    a = PoseEkf(np.array([1.0, 2.0, 0.3]), cfg)
    a.add_buildings([4, 7])
    A = rng.normal(size=(a.P.shape[0],) * 2)
    a.P = A @ A.T * 0.01 + np.eye(len(a.s)) * 0.1
    a.s = a.s + rng.normal(0, 0.1, len(a.s))
    P, s = a.P.copy(), a.s.copy()
    a.update_yaw(0.35, 0.02**2)
    H = np.zeros((1, len(s)))
    H[0, 2] = 1.0
    K = P @ H.T / (H @ P @ H.T + 0.02**2)
    assert np.allclose(a.s, s + (K * (0.35 - s[2])).ravel())
    assert np.allclose(a.P, (np.eye(len(s)) - K @ H) @ P)


def test_deskew_undoes_the_sweeps_motion_and_the_doppler_shift():
    from pipeline.localization.features import deskew

    rng = np.random.default_rng(2)
    truth = rng.uniform(-60, 60, (200, 2))  # where the points lie in the frame at the scan's time
    dt = rng.uniform(-0.125, 0.125, 200)
    v, beta = np.array([12.0, 0.4, 0.3]), 0.049
    # measured from the frame at dt (moved by v dt, turned by omega dt), then shown nearer by beta v_r
    c, s = np.cos(-v[2] * dt), np.sin(-v[2] * dt)
    d = truth - v[:2] * dt[:, None]
    seen = np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]])
    u = seen / np.linalg.norm(seen, axis=1, keepdims=True)
    seen = seen - beta * (u @ v[:2])[:, None] * u
    back = deskew(seen, dt, v, beta)
    # exact but for the velocity's turn over dt in the Doppler term (omega dt <= 0.04 rad of a 0.6 m shift)
    assert np.abs(back - truth).max() < 0.03 and np.abs(seen - truth).max() > 1.0
    np.testing.assert_allclose(deskew(seen, dt, v, 0.0, motion=False), seen)
    assert deskew(np.zeros((0, 2)), np.zeros(0), v, beta).shape == (0, 2)


def test_odometry_velocity_of_a_steady_turn():
    from pipeline.localization.localizer import odometry_velocity

    v = np.array([10.0, 0.0, 0.2])  # an arc of 50 m radius at 10 m/s
    t = np.arange(8) * 250_000
    th = v[2] * t * 1e-6
    odo = np.column_stack([v[0] / v[2] * np.sin(th), v[0] / v[2] * (1 - np.cos(th)), th])
    got = odometry_velocity(odo, t)
    np.testing.assert_allclose(got, np.tile(v, (8, 1)), rtol=1e-3, atol=1e-3)
    assert np.all(odometry_velocity(np.zeros((1, 3)), t[:1]) == 0)


def _distorted_drive(deskew_on: bool) -> float:
    """Drive a street at 12 m/s with a radar that sweeps over 0.25 s around each scan's time and shows returns
    nearer by beta v_r; the map is right and the odometry perfect: the mean position error (m) of ``localize``."""
    from pipeline.config.localization import LocalizationParams, LocalizationVariant
    from pipeline.localization.localizer import localize, radar_from_planar

    rings = street(length=400.0)
    walls = walls_from_rings(rings)
    n, speed, beta = 40, 12.0, 0.049
    t_us = np.arange(n) * 250_000
    truth = np.column_stack([20.0 + speed * t_us * 1e-6, np.zeros(n), np.zeros(n)])
    T = radar_from_planar(truth, -1.0, 80.0)
    rng = np.random.default_rng(4)

    def features(i: int, flip: float):
        world = sample_points(walls, truth[i], rng, spacing=1.0, noise=0.05) + truth[i, :2]  # yaw 0
        az = np.mod(np.arctan2(world[:, 1] - truth[i, 1], world[:, 0] - truth[i, 0]), 2 * np.pi)
        dt = (az / (2 * np.pi) - 0.5) * 0.25  # the sweep turns once around the scan's time
        seen = world - truth[i, :2] - np.column_stack([speed * dt, np.zeros_like(dt)])  # from where the radar was
        u = seen / np.linalg.norm(seen, axis=1, keepdims=True)
        return seen - beta * speed * u[:, :1] * u, dt

    p = LocalizationParams.model_validate({
        "filter": {"q_longitudinal_m2": 1e-3, "q_lateral_m2": 0.01, "q_yaw_rad2": 1e-5, "sigma_lateral_m": 0.3},
        "deskew": {"motion": deskew_on, "doppler_beta_s": beta if deskew_on else 0.0}})
    est, _ = localize(walls, p, LocalizationVariant(features="peaks", odometry="cfear3"), T[0], t_us,
                      np.linalg.inv(T[0]) @ T, features)
    return float(np.mean(np.hypot(*(est[:, :2, 3] - T[:, :2, 3]).T)))


def test_deskewed_features_remove_the_sweeps_bias():
    raw, fixed = _distorted_drive(False), _distorted_drive(True)
    assert raw > 0.15 and fixed < 0.2 * raw  # measured: 0.26 and 0.002 m


@pytest.mark.parametrize("loss", ["huber", "cauchy"])
def test_robust_cost_is_the_loss_whose_irls_weights_the_registration_uses(loss):
    from pipeline.localization.registration import robust_cost, robust_weights

    r, h = np.linspace(-6.0, 6.0, 49) + 0.05, 1e-5
    slope = (robust_cost(r + h, loss, 2.0) - robust_cost(r - h, loss, 2.0)) / (2 * h)  # rho'(r) = w(r) r
    assert np.allclose(slope / r, robust_weights(r, loss, 2.0), rtol=1e-5)
    assert robust_cost(np.zeros(1), loss, 2.0)[0] == 0.0


def _start_off_the_street(**registration) -> tuple[float, list]:
    """Stand in a street (facades 12 m either side) from a first pose 2.6 m to the left of the truth, beyond the
    2 m association gate of the facades, with these ``registration`` params: (final lateral error m, logs)."""
    from pipeline.config.localization import LocalizationParams, LocalizationVariant
    from pipeline.localization.localizer import OsmLocalizer

    walls = walls_from_rings(street(length=300.0))
    p = LocalizationParams.model_validate({
        "registration": registration,
        "filter": {"q_longitudinal_m2": 0.001, "q_lateral_m2": 0.01, "q_yaw_rad2": 1e-5, "init_sigma_m": 3.0,
                   "init_sigma_rad": 0.002, "sigma_lateral_m": 0.5}})
    truth = np.array([150.0, 0.0, 0.0])
    loc = OsmLocalizer(walls, p, LocalizationVariant(features="peaks", odometry="cfear3"), truth + [0.0, 2.6, 0.0])
    rng = np.random.default_rng(4)
    logs = []
    for i in range(10):
        x, row = loc.step(250_000 * i, truth, sample_points(walls, truth, rng, spacing=1.0))
        logs.append(row)
    return float(x[1] - truth[1]), logs


def test_round_gates_shrink_from_the_coarse_to_the_fine_gate():
    from pipeline.config.localization import RegistrationParams
    from pipeline.localization.registration import round_gates

    assert round_gates(RegistrationParams(max_distance_m=2.0, rounds=3)) == [2.0, 2.0, 2.0]
    g = round_gates(RegistrationParams(max_distance_m=2.0, coarse_distance_m=4.0, rounds=5))
    assert g == pytest.approx([4.0, 3.5, 3.0, 2.5, 2.0]) and g[-1] == 2.0
    assert round_gates(RegistrationParams(max_distance_m=2.0, coarse_distance_m=4.0, rounds=1)) == [2.0]
    assert round_gates(RegistrationParams(max_distance_m=2.0, coarse_distance_m=1.0, rounds=2)) == [2.0, 2.0]


def test_a_coarse_first_gate_reaches_walls_beyond_the_fine_gate():
    # the facades lie 2.6 m off, beyond the 2 m gate: the first rounds' 4 m reach associates them, the last round's
    # 2 m gate gives the fit
    err, logs = _start_off_the_street(coarse_distance_m=4.0)
    assert abs(err) < 0.3
    assert logs[0].registered and logs[0].observable == 3


def test_registering_from_beside_the_prediction_reaches_walls_beyond_the_gate():
    # from the prediction only the cross walls (along y) associate: the street's direction is unobserved
    err_one, logs_one = _start_off_the_street()
    assert abs(err_one) > 2.0 and all(r.start_dy_m == 0.0 for r in logs_one)
    # a start 1.5 m to the right lies 1.1 m from the facades: its fit has the lower loss and corrects the pose
    err, logs = _start_off_the_street(lateral_starts_m=1.5)
    assert abs(err) < 0.3
    assert logs[0].registered and logs[0].start_dy_m == pytest.approx(-1.5)
