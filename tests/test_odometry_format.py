"""Trajectory files: Boreas benchmark (read by pyboreas), KITTI and TUM round trips, bad files."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import DataFormatError
from pipeline.io.odometry_format import (
    read_boreas_odometry,
    read_kitti,
    read_tum,
    write_boreas_odometry,
    write_kitti,
    write_tum,
)
from pipeline.metrics.drift import se3_exp


def _poses(n: int = 20) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    T = se3_exp(rng.normal(0, [5, 5, 0.1, 0.01, 0.01, 1.0], (n, 6)))
    return 1_633_082_400_000_000 + np.arange(n, dtype=np.int64) * 250_000, T


def test_boreas_roundtrip_and_pyboreas_reads_the_inverse(tmp_path):
    from pyboreas.utils.odometry import read_traj_file

    t, T = _poses()
    path = write_boreas_odometry(tmp_path / "seq.txt", t, T)
    t2, T2 = read_boreas_odometry(path)
    assert np.array_equal(t2, t)
    np.testing.assert_allclose(T2, T, atol=1e-9)
    poses, times = read_traj_file(str(path))
    assert times == t.tolist()
    np.testing.assert_allclose(np.asarray(poses), np.linalg.inv(T), atol=1e-9)  # T_sensor_world


def test_kitti_and_tum_roundtrip(tmp_path):
    t, T = _poses()
    np.testing.assert_allclose(read_kitti(write_kitti(tmp_path / "a.kitti", T)), T, atol=1e-9)
    t2, T2 = read_tum(write_tum(tmp_path / "a.tum", t, T))
    assert np.array_equal(t2, t)
    np.testing.assert_allclose(T2, T, atol=1e-7)


def test_bad_files_name_the_problem(tmp_path):
    p = tmp_path / "bad.txt"
    p.write_text("1 2 3\n")
    with pytest.raises(DataFormatError, match="13"):
        read_boreas_odometry(p)
    with pytest.raises(DataFormatError, match="does not exist"):
        read_boreas_odometry(tmp_path / "missing.txt")
    t, T = _poses(3)
    write_boreas_odometry(p, t[::-1], T)
    with pytest.raises(DataFormatError, match="increasing"):
        read_boreas_odometry(p)
