"""The ablation table from `dvc exp show --json` (the shape DVC 3.67 prints), and the report_ablation CLI."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from pipeline.report.ablation import ablation_section, ablation_table, changed_params, describe, flatten, parse_exp_show
from stages.cli import app

BASE_PARAMS = {"segment_ground": {"fov": {"enabled": True, "half_vfov_deg": 1.8}}, "refine_labels": {"enabled": True},
               "train": {"seed": 0, "lr": 0.001, "focal_weight": 1.0, "dice_weight": 1.0}}


def _metrics(bld: float, drift: float) -> dict:
    return {"results/metrics.json": {"data": {
        "labels": {"refined": {"vehicle_iou": 1.0, "vegetation_iou": 0.672, "building_iou": 0.9467}},
        "segmentation": {"clear": {"vehicle_iou": 0.4205, "vegetation_iou": 0.4026, "building_iou": bld}},
        "odometry": {"cfear3": {"trans_drift_pct": 0.6074}, "only_building_imu": {"trans_drift_pct": drift}},
        "localization": {"hong": {"mean_error_m": 1.4915}, "semantic_odometry": {"mean_error_m": 1.4915}}}}}


def _rev(rev: str, name: str | None, params: dict, metrics: dict, error=None) -> dict:
    """One revision as dvc exp show --json writes it (deps/outs trimmed to one entry)."""
    return {"rev": rev, "name": name, "data": {
        "rev": rev, "timestamp": "2026-12-15T11:51:03", "params": {"params.yaml": {"data": params}},
        "metrics": metrics, "deps": {"stages/train.py": {"hash": "3739262d46f945e6835c4b7cc0256d90", "size": 405,
                                                         "nfiles": None}},
        "outs": {}, "meta": {}}, "error": error, "experiments": None}


def _with(path: str, value) -> dict:
    p = json.loads(json.dumps(BASE_PARAMS))
    *keys, last = path.split(".")
    node = p
    for k in keys:
        node = node[k]
    node[last] = value
    return p


def _exp(name: str, rev: str, params: dict, metrics: dict, executor=None) -> dict:
    return {"revs": [_rev(rev, name, params, metrics)], "executor": executor, "name": name}


QUEUED = {"state": "queued", "name": "dvc-task", "local": {"root": None, "log": None, "pid": None, "returncode": None,
                                                           "task_id": "a767d5ae3d83842526ea60d3dee5840fbb6146d3"}}
# workspace first, then HEAD with its experiments, newest first (as DVC lists them)
SAMPLE = [
    {**_rev("workspace", None, BASE_PARAMS, _metrics(0.598, 0.3111)), "data": {
        **_rev("workspace", None, BASE_PARAMS, _metrics(0.598, 0.3111))["data"], "timestamp": None}},
    {**_rev("66d7fb0a1b2c3d4e5f60718293a4b5c6d7e8f901", "main", BASE_PARAMS, _metrics(0.598, 0.3111)),
     "experiments": [
         _exp("lr-3e-3", "a767d5ae3d83842526ea60d3dee5840fbb6146d3", _with("train.lr", 0.003), {}, QUEUED),
         _exp("dice-only", "b1", _with("train.focal_weight", 0), _metrics(0.0, 0.6)),
         _exp("focal-only", "b2", _with("train.dice_weight", 0), _metrics(0.41, 0.35)),
         _exp("no-refine", "ceed001f3cf081ed93f44a14f5b17607aef5b72b", _with("refine_labels.enabled", False),
              _metrics(0.552, 0.3301)),
         _exp("no-fov", "c3", _with("segment_ground.fov.enabled", False), _metrics(0.5, 0.4)),
         _exp("lr-3e-4", "c4", _with("train.lr", 0.0003), _metrics(0.61, 0.3)),
     ]},
]


def test_parse_takes_head_as_baseline_and_every_experiment():
    base, exps = parse_exp_show(json.loads(json.dumps(SAMPLE)))  # through JSON: what the CLI reads
    assert base.name == "main" and base.metrics["segmentation.clear.building_iou"] == 0.598
    assert [e.name for e in exps] == ["lr-3e-3", "dice-only", "focal-only", "no-refine", "no-fov", "lr-3e-4"]
    assert exps[0].state == "queued" and exps[0].metrics == {} and exps[3].state == "done"
    assert flatten({"a": {"b": 1, "c": {"d": None}}}) == {"a.b": 1, "a.c.d": None}


def test_changed_params_name_the_paper_ablations():
    base = flatten(BASE_PARAMS)
    assert changed_params(base, flatten(_with("train.lr", 3e-4))) == {"train.lr": 3e-4}
    assert changed_params(base, base) == {}
    assert describe({"segment_ground.fov.enabled": False}) == "no radar-FOV filter: `segment_ground.fov.enabled=false`"
    assert describe({"train.dice_weight": 0}) == "focal loss only: `train.dice_weight=0`"
    assert describe({"refine_labels.enabled": 0}) == "`refine_labels.enabled=0`"  # 0 is not false here
    assert describe({"train.lr": 0.003, "train.seed": 1}) == "`train.lr=0.003`, `train.seed=1`"


def test_ablation_table_one_row_per_experiment():
    md = ablation_table(json.loads(json.dumps(SAMPLE)))
    lines = md.strip().splitlines()
    assert lines[0] == ("| experiment | changed params | refined labels veg IoU | refined labels bld IoU | radar veh IoU | "
                        "radar veg IoU | radar bld IoU | CFEAR-3 drift % | only building + IMU drift % | Hong error m | "
                        "semantic odometry error m |")
    assert lines[1] == "|---|---|" + "---:|" * 9
    assert len(lines) == 2 + 1 + 6
    assert lines[2].startswith("| main (baseline) | – | 0.672 | 0.947 | 0.420 | 0.403 | 0.598 | 0.607 | 0.311 | 1.49 |")
    row = {ln.split(" | ")[0][2:]: ln for ln in lines[3:]}
    assert "| no label refinement: `refine_labels.enabled=false` |" in row["no-refine"]
    assert "| 0.552 (-0.046) | 0.607 (+0.000) | 0.330 (+0.019) |" in row["no-refine"]
    assert "no radar-FOV filter: `segment_ground.fov.enabled=false`" in row["no-fov"]
    assert "dice loss only: `train.focal_weight=0`" in row["dice-only"] and "| 0.000 (-0.598) |" in row["dice-only"]
    assert row["lr-3e-3"].endswith("| `train.lr=0.003` (queued) | – | – | – | – | – | – | – | – | – |")
    assert "| `train.lr=0.0003` |" in row["lr-3e-4"]
    # a column no experiment has is left out; no experiments at all: no table
    odo = {"results/metrics.json": {"data": {"odometry": {"cfear3": {"trans_drift_pct": 0.6}}}}}
    only_odo = [{**_rev("abc", "main", BASE_PARAMS, odo), "experiments": [_exp("x", "d1", _with("train.seed", 1), odo)]}]
    assert ablation_table(only_odo).splitlines()[0] == "| experiment | changed params | CFEAR-3 drift % |"
    assert ablation_table([SAMPLE[0], {**SAMPLE[1], "experiments": None}]) is None
    assert ablation_table([SAMPLE[0]]) is None  # the workspace alone


def test_section_without_experiments_gives_the_commands():
    s = ablation_section(None, "DVC is not installed")
    assert "No DVC experiments exist (DVC is not installed)" in s.text and not s.tables
    for cmd in ("-S segment_ground.fov.enabled=false", "-S refine_labels.enabled=false", "-S train.dice_weight=0",
                "-S train.focal_weight=0", "-S train.lr=3e-4", "dvc queue start", "python -m stages.report_ablation"):
        assert cmd in s.text, cmd


def test_report_ablation_cli(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "exp.json").write_text(json.dumps(SAMPLE))
    res = CliRunner().invoke(app, ["report_ablation", "--exp-json", "exp.json", "--out", "results/ablation.md"])
    assert res.exit_code == 0, res.output
    md = Path("results/ablation.md").read_text()
    assert md.startswith("# radseg ablations") and "| main (baseline) |" in md and "Baseline: main (66d7fb0)" in md
    # not a DVC repository (or no DVC): the file says there are no experiments, and how to run them
    res = CliRunner().invoke(app, ["report_ablation", "--out", "none.md"])
    assert res.exit_code == 0, res.output
    text = Path("none.md").read_text()
    assert "No DVC experiments exist (" in text and "dvc exp run --queue -S train.focal_weight=0" in text
    # a broken saved file is a clear error naming it
    (tmp_path / "bad.json").write_text("{not json")
    res = CliRunner().invoke(app, ["report_ablation", "--exp-json", "bad.json"])
    assert res.exit_code == 2 and "bad.json" in res.output and "not valid JSON" in res.output
    (tmp_path / "obj.json").write_text("{}")
    res = CliRunner().invoke(app, ["report_ablation", "--exp-json", "obj.json"])
    assert res.exit_code == 2 and "obj.json" in res.output and "not dvc exp show's JSON" in res.output
