"""Odometry trajectories on disk.

- Boreas benchmark (``<sequence>.txt``, what ``pyboreas.eval.odometry`` reads): one row per scan,
  ``t_us`` then the top 3x4 of ``T_sensor_world`` row-major, space separated (pyboreas compares
  them with ``inv(T_enu_sensor)`` of ``applanix/radar_poses.csv``).
- KITTI (for ``evo_traj kitti``): the top 3x4 of ``T_world_sensor`` per row, no time.
- TUM (for ``evo_traj tum``): ``t_s x y z qx qy qz qw`` of ``T_world_sensor``.

Readers and writers take and give ``T_world_sensor`` [N, 4, 4] and ``t_us`` [N] int64.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from pipeline.atomic import write_text_atomic
from pipeline.errors import DataFormatError


def _rows(T: np.ndarray) -> np.ndarray:
    return np.asarray(T, float)[:, :3, :4].reshape(len(T), 12)


def _check(t_us: np.ndarray, T: np.ndarray) -> None:
    if T.ndim != 3 or T.shape[1:] != (4, 4) or len(t_us) != len(T):
        raise ValueError(f"need [N] times and [N, 4, 4] poses, got {np.shape(t_us)} and {T.shape}")


def write_boreas_odometry(path: str | Path, t_us: np.ndarray, T_world_sensor: np.ndarray) -> Path:
    """Write the benchmark file (poses inverted to ``T_sensor_world``)."""
    t_us = np.asarray(t_us, np.int64)
    _check(t_us, T_world_sensor)
    rows = _rows(np.linalg.inv(T_world_sensor))
    out = io.StringIO()
    for t, r in zip(t_us, rows, strict=True):
        out.write(f"{int(t)} " + " ".join(f"{v:.12g}" for v in r) + "\n")
    return write_text_atomic(path, out.getvalue())


def _parse(path: Path, expect_cols: tuple[int, ...]) -> np.ndarray:
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise DataFormatError(path, "file does not exist") from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#")]
    if not lines:
        raise DataFormatError(path, "trajectory file has no rows")
    try:
        data = np.loadtxt(io.StringIO("\n".join(lines)), dtype=np.float64, ndmin=2)
    except ValueError as exc:
        raise DataFormatError(path, f"malformed row: {exc}") from exc
    if data.shape[1] not in expect_cols:
        raise DataFormatError(
            path, f"rows have {data.shape[1]} fields, expected {' or '.join(map(str, expect_cols))}"
        )
    if not np.all(np.isfinite(data)):
        raise DataFormatError(
            path, f"non-finite value on row {int(np.argwhere(~np.isfinite(data))[0, 0]) + 1}"
        )
    return data


def _to_T(rows: np.ndarray) -> np.ndarray:
    T = np.tile(np.eye(4), (len(rows), 1, 1))
    T[:, :3, :4] = rows.reshape(-1, 3, 4)
    return T


def read_boreas_odometry(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """(t_us [N] int64, T_world_sensor [N, 4, 4]) of a benchmark file."""
    path = Path(path)
    data = _parse(path, (13,))
    with open(path) as fh:  # times exactly, not through float64
        t_us = np.array([int(ln.split()[0]) for ln in fh if ln.strip() and not ln.startswith("#")], np.int64)
    if np.any(np.diff(t_us) <= 0):
        raise DataFormatError(path, "times are not strictly increasing")
    return t_us, np.linalg.inv(_to_T(data[:, 1:]))


def write_kitti(path: str | Path, T_world_sensor: np.ndarray) -> Path:
    rows = _rows(T_world_sensor)
    return write_text_atomic(path, "".join(" ".join(f"{v:.12g}" for v in r) + "\n" for r in rows))


def read_kitti(path: str | Path) -> np.ndarray:
    return _to_T(_parse(Path(path), (12,)))


def _quat_from_rot(R: np.ndarray) -> np.ndarray:
    """[N, 4] unit quaternions (x, y, z, w) of rotations [N, 3, 3]."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat()


def write_tum(path: str | Path, t_us: np.ndarray, T_world_sensor: np.ndarray) -> Path:
    t_us = np.asarray(t_us, np.int64)
    _check(t_us, T_world_sensor)
    q = _quat_from_rot(T_world_sensor[:, :3, :3])
    p = T_world_sensor[:, :3, 3]
    out = io.StringIO()
    for t, pi, qi in zip(t_us, p, q, strict=True):
        out.write(f"{t // 1_000_000}.{t % 1_000_000:06d} " + " ".join(f"{v:.9f}" for v in (*pi, *qi)) + "\n")
    return write_text_atomic(path, out.getvalue())


def read_tum(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    from scipy.spatial.transform import Rotation

    data = _parse(Path(path), (8,))
    T = np.tile(np.eye(4), (len(data), 1, 1))
    T[:, :3, :3] = Rotation.from_quat(data[:, 4:8]).as_matrix()
    T[:, :3, 3] = data[:, 1:4]
    return np.round(data[:, 0] * 1e6).astype(np.int64), T
