"""The localization frame loop: predict with odometry, register features to the walls, correct, log.

``OsmLocalizer(walls, cfg, variant, x0).step(t_us, pose_odom, points)`` takes, per radar scan, its
time, the odometry pose of the vehicle plane frame in the odometry frame (x, y, yaw; see
``features``) and the scan's feature points [N, 2] in the vehicle plane frame (``None`` for dead
reckoning), and returns the pose (easting, northing, yaw) and a log row. The pose is in the map's frame, or
with the filter's map-offset state (``filter.offset_init_sigma_m``) in the frame of the first INS pose.
``localize`` runs a whole sequence; it deskews each scan's points first (``cfg.deskew``: the sweep's motion
and the Doppler shift, with the odometry's velocity, :func:`odometry_velocity`).

Frame helpers convert between Boreas radar poses (``T_enu_radar``, radar z down) and the planar
state: ``flip`` = sign of the radar z axis' up component (-1 on Boreas).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from pipeline.config.localization import LocalizationParams, LocalizationVariant
from pipeline.localization.continuity import ContinuityTracker, point_sides, wall_sides
from pipeline.localization.ekf import PoseEkf
from pipeline.localization.features import ScanStack, deskew, surface_points
from pipeline.localization.registration import register
from pipeline.localization.walls import WallMap
from pipeline.odometry import se2


def planar_from_radar(T_enu_radar: np.ndarray) -> tuple[np.ndarray, float, float]:
    """(x0 = (easting, northing, yaw of the radar x axis), flip, altitude) of one 4x4 radar pose."""
    T = np.asarray(T_enu_radar, float)
    flip = 1.0 if T[2, 2] >= 0 else -1.0
    return np.array([T[0, 3], T[1, 3], np.arctan2(T[1, 0], T[0, 0])]), flip, float(T[2, 3])


def radar_from_planar(x: np.ndarray, flip: float, altitude: float) -> np.ndarray:
    """[N, 4, 4] ``T_enu_radar`` of planar states ``x`` [N, 3] (roll and pitch zero)."""
    x = np.atleast_2d(np.asarray(x, float))
    c, s = np.cos(x[:, 2]), np.sin(x[:, 2])
    T = np.tile(np.eye(4), (len(x), 1, 1))
    T[:, 0, 0], T[:, 1, 0] = c, s
    T[:, 0, 1], T[:, 1, 1] = -s * flip, c * flip
    T[:, 2, 2] = flip
    T[:, :3, 3] = np.column_stack([x[:, 0], x[:, 1], np.full(len(x), altitude)])
    return T


def odometry_planar(T_world_radar: np.ndarray, flip: float) -> np.ndarray:
    """[N, 3] vehicle plane poses (x, y, yaw) of odometry ``T_world_radar`` [N, 4, 4] (world = a radar frame)."""
    p = np.array([se2.from_matrix(T) for T in T_world_radar])
    p[:, 1] *= flip
    p[:, 2] *= flip
    return p


def odometry_velocity(odo: np.ndarray, t_us: np.ndarray) -> np.ndarray:
    """[S, 3] (vx, vy, omega) of planar odometry poses ``odo`` [S, 3] at times ``t_us`` [S], in each scan's
    vehicle frame (m/s, rad/s): the motion from the scan before to the scan after (one side at the ends), over the
    time between them, its chord taken along the middle heading (exact on an arc driven at constant speed and
    turn rate); zero for a sequence of one scan."""
    n = len(odo)
    v = np.zeros((n, 3))
    if n < 2:
        return v
    t = np.asarray(t_us, np.int64)
    for i in range(n):
        a, b = max(i - 1, 0), min(i + 1, n - 1)
        dt = (t[b] - t[a]) * 1e-6
        if dt > 0:
            d = se2.between(odo[a], odo[b])
            d[:2] = se2.rot(-0.5 * d[2]) @ d[:2]
            v[i] = d / dt
    return v


@dataclass
class ScanLog:
    """One row of the per-scan log."""

    t_us: int
    features: int = 0
    stacked: int = 0
    surface_points: int = 0
    associations: int = 0
    registered: bool = False
    rejected: bool = False
    odometry_only: bool = True
    reason: str = ""
    observable: int = 0
    corr_dx_m: float = 0.0
    corr_dy_m: float = 0.0
    corr_dyaw_rad: float = 0.0
    reg_rmse_m: float = float("nan")
    meas_sd_x_m: float = float("nan")
    meas_sd_y_m: float = float("nan")
    meas_sd_yaw_rad: float = float("nan")
    sd_x_m: float = 0.0
    sd_y_m: float = 0.0
    sd_yaw_rad: float = 0.0
    continuity_changed: int = 0
    continuity_down: int = 0  # associations weighed continuity.down_weight: their side contradicts their wall's track
    tracked_walls: int = 0
    offset_x_m: float = 0.0
    offset_y_m: float = 0.0
    building_states: int = 0
    buildings_restored: int = 0  # buildings that came back into the state with their stored shift (building_store)
    normal_dyaw_rad: float = 0.0  # heading correction from the normals (filter.normal_yaw_sigma_rad); 0: none
    start_dy_m: float = 0.0  # the registration's start left (+) of the prediction (registration.lateral_starts_m)


class OsmLocalizer:
    def __init__(self, walls: WallMap, cfg: LocalizationParams, variant: LocalizationVariant, x0: np.ndarray):
        self.walls, self.cfg, self.variant = walls, cfg, variant
        self.fcfg = cfg.filter.for_variant(variant)  # the odometry's own yaw noise and the variant's own values
        self.ekf = PoseEkf(x0, self.fcfg)
        self.stack = ScanStack(cfg.surface.stack_scans)
        self.track = ContinuityTracker(cfg.continuity, len(walls)) if variant.continuity else None
        self._prev: tuple[int, np.ndarray] | None = None
        self._scan = 0
        self._seen: dict[int, int] = {}  # building id -> last scan a registration used it (building states)
        self._store: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # building id -> learnt shift (building_store)
        self._walls_of: dict[int, np.ndarray] | None = None  # building id -> its wall indices (building_moves_walls)

    def step(self, t_us: int, pose_odom: np.ndarray, points: np.ndarray | None) -> tuple[np.ndarray, ScanLog]:
        log = ScanLog(t_us=int(t_us))
        pose_odom = np.asarray(pose_odom, float)
        if self._prev is not None:
            t0, p0 = self._prev
            self.ekf.predict(se2.between(p0, pose_odom), (t_us - t0) * 1e-6)
        self._prev = (int(t_us), pose_odom)
        if points is None:
            log.reason = "dead reckoning"
        else:
            self._correct(pose_odom, points, log)
        if self.track is not None:
            log.tracked_walls = int(self.track.tracked().sum())
        sd = np.sqrt(np.diag(self.ekf.P)[:3])
        log.sd_x_m, log.sd_y_m, log.sd_yaw_rad = (float(v) for v in sd)
        log.offset_x_m, log.offset_y_m = (float(v) for v in self.ekf.offset)
        self._forget_buildings()
        log.building_states = len(self.ekf.buildings)
        self._scan += 1
        return self.ekf.x.copy(), log

    def _forget_buildings(self) -> None:
        """Marginalise the building states no registration used for ``building_memory_scans`` scans."""
        old = [b for b, k in self._seen.items() if self._scan - k >= self.fcfg.building_memory_scans]
        if old:
            if self.fcfg.building_store:
                self._store.update((b, self.ekf.marginal(b)) for b in old)
            self.ekf.drop_buildings(old)
            for b in old:
                del self._seen[b]

    def _walls_now(self) -> tuple[WallMap, dict[int, np.ndarray]]:
        """The walls to register against, and the building states' shifts: with ``filter.building_moves_walls``,
        each building state's walls moved back by its estimated shift (the shift is the map's error, map less
        world: the walls then lie where the filter believes the building stands); else the map's walls."""
        if not (self.fcfg.building_moves_walls and self.ekf.buildings):
            return self.walls, {}
        if self._walls_of is None:
            order = np.argsort(self.walls.building, kind="stable")
            ids, start = np.unique(self.walls.building[order], return_index=True)
            self._walls_of = dict(zip(ids.tolist(), np.split(order, start[1:]), strict=True))
        shift = np.zeros_like(self.walls.p0)
        shifts = {b: self.ekf.building_shift(b) for b in self.ekf.buildings}
        for b, d in shifts.items():
            shift[self._walls_of[b]] = -d
        return self.walls.shifted(shift), shifts

    def _correct(self, pose_odom: np.ndarray, points: np.ndarray, log: ScanLog) -> None:
        cfg, x = self.cfg, self.ekf.map_pose  # where the scan meets the map: the pose moved by the map's offset
        log.features = len(points)
        stacked = self.stack.add(points, pose_odom)
        log.stacked = len(stacked)
        sp = surface_points(stacked, cfg.surface)
        log.surface_points = len(sp)
        accepted = None
        sides = point_sides(sp.xy) if len(sp) else np.zeros(0, np.int8)
        if len(sp) < cfg.registration.min_associations:
            log.reason = "too few surface points"
        else:
            R = se2.rot(x[2])
            xy, nrm = sp.xy @ R.T + x[:2], sp.normal @ R.T
            fn = None
            walls, shifts = self._walls_now()
            if self.track is not None:
                def fn(q, n, reg):
                    return self.track.associate(walls, q, n, sides, reg)
            res, off, dy, changed, down, first = None, np.zeros(2), 0.0, 0, 0, None
            left = np.array([-np.sin(x[2]), np.cos(x[2])])  # the vehicle's left in the map frame
            for step in lateral_starts(cfg.registration.lateral_starts_m):
                start = step * left
                r = register(walls, xy + start, nrm, x[:2] + start, cfg.registration, weights=np.ones(len(xy)),
                             associate_fn=fn)
                end = start + r.delta[:2]
                if first is None:
                    first = end
                elif not r.ok or (res.ok and (r.cost >= res.cost or np.hypot(*(end - first)) <= SAME_FIT_M)):
                    continue  # a worse fit, or the prediction's own minimum reached from beside it
                res, off, dy = r, start, step
                if self.track is not None:
                    changed, down = self.track.changed, self.track.contradicted
            log.associations = res.associations
            log.continuity_changed, log.continuity_down = changed, down
            log.start_dy_m = dy
            if not res.ok:
                log.reason = "no walls in range" if res.associations == 0 else res.reason
            else:
                log.observable, log.reg_rmse_m = res.observable, res.rmse_m
                d = res.delta
                f = self.fcfg
                z = np.array([x[0] + off[0] + d[0], x[1] + off[1] + d[1], x[2] + d[2]])
                bld = (res.buildings, res.sensitivity) if f.building_sigma_m > 0 else (None, None)
                if shifts:  # registered against moved walls: z + sum A_b d_b is the fit to the map's own outlines
                    for b, A in zip(res.buildings, res.sensitivity, strict=True):
                        if int(b) in shifts:
                            z = z + A @ shifts[int(b)]
                y = self.ekf.innovation(z, *bld)  # d, less the shifts of buildings already in the state
                back = {}  # buildings returning to the state with their stored shift (a stored building is never
                if f.building_sigma_m > 0 and self._store:  # in the state): the gate sees the shift too
                    for b, A in zip(res.buildings, res.sensitivity, strict=True):
                        if int(b) in self._store:
                            back[int(b)] = self._store[int(b)]
                            y = y - A @ back[int(b)][0]
                if np.hypot(y[0], y[1]) > f.gate_m or abs(y[2]) > f.gate_rad:
                    log.rejected, log.reason = True, "gated: disagrees with the prediction"
                    log.corr_dx_m, log.corr_dy_m, log.corr_dyaw_rad = (float(v) for v in y)
                else:
                    Rm = res.cov + np.diag([f.sigma_lateral_m**2, f.sigma_lateral_m**2, f.sigma_yaw_rad**2])
                    if f.building_sigma_m > 0:
                        for b in back:
                            del self._store[b]
                        log.buildings_restored = len(back)
                        self.ekf.add_buildings(res.buildings, back)
                        self._seen.update((int(b), self._scan) for b in res.buildings)
                    applied = self.ekf.update(z, Rm, *bld)
                    if f.normal_yaw_sigma_rad > 0:
                        zy = x[2] + d[2] + res.normal_dyaw_rad  # the heading at which the normals meet their walls'
                        if abs(se2.wrap(zy - self.ekf.x[2])) <= f.gate_rad:
                            log.normal_dyaw_rad = self.ekf.update_yaw(
                                zy, res.normal_dyaw_se_rad**2 + f.normal_yaw_sigma_rad**2)
                    log.registered, log.odometry_only = True, False
                    log.corr_dx_m, log.corr_dy_m, log.corr_dyaw_rad = (float(v) for v in applied[:3])
                    sd = np.sqrt(np.minimum(np.diag(Rm), 1e12))
                    log.meas_sd_x_m, log.meas_sd_y_m, log.meas_sd_yaw_rad = (float(v) for v in sd)
                    accepted = res.association
        if self.track is not None:
            ws = wall_sides(self.walls, x) if self.cfg.continuity.side_of == "wall" else None
            self.track.update(accepted, sides, ws)


