"""An EKF on SE(2) in the map frame: predict with odometry increments, correct with registrations.

State ``x = (easting, northing, yaw)`` of the vehicle plane frame (x forward, y left, z up; see
``features``), covariance ``P``. Process noise ``Q`` is given per ``q_period_s`` in the vehicle frame
(longitudinal, lateral, yaw) and scales with the time step.

With ``offset_init_sigma_m`` > 0 the state also holds the map's translation offset ``b`` (easting,
northing; our addition, not Radar-OSM's): a registration then measures ``x + b``, the pose at which the
scan fits the map, while ``x`` stays the pose in the frame of the first (INS) pose. ``b`` starts at zero
with that sigma and walks ``q_offset_m2`` per ``q_period_s``. Since the filter starts at the true first pose
and the odometry drifts slowly, the first registrations mostly teach it the map's offset; later, only the
sum ``x + b`` is observed, and the two share each correction by their uncertainties. With sigma 0 the state
is the pose alone, the EKF of Radar-OSM.

With ``building_sigma_m`` > 0 each building the registrations use also gets a state (our addition): its
outline's own shift ``d_k`` (easting, northing) beyond ``b``, prior zero with that sigma, constant while it
stays in the state. A registration then measures ``x + b + sum_k A_k d_k``, with ``A_k`` [3, 2] the
registration's sensitivity to that building's outline (``registration.building_sensitivity``). A map's error
is a property of each building, the same in every scan that sees it: as states, a building seen in twenty
scans can move the pose by one building's worth of evidence, not twenty. A building unused for
``building_memory_scans`` scans is marginalised out (its rows and columns dropped); with
``building_store`` its marginal is kept and comes back as the building's prior when a registration uses it
again (the correlations with the pose are lost, so the returning building counts a little more than it should;
memory in the state without that loss grows the state with every building the drive passes).

With ``heading_bias_sigma_rad_m`` > 0 the state also holds the odometry's heading-rate bias ``beta`` (rad per
metre driven; our addition, after the offset): the filter moves by the odometry's yaw increment less
``beta * distance``, and ``beta`` walks ``q_heading_bias`` per ``q_period_s``. With ``q_distance_m`` > 0 the
pose's process noise is per that many metres driven instead of per ``q_period_s``. Both are off by default.
"""

from __future__ import annotations

import numpy as np

from pipeline.config.localization import FilterParams
from pipeline.odometry import se2


