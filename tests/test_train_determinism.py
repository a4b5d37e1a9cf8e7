"""Training is a function of its params: two runs with one seed write the same model file, byte for byte.

The two runs are separate ``python -m stages.train`` processes (fresh interpreters, so fresh hash seeds:
what two ``dvc repro`` runs are), on the BEV store of the tiny simulated world's first sequence. Another
seed (trained in this process) gives other weights. DVC's run cache and ``dvc.lock`` rely on the first
property, the seed param on the second.
"""

from __future__ import annotations

import io
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def project(tiny_world, tmp_path_factory) -> Path:
    """A project with the bev.zarr of one tiny sequence (LiDAR stages run in this process) and its params."""
    from stages import label_lidar, refine_labels, render_bev, segment_ground

    d = tmp_path_factory.mktemp("determinism")
    seq = sorted(p.name for p in tiny_world.iterdir() if p.is_dir())[0]
    shutil.copytree(tiny_world / seq, d / "data" / "raw" / seq)
    p = yaml.safe_load((ROOT / "params.yaml").read_text())
    p["data"].update(raw_dir=str(d / "data/raw"), work_dir=str(d / "data/work"), sequences=[seq], train=[seq],
                     val=[], test=[])
    p["train"].update(epochs=2, steps_per_epoch=2, batch_size=4, val_scans=1, width=4, warmup_steps=1, threads=1)
    p["refine_labels"]["enabled"] = False  # any labels do here
    p["compute"] = {"workers": 1}
    params = d / "params.yaml"
    params.write_text(yaml.safe_dump(p))
    for stage in (segment_ground, label_lidar, refine_labels):
        stage.main(sequence=seq, params=params)
    render_bev.main(sequence=seq, params_path=params)
    p["train"]["seed"] = 1
    (d / "params_seed1.yaml").write_text(yaml.safe_dump(p))
    return d


def _train(project: Path, name: str, params: str) -> Path:
    out = project / name
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    r = subprocess.run([sys.executable, "-m", "stages.train", "--params", params, "--out-dir", str(out / "model"),
                        "--checkpoint-dir", str(out / "checkpoints"), "--live-dir", str(out / "live")],
                       cwd=project, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    return out


def _state(path: Path) -> dict:
    import torch

    return torch.load(io.BytesIO(path.read_bytes()), map_location="cpu", weights_only=False)


def test_same_seed_same_bytes_other_seed_other_weights(project):
    import torch

    from stages.train import main as train_stage

    with ThreadPoolExecutor(2) as pool:
        a, b = pool.map(lambda name: _train(project, name, "params.yaml"), ("a", "b"))
    other = project / "seed1"
    train_stage(params_path=project / "params_seed1.yaml", out_dir=other / "model",
                checkpoint_dir=other / "checkpoints", live_dir=other / "live", max_epochs=None)
    sa, sb, so = (_state(r / "model" / "model.pt") for r in (a, b, other))
    assert len(sa["history"]) == 2
    assert sa["model"].keys() == sb["model"].keys()
    for k, v in sa["model"].items():
        assert torch.equal(v, sb["model"][k]), k
    assert sa["history"] == sb["history"]
    # the whole deliverable, byte for byte: the model file, the resolved config and the dvclive curves
    assert (a / "model/model.pt").read_bytes() == (b / "model/model.pt").read_bytes()
    assert (a / "model/config.json").read_bytes() == (b / "model/config.json").read_bytes()
    assert (a / "checkpoints/last.pt").read_bytes() == (b / "checkpoints/last.pt").read_bytes()
    curves = sorted(f.relative_to(a / "live") for f in (a / "live").rglob("*") if f.is_file())
    assert curves and all((a / "live" / f).read_bytes() == (b / "live" / f).read_bytes() for f in curves)
    # another seed: other initial weights and other windows
    differ = [k for k, v in sa["model"].items() if v.is_floating_point() and not torch.equal(v, so["model"][k])]
    assert len(differ) > 0.9 * sum(v.is_floating_point() for v in sa["model"].values()), differ
    assert sa["history"][-1]["loss"] != so["history"][-1]["loss"]
