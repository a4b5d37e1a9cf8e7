"""SemanticKITTI ``.label`` files: one uint32 per point, lower 16 bits the raw semantic id,
upper 16 bits the instance id. This is how labels from SphereFormer, Cylinder3D or any
model run elsewhere plug into radseg.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.atomic import atomic_path
from pipeline.errors import DataFormatError


def read_label(path: str | Path, num_points: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Read a ``.label`` file; returns (semantic [N] uint16, instance [N] uint16).

    With ``num_points``, a file of another length is an error naming both lengths.
    """
    path = Path(path)
    if not path.exists():
        raise DataFormatError(path, "label file does not exist")
    size = path.stat().st_size
    if size % 4 != 0:
        raise DataFormatError(path, f"size {size} bytes is not a multiple of 4 (uint32 per point)")
    raw = np.fromfile(path, dtype="<u4")
    if num_points is not None and raw.size != num_points:
        raise DataFormatError(path, f"has {raw.size} labels but the scan has {num_points} points")
    return (raw & 0xFFFF).astype(np.uint16), (raw >> 16).astype(np.uint16)


def write_label(path: str | Path, semantic: np.ndarray, instance: np.ndarray | None = None) -> Path:
    """Write semantic (and instance) ids as a SemanticKITTI ``.label`` file (atomically)."""
    sem = np.asarray(semantic).astype(np.uint32)
    if np.any(sem > 0xFFFF):
        raise ValueError("semantic ids must fit in 16 bits")
    inst = np.zeros_like(sem) if instance is None else np.asarray(instance).astype(np.uint32)
    if inst.shape != sem.shape:
        raise ValueError(f"instance shape {inst.shape} != semantic shape {sem.shape}")
    with atomic_path(path) as tmp:
        ((inst << 16) | sem).astype("<u4").tofile(tmp)
    return Path(path)
