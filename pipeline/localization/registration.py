"""Point-to-wall registration: association with the map's walls and a robust 3-DoF Gauss-Newton.

Points and normals are in the map frame (UTM metres) already placed with the predicted pose; the
registration finds the small correction ``delta = (dx, dy, dtheta)``, a rotation about the vehicle
position ``centre`` followed by a translation, that brings them onto their walls:
``p' = R(dtheta) (p - centre) + centre + (dx, dy)``. The residual of a point is its signed distance
to the wall's line along the wall's normal. The Hessian ``J^T W J`` gives the covariance; its
directions weaker than ``min_eigen_ratio`` of the strongest (one wall direction seen only) are
unobservable and left uncorrected.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.config.localization import RegistrationParams
from pipeline.localization.walls import WallMap
from pipeline.odometry import se2


@dataclass
class Association:
    """``point`` [K] indices into the points, ``wall`` [K] wall indices, ``distance_m`` [K] unsigned."""

    point: np.ndarray
    wall: np.ndarray
    distance_m: np.ndarray

    def __len__(self) -> int:
        return len(self.point)


def candidate_pairs(walls: WallMap, xy: np.ndarray, normal: np.ndarray, cfg: RegistrationParams):
    """Every (point, wall) pair within ``max_distance_m`` whose projection lies on the segment and whose
    normals agree within ``max_normal_angle_rad``: (point [K], wall [K], distance [K])."""
    import shapely

    if len(xy) == 0:
        e = np.zeros(0, np.int64)
        return e, e, np.zeros(0)
    pi, wi = walls.tree().query(shapely.points(xy), predicate="dwithin", distance=cfg.max_distance_m + walls.tree_pad_m)
    if len(pi) == 0:
        e = np.zeros(0, np.int64)
        return e, e, np.zeros(0)
    p0, p1, n = walls.p0[wi], walls.p1[wi], walls.normal[wi]
    d = p1 - p0
    t = np.sum((xy[pi] - p0) * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-12)
    dist = np.abs(np.sum((xy[pi] - p0) * n, axis=1))
    cos = np.sum(normal[pi] * n, axis=1)
    ok = (t >= 0) & (t <= 1) & (dist <= cfg.max_distance_m) & (cos >= np.cos(cfg.max_normal_angle_rad))
    return pi[ok].astype(np.int64), wi[ok].astype(np.int64), dist[ok]


def nearest_per_point(pi: np.ndarray, wi: np.ndarray, score: np.ndarray) -> np.ndarray:
    """Indices into the pairs: for each point the pair of lowest ``score``."""
    if len(pi) == 0:
        return np.zeros(0, np.int64)
    order = np.lexsort((score, pi))
    first = np.ones(len(order), bool)
    first[1:] = pi[order][1:] != pi[order][:-1]
    return order[first]


def associate(walls: WallMap, xy: np.ndarray, normal: np.ndarray, cfg: RegistrationParams) -> Association:
    """Each point's nearest admissible wall (see :func:`candidate_pairs`)."""
    pi, wi, dist = candidate_pairs(walls, xy, normal, cfg)
    k = nearest_per_point(pi, wi, dist)
    return Association(pi[k], wi[k], dist[k])


def robust_weights(r: np.ndarray, loss: str, scale: float) -> np.ndarray:
    """IRLS weights of residuals ``r`` for the Huber or Cauchy loss of scale ``scale``."""
    a = np.abs(r) / scale
    if loss == "huber":
        return np.where(a <= 1.0, 1.0, 1.0 / np.maximum(a, 1e-12))
    return 1.0 / (1.0 + a**2)


