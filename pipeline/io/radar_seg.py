"""Reader of the masked radar written by ``segment_radar`` (``data/work/radar_seg/<seq>.zarr``).

Layout: ``t_us`` [S] int64 scan times; ``masked/<variant>`` [S, A, R] uint8 radar power with the
removed bins zeroed, at the raw radar resolution, for ``<variant>`` in ``none_removed``,
``vehicle_removed``, ``only_building``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.errors import DataFormatError
from pipeline.store import open_store


class MaskedRadar:
    """Masked power of one variant, looked up by scan time."""

    def __init__(self, path: str | Path, variant: str):
        self.path = Path(path)
        g = open_store(self.path)
        if "t_us" not in g:
            raise DataFormatError(self.path, "has no 't_us' array (scan times)")
        key = f"masked/{variant}"
        try:
            self.array = g[key]
        except KeyError:
            raise DataFormatError(
                self.path,
                f"has no '{key}' array; segment_radar writes masked/<variant> "
                "for none_removed, vehicle_removed, only_building",
            ) from None
        self.t_us = np.asarray(g["t_us"][:], np.int64)
        if self.array.ndim != 3 or self.array.shape[0] != len(self.t_us) or self.array.dtype != np.uint8:
            raise DataFormatError(
                self.path / key,
                f"must be [S={len(self.t_us)}, A, R] uint8, got {self.array.shape} {self.array.dtype}",
            )
        self._index = {int(t): i for i, t in enumerate(self.t_us)}

    def power(self, t_us: int, shape: tuple[int, int] | None = None) -> np.ndarray:
        """[A, R] uint8 masked power of the scan stamped ``t_us`` (optionally checked against ``shape``)."""
        i = self._index.get(int(t_us))
        if i is None:
            raise DataFormatError(
                self.path, f"has no scan at t_us={int(t_us)} (it holds {len(self.t_us)} scans)"
            )
        p = np.asarray(self.array[i])
        if shape is not None and p.shape != tuple(shape):
            raise DataFormatError(
                self.path, f"scan {int(t_us)} is {p.shape}, the raw radar scan is {tuple(shape)}"
            )
        return p
