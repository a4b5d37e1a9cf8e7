"""k-strongest filter: exact against a per-row sort, frame conventions, masks."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.io.radar_png import RadarScan
from pipeline.odometry.kstrongest import kstrongest_image, kstrongest_indices, kstrongest_points, min_bin_for


def _reference(p: np.ndarray, k: int, z: float) -> tuple[list[int], list[int]]:
    rows, cols = [], []
    for a in range(p.shape[0]):
        order = sorted(range(p.shape[1]), key=lambda b: (-int(p[a, b]), b))
        for b in sorted(b for b in order[:k] if p[a, b] > z):
            rows.append(a)
            cols.append(b)
    return rows, cols


@pytest.mark.parametrize("seed", range(6))
def test_matches_per_row_sort(seed):
    rng = np.random.default_rng(seed)
    for _ in range(30):
        a, r = int(rng.integers(1, 25)), int(rng.integers(1, 80))
        p = rng.integers(0, int(rng.integers(2, 256)), (a, r)).astype(np.uint8)
        k, z = int(rng.integers(1, 15)), float(rng.integers(0, 200))
        rows, cols = kstrongest_indices(p, k, z)
        ref_r, ref_c = _reference(p, k, z)
        assert rows.tolist() == ref_r and cols.tolist() == ref_c


@pytest.mark.parametrize("z", [-1.0, 0.0, 59.5, 60.0, 200.4, 254.5, 255.0, 300.0])
def test_selection_with_row_counts_matches_the_sort_for_any_threshold_and_min_bin(z):
    """kstrongest_with_counts (one pass over the candidates, uint8 comparison at floor(z)) against the
    per-row sort on the bins from min_bin on, and its counts against a plain count over the whole row."""
    from pipeline.odometry.kstrongest import kstrongest_with_counts

    rng = np.random.default_rng(int(z * 10) % 97)
    for _ in range(25):
        a, r = int(rng.integers(1, 20)), int(rng.integers(1, 70))
        p = rng.integers(0, 256, (a, r)).astype(np.uint8)
        if rng.random() < 0.5:  # coarse values: many ties
            p = (p // 50 * 50).astype(np.uint8)
        k, mb = int(rng.integers(0, 12)), int(rng.integers(0, 6))
        rows, cols, counts = kstrongest_with_counts(p, k, z, mb)
        ref_r, ref_c = _reference(p[:, mb:], k, z) if mb < r else ([], [])
        assert rows.tolist() == ref_r and cols.tolist() == [c + mb for c in ref_c]
        assert counts.tolist() == [int(np.sum(p[i].astype(float) > z)) for i in range(a)]
        i2 = kstrongest_indices(p, k, z, mb)
        assert rows.tolist() == i2[0].tolist() and cols.tolist() == i2[1].tolist()


def test_float_power_uses_argpartition_and_agrees_without_ties():
    rng = np.random.default_rng(7)
    p = rng.random((30, 200)) * 255
    rows, cols = kstrongest_indices(p, 5, 100.0)
    for a in range(30):
        top = np.argsort(-p[a])[:5]
        exp = sorted(b for b in top if p[a, b] > 100)
        assert cols[rows == a].tolist() == exp


def test_points_follow_the_bin_and_azimuth_conventions():
    power = np.zeros((4, 100), np.uint8)
    power[1, 10] = 200  # azimuth row 1
    power[3, 50] = 90
    power[3, 51] = 50  # below z_min
    enc = np.array([0, 1400, 2800, 4200], np.uint16)  # 0, 90, 180, 270 degrees
    scan = RadarScan(
        t_us=1000,
        azimuth_t_us=np.array([900, 950, 1000, 1050]),
        encoder=enc,
        valid=np.ones(4, bool),
        power=power,
        resolution_m=0.5,
    )
    pts = kstrongest_points(scan, k=3, z_min=60)
    assert len(pts) == 2
    np.testing.assert_allclose(pts.xy_m[0], [0.0, 10.5 * 0.5], atol=1e-12)  # 90 deg: +y
    np.testing.assert_allclose(pts.xy_m[1], [0.0, -50.5 * 0.5], atol=1e-12)  # 270 deg: -y
    assert pts.t_us.tolist() == [950, 1050]
    assert pts.intensity.tolist() == [200.0, 90.0]
    # min range drops the near return; a row mask drops a whole azimuth
    assert len(kstrongest_points(scan, 3, 60, min_range_m=6.0)) == 1
    assert len(kstrongest_points(scan, 3, 60, row_mask=np.array([1, 0, 1, 1], bool))) == 1


def test_image_keeps_only_selected_bins_and_min_bin():
    rng = np.random.default_rng(2)
    p = rng.integers(0, 256, (10, 50)).astype(np.uint8)
    img = kstrongest_image(p, 4, 60, min_bin=5)
    assert np.all(img[:, :5] == 0)
    assert np.all(np.count_nonzero(img, axis=1) <= 4)
    nz = img > 0
    assert np.array_equal(img[nz], p[nz])
    assert min_bin_for(2.5, 0.0438) == 57 and min_bin_for(0.0, 0.0438) == 0