def building_weights(building: np.ndarray, wn: np.ndarray, r: np.ndarray, w: np.ndarray, scale: float) -> np.ndarray:
    """[K] Cauchy weights per building, of the shift ``o`` of its outline that best fits its points' residuals
    ``r`` (weights ``w``, wall normals ``wn``): ``o`` minimises ``sum w (r - n . o)^2`` (where a building shows one
    wall direction only, along it); each point gets ``1 / (1 + (|o| / scale)^2)`` of its building."""
    ids, inv = np.unique(building, return_inverse=True)
    N = np.zeros((len(ids), 2, 2))
    g = np.zeros((len(ids), 2))
    np.add.at(N, inv, w[:, None, None] * wn[:, :, None] * wn[:, None, :])
    np.add.at(g, inv, (w * r)[:, None] * wn)
    tr = np.trace(N, axis1=1, axis2=2)
    N = N + (1e-3 * tr + 1e-12)[:, None, None] * np.eye(2)  # a building of one wall direction: no shift along it
    o = np.linalg.solve(N, g[:, :, None])[:, :, 0]
    return (1.0 / (1.0 + np.sum(o * o, axis=1) / scale**2))[inv]


def robust_cost(r: np.ndarray, loss: str, scale: float) -> np.ndarray:
    """The Huber or Cauchy loss of residuals ``r`` at ``scale`` (the loss whose IRLS weights ``robust_weights`` gives)."""
    a = np.abs(r) / scale
    if loss == "huber":
        return scale**2 * np.where(a <= 1.0, 0.5 * a**2, a - 0.5)
    return 0.5 * scale**2 * np.log1p(a**2)


def apply_delta(xy: np.ndarray, centre: np.ndarray, delta: np.ndarray) -> np.ndarray:
    c, s = np.cos(delta[2]), np.sin(delta[2])
    d = xy - centre
    return np.column_stack([c * d[:, 0] - s * d[:, 1], s * d[:, 0] + c * d[:, 1]]) + centre + delta[:2]


def _jacobian(p: np.ndarray, centre: np.ndarray, wn: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """[K, 3] derivative of each point's wall residual by (dx, dy, dtheta) at ``delta``."""
    arm = p - centre
    c, s = np.cos(delta[2]), np.sin(delta[2])
    dq = np.column_stack([-s * arm[:, 0] - c * arm[:, 1], c * arm[:, 0] - s * arm[:, 1]])
    return np.column_stack([wn[:, 0], wn[:, 1], np.sum(wn * dq, axis=1)])


@dataclass
class RegistrationResult:
    """``delta`` (dx, dy, dtheta) to apply about ``centre``; ``cov`` [3, 3] its covariance (unobservable
    directions get ``UNOBSERVED`` variance); ``observable`` how many directions were; ``buildings`` the
    buildings whose walls the final association used, ``sensitivity`` [B, 3, 2] how ``delta`` moves per metre
    of each one's outline shift (:func:`building_sensitivity`)."""

    ok: bool
    delta: np.ndarray = field(default_factory=lambda: np.zeros(3))
    cov: np.ndarray = field(default_factory=lambda: np.eye(3) * 1e6)
    observable: int = 0
    associations: int = 0
    rmse_m: float = float("nan")
    normal_dyaw_rad: float = 0.0  # median rotation from the points' normals (after delta) to their walls' normals
    normal_dyaw_se_rad: float = float("inf")  # its standard error: 1.4826 MAD / sqrt(associations)
    cost: float = float("inf")  # the loss at the result: associated points' robust loss, every other point at the gate's
    association: Association | None = None
    reason: str = ""
    buildings: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    sensitivity: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 2)))


UNOBSERVED = 1e6


def _observable_eig(H: np.ndarray, min_ratio: float, scale: np.ndarray):
    """Eigen-decomposition of ``H`` in ``scale``-normalised coordinates (metres, and radians times the rms lever
    arm, so the eigen ratio is unit-free): (eigenvalues, eigenvectors, which directions are observable)."""
    S = np.diag(scale)
    w, V = np.linalg.eigh(S @ H @ S)
    return w, V, w > min_ratio * max(w.max(), 1e-12)


