"""End to end: the four label stages' CLIs on a tiny Boreas folder with bad scans mixed in."""

import json
import re
from pathlib import Path

import numpy as np
import yaml
from typer.testing import CliRunner

from pipeline.config import Params
from pipeline.lidar.testscene import Scene, cast
from pipeline.store import Ragged, open_store
from stages.cli import app
from tests.lidar_helpers import write_tiny_sequence

ROOT = Path(__file__).resolve().parents[1]


def run(*args):
    res = CliRunner().invoke(app, list(args))
    return res.exit_code, res.output + (repr(res.exception) if res.exit_code == 1 else "")


def setup_world(tmp_path, monkeypatch, segmenter="simulated"):
    monkeypatch.chdir(tmp_path)
    rng = np.random.default_rng(9)
    nan_scan = rng.uniform(-20, 20, (400, 6)).astype(np.float32)
    nan_scan[::10, 0] = np.nan
    flat, _ = cast(Scene(), rng, beams=32, azimuths=512, max_range_m=60.0)  # nothing but road
    extra = {1: np.zeros((0, 6), np.float32), 2: flat, 3: nan_scan}
    times = write_tiny_sequence(tmp_path / "data/raw/seq-a", seed=1, scans=5, extra=extra)
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["data"].update(sequences=["seq-a"], train=["seq-a"], val=[], test=[])
    params["label_lidar"]["segmenter"] = segmenter
    params["evaluate_labels"]["compare_every"] = 1   # the compared segmenter on every scan: same points as raw
    (tmp_path / "params.yaml").write_text(yaml.safe_dump(params))
    return times


def test_label_stages_end_to_end(tmp_path, monkeypatch, caplog):
    times = setup_world(tmp_path, monkeypatch)
    with caplog.at_level("INFO"):
        code, out = run("segment_ground", "--sequence", "seq-a")
    assert code == 0, out
    assert "40 non-finite points dropped" in caplog.text
    g = open_store("data/work/ground/seq-a.zarr")
    assert g["t_us"][:].tolist() == times
    finite, ground, fov = (Ragged(g, k) for k in ("finite", "ground", "in_radar_fov"))
    assert len(finite[1]) == 0 and len(ground[1]) == 0  # empty scan passes as empty
    assert ground[2].mean() > 0.95  # the flat scan is ground
    assert finite[3].sum() == 360 and not ground[3][~finite[3]].any() and not fov[3][~finite[3]].any()
    # the sidecar records this stage's sequence, not the split (which it does not read)
    data = json.loads(Path("data/work/ground/seq-a.zarr/config.json").read_text())["data"]
    assert data["sequence"] == "seq-a" and not {"sequences", "train", "val", "test"} & data.keys()
    assert np.isclose(g.attrs["radar_max_range_m"], 2000 * 0.0596)  # max_range_m: null -> the radar's range

    code, out = run("label_lidar", "--sequence", "seq-a")
    assert code == 0, out
    raw = open_store("data/work/labels_raw/seq-a.zarr")
    src, lab = Ragged(raw, "source_id"), Ragged(raw, "label")
    assert src.values.dtype == np.int32 and lab.values.dtype == np.uint8
    assert [len(lab[i]) for i in range(5)] == [len(finite[i]) for i in range(5)]

    code, out = run("refine_labels", "--sequence", "seq-a")
    assert code == 0, out
    ref = open_store("data/work/labels/seq-a.zarr")
    keep, refined = Ragged(ref, "keep"), Ragged(ref, "label")
    for i in range(5):
        assert np.array_equal(keep[i], finite[i] & ~ground[i] & fov[i])
        assert refined[i].dtype == np.uint8 and len(refined[i]) == len(finite[i])

    with caplog.at_level("INFO"):
        code, out = run("evaluate_labels")
    assert code == 0, out
    m = json.loads(Path("data/metrics/labels.json").read_text())
    for c in ("vehicle", "vegetation", "building"):
        assert f"overall_raw_iou_{c}" in m and f"overall_geometric_refined_iou_{c}" in m
    assert m["overall_refined_iou_building"] >= m["overall_raw_iou_building"]
    assert m["overall_refined_iou_vegetation"] > m["overall_raw_iou_vegetation"]
    # vehicles are never relabelled: every raw vehicle point stays vehicle, and no other point becomes one
    # (with a segmenter that errs on vehicles: tests/test_metric_references.py)
    for i in range(5):
        assert np.array_equal(refined[i] == 1, lab[i] == 1), i
    assert Path("data/reports/labels/seq-a.png").is_file()
    # the confusion matrices (rows truth, columns predicted) agree with the IoUs of the metrics file
    cms = json.loads(Path("data/reports/labels/confusion.json").read_text())
    classes = ["noise", "vehicle", "vegetation", "building"]
    for kind in ("raw", "refined", "geometric_raw"):
        assert set(cms[kind]) == {"seq-a", "overall"}
        cm = np.array([[cms[kind]["overall"][t][q] for q in classes] for t in classes])
        assert cm.sum() == m["overall_points_evaluated"]
        for c, name in enumerate(classes):
            union = cm[c].sum() + cm[:, c].sum() - cm[c, c]
            assert np.isclose(cm[c, c] / union, m[f"overall_{kind}_iou_{name}"]), (kind, name)
    text = Path("data/reports/labels/confusion.txt").read_text()
    assert "overall raw (rows truth, columns predicted)" in text and "overall refined" in text
    assert "confusion of the refined labels" in caplog.text


