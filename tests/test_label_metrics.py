import numpy as np
from sklearn.metrics import jaccard_score

from pipeline.lidar.metrics import confusion, iou_from_confusion, iou_per_class, iou_report, mean_iou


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
