"""End to end: localize_osm (every variant) and evaluate_localization on a small synthetic Boreas-layout
sequence with a known wall map; robustness to map flaws; error cases; ground truth beyond the first
pose is never read."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import yaml

from pipeline.io.odometry_format import read_boreas_odometry, write_boreas_odometry
from pipeline.localization.walls import WallMap
from pipeline.odometry import se2
from pipeline.odometry.synthetic import ENU_ORIGIN, Trajectory, random_city, write_sequence
from pipeline.store import atomic_store, write_dense

T0 = 1_633_082_400_000_000
SEQ = "boreas-2021-10-01-10-00"
N_SCANS = 48


def wallmap_of(boxes: np.ndarray) -> WallMap:
    """The synthetic world's walls [4 B, 2, 2] (radar world, z down) as a WallMap in ENU with outward normals."""
    w = boxes.copy()
    w[..., 1] *= -1  # world (z down) -> ENU (T_enu_world = diag(1, -1, -1))
    w += ENU_ORIGIN[:2]
    centre = np.repeat(w.reshape(-1, 8, 2).mean(axis=1), 4, axis=0)
    d = w[:, 1] - w[:, 0]
    n = np.column_stack([d[:, 1], -d[:, 0]]) / np.linalg.norm(d, axis=1)[:, None]
    mid = w.mean(axis=1)
    n[np.sum((mid - centre) * n, axis=1) < 0] *= -1
    return WallMap(w[:, 0].copy(), w[:, 1].copy(), n, np.repeat(np.arange(len(w) // 4), 4))


def drifted_odometry(traj: Trajectory, t: np.ndarray) -> np.ndarray:
    """T_world_radar [S, 4, 4] of the true motion with a scale error and a yaw drift (a poor odometry)."""
    poses = traj.pose(t)
    out = [poses[0]]
    for a, b in zip(poses[:-1], poses[1:], strict=True):
        rel = se2.between(a, b)
        rel = np.array([rel[0] * 1.03, rel[1], rel[2] + 0.004])
        out.append(se2.compose(out[-1], rel))
    return np.stack([se2.to_matrix(p) for p in out])


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    root = tmp_path_factory.mktemp("loc_project")
    rng = np.random.default_rng(7)
    ramp = [(0.25, 0.75 * (i + 1), 0.0) for i in range(12)]
    traj = Trajectory.from_profile(T0, 17, [(2, 0, 0), *ramp, (4, 9.0, 0.12), (10, 9.0, -0.05)])
    boxes = random_city(rng, traj, n_boxes=70, extent_m=35)
    t = T0 + 125_000 + np.arange(N_SCANS) * 250_000
    write_sequence(root / "raw" / SEQ, traj, boxes, t, rng, bins=1200, noise_std=6.0, azimuths=240)  # few noise peaks above 50
    walls = wallmap_of(boxes)
    walls.save(root / "map" / f"{SEQ}.npz")
    T_odo = drifted_odometry(traj, t)
    for v in ("cfear3", "only_building_imu"):
        write_boreas_odometry(root / "odometry" / v / f"{SEQ}.txt", t, T_odo)
    from pipeline.io.sequence import open_sequence

    seq = open_sequence(root / "raw" / SEQ)
    power = np.stack([seq.radar(i).power for i in range(len(t))])
    with atomic_store(root / "work" / "radar_seg" / f"{SEQ}.zarr") as g:
        write_dense(g, "t_us", t)
        q = power.copy()
        q[q < 90] = 0  # a stand-in building mask: the walls are the strong returns
        write_dense(g, "masked/only_building", q)
    params = yaml.safe_load(open("params.yaml"))
    params["data"].update(raw_dir=str(root / "raw"), work_dir=str(root / "work"), sequences=[SEQ], train=[], val=[], test=[SEQ])
    params["localization"].update(out_dir=str(root / "loc"), odometry_dir=str(root / "odometry"))
    # this odometry is 3 % long (~0.1 m^2 per 1.25 s along the track, ten times CFEAR-3's drift, for which the
    # default 1e-3 is set): the filter is told so, with Radar-OSM's longitudinal process noise
    params["localization"]["filter"]["q_longitudinal_m2"] = 0.4
    # and its heading drifts 0.004 rad per scan (0.02 rad per 1.25 s, ~4e-4 rad^2: a hundred times CFEAR-3's
    # random walk, for which the default 1e-5 is set), for every odometry variant the fixture writes
    params["localization"]["filter"]["q_yaw_rad2"] = 4e-4
    params["localization"]["filter"]["q_yaw_by_odometry_rad2"] = {}
    params["build_map"]["out_dir"] = str(root / "map")
    params["evaluate_localization"].update(metrics_path=str(root / "metrics" / "localization.json"),
                                           report_dir=str(root / "reports"))
    (root / "params.yaml").write_text(yaml.safe_dump(params))
    return root, walls, boxes


def _params(root, name, **loc):
    p = yaml.safe_load((root / "params.yaml").read_text())
    for k, v in loc.items():
        if k == "map_dir":  # the wall maps live where build_map writes them
            p["build_map"]["out_dir"] = v
        elif isinstance(v, dict):
            p["localization"][k].update(v)
        else:
            p["localization"][k] = v
    path = root / f"{name}.yaml"
    path.write_text(yaml.safe_dump(p))
    return path


def _errors(root, out, variant):
    from pipeline.io.boreas import read_poses_csv

    t, T = read_boreas_odometry(out / variant / f"{SEQ}.txt")
    gt = read_poses_csv(root / "raw" / SEQ / "applanix" / "radar_poses.csv")
    return np.linalg.norm(T[:, :2, 3] - gt.xyz_enu_m[:, :2], axis=1)


def test_localize_every_variant_and_evaluate(project):
    from stages.evaluate_localization import main as evaluate
    from stages.localize_osm import main as localize

    root, _, _ = project
    params = root / "params.yaml"
    variants = yaml.safe_load(params.read_text())["localization"]["variants"]
    for v in variants:
        localize(sequence=SEQ, variant=v, params=params)
        for f in (f"{SEQ}.txt", f"{SEQ}.tum", f"{SEQ}/log.csv", f"{SEQ}/config.json"):
            assert (root / "loc" / v / f).stat().st_size > 0
    dead = _errors(root, root / "loc", "odometry_only")
    hong = _errors(root, root / "loc", "hong")
    assert dead[-1] > 3.0  # the odometry drifts...
    assert hong.mean() < 0.5 * dead.mean() and hong.max() < 1.5  # ...the map holds the pose
    rows = (root / "loc" / "hong" / SEQ / "log.csv").read_text().strip().splitlines()
    assert len(rows) == N_SCANS + 1 and rows[0].startswith("t_us,features,stacked,surface_points,associations")
    # TUM: seconds, the same positions
    tum = np.loadtxt(root / "loc" / "hong" / f"{SEQ}.tum")
    _, T = read_boreas_odometry(root / "loc" / "hong" / f"{SEQ}.txt")
    assert np.allclose(tum[:, 1:3], T[:, :2, 3], atol=1e-6) and abs(tum[0, 0] - (T0 + 125_000) * 1e-6) < 1e-6

    evaluate(params=params)
    m = json.loads((root / "metrics" / "localization.json").read_text())
    for v in variants:
        assert m[f"{v}/mean/mean_error_m"] == m[f"{v}/{SEQ}/mean_error_m"]
        assert {"median_error_m", "p95_error_m", "max_error_m", "lateral_rmse_m", "longitudinal_rmse_m",
                "yaw_rmse_deg"} <= {k.split("/")[-1] for k in m if k.startswith(f"{v}/{SEQ}/")}
    assert abs(m[f"hong/{SEQ}/mean_error_m"] - hong.mean()) < 1e-6
    assert "semantic_odometry/mean/improvement_vs_hong_pct" in m
    table = (root / "reports" / "table5.md").read_text()
    assert "| Hong et al. 2023 |" in table and "3.4–5.4" in table
    assert (root / "reports" / "trajectories" / f"{SEQ}.png").stat().st_size > 0
    csv = (root / "reports" / "error_vs_distance" / f"hong__{SEQ}.csv").read_text().splitlines()
    assert csv[0].startswith("distance_m,error_m") and len(csv) == N_SCANS + 1


def test_ground_truth_beyond_the_first_pose_is_not_read(project):
    from stages.localize_osm import main as localize

    root, _, _ = project
    if not (root / "loc" / "hong" / f"{SEQ}.txt").exists():
        localize(sequence=SEQ, variant="hong", params=root / "params.yaml")
    raw2 = root / "raw_hidden"
    shutil.copytree(root / "raw" / SEQ, raw2 / SEQ)
    gt = raw2 / SEQ / "applanix" / "radar_poses.csv"
    lines = gt.read_text().splitlines()
    fields = len(lines[0].split(","))
    gt.write_text("\n".join(lines[:2] + [",".join(["nan"] * fields)] * (len(lines) - 2)) + "\n")
    p = yaml.safe_load((root / "params.yaml").read_text())
    p["data"]["raw_dir"] = str(raw2)
    p["localization"]["out_dir"] = str(root / "loc_hidden")
    (root / "hidden.yaml").write_text(yaml.safe_dump(p))
    localize(sequence=SEQ, variant="hong", params=root / "hidden.yaml")
    for f in (f"{SEQ}.txt", f"{SEQ}.tum", f"{SEQ}/log.csv"):
        assert (root / "loc_hidden" / "hong" / f).read_bytes() == (root / "loc" / "hong" / f).read_bytes()


def test_map_flaws_do_not_diverge_and_gaps_run_on_odometry(project):
    from stages.localize_osm import main as localize

    root, walls, boxes = project
    rng = np.random.default_rng(3)
    # offset map (0.8 m), a fifth of the buildings missing, three invented ones
    keep = np.repeat(rng.random(len(boxes) // 4) > 0.2, 4)
    fake = boxes[:12] + np.array([0.0, 60.0])  # three buildings moved 60 m: invented ones
    both = wallmap_of(np.concatenate([boxes[keep] + np.array([0.8, 0.0]), fake]))
    mdir = root / "map_flawed"
    both.save(mdir / f"{SEQ}.npz")
    localize(sequence=SEQ, variant="hong", params=_params(root, "flawed", map_dir=str(mdir), out_dir=str(root / "loc_flawed")))
    err = _errors(root, root / "loc_flawed", "hong")
    dead = _errors(root, root / "loc", "odometry_only") if (root / "loc" / "odometry_only").exists() else None
    assert err.max() < 2.5
    if dead is not None:
        assert err[-1] < dead[-1]
    # a stretch with no building in range: only the walls near the start remain in the map
    from pipeline.io.boreas import read_poses_csv

    p0 = read_poses_csv(root / "raw" / SEQ / "applanix" / "radar_poses.csv").xyz_enu_m[0, :2]
    near = np.linalg.norm((walls.p0 + walls.p1) / 2 - p0, axis=1) < 20
    assert near.any()
    gap = WallMap(walls.p0[near], walls.p1[near], walls.normal[near], walls.building[near])
    gdir = root / "map_gap"
    gap.save(gdir / f"{SEQ}.npz")
    localize(sequence=SEQ, variant="hong",
             params=_params(root, "gap", map_dir=str(gdir), out_dir=str(root / "loc_gap"), map_margin_m=200.0))
    rows = (root / "loc_gap" / "hong" / SEQ / "log.csv").read_text().strip().splitlines()
    head = rows[0].split(",")
    recs = [dict(zip(head, r.split(","), strict=True)) for r in rows[1:]]
    late = recs[-5:]
    assert all(r["odometry_only"] == "True" and not r["registered"] == "True" for r in late)
    assert any(r["reason"] in ("no walls in range", "too few associations") for r in late)
    assert any(r["registered"] == "True" for r in recs[:20])


def test_gated_registrations_are_rejected_and_logged(project):
    from stages.localize_osm import main as localize

    root, _, _ = project
    if not (root / "loc" / "odometry_only" / f"{SEQ}.txt").exists():
        localize(sequence=SEQ, variant="odometry_only", params=root / "params.yaml")
    out = root / "loc_gate"
    localize(sequence=SEQ, variant="hong",
             params=_params(root, "gate", out_dir=str(out), filter={"gate_m": 0.001, "gate_rad": 0.0001}))
    rows = (out / "hong" / SEQ / "log.csv").read_text().strip().splitlines()
    head = rows[0].split(",")
    recs = [dict(zip(head, r.split(","), strict=True)) for r in rows[1:]]
    assert sum(r["rejected"] == "True" for r in recs) > 20
    assert all(r["reason"].startswith("gated") for r in recs if r["rejected"] == "True")
    assert not any(r["registered"] == "True" for r in recs)
    _, a = read_boreas_odometry(out / "hong" / f"{SEQ}.txt")
    _, b = read_boreas_odometry(root / "loc" / "odometry_only" / f"{SEQ}.txt")
    assert np.allclose(a, b, atol=1e-9)  # every correction rejected: dead reckoning


def _expect_error(root, params, variant="hong"):
    from stages.localize_osm import main as localize

    out = yaml.safe_load(params.read_text())["localization"]["out_dir"]
    with pytest.raises(SystemExit) as exc:
        localize(sequence=SEQ, variant=variant, params=params)
    assert exc.value.code == 2
    from pathlib import Path

    assert not Path(out).exists() or not any(Path(out).rglob("*.*"))  # no partial outputs


def test_error_cases_name_the_file_and_write_nothing(project, capsys):
    root, walls, _ = project
    # a map with no walls
    empty = root / "map_empty" / f"{SEQ}.npz"
    empty.parent.mkdir()
    np.savez(empty, p0=np.zeros((0, 2)), p1=np.zeros((0, 2)), normal=np.zeros((0, 2)),
             building=np.zeros(0, np.int64), crs=np.array("EPSG:32617"))
    _expect_error(root, _params(root, "e1", map_dir=str(empty.parent), out_dir=str(root / "err1")))
    assert "no walls" in capsys.readouterr().err
    # a map that does not cover the trajectory
    far = WallMap(walls.p0 + 5000, walls.p1 + 5000, walls.normal, walls.building)
    far.save(root / "map_far" / f"{SEQ}.npz")
    _expect_error(root, _params(root, "e2", map_dir=str(root / "map_far"), out_dir=str(root / "err2")))
    err = capsys.readouterr().err
    assert "does not cover" in err and "map_far" in err
    # an odometry file with fewer scans than the radar
    odir = root / "odo_short" / "cfear3"
    odir.mkdir(parents=True)
    lines = (root / "odometry" / "cfear3" / f"{SEQ}.txt").read_text().splitlines()
    (odir / f"{SEQ}.txt").write_text("\n".join(lines[:-5]) + "\n")
    _expect_error(root, _params(root, "e3", odometry_dir=str(odir.parent), out_dir=str(root / "err3")))
    err = capsys.readouterr().err
    assert "odo_short" in err and f"has {N_SCANS - 5} poses" in err
    # an unknown variant
    _expect_error(root, _params(root, "e4", out_dir=str(root / "err4")), variant="lidar_only")


def test_all_variants_in_two_processes_match_one_by_one(project):
    """The stage's default (every variant, compute.workers processes) writes what single-variant calls write."""
    from stages.localize_osm import main as localize

    root, _, _ = project
    variants = yaml.safe_load((root / "params.yaml").read_text())["localization"]["variants"]
    one = _params(root, "one", out_dir=str(root / "loc_one"))
    for v in variants:
        localize(sequence=SEQ, variant=v, params=one)
    two = _params(root, "two", out_dir=str(root / "loc_two"))
    p = yaml.safe_load(two.read_text())
    p["compute"] = {"workers": 2}
    two.write_text(yaml.safe_dump(p))
    localize(sequence=SEQ, variant=None, params=two)
    for v in variants:
        for f in (f"{SEQ}.txt", f"{SEQ}.tum", f"{SEQ}/log.csv"):
            assert (root / "loc_two" / v / f).read_bytes() == (root / "loc_one" / v / f).read_bytes(), (v, f)


def test_localization_runs_numpy_on_one_blas_thread():
    """Every localize_osm process runs numpy's BLAS on one thread (threads would only oversubscribe the cores
    beside the parallel variants), also a fresh worker process that has not loaded numpy yet; the limit ends
    with the block."""
    import subprocess
    import sys
    from pathlib import Path

    code = (
        "import json, sys\n"
        "from stages.localize_osm import one_blas_thread\n"
        "fresh = 'numpy' not in sys.modules\n"
        "from threadpoolctl import threadpool_info\n"
        "def blas():\n"
        "    return [i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas']\n"
        "with one_blas_thread():\n"
        "    inside = blas()\n"
        "print(json.dumps([fresh, inside, blas()]))\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[1])
    fresh, inside, after = json.loads(run.stdout)
    assert fresh  # the stage module loads no numpy of its own: the limit has to
    assert inside and inside == [1] * len(inside)
    assert len(after) == len(inside)