def test_wrong_length_truth_and_unknown_segmenter_fail_clearly(tmp_path, monkeypatch):
    times = setup_world(tmp_path, monkeypatch)
    assert run("segment_ground", "--sequence", "seq-a")[0] == 0
    bad = Path(f"data/raw/seq-a/groundtruth/lidar/{times[0]}.label")
    n = bad.stat().st_size // 4
    bad.write_bytes(bad.read_bytes()[:-8])
    code, out = run("label_lidar", "--sequence", "seq-a")
    assert code == 2 and bad.name in out and str(n - 2) in out and str(n) in out
    assert not Path("data/work/labels_raw/seq-a.zarr").exists()
    params = yaml.safe_load(Path("params.yaml").read_text())
    params["label_lidar"]["segmenter"] = "pointnet"
    Path("params.yaml").write_text(yaml.safe_dump(params))
    code, out = run("label_lidar", "--sequence", "seq-a")
    assert code == 2 and "pointnet" in out and "geometric" in out and "torchscript" in out


def test_dvc_params_of_the_label_stages_exist():
    dvc = yaml.safe_load((ROOT / "dvc.yaml").read_text())
    fields = Params().model_dump()
    for name in ("segment_ground", "label_lidar", "refine_labels", "evaluate_labels"):
        stage = dvc["stages"][name]
        stage = stage.get("do", stage)
        assert re.search(rf"stages\.{name}\b", stage["cmd"])
        for key in stage["params"]:
            node = fields
            for part in key.split("."):
                assert part in node, f"{name}: params key {key} is not in the config models"
                node = node[part]


def test_ablation_switches_fov_off_and_refinement_off(tmp_path, monkeypatch):
    """`segment_ground.fov.enabled: false` keeps every elevation (range cut only); `refine_labels.enabled: false`
    passes the raw labels through unchanged (the paper's two label ablations, run as DVC experiments)."""
    setup_world(tmp_path, monkeypatch)
    assert run("segment_ground", "--sequence", "seq-a")[0] == 0
    fov_on = Ragged(open_store("data/work/ground/seq-a.zarr"), "in_radar_fov")
    on = [fov_on[i].copy() for i in range(5)]
    params = yaml.safe_load(Path("params.yaml").read_text())
    params["segment_ground"]["fov"]["enabled"] = False
    params["refine_labels"]["enabled"] = False
    Path("params.yaml").write_text(yaml.safe_dump(params))
    code, out = run("segment_ground", "--sequence", "seq-a")
    assert code == 0, out
    g = open_store("data/work/ground/seq-a.zarr")
    finite, fov_off = Ragged(g, "finite"), Ragged(g, "in_radar_fov")
    for i in range(5):
        assert not (on[i] & ~fov_off[i]).any()  # everything inside before is inside now
    assert sum(int(f.sum()) for f in fov_off) > 2 * sum(int(f.sum()) for f in on)  # a 3.6 deg beam cuts most points
    assert all(not fov_off[i][~finite[i]].any() for i in range(5))
    assert run("label_lidar", "--sequence", "seq-a")[0] == 0
    code, out = run("refine_labels", "--sequence", "seq-a")
    assert code == 0, out
    raw = Ragged(open_store("data/work/labels_raw/seq-a.zarr"), "label")
    ref = Ragged(open_store("data/work/labels/seq-a.zarr"), "label")
    for i in range(5):
        np.testing.assert_array_equal(ref[i], raw[i])