class PoseEkf:
    def __init__(self, x0: np.ndarray, cfg: FilterParams):
        self.cfg = cfg
        self.offset_state = cfg.offset_init_sigma_m > 0
        self.bias_state = cfg.heading_bias_sigma_rad_m > 0
        n = 3 + 2 * self.offset_state + self.bias_state
        self.ib = n - 1 if self.bias_state else None  # index of the heading-rate bias
        self.s = np.zeros(n)
        self.s[:3] = np.asarray(x0, float)
        sig = ([cfg.init_sigma_m, cfg.init_sigma_m, cfg.init_sigma_rad] + [cfg.offset_init_sigma_m] * (2 * self.offset_state)
               + [cfg.heading_bias_sigma_rad_m] * self.bias_state)
        self.P = np.diag(np.square(sig))
        self.H = np.eye(3, n)  # a registration measures the map pose: the pose, plus the offset where it is a state
        if self.offset_state:
            self.H[0, 3] = self.H[1, 4] = 1.0
        self.base = n  # pose (and offset) states; building states follow, two each, in ``buildings`` order
        self.buildings: list[int] = []
        self.slot: dict[int, int] = {}  # building id -> index of its first state

    def add_buildings(self, ids, priors: dict | None = None) -> None:
        """Give each building of ``ids`` not yet in the state a zero shift with prior ``building_sigma_m``, or
        the (mean [2], covariance [2, 2]) that ``priors`` holds for it (a shift learnt before, see ``marginal``)."""
        new = list(dict.fromkeys(int(b) for b in ids if int(b) not in self.slot))
        if not new:
            return
        n, k = len(self.s), 2 * len(new)
        self.s = np.concatenate([self.s, np.zeros(k)])
        P = np.zeros((n + k, n + k))
        P[:n, :n] = self.P
        P[n:, n:] = np.eye(k) * self.cfg.building_sigma_m**2
        for i, b in enumerate(new):
            if priors and b in priors:
                j = n + 2 * i
                mean, cov = priors[b]
                self.s[j:j + 2], P[j:j + 2, j:j + 2] = mean, cov
        self.P = P
        self.buildings += new
        self._reindex()

    def drop_buildings(self, ids) -> None:
        """Marginalise the buildings ``ids`` out of the state (a Gaussian's marginal: drop rows and columns)."""
        gone = {int(b) for b in ids} & set(self.slot)
        if not gone:
            return
        keep = np.ones(len(self.s), bool)
        for b in gone:
            keep[self.slot[b]:self.slot[b] + 2] = False
        self.s, self.P = self.s[keep], self.P[np.ix_(keep, keep)]
        self.buildings = [b for b in self.buildings if b not in gone]
        self._reindex()

    def _reindex(self) -> None:
        self.slot = {b: self.base + 2 * i for i, b in enumerate(self.buildings)}

    def marginal(self, b: int) -> tuple[np.ndarray, np.ndarray]:
        """(mean [2], covariance [2, 2]) of building ``b``'s shift in the state: its marginal, which
        ``drop_buildings`` keeps of it; its correlations with the pose and the other states are lost there."""
        k = self.slot[int(b)]
        return self.s[k:k + 2].copy(), self.P[k:k + 2, k:k + 2].copy()

    def building_shift(self, b: int) -> np.ndarray:
        """The estimated shift of building ``b``'s outline beyond the map offset (zero when not a state)."""
        k = self.slot.get(int(b))
        return np.zeros(2) if k is None else self.s[k:k + 2].copy()

    @property
    def x(self) -> np.ndarray:
        """The pose (easting, northing, yaw) in the frame of the first pose."""
        return self.s[:3]

    @property
    def offset(self) -> np.ndarray:
        """The map's estimated translation offset (easting, northing); zero without an offset state."""
        return self.s[3:5] if self.offset_state else np.zeros(2)

    @property
    def map_pose(self) -> np.ndarray:
        """The pose at which a scan fits the map: ``x`` moved by the map's offset."""
        m = self.x.copy()
        m[:2] += self.offset
        return m

    def predict(self, u: np.ndarray, dt_s: float) -> None:
        """Move by the odometry increment ``u`` = (dx, dy, dyaw) in the vehicle frame over ``dt_s``. The pose's
        process noise grows with ``dt_s / q_period_s``, or with the distance driven ``|u_xy| / q_distance_m`` when
        that is set; the map offset's walk always with time."""
        u = np.asarray(u, float)
        th = self.s[2]
        c, s = np.cos(th), np.sin(th)
        F = np.array([[1.0, 0.0, -s * u[0] - c * u[1]], [0.0, 1.0, c * u[0] - s * u[1]], [0.0, 0.0, 1.0]])
        G = np.eye(3)
        G[:2, :2] = se2.rot(th)
        f = max(dt_s, 0.0) / self.cfg.q_period_s
        d = float(np.hypot(u[0], u[1]))  # metres driven
        fq = d / self.cfg.q_distance_m if self.cfg.q_distance_m > 0 else f
        Q = np.diag([self.cfg.q_longitudinal_m2, self.cfg.q_lateral_m2, self.cfg.q_yaw_rad2]) * fq
        if self.bias_state:  # the motion is the odometry's yaw less bias x distance: yaw' = yaw + u_yaw - b d
            u = u - np.array([0.0, 0.0, self.s[self.ib] * d])
        self.s[:3] = se2.compose(self.s[:3], u)
        # P <- Fn P Fn^T + Qn with Fn the identity but for the pose rows [F | -d e_yaw at the bias]: only the
        # pose's rows and columns change, O(n) instead of the O(n^3) of the full product (the building states
        # make n ~100-200)
        P = self.P
        M = F @ P[:3, :]
        if self.bias_state:
            M[2] -= d * P[self.ib]
        P[:3, 3:] = M[:, 3:]
        P[3:, :3] = M[:, 3:].T
        P[:3, :3] = M[:, :3] @ F.T + G @ Q @ G.T
        if self.bias_state:
            P[:3, 2] -= d * M[:, self.ib]
            P[2, :3] = P[:3, 2]
            P[self.ib, self.ib] += self.cfg.q_heading_bias * f
        if self.offset_state:
            k = np.arange(3, 5)
            P[k, k] += self.cfg.q_offset_m2 * f  # the offset's walk

    def _measurement(self, buildings, sensitivity) -> np.ndarray:
        """[3, n] measurement Jacobian: the map pose, plus each building state's sensitivity."""
        H = np.zeros((3, len(self.s)))
        H[:, :self.base] = self.H
        if buildings is not None:
            for b, A in zip(buildings, sensitivity, strict=True):
                k = self.slot.get(int(b))
                if k is not None:
                    H[:, k:k + 2] = A
        return H

    def innovation(self, z: np.ndarray, buildings=None, sensitivity=None, H: np.ndarray | None = None) -> np.ndarray:
        """``z`` less the predicted measurement: the map pose, moved by the building shifts in the state."""
        H = self._measurement(buildings, sensitivity) if H is None else H
        y = np.asarray(z, float) - self.map_pose - H[:, self.base:] @ self.s[self.base:]
        y[2] = se2.wrap(y[2])
        return y

    def update_yaw(self, z: float, var: float) -> float:
        """Correct with a measurement ``z`` of the heading alone, variance ``var`` (a building's shift or the map's
        offset does not turn it). Returns the applied heading correction."""
        y = se2.wrap(float(z) - self.s[2])
        Pc = self.P[:, 2].copy()
        S = Pc[2] + var
        K = Pc / S
        self.s = self.s + K * y
        self.s[2] = se2.wrap(self.s[2])
        P = self.P - np.outer(K, Pc)
        self.P = 0.5 * (P + P.T)
        return float(K[2] * y)

    def update(self, z: np.ndarray, R: np.ndarray, buildings=None, sensitivity=None) -> np.ndarray:
        """Correct with a measurement ``z`` of the map pose, covariance ``R``; ``buildings`` [B] and their
        ``sensitivity`` [B, 3, 2] (those in the state) add their outline shifts to the prediction. Returns the
        applied correction of the state (pose, offset, then building shifts)."""
        H = self._measurement(buildings, sensitivity)
        y = self.innovation(z, H=H)
        PHt = self.P @ H.T  # [n, 3]
        S = H @ PHt + R
        K = PHt @ np.linalg.inv(S)
        ds = K @ y
        self.s = self.s + ds
        self.s[2] = se2.wrap(self.s[2])
        # Joseph form (I - KH) P (I - KH)^T + K R K^T, expanded so that every product has a side of 3:
        # P - K (HP) - (HP)^T K^T + K S K^T, O(n^2) where the product of n x n matrices was O(n^3)
        KHP = K @ PHt.T
        P = self.P - KHP - KHP.T + K @ S @ K.T
        self.P = 0.5 * (P + P.T)
        return ds
