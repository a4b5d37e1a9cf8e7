"""Geometry, ground truth, determinism and radar realism of the simulated world."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation, Slerp

from pipeline.io.groundtruth import read_radar_mask_png
from pipeline.io.semantickitti import read_label
from pipeline.io.sequence import open_sequence

STATIC = (50, 51, 71, 80)  # building, fence, trunk, pole
BUILDING_CLASS = (50, 51)  # SemanticKITTI building and fence: the building class (SPEC §1)


def _seq(tiny_world, k=0):
    return open_sequence(sorted(p for p in tiny_world.iterdir() if p.is_dir())[k])


def _interp_poses(table, t_us):
    """T_enu_sensor at arbitrary times by linear/slerp interpolation of the pose table."""
    T = table.T_enu_sensor()
    slerp = Slerp(table.t_us.astype(np.float64), Rotation.from_matrix(T[:, :3, :3]))
    t = np.clip(t_us, table.t_us[0], table.t_us[-1]).astype(np.float64)
    out = np.tile(np.eye(4), (len(t), 1, 1))
    out[:, :3, :3] = slerp(t).as_matrix()
    for k in range(3):
        out[:, k, 3] = np.interp(t, table.t_us, T[:, k, 3])
    return out


def _lidar_enu(seq, i, static_only=True):
    pts = seq.lidar(i)
    sem, _ = read_label(seq.root / "groundtruth" / "lidar" / f"{seq.lidar_times_us[i]}.label", len(pts))
    keep = np.isin(sem, STATIC) if static_only else np.ones(len(pts), bool)
    t_us = seq.lidar_times_us[i] + np.round(pts[keep, 5].astype(np.float64) * 1e6).astype(np.int64)
    T = _interp_poses(seq.lidar_poses(), t_us)
    return np.einsum("nij,nj->ni", T[:, :3, :3], pts[keep, :3]) + T[:, :3, 3], sem[keep]


def _plane_residuals(a, b, k=8):
    """Distances of points a to the local planes of cloud b (k nearest neighbours within 1 m).

    Returns (|residual| [M], plane normal [M, 3]) for the M points of a that have such a plane.
    """
    tree = cKDTree(b)
    d, idx = tree.query(a, k=k)
    ok = d[:, -1] < 1.0
    nb = b[idx[ok]]
    c = nb - nb.mean(1, keepdims=True)
    _, _, vt = np.linalg.svd(c, full_matrices=False)
    n = vt[:, -1]
    return np.abs(np.sum((a[ok] - nb.mean(1)) * n, axis=1)), n


def _point_to_plane(a, b, k=8):
    """Median point-to-plane distance of a to b and the number of points it is taken over."""
    res, _ = _plane_residuals(a, b, k)
    return float(np.median(res)), len(res)


def test_lidar_scans_one_second_apart_align(tiny_world):
    seq = _seq(tiny_world)
    j = len(seq.lidar_times_us) - 2
    i = j - 10  # 1 s apart, late in the drive when the ego car is fast (> 3 m/s): motion distortion matters
    speed = np.linalg.norm(seq.lidar_poses().vel_enu_mps[i])
    assert speed > 3.0
    assert seq.lidar_times_us[j] - seq.lidar_times_us[i] == 1_000_000
    a, _ = _lidar_enu(seq, i)
    b, _ = _lidar_enu(seq, j)
    med, n = _point_to_plane(a, b)
    assert n > 200
    assert med < 0.1
    # without per-point motion compensation the same check fails (the car moves during the sweep)
    pts = seq.lidar(i)
    sem, _ = read_label(seq.root / "groundtruth" / "lidar" / f"{seq.lidar_times_us[i]}.label", len(pts))
    T0 = seq.lidar_poses().T_enu_sensor()[i]
    raw = pts[np.isin(sem, STATIC), :3] @ T0[:3, :3].T + T0[:3, 3]
    # on surfaces facing the direction of travel, where the distortion (speed x time offset) shows
    heading = seq.lidar_poses().vel_enu_mps[i] / speed
    res_c, n_c = _plane_residuals(a, b)
    res_r, n_r = _plane_residuals(raw, b)
    facing_c, facing_r = np.abs(n_c @ heading) > 0.7, np.abs(n_r @ heading) > 0.7
    assert facing_c.sum() > 50 and facing_r.sum() > 50
    assert np.median(res_c[facing_c]) < 0.1
    assert np.median(res_r[facing_r]) > 1.5 * np.median(res_c[facing_c])


def test_radar_building_bins_align_with_lidar_through_calibration(tiny_world):
    seq = _seq(tiny_world)
    T_rl = seq.T_radar_lidar()
    i = 8
    scan = seq.radar(i)
    gt = read_radar_mask_png(seq.root / "groundtruth" / "radar" / f"{scan.t_us}.png")
    power = np.where((gt & 4) > 0, scan.power.astype(np.int64), -1)
    power[:, : int(3.0 / scan.resolution_m)] = -1
    rows = np.flatnonzero(power.max(1) > 0)
    cols = power[rows].argmax(1)
    r = (cols + 0.5) * scan.resolution_m
    az = scan.azimuth_rad[rows]
    p_radar = np.column_stack([r * np.cos(az), r * np.sin(az), np.zeros_like(r)])
    T = _interp_poses(seq.radar_poses(), scan.azimuth_t_us[rows])
    p_enu = np.einsum("nij,nj->ni", T[:, :3, :3], p_radar) + T[:, :3, 3]
    # lidar building points at the nearest lidar scan, moved into ENU through the radar pose and T_radar_lidar
    j = int(np.argmin(np.abs(seq.lidar_times_us - scan.t_us)))
    pts = seq.lidar(j)
    sem, _ = read_label(seq.root / "groundtruth" / "lidar" / f"{seq.lidar_times_us[j]}.label", len(pts))
    sel = np.isin(sem, BUILDING_CLASS)
    t_us = seq.lidar_times_us[j] + np.round(pts[sel, 5].astype(np.float64) * 1e6).astype(np.int64)
    T_er = _interp_poses(seq.radar_poses(), t_us) @ T_rl
    q = np.einsum("nij,nj->ni", T_er[:, :3, :3], pts[sel, :3]) + T_er[:, :3, 3]
    d, _ = cKDTree(q[:, :2]).query(p_enu[:, :2])
    assert len(rows) > 20
    assert np.median(d) < 0.3


def test_ground_truth_is_consistent(tiny_world, tiny_cfg):
    from shapely import distance, points

    from pipeline.sim.dataset import city
    from pipeline.sim.world import building_class_outlines

    world = city(tiny_cfg.world_seed, tiny_cfg.world_size_m)
    walls = building_class_outlines(world)  # building walls and fences
    seq = _seq(tiny_world)
    off = np.array([world.origin.easting_m, world.origin.northing_m, world.origin.altitude_m])
    xyz, sem = _lidar_enu(seq, 10, static_only=False)
    bld = xyz[np.isin(sem, BUILDING_CLASS)] - off
    assert len(bld) > 100
    d = distance(walls, points(bld[:, :2]))
    assert np.percentile(d, 95) < 0.15
    other = xyz[np.isin(sem, (40, 48, 72))] - off
    assert np.median(distance(walls, points(other[::10, :2]))) > 1.0
    scan = seq.radar(6)
    gt = read_radar_mask_png(seq.root / "groundtruth" / "radar" / f"{scan.t_us}.png")
    a, b = np.nonzero(gt & 4)
    r = (b + 0.5) * scan.resolution_m
    T = _interp_poses(seq.radar_poses(), scan.azimuth_t_us[a])
    az = scan.azimuth_rad[a]
    p = np.einsum("nij,nj->ni", T[:, :3, :3], np.column_stack([r * np.cos(az), r * np.sin(az), 0 * r])) + T[:, :3, 3]
    d = distance(walls, points(p[:, :2] - off[:2]))
    # every labelled bin is within a range cell of a wall inside the -3 dB beam (half width bw/2), widened
    # by half the angular sliver one beam ray stands for (rays span +-bw, rays_horizontal of them)
    bw = np.deg2rad(tiny_cfg.radar.horizontal_beam_deg)
    sliver = 2 * bw / (tiny_cfg.radar.rays_horizontal - 1)
    bound = 0.1 + np.tan(bw / 2 + sliver / 2) * r
    assert len(a) > 100
    assert np.mean(d <= bound) > 0.98
    # and the check can fail: the same bins with the azimuth convention mirrored miss the walls
    q = np.column_stack([r * np.cos(-az), r * np.sin(-az), 0 * r])
    p_m = np.einsum("nij,nj->ni", T[:, :3, :3], q) + T[:, :3, 3]
    assert np.mean(distance(walls, points(p_m[:, :2] - off[:2])) <= bound) < 0.5


def test_same_seed_same_bytes_other_seed_differs(tmp_path, tiny_cfg):
    from pipeline.sim import simulate_sequence

    seq = tiny_cfg.sequences[0].model_copy(update={"route_length_m": 3.0})
    out = [simulate_sequence(tiny_cfg, s, tmp_path / n, progress=False)
           for n, s in (("a", seq), ("b", seq), ("c", seq.model_copy(update={"seed": 999})))]
    files = sorted(p.relative_to(out[0]) for p in out[0].rglob("*") if p.is_file())
    assert len(files) > 20
    for f in files:
        assert (out[0] / f).read_bytes() == (out[1] / f).read_bytes(), f
    lid = sorted((out[0] / "lidar").iterdir())[0]
    other = sorted((out[2] / "lidar").iterdir())[0]
    assert lid.read_bytes() != other.read_bytes()
    from pipeline.sim.world import build_world

    w1, w2 = build_world(1, 250.0), build_world(2, 250.0)
    assert len(w1.buildings) != len(w2.buildings) or not np.allclose(w1.streets.nodes_xy, w2.streets.nodes_xy)


def test_radar_is_harder_than_lidar(tiny_cfg):
    """Bright radar bins include noise; vegetation fluctuates between scans more than buildings."""
    from pipeline.sim.dataset import city, city_parts, sensors_from
    from pipeline.sim.writer import DriveSim, SequenceSpec

    w = city(tiny_cfg.world_seed, tiny_cfg.world_size_m)
    lid, rad = city_parts(tiny_cfg.world_seed, tiny_cfg.world_size_m, 1.0)
    model = sensors_from(tiny_cfg).radar
    near = int(3.0 / model.resolution_m)
    noise, diff_veg, diff_bld = [], [], []
    for seed in (100, 101, 102):  # three starting places, pooled
        sim = DriveSim(w, lid, rad, SequenceSpec("boreas-2024-06-03-10-15", seed, 10.0, "clear", 1.0, 1.0))
        # the ego car is at rest at the start: two consecutive sweeps from the same place
        assert sim.drive.start_still_s >= 1.0
        p1, g1 = sim.radar_scan(model, 0.5)
        p2, g2 = sim.radar_scan(model, 0.75)
        bright = p1[:, near:] > 110
        noise.append(g1[:, near:][bright] == 0)
        diff = np.abs(p1.astype(float) - p2.astype(float))
        veg = ((g1 & 2) > 0) & ((g2 & 2) > 0) & ((g1 & 4) == 0)
        bld = ((g1 & 4) > 0) & ((g2 & 4) > 0) & ((g1 & 2) == 0)
        diff_veg.append(diff[veg])
        diff_bld.append(diff[bld])
    noise, diff_veg, diff_bld = (np.concatenate(v) for v in (noise, diff_veg, diff_bld))
    # most bright bins are real structure, a measurable minority is noise (side lobes, ghosts, speckle)
    assert len(noise) > 1000
    assert 0.05 < float(np.mean(noise)) < 0.5
    assert len(diff_veg) > 500 and len(diff_bld) > 500
    assert diff_veg.mean() > 1.3 * diff_bld.mean()
    # at rest a building is the same from sweep to sweep up to thermal noise (speckle is set by the geometry)
    assert diff_bld.mean() < 1.0


def test_static_structure_unchanged_at_rest(tiny_world, tiny_cfg):
    """During the stationary start, scans a second apart see static structure unchanged up to noise."""
    seq = _seq(tiny_world)
    t0 = seq.lidar_times_us[0]
    i, j = 0, 10
    assert seq.lidar_times_us[j] - t0 == 1_000_000
    assert seq.lidar_times_us[j] + 50_000 <= seq.radar_times_us[0] - 125_000 + tiny_cfg.start_still_s * 1e6
    # lidar, in the sensor frame: building points of one scan lie on those of the other within range noise
    clouds = []
    for k in (i, j):
        pts = seq.lidar(k)
        sem, _ = read_label(seq.root / "groundtruth" / "lidar" / f"{seq.lidar_times_us[k]}.label", len(pts))
        clouds.append(pts[np.isin(sem, STATIC), :3])
    d, _ = cKDTree(clouds[1]).query(clouds[0])
    assert len(d) > 300
    assert np.median(d) < 2.5 * tiny_cfg.lidar.range_noise_m
    # radar: the building ground truth of consecutive sweeps at rest is the same and so is its power
    a, b = seq.radar(0), seq.radar(1)
    assert b.azimuth_t_us[-1] <= seq.radar_times_us[0] - 125_000 + tiny_cfg.start_still_s * 1e6
    ga, gb = (read_radar_mask_png(seq.root / "groundtruth" / "radar" / f"{s.t_us}.png") & 4 > 0 for s in (a, b))
    assert ga.sum() > 200
    assert (ga & gb).sum() >= 0.98 * (ga | gb).sum()
    both = ga & gb
    assert np.abs(a.power[both].astype(float) - b.power[both].astype(float)).mean() < 1.0
