"""Scan-to-keyframes registration of oriented surface points over a planar pose (x, y, theta).

Each round associates every source surface point with its nearest neighbour in each keyframe
(within a radius, normals within an angle), then runs Levenberg-Marquardt iterations with robust
(IRLS) weights on point-to-line or point-to-distribution residuals, optionally with a prior on
theta. Rounds repeat (re-association) until the pose stops changing or ``max_rounds`` is reached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.odometry.se2 import wrap
from pipeline.odometry.surfels import Surfels


@dataclass
class RegistrationConfig:
    cost: str = "p2l"  # p2l (point to line) | p2d (point to distribution)
    loss: str = "cauchy"  # cauchy | huber | none
    loss_scale: float = 0.1
    radius_m: float = 2.0
    radius_first_m: float = 4.0
    first_rounds: int = 1
    max_normal_angle_deg: float = 30.0
    max_rounds: int = 8
    iterations_per_round: int = 4
    tol_trans_m: float = 1e-3
    tol_rot_rad: float = 1e-4
    prior_sigma_rad: float = 0.005
    p2d_regularisation_m2: float = 0.01
    min_correspondences: int = 10


@dataclass
class Keyframe:
    """Surface points of one keyframe in the odometry world frame, with their k-d tree."""

    surfels: Surfels
    tree: object  # scipy.spatial.cKDTree over surfels.mean_m
    pose: np.ndarray  # (x, y, theta) of the keyframe in the world


def make_keyframe(surfels_world: Surfels, pose: np.ndarray) -> Keyframe:
    from scipy.spatial import cKDTree

    return Keyframe(surfels_world, cKDTree(surfels_world.mean_m), np.asarray(pose, float))


@dataclass
class RegistrationResult:
    pose: np.ndarray  # (x, y, theta) of the source frame in the world
    correspondences: int
    rounds: int
    converged: bool
    cost: float


def robust_weight(e: np.ndarray, loss: str, scale: float) -> np.ndarray:
    """IRLS weight of residual magnitudes ``e`` for the named loss."""
    a = np.abs(e)
    if loss == "cauchy":
        return 1.0 / (1.0 + (a / scale) ** 2)
    if loss == "huber":
        return np.where(a <= scale, 1.0, scale / np.maximum(a, 1e-300))
    if loss == "none":
        return np.ones_like(a)
    raise ValueError(f"unknown robust loss {loss!r} (cauchy | huber | none)")


def robust_cost(e: np.ndarray, loss: str, scale: float) -> np.ndarray:
    a = np.abs(e)
    if loss == "cauchy":
        return 0.5 * scale**2 * np.log1p((a / scale) ** 2)
    if loss == "huber":
        return np.where(a <= scale, 0.5 * a * a, scale * (a - 0.5 * scale))
    return 0.5 * a * a


@dataclass
class _Targets:
    """Every keyframe's surface points concatenated (keyframe order), and where each keyframe's start."""

    mean_m: np.ndarray
    normal: np.ndarray
    cov_m2: np.ndarray
    start: np.ndarray  # [K] index of each keyframe's first point

    @classmethod
    def of(cls, keyframes: list[Keyframe]) -> _Targets:
        sizes = [len(kf.surfels.mean_m) for kf in keyframes]
        cat = lambda xs, shape: np.concatenate(xs) if xs else np.zeros(shape)  # noqa: E731
        return cls(
            cat([kf.surfels.mean_m for kf in keyframes], (0, 2)),
            cat([kf.surfels.normal for kf in keyframes], (0, 2)),
            cat([kf.surfels.cov_m2 for kf in keyframes], (0, 2, 2)),
            np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if sizes else np.zeros(0, np.int64),
        )


def _associate(
    src: Surfels,
    keyframes: list[Keyframe],
    pose: np.ndarray,
    radius: float,
    cos_max: float,
    targets: _Targets | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Source indices and target means, normals, covariances of every accepted pair, keyframe by keyframe.

    Each keyframe's tree is queried on its own (nearest neighbour per keyframe); the gating then runs once
    over all keyframes' answers (``targets``: ``_Targets.of(keyframes)``, built once per registration)."""
    if not keyframes:
        return np.zeros(0, np.int64), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2))
    tg = _Targets.of(keyframes) if targets is None else targets
    c, s = np.cos(pose[2]), np.sin(pose[2])
    R = np.array([[c, -s], [s, c]])
    p_w = src.mean_m @ R.T + pose[:2]
    n_w = src.normal @ R.T
    n = len(p_w)
    d = np.empty((len(keyframes), n))
    j = np.empty((len(keyframes), n), np.int64)
    for k, kf in enumerate(keyframes):
        d[k], j[k] = kf.tree.query(p_w, k=1, distance_upper_bound=radius)
    flat = np.flatnonzero(np.isfinite(d))  # keyframe-major, source order within a keyframe
    idx = flat % n
    jj = j.reshape(-1)[flat] + tg.start[flat // n]
    agree = np.abs(np.sum(n_w[idx] * tg.normal[jj], axis=1)) >= cos_max
    idx, jj = idx[agree], jj[agree]
    return idx, tg.mean_m[jj], tg.normal[jj], tg.cov_m2[jj]


class _Problem:
    """Residuals and normal equations for fixed associations."""

    def __init__(
        self,
        p_src: np.ndarray,
        mu: np.ndarray,
        nt: np.ndarray,
        cov: np.ndarray,
        cfg: RegistrationConfig,
        prior_theta: float | None,
    ):
        self.p, self.mu, self.nt, self.cfg, self.prior = p_src, mu, nt, cfg, prior_theta
        if cfg.cost == "p2d":
            reg = cov + cfg.p2d_regularisation_m2 * np.eye(2)
            info = np.linalg.inv(reg)
            # whitening W with W^T W = info (Cholesky of the information matrix, upper factor)
            self.W = np.transpose(np.linalg.cholesky(info), (0, 2, 1))
        elif cfg.cost != "p2l":
            raise ValueError(f"unknown registration cost {cfg.cost!r} (p2l | p2d)")

    def evaluate(self, pose: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
        """Robust cost at ``pose`` and the IRLS normal equations (H [3, 3], g [3]) there."""
        cfg = self.cfg
        c, s = np.cos(pose[2]), np.sin(pose[2])
        px, py = self.p[:, 0], self.p[:, 1]
        dx = c * px - s * py + pose[0] - self.mu[:, 0]
        dy = s * px + c * py + pose[1] - self.mu[:, 1]
        ax, ay = -s * px - c * py, c * px - s * py  # d q / d theta
        if cfg.cost == "p2l":
            nx, ny = self.nt[:, 0], self.nt[:, 1]
            e = nx * dx + ny * dy
            J = np.stack([nx, ny, nx * ax + ny * ay], 1)  # [M, 3]
            mag = np.abs(e)
            w = robust_weight(mag, cfg.loss, cfg.loss_scale)
            Jw = J * w[:, None]
            H, g = Jw.T @ J, Jw.T @ e
        else:
            W = self.W  # [M, 2, 2]
            e2 = np.stack([W[:, 0, 0] * dx + W[:, 0, 1] * dy, W[:, 1, 0] * dx + W[:, 1, 1] * dy], 1)
            Jr = np.zeros((len(px), 2, 3))
            Jr[:, :, 0], Jr[:, :, 1] = W[:, :, 0], W[:, :, 1]
            Jr[:, :, 2] = W[:, :, 0] * ax[:, None] + W[:, :, 1] * ay[:, None]
            mag = np.hypot(e2[:, 0], e2[:, 1])
            w = robust_weight(mag, cfg.loss, cfg.loss_scale)
            Jf = Jr.reshape(-1, 3)
            wf = np.repeat(w, 2)
            H, g = (Jf * wf[:, None]).T @ Jf, (Jf * wf[:, None]).T @ e2.reshape(-1)
        cost = float(np.sum(robust_cost(mag, cfg.loss, cfg.loss_scale)))
        if self.prior is not None:
            inv_var = 1.0 / cfg.prior_sigma_rad**2
            r = wrap(pose[2] - self.prior)
            cost += 0.5 * inv_var * r * r
            H[2, 2] += inv_var
            g[2] += inv_var * r
        return cost, H, g


def register(
    source: Surfels,
    keyframes: list[Keyframe],
    initial_pose: np.ndarray,
    cfg: RegistrationConfig,
    prior_theta: float | None = None,
    coarse: bool = True,
) -> RegistrationResult:
    """Pose of the ``source`` surface points (their own frame) in the world of the ``keyframes``.

    ``prior_theta`` (world heading, rad) adds a Gaussian prior of ``cfg.prior_sigma_rad`` on theta.
    ``coarse=False`` skips the wide-radius first rounds (for a guess that is already close).
    """
    first_rounds = cfg.first_rounds if coarse else 0
    pose = np.asarray(initial_pose, float).copy()
    cos_max = float(np.cos(np.deg2rad(cfg.max_normal_angle_deg)))
    n_corr, cost, converged, rounds = 0, float("nan"), False, 0
    targets = _Targets.of(keyframes)
    for rnd in range(cfg.max_rounds):
        rounds = rnd + 1
        radius = cfg.radius_first_m if rnd < first_rounds else cfg.radius_m
        si, mu, nt, cov = _associate(source, keyframes, pose, radius, cos_max, targets)
        n_corr = len(si)
        if n_corr < cfg.min_correspondences:
            return RegistrationResult(pose, n_corr, rounds, False, float("nan"))
        prob = _Problem(source.mean_m[si], mu, nt, cov, cfg, prior_theta)
        start = pose.copy()
        cost, H, g = prob.evaluate(pose)
        lam = 1e-4
        for _ in range(cfg.iterations_per_round):
            try:
                delta = -np.linalg.solve(H + lam * np.diag(np.diag(H) + 1e-9), g)
            except np.linalg.LinAlgError:
                break
            cand = pose + delta
            cand[2] = wrap(cand[2])
            c_new, H_new, g_new = prob.evaluate(cand)
            if c_new <= cost:
                pose, cost, H, g, lam = cand, c_new, H_new, g_new, max(lam * 0.3, 1e-7)
                if np.linalg.norm(delta[:2]) < 0.1 * cfg.tol_trans_m and abs(delta[2]) < 0.1 * cfg.tol_rot_rad:
                    break
            else:
                lam *= 10.0
        settled = np.linalg.norm(pose[:2] - start[:2]) < cfg.tol_trans_m and abs(wrap(pose[2] - start[2])) < cfg.tol_rot_rad
        if settled and rnd + 1 >= first_rounds + 1:
            converged = True
            break
    return RegistrationResult(pose, n_corr, rounds, converged, cost)
