"""Source taxonomies (what segmenters emit) and their mapping to radseg's four classes.

Source ids:
- ``semantickitti``: raw SemanticKITTI ids (lower 16 bits of a ``.label``), named and collapsed
  to training classes by :mod:`pipeline.io.semantickitti`.
- ``nuscenes``: the nuScenes-lidarseg challenge index, 0 = ignore and 1..16 the classes below.
  Official lidarseg ``.bin`` files hold the 32-class *general* index; :data:`NUSCENES_GENERAL_TO_CHALLENGE`
  converts it.

The user-editable mapping tables (class name -> radseg class name) live in ``params.yaml``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from pipeline.errors import ConfigError
from pipeline.io import semantickitti as skitti

CLASSES: tuple[str, ...] = ("noise", "vehicle", "vegetation", "building")
NOISE, VEHICLE, VEGETATION, BUILDING = range(4)

NUSCENES_NAMES: tuple[str, ...] = (
    "ignore", "barrier", "bicycle", "bus", "car", "construction_vehicle", "motorcycle", "pedestrian",
    "traffic_cone", "trailer", "truck", "driveable_surface", "other_flat", "sidewalk", "terrain",
    "manmade", "vegetation",
)
# nuScenes-lidarseg general (32-class) index -> challenge class name; unlisted -> "ignore"
_NUSCENES_GENERAL: dict[int, str] = {
    2: "pedestrian", 3: "pedestrian", 4: "pedestrian", 6: "pedestrian", 9: "barrier", 12: "traffic_cone",
    14: "bicycle", 15: "bus", 16: "bus", 17: "car", 18: "construction_vehicle", 21: "motorcycle",
    22: "trailer", 23: "truck", 24: "driveable_surface", 25: "other_flat", 26: "sidewalk", 27: "terrain",
    28: "manmade", 30: "vegetation",
}
NUSCENES_GENERAL_TO_CHALLENGE = np.zeros(256, dtype=np.int32)
for _i, _name in _NUSCENES_GENERAL.items():
    NUSCENES_GENERAL_TO_CHALLENGE[_i] = NUSCENES_NAMES.index(_name)

TAXONOMIES: dict[str, tuple[str, ...]] = {
    "semantickitti": skitti.LEARNING_NAMES,
    "nuscenes": NUSCENES_NAMES,
}


def check_table(taxonomy: str, table: Mapping[str, str]) -> None:
    """Raise ValueError unless ``table`` maps every class name of ``taxonomy`` to a radseg class."""
    names = TAXONOMIES[taxonomy]
    missing = [n for n in names if n not in table]
    extra = [n for n in table if n not in names]
    bad = {k: v for k, v in table.items() if v not in CLASSES}
    problems = []
    if missing:
        problems.append(f"missing {missing}")
    if extra:
        problems.append(f"unknown names {extra} (known: {list(names)})")
    if bad:
        problems.append(f"targets {bad} are not one of {list(CLASSES)}")
    if problems:
        raise ValueError(f"{taxonomy} class map: " + "; ".join(problems))


def class_lut(taxonomy: str, table: Mapping[str, str]) -> np.ndarray:
    """[65536] uint8 lookup: source id -> radseg class (0 noise, 1 vehicle, 2 vegetation, 3 building)."""
    if taxonomy not in TAXONOMIES:
        raise ConfigError(f"unknown label taxonomy {taxonomy!r}; known: {', '.join(sorted(TAXONOMIES))}")
    try:
        check_table(taxonomy, table)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    per_name = np.array([CLASSES.index(table[n]) for n in TAXONOMIES[taxonomy]], dtype=np.uint8)
    if taxonomy == "semantickitti":
        return per_name[skitti.raw_to_learning_lut()]
    lut = np.zeros(1 << 16, dtype=np.uint8)  # out-of-range ids are noise, like "ignore"
    lut[: len(per_name)] = per_name
    return lut


def to_classes(source_id: np.ndarray, lut: np.ndarray) -> np.ndarray:
    """Map source ids [N] (any int) to radseg classes [N] uint8 with a :func:`class_lut` table."""
    return lut[np.asarray(source_id, dtype=np.int64) & 0xFFFF]


def _table(groups: dict[str, tuple[str, ...]], names: tuple[str, ...]) -> dict[str, str]:
    table = {n: "noise" for n in names}
    for cls, members in groups.items():
        table.update({m: cls for m in members})
    return table


# SPEC section 1; params.yaml carries the same tables for the user to edit.
DEFAULT_TABLES: dict[str, dict[str, str]] = {
    "semantickitti": _table({
        "vehicle": ("car", "truck", "other-vehicle", "bicycle", "motorcycle"),
        "vegetation": ("vegetation", "trunk"),
        "building": ("building", "fence"),
    }, skitti.LEARNING_NAMES),
    "nuscenes": _table({
        "vehicle": ("car", "bus", "truck", "trailer", "construction_vehicle", "bicycle", "motorcycle"),
        "vegetation": ("vegetation",),
        "building": ("manmade", "barrier"),
    }, NUSCENES_NAMES),
}
