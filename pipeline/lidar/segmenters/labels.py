"""Per-scan label files from disk (e.g. SphereFormer or Cylinder3D run elsewhere).

``<folder>/<scan stem>.label`` (SemanticKITTI, uint32, lower 16 bits the raw id) or
``<folder>/<scan stem>.bin`` (nuScenes lidarseg, uint8 per point), in the scan's point order.
``{sequence}`` in the folder is replaced by the sequence folder's name.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.errors import DataFormatError
from pipeline.io.semantickitti import read_label
from pipeline.lidar.segmenters import ScanInput
from pipeline.lidar.taxonomy import NUSCENES_GENERAL_TO_CHALLENGE


def read_nuscenes_bin(path: Path, num_points: int) -> np.ndarray:
    """[N] int32 ids of a nuScenes lidarseg ``.bin`` (uint8 per point); wrong length is an error."""
    if not path.is_file():
        raise DataFormatError(path, f"label file does not exist (expected {num_points} labels for its scan)")
    ids = np.fromfile(path, dtype=np.uint8)
    if ids.shape[0] != num_points:
        raise DataFormatError(path, f"has {ids.shape[0]} labels but its scan has {num_points} points")
    return ids.astype(np.int32)


class LabelFileSegmenter:
    def __init__(self, folder: str, fmt: str = "semantickitti", nuscenes_index: str = "general32"):
        self.folder = folder
        self.fmt = fmt
        self.nuscenes_index = nuscenes_index
        self.taxonomy = "semantickitti" if fmt == "semantickitti" else "nuscenes"

    def path_for(self, scan: ScanInput) -> Path:
        folder = Path(self.folder.replace("{sequence}", Path(scan.sequence_root).name))
        return folder / f"{scan.t_us}{'.label' if self.fmt == 'semantickitti' else '.bin'}"

    def __call__(self, scan: ScanInput) -> np.ndarray:
        path = self.path_for(scan)
        n = scan.points.shape[0]
        if self.fmt == "semantickitti":
            return read_label(path, n)[0]
        ids = read_nuscenes_bin(path, n)
        if self.nuscenes_index == "general32":
            if ids.size and ids.max() >= 32:
                raise DataFormatError(path, f"id {int(ids.max())} is not a nuScenes general class (0..31)")
            ids = NUSCENES_GENERAL_TO_CHALLENGE[ids]
        elif ids.size and ids.max() > 16:
            raise DataFormatError(path, f"id {int(ids.max())} is not a nuScenes challenge class (0..16)")
        return ids


def build(cfg) -> LabelFileSegmenter:
    return LabelFileSegmenter(cfg.folder, cfg.format, cfg.nuscenes_index)
