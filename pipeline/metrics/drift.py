"""KITTI odometry drift: relative-pose errors over path segments of 100 ... 800 m.

A segment starts every ``step`` frames (10 for lidar, 4 for radar) and ends at the first frame
whose ground-truth path length from the start exceeds the segment length. Its error is
``E = inv(pred_rel) @ gt_rel`` with ``rel = inv(T_w_first) @ T_w_last`` (poses ``T_world_sensor``);
translational error ``|t(E)| / length`` and rotational ``angle(E) / length``. In 2-D mode (radar),
``E`` is projected to the plane in se(3) (its z, roll and pitch components zeroed), as the Boreas
devkit does. Per sequence the errors are averaged over all segments; over sequences this module
gives both the mean of the per-sequence figures (what pyboreas reports) and the pooled mean of all
segments (what the KITTI devkit reports).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

KITTI_LENGTHS_M = (100, 200, 300, 400, 500, 600, 700, 800)


def _skew(v: np.ndarray) -> np.ndarray:
    z = np.zeros(v.shape[:-1])
    return np.stack(
        [
            np.stack([z, -v[..., 2], v[..., 1]], -1),
            np.stack([v[..., 2], z, -v[..., 0]], -1),
            np.stack([-v[..., 1], v[..., 0], z], -1),
        ],
        -2,
    )


def so3_log(R: np.ndarray) -> np.ndarray:
    """[..., 3] axis-angle of rotations [..., 3, 3] (angles below pi)."""
    cos = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    ang = np.arccos(cos)
    w = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    sin = np.sin(ang)
    small = ang < 1e-8
    scale = np.where(small, 0.5, ang / (2.0 * np.where(small, 1.0, sin)))
    return w * scale[..., None]


def _left_jacobian(phi: np.ndarray) -> np.ndarray:
    ang = np.linalg.norm(phi, axis=-1)
    small = ang < 1e-8
    a = np.where(small, 1.0, ang)
    A = np.where(small, 0.5, (1 - np.cos(a)) / a**2)
    B = np.where(small, 1.0 / 6.0, (a - np.sin(a)) / a**3)
    K = _skew(phi)
    return np.eye(3) + A[..., None, None] * K + B[..., None, None] * (K @ K)


def se3_log(T: np.ndarray) -> np.ndarray:
    """[..., 6] (rho, phi) with ``T = exp([rho, phi]^)``."""
    phi = so3_log(T[..., :3, :3])
    rho = np.linalg.solve(_left_jacobian(phi), T[..., :3, 3][..., None])[..., 0]
    return np.concatenate([rho, phi], -1)


def se3_exp(xi: np.ndarray) -> np.ndarray:
    """[..., 4, 4] of (rho, phi) [..., 6]."""
    rho, phi = xi[..., :3], xi[..., 3:]
    ang = np.linalg.norm(phi, axis=-1)
    small = ang < 1e-8
    a = np.where(small, 1.0, ang)
    K = _skew(phi)
    S = np.where(small, 1.0, np.sin(a) / a)[..., None, None]
    C = np.where(small, 0.5, (1 - np.cos(a)) / a**2)[..., None, None]
    R = np.eye(3) + S * K + C * (K @ K)
    T = np.zeros((*xi.shape[:-1], 4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = (_left_jacobian(phi) @ rho[..., None])[..., 0]
    T[..., 3, 3] = 1.0
    return T


def planar(T: np.ndarray) -> np.ndarray:
    """Projection of transforms to the plane in se(3): z, roll and pitch components zeroed."""
    xi = se3_log(T)
    xi[..., 2:5] = 0.0
    return se3_exp(xi)


def path_length_m(T_world_sensor: np.ndarray) -> np.ndarray:
    """[N] cumulative distance travelled (3-D) along poses [N, 4, 4]."""
    p = T_world_sensor[:, :3, 3]
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])


@dataclass
class Segments:
    """Every evaluated segment: ``first`` frame, ``length_m``, errors per metre (``t_err`` m/m,
    ``r_err`` rad/m)."""

    first: np.ndarray
    length_m: np.ndarray
    t_err: np.ndarray
    r_err: np.ndarray

    def __len__(self) -> int:
        return int(self.first.shape[0])


@dataclass
class Drift:
    """Drift of one sequence (or of a pool): means over its segments."""

    trans_pct: float
    rot_deg_per_100m: float
    segments: int
    per_length: dict[int, tuple[float, float]] = field(default_factory=dict)  # length -> (pct, deg/100 m)


def segment_errors(
    T_gt: np.ndarray,
    T_pred: np.ndarray,
    *,
    step: int = 4,
    planar_2d: bool = True,
    lengths_m: tuple[int, ...] = KITTI_LENGTHS_M,
) -> Segments:
    """Segment errors of predicted poses against ground truth, both [N, 4, 4] ``T_world_sensor``
    at the same times (the two worlds need not coincide)."""
    T_gt, T_pred = np.asarray(T_gt, float), np.asarray(T_pred, float)
    if T_gt.shape != T_pred.shape or T_gt.ndim != 3 or T_gt.shape[1:] != (4, 4):
        raise ValueError(f"ground truth {T_gt.shape} and prediction {T_pred.shape} must both be [N, 4, 4]")
    dist = path_length_m(T_gt)
    n = len(dist)
    first = np.arange(0, n, step)
    F, L = np.meshgrid(first, np.asarray(lengths_m, float), indexing="ij")
    last = np.searchsorted(dist, dist[F] + L, side="right")  # first frame with dist > start + length
    ok = last < n
    f, l_m, last = F[ok], L[ok], last[ok]
    if len(f) == 0:
        return Segments(np.zeros(0, np.int64), np.zeros(0), np.zeros(0), np.zeros(0))
    inv = np.linalg.inv
    gt_rel = inv(T_gt[f]) @ T_gt[last]
    pred_rel = inv(T_pred[f]) @ T_pred[last]
    E = inv(pred_rel) @ gt_rel
    if planar_2d:
        E = planar(E)
    r = np.arccos(np.clip(0.5 * (np.trace(E[:, :3, :3], axis1=1, axis2=2) - 1.0), -1.0, 1.0))
    t = np.linalg.norm(E[:, :3, 3], axis=1)
    return Segments(f.astype(np.int64), l_m, t / l_m, r / l_m)


def summarize(seg: Segments) -> Drift:
    """Mean translational (%) and rotational (deg / 100 m) drift over the segments (NaN if none)."""
    if len(seg) == 0:
        return Drift(float("nan"), float("nan"), 0)
    per = {}
    for length in np.unique(seg.length_m):
        sel = seg.length_m == length
        per[int(length)] = (
            float(100 * seg.t_err[sel].mean()),
            float(np.rad2deg(seg.r_err[sel].mean()) * 100),
        )
    return Drift(float(100 * seg.t_err.mean()), float(np.rad2deg(seg.r_err.mean()) * 100), len(seg), per)


def kitti_drift(T_gt: np.ndarray, T_pred: np.ndarray, *, step: int = 4, planar_2d: bool = True) -> Drift:
    """Drift of one sequence (see :func:`segment_errors`)."""
    return summarize(segment_errors(T_gt, T_pred, step=step, planar_2d=planar_2d))


def mean_over_sequences(per_sequence: list[Drift]) -> Drift:
    """Mean of the per-sequence figures (pyboreas' convention: every sequence weighs the same)."""
    if not per_sequence:
        return Drift(float("nan"), float("nan"), 0)
    return Drift(
        float(np.mean([d.trans_pct for d in per_sequence])),
        float(np.mean([d.rot_deg_per_100m for d in per_sequence])),
        sum(d.segments for d in per_sequence),
    )


def pooled(segments: list[Segments]) -> Drift:
    """Mean over all segments of all sequences (the KITTI devkit's convention)."""
    cat = [
        np.concatenate([getattr(s, a) for s in segments]) if segments else np.zeros(0)
        for a in ("first", "length_m", "t_err", "r_err")
    ]
    return summarize(Segments(*cat))


def planar_ground_truth(rpy_rad: np.ndarray, xyz_m: np.ndarray) -> np.ndarray:
    """[N, 4, 4] ground-truth ``T_world_sensor`` for 2-D evaluation, as pyboreas reads radar poses in
    radar mode: heading kept, roll and pitch rounded to multiples of pi, altitude dropped."""
    from pipeline.io.boreas import rot_from_rpy

    rpy = np.asarray(rpy_rad, float)
    T = np.tile(np.eye(4), (len(rpy), 1, 1))
    T[:, :3, :3] = rot_from_rpy(
        np.round(rpy[:, 0] / np.pi) * np.pi, np.round(rpy[:, 1] / np.pi) * np.pi, rpy[:, 2]
    )
    T[:, :2, 3] = np.asarray(xyz_m, float)[:, :2]
    return T
