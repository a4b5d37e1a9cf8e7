"""The odometry variants of the paper's Table 2: which radar image, and whether the gyro prior is used.

``cfear3`` raw radar; ``imu`` raw radar + gyro; ``<mask>`` and ``<mask>_imu`` for the masked radar of
``segment_radar`` with ``<mask>`` in ``none_removed``, ``vehicle_removed``, ``only_building``.
"""

from __future__ import annotations

from dataclasses import dataclass

MASKS = ("none_removed", "vehicle_removed", "only_building")
ALL_VARIANTS = ("cfear3", "imu", *MASKS, *(f"{m}_imu" for m in MASKS))
LABELS = {
    "cfear3": "CFEAR-3",
    "imu": "IMU",
    "none_removed": "None removed",
    "vehicle_removed": "Vehicle removed",
    "only_building": "Only building",
    "none_removed_imu": "None removed + IMU",
    "vehicle_removed_imu": "Vehicle removed + IMU",
    "only_building_imu": "Only building + IMU",
}


@dataclass(frozen=True)
class Variant:
    name: str
    source: str  # "raw" or one of MASKS
    imu: bool

    @property
    def semantic(self) -> bool:
        return self.source != "raw"

    @property
    def label(self) -> str:
        return LABELS[self.name]


def parse_variant(name: str) -> Variant:
    """The variant called ``name``; ValueError naming the known ones otherwise."""
    if name == "cfear3":
        return Variant(name, "raw", False)
    if name == "imu":
        return Variant(name, "raw", True)
    base, imu = (name[: -len("_imu")], True) if name.endswith("_imu") else (name, False)
    if base in MASKS:
        return Variant(name, base, imu)
    raise ValueError(f"unknown odometry variant {name!r}; known: {', '.join(ALL_VARIANTS)}")