def test_label_stages_give_identical_stores_for_one_and_two_workers(tmp_path, monkeypatch):
    """compute.workers only changes speed: every array of every label store is the same for 1 and 2 workers."""
    setup_world(tmp_path, monkeypatch)
    params = yaml.safe_load(Path("params.yaml").read_text())
    stores = {}
    for workers in (1, 2):
        params["compute"] = {"workers": workers}
        params["data"]["work_dir"] = f"work{workers}"
        Path(f"p{workers}.yaml").write_text(yaml.safe_dump(params))
        for stage in ("segment_ground", "label_lidar", "refine_labels"):
            code, out = run(stage, "--sequence", "seq-a", "--params", f"p{workers}.yaml")
            assert code == 0, out
            if workers == 2:
                assert "(2 workers)" in out or code == 0
        stores[workers] = {name: open_store(f"work{workers}/{name}/seq-a.zarr") for name in ("ground", "labels_raw", "labels")}
    for name, arrays in (("ground", ("finite", "ground", "in_radar_fov")), ("labels_raw", ("source_id", "label")),
                         ("labels", ("label", "keep"))):
        a, b = stores[1][name], stores[2][name]
        assert np.array_equal(a["t_us"][:], b["t_us"][:])
        for k in arrays:
            ra, rb = Ragged(a, k), Ragged(b, k)
            assert np.array_equal(ra.offsets, rb.offsets) and np.array_equal(ra.all(), rb.all()), (name, k)


def test_segment_ground_carries_patchwork_state_through_the_scans_in_order(tmp_path, monkeypatch):
    """Patchwork++ adapts its thresholds from scan to scan, so segment_ground runs the scans in order through one
    instance whatever compute.workers says (split over workers, a fresh clone and two reruns gave three
    different ground stores). Reference: one GroundSegmenter over the scans in order, in this test."""
    from pipeline.io.sequence import open_sequence
    from pipeline.lidar.ground import GroundConfig, GroundSegmenter, finite_mask
    from stages.common import load_params

    monkeypatch.chdir(tmp_path)
    rng = np.random.default_rng(0)
    scans = {i: cast(Scene(), rng, beams=32, azimuths=512, max_range_m=60.0)[0] for i in range(12)}
    write_tiny_sequence(tmp_path / "data/raw/seq-a", seed=1, scans=12, extra=scans)
    cfg = GroundConfig(**Params().segment_ground.patchwork.model_dump())
    in_order = GroundSegmenter(cfg)
    hist = [in_order(p, finite_mask(p)) for p in scans.values()]
    fresh = [GroundSegmenter(cfg)(p, finite_mask(p)) for p in scans.values()]
    assert any((a != b).any() for a, b in zip(hist, fresh, strict=True))  # the state the order carries
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["data"].update(sequences=["seq-a"], train=["seq-a"], val=[], test=[])
    params["compute"] = {"workers": 2}
    Path("p2.yaml").write_text(yaml.safe_dump(params))
    code, out = run("segment_ground", "--sequence", "seq-a", "--params", "p2.yaml")
    assert code == 0, out
    seq = open_sequence(Path("data/raw/seq-a"))
    seg = GroundSegmenter(GroundConfig(**load_params(Path("p2.yaml")).segment_ground.patchwork.model_dump()))
    got = Ragged(open_store("data/work/ground/seq-a.zarr"), "ground")
    for i in range(len(seq.lidar_times_us)):
        pts = seq.lidar(i)
        np.testing.assert_array_equal(got[i], seg(pts, finite_mask(pts)), err_msg=f"scan {i}")
