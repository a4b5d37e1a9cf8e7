"""The report stage: headline metrics nested for DVC, the paper's tables beside ours, clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from pipeline.report import paper
from pipeline.report.headline import headline

ROOT = Path(__file__).resolve().parents[1]

SEG = {"lidar_iou_vehicle": 0.46812, "lidar_iou_vegetation": 0.4291, "lidar_iou_building": 0.659,
       "weather_lidar_iou_vehicle": 0.489, "weather_lidar_iou_vegetation": 0.325, "weather_lidar_iou_building": 0.631,
       "gt_inside_iou_building": 0.5, "gt_beyond_iou_building": None}
LABELS = {"overall_raw_iou_vehicle": 0.9, "overall_raw_iou_vegetation": 0.33, "overall_raw_iou_building": 0.77,
          "overall_refined_iou_vehicle": 0.9, "overall_refined_iou_vegetation": 0.58, "overall_refined_iou_building": 0.94,
          "overall_geometric_raw_iou_vehicle": 0.42, "boreas-x_raw_iou_vehicle": 0.1}
ODO = {"cfear3/a/trans_drift_pct": 0.8, "cfear3/a/rot_drift_deg_per_100m": 0.3,
       "cfear3/b/trans_drift_pct": 1.0, "cfear3/b/rot_drift_deg_per_100m": 0.4,
       "cfear3/mean/trans_drift_pct": 0.9, "cfear3/mean/rot_drift_deg_per_100m": 0.35,
       "cfear3/pooled/trans_drift_pct": 0.95,
       "only_building_imu/a/trans_drift_pct": 0.6, "only_building_imu/a/rot_drift_deg_per_100m": 0.2,
       "only_building_imu/b/trans_drift_pct": 0.66, "only_building_imu/b/rot_drift_deg_per_100m": 0.25,
       "only_building_imu/mean/trans_drift_pct": 0.63, "only_building_imu/mean/rot_drift_deg_per_100m": 0.225,
       "only_building/a/kstrongest_mse": 123.4}
LOC = {"hong/a/mean_error_m": 4.0, "hong/b/mean_error_m": 5.0, "hong/mean/mean_error_m": 4.5,
       "semantic_odometry/a/mean_error_m": 3.0, "semantic_odometry/b/mean_error_m": 4.2,
       "semantic_odometry/mean/mean_error_m": 3.6, "semantic_odometry/mean/offset_removed_mean_m": 0.3456}


def test_headline_nests_one_key_per_figure():
    h = headline(LABELS, SEG, ODO, LOC)
    assert h["segmentation"]["clear"] == {"vehicle_iou": 0.4681, "vegetation_iou": 0.4291, "building_iou": 0.659}
    assert h["segmentation"]["weather"]["vegetation_iou"] == 0.325
    assert h["labels"]["refined"]["building_iou"] == 0.94 and h["labels"]["raw"]["vegetation_iou"] == 0.33
    assert h["odometry"] == {"cfear3": {"trans_drift_pct": 0.9}, "only_building_imu": {"trans_drift_pct": 0.63}}
    assert h["localization"] == {"hong": {"mean_error_m": 4.5}, "semantic_odometry": {"mean_error_m": 3.6}}
    # a missing stage leaves its section out; no timing or per-sequence key leaks in
    assert set(headline(None, SEG, None, None)) == {"segmentation"}
    flat = json.dumps(h)
    assert "time" not in flat and "boreas-x" not in flat and "pooled" not in flat


def test_paper_means_are_the_published_rows():
    t, r = paper.table2_mean(paper.TABLE2_BOREAS, "cfear3")
    assert t == pytest.approx((0.902 + 0.797 + 0.902 + 0.845 + 0.860 + 0.937) / 6)
    assert r == pytest.approx((0.291 + 0.289 + 0.281 + 0.282 + 0.268 + 0.227) / 6)
    hong = paper.mean(paper.TABLE5_POSITION_ERROR_M["boreas"]["hong"])
    ours = paper.mean(paper.TABLE5_POSITION_ERROR_M["boreas"]["semantic_odometry"])
    assert hong == pytest.approx(4.575) and ours == pytest.approx(3.275)


def _project(tmp_path: Path, with_loc: bool = True) -> Path:
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    m = tmp_path / "m"
    m.mkdir(parents=True)
    (m / "labels.json").write_text(json.dumps(LABELS))
    (m / "odometry.json").write_text(json.dumps(ODO))
    if with_loc:
        (m / "localization.json").write_text(json.dumps(LOC))
    (tmp_path / "data" / "metrics").mkdir(parents=True)
    (tmp_path / "data" / "metrics" / "segmentation.json").write_text(json.dumps(SEG))
    params["data"]["test"] = ["a", "b"]
    params["data"]["sequences"] = ["a", "b"]
    params["data"]["train"] = []
    for k in ("val",):
        params["data"].pop(k, None)
    params["evaluate_segmentation"]["weather_sequences"] = ["b"]
    params["evaluate_labels"]["metrics"] = str(m / "labels.json")
    params["evaluate_odometry"]["metrics_path"] = str(m / "odometry.json")
    params["evaluate_odometry"]["report_dir"] = str(tmp_path / "odo")
    params["evaluate_localization"].update(metrics_path=str(m / "localization.json"), report_dir=str(tmp_path / "loc"))
    params["report"].update(metrics=str(tmp_path / "results" / "metrics.json"),
                            markdown=str(tmp_path / "results" / "report.md"),
                            html=str(tmp_path / "reports" / "report.html"),
                            segmentation_dir=str(tmp_path / "seg"))
    (tmp_path / "seg").mkdir()
    import numpy as np
    from PIL import Image

    Image.fromarray(np.zeros((8, 8, 3), np.uint8)).save(tmp_path / "seg" / "a_123.png")
    pf = tmp_path / "params.yaml"
    pf.write_text(yaml.safe_dump(params))
    return pf


def test_report_stage_writes_tables_from_the_metrics(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from stages.cli import app

    pf = _project(tmp_path)
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, ["report", "--params", str(pf)])
    assert res.exit_code == 0, res.output
    head = json.loads((tmp_path / "results" / "metrics.json").read_text())
    assert head["localization"]["semantic_odometry"]["mean_error_m"] == 3.6
    md = (tmp_path / "results" / "report.md").read_text()
    # ours beside the paper's, every figure read from the files
    assert "| radseg, clear test drives, vs LiDAR labels (Table 1 metric) | 0.659 | 0.468 | 0.429 |" in md
    assert "| paper, Boreas | 0.340 | 0.200 | 0.425 |" in md
    assert "0.630 / 0.225" in md and "-30.0 %" in md  # only_building_imu mean and its gain over cfear3 (0.63 vs 0.9)
    assert "| semantic_odometry | 3.00 | 4.20 | 3.60 | -20.0 % | 3.28 | -28.4 % | 0.35 |" in md
    assert "| hong | 4.00 | 5.00 | 4.50 | +0.0 % | 4.58 | +0.0 % | – |" in md  # no offset-removed figure: a dash
    assert "0.330 → 0.580" in md and "123.4" in md
    html = (tmp_path / "reports" / "report.html").read_text()
    assert "data:image/png;base64," in html and "<table>" in html
    # without localization the report still builds, without Table 5
    pf2 = _project(tmp_path / "noloc", with_loc=False)
    monkeypatch.chdir(tmp_path / "noloc")
    assert CliRunner().invoke(app, ["report", "--params", str(pf2)]).exit_code == 0
    assert "Table 5" not in (tmp_path / "noloc" / "results" / "report.md").read_text()


def test_report_names_a_broken_metrics_file(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from stages.cli import app

    pf = _project(tmp_path)
    (tmp_path / "m" / "odometry.json").write_text("{not json")
    monkeypatch.chdir(tmp_path)
    res = CliRunner().invoke(app, ["report", "--params", str(pf)])
    assert res.exit_code == 2
    assert "odometry.json" in res.output and "not valid JSON" in res.output
    assert not (tmp_path / "results" / "report.md").exists()


def test_dvc_exp_show_carries_the_headline_metrics_of_an_experiment(tmp_path, monkeypatch):
    """In a small DVC repository whose last stage is radseg's report stage (declared as in dvc.yaml: the
    headline file the only metric), an experiment that changes an upstream figure shows up in
    `dvc exp show --json` with the nested headline keys, beside the baseline's."""
    import shutil
    import subprocess
    import sys

    pf = _project(tmp_path)
    params = yaml.safe_load(pf.read_text())
    for sec, key, rel in (("evaluate_labels", "metrics", "m/labels.json"),
                          ("evaluate_odometry", "metrics_path", "m/odometry.json"),
                          ("evaluate_localization", "metrics_path", "m/localization.json")):
        params[sec][key] = rel   # paths inside the repository, as in the real dvc.yaml
    params["evaluate_odometry"]["report_dir"] = "odo"
    params["evaluate_localization"]["report_dir"] = "loc"
    params["report"].update(metrics="results/metrics.json", markdown="results/report.md",
                            html="reports/report.html", segmentation_dir="seg")
    pf.write_text(yaml.safe_dump(params))
    shutil.move(tmp_path / "m" / "localization.json", tmp_path / "m" / "loc_upstream.json")
    (tmp_path / "fake.yaml").write_text("err: 3.6\n")
    py = sys.executable
    make_loc = ("import json, yaml; d = json.load(open('m/loc_upstream.json')); "
                "d['semantic_odometry/mean/mean_error_m'] = yaml.safe_load(open('fake.yaml'))['err']; "
                "json.dump(d, open('m/localization.json', 'w'))")
    report = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]["report"]
    dvc_yaml = {"stages": {
        "localization": {"cmd": f"{py} -c \"{make_loc}\"", "deps": ["m/loc_upstream.json"],
                         "params": [{"fake.yaml": ["err"]}], "outs": [{"m/localization.json": {"cache": False}}]},
        "report": {"cmd": f"{py} -m stages.report --params params.yaml",
                   "deps": ["m/labels.json", "m/odometry.json", "m/localization.json", "data/metrics/segmentation.json"],
                   "params": ["report"], "metrics": [{"results/metrics.json": {"cache": False}}],
                   "outs": [{"results/report.md": {"cache": False}}, {"reports/report.html": {"cache": False}}]}}}
    assert list(report["metrics"][0]) == ["${report.metrics}"]   # the real stage declares the same metric
    (tmp_path / "dvc.yaml").write_text(yaml.safe_dump(dvc_yaml))
    dvc = str(Path(py).with_name("dvc"))
    import os

    env = dict(os.environ, PATH=str(Path(py).parent) + os.pathsep + os.environ.get("PATH", ""), HOME=str(tmp_path),
               DVC_NO_ANALYTICS="1", PYTHONDONTWRITEBYTECODE="1", GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@t",
               GIT_COMMITTER_NAME="t", GIT_COMMITTER_EMAIL="t@t")

    def sh(*cmd):
        r = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
        assert r.returncode == 0, (cmd, r.stdout, r.stderr)
        return r.stdout

    sh("git", "init", "-q")
    sh(dvc, "init", "-q")
    sh(dvc, "config", "core.analytics", "false")
    sh(dvc, "repro", "-q")
    sh("git", "add", "-A")
    sh("git", "commit", "-qm", "baseline")
    sh(dvc, "exp", "run", "-q", "-n", "better-map", "-S", "fake.yaml:err=2.5")
    show = json.loads(sh(dvc, "exp", "show", "--json"))
    base = next(e for e in show if e["rev"] != "workspace")   # the committed baseline and its experiments
    exp = base["experiments"][0]["revs"][0]
    assert exp["name"] == "better-map"
    heads = [r["data"]["metrics"]["results/metrics.json"]["data"] for r in (base, exp)]
    assert [h["localization"]["semantic_odometry"]["mean_error_m"] for h in heads] == [3.6, 2.5]
    assert [h["localization"]["hong"]["mean_error_m"] for h in heads] == [4.5, 4.5]
    assert set(heads[1]) == {"labels", "segmentation", "odometry", "localization"}
