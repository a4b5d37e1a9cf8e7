"""Swappable LiDAR segmenters, found by name.

A segmenter is built from its params section and called per scan with a :class:`ScanInput`;
it returns one source-taxonomy id per point ([N] int32, in the scan's point order) and says
which taxonomy (``semantickitti`` | ``nuscenes``) its ids belong to. A new segmenter is one
module here with a ``build(cfg)`` function, plus one line in ``REGISTRY``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from pipeline.errors import ConfigError

# name -> module under pipeline.lidar.segmenters (imported only when asked for)
REGISTRY: dict[str, str] = {
    "geometric": "geometric",
    "labels": "labels",
    "torchscript": "torchscript",
    "simulated": "simulated",
}


@dataclass
class ScanInput:
    """One lidar scan as the segmenters see it."""

    points: np.ndarray  # [N, 6] float32 lidar frame: x, y, z, intensity, laser id, time offset (s)
    finite: np.ndarray  # [N] bool, rows with finite x, y, z, intensity
    ground: np.ndarray  # [N] bool, Patchwork++ ground flag
    t_us: int  # file-name time of the scan
    sequence_root: Path  # the sequence folder (for segmenters that read per-scan files)


class Segmenter(Protocol):
    taxonomy: str  # "semantickitti" | "nuscenes"

    def __call__(self, scan: ScanInput) -> np.ndarray:
        """[N] int32 source ids, one per point of ``scan.points``."""
        ...


def registered() -> list[str]:
    return sorted(REGISTRY)


def get_segmenter(name: str, cfg: Any = None) -> Segmenter:
    """Build the segmenter ``name`` from its params section ``cfg``."""
    if name not in REGISTRY:
        raise ConfigError(f"unknown segmenter {name!r}; registered segmenters: {', '.join(registered())}")
    module = importlib.import_module(f"{__name__}.{REGISTRY[name]}")
    return module.build(cfg)
