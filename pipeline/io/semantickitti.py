"""SemanticKITTI ``.label`` files and the SemanticKITTI taxonomy (raw ids, names, learning map).

A ``.label`` file holds one little-endian uint32 per point of the matching scan, in the scan's
point order: the lower 16 bits are the *raw* semantic id, the upper 16 bits an instance id.
Raw ids (e.g. 252 "moving-car") collapse to the 19 training classes (plus "unlabeled") through
the learning map below; every other module goes through this one for SemanticKITTI ids.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.atomic import atomic_path
from pipeline.errors import DataFormatError

# raw id -> raw name
RAW_NAMES: dict[int, str] = {
    0: "unlabeled", 1: "outlier", 10: "car", 11: "bicycle", 13: "bus", 15: "motorcycle",
    16: "on-rails", 18: "truck", 20: "other-vehicle", 30: "person", 31: "bicyclist",
    32: "motorcyclist", 40: "road", 44: "parking", 48: "sidewalk", 49: "other-ground",
    50: "building", 51: "fence", 52: "other-structure", 60: "lane-marking", 70: "vegetation",
    71: "trunk", 72: "terrain", 80: "pole", 81: "traffic-sign", 99: "other-object",
    252: "moving-car", 253: "moving-bicyclist", 254: "moving-person", 255: "moving-motorcyclist",
    256: "moving-on-rails", 257: "moving-bus", 258: "moving-truck", 259: "moving-other-vehicle",
}
RAW_IDS: dict[str, int] = {name: i for i, name in RAW_NAMES.items()}

# The 19 training classes in learning-id order (learning id = index + 1; 0 is "unlabeled").
TRAIN_NAMES: tuple[str, ...] = (
    "car", "bicycle", "motorcycle", "truck", "other-vehicle", "person", "bicyclist", "motorcyclist",
    "road", "parking", "sidewalk", "other-ground", "building", "fence", "vegetation", "trunk",
    "terrain", "pole", "traffic-sign",
)
LEARNING_NAMES: tuple[str, ...] = ("unlabeled", *TRAIN_NAMES)

# raw name -> training-class name, for raw names that are not themselves training classes
_COLLAPSE: dict[str, str] = {
    "outlier": "unlabeled", "bus": "other-vehicle", "on-rails": "other-vehicle",
    "other-structure": "unlabeled", "lane-marking": "road", "other-object": "unlabeled",
    "moving-car": "car", "moving-bicyclist": "bicyclist", "moving-person": "person",
    "moving-motorcyclist": "motorcyclist", "moving-on-rails": "other-vehicle",
    "moving-bus": "other-vehicle", "moving-truck": "truck", "moving-other-vehicle": "other-vehicle",
}


def learning_name(raw_id: int) -> str:
    """The training-class name (or "unlabeled") of a raw SemanticKITTI id; unknown ids are unlabeled."""
    name = RAW_NAMES.get(int(raw_id), "unlabeled")
    return _COLLAPSE.get(name, name)


def raw_to_learning_lut() -> np.ndarray:
    """[65536] int32 lookup: raw id (lower 16 bits) -> learning id (0 unlabeled, 1..19)."""
    lut = np.zeros(1 << 16, dtype=np.int32)
    for raw_id in RAW_NAMES:
        lut[raw_id] = LEARNING_NAMES.index(learning_name(raw_id))
    return lut


def read_label(path: str | Path, num_points: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read a ``.label`` file as (semantic raw id [N] uint16, instance id [N] uint16).

    With ``num_points``, a file of another length is a DataFormatError naming both lengths.
    """
    path = Path(path)
    if not path.is_file():
        raise DataFormatError(path, "label file does not exist" + (
            f" (expected {num_points} labels for its scan)" if num_points is not None else ""))
    size = path.stat().st_size
    if size % 4 != 0:
        raise DataFormatError(path, f"size {size} bytes is not a multiple of 4 (uint32 per point)")
    raw = np.fromfile(path, dtype="<u4")
    if num_points is not None and raw.shape[0] != num_points:
        raise DataFormatError(path, f"has {raw.shape[0]} labels but the scan has {num_points} points")
    return (raw & 0xFFFF).astype(np.uint16), (raw >> 16).astype(np.uint16)


def write_label(path: str | Path, semantic: np.ndarray, instance: np.ndarray | None = None) -> Path:
    """Write raw semantic ids (and optional instance ids) as a ``.label`` file (atomically)."""
    sem = np.asarray(semantic, dtype=np.int64)
    inst = np.zeros_like(sem) if instance is None else np.asarray(instance, dtype=np.int64)
    if sem.ndim != 1 or inst.shape != sem.shape:
        raise ValueError(f"semantic {sem.shape} and instance {inst.shape} must be equal-length 1-D arrays")
    if sem.size and (sem.min() < 0 or sem.max() > 0xFFFF or inst.min() < 0 or inst.max() > 0xFFFF):
        raise ValueError("semantic and instance ids must fit in 16 bits")
    packed = ((inst << 16) | sem).astype("<u4")
    with atomic_path(path) as tmp:
        packed.tofile(tmp)
    return Path(path)
