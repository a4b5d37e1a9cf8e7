"""Boreas on-disk formats other than radar PNGs (see ``radar_png``).

- ``lidar/<t_us>.bin``: float32 records of x, y, z, intensity, laser id, time offset (s,
  relative to the file-name time), in the lidar frame.
- ``applanix/<sensor>_poses.csv``: pose of the sensor in ENU, one row per sensor time (µs).
- ``applanix/imu.csv``: angular rates and accelerations (GPSTime in seconds).
- ``calib/T_*.txt``: 4x4 homogeneous transforms.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.atomic import atomic_path
from pipeline.errors import DataFormatError

LIDAR_FIELDS = ("x", "y", "z", "intensity", "laser_id", "time_offset_s")
POSE_COLUMNS = (
    "GPSTime", "easting", "northing", "altitude", "vel_east", "vel_north", "vel_up",
    "roll", "pitch", "heading", "angvel_z", "angvel_y", "angvel_x",
)
IMU_COLUMNS = ("GPSTime", "angvel_z", "angvel_y", "angvel_x", "accelz", "accely", "accelx")


# ----------------------------------------------------------------------------- lidar
def read_lidar_bin(path: str | Path, dim: int = 6) -> np.ndarray:
    """Read a lidar scan as an [N, dim] float32 array (Boreas: dim 6)."""
    path = Path(path)
    try:
        raw = np.fromfile(path, dtype="<f4")
    except FileNotFoundError:
        raise DataFormatError(path, "file does not exist") from None
    if raw.size % dim != 0 or path.stat().st_size % (4 * dim) != 0:
        raise DataFormatError(
            path, f"size {path.stat().st_size} bytes is not a multiple of the {4 * dim}-byte record "
            f"({dim} float32 fields); the file is truncated or not a {dim}-field scan"
        )
    return raw.reshape(-1, dim)


def write_lidar_bin(path: str | Path, points: np.ndarray) -> Path:
    """Write an [N, 6] array as float32 records (atomically)."""
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != len(LIDAR_FIELDS):
        raise ValueError(f"lidar points must be [N, {len(LIDAR_FIELDS)}], got {pts.shape}")
    with atomic_path(path) as tmp:
        np.ascontiguousarray(pts, dtype="<f4").tofile(tmp)
    return Path(path)


# ----------------------------------------------------------------------------- poses
def rot_from_rpy(roll: np.ndarray, pitch: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """C_enu_sensor [..., 3, 3] from Applanix roll, pitch, heading, as the Boreas devkit reads them.

    pyboreas builds C = R1(roll) R2(pitch) R3(heading) from the elementary frame rotations
    R1(a) = [[1,0,0],[0,c,s],[0,-s,c]], R2(a) = [[c,0,-s],[0,1,0],[s,0,c]],
    R3(a) = [[c,s,0],[-s,c,0],[0,0,1]]; we follow it exactly.
    """
    r, p, y = (np.asarray(v, dtype=np.float64) for v in (roll, pitch, heading))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    one, zero = np.ones_like(r), np.zeros_like(r)
    r1 = np.stack([one, zero, zero, zero, cr, sr, zero, -sr, cr], -1).reshape(*r.shape, 3, 3)
    r2 = np.stack([cp, zero, -sp, zero, one, zero, sp, zero, cp], -1).reshape(*r.shape, 3, 3)
    r3 = np.stack([cy, sy, zero, -sy, cy, zero, zero, zero, one], -1).reshape(*r.shape, 3, 3)
    return r1 @ r2 @ r3


def rpy_from_rot(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`rot_from_rpy` (pitch in (-pi/2, pi/2))."""
    c = np.asarray(c, dtype=np.float64)
    # C = R1 R2 R3 => C[0,2] = -sin(p), C[1,2] = sin(r) cos(p), C[2,2] = cos(r) cos(p),
    # C[0,0] = cos(p) cos(y), C[0,1] = cos(p) sin(y)
    pitch = -np.arcsin(np.clip(c[..., 0, 2], -1.0, 1.0))
    roll = np.arctan2(c[..., 1, 2], c[..., 2, 2])
    heading = np.arctan2(c[..., 0, 1], c[..., 0, 0])
    return roll, pitch, heading


