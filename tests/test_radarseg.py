"""Radar segmentation: SE(3) interpolation, BEV rendering, losses/IoU references, the four stages end to end,
resume, DDP and bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from scipy.spatial.transform import Rotation, Slerp
from sklearn.metrics import jaccard_score

from pipeline.errors import DataFormatError, RadsegError
from pipeline.radarseg.losses import dice_loss, focal_loss
from pipeline.radarseg.metrics import iou_per_class
from pipeline.radarseg.se3 import interpolate_poses, se3_exp, se3_log
from tests.radarseg_world import write_world

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable


def test_se3_interpolation_matches_slerp_and_roundtrips():
    rng = np.random.default_rng(0)
    xi = rng.normal(size=(5, 6))
    assert np.allclose(se3_log(se3_exp(xi)), xi, atol=1e-9)
    T = se3_exp(rng.normal(size=(2, 6)))
    q = interpolate_poses(np.array([0, 250, 1000]), np.array([0, 1000]), T)
    assert np.allclose(q[0], T[0]) and np.allclose(q[2], T[1])
    ref = Slerp([0, 1], Rotation.from_matrix(T[:, :3, :3]))([0.25]).as_matrix()[0]
    assert np.allclose(q[1][:3, :3], ref, atol=1e-9)


def test_losses_and_iou_against_references():
    g = torch.Generator().manual_seed(0)
    logits = torch.randn(2, 3, 8, 16, generator=g)
    target = (torch.rand(2, 3, 8, 16, generator=g) > 0.7).float()
    mask = torch.ones(2, 8, 16)
    bce = torch.nn.functional.binary_cross_entropy_with_logits(logits, target)
    assert torch.allclose(focal_loss(logits, target, mask, alpha=-1, gamma=0.0), bce)
    # a confident right prediction has (almost) no dice loss, its opposite (almost) all of it;
    # the hand-computed values are in tests/test_metric_references.py
    sure = 200 * (2 * target - 1)
    assert float(dice_loss(sure, target, mask)) < 0.01 < 0.99 < float(dice_loss(-sure, target, mask))
    pred = logits.numpy() > 0
    ious = iou_per_class(pred[0], target.numpy()[0].astype(bool))
    for c in range(3):
        assert ious[c] == pytest.approx(jaccard_score(target.numpy()[0, c].ravel(), pred[0, c].ravel()))
    assert np.isnan(iou_per_class(pred[:1, :1], np.zeros((1, 1, 8, 16), bool), class_axis=1)[0])


def _static_scene():
    """A radar scan at rest (identity poses) and a helper making LiDAR scans of given points/classes/times."""
    from pipeline.io.radar_png import RadarScan, azimuth_to_encoder
    from pipeline.radarseg.bev import LabelledLidarScan, PolarGrid, PoseTrack

    A = 40
    az = (np.arange(A) + 0.5) / A * 2 * np.pi
    scan = RadarScan(t_us=1_000_000, azimuth_t_us=1_000_000 + np.arange(A, dtype=np.int64) * 6000,
                     encoder=azimuth_to_encoder(az), valid=np.ones(A, bool),
                     power=np.zeros((A, 200), np.uint8), resolution_m=0.1)
    track = PoseTrack(np.array([0, 10_000_000]), np.stack([np.eye(4)] * 2))
    grid = PolarGrid(num_bins_raw=200, resolution_m=0.1, max_range_m=20.0)

    def lidar(t_us, xy, cls):
        xyz = np.c_[np.asarray(xy, float), np.zeros(len(xy))]
        return LabelledLidarScan(t_us, xyz, np.full(len(xy), t_us, np.int64), np.asarray(cls, np.uint8))

    return scan, track, grid, lidar


def test_render_accumulates_static_classes_only_and_votes():
    from pipeline.radarseg.bev import render_scan

    scan, track, grid, lidar = _static_scene()
    near = lidar(1_100_000, [[5.0, 0.3]], [3])  # nearest scan to every azimuth: a building point
    far = lidar(1_500_000, [[10.0, 0.6], [0.6, 12.0]], [2, 1])  # 0.4-0.5 s off: vegetation, vehicle
    kw = dict(max_gap_us=200_000)
    lab0, mask = render_scan(scan, [near, far], track, track, grid, **kw)
    assert lab0[2].sum() == 1 and lab0[1].sum() == 0 and lab0[0].sum() == 0  # nearest scan only
    lab1, _ = render_scan(scan, [near, far], track, track, grid, accumulate_us=600_000, **kw)
    assert lab1[1, 0, 100] == 1 and lab1[2].sum() == 1  # static vegetation joins ...
    assert lab1[0].sum() == 0  # ... a (moving) vehicle of another scan does not
    # vote: three scans say building, one says vegetation in the same cell -> vegetation dropped
    scans = [lidar(1_100_000 + 100_000 * k, [[7.0, 0.4]], [3 if k < 3 else 2]) for k in range(4)]
    kw.update(accumulate_us=600_000, footprint_rows=1, footprint_bins=1)
    no_vote, _ = render_scan(scan, scans, track, track, grid, **kw)
    voted, _ = render_scan(scan, scans, track, track, grid, vote=True, **kw)
    assert no_vote[1].sum() == 9 and no_vote[2].sum() == 9
    assert voted[1].sum() == 0 and voted[2].sum() == 9
    tie, _ = render_scan(scan, scans[::3], track, track, grid, vote=True, **kw)  # 1 vs 1: both kept
    assert tie[1].sum() == 9 and tie[2].sum() == 9


def test_render_votes_over_a_wider_window_than_it_draws_and_extends_vegetation_behind():
    from pipeline.radarseg.bev import SequenceRenderer, VoteCells, render_scan

    scan, track, grid, lidar = _static_scene()
    # the drawing scan calls a point vegetation; two scans 2-3 s away call the same place building
    draw = lidar(1_100_000, [[7.0, 0.4]], [2])
    far = [lidar(3_100_000, [[7.2, 0.5]], [3]), lidar(4_100_000, [[7.4, 0.2]], [3])]
    kw = dict(max_gap_us=200_000, accumulate_us=500_000, footprint_rows=1, footprint_bins=1, vote=True)

    def cells(scans, cell_m=1.0):
        parts = [VoteCells.of_points(s.world(track), s.label, cell_m, (2, 3)) for s in scans]
        return VoteCells.merge(parts, cell_m, (2, 3))

    alone, _ = render_scan(scan, [draw, *far], track, track, grid, **kw)
    assert alone[1].sum() == 9 and alone[2].sum() == 0  # the far scans neither vote nor draw
    wide, _ = render_scan(scan, [draw], track, track, grid, vote_cells=cells([draw, *far]), **kw)
    assert wide.sum() == 0  # outvoted 2:1 in its world cell; the voters do not draw
    tie, _ = render_scan(scan, [draw], track, track, grid, vote_cells=cells([draw, far[0]]), **kw)
    assert tie[1].sum() == 9  # a 1:1 tie keeps the drawn vegetation
    apart, _ = render_scan(scan, [draw], track, track, grid, vote_cells=cells([draw, *far], 0.1), **kw)
    assert apart[1].sum() == 9  # 0.1 m cells: the building points lie in other cells
    # vegetation 2 bins farther only: 3 rows x bins b - 1 .. b + 3
    back, _ = render_scan(scan, [draw], track, track, grid, behind_bins=(0, 2, 0), **kw)
    b = np.flatnonzero(alone[1].any(0))
    assert back[1].sum() == 15 and np.array_equal(np.flatnonzero(back[1].any(0)), np.arange(b[0], b[-1] + 3))
    with pytest.raises(ValueError, match="behind_bins: 2 counts"):
        render_scan(scan, [draw], track, track, grid, behind_bins=(1, 2), **kw)
    # the sequence renderer draws from the scans near the radar scan and votes with those of the wider window
    by_t = {s.t_us: s for s in [draw, *far, lidar(9_000_000, [[7.0, 0.4]], [3])]}
    times = np.array(sorted(by_t))
    r = SequenceRenderer(grid, track, track, times, lambda j: (by_t[int(times[j])].label, None), None,
                         max_gap_us=200_000, accumulate_us=500_000, footprint_rows=1, footprint_bins=1, vote=True,
                         vote_us=3_500_000)
    r._lidar = lambda j: by_t[int(times[j])]
    assert r.candidates(scan) == [0] and r.voters(scan) == [0, 1, 2]
    assert r.render(scan)[1].sum() == 0
    r.vote_us = 0
    assert r.voters(scan) == [] and r.render(scan)[1][1].sum() == 9


def test_render_moves_labels_to_the_doppler_shifted_range_and_paints_per_class_footprints():
    from pipeline.radarseg.bev import PoseTrack, radar_velocity, render_scan
    from pipeline.radarseg.se3 import inverse

    scan, _, grid, lidar = _static_scene()
    v, beta = 10.0, 0.049
    yaw = np.pi / 2  # the radar faces world +y and drives that way: its own velocity is (v, 0, 0)
    T = np.stack([np.eye(4)] * 2)
    T[:, :2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    T[1, 1, 3] = v * 10.0
    track = PoseTrack(np.array([0, 10_000_000]), T)
    t_mid = np.array([1_100_000])
    assert np.allclose(radar_velocity(track, t_mid, track.at(t_mid), np.eye(4)), [[v, 0.0, 0.0]], atol=1e-6)
    # a building point ahead (azimuth row 0) and a vegetation point behind (row 20), both 10 m away
    az = scan.azimuth_rad
    pts_sensor = 10.0 * np.c_[np.cos(az[[0, 20]]), np.sin(az[[0, 20]])]
    world = np.c_[pts_sensor, np.zeros(2), np.ones(2)] @ track.at(t_mid)[0].T
    pts = (world @ inverse(track.at(np.array([scan.t_us]))[0]).T)[:, :2]  # moved into the lidar frame at scan time
    scans = [lidar(scan.t_us, pts, [3, 2])]
    kw = dict(max_gap_us=400_000)
    still, _ = render_scan(scan, scans, track, track, grid, **kw)
    moved, _ = render_scan(scan, scans, track, track, grid, doppler_beta_s=beta, **kw)
    b_still = [np.flatnonzero(still[2, 0])[0], np.flatnonzero(still[1, 20])[0]]
    b_moved = [np.flatnonzero(moved[2, 0])[0], np.flatnonzero(moved[1, 20])[0]]
    shift = beta * v * np.abs(np.cos(az[0])) / grid.bin_size_m  # 4.9 bins
    assert abs((b_still[0] - b_moved[0]) - shift) <= 1  # ahead: nearer by beta * v_r
    assert abs((b_moved[1] - b_still[1]) - shift) <= 1  # behind: farther
    # per-class range footprints: vehicle 0, vegetation 2, building 0 bins either side
    wide, _ = render_scan(scan, scans, track, track, grid, footprint_bins=(0, 2, 0), **kw)
    assert wide[1, 20].sum() == 5 and wide[2, 0].sum() == 1
    with pytest.raises(ValueError, match="counts for 3 classes"):
        render_scan(scan, scans, track, track, grid, footprint_bins=(1, 2), **kw)


def test_footprint_pooling_and_foreground_windows():
    from pipeline.radarseg.bev import paint_footprint, pool_power
    from pipeline.radarseg.data import BevSet
    from pipeline.radarseg.train import ForegroundIndex, lr_factor

    lab = np.zeros((3, 6, 10), np.uint8)
    paint_footprint(lab, np.array([1, 1]), np.array([0, 0]), np.array([9, 9]), rows=1, bins=2)
    ref = np.zeros_like(lab)
    ref[1, [5, 0, 1], 7:10] = 1  # azimuth wraps around, range clips at the last bin
    assert np.array_equal(lab, ref)
    p = np.random.default_rng(1).integers(0, 256, (5, 11), dtype=np.uint8)
    ref = np.pad(p, ((0, 0), (0, 1))).reshape(5, 3, 4).max(-1)
    assert np.array_equal(pool_power(p, 4), ref)
    labels = np.zeros((4, 3, 8, 100), np.uint8)
    labels[2, 1, 3, 70] = 1
    labels[0, 2, 5, 5] = 1
    fg = ForegroundIndex(BevSet(np.zeros((4, 8, 100), np.uint8), labels, np.ones((4, 8, 100), np.uint8)))
    win = fg.draw(np.random.default_rng(0), 50, 8, 100, 16)
    assert set(win[:, 0].tolist()) == {0, 2}  # vehicle has no labelled bin: only the other two classes
    for s, b0, _, _ in win:
        b = 70 if s == 2 else 5
        assert b0 <= b < b0 + 16 and 0 <= b0 <= 100 - 16
    assert lr_factor(0, 100, "cosine", 10) == pytest.approx(0.1)
    assert lr_factor(10, 100, "cosine", 10) == pytest.approx(1.0) and lr_factor(99, 100, "cosine", 10) < 0.02


def test_inference_copy_matches_model():
    from pipeline.radarseg.unet import RadarUNet, UNetSpec, prepare_for_inference

    torch.manual_seed(0)
    m = RadarUNet(UNetSpec(4, 2))
    m.train()
    m(torch.rand(2, 1, 16, 32) * 255)  # move the batch-norm statistics away from their initial values
    m.eval()
    x = torch.rand(2, 1, 16, 32) * 255
    with torch.no_grad():
        assert torch.allclose(prepare_for_inference(m)(x.contiguous(memory_format=torch.channels_last)), m(x),
                              atol=1e-4)


def test_prefetch_and_batch_writer(tmp_path):
    import zarr

    from pipeline.radarseg.pipelining import BatchWriter, prefetch

    assert list(prefetch(lambda i: i * i, 7, ahead=3)) == [i * i for i in range(7)]
    g = zarr.open_group(str(tmp_path / "w.zarr"), mode="w")
    arr = {"x": g.create_array("x", shape=(7, 2), dtype="int64", chunks=(1, 2))}
    with BatchWriter(arr, batch=3) as w:
        for i in range(7):
            w.add(i, {"x": np.array([i, -i])})
    assert np.array_equal(arr["x"][:], np.stack([np.arange(7), -np.arange(7)], 1))


def _run(args, cwd, env_extra=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.update(env_extra or {})
    return subprocess.run([PY, "-m", *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    d = tmp_path_factory.mktemp("proj")
    for s in ("seqA", "seqB"):
        write_world(d / "data/raw" / s, d / "data/work/labels" / f"{s}.zarr", radar_scans=4, seed=len(s) + ord(s[-1]))
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    params["data"].update(sequences=["seqA", "seqB"], train=["seqA"], val=[], test=["seqB"])
    params["evaluate_segmentation"]["weather_sequences"] = []  # the tiny test split has no rain sequence
    # no label footprint here: the rendering test checks that each labelled bin touches its object
    params["render_bev"].update(range_pool=2, max_range_m=25.0, label_azimuth_halfwidth_deg=0.0,
                                label_range_halfwidth_m=0.0)
    params["train"].update(epochs=2, steps_per_epoch=2, batch_size=4, window_bins=32, val_scans=1, width=4,
                           foreground_fraction=0.5, lr_schedule="cosine", warmup_steps=1)
    params["segment_radar"].update(window_bins=64)
    (d / "params.yaml").write_text(yaml.safe_dump(params))
    for s in ("seqA", "seqB"):
        r = _run(["stages.render_bev", "--sequence", s], d)
        assert r.returncode == 0, r.stderr
    return d


def test_render_bev_agrees_with_ground_truth(project):
    from PIL import Image

    from pipeline.radarseg.data import open_bev

    bev = open_bev(project / "data/work/bev/seqA.zarr")
    hits = total = 0
    for i, t in enumerate(bev.t_us):
        _, labels, mask = bev.read(i)
        gt = np.asarray(Image.open(project / f"data/raw/seqA/groundtruth/radar/{t}.png"))
        gt = np.pad(gt, ((0, 0), (0, (-gt.shape[1]) % 2))).reshape(gt.shape[0], -1, 2)
        for c in range(3):  # a labelled bin must touch the object (+-1 azimuth, pooled range bin)
            near = np.zeros(labels.shape[1:], bool)
            for da in (-1, 0, 1):
                near |= np.roll((gt & (1 << c)).any(-1), da, 0)
            hits += np.count_nonzero(labels[c].astype(bool) & near & mask.astype(bool))
            total += np.count_nonzero(labels[c].astype(bool) & mask.astype(bool))
    assert total > 100 and hits / total > 0.9, (hits, total)


def test_train_resume_segment_evaluate(project):
    r = _run(["stages.train"], project)
    assert r.returncode == 0, r.stderr
    full = torch.load(project / "data/models/unet/model.pt", weights_only=False)
    assert len(full["history"]) == 2
    # interrupted after one epoch, then resumed: must equal the uninterrupted run
    import shutil

    shutil.rmtree(project / "data/models")
    r = _run(["stages.train", "--max-epochs", "1"], project)
    assert r.returncode == 0 and "stopped after epoch 1 of 2" in r.stderr, r.stderr
    assert not (project / "data/models/unet/model.pt").exists()
    r = _run(["stages.train"], project)
    assert r.returncode == 0 and "resuming" in r.stderr, r.stderr
    resumed = torch.load(project / "data/models/unet/model.pt", weights_only=False)
    for k, v in full["model"].items():
        assert torch.allclose(v.float(), resumed["model"][k].float()), k
    assert (project / "data/live/train/plots/metrics/train/loss.tsv").read_text().count("\n") == 3
    for s in ("seqA", "seqB"):
        r = _run(["stages.segment_radar", "--sequence", s], project)
        assert r.returncode == 0, r.stderr
    import zarr

    z = zarr.open_group(str(project / "data/work/radar_seg/seqB.zarr"), mode="r")
    assert z["prob"].shape == (4, 3, 64, 320) and z["masked/only_building"].shape == (4, 64, 640)
    r = _run(["stages.evaluate_segmentation"], project)
    assert r.returncode == 0, r.stderr
    m = json.loads((project / "data/metrics/segmentation.json").read_text())
    assert {"lidar_iou_building", "gt_inside_iou_building", "gt_beyond_iou_building"} <= set(m)
    assert len(list((project / "data/reports/segmentation").glob("*.png"))) == 3


def test_train_does_not_resume_on_changed_labels(project, tmp_path):
    """Re-rendered labels keep the scan times and store attributes; the checkpoint must still not resume."""
    import shutil

    import zarr

    proj = tmp_path / "proj"
    shutil.copytree(project, proj, ignore=shutil.ignore_patterns("radar_seg", "reports", "metrics"))
    r = _run(["stages.train"], proj)
    assert r.returncode == 0 and "resuming" in r.stderr, r.stderr  # same data: resumes (nothing left to do)
    # more epochs change every step of the cosine schedule: a new run, not a continuation
    p = yaml.safe_load((proj / "params.yaml").read_text())
    p["train"]["epochs"] = 3
    (proj / "p3.yaml").write_text(yaml.safe_dump(p))
    shutil.copytree(proj / "data/models/unet_checkpoints", proj / "c3")
    r = _run(["stages.train", "--params", "p3.yaml", "--out-dir", "m3", "--checkpoint-dir", "c3"], proj)
    assert "resuming" not in r.stderr and "another configuration or data" in r.stderr, r.stderr
    z = zarr.open_group(str(proj / "data/work/bev/seqA.zarr"), mode="r+")
    lab = z["labels"][0]
    lab[1, :8, 40:60] ^= 1  # a few supervised vegetation bins of the first scan flipped
    z["labels"][0] = lab
    r = _run(["stages.train"], proj)
    assert r.returncode == 0, r.stderr
    assert "resuming" not in r.stderr and "another configuration or data" in r.stderr, r.stderr


def test_load_sets_validates_on_the_val_stores_else_on_the_tails(project):
    from pipeline.radarseg.data import load_sets, open_bev

    a, b = (open_bev(project / f"data/work/bev/{s}.zarr") for s in ("seqA", "seqB"))
    sup = int(np.count_nonzero(a.grid.range_m() < a.grid.max_range_m))
    tr, va = load_sets([a], 0.25)  # 4 scans: the last one validates
    assert (len(tr), len(va)) == (3, 1)
    assert np.array_equal(va.power, a.read(slice(3, 4), sup)[0]) and np.array_equal(tr.power, a.read(slice(0, 3), sup)[0])
    tr, va = load_sets([a], 0.25, [b])  # a validation split: every training scan trains, every val scan validates
    assert (len(tr), len(va)) == (4, 4)
    for got, want in zip((tr.power, tr.labels, tr.mask), a.read(slice(0, 4), sup), strict=True):
        assert np.array_equal(got, want)
    for got, want in zip((va.power, va.labels, va.mask), b.read(slice(0, 4), sup), strict=True):
        assert np.array_equal(got, want)


def test_train_validates_on_data_val_and_does_not_resume_a_tail_run(project, tmp_path, monkeypatch, caplog):
    import shutil

    from stages.train import main as train_stage

    proj = tmp_path / "proj"
    shutil.copytree(project, proj, ignore=shutil.ignore_patterns("radar_seg", "reports", "metrics", "models", "live"))
    monkeypatch.chdir(proj)
    p = yaml.safe_load(Path("params.yaml").read_text())
    p["train"]["threads"] = 1
    Path("params.yaml").write_text(yaml.safe_dump(p))
    kw = dict(out_dir=Path("m"), checkpoint_dir=Path("c"), live_dir=Path("l"), max_epochs=1)
    with caplog.at_level("INFO"):
        train_stage(params_path=Path("params.yaml"), **kw)  # data.val empty: the tails validate, and it says so
    assert "data.val is empty" in caplog.text and "training on 3 scans, validating on 1" in caplog.text, caplog.text
    p["data"].update(test=[], val=["seqB"])
    Path("pv.yaml").write_text(yaml.safe_dump(p))
    caplog.clear()
    with caplog.at_level("INFO"):
        train_stage(params_path=Path("pv.yaml"), **kw)
    assert "validating on the data.val sequences ['seqB']" in caplog.text, caplog.text
    assert "training on 4 scans, validating on 4" in caplog.text, caplog.text  # all of seqA trains, all of seqB validates
    assert "resuming" not in caplog.text and "another configuration or data" in caplog.text, caplog.text
    ckpt = torch.load(Path("c/last.pt"), weights_only=False)
    assert len(ckpt["history"]) == 1 and "val_iou_building" in ckpt["history"][0]


def test_ddp_two_processes(project, tmp_path):
    r = subprocess.run([PY, "-m", "torch.distributed.run", "--nproc_per_node=2", "--master_port=29561", "-m",
                        "stages.train", "--out-dir", str(tmp_path / "m"), "--checkpoint-dir", str(tmp_path / "c"),
                        "--live-dir", str(tmp_path / "l")], cwd=project, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    out = torch.load(tmp_path / "m/model.pt", weights_only=False)
    assert len(out["history"]) == 2 and np.isfinite(out["history"][-1]["loss"])


def test_bad_inputs(project, tmp_path):
    import zarr

    from pipeline.radarseg.data import BevSet, open_bev
    from pipeline.radarseg.segment import RadarSegmenter
    from pipeline.radarseg.train import TrainConfig, load_model, save_model, train
    from pipeline.radarseg.unet import RadarUNet, UNetSpec

    g = zarr.open_group(str(tmp_path / "bad.zarr"), mode="w")
    g.create_array("t_us", data=np.arange(2))
    for k, shp in (("power", (2, 8, 16)), ("labels", (2, 3, 8, 15)), ("mask", (2, 8, 16))):
        g.create_array(k, shape=shp, dtype="uint8")
    g.attrs.update(dict(open_bev(project / "data/work/bev/seqA.zarr").group.attrs))
    with pytest.raises(DataFormatError, match="mismatched shapes"):
        open_bev(tmp_path / "bad.zarr")
    m = RadarUNet(UNetSpec(width=4, depth=2))
    save_model(tmp_path / "m.pt", m, UNetSpec(width=8, depth=2), {})
    with pytest.raises(DataFormatError, match="another architecture"):
        load_model(tmp_path / "m.pt")
    with pytest.raises(ValueError, match="does not have"):
        RadarSegmenter(m, range_pool=1, window_bins=16, variants={"x": ["pedestrian"]})
    empty = BevSet(np.zeros((0, 8, 16), np.uint8), np.zeros((0, 3, 8, 16), np.uint8), np.zeros((0, 8, 16), np.uint8))
    with pytest.raises(RadsegError, match="training set is empty"):
        train(UNetSpec(4, 2), TrainConfig(), empty, empty, tmp_path, fingerprint="x")


def test_masked_images_use_the_mask_threshold():
    from pipeline.radarseg.segment import RadarSegmenter
    from pipeline.radarseg.unet import RadarUNet, UNetSpec

    torch.manual_seed(0)
    model = RadarUNet(UNetSpec(width=4, depth=2))
    power = np.random.default_rng(0).integers(1, 255, size=(16, 64), dtype=np.uint8)
    kw = dict(range_pool=2, window_bins=32, variants={"b": ["building"]})
    loose = RadarSegmenter(model, threshold=0.5, **kw)
    prob = loose.probabilities(power)[2]
    thr = float(np.quantile(prob, 0.7))  # a threshold inside the untrained model's range of outputs
    strict = RadarSegmenter(model, threshold=0.5, mask_threshold=thr, **kw)
    p_u8, images = strict.segment(power)
    keep = np.repeat(prob >= thr, 2, axis=1)
    assert np.array_equal(images["b"], power * keep)
    assert np.array_equal(p_u8, loose.segment(power)[0])  # probabilities do not depend on it
    assert 0 < keep.sum() < keep.size
    # dilation: each kept run widened by 0.2 m = 1 pooled bin (0.1 m raw bins, pool 2) on either side, in range only
    wide = RadarSegmenter(model, threshold=0.5, mask_threshold=thr, mask_dilate_m=0.2, **kw)
    _, images = wide.segment(power, resolution_m=0.1)
    hit = prob >= thr
    grown = hit.copy()
    grown[:, 1:] |= hit[:, :-1]
    grown[:, :-1] |= hit[:, 1:]
    assert np.array_equal(images["b"], power * np.repeat(grown, 2, axis=1))
    with pytest.raises(ValueError, match="resolution_m"):
        wide.segment(power)


def test_frozen_inference_matches_the_eager_network():
    """segment_radar runs the U-Net TorchScript-frozen: float32 logits as the eager (batch norms folded) model's,
    for every batch size it meets, up to float rounding (the fused kernels may sum in another order with some
    thread counts) and the same on every call; bfloat16 stays within a few hundredths in probability."""
    from pipeline.radarseg.unet import FrozenInference, RadarUNet, UNetSpec, prepare_for_inference

    torch.manual_seed(1)
    model = RadarUNet(UNetSpec(width=4, depth=2))
    for bn in (m for m in model.modules() if isinstance(m, torch.nn.BatchNorm2d)):  # non-trivial eval statistics
        bn.running_mean.uniform_(-0.5, 0.5)
        bn.running_var.uniform_(0.5, 2.0)
    eager = prepare_for_inference(model)
    frozen = FrozenInference(model)
    x = torch.rand(3, 1, 16, 32) * 255
    with torch.inference_mode():
        ref = eager(x.contiguous(memory_format=torch.channels_last))
        unprepared = model.eval()(x)
    for batch in (3, 1):  # a second shape is traced anew
        got = frozen(x[:batch].contiguous(memory_format=torch.channels_last))
        assert torch.allclose(got, ref[:batch], rtol=0, atol=1e-5)
        assert torch.equal(got, frozen(x[:batch].contiguous(memory_format=torch.channels_last)))
    assert torch.allclose(ref, unprepared, atol=1e-4)  # folding the batch norms is exact up to rounding
    bf = FrozenInference(model, "bfloat16")(x.contiguous(memory_format=torch.channels_last))
    assert bf.dtype == torch.float32 and (torch.sigmoid(bf) - torch.sigmoid(ref)).abs().max() < 0.05
    assert frozen.multiple == 4 and frozen.eval() is frozen and not frozen.training
    with pytest.raises(ValueError, match="float32 or bfloat16"):
        FrozenInference(model, "float16")
