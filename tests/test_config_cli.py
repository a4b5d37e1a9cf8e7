"""Typed params, the dvc.yaml <-> params contract, and the CLI surface (radseg --help, inspect)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from pydantic import BaseModel
from typer.testing import CliRunner

from pipeline.config import Params
from pipeline.errors import ConfigError
from stages.cli import STAGES, app
from stages.common import load_params
from tests.helpers import write_tiny_boreas

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def _model_has_key(model: type[BaseModel], dotted: str) -> bool:
    node: type[BaseModel] | None = model
    for part in dotted.split("."):
        if node is None or part not in node.model_fields:
            return False
        ann = node.model_fields[part].annotation
        node = ann if isinstance(ann, type) and issubclass(ann, BaseModel) else None
    return True


def _dvc_param_keys() -> list[str]:
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text()) or {}
    keys = []
    for stage in (spec.get("stages") or {}).values():
        stage = stage.get("do", stage)
        for entry in stage.get("params", []) or []:
            if isinstance(entry, str):
                keys.append(entry)
            else:
                for file, names in entry.items():
                    assert file == "params.yaml", f"params from another file: {file}"
                    keys.extend(names or [])
    return keys


def test_every_dvc_param_exists_in_the_models():
    missing = [k for k in _dvc_param_keys() if not _model_has_key(Params, k)]
    assert not missing, f"dvc.yaml names params the models do not have: {missing}"


def test_default_params_validate():
    params = load_params(ROOT / "params.yaml")
    assert isinstance(params, Params)


def test_unknown_key_is_an_error(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text("data:\n  raw_dir: data/raw\n  raw_dri: oops\n")
    with pytest.raises(ConfigError, match=r"data\.raw_dri: unknown key \(value 'oops'\)"):
        load_params(p)


def test_wrong_type_and_bad_split_are_errors(tmp_path):
    p = tmp_path / "params.yaml"
    p.write_text("data:\n  sequences: 5\n")
    with pytest.raises(ConfigError, match=r"data\.sequences = 5"):
        load_params(p)
    p.write_text("data:\n  sequences: [a]\n  train: [a, b]\n")
    with pytest.raises(ConfigError, match="not in data.sequences"):
        load_params(p)
    p.write_text("data:\n  sequences: [a, b]\n  train: [a]\n  val: [c]\n")
    with pytest.raises(ConfigError, match="data.val names"):
        load_params(p)
    for split in ("train", "test"):
        p.write_text(f"data:\n  sequences: [a, b]\n  {split}: [a]\n  val: [a]\n")
        with pytest.raises(ConfigError, match=f"both data.val and data.{split}"):
            load_params(p)
    p.write_text("nosuchsection: {}\n")
    with pytest.raises(ConfigError, match="nosuchsection: unknown key"):
        load_params(p)


def test_help_lists_every_stage():
    res = runner.invoke(app, ["--help"])
    assert res.exit_code == 0
    for name, _ in STAGES:
        assert name in res.output


@pytest.mark.parametrize("module", sorted({m for _, m in STAGES}))
def test_python_m_stage_help(module):
    res = subprocess.run([sys.executable, "-m", f"stages.{module}", "--help"], cwd=ROOT,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr


def test_inspect_good_sequence(tmp_path):
    root = write_tiny_boreas(tmp_path / "boreas-2024-06-03-10-15")
    res = runner.invoke(app, ["inspect", str(root)])
    assert res.exit_code == 0, res.output
    assert "4 at 4.00 Hz" in res.output
    assert "6 at 10.00 Hz" in res.output
    assert "0.04381 m" in res.output
    assert "is usable" in res.output


def test_inspect_unusable_sequence(tmp_path):
    root = write_tiny_boreas(tmp_path / "boreas-2024-06-03-10-15")
    bad = sorted((root / "lidar").iterdir())[0]
    bad.write_bytes(bad.read_bytes()[:-5])
    (root / "calib" / "T_radar_lidar.txt").write_text("1 0\n0 1\n")
    res = runner.invoke(app, ["inspect", str(root)])
    assert res.exit_code == 1
    assert "not a multiple of the 24-byte record" in res.output
    assert "4x4" in res.output
    assert "not usable" in res.output


def test_inspect_not_a_sequence_exits_nonzero(tmp_path):
    res = runner.invoke(app, ["inspect", str(tmp_path)])
    assert res.exit_code == 2


def test_loss_weights_cannot_both_be_zero(tmp_path):
    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    raw["train"].update(focal_weight=0.0, dice_weight=0.0)
    p = tmp_path / "params.yaml"
    p.write_text(yaml.safe_dump(raw))
    with pytest.raises(ConfigError, match="both 0"):
        load_params(p)
    raw["train"]["dice_weight"] = 1.0  # dice only: the paper's ablation
    p.write_text(yaml.safe_dump(raw))
    assert load_params(p).train.focal_weight == 0.0


@pytest.mark.parametrize("key", ["label_range_halfwidth_m", "label_range_behind_m"])
def test_range_footprints_are_one_value_or_one_per_class(tmp_path, key):
    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    p = tmp_path / "params.yaml"
    for bad, msg in (({"vehicle": 0.5, "building": 0.25}, "give vehicle, vegetation and building"),
                     ({"vehicle": 0.5, "vegetation": -0.1, "building": 0.25}, "must be >= 0"),
                     (-0.5, "must be >= 0")):
        raw["render_bev"][key] = bad
        p.write_text(yaml.safe_dump(raw))
        with pytest.raises(ConfigError, match=f"{key}.*{msg}"):
            load_params(p)
    raw["render_bev"][key] = 0.4
    p.write_text(yaml.safe_dump(raw))
    assert getattr(load_params(p).render_bev, key) == 0.4
