import numpy as np
import pytest
from sklearn.metrics import jaccard_score

from pipeline.lidar.metrics import (
    confusion,
    confusion_table,
    format_confusion,
    iou_from_confusion,
    iou_per_class,
    iou_report,
    mean_iou,
)


def test_iou_matches_scikit_learn():
    rng = np.random.default_rng(3)
    gt = rng.integers(0, 4, 5000)
    pred = np.where(rng.random(5000) < 0.7, gt, rng.integers(0, 4, 5000))
    ours = iou_per_class(pred, gt)
    ref = jaccard_score(gt, pred, labels=[0, 1, 2, 3], average=None)
    assert np.allclose(ours, ref)
    assert np.isclose(mean_iou(ours), ref[1:].mean())


def test_absent_class_is_nan_and_skipped_in_mean():
    gt = np.array([0, 1, 1, 3])
    pred = np.array([0, 1, 3, 3])
    iou = iou_per_class(pred, gt)
    assert np.isnan(iou[2]) and np.isclose(iou[1], 0.5) and np.isclose(iou[3], 0.5)
    assert np.isclose(mean_iou(iou), 0.5)
    rep = iou_report(confusion(pred, gt), "raw")
    assert np.isnan(rep["raw_iou_vegetation"]) and np.isclose(rep["raw_miou"], 0.5)
    assert np.isnan(mean_iou(iou_from_confusion(np.zeros((4, 4), int))))


def test_confusion_matrix_by_hand():
    # truth:      noise noise vehicle vehicle vehicle vegetation building building
    # predicted:  noise vehicle vehicle building vehicle building building vegetation
    gt = np.array([0, 0, 1, 1, 1, 2, 3, 3])
    pred = np.array([0, 1, 1, 3, 1, 3, 3, 2])
    expected = np.array([[1, 1, 0, 0],   # rows truth, columns predicted
                         [0, 2, 0, 1],
                         [0, 0, 0, 1],
                         [0, 0, 1, 1]])
    cm = confusion(pred, gt)
    assert cm.dtype == np.int64 and np.array_equal(cm, expected)
    assert confusion_table(cm)["vehicle"] == {"noise": 0, "vehicle": 2, "vegetation": 0, "building": 1}
    assert confusion_table(cm)["building"]["vegetation"] == 1
    # IoU from it by hand: vehicle 2 / (3 + 3 - 2), building 1 / (2 + 3 - 1), vegetation 0 / (1 + 1 - 0)
    assert np.allclose(iou_from_confusion(cm)[1:], [0.5, 0.0, 0.25])
    text = format_confusion(cm).splitlines()
    assert text[0].split()[-5:] == ["noise", "vehicle", "vegetation", "building", "recall"]
    assert text[3].split() == ["vehicle", "0", "2", "0", "1", "0.667"]
    with pytest.raises(ValueError, match="differ in shape"):
        confusion(pred[:3], gt)
