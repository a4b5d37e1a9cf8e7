import numpy as np
import pytest

from pipeline.config import Params
from pipeline.errors import ConfigError, DataFormatError
from pipeline.io import semantickitti as sk
from pipeline.lidar.taxonomy import (
    BUILDING,
    NOISE,
    NUSCENES_GENERAL_TO_CHALLENGE,
    NUSCENES_NAMES,
    VEGETATION,
    VEHICLE,
    class_lut,
    to_classes,
)


def test_label_roundtrip_keeps_semantic_and_instance(tmp_path):
    sem = np.array([10, 252, 50, 70, 0, 99], dtype=np.int32)
    inst = np.array([1, 2, 0, 3, 0, 65535], dtype=np.int32)
    path = sk.write_label(tmp_path / "1.label", sem, inst)
    assert path.stat().st_size == 4 * len(sem)
    raw = np.fromfile(path, dtype="<u4")
    assert np.array_equal(raw & 0xFFFF, sem) and np.array_equal(raw >> 16, inst)
    s, i = sk.read_label(path, len(sem))
    assert np.array_equal(s, sem) and np.array_equal(i, inst)


def test_wrong_length_names_file_and_both_lengths(tmp_path):
    path = sk.write_label(tmp_path / "7.label", np.array([10, 10, 10]))
    with pytest.raises(DataFormatError) as e:
        sk.read_label(path, 5)
    msg = str(e.value)
    assert "7.label" in msg and "3 labels" in msg and "5 points" in msg
    with pytest.raises(DataFormatError, match="does not exist"):
        sk.read_label(tmp_path / "missing.label", 5)


def test_learning_map_collapses_moving_and_rare_classes():
    lut = sk.raw_to_learning_lut()
    names = sk.LEARNING_NAMES
    assert names[lut[252]] == "car" and names[lut[258]] == "truck" and names[lut[257]] == "other-vehicle"
    assert names[lut[60]] == "road" and names[lut[52]] == "unlabeled" and names[lut[1234]] == "unlabeled"
    assert len(sk.TRAIN_NAMES) == 19 and all(n in sk.RAW_IDS for n in sk.TRAIN_NAMES)


def test_semantickitti_table_matches_spec():
    lut = class_lut("semantickitti", Params().label_lidar.class_map.semantickitti)
    want = {10: VEHICLE, 18: VEHICLE, 20: VEHICLE, 11: VEHICLE, 15: VEHICLE, 252: VEHICLE, 70: VEGETATION,
            71: VEGETATION, 50: BUILDING, 51: BUILDING, 30: NOISE, 40: NOISE, 72: NOISE, 80: NOISE, 81: NOISE,
            0: NOISE, 99: NOISE}
    got = to_classes(np.array(list(want)), lut)
    assert got.tolist() == list(want.values())


def test_nuscenes_tables():
    lut = class_lut("nuscenes", Params().label_lidar.class_map.nuscenes)
    idx = {n: i for i, n in enumerate(NUSCENES_NAMES)}
    assert lut[idx["bus"]] == VEHICLE and lut[idx["manmade"]] == BUILDING and lut[idx["barrier"]] == BUILDING
    assert lut[idx["vegetation"]] == VEGETATION and lut[idx["pedestrian"]] == NOISE
    # general index: 17 vehicle.car, 28 static.manmade, 30 static.vegetation, 31 ego -> ignore
    assert [NUSCENES_NAMES[NUSCENES_GENERAL_TO_CHALLENGE[i]] for i in (17, 28, 30, 31, 16)] == \
        ["car", "manmade", "vegetation", "ignore", "bus"]


def test_incomplete_or_bad_table_is_an_error():
    table = dict(Params().label_lidar.class_map.semantickitti)
    del table["car"]
    with pytest.raises(ConfigError, match="missing"):
        class_lut("semantickitti", table)
    with pytest.raises(ValueError, match="not one of"):
        Params.model_validate({"label_lidar": {"class_map": {"nuscenes": {
            **Params().label_lidar.class_map.nuscenes, "car": "automobile"}}}})
    with pytest.raises(ConfigError, match="unknown label taxonomy"):
        class_lut("kitti360", table)
