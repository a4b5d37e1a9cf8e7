"""Boreas formats: exact round trips, and cross-checks against the official devkit (pyboreas)."""

from __future__ import annotations

import numpy as np
import pytest
from pyboreas.utils.radar import load_radar
from pyboreas.utils.utils import get_transform, load_lidar

from pipeline.errors import DataFormatError
from pipeline.io.boreas import (
    read_calib,
    read_imu_csv,
    read_lidar_bin,
    read_poses_csv,
    rot_from_rpy,
    rpy_from_rot,
    write_lidar_bin,
    write_poses_csv,
)
from pipeline.io.radar_png import (
    BOREAS_RESOLUTION_NEW_M,
    BOREAS_RESOLUTION_OLD_M,
    boreas_resolution_m,
    encode_radar_image,
    read_radar_png,
    write_radar_png,
    zero_near_range,
)
from tests.helpers import T0_US, make_poses, make_radar_scan, write_tiny_boreas


def test_radar_png_round_trip_is_exact(tmp_path):
    scan = make_radar_scan(bins=777)
    path = write_radar_png(tmp_path / f"{scan.t_us}.png", scan)
    back = read_radar_png(path)
    assert back.t_us == scan.t_us
    np.testing.assert_array_equal(back.azimuth_t_us, scan.azimuth_t_us)
    np.testing.assert_array_equal(back.encoder, scan.encoder)
    np.testing.assert_array_equal(back.valid, scan.valid)
    np.testing.assert_array_equal(back.power, scan.power)
    assert back.resolution_m == BOREAS_RESOLUTION_NEW_M
    # and the bytes on disk decode to the same image
    np.testing.assert_array_equal(encode_radar_image(back), encode_radar_image(scan))


@pytest.mark.parametrize("t_us,expected", [(1_620_000_000_000_000, BOREAS_RESOLUTION_OLD_M),
                                           (T0_US, BOREAS_RESOLUTION_NEW_M)])
def test_radar_matches_pyboreas_exactly(tmp_path, t_us, expected):
    scan = make_radar_scan(t_us=t_us, bins=600, seed=3)
    path = write_radar_png(tmp_path / f"{t_us}.png", scan)
    ts, az, valid, fft, res = load_radar(str(path))
    ours = read_radar_png(path)
    assert res == expected == ours.resolution_m == boreas_resolution_m(t_us)
    np.testing.assert_array_equal(ts.reshape(-1), ours.azimuth_t_us)
    np.testing.assert_array_equal(az.reshape(-1), ours.azimuth_rad.astype(np.float32))
    np.testing.assert_array_equal(valid.reshape(-1), ours.valid)
    # pyboreas zeroes the first 2.5 m and scales to [0, 1]
    np.testing.assert_array_equal(fft, zero_near_range(ours.power, res).astype(np.float32) / 255.0)


def test_lidar_bin_round_trip_and_pyboreas(tmp_path):
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(5000, 6)).astype(np.float32)
    path = write_lidar_bin(tmp_path / f"{T0_US}.bin", pts)
    np.testing.assert_array_equal(read_lidar_bin(path), pts)
    theirs = load_lidar(str(path))  # float64, time offset made absolute (seconds)
    np.testing.assert_array_equal(theirs[:, :5], pts[:, :5].astype(np.float64))
    np.testing.assert_allclose(theirs[:, 5], pts[:, 5].astype(np.float64) + T0_US * 1e-6)


def test_poses_match_pyboreas_get_transform(tmp_path):
    times = T0_US + np.arange(20) * 250_000
    table = make_poses(times)
    path = write_poses_csv(tmp_path / "radar_poses.csv", table)
    back = read_poses_csv(path)
    np.testing.assert_array_equal(back.t_us, times)
    ours = back.T_enu_sensor()
    with open(path) as f:
        f.readline()
        for i, line in enumerate(f):
            gt = [float(x) for x in line.split(",")]
            np.testing.assert_allclose(ours[i], get_transform(gt), atol=1e-12)
    np.testing.assert_allclose(back.xyz_enu_m, table.xyz_enu_m, atol=1e-6)
    np.testing.assert_allclose(back.rpy_rad, table.rpy_rad, atol=1e-9)


def test_rpy_inverse():
    rng = np.random.default_rng(2)
    r, p, y = rng.uniform(-0.3, 0.3, 50), rng.uniform(-0.3, 0.3, 50), rng.uniform(-np.pi, np.pi, 50)
    r2, p2, y2 = rpy_from_rot(rot_from_rpy(r, p, y))
    np.testing.assert_allclose(np.stack([r2, p2, y2]), np.stack([r, p, y]), atol=1e-12)


