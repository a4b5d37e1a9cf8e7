"""IoU per class as pure array functions (numpy or torch inputs), NaN where there is no ground truth.

``pred`` and ``target`` are boolean [C, ...] (or [B, C, ...] with ``class_axis=1``); ``mask`` has
the same shape without the class axis and selects the bins that count.
"""

from __future__ import annotations

import numpy as np


def _np(x) -> np.ndarray:
    if hasattr(x, "detach"):
        x = x.detach().cpu().numpy()
    return np.asarray(x)


def iou_counts(pred, target, mask=None, *, class_axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per class (intersection, union, ground-truth count) as int64 arrays [C]."""
    pred = np.moveaxis(_np(pred).astype(bool), class_axis, 0)
    target = np.moveaxis(_np(target).astype(bool), class_axis, 0)
    if pred.shape != target.shape:
        raise ValueError(f"prediction {pred.shape} and target {target.shape} differ in shape")
    c = pred.shape[0]
    p = pred.reshape(c, -1)
    t = target.reshape(c, -1)
    if mask is not None:
        m = _np(mask).astype(bool).reshape(-1)
        if m.shape[0] != p.shape[1]:
            raise ValueError(f"mask has {m.shape[0]} bins but prediction has {p.shape[1]} per class")
        p = p[:, m]
        t = t[:, m]
    inter = np.count_nonzero(p & t, axis=1).astype(np.int64)
    union = np.count_nonzero(p | t, axis=1).astype(np.int64)
    return inter, union, np.count_nonzero(t, axis=1).astype(np.int64)


def iou_from_counts(inter: np.ndarray, union: np.ndarray, gt: np.ndarray) -> np.ndarray:
    """IoU [C] float64 from accumulated counts; NaN for classes without ground truth."""
    inter, union, gt = (np.asarray(v, dtype=np.float64) for v in (inter, union, gt))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(gt > 0, inter / np.maximum(union, 1), np.nan)


def iou_per_class(pred, target, mask=None, *, class_axis: int = 0) -> np.ndarray:
    """IoU [C] of boolean masks; NaN where the target has no positive bin."""
    return iou_from_counts(*iou_counts(pred, target, mask, class_axis=class_axis))


class IoUAccumulator:
    """Sums intersections and unions over scans: dataset IoU = sum(I) / sum(U), per class."""

    def __init__(self, num_classes: int):
        self.inter = np.zeros(num_classes, dtype=np.int64)
        self.union = np.zeros(num_classes, dtype=np.int64)
        self.gt = np.zeros(num_classes, dtype=np.int64)

    def add(self, pred, target, mask=None, *, class_axis: int = 0) -> None:
        i, u, g = iou_counts(pred, target, mask, class_axis=class_axis)
        self.inter += i
        self.union += u
        self.gt += g

    def merge(self, other: IoUAccumulator) -> None:
        self.inter += other.inter
        self.union += other.union
        self.gt += other.gt

    def iou(self) -> np.ndarray:
        return iou_from_counts(self.inter, self.union, self.gt)
