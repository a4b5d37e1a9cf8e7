"""Table 5's figures (pipeline.metrics.localization) against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.metrics.localization import mean_of, per_scan_errors, summarize, table5_markdown


def _poses(xy, yaw):
    T = np.tile(np.eye(4), (len(xy), 1, 1))
    c, s = np.cos(yaw), np.sin(yaw)
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, :2, 3] = xy
    return T


def test_errors_of_a_drive_north_with_a_known_offset():
    # truth: 4 scans driving north (heading +90 deg), 10 m apart; estimate: 3 m east and 4 m north of it,
    # plus +1 / -1 m east alternately, 2 deg of yaw too many
    gt_xy = np.array([[0.0, 0.0], [0.0, 10.0], [0.0, 20.0], [0.0, 30.0]])
    wobble = np.array([[1.0, 0], [-1.0, 0], [1.0, 0], [-1.0, 0]])
    est_xy = gt_xy + np.array([3.0, 4.0]) + wobble
    e = per_scan_errors(_poses(est_xy, np.full(4, math.pi / 2 + math.radians(2))), _poses(gt_xy, np.full(4, math.pi / 2)))
    assert e["error_m"] == pytest.approx([math.hypot(4, 4), math.hypot(2, 4)] * 2)
    assert e["longitudinal_m"] == pytest.approx([4.0] * 4)          # along the heading (north)
    assert e["lateral_m"] == pytest.approx([-4.0, -2.0, -4.0, -2.0])  # left of the heading is west: east is negative
    assert np.degrees(e["yaw_rad"]) == pytest.approx([2.0] * 4)
    assert e["distance_m"] == pytest.approx([0, 10, 20, 30])
    r = summarize(e)
    assert r.mean_error_m == pytest.approx((math.hypot(4, 4) + math.hypot(2, 4)) / 2)
    assert r.max_error_m == pytest.approx(math.hypot(4, 4)) and r.end_error_m == pytest.approx(math.hypot(2, 4))
    assert r.lateral_rmse_m == pytest.approx(math.sqrt((16 + 4) / 2)) and r.longitudinal_rmse_m == pytest.approx(4.0)
    assert r.yaw_rmse_deg == pytest.approx(2.0)
    assert r.offset_removed_mean_m == pytest.approx(1.0)  # (3, 4) removed: the +-1 m wobble is left
    assert r.scans == 4


def test_mean_over_drives_and_the_table():
    a = summarize(per_scan_errors(_poses(np.array([[1.0, 0], [1.0, 0]]), np.zeros(2)),
                                  _poses(np.zeros((2, 2)), np.zeros(2))))
    b = summarize(per_scan_errors(_poses(np.array([[0, 3.0], [0, 3.0], [0, 3.0]]), np.zeros(3)),
                                  _poses(np.zeros((3, 2)), np.zeros(3))))
    m = mean_of([a, b])
    assert m.mean_error_m == pytest.approx(2.0) and m.scans == 5   # per-drive mean (1 and 3), scans summed
    assert m.offset_removed_mean_m == pytest.approx(0.0)
    res = {"hong": {"s1": a, "s2": b, "mean": m}, "ours": {"s1": a, "s2": a, "mean": mean_of([a, a])}}
    md = table5_markdown(res, ["hong", "ours"], ["s1", "s2"], "hong")
    assert "| Hong et al. 2023 | 1.00 | 3.00 | 2.00 |  | 3.4–5.4 | 0.00 |" in md
    assert "| ours | 1.00 | 1.00 | **1.00** | -50.0 % |  | 0.00 |" in md
