"""Raw-data manifests (index_raw): they change exactly when their files' content does."""

from __future__ import annotations

import hashlib
import json
import os

import pytest
import yaml

from pipeline.errors import DataFormatError
from pipeline.manifest import sequence_manifests


def _seq(root, radar=b"r0", lidar=b"l0", gt=True):
    (root / "radar").mkdir(parents=True)
    (root / "lidar").mkdir()
    (root / "applanix").mkdir()
    (root / "radar" / "1.png").write_bytes(radar)
    (root / "lidar" / "1.bin").write_bytes(lidar)
    (root / "applanix" / "imu.csv").write_text("t\n1\n")
    if gt:
        (root / "groundtruth" / "lidar").mkdir(parents=True)
        (root / "groundtruth" / "lidar" / "1.bin").write_bytes(b"g")
    return root


def test_manifest_counts_and_reference_digest(tmp_path):
    m = sequence_manifests(_seq(tmp_path / "a"))
    assert m[""]["files"] == 4 and m[""]["bytes"] == 2 + 2 + 4 + 1
    assert m["radar"]["files"] == 1 and m["lidar"]["files"] == 1 and m["groundtruth"]["files"] == 1
    # the digest is MD5 over "path\tsize\tmd5\n" lines, sorted: recomputed here independently
    line = f"radar/1.png\t2\t{hashlib.md5(b'r0').hexdigest()}\n"
    assert m["radar"]["md5"] == hashlib.md5(line.encode()).hexdigest()


def test_same_content_same_manifest_and_changes_stay_in_their_part(tmp_path):
    a = sequence_manifests(_seq(tmp_path / "a"))
    b = sequence_manifests(_seq(tmp_path / "b"))
    os.utime(tmp_path / "b" / "radar" / "1.png", (1, 1))       # a re-write with other times: same manifest
    assert a == sequence_manifests(tmp_path / "b") == b
    c = sequence_manifests(_seq(tmp_path / "c", radar=b"r1"))   # one radar byte differs
    assert c["radar"] != a["radar"] and c[""] != a[""]
    assert c["lidar"] == a["lidar"] and c["groundtruth"] == a["groundtruth"]


def test_real_data_without_groundtruth_and_bad_folders(tmp_path):
    m = sequence_manifests(_seq(tmp_path / "a", gt=False))
    assert m["groundtruth"]["files"] == 0 and m[""]["files"] == 3
    with pytest.raises(DataFormatError, match="does not exist"):
        sequence_manifests(tmp_path / "missing")
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataFormatError, match="holds no file"):
        sequence_manifests(tmp_path / "empty")


def test_index_raw_stage_writes_all_or_nothing(tmp_path, monkeypatch):
    from stages.index_raw import main

    raw = tmp_path / "raw"
    _seq(raw / "s1")
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"data": {"raw_dir": str(raw), "work_dir": str(tmp_path / "work"),
                                               "sequences": ["s1"]}}))
    main(params=params)
    out = tmp_path / "work" / "manifest"
    assert json.loads((out / "s1.json").read_text())["files"] == 4
    assert sorted(p.name for p in (out / "s1").iterdir()) == ["groundtruth.json", "lidar.json", "radar.json"]
    before = (out / "s1" / "radar.json").read_text()
    params.write_text(yaml.safe_dump({"data": {"raw_dir": str(raw), "work_dir": str(tmp_path / "work"),
                                               "sequences": ["s1", "s2"]}}))   # s2 does not exist
    with pytest.raises(SystemExit) as exc:
        main(params=params)
    assert exc.value.code != 0
    assert (out / "s1" / "radar.json").read_text() == before       # the old manifests are untouched
    assert not (out / "s2.json").exists()
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]   # no temporary left behind