@dataclass
class PoseTable:
    """Rows of an ``applanix/*_poses.csv``: one pose of the sensor in ENU per time."""

    t_us: np.ndarray  # [T] int64
    xyz_enu_m: np.ndarray  # [T, 3] easting, northing, altitude
    vel_enu_mps: np.ndarray  # [T, 3]
    rpy_rad: np.ndarray  # [T, 3] roll, pitch, heading
    angvel_sensor_rps: np.ndarray  # [T, 3] angvel_x, angvel_y, angvel_z in the sensor frame

    def __len__(self) -> int:
        return int(self.t_us.shape[0])

    def T_enu_sensor(self) -> np.ndarray:
        """[T, 4, 4] sensor poses in ENU, as pyboreas' ``get_transform`` builds them."""
        T = np.tile(np.eye(4), (len(self), 1, 1))
        T[:, :3, :3] = rot_from_rpy(self.rpy_rad[:, 0], self.rpy_rad[:, 1], self.rpy_rad[:, 2])
        T[:, :3, 3] = self.xyz_enu_m
        return T


def _read_csv_columns(path: Path, expected: tuple[str, ...]) -> tuple[list[str], np.ndarray]:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise DataFormatError(path, "file does not exist") from None
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise DataFormatError(path, "file is empty (no header)")
    header = [h.strip() for h in lines[0].split(",")]
    missing = [c for c in expected if c not in header]
    if missing:
        raise DataFormatError(path, f"missing column(s) {', '.join(missing)}; header is {','.join(header)}")
    if len(lines) < 2:
        raise DataFormatError(path, "has a header but no rows")
    try:
        data = np.loadtxt(io.StringIO("\n".join(lines[1:])), delimiter=",", dtype=np.float64, ndmin=2)
    except ValueError as exc:
        raise DataFormatError(path, f"malformed row: {exc}") from exc
    if data.shape[1] != len(header):
        raise DataFormatError(path, f"rows have {data.shape[1]} fields but the header has {len(header)}")
    if not np.all(np.isfinite(data)):
        row = int(np.argwhere(~np.isfinite(data))[0, 0]) + 2
        raise DataFormatError(path, f"non-finite value on line {row}")
    return header, data


def _check_increasing(path: Path, t: np.ndarray) -> None:
    d = np.diff(t)
    if np.any(d <= 0):
        i = int(np.argmax(d <= 0))
        raise DataFormatError(path, f"times are not strictly increasing (line {i + 2}: {t[i]} -> line {i + 3}: {t[i + 1]})")


def read_poses_csv(path: str | Path) -> PoseTable:
    """Read ``applanix/<sensor>_poses.csv`` (GPSTime in µs)."""
    path = Path(path)
    header, data = _read_csv_columns(path, POSE_COLUMNS)
    col = {name: data[:, header.index(name)] for name in POSE_COLUMNS}
    t_us = np.round(col["GPSTime"]).astype(np.int64)
    _check_increasing(path, t_us)
    return PoseTable(
        t_us=t_us,
        xyz_enu_m=np.stack([col["easting"], col["northing"], col["altitude"]], 1),
        vel_enu_mps=np.stack([col["vel_east"], col["vel_north"], col["vel_up"]], 1),
        rpy_rad=np.stack([col["roll"], col["pitch"], col["heading"]], 1),
        angvel_sensor_rps=np.stack([col["angvel_x"], col["angvel_y"], col["angvel_z"]], 1),
    )


