"""Point-level IoU of 4-class labels against ground truth."""

from __future__ import annotations

import numpy as np

from pipeline.lidar.taxonomy import CLASSES

OBJECT_CLASSES = (1, 2, 3)  # vehicle, vegetation, building: the classes the radar learns


def confusion(pred: np.ndarray, gt: np.ndarray, num_classes: int = len(CLASSES)) -> np.ndarray:
    """[C, C] int64 counts, rows ground truth, columns prediction."""
    pred = np.asarray(pred, dtype=np.int64)
    gt = np.asarray(gt, dtype=np.int64)
    if pred.shape != gt.shape:
        raise ValueError(f"prediction {pred.shape} and ground truth {gt.shape} differ in shape")
    return np.bincount(gt * num_classes + pred, minlength=num_classes**2).reshape(num_classes, num_classes)


def iou_from_confusion(cm: np.ndarray) -> np.ndarray:
    """[C] float64 IoU per class; NaN where the class is absent from both prediction and truth."""
    tp = np.diag(cm).astype(np.float64)
    union = cm.sum(0) + cm.sum(1) - np.diag(cm)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(union > 0, tp / union, np.nan)


def iou_per_class(pred: np.ndarray, gt: np.ndarray, num_classes: int = len(CLASSES)) -> np.ndarray:
    return iou_from_confusion(confusion(pred, gt, num_classes))


def mean_iou(iou: np.ndarray, classes: tuple[int, ...] = OBJECT_CLASSES) -> float:
    """Mean over ``classes`` of the non-NaN IoUs (NaN if all are NaN)."""
    vals = np.asarray(iou)[list(classes)]
    vals = vals[~np.isnan(vals)]
    return float(vals.mean()) if vals.size else float("nan")


def iou_report(cm: np.ndarray, prefix: str) -> dict[str, float]:
    """Flat metrics ``{prefix}_iou_<class>`` and ``{prefix}_miou`` (over vehicle, vegetation, building)."""
    iou = iou_from_confusion(cm)
    out = {f"{prefix}_iou_{name}": float(iou[c]) for c, name in enumerate(CLASSES)}
    out[f"{prefix}_miou"] = mean_iou(iou)
    return out


def confusion_table(cm: np.ndarray, classes: tuple[str, ...] = CLASSES) -> dict[str, dict[str, int]]:
    """``{truth class: {predicted class: points}}`` of a [C, C] confusion matrix (rows truth)."""
    return {t: {q: int(cm[i, j]) for j, q in enumerate(classes)} for i, t in enumerate(classes)}


def format_confusion(cm: np.ndarray, classes: tuple[str, ...] = CLASSES) -> str:
    """A [C, C] confusion matrix as text: one row per truth class, one column per predicted class,
    each row also as shares of its truth points."""
    w = max(10, *(len(c) + 1 for c in classes))
    corner = "truth \\ pred"
    head = f"{corner:>{w}}" + "".join(f"{c:>{w}}" for c in classes) + f"{'recall':>{w}}"
    rows = [head]
    for i, c in enumerate(classes):
        total = cm[i].sum()
        shares = "".join(f"{(cm[i, j] / total if total else float('nan')):>{w}.3f}" for j in range(len(classes)))
        rows.append(f"{c:>{w}}" + "".join(f"{int(v):>{w}d}" for v in cm[i])
                    + f"{(cm[i, i] / total if total else float('nan')):>{w}.3f}")
        rows.append(f"{'':>{w}}" + shares)
    return "\n".join(rows)
