"""Ground removal with Patchwork++ (``pypatchworkpp``), per point, in the raw scan's order."""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np


@dataclass
class GroundConfig:
    """Patchwork++ parameters we expose (names as in ``pypatchworkpp.Parameters``)."""

    sensor_height: float = 1.723
    max_range: float = 80.0
    min_range: float = 2.7
    th_dist: float = 0.125
    uprightness_thr: float = 0.707
    num_iter: int = 3
    enable_RNR: bool = False  # reflected-noise removal needs KITTI-like 0..1 intensities
    enable_RVPF: bool = True
    enable_TGR: bool = True


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence C++ writes to file descriptor 1 (Patchwork++ prints on construction)."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # captured stdout without a real descriptor
        yield
        return
    sys.stdout.flush()
    saved = os.dup(fd)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
        yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)
        os.close(devnull)


class GroundSegmenter:
    """One Patchwork++ instance reused for every scan of a sequence."""

    def __init__(self, cfg: GroundConfig | None = None):
        import pypatchworkpp

        cfg = cfg or GroundConfig()
        params = pypatchworkpp.Parameters()
        for key, value in vars(cfg).items():
            setattr(params, key, value)
        params.verbose = False
        with _quiet_stdout():
            self._pw = pypatchworkpp.patchworkpp(params)

    def __call__(self, points: np.ndarray, finite: np.ndarray | None = None) -> np.ndarray:
        """Ground flags [N] bool for lidar-frame points [N, >=4] (x, y, z, intensity, ...).

        Points where ``finite`` is False are not given to Patchwork++ and are never ground.
        """
        n = points.shape[0]
        ground = np.zeros(n, dtype=bool)
        idx = np.arange(n) if finite is None else np.flatnonzero(finite)
        if idx.size == 0:
            return ground
        xyzi = np.ascontiguousarray(points[idx, :4], dtype=np.float32)
        with _quiet_stdout():
            self._pw.estimateGround(xyzi)
        ground[idx[np.asarray(self._pw.getGroundIndices(), dtype=np.int64)]] = True
        return ground


def finite_mask(points: np.ndarray) -> np.ndarray:
    """[N] bool: rows whose x, y, z and intensity are all finite."""
    return np.all(np.isfinite(points[:, :4]), axis=1)
