"""segment_radar in several processes (one store shard of 16 scans per task) writes exactly what one process does."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from tests.radarseg_world import write_world

ROOT = Path(__file__).resolve().parents[1]
SEQ = "seqW"


def _project(d: Path, workers: int) -> Path:
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["data"].update(raw_dir=str(d.parent / "data/raw"), work_dir=str(d / "work"), sequences=[SEQ],
                          train=[], val=[], test=[SEQ])
    params["compute"]["workers"] = workers
    params["segment_radar"].update(window_bins=64)  # threads 1 (the default) per process
    d.mkdir(parents=True)
    (d / "params.yaml").write_text(yaml.safe_dump(params))
    return d / "params.yaml"


@pytest.fixture
def world(tmp_path):
    """37 radar scans (two whole 16-scan shards and a short one) and a seeded, untrained U-Net."""
    import torch

    from pipeline.radarseg.train import save_model
    from pipeline.radarseg.unet import RadarUNet, UNetSpec

    write_world(tmp_path / "data/raw" / SEQ, tmp_path / "labels.zarr", radar_scans=37, seed=5)
    torch.manual_seed(0)
    spec = UNetSpec(width=4, depth=2)
    save_model(tmp_path / "model/model.pt", RadarUNet(spec), spec, {"range_pool": 2})
    return tmp_path


def test_two_workers_write_the_same_store_as_one(world):
    import zarr

    from stages.segment_radar import main

    tmp_path = world
    stores = {}
    for w in (1, 2):
        params = _project(tmp_path / f"w{w}", w)
        main(sequence=SEQ, params_path=params, model_dir=tmp_path / "model")
        stores[w] = zarr.open_group(str(tmp_path / f"w{w}" / "work/radar_seg" / f"{SEQ}.zarr"), mode="r")
    one, two = stores[1], stores[2]
    names = ["prob"] + [f"masked/{v}" for v in one.attrs["variants"]]
    assert one["prob"].shape[0] == 37
    for name in ["t_us", *names]:
        np.testing.assert_array_equal(np.asarray(one[name][:]), np.asarray(two[name][:]), err_msg=name)
    assert dict(one.attrs) == dict(two.attrs)
    assert np.asarray(one["prob"][36]).any()  # the short last shard was written, not left at the fill value


def test_a_bad_scan_in_a_worker_stops_the_stage_cleanly(world, capsys):
    """A truncated PNG read in a worker process: exit 2, the message names the file, no store is left."""
    from stages.segment_radar import main

    bad = sorted((world / "data/raw" / SEQ / "radar").glob("*.png"))[20]  # in the second shard: a worker's
    bad.write_bytes(bad.read_bytes()[:200])
    params = _project(world / "bad", 2)
    with pytest.raises(SystemExit) as exc:
        main(sequence=SEQ, params_path=params, model_dir=world / "model")
    err = capsys.readouterr().err.replace("\n", "")
    assert exc.value.code == 2 and str(bad) in err, err
    out = world / "bad" / "work" / "radar_seg"
    assert not out.exists() or not any(out.iterdir()), list(out.iterdir())  # neither the store nor its temp folder
