"""Synthetic ground truth files (``<seq>/groundtruth/``), evaluation only.

- ``lidar/<t_us>.label``: SemanticKITTI format (``pipeline.io.semantickitti``), raw id + object id.
- ``radar/<t_us>.png``: uint8 [azimuth, range bin] bitmask, 1 vehicle, 2 vegetation, 4 building.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from PIL import Image

from pipeline.atomic import atomic_path
from pipeline.errors import DataFormatError

RADAR_BITS = {"vehicle": 1, "vegetation": 2, "building": 4}


def write_radar_mask_png(path: str | Path, mask: np.ndarray, *, compress_level: int = 6) -> Path:
    """Write a [A, R] uint8 class bitmask as an 8-bit PNG (atomically)."""
    mask = np.asarray(mask)
    if mask.dtype != np.uint8 or mask.ndim != 2:
        raise ValueError(f"radar mask must be 2-D uint8, got {mask.dtype} {mask.shape}")
    buf = io.BytesIO()
    Image.fromarray(mask).save(buf, format="PNG", compress_level=compress_level)
    with atomic_path(path) as tmp:
        tmp.write_bytes(buf.getvalue())
    return Path(path)


def read_radar_mask_png(path: str | Path) -> np.ndarray:
    """[A, R] uint8 bitmask (1 vehicle, 2 vegetation, 4 building)."""
    path = Path(path)
    try:
        with Image.open(path) as im:
            if im.mode != "L":
                raise DataFormatError(path, f"radar mask must be 8-bit grayscale, got mode {im.mode!r}")
            return np.asarray(im).copy()
    except FileNotFoundError:
        raise DataFormatError(path, "file does not exist") from None
