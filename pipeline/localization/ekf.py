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
"""

from __future__ import annotations

import numpy as np

from pipeline.config.localization import FilterParams
from pipeline.odometry import se2


class PoseEkf:
    def __init__(self, x0: np.ndarray, cfg: FilterParams):
        self.cfg = cfg
        self.offset_state = cfg.offset_init_sigma_m > 0
        n = 5 if self.offset_state else 3
        self.s = np.zeros(n)
        self.s[:3] = np.asarray(x0, float)
        sig = [cfg.init_sigma_m, cfg.init_sigma_m, cfg.init_sigma_rad] + [cfg.offset_init_sigma_m] * (n - 3)
        self.P = np.diag(np.square(sig))
        self.H = np.eye(3, n)  # a registration measures the map pose: the pose, plus the offset where it is a state
        if self.offset_state:
            self.H[0, 3] = self.H[1, 4] = 1.0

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
        """Move by the odometry increment ``u`` = (dx, dy, dyaw) in the vehicle frame over ``dt_s``."""
        u = np.asarray(u, float)
        th = self.s[2]
        c, s = np.cos(th), np.sin(th)
        F = np.array([[1.0, 0.0, -s * u[0] - c * u[1]], [0.0, 1.0, c * u[0] - s * u[1]], [0.0, 0.0, 1.0]])
        G = np.eye(3)
        G[:2, :2] = se2.rot(th)
        f = max(dt_s, 0.0) / self.cfg.q_period_s
        Q = np.diag([self.cfg.q_longitudinal_m2, self.cfg.q_lateral_m2, self.cfg.q_yaw_rad2]) * f
        self.s[:3] = se2.compose(self.s[:3], u)
        n = len(self.s)
        Fn, Qn = np.eye(n), np.zeros((n, n))
        Fn[:3, :3] = F
        Qn[:3, :3] = G @ Q @ G.T
        Qn[3:, 3:] = np.eye(n - 3) * self.cfg.q_offset_m2 * f  # the offset's random walk (nothing without it)
        self.P = Fn @ self.P @ Fn.T + Qn

    def innovation(self, z: np.ndarray) -> np.ndarray:
        y = np.asarray(z, float) - self.map_pose
        y[2] = se2.wrap(y[2])
        return y

    def update(self, z: np.ndarray, R: np.ndarray) -> np.ndarray:
        """Correct with a measurement ``z`` of the map pose, covariance ``R``; returns the applied correction of
        the state (pose, then offset)."""
        y = self.innovation(z)
        H = self.H
        K = self.P @ H.T @ np.linalg.inv(H @ self.P @ H.T + R)
        I_K = np.eye(len(self.s)) - K @ H
        ds = K @ y
        self.s = self.s + ds
        self.s[2] = se2.wrap(self.s[2])
        self.P = I_K @ self.P @ I_K.T + K @ R @ K.T  # Joseph form, stays symmetric positive
        return ds