def _from_eig(V: np.ndarray, d: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """The matrix with eigenvectors ``V`` and eigenvalues ``d`` in normalised coordinates, back in ``scale``'s units."""
    S = np.diag(scale)
    return S @ (V * d) @ V.T @ S


def _pseudo_inverse(w: np.ndarray, V: np.ndarray, keep: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Inverse on the observable directions of a decomposition by :func:`_observable_eig`; zero elsewhere."""
    return _from_eig(V, np.where(keep, 1.0 / np.where(keep, w, 1.0), 0.0), scale)


def _observable_inverse(H: np.ndarray, min_ratio: float, scale: np.ndarray) -> np.ndarray:
    """Inverse of ``H`` restricted to its observable directions (:func:`_observable_eig`); zero elsewhere."""
    return _pseudo_inverse(*_observable_eig(H, min_ratio, scale), scale)


def _solve(H: np.ndarray, g: np.ndarray, min_ratio: float, scale: np.ndarray) -> np.ndarray:
    """Gauss-Newton step restricted to the observable directions of ``H``."""
    return -_observable_inverse(H, min_ratio, scale) @ g


def building_sensitivity(
    building: np.ndarray, J: np.ndarray, wn: np.ndarray, w: np.ndarray, Hp: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """How the registration's result moves when one building's outline moves: (buildings [B], A [B, 3, 2]).

    A point on wall normal ``n`` of a building shifted by ``o`` has its residual lowered by ``n . o``, so the
    Gauss-Newton solution ``-Hp J^T W r`` moves by ``A_b o`` with ``A_b = Hp sum_i w_i J_i n_i^T`` over the
    building's points (linearised at the final pose). Summed over every building this is ``[I2; 0]`` where
    the fit is fully observable: the whole map shifted moves the result by the same shift.
    """
    ids, inv = np.unique(building, return_inverse=True)
    M = (w[:, None, None] * J[:, :, None]) * wn[:, None, :]  # [K, 3, 2]
    S = np.zeros((len(ids), 3, 2))
    np.add.at(S, inv, M)
    return ids, np.einsum("ij,bjk->bik", Hp, S)


def round_gates(cfg: RegistrationParams) -> list[float]:
    """The association radius of each round: ``max_distance_m`` in every round, or, with ``coarse_distance_m``
    above it, from ``coarse_distance_m`` in the first round shrinking linearly to ``max_distance_m`` in the last
    (the final association, its covariance and its cost are the fine gate's)."""
    fine, coarse, n = cfg.max_distance_m, cfg.coarse_distance_m, cfg.rounds
    if coarse <= fine or n == 1:
        return [fine] * n
    return [coarse + (fine - coarse) * i / (n - 1) for i in range(n - 1)] + [fine]


def register(
    walls: WallMap,
    xy: np.ndarray,
    normal: np.ndarray,
    centre: np.ndarray,
    cfg: RegistrationParams,
    weights: np.ndarray | None = None,
    associate_fn=None,
) -> RegistrationResult:
    """Align points ``xy`` [N, 2] with normals ``normal`` [N, 2] (map frame) to ``walls``.

    ``weights`` [N] multiply the robust weights (continuity weighting); ``associate_fn(xy, normal, cfg)``
    replaces the plain nearest-wall association (it returns an ``Association`` and per-association
    weights; ``cfg`` is the round's parameters, with the round's gate). Re-associates every round, Gauss-Newton
    steps with IRLS weights within a round; with ``coarse_distance_m`` the rounds' gates shrink to
    ``max_distance_m`` (:func:`round_gates`).
    """
    n_pts = len(xy)
    base_w = np.ones(n_pts) if weights is None else np.asarray(weights, float)
    delta = np.zeros(3)
    lever = max(float(np.sqrt(np.mean(np.sum((xy - centre) ** 2, axis=1)))), 1.0) if n_pts else 1.0
    # lever: the rms point distance, which makes a radian of rotation comparable to a metre of shift
    scale = np.array([1.0, 1.0, 1.0 / lever])
    last = None
    H = np.zeros((3, 3))

    def point_weights(r, a, aw, wn):  # the loss's weights at residuals r, the same in the steps and at the end
        w = robust_weights(r, cfg.loss, cfg.loss_scale_m) * base_w[a.point] * aw
        if cfg.building_loss_scale_m > 0:
            w = w * building_weights(walls.building[a.wall], wn, r, w, cfg.building_loss_scale_m)
        return w

    for gate in round_gates(cfg):
        rcfg = cfg if gate == cfg.max_distance_m else cfg.model_copy(update={"max_distance_m": gate})
        cur = apply_delta(xy, centre, delta)
        nrm = normal @ se2.rot(delta[2]).T  # rotated normals
        if associate_fn is None:
            a = associate(walls, cur, nrm, rcfg)
            aw = np.ones(len(a))
        else:
            a, aw = associate_fn(cur, nrm, rcfg)
        if len(a) < cfg.min_associations:
            return RegistrationResult(False, associations=len(a), association=a, reason="too few associations")
        last = (a, aw)
        wn = walls.normal[a.wall]
        w0 = walls.p0[a.wall]
        p = xy[a.point]
        for _ in range(cfg.iterations):
            q = apply_delta(p, centre, delta)
            r = np.sum((q - w0) * wn, axis=1)
            J = _jacobian(p, centre, wn, delta)
            w = point_weights(r, a, aw, wn)
            H = (J * w[:, None]).T @ J
            g = (J * w[:, None]).T @ r
            step = _solve(H, g, cfg.min_eigen_ratio, scale)
            delta = delta + step
            if np.abs(step[:2]).max() < 1e-4 and abs(step[2]) < 1e-5:
                break
    a, aw = last
    p = xy[a.point]
    q = apply_delta(p, centre, delta)
    wn = walls.normal[a.wall]
    r = np.sum((q - walls.p0[a.wall]) * wn, axis=1)
    w = point_weights(r, a, aw, wn)
    # one decomposition of the final Hessian gives the sensitivities' inverse and the covariance: point noise
    # through the Hessian of the weighted problem, unobservable directions huge
    ev, V, keep = _observable_eig(H, cfg.min_eigen_ratio, scale)
    Hp = _pseudo_inverse(ev, V, keep, scale)
    ids, sens = building_sensitivity(walls.building[a.wall], _jacobian(p, centre, wn, delta), wn, w, Hp)
    cov = _from_eig(V, np.where(keep, cfg.point_sigma_m**2 / np.where(keep, ev, 1.0), UNOBSERVED), scale)
    # the heading the walls' directions give, apart from where they stand: a map's misplaced outline is moved,
    # not turned (offsets, roof traces), so its normals keep their direction where its position misleads
    sn = normal[a.point] @ se2.rot(delta[2]).T
    ang = np.arctan2(sn[:, 0] * wn[:, 1] - sn[:, 1] * wn[:, 0], np.sum(sn * wn, axis=1))
    med = float(np.median(ang))
    se = 1.4826 * float(np.median(np.abs(ang - med))) / np.sqrt(len(ang))
    return RegistrationResult(
        True,
        delta=delta,
        cov=cov,
        observable=int(keep.sum()),
        associations=len(a),
        rmse_m=float(np.sqrt(np.sum(w * r**2) / max(np.sum(w), 1e-12))),
        cost=float(np.sum(robust_cost(r, cfg.loss, cfg.loss_scale_m))
                   + (n_pts - len(a)) * float(robust_cost(np.asarray(cfg.max_distance_m), cfg.loss, cfg.loss_scale_m))),
        normal_dyaw_rad=med,
        normal_dyaw_se_rad=se,
        association=a,
        buildings=ids,
        sensitivity=sens,
    )