def test_sequence_reads_through_registry(tmp_path):
    from pipeline.io.sequence import open_sequence

    root = write_tiny_boreas(tmp_path / "boreas-2024-06-03-10-15")
    seq = open_sequence(root)
    assert seq.dataset == "boreas" and seq.name == root.name
    assert len(seq.radar_times_us) == 4 and len(seq.lidar_times_us) == 6
    assert seq.radar(0).power.shape == (400, 300)
    assert seq.lidar(2).shape == (1000, 6)
    assert len(seq.radar_poses()) == 4 and len(seq.imu()) == 100
    assert seq.T_radar_lidar()[2, 2] == -1.0
    imu = read_imu_csv(root / "applanix" / "imu.csv")
    assert imu.t_us[0] == T0_US and np.all(np.diff(imu.t_us) == 10_000)


# ----------------------------------------------------------------------------- bad input
def test_lidar_bin_with_partial_record_names_file(tmp_path):
    path = tmp_path / f"{T0_US}.bin"
    path.write_bytes(b"\0" * (24 * 10 + 7))
    with pytest.raises(DataFormatError, match=r"not a multiple of the 24-byte record") as e:
        read_lidar_bin(path)
    assert str(path) in str(e.value)


def test_radar_png_too_narrow(tmp_path):
    from PIL import Image

    path = tmp_path / f"{T0_US}.png"
    Image.fromarray(np.zeros((400, 11), np.uint8)).save(path)
    with pytest.raises(DataFormatError, match="11 columns; at least 12"):
        read_radar_png(path)


def test_radar_png_not_8bit(tmp_path):
    from PIL import Image

    path = tmp_path / f"{T0_US}.png"
    Image.fromarray(np.zeros((400, 100), np.uint16)).save(path)
    with pytest.raises(DataFormatError, match="8-bit grayscale"):
        read_radar_png(path)


def test_radar_png_non_monotonic_azimuths(tmp_path):
    scan = make_radar_scan()
    scan.encoder[10], scan.encoder[11] = scan.encoder[11], scan.encoder[10]
    path = write_radar_png(tmp_path / f"{T0_US}.png", scan)
    with pytest.raises(DataFormatError, match="not strictly increasing"):
        read_radar_png(path)


def test_radar_png_corrupt(tmp_path):
    path = tmp_path / f"{T0_US}.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n garbage")
    with pytest.raises(DataFormatError, match="not a readable PNG"):
        read_radar_png(path)


def test_pose_csv_missing_columns(tmp_path):
    path = tmp_path / "radar_poses.csv"
    path.write_text("GPSTime,easting,northing\n1,2,3\n")
    with pytest.raises(DataFormatError, match="missing column.*altitude"):
        read_poses_csv(path)


def test_pose_csv_non_increasing_times(tmp_path):
    table = make_poses(T0_US + np.arange(5) * 250_000)
    table.t_us[3] = table.t_us[2]
    path = write_poses_csv(tmp_path / "radar_poses.csv", table)
    with pytest.raises(DataFormatError, match="not strictly increasing"):
        read_poses_csv(path)


def test_pose_csv_nan(tmp_path):
    table = make_poses(T0_US + np.arange(5) * 250_000)
    table.xyz_enu_m[1, 0] = np.nan
    path = write_poses_csv(tmp_path / "radar_poses.csv", table)
    with pytest.raises(DataFormatError, match="non-finite value on line 3"):
        read_poses_csv(path)


@pytest.mark.parametrize("text,match", [("1 0 0\n0 1 0\n0 0 1\n", r"4x4 matrix, got shape \(3, 3\)"),
                                        ("a b c d\n", "not a numeric matrix"),
                                        ("1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 2\n", "last row")])
def test_calib_not_4x4(tmp_path, text, match):
    path = tmp_path / "T_radar_lidar.txt"
    path.write_text(text)
    with pytest.raises(DataFormatError, match=match):
        read_calib(path)


def test_sequence_without_radar(tmp_path):
    from pipeline.io.sequence import open_sequence

    root = tmp_path / "boreas-2024-06-03-10-15"
    (root / "radar").mkdir(parents=True)
    (root / "lidar").mkdir()
    with pytest.raises(DataFormatError, match="no radar scans"):
        open_sequence(root)
    with pytest.raises(DataFormatError, match="neither a Boreas"):
        open_sequence(tmp_path)


def test_writers_leave_nothing_on_failure(tmp_path):
    with pytest.raises(ValueError):
        write_lidar_bin(tmp_path / "x.bin", np.zeros((5, 4), np.float32))
    assert list(tmp_path.iterdir()) == []
