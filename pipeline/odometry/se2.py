"""Planar poses (x, y, theta) as float arrays: composition, inverse, 4x4 conversion."""

from __future__ import annotations

import numpy as np


def wrap(theta: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) wrapped to (-pi, pi]."""
    return (
        np.mod(np.asarray(theta) + np.pi, 2 * np.pi) - np.pi if np.ndim(theta) else float((theta + np.pi) % (2 * np.pi) - np.pi)
    )


def rot(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s], [s, c]])


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a ⊕ b: pose b (expressed in frame a) chained after pose a."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    t = a[:2] + rot(a[2]) @ b[:2]
    return np.array([t[0], t[1], wrap(a[2] + b[2])])


def inverse(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, float)
    t = -(rot(a[2]).T @ a[:2])
    return np.array([t[0], t[1], wrap(-a[2])])


def between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pose of b in frame a: inverse(a) ⊕ b."""
    return compose(inverse(a), b)


def to_matrix(a: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform of a planar pose (rotation about z)."""
    T = np.eye(4)
    T[:2, :2] = rot(a[2])
    T[:2, 3] = a[:2]
    return T


def from_matrix(T: np.ndarray) -> np.ndarray:
    """Planar pose (x, y, yaw about z) of a 4x4 transform (roll and pitch ignored)."""
    T = np.asarray(T, float)
    return np.array([T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])])
