"""End to end: run_odometry (raw, gyro and masked variants) then evaluate_odometry, on a small
synthetic Boreas-layout sequence; odometry runs without the ground-truth poses on disk."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import yaml

from pipeline.io.sequence import open_sequence
from pipeline.odometry.synthetic import Trajectory, random_city, write_sequence
from pipeline.store import atomic_store, write_dense

T0 = 1_633_082_400_000_000
SEQ = "boreas-2021-10-01-10-00"
VARIANTS = ["cfear3", "imu", "only_building", "only_building_imu"]


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    root = tmp_path_factory.mktemp("odom_project")
    rng = np.random.default_rng(4)
    ramp = [(0.25, 0.75 * (i + 1), 0.0) for i in range(12)]  # 3 m/s^2 up to 9 m/s
    traj = Trajectory.from_profile(T0, 16, [(2, 0, 0), *ramp, (4, 9.0, 0.1), (10, 9.0, -0.06)])
    walls = random_city(rng, traj, n_boxes=60, extent_m=35)
    t = T0 + 125_000 + np.arange(64) * 250_000
    write_sequence(root / "raw" / SEQ, traj, walls, t, rng, bins=800)
    seq = open_sequence(root / "raw" / SEQ)
    power = np.stack([seq.radar(i).power for i in range(len(t))])
    with atomic_store(root / "work" / "radar_seg" / f"{SEQ}.zarr") as g:
        write_dense(g, "t_us", t)
        for m in ("none_removed", "vehicle_removed", "only_building"):
            q = power.copy()
            if m == "only_building":
                q[q < 90] = 0  # a stand-in mask: drops weak clutter
            write_dense(g, f"masked/{m}", q)
    params = yaml.safe_load(open("params.yaml"))
    params["data"].update(raw_dir=str(root / "raw"), work_dir=str(root / "work"), sequences=[SEQ], train=[], val=[],
                          test=[SEQ])
    params["odometry"]["out_dir"] = str(root / "odometry")
    # write_sequence's gyro is MEMS-class (bias 0.003 rad/s, noise 0.002 rad/s per sample), not params.yaml's
    # tactical grade: its 2 s stationary start gives the bias by the plain mean (the tactical prior would shrink
    # it to ~0 and leave 2.4 deg of gyro drift for the tight gyro prior to follow)
    params["odometry"]["gyro_bias_prior_rps"] = None
    params["evaluate_odometry"].update(
        variants=VARIANTS,
        metrics_path=str(root / "metrics" / "odometry.json"),
        report_dir=str(root / "reports"),
    )
    (root / "params.yaml").write_text(yaml.safe_dump(params))
    return root


def test_run_and_evaluate(project):
    from stages.evaluate_odometry import main as evaluate
    from stages.run_odometry import main as run

    params = project / "params.yaml"
    gt = project / "raw" / SEQ / "applanix" / "radar_poses.csv"
    hidden = project / "radar_poses.csv.hidden"
    shutil.move(gt, hidden)  # odometry must not need the ground truth
    try:
        run(sequence=SEQ, variants=",".join(VARIANTS), params=params)
    finally:
        shutil.move(hidden, gt)
    for v in VARIANTS:
        assert (project / "odometry" / v / f"{SEQ}.txt").exists()
        for f in (f"{SEQ}.kitti", f"{SEQ}.tum", "log.csv", "config.json"):
            assert (project / "odometry" / v / SEQ / f).exists()
    log_rows = (project / "odometry" / "cfear3" / SEQ / "log.csv").read_text().strip().splitlines()
    assert len(log_rows) == 65 and log_rows[0].startswith("t_us,degraded,reason")
    mse = json.loads((project / "odometry" / "only_building" / SEQ / "kstrongest_mse.json").read_text())
    assert mse["scans"] == 64 and mse["kstrongest_mse"] > 0

    evaluate(params=params)
    metrics = json.loads((project / "metrics" / "odometry.json").read_text())
    for v in VARIANTS:
        assert 0 < metrics[f"{v}/{SEQ}/trans_drift_pct"] < 2.0
        assert metrics[f"{v}/mean/trans_drift_pct"] == metrics[f"{v}/{SEQ}/trans_drift_pct"]
        assert f"{v}/pooled/rot_drift_deg_per_100m" in metrics
    assert "only_building_imu/mean/improvement_over_cfear3_pct" in metrics
    table = (project / "reports" / "table2.md").read_text()
    assert "| CFEAR-3 |" in table and "| Only building + IMU |" in table and "**" in table
    for f in (f"trajectories/{SEQ}.png", "fig10_mse.png", "fig10.json"):
        assert (project / "reports" / f).stat().st_size > 0


def test_unknown_variant_is_a_clean_error(project):
    from stages.run_odometry import main as run

    with pytest.raises(SystemExit) as exc:
        run(sequence=SEQ, variants="cfear3,lidar", params=project / "params.yaml")
    assert exc.value.code == 2


TIMING = ("filter_s", "surfels_s", "registration_s")  # wall times: kept out of log.csv so reruns are byte-identical


def _outputs(root):
    """Every output file's bytes; config.json without workers and out_dir."""
    out = {}
    for f in sorted(root.rglob("*")):
        if not f.is_file():
            continue
        data = f.read_bytes()
        if f.name == "log.csv":
            header = data.decode().splitlines()[0].split(",")
            assert "t_us" in header and not set(TIMING) & set(header)
        elif f.name == "config.json":
            cfg = json.loads(data)
            cfg["odometry"].pop("workers")
            cfg["odometry"].pop("out_dir")
            data = json.dumps(cfg, sort_keys=True).encode()
        out[str(f.relative_to(root))] = data
    return out


def test_outputs_do_not_depend_on_workers(project):
    from stages.run_odometry import main as run

    params = yaml.safe_load((project / "params.yaml").read_text())
    outs = []
    for workers in (1, 2):
        params["odometry"].update(workers=workers, out_dir=str(project / f"odometry_w{workers}"))
        path = project / f"params_w{workers}.yaml"
        path.write_text(yaml.safe_dump(params))
        run(sequence=SEQ, variants="cfear3,imu,only_building_imu", params=path)  # 2 workers: [cfear3, imu] [ob_imu]
        outs.append(_outputs(project / f"odometry_w{workers}"))
    assert len(outs[0]) == 3 * 5 + 1  # 3 variants x (txt, kitti, tum, log, config) + 1 MSE file
    assert outs[0].keys() == outs[1].keys()
    for name in outs[0]:
        assert outs[0][name] == outs[1][name], name