SAME_FIT_M = 0.1  # a fit from beside the prediction that ends this near the prediction's own is the same minimum


def lateral_starts(step_m: float) -> list[float]:
    """The registration's starts, metres to the vehicle's left of the prediction: the prediction itself, then, with
    ``step_m`` > 0, ``step_m`` to its right and to its left."""
    return [0.0, -step_m, step_m] if step_m > 0 else [0.0]


def log_rows(logs: list[ScanLog]) -> str:
    """CSV text of the per-scan log."""
    if not logs:
        return ""
    fields = list(asdict(logs[0]))
    out = [",".join(fields)]
    for row in logs:
        d = asdict(row)
        out.append(",".join(
            (f"{v:.6g}" if isinstance(v, float) else str(v).replace(",", ";")) for v in (d[k] for k in fields)))
    return "\n".join(out) + "\n"


def localize(
    walls: WallMap,
    cfg: LocalizationParams,
    variant: LocalizationVariant,
    T0_enu_radar: np.ndarray,
    t_us: np.ndarray,
    T_odom_radar: np.ndarray,
    features=None,
) -> tuple[np.ndarray, list[ScanLog]]:
    """Localize a whole sequence: (T_enu_radar [S, 4, 4], per-scan logs).

    ``T0_enu_radar`` is the first scan's radar pose (the only ground truth used), ``T_odom_radar``
    [S, 4, 4] the odometry, ``features(i, flip)`` the feature points [N, 2] (vehicle plane frame) of
    scan ``i``, or (points, dt_s [N]) with each point's time after the scan's; ``None`` (or a variant without
    features) is dead reckoning. ``cfg.deskew`` moves the points to the scan's time with the odometry's velocity
    (:func:`deskew`; points without times count as measured at the scan's time).
    """
    x0, flip, alt = planar_from_radar(T0_enu_radar)
    odo = odometry_planar(T_odom_radar, flip)
    loc = OsmLocalizer(walls, cfg, variant, x0)
    use = features is not None and variant.features != "none"
    vel = odometry_velocity(odo, t_us)
    dk = cfg.deskew
    xs, logs = [], []
    for i in range(len(t_us)):
        pts = features(i, flip) if use else None
        if pts is not None:
            xy, dt = pts if isinstance(pts, tuple) else (pts, np.zeros(len(pts)))
            pts = deskew(xy, dt, vel[i], dk.doppler_beta_s, dk.motion)  # with both off: xy as it is
        x, row = loc.step(int(t_us[i]), odo[i], pts)
        xs.append(x)
        logs.append(row)
    return radar_from_planar(np.array(xs), flip, alt), logs
