"""SE(3) exponential, logarithm and pose interpolation, vectorised over leading axes (numpy, float64).

Twists are ``xi = (rho, phi)``: translation part first, rotation vector second, so that
``T = exp(xi)`` has ``R = exp(phi^)`` and ``t = J(phi) rho`` with ``J`` the left Jacobian of SO(3).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def _hat(phi: np.ndarray) -> np.ndarray:
    """[..., 3] -> [..., 3, 3] skew-symmetric matrices."""
    z = np.zeros(phi.shape[:-1])
    x, y, w = phi[..., 0], phi[..., 1], phi[..., 2]
    return np.stack([z, -w, y, w, z, -x, -y, x, z], -1).reshape(*phi.shape[:-1], 3, 3)


def _left_jacobian(phi: np.ndarray) -> np.ndarray:
    """Left Jacobian of SO(3) [..., 3, 3] (Taylor expansion near zero)."""
    th = np.linalg.norm(phi, axis=-1)[..., None, None]
    K = _hat(phi)
    small = th < 1e-6
    ths = np.where(small, 1.0, th)
    a = np.where(small, 0.5 - th**2 / 24.0, (1.0 - np.cos(ths)) / ths**2)
    b = np.where(small, 1.0 / 6.0 - th**2 / 120.0, (ths - np.sin(ths)) / ths**3)
    return np.eye(3) + a * K + b * (K @ K)


def se3_exp(xi: np.ndarray) -> np.ndarray:
    """[..., 6] twists (rho, phi) -> [..., 4, 4] transforms."""
    xi = np.asarray(xi, dtype=np.float64)
    lead = xi.shape[:-1]
    flat = xi.reshape(-1, 6)
    T = np.tile(np.eye(4), (flat.shape[0], 1, 1))
    T[:, :3, :3] = Rotation.from_rotvec(flat[:, 3:]).as_matrix()
    T[:, :3, 3] = np.einsum("nij,nj->ni", _left_jacobian(flat[:, 3:]), flat[:, :3])
    return T.reshape(*lead, 4, 4)


def se3_log(T: np.ndarray) -> np.ndarray:
    """[..., 4, 4] transforms -> [..., 6] twists (rho, phi); rotation angles in [0, pi]."""
    T = np.asarray(T, dtype=np.float64)
    lead = T.shape[:-2]
    flat = T.reshape(-1, 4, 4)
    phi = Rotation.from_matrix(flat[:, :3, :3]).as_rotvec()
    rho = np.linalg.solve(_left_jacobian(phi), flat[:, :3, 3][..., None])[..., 0]
    return np.concatenate([rho, phi], -1).reshape(*lead, 6)


def inverse(T: np.ndarray) -> np.ndarray:
    """Inverse of rigid transforms [..., 4, 4]."""
    T = np.asarray(T, dtype=np.float64)
    out = np.zeros_like(T)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, T[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def interpolate_poses(t_query_us: np.ndarray, t_knots_us: np.ndarray, T_knots: np.ndarray) -> np.ndarray:
    """Poses at ``t_query_us`` [N] by SE(3) interpolation between the bracketing knots [K, 4, 4].

    ``T(t) = T_i exp(alpha log(T_i^-1 T_{i+1}))`` with ``alpha = (t - t_i) / (t_{i+1} - t_i)``.
    Queries outside the knots extrapolate along the first/last segment (constant velocity).
    Returns [N, 4, 4] float64.
    """
    t_knots_us = np.asarray(t_knots_us, dtype=np.int64)
    t_query_us = np.asarray(t_query_us, dtype=np.int64)
    if len(t_knots_us) < 2:
        raise ValueError(f"pose interpolation needs at least 2 poses, got {len(t_knots_us)}")
    i = np.clip(np.searchsorted(t_knots_us, t_query_us, side="right") - 1, 0, len(t_knots_us) - 2)
    t0, t1 = t_knots_us[i], t_knots_us[i + 1]
    alpha = (t_query_us - t0).astype(np.float64) / (t1 - t0).astype(np.float64)
    segs, inv_idx = np.unique(i, return_inverse=True)
    xi = se3_log(inverse(T_knots[segs]) @ T_knots[segs + 1])  # one log per segment used
    return T_knots[i] @ se3_exp(alpha[:, None] * xi[inv_idx])