def write_poses_csv(path: str | Path, poses: PoseTable) -> Path:
    """Write a pose table with the Boreas header (GPSTime as integer µs)."""
    out = io.StringIO()
    out.write(",".join(POSE_COLUMNS) + "\n")
    for i in range(len(poses)):
        x, y, z = poses.xyz_enu_m[i]
        ve, vn, vu = poses.vel_enu_mps[i]
        r, p, h = poses.rpy_rad[i]
        wx, wy, wz = poses.angvel_sensor_rps[i]
        out.write(f"{int(poses.t_us[i])},{x:.6f},{y:.6f},{z:.6f},{ve:.6f},{vn:.6f},{vu:.6f},"
                  f"{r:.9f},{p:.9f},{h:.9f},{wz:.9f},{wy:.9f},{wx:.9f}\n")
    with atomic_path(path) as tmp:
        tmp.write_text(out.getvalue())
    return Path(path)


# ----------------------------------------------------------------------------- imu
@dataclass
class ImuTable:
    """``applanix/imu.csv``: body angular rates (rad/s) and accelerations (m/s^2)."""

    t_us: np.ndarray  # [T] int64
    angvel_rps: np.ndarray  # [T, 3] x, y, z
    accel_mps2: np.ndarray  # [T, 3] x, y, z

    def __len__(self) -> int:
        return int(self.t_us.shape[0])


def read_imu_csv(path: str | Path) -> ImuTable:
    """Read ``applanix/imu.csv``. GPSTime is in seconds (Boreas); values above 1e12 are taken as µs."""
    path = Path(path)
    header, data = _read_csv_columns(path, IMU_COLUMNS)
    col = {name: data[:, header.index(name)] for name in IMU_COLUMNS}
    t = col["GPSTime"]
    t_us = np.round(t if np.median(t) > 1e12 else t * 1e6).astype(np.int64)
    _check_increasing(path, t_us)
    return ImuTable(
        t_us=t_us,
        angvel_rps=np.stack([col["angvel_x"], col["angvel_y"], col["angvel_z"]], 1),
        accel_mps2=np.stack([col["accelx"], col["accely"], col["accelz"]], 1),
    )


def write_imu_csv(path: str | Path, imu: ImuTable) -> Path:
    """Write ``imu.csv`` with the Boreas header and GPSTime in seconds (6 decimals)."""
    out = io.StringIO()
    out.write(",".join(IMU_COLUMNS) + "\n")
    for i in range(len(imu)):
        wx, wy, wz = imu.angvel_rps[i]
        ax, ay, az = imu.accel_mps2[i]
        t = int(imu.t_us[i])
        out.write(f"{t // 1_000_000}.{t % 1_000_000:06d},{wz:.9f},{wy:.9f},{wx:.9f},{az:.9f},{ay:.9f},{ax:.9f}\n")
    with atomic_path(path) as tmp:
        tmp.write_text(out.getvalue())
    return Path(path)


# ----------------------------------------------------------------------------- calib
def read_calib(path: str | Path) -> np.ndarray:
    """Read a 4x4 homogeneous transform from a whitespace-separated text file."""
    path = Path(path)
    try:
        T = np.loadtxt(path, dtype=np.float64, ndmin=2)
    except FileNotFoundError:
        raise DataFormatError(path, "file does not exist") from None
    except ValueError as exc:
        raise DataFormatError(path, f"not a numeric matrix ({exc})") from exc
    if T.shape != (4, 4):
        raise DataFormatError(path, f"calibration must be a 4x4 matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise DataFormatError(path, "calibration contains non-finite values")
    if not np.allclose(T[3], [0, 0, 0, 1]):
        raise DataFormatError(path, f"last row must be 0 0 0 1, got {T[3].tolist()}")
    R = T[:3, :3]
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-4):
        raise DataFormatError(path, "rotation block is not orthonormal")
    return T


def write_calib(path: str | Path, T: np.ndarray) -> Path:
    """Write a 4x4 transform as text (atomically)."""
    T = np.asarray(T, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"calibration must be 4x4, got {T.shape}")
    with atomic_path(path) as tmp:
        np.savetxt(tmp, T, fmt="%.12f")
    return Path(path)
