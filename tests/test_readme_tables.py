"""The README's result tables come from the metrics files: report_readme writes them between the markers,
and ``--check`` fails when the README's tables differ from the metrics."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import typer
import yaml

from pipeline.metrics.readme_tables import END, START
from stages.report_readme import main as report

ROOT = Path(__file__).resolve().parents[1]
SEG = {f"{k}_iou_{c}": v for k, vals in {"lidar": (0.4681, 0.4294, 0.6589), "gt_inside": (0.372, 0.576, 0.563),
                                           "gt_beyond": (0.032, 0.514, 0.411), "labels_vs_gt": (0.305, 0.432, 0.499)}.items()
       for c, v in zip(("vehicle", "vegetation", "building"), vals, strict=True)}
SEG.update({f"weather_{k}": v for k, v in SEG.items()})
SEG["weather_gt_inside_iou_vehicle"] = 0.3485  # the float 0.3485 lies below 0.3485 exactly: 0.348, not 0.349
LABELS = {"overall_raw_iou_vehicle": 1.0, "overall_refined_iou_vehicle": 1.0, "overall_raw_iou_vegetation": 0.331,
          "overall_refined_iou_vegetation": 0.5794, "overall_raw_iou_building": 0.774, "overall_refined_iou_building": 0.937,
          "overall_geometric_raw_iou_vehicle": 0.421, "overall_geometric_refined_iou_vehicle": 0.421}
ODO = {"cfear3/mean/trans_drift_pct": 0.498, "cfear3/pooled/trans_drift_pct": 0.5012,
       "cfear3/mean/rot_drift_deg_per_100m": 0.21, "only_building_imu/mean/trans_drift_pct": 0.383,
       "only_building_imu/pooled/trans_drift_pct": 0.39, "only_building_imu/mean/rot_drift_deg_per_100m": 0.1,
       "only_building_imu/mean/improvement_over_cfear3_pct": 23.09}
LOC = {"osm/s1/mean_error_m": 1.2345, "osm/s2/mean_error_m": 2.0, "osm/mean/mean_error_m": 1.61725,
       "osm/mean/offset_removed_mean_m": 0.4321}
README = f"# title\n\nprose 0.123 kept\n\n{START}\nhand-typed 0.349\n{END}\n\nafter\n"


@pytest.fixture()
def project(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    p = yaml.safe_load((ROOT / "params.yaml").read_text())
    p["evaluate_odometry"]["variants"] = ["cfear3", "only_building_imu"]
    p["label_lidar"]["segmenter"] = "simulated"
    p["evaluate_labels"]["compare_segmenters"] = ["geometric"]
    Path("params.yaml").write_text(yaml.safe_dump(p))
    Path("data/metrics").mkdir(parents=True)
    for name, m in (("labels", LABELS), ("segmentation", SEG), ("odometry", ODO), ("localization", LOC)):
        Path(f"data/metrics/{name}.json").write_text(json.dumps(m))
    Path("README.md").write_text(README)
    return tmp_path


def _check() -> int:
    try:
        report(params=Path("params.yaml"), readme=Path("README.md"), metrics_dir=Path("data/metrics"), check=True)
    except typer.Exit as e:
        return e.exit_code
    return 0


def test_tables_are_written_from_the_metrics_and_checked(project):
    assert _check() == 1  # the hand-typed block differs
    report(params=Path("params.yaml"), readme=Path("README.md"), metrics_dir=Path("data/metrics"))
    text = Path("README.md").read_text()
    # expected rows typed from the metrics above by hand (3 decimals), not from the renderer
    for row in (
        "| LiDAR labels, `simulated` segmenter, raw → refined (point IoU in radar FOV, all sequences) "
        "| 1.000 → 1.000 | 0.331 → 0.579 | 0.774 → 0.937 |",
        "| LiDAR labels, `geometric` segmenter, raw → refined | 0.421 → 0.421 | – → – | – → – |",
        "| Radar IoU vs LiDAR labels inside the mask (paper Table 1 metric), clear test | 0.468 | 0.429 | 0.659 |",
        "| Radar IoU vs radar ground truth, inside / beyond LiDAR range (rain) | 0.348 / 0.032 | 0.576 / 0.514 "
        "| 0.563 / 0.411 |",
        "| LiDAR supervision itself vs radar ground truth, clear / rain | 0.305 / 0.305 | 0.432 / 0.432 | 0.499 / 0.499 |",
        "| CFEAR-3 | 0.498 | 0.501 | 0.210 | – |",
        "| Only building + IMU | 0.383 | 0.390 | 0.100 | 23.090 |",
        "| localization, mean error (m) | s1 | s2 | mean | mean, drive's offset removed |",
        "| osm | 1.234 | 2.000 | 1.617 | 0.432 |",
    ):
        assert row in text, (row, text)
    assert "hand-typed" not in text and text.startswith("# title\n\nprose 0.123 kept\n\n") and text.endswith(f"{END}\n\nafter\n")
    assert _check() == 0
    report(params=Path("params.yaml"), readme=Path("README.md"), metrics_dir=Path("data/metrics"))
    assert Path("README.md").read_text() == text  # idempotent
    Path("README.md").write_text(text.replace("| 0.468 |", "| 0.469 |"))  # a number retyped by hand
    assert _check() == 1
    Path("README.md").write_text(text)
    ODO2 = dict(ODO, **{"cfear3/mean/trans_drift_pct": 0.51})  # the metrics moved on
    Path("data/metrics/odometry.json").write_text(json.dumps(ODO2))
    assert _check() == 1


def test_missing_markers_and_bad_metrics_are_clean_errors(project):
    Path("README.md").write_text("# no markers\n")
    with pytest.raises(SystemExit) as exc:
        report(params=Path("params.yaml"), readme=Path("README.md"), metrics_dir=Path("data/metrics"))
    assert exc.value.code == 2
    Path("README.md").write_text(README)
    Path("data/metrics/odometry.json").write_text("{not json")
    with pytest.raises(SystemExit) as exc:
        report(params=Path("params.yaml"), readme=Path("README.md"), metrics_dir=Path("data/metrics"))
    assert exc.value.code == 2 and Path("README.md").read_text() == README


def test_the_real_readme_agrees_with_the_real_metrics(monkeypatch):
    """CI-style: where `make repro` has written data/metrics, the README must hold their tables."""
    monkeypatch.chdir(ROOT)
    text = (ROOT / "README.md").read_text()
    assert text.count(START) == 1 and text.count(END) == 1
    assert _check() == 0
