"""The real-data path end to end: every stage's CLI on a Boreas-format folder that has no synthetic truth.

The folder is the tiny simulated world with everything only the simulator writes taken away (each
sequence's ``groundtruth/``, the shared ``<raw_dir>/map.osm``): what a Boreas download holds, plus a
map per sequence as ``radseg fetch_map`` writes it and SemanticKITTI prediction files as a LiDAR
network run elsewhere writes them (``label_lidar.segmenter: labels``). Each stage runs as
``python -m stages.<name>`` in a subprocess, configured as the README's "Real data" section says.
Drift and position error are measured against the INS poses (``applanix/*_poses.csv``: the dataset's
own, not synthetic truth); LiDAR label IoU needs per-point truth and says plainly that there is none.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
ODOMETRY = {"raw": ["cfear3", "imu"], "semantic": ["only_building", "only_building_imu"]}
LOCALIZATION = ["hong", "semantic_odometry"]


def _stage(project: Path, name: str, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", f"stages.{name}", *args], cwd=project, env=env,
                          capture_output=True, text=True, timeout=300)


def _ok(project: Path, name: str, *args: str) -> subprocess.CompletedProcess:
    r = _stage(project, name, *args)
    assert r.returncode == 0, f"{name} {' '.join(args)} exited {r.returncode}:\n{r.stderr[-3000:]}"
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    return r


def _write_predictions(truth: Path, out: Path, seed: int) -> int:
    """SemanticKITTI predictions of a stand-in network: the truth's raw ids with 5 % of the points wrong."""
    from pipeline.io.semantickitti import RAW_IDS, read_label, write_label

    rng = np.random.default_rng(seed)
    wrong = np.array([RAW_IDS[n] for n in ("unlabeled", "vegetation", "building", "car")], np.int64)
    files = sorted(truth.glob("*.label"))
    for f in files:
        sem = read_label(f)[0].astype(np.int64)
        flip = rng.random(len(sem)) < 0.05
        sem[flip] = rng.choice(wrong, int(flip.sum()))
        write_label(out / f.name, sem)
    return len(files)


@pytest.fixture(scope="module")
def project(tiny_world, tmp_path_factory) -> Path:
    """A project folder: ``data/raw/<seq>/`` as a real Boreas sequence would be, and a real-data params.yaml."""
    d = tmp_path_factory.mktemp("real_data")
    raw = d / "data" / "raw"
    seqs = sorted(p.name for p in tiny_world.iterdir() if p.is_dir())
    assert len(seqs) == 2
    for k, s in enumerate(seqs):
        shutil.copytree(tiny_world / s, raw / s, ignore=shutil.ignore_patterns("groundtruth"))
        shutil.copy(tiny_world / "map.osm", raw / s / "map.osm")  # as `radseg fetch_map <sequence>` writes it
        assert _write_predictions(tiny_world / s / "groundtruth" / "lidar", raw / s / "predictions", seed=k) == len(
            list((raw / s / "lidar").glob("*.bin")))
    assert not list(d.rglob("groundtruth")) and not (raw / "map.osm").exists()

    p = yaml.safe_load((ROOT / "params.yaml").read_text())
    train, test = seqs
    p["data"].update(raw_dir="data/raw", work_dir="data/work", sequences=seqs, train=[train], val=[], test=[test])
    p["label_lidar"]["segmenter"] = "labels"
    p["compute"] = {"workers": 1}  # the two sequences run side by side instead
    p["label_lidar"]["labels"].update(folder="data/raw/{sequence}/predictions", format="semantickitti")
    p["train"].update(epochs=1, steps_per_epoch=2, batch_size=2, val_scans=1, width=4, warmup_steps=0, threads=1)
    p["segment_radar"].update(threads=1)
    p["evaluate_segmentation"].update(weather_sequences=[], overlay_scans=1)
    p["odometry"].update(raw_variants=ODOMETRY["raw"], semantic_variants=ODOMETRY["semantic"], workers=1)
    p["evaluate_odometry"]["variants"] = ODOMETRY["raw"] + ODOMETRY["semantic"]
    p["build_map"]["osm"] = "{raw_dir}/{sequence}/map.osm"  # README, Real data, step 3
    p["localization"]["variants"] = LOCALIZATION
    (d / "params.yaml").write_text(yaml.safe_dump(p, sort_keys=False))
    return d


