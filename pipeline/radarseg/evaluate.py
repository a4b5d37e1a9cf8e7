"""IoU of radar segmentation per sequence: (a) vs rendered LiDAR labels inside the supervision mask
(the paper's Table 1 metric) and (b) vs synthetic radar ground truth over the whole range, split
inside / beyond LiDAR range; plus the LiDAR labels themselves vs the ground truth."""

from __future__ import annotations

import numpy as np

from pipeline.radarseg import CLASSES
from pipeline.radarseg.bev import PolarGrid, unpool_range
from pipeline.radarseg.metrics import IoUAccumulator, iou_counts

GT_BITS = (1, 2, 4)  # groundtruth/radar bitmask: vehicle, vegetation, building


def gt_channels(bitmask: np.ndarray) -> np.ndarray:
    """[A, R] uint8 bitmask -> [3, A, R] bool channels (vehicle, vegetation, building)."""
    return np.stack([(bitmask & b) > 0 for b in GT_BITS])


class SequenceEvaluation:
    """Accumulates the IoU counts of one sequence scan by scan."""

    KINDS = ("lidar", "gt_inside", "gt_beyond", "gt_all", "labels_vs_gt")

    def __init__(self):
        self.acc = {k: IoUAccumulator(len(CLASSES)) for k in self.KINDS}
        self.has_gt = False

    def add(
        self,
        prob_u8: np.ndarray,
        labels: np.ndarray,
        mask: np.ndarray,
        grid: PolarGrid,
        threshold: float,
        gt_bitmask: np.ndarray | None = None,
    ) -> None:
        """One scan: ``prob_u8`` [3, A, R'], ``labels`` [3, A, R'], ``mask`` [A, R'] (pooled); gt [A, R] raw."""
        pred = prob_u8 >= threshold * 255.0
        self.acc["lidar"].add(pred, labels.astype(bool), mask)
        if gt_bitmask is None:
            return
        self.has_gt = True
        R = gt_bitmask.shape[1]
        gt = gt_channels(gt_bitmask)
        pred_raw = unpool_range(pred, grid.range_pool, R)
        # bins whose centre lies inside LiDAR range form a prefix of the range axis: split by slicing
        n_in = int(np.count_nonzero((np.arange(R) + 0.5) * grid.resolution_m < grid.max_range_m))
        inside = iou_counts(pred_raw[..., :n_in], gt[..., :n_in])
        beyond = iou_counts(pred_raw[..., n_in:], gt[..., n_in:])
        self.acc["gt_inside"].add_counts(*inside)
        self.acc["gt_beyond"].add_counts(*beyond)
        # inside and beyond are disjoint and cover every bin: the whole range's counts are their sum
        self.acc["gt_all"].add_counts(*(a + b for a, b in zip(inside, beyond, strict=True)))
        self.acc["labels_vs_gt"].add(
            unpool_range(labels.astype(bool), grid.range_pool, R),
            gt,
            unpool_range(mask.astype(bool), grid.range_pool, R),
        )

    def merge(self, other: SequenceEvaluation) -> None:
        for k in self.KINDS:
            self.acc[k].merge(other.acc[k])
        self.has_gt |= other.has_gt

    def metrics(self, prefix: str = "") -> dict[str, float | None]:
        """Flat ``{prefix}{kind}_iou_{class}`` dict; None where undefined (no ground truth)."""
        out: dict[str, float | None] = {}
        kinds = self.KINDS if self.has_gt else ("lidar",)
        for k in kinds:
            for c, v in zip(CLASSES, self.acc[k].iou(), strict=True):
                out[f"{prefix}{k}_iou_{c}"] = None if np.isnan(v) else round(float(v), 4)
        return out


def overlay(power: np.ndarray, pred: np.ndarray, labels: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """[3A, R', 3] uint8 picture: radar power, prediction, LiDAR labels (red vehicle, green vegetation,
    blue building) stacked top to bottom; unsupervised label bins are dimmed grey."""
    gray = np.repeat(power[..., None], 3, axis=2)

    def colour(ch: np.ndarray) -> np.ndarray:
        return (np.moveaxis(ch.astype(bool), 0, -1) * 255).astype(np.uint8)

    lab = colour(labels)
    lab[~mask.astype(bool)] = np.maximum(lab[~mask.astype(bool)], 40)
    return np.concatenate([gray, colour(pred), lab], axis=0)
