"""Wall segments of a building map: the one structure the map builder writes and localization reads.

All coordinates are in the dataset's metric map frame (UTM easting/northing for Boreas, metres).
A wall is a directed segment ``p0 -> p1`` of a building outline with its unit outward normal
(pointing away from the building's interior). Stored as one ``.npz`` (written atomically).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from pipeline.atomic import atomic_path
from pipeline.errors import DataFormatError

FIELDS = ("p0", "p1", "normal", "building")


@dataclass
class WallMap:
    """[W] wall segments in the map frame.

    p0, p1: [W, 2] float64 end points (m); normal: [W, 2] float64 unit outward normals;
    building: [W] int64 index of the building the wall belongs to; crs: the frame's CRS string.
    """

    p0: np.ndarray
    p1: np.ndarray
    normal: np.ndarray
    building: np.ndarray
    crs: str = "EPSG:32617"
    _tree: object = field(default=None, repr=False, compare=False)
    tree_pad_m: float = field(default=0.0, repr=False, compare=False)  # how far walls lie from their tree's lines

    def __post_init__(self) -> None:
        n = len(self.p0)
        for name, shape in (("p0", (n, 2)), ("p1", (n, 2)), ("normal", (n, 2)), ("building", (n,))):
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"WallMap.{name} has shape {np.shape(getattr(self, name))}, expected {shape}")

    def __len__(self) -> int:
        return len(self.p0)

    @property
    def length_m(self) -> np.ndarray:
        """[W] segment lengths."""
        return np.linalg.norm(self.p1 - self.p0, axis=1)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(min_x, min_y, max_x, max_y) of every wall end point."""
        xy = np.concatenate([self.p0, self.p1])
        return float(xy[:, 0].min()), float(xy[:, 1].min()), float(xy[:, 0].max()), float(xy[:, 1].max())

    def tree(self):
        """A shapely STRtree over the walls as LineStrings (built once, on first use)."""
        if self._tree is None:
            import shapely
            from shapely import STRtree

            self._tree = STRtree(shapely.linestrings(np.stack([self.p0, self.p1], axis=1)))
        return self._tree

    def shifted(self, shift: np.ndarray) -> WallMap:
        """These walls moved by ``shift`` [W, 2] (m, one per wall), sharing this map's tree: a query must reach
        ``tree_pad_m`` (the largest shift) further, and the exact distances use the moved end points."""
        shift = np.asarray(shift, float)
        if shift.shape != self.p0.shape:
            raise ValueError(f"wall shift has shape {shift.shape}, expected {self.p0.shape}")
        pad = float(np.sqrt(np.max(np.sum(shift**2, axis=1)))) if len(shift) else 0.0
        return WallMap(self.p0 + shift, self.p1 + shift, self.normal, self.building, self.crs, _tree=self.tree(),
                       tree_pad_m=self.tree_pad_m + pad)

    def save(self, path: str | Path) -> Path:
        """Write the walls to ``path`` (.npz) atomically."""
        path = Path(path)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, p0=self.p0, p1=self.p1, normal=self.normal, building=self.building,
                         crs=np.array(self.crs))
        return path

    @classmethod
    def load(cls, path: str | Path) -> WallMap:
        """Read walls written by :meth:`save`; raises DataFormatError naming the file and the problem."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                missing = [k for k in (*FIELDS, "crs") if k not in z.files]
                if missing:
                    raise DataFormatError(path, f"wall map lacks arrays {missing}")
                walls = cls(p0=z["p0"].astype(np.float64), p1=z["p1"].astype(np.float64),
                            normal=z["normal"].astype(np.float64), building=z["building"].astype(np.int64),
                            crs=str(z["crs"]))
        except (OSError, ValueError, EOFError) as exc:
            raise DataFormatError(path, f"cannot read wall map ({exc})") from exc
        if len(walls) == 0:
            raise DataFormatError(path, "wall map holds no walls")
        if not (np.isfinite(walls.p0).all() and np.isfinite(walls.p1).all() and np.isfinite(walls.normal).all()):
            raise DataFormatError(path, "wall map holds non-finite coordinates")
        return walls