def test_every_stage_runs_without_synthetic_truth(project):
    d = project
    p = yaml.safe_load((d / "params.yaml").read_text())
    seqs, (train,), (test,) = p["data"]["sequences"], p["data"]["train"], p["data"]["test"]
    work = d / "data" / "work"

    def lidar_chain(s: str) -> None:  # the LiDAR label chain and the BEV supervision of one sequence
        for stage in ("segment_ground", "label_lidar", "refine_labels", "render_bev"):
            _ok(d, stage, "--sequence", s)

    with ThreadPoolExecutor(len(seqs)) as pool:  # the sequences side by side, as dvc repro -j 2 would
        list(pool.map(lidar_chain, seqs))
    for s in seqs:
        for artifact in ("ground", "labels_raw", "labels", "bev"):
            assert (work / artifact / f"{s}.zarr" / "config.json").is_file(), (artifact, s)
    from pipeline.store import Ragged, open_store

    raw_labels = Ragged(open_store(work / "labels_raw" / f"{train}.zarr"), "label")
    counts = np.bincount(raw_labels.all(), minlength=4)
    assert (counts[1:] > 0).all(), counts  # the prediction files' vehicles, vegetation and buildings arrived

    _ok(d, "train")
    assert (d / "data/models/unet/model.pt").stat().st_size > 0
    _ok(d, "segment_radar", "--sequence", test)
    assert (work / "radar_seg" / f"{test}.zarr" / "config.json").is_file()
    _ok(d, "evaluate_segmentation")  # Table 1's metric is against the LiDAR labels: no radar truth needed
    seg = json.loads((d / "data/metrics/segmentation.json").read_text())
    assert set(seg) == {f"lidar_iou_{c}" for c in ("vehicle", "vegetation", "building")}, seg

    for group, variants in ODOMETRY.items():
        _ok(d, "run_odometry", "--sequence", test, "--variants", group)
        for v in variants:
            assert (d / "data/odometry" / v / f"{test}.txt").stat().st_size > 0, v
    _ok(d, "evaluate_odometry")  # drift against the INS poses
    odo = json.loads((d / "data/metrics/odometry.json").read_text())
    assert all(f"{v}/{test}/trans_drift_pct" in odo for v in ODOMETRY["raw"] + ODOMETRY["semantic"]), odo

    _ok(d, "build_map", "--sequence", test)
    assert (d / "data/work/map" / f"{test}.npz").stat().st_size > 0
    for v in LOCALIZATION:
        _ok(d, "localize_osm", "--sequence", test, "--variant", v)
        assert (d / "data/localization" / v / f"{test}.tum").stat().st_size > 0
    _ok(d, "evaluate_localization")  # position error against the INS poses
    loc = json.loads((d / "data/metrics/localization.json").read_text())
    for v in LOCALIZATION:
        assert loc[f"{v}/{test}/mean_error_m"] < 10.0, loc

    # LiDAR label IoU needs per-point truth: the stage runs (dvc repro on real data keeps it) but says there
    # is none, naming where it looked, and writes an empty metrics file the report leaves out
    r = _ok(d, "evaluate_labels")
    assert "no sequence has per-point LiDAR ground truth" in r.stderr, r.stderr[-2000:]
    assert all(str(Path("data/raw") / s / "groundtruth" / "lidar") in r.stderr for s in seqs), r.stderr[-2000:]
    assert json.loads((d / "data/metrics/labels.json").read_text()) == {}
    _ok(d, "report")
    md = (d / "results/report.md").read_text()
    assert "Table 2" in md and "Table 5" in md and "Label refinement" not in md

    assert not list(d.rglob("groundtruth")), "a stage wrote synthetic truth"
