"""The tuning scripts (bench/tune_*.py) run on the tiny world's validation split, so an API change breaks
this test and not the script; and their shared grid search (bench/tuning.py) extends an edge best."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

from tuning import coordinate_search, next_value, search_1d  # noqa: E402


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"bench_{name}", ROOT / "bench" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_search_extends_the_grid_while_the_best_is_on_an_edge():
    tried = []

    def f(v):
        tried.append(v)
        return -(v - 1.3) ** 2  # best at 1.3, beyond the grid's high edge

    res = search_1d("x", [0.5, 0.7, 0.9], f, bounds=(0.0, 5.0))
    assert res.best == pytest.approx(1.3) and res.extended == pytest.approx([1.1, 1.3, 1.5])
    assert tried == pytest.approx([0.5, 0.7, 0.9, 1.1, 1.3, 1.5])
    res = search_1d("x", [0.5, 0.7, 0.9], f, bounds=(0.0, 0.99))  # a bound stops it, and the table says so
    assert res.best == pytest.approx(0.99) and "still on an edge" in res.table()
    res = search_1d("n", [4, 6, 8], lambda v: -abs(v - 1), bounds=(1, 100))  # integers, low edge
    assert res.best == 1 and res.extended == [2, 1]
    res = search_1d("x", [0.5, 0.7, 0.9], lambda v: -abs(v - 0.7))  # inside: nothing added
    assert res.best == 0.7 and res.extended == []
    assert next_value([0.5, 0.7], 1, (0.0, 0.7)) is None


def test_coordinate_search_finds_a_separable_optimum_and_prints_its_grids(capsys):
    best, score = coordinate_search({"a": 1.0, "b": 3}, {"a": [1.0, 2.0], "b": [3, 4, 5]},
                                    lambda c: -(c["a"] - 4.0) ** 2 - (c["b"] - 4) ** 2, bounds={"a": (0.0, 10.0)})
    assert best == {"a": 4.0, "b": 4} and score == 0.0
    out = capsys.readouterr().out
    assert "chosen: a=4.0, b=4" in out and "extended by [3.0, 4.0, 5.0]" in out


@pytest.fixture(scope="module")
def val_project(tiny_world, tmp_path_factory):
    """The tiny world with its second drive as data.val: ground and raw labels of it, and an untrained U-Net."""
    import torch

    from pipeline.radarseg.train import save_model
    from pipeline.radarseg.unet import RadarUNet, UNetSpec
    from stages.label_lidar import main as label_lidar
    from stages.segment_ground import main as segment_ground

    d = tmp_path_factory.mktemp("tuning")
    seqs = sorted(p.name for p in tiny_world.iterdir() if p.is_dir())
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["data"].update(raw_dir=str(tiny_world), work_dir=str(d / "work"), sequences=seqs, train=seqs[:1],
                          val=seqs[1:], test=[])
    params["label_lidar"]["segmenter"] = "simulated"
    params["segment_radar"].update(window_bins=64, threads=1)  # one thread: no oversubscription on a shared CI box
    params["odometry"]["out_dir"] = str(d / "odometry")
    (d / "params.yaml").write_text(yaml.safe_dump(params))
    for s in seqs[1:]:
        segment_ground(sequence=s, params=d / "params.yaml")
        label_lidar(sequence=s, params=d / "params.yaml")
    torch.manual_seed(0)
    spec = UNetSpec(width=4, depth=3)
    model = RadarUNet(spec)
    with torch.no_grad():  # untrained, but sure that everything is building: the masked radar keeps every bin
        model.head.weight.zero_()
        model.head.bias.copy_(torch.tensor([-10.0, -10.0, 10.0]))
    save_model(d / "model/model.pt", model, spec, {"range_pool": params["render_bev"]["range_pool"]})
    return d


def _grids(out: str) -> list[str]:
    return re.findall(r"^\s+\S+\s+.*: -?\d+\.\d{4}.*$", out, flags=re.M)


def test_tune_refine_runs_on_the_val_split(val_project, capsys):
    best = _script("tune_refine").main(["--params", str(val_project / "params.yaml"), "--max-scans", "3",
                                        "--rounds", "1", "--only", "eps_m,scope", "--grid", "eps_m=1.0,1.5",
                                        "--max-extend", "1"])
    out = capsys.readouterr().out
    assert re.search(r"validation split \['[^']+'\]: 3 scans", out), out
    assert len(_grids(out)) == 2 and "chosen: eps_m=" in out, out
    assert best["scope"] in ("fov", "nonground") and best["eps_m"] > 0


def test_sim_segmenter_quality_runs_on_the_val_split(val_project, capsys):
    res = _script("sim_segmenter_quality").main(["--params", str(val_project / "params.yaml"), "--every", "2",
                                                 "--max-scans", "2"])
    out = capsys.readouterr().out
    assert re.search(r"validation split \['[^']+'\]: 2 scans \(every 2-th scan\)", out), out
    assert "raw confusion (rows truth, columns predicted)" in out and "refined confusion" in out
    cm_raw, cm_ref = res["raw_confusion"], res["refined_confusion"]
    assert cm_raw.sum() == cm_ref.sum() > 0
    assert cm_ref[1, 1] >= cm_raw[1, 1] and cm_ref[:, 1].sum() == cm_raw[:, 1].sum()  # vehicles are kept


def test_tune_geometric_runs_on_the_val_split(val_project, capsys):
    best = _script("tune_geometric").main(["--params", str(val_project / "params.yaml"), "--max-scans", "2",
                                           "--only", "planar_thr", "--grid", "planar_thr=0.4,0.5",
                                           "--max-extend", "1"])
    out = capsys.readouterr().out
    assert re.search(r"validation split \['[^']+'\]: 2 scans", out), out
    assert len(_grids(out)) == 1 and "chosen: planar_thr=" in out, out
    assert 0 < best["planar_thr"] < 1


def test_tune_mask_threshold_runs_on_the_val_split(val_project, capsys):
    best = _script("tune_mask_threshold").main(["--params", str(val_project / "params.yaml"), "--model-dir",
                                                str(val_project / "model"), "--grid", "mask_threshold=0.9",
                                                "--only", "mask_threshold", "--max-extend", "0",
                                                "--variant", "only_building"])
    out = capsys.readouterr().out
    drift = float(re.search(r"mask_threshold 0.9: \S+ (\d+\.\d{4}) %", out).group(1))
    assert 0 < drift < 5, out  # every bin kept: odometry as on the raw radar, not a standing start (100 %)
    # the search also scores params.yaml's own value (its starting point): the chosen one is one of the two
    start = yaml.safe_load((val_project / "params.yaml").read_text())["segment_radar"]["mask_threshold"]
    assert list(best) == ["mask_threshold"], best  # --only: the dilation is not searched
    assert best["mask_threshold"] in (0.9, start), out
    assert f"chosen: segment_radar.mask_threshold={best['mask_threshold']}" in out, out


def test_tune_gyro_runs_on_the_val_split(val_project, capsys):
    best = _script("tune_gyro").main(["--params", str(val_project / "params.yaml"), "--only", "gyro_sigma_rad",
                                      "--grid", "gyro_sigma_rad=0.001", "--max-extend", "0"])
    out = capsys.readouterr().out
    assert re.search(r"validation split \['[^']+'\]: \d+ scans", out), out
    assert "cfear3 (no gyro, reference)" in out and re.search(r"final yaw [+-]\d+\.\d{3} deg", out), out
    incumbent = yaml.safe_load((val_project / "params.yaml").read_text())["odometry"]["gyro_sigma_rad"]
    assert len(_grids(out)) == 1 and f"chosen: odometry.gyro_sigma_rad={best['gyro_sigma_rad']}" in out, out
    assert best["gyro_sigma_rad"] in (0.001, incumbent)  # the grid and the params' value, which is tried first


def test_tune_localization_runs_on_the_val_split(val_project, capsys):
    best = _script("tune_localization").main(["--params", str(val_project / "params.yaml"), "--model-dir",
                                              str(val_project / "model"), "--variants", "hong,semantic_data",
                                              "--only", "registration.loss_scale_m",
                                              "--grid", "registration.loss_scale_m=1.0", "--max-extend", "0"])
    out = capsys.readouterr().out
    assert re.search(r"validation split \['[^']+'\]; variants \['hong', 'semantic_data'\] \(odometry \['cfear3'\]\)",
                     out), out
    errors = [float(e) for e in re.findall(r"(?:hong|semantic_data) (\d+\.\d{4}) / \d+\.\d{4} m", out)]
    assert len(errors) == 4 and all(0 <= e < 20 for e in errors), out  # two settings x two variants, in metres
    targets = re.findall(r"targets, (hong|semantic_data): end below dead reckoning ([01])/1, bounded ([01])/1 "
                         r"\(p95 2nd/1st half median \d+\.\d\dx, max \d+\.\d\dx\)", out)
    assert [v for v, _, _ in targets] == ["hong", "semantic_data"] * 2, out  # per variant, for each setting
    start = yaml.safe_load((val_project / "params.yaml").read_text())["localization"]["registration"]["loss_scale_m"]
    assert len(_grids(out)) == 1 and best["registration.loss_scale_m"] in (1.0, start), out
    assert f"chosen: localization.registration.loss_scale_m={best['registration.loss_scale_m']}" in out, out


def test_a_stage_failing_inside_a_tuning_script_says_why(val_project, tmp_path, capsys):
    """The scripts hide the stages' progress bars; a stage that fails still shows its error message."""
    with pytest.raises(SystemExit) as exc:
        _script("tune_localization").main(["--params", str(val_project / "params.yaml"), "--model-dir",
                                           str(tmp_path / "no_model"), "--variants", "semantic_data",
                                           "--only", "registration.loss_scale_m", "--grid",
                                           "registration.loss_scale_m=1.0", "--max-extend", "0"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert re.search(r"segment_radar / run_odometry on \S+ failed; the stage wrote:", err), err
    assert "model file does not exist" in err and str(tmp_path / "no_model") in err.replace("\n", ""), err


def test_diag_localization_prints_a_timeline_on_the_val_split(val_project, capsys):
    _script("diag_localization").main(["--params", str(val_project / "params.yaml"), "--variants",
                                       "hong,odometry_only", "--every", "10", "--lost-m", "0.001",
                                       "--set", "localization.filter.q_yaw_rad2=0.001"])
    out = capsys.readouterr().out
    assert "overrides ['localization.filter.q_yaw_rad2=0.001']" in out, out
    assert re.search(r"^hong: mean error \d+\.\d{3} m", out, flags=re.M), out
    rows = re.findall(r"^\s+(\d+)\s+\d+\.\d\s+\d+\.\d\d\s", out, flags=re.M)
    assert rows[:2] == ["0", "10"], out  # one timeline row every 10 scans, per variant
    # with a 1 mm threshold every drive "loses the map": the onset and its scans are printed
    assert len(re.findall(r"lost the map at scan \d+", out)) == 2, out
    with pytest.raises(SystemExit, match="no parameter section"):
        _script("diag_localization").main(["--params", str(val_project / "params.yaml"), "--set",
                                           "localization.nosuch.key=1"])


def test_odometry_noise_measures_increment_errors(val_project, capsys):
    noise = _script("odometry_noise")
    rng = np.random.default_rng(0)
    yaw = np.cumsum(rng.normal(0, 0.05, 200))
    T = np.tile(np.eye(4), (200, 1, 1))
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = np.cos(yaw), -np.sin(yaw), np.sin(yaw), np.cos(yaw)
    T[:, 0, 3], T[:, 1, 3] = np.cumsum(np.cos(yaw)), np.cumsum(np.sin(yaw))
    assert np.allclose(noise.increment_errors(T, T, 5), 0.0, atol=1e-9)
    scale = T.copy()  # an odometry 2 % long: every 1 m step comes out 2 cm too long, along the track
    scale[:, :3, 3] *= 1.02
    e = noise.increment_errors(scale, T, 1)
    assert np.allclose(e[:, 0], 0.02, atol=1e-9) and np.allclose(e[:, 1:], 0.0, atol=1e-9)
    assert noise.per_period(np.array([[1.0], [-1.0]]), 5.0, 1.25)[0] == pytest.approx(0.25)
    with pytest.raises(ValueError, match="odometry poses against"):
        noise.increment_errors(T[:10], T, 1)
    res = noise.main(["--params", str(val_project / "params.yaml"), "--variants", "cfear3", "--lags-s", "1,2"])
    out = capsys.readouterr().out
    assert re.search(r"cfear3 +\s*\d\.\d\d s: \d\.\d\de[-+]\d\d", out), out
    assert len(res) == 2 and all(np.all(v >= 0) and np.all(np.isfinite(v)) for v in res.values()), res
    with pytest.raises(SystemExit, match="unknown odometry variant"):
        noise.main(["--params", str(val_project / "params.yaml"), "--variants", "nosuch"])


def test_tune_rain_clutter_runs_on_its_purpose_made_drive(capsys):
    """The simulator's rain clutter level is calibrated on the tiny profile's own rain drive (no dataset drive)."""
    res = _script("tune_rain_clutter").main(["-72"])
    out = capsys.readouterr().out
    assert re.search(r"clutter_db  -72.0: end error +\d+\.\d\d % of \d+\.\d m, \d+ of \d+ scans degraded", out), out
    assert 0 < res[-72.0] < 50  # CFEAR-3 on a short rain drive: a few per cent, not a standing start (100 %)


def test_tuning_scripts_refuse_an_empty_val_split(val_project, tmp_path):
    p = yaml.safe_load((val_project / "params.yaml").read_text())
    p["data"]["val"] = []
    (tmp_path / "p.yaml").write_text(yaml.safe_dump(p))
    for name in ("tune_refine", "tune_geometric", "tune_mask_threshold", "tune_gyro", "tune_localization",
                 "tune_class_threshold"):
        with pytest.raises(SystemExit, match="data.val is empty"):
            _script(name).main(["--params", str(tmp_path / "p.yaml")])


def test_diag_masks_runs_on_the_val_split(val_project, capsys):
    res = _script("diag_masks").main(["--params", str(val_project / "params.yaml"), "--model-dir",
                                      str(val_project / "model"), "--max-scans", "24"])
    out = capsys.readouterr().out
    assert "only_building_imu odometry" in out and "truth, edges widened" in out, out
    assert res["truth"]["iou"] == [1.0] and res["truth"]["kept"][0] <= 1.0
    # the stand-in model calls every bin building: its mask is the raw radar, so is its odometry
    assert res["network"]["drift"] == res["raw radar"]["drift"] == res["network without its misses"]["drift"]
    assert res["network without its false positives"]["iou"] == [1.0]


def test_class_threshold_sweep_counts_iou_at_every_threshold(val_project):
    """The stand-in model calls every bin building with certainty: at every threshold its building IoU is the
    labelled share of the masked bins, vehicle and vegetation (never predicted) score 0."""
    from pipeline.radarseg.train import load_model
    from pipeline.radarseg.unet import FrozenInference
    from stages.common import load_params

    mod = _script("tune_class_threshold")
    params = load_params(val_project / "params.yaml")
    model = FrozenInference(load_model(val_project / "model/model.pt")[0], "float32")
    rng = np.random.default_rng(0)
    scans = []
    for _ in range(2):
        labels = rng.random((3, 16, 96)) < 0.2
        mask = rng.random((16, 96)) < 0.7
        scans.append((rng.integers(0, 255, (16, 96), dtype=np.uint8), labels.astype(np.uint8), mask))
    iou = mod.sweep(model, scans, params.segment_radar)
    share = sum((lab[2].astype(bool) & m).sum() for _, lab, m in scans) / sum(m.sum() for _, _, m in scans)
    assert iou.shape == (len(mod.GRID), 3)
    assert np.allclose(iou[:, 2], share) and np.all(iou[:, :2] == 0)


def _loc_error(end: float = 1.0, first: float = 1.0, second: float = 1.0):
    """A ``LocError`` of 1 m everywhere but its end error and its halves' p95."""
    from pipeline.metrics.localization import LocError

    return LocError(mean_error_m=1.0, median_error_m=1.0, p95_error_m=1.0, max_error_m=1.0, end_error_m=end,
                    lateral_rmse_m=1.0, longitudinal_rmse_m=1.0, yaw_rmse_deg=1.0, p95_first_half_m=first,
                    p95_second_half_m=second, offset_removed_mean_m=1.0, scans=10)


def test_tune_localizations_target_counts_compare_each_run_with_dead_reckoning_on_the_same_drive():
    run = _loc_error
    dead = [run(5.0, 1.0, 6.0), run(2.0, 1.0, 6.0)]
    lines = _script("tune_localization").target_counts({"hong": [run(1.0, 1.0, 1.25), run(3.0, 2.0, 3.0)]}, dead)
    # the first run ends nearer than dead reckoning and is bounded (1.25x); the second ends further, 1.5x
    assert lines == ["hong: end below dead reckoning 1/2, bounded 1/2 (p95 2nd/1st half median 1.38x, max 1.50x)"]


def test_tune_localizations_bounded_together_counts_the_variants_unbounded_on_each_drive_map():
    def run(first, second):
        return _loc_error(first=first, second=second)

    # three drive-maps: both bounded (1.25x is bounded), both unbounded, only the second variant unbounded
    runs = {"hong": [run(1.0, 1.25), run(1.0, 2.0), run(1.0, 1.0)], "semantic_data": [run(1.0, 1.0), run(1.0, 1.3),
                                                                                        run(1.0, 1.26)]}
    line = _script("tune_localization").bounded_together(runs)
    assert line == "unbounded together: drive-maps with 0..2 of the 2 variants unbounded 1 / 1 / 1"


def test_tune_localizations_error_by_tenth_averages_each_tenth_over_the_runs():
    mod = _script("tune_localization")
    # run 1: 20 scans, error = its tenth (two scans each); run 2: 10 scans of 1 m
    line = mod.error_by_tenth([np.repeat(np.arange(10.0), 2), np.ones(10)])
    assert line == " ".join(f"{(k + 1) / 2:.2f}" for k in range(10)) + " m"


def test_every_localization_grid_key_is_a_setting_of_params_yaml():
    """The tuner starts from params.yaml's value of each key it searches: a key in its grid that params.yaml
    lacks fails only after the inputs are made, minutes in."""
    mod = _script("tune_localization")
    loc = yaml.safe_load((ROOT / "params.yaml").read_text())["localization"]
    missing = [k for k in mod.GRID if not mod._has(loc, k)]  # the tuner's own check of its start point
    assert not missing, f"tune_localization.GRID keys not in params.yaml's localization section: {missing}"


def test_localization_deskew_registers_from_the_ins_pose_on_a_flawless_map(val_project, tmp_path, capsys):
    params = yaml.safe_load((val_project / "params.yaml").read_text())
    params["simulate"].update(world_seed=3, world_size_m=250.0)  # the tiny world's city (pipeline/sim/profiles.py)
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    got = _script("localization_deskew").main(["--params", str(tmp_path / "params.yaml"), "--every", "2"])
    out = capsys.readouterr().out
    seq = params["data"]["val"][0]
    rows = re.findall(rf"^{seq}\s+(none|motion|doppler|both)\s+(\d+)\s", out, flags=re.M)
    assert [k for k, _ in rows] == ["none", "motion", "doppler", "both"] and all(int(n) > 5 for _, n in rows), out
    for (mean, rms) in got.values():  # longitudinal, lateral (m), heading (deg): a flawless map, from the truth
        assert np.all(np.isfinite(mean)) and np.all(rms < [1.0, 1.0, 2.0]), out


def test_sim_localization_drives_reads_each_drives_weather_seed_and_densities():
    parse = _script("sim_localization_drives").parse_drives
    assert parse("rain:141:1.2,clear:142") == [
        {"weather": "rain", "seed": 141, "traffic_density": 1.2, "vegetation_density": 1.0},
        {"weather": "clear", "seed": 142, "traffic_density": 1.0, "vegetation_density": 1.0}]
    assert parse("fog:7:0.7:1.2")[0]["vegetation_density"] == 1.2
    for bad in ("rain", "rain:1:1:1:1", "rain:x", "rain:1:dense"):
        with pytest.raises(SystemExit, match="sim_localization_drives"):
            parse(bad)
