"""Polar bird's-eye-view supervision: refined LiDAR labels projected into the radar's polar grid.

For one radar scan (rows = azimuths, columns = range bins) the kept LiDAR points of the scans
nearest in time are motion-compensated into the radar frame *at the time of the azimuth that
sees them*: ``p_radar(t_a) = T_enu_radar(t_a)^-1 T_enu_lidar(t_p) p_lidar``, both poses
SE(3)-interpolated from the INS pose tables (``t_p`` the point's own time). Each azimuth takes
its points from the one LiDAR scan whose time is nearest the azimuth's time; with
``accumulate_us`` the static classes (vegetation, building) also come from every other LiDAR scan
within that time of the azimuth. A 32-beam LiDAR puts only a handful of beams inside the radar's
narrow vertical field of view, so one scan samples a canopy in a few dots; the scans around it,
taken from other places along the drive, fill it in. Vehicles move, so they stay nearest-scan only.
With ``vote`` the accumulated static points are voted per footprint-sized cell: the class with
fewer points there is dropped (a segmenter's error in one scan, e.g. a building patch called
vegetation, is outvoted by the scans that got it right; ties keep both). A wider vote (``vote_cells``,
see :class:`SequenceRenderer`'s ``vote_us``) counts the static points of every LiDAR scan within seconds
of the radar scan in a grid of the world's ground plane: a canopy seen over 8 s of driving outvotes one
scan's mistake, while the labels themselves still come only from nearby viewpoints. Each class
(vehicle, vegetation, building) is projected along height separately, so channels may overlap.
The supervision mask marks the bins the LiDAR could have seen: range in [min, max) and an
azimuth with a LiDAR scan within ``max_gap_us``.

Each LiDAR point labels a small footprint around its bin (``footprint_rows`` azimuth rows and
``footprint_bins`` range bins either side, one count for every class or one per class): the radar's
horizontal beam (1.8 deg, two rows) sees a reflector over more than one row, the LiDAR samples azimuth
more coarsely than the radar in the synthetic world (1.9 deg vs 0.9 deg), and the radar's range response
spreads a reflector over several bins. Without it the labels are dotted lines covering a tenth of what
the radar sees of each object. A wall is a thin reflector and foliage a volume, so their best range
footprints differ; ``behind_bins`` extends a class's footprint farther in range only (the radar sees into
a canopy whose face is all the LiDAR sees).

An FMCW radar whose chirp couples range and Doppler (Boreas' Navtech) shows every return at
``r - beta * v_r``, ``v_r`` the radar's own velocity along the ray (towards the target positive): a wall
ahead at 15 m/s appears 0.7 m nearer. With ``doppler_beta_s`` each LiDAR point is moved the same way,
with the radar's velocity at its azimuth's time taken from the INS track, so the labels lie where the
image shows the return.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.io.radar_png import RadarScan
from pipeline.radarseg import CLASSES
from pipeline.radarseg.se3 import interpolate_poses, inverse

STATIC_CLASSES = (2, 3)  # label ids of vegetation and building: placed by the INS poses, accumulated and voted


@dataclass(frozen=True)
class PolarGrid:
    """The (pooled) polar grid of a radar: ``num_bins_raw`` raw bins pooled by ``range_pool``."""

    num_bins_raw: int
    resolution_m: float
    range_pool: int = 1
    min_range_m: float = 0.0
    max_range_m: float = 80.0  # LiDAR supervision range

    @property
    def num_bins(self) -> int:
        return -(-self.num_bins_raw // self.range_pool)

    @property
    def bin_size_m(self) -> float:
        return self.resolution_m * self.range_pool

    def range_m(self) -> np.ndarray:
        """[R'] range of each pooled bin centre (m)."""
        return (np.arange(self.num_bins) + 0.5) * self.bin_size_m

    def supervised_bins(self) -> np.ndarray:
        """[R'] bool: pooled bins whose centre lies inside the LiDAR range."""
        r = self.range_m()
        return (r >= self.min_range_m) & (r < self.max_range_m)


@dataclass
class LabelledLidarScan:
    """Kept points of one LiDAR scan: lidar-frame ``xyz`` [N, 3] float64, point times [N] int64, class [N] uint8."""

    t_us: int
    xyz: np.ndarray
    t_point_us: np.ndarray
    label: np.ndarray
    _enu: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    @classmethod
    def from_raw(
        cls, t_us: int, points: np.ndarray, label: np.ndarray, keep: np.ndarray
    ) -> LabelledLidarScan:
        """From a raw [N, 6] ``.bin`` scan and its per-point ``label``/``keep`` (same order)."""
        sel = keep & (label >= 1) & (label <= len(CLASSES))
        p = points[sel]
        return cls(
            t_us=int(t_us),
            xyz=p[:, :3].astype(np.float64),
            t_point_us=int(t_us) + np.round(p[:, 5].astype(np.float64) * 1e6).astype(np.int64),
            label=label[sel].astype(np.uint8),
        )

    def world(self, lidar_track: PoseTrack) -> np.ndarray:
        """[N, 3] float64 points in the world (ENU) frame, each moved by the pose at its own time;
        computed once per scan (a LiDAR scan serves several radar scans)."""
        if self._enu is None:
            self._enu = _transform(lidar_track.at(self.t_point_us), self.xyz) if len(self.xyz) else self.xyz
        return self._enu


class PoseTrack:
    """A sensor's poses ``T_enu_sensor`` at knot times, interpolated in SE(3) on demand.

    Query times are rounded to ``quantum_us`` and each distinct time is interpolated once
    (1 ms moves a car at 15 m/s by 1.5 cm, far below a range bin).
    """

    def __init__(self, t_us: np.ndarray, T_enu_sensor: np.ndarray, quantum_us: int = 1000):
        self.t_us = np.asarray(t_us, dtype=np.int64)
        self.T = np.asarray(T_enu_sensor, dtype=np.float64)
        self.quantum_us = int(quantum_us)

    def at(self, t_us: np.ndarray, origin: np.ndarray | None = None) -> np.ndarray:
        """[N, 4, 4] poses at ``t_us``, left-multiplied by ``origin`` (e.g. a local frame's inverse)."""
        t = np.asarray(t_us, dtype=np.int64)
        if self.quantum_us > 1:
            t = (t + self.quantum_us // 2) // self.quantum_us * self.quantum_us
        uniq, inv = np.unique(t, return_inverse=True)
        T = interpolate_poses(uniq, self.t_us, self.T)
        if origin is not None:
            T = origin @ T
        return T[inv.reshape(-1)]


def pool_power(power: np.ndarray, pool: int) -> np.ndarray:
    """[A, R] uint8 -> [A, ceil(R / pool)] uint8, max over each group of ``pool`` range bins."""
    if pool == 1:
        return np.ascontiguousarray(power)
    a, r = power.shape
    rp = -(-r // pool)
    if r != rp * pool:
        pad = np.zeros((a, rp * pool), dtype=power.dtype)
        pad[:, :r] = power
        power = pad
    # elementwise maximum of the pool's strided columns: ~20x faster than max over a short last axis
    out = np.array(power[:, 0::pool])
    for k in range(1, pool):
        np.maximum(out, power[:, k::pool], out=out)
    return out


def unpool_range(x: np.ndarray, pool: int, num_bins_raw: int) -> np.ndarray:
    """Repeat the last axis ``pool`` times and crop to ``num_bins_raw`` (nearest-neighbour upsampling)."""
    if pool == 1:
        return x[..., :num_bins_raw]
    return np.repeat(x, pool, axis=-1)[..., :num_bins_raw]


def nearest_azimuth(phi: np.ndarray, azimuth_rad: np.ndarray) -> np.ndarray:
    """Index of the nearest azimuth row (circularly) for each angle ``phi`` (rad); rows increasing in [0, 2 pi)."""
    two_pi = 2.0 * np.pi
    phi = np.mod(phi, two_pi)
    n = len(azimuth_rad)
    hi = np.searchsorted(azimuth_rad, phi) % n
    lo = (hi - 1) % n
    d_hi = np.abs(np.mod(phi - azimuth_rad[hi] + np.pi, two_pi) - np.pi)
    d_lo = np.abs(np.mod(phi - azimuth_rad[lo] + np.pi, two_pi) - np.pi)
    return np.where(d_lo <= d_hi, lo, hi)


def paint_footprint(
    labels: np.ndarray, c: np.ndarray, a: np.ndarray, b: np.ndarray, rows: int = 0, bins: int = 0, behind: int = 0
) -> None:
    """Set ``labels[c, a +- rows (circular), b - bins .. b + bins + behind (clipped)] = 1`` in place for
    every point."""
    C, A, R = labels.shape
    flat = np.unique((c * A + a) * R + b)  # one footprint per occupied bin, not per point
    ca, b = np.divmod(flat, R)
    c, a = np.divmod(ca, A)
    if rows or bins or behind:
        da = np.arange(-rows, rows + 1)
        db = np.arange(-bins, bins + behind + 1)
        shape = (len(c), len(da), len(db))
        a = np.broadcast_to(((a[:, None] + da) % A)[:, :, None], shape).reshape(-1)
        b = np.broadcast_to(np.clip(b[:, None] + db, 0, R - 1)[:, None, :], shape).reshape(-1)
        c = np.repeat(c, len(da) * len(db))
    labels[c, a, b] = 1


def static_vote(
    cls: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    st: np.ndarray,
    num_bins: int,
    static_classes: tuple[int, ...],
    cell_rows: int,
    cell_bins: int,
) -> np.ndarray:
    """[N] bool: False for the voting points ``st`` (static, kept) outvoted in their cell (``cell_rows`` x
    ``cell_bins`` bins) by another static class; ties keep both. Points outside ``st`` are always True."""
    out = np.ones(len(cls), dtype=bool)
    if not st.any():
        return out
    key = (a[st] // cell_rows) * (num_bins // cell_bins + 1) + b[st] // cell_bins
    cell, inv = np.unique(key, return_inverse=True)
    k = np.searchsorted(np.asarray(static_classes), cls[st])
    counts = np.zeros((len(cell), len(static_classes)), dtype=np.int64)
    np.add.at(counts, (inv, k), 1)
    out[st] = counts[inv, k] >= counts[inv].max(axis=1)
    return out


def _transform(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    return np.einsum("nij,nj->ni", T[:, :3, :3], p) + T[:, :3, 3]


@dataclass(frozen=True)
class VoteCells:
    """Static-class point counts per cell of a world ground-plane grid (``cell_m`` squares in ENU x/y),
    summed over many LiDAR scans: ``keys`` [K] sorted cell ids, ``counts`` [K, len(classes)]."""

    cell_m: float
    classes: tuple[int, ...]
    keys: np.ndarray
    counts: np.ndarray

    @staticmethod
    def key(xyz: np.ndarray, cell_m: float) -> np.ndarray:
        """[N] int64 cell id of each ENU point (x and y cell indices packed in 32 bits each)."""
        ij = np.floor(xyz[:, :2] / cell_m).astype(np.int64) + (1 << 31)
        return (ij[:, 0] << 32) | ij[:, 1]

    @classmethod
    def of_points(cls, xyz: np.ndarray, label: np.ndarray, cell_m: float, classes: tuple[int, ...]) -> VoteCells:
        """The counts of one scan's points (``label`` outside ``classes`` are not counted)."""
        sel = np.isin(label, np.asarray(classes, dtype=label.dtype))
        k = np.searchsorted(np.asarray(classes), label[sel])
        keys, inv = np.unique(cls.key(xyz[sel], cell_m), return_inverse=True)
        counts = np.zeros((len(keys), len(classes)), dtype=np.int32)
        np.add.at(counts, (inv.reshape(-1), k), 1)
        return cls(float(cell_m), tuple(classes), keys, counts)

    @classmethod
    def merge(cls, parts: list[VoteCells], cell_m: float, classes: tuple[int, ...]) -> VoteCells:
        """The summed counts of ``parts`` (all of the same grid)."""
        if not parts:
            return cls(float(cell_m), tuple(classes), np.zeros(0, np.int64), np.zeros((0, len(classes)), np.int32))
        keys, inv = np.unique(np.concatenate([p.keys for p in parts]), return_inverse=True)
        counts = np.zeros((len(keys), len(classes)), dtype=np.int32)
        np.add.at(counts, inv.reshape(-1), np.concatenate([p.counts for p in parts]))
        return cls(float(cell_m), tuple(classes), keys, counts)

    def wins(self, xyz: np.ndarray, label: np.ndarray) -> np.ndarray:
        """[N] bool: the point's class has at least as many points in its cell as any other class (a cell
        the counts do not hold, or a class outside ``classes``, is kept)."""
        out = np.ones(len(label), dtype=bool)
        if not len(self.keys) or not len(label):
            return out
        key = self.key(xyz, self.cell_m)
        j = np.clip(np.searchsorted(self.keys, key), 0, len(self.keys) - 1)
        hit = (self.keys[j] == key) & np.isin(label, np.asarray(self.classes, dtype=label.dtype))
        k = np.searchsorted(np.asarray(self.classes), label[hit])
        c = self.counts[j[hit]]
        out[hit] = c[np.arange(len(k)), k] >= c.max(axis=1)
        return out


def render_scan(
    scan: RadarScan,
    lidar_scans: list[LabelledLidarScan],
    radar_track: PoseTrack,
    lidar_track: PoseTrack,
    grid: PolarGrid,
    *,
    max_gap_us: int = 100_000,
    footprint_rows: int = 0,
    footprint_bins: int | tuple[int, ...] = 0,
    behind_bins: int | tuple[int, ...] = 0,
    accumulate_us: int = 0,
    static_classes: tuple[int, ...] = STATIC_CLASSES,
    vote: bool = False,
    vote_cells: VoteCells | None = None,
    doppler_beta_s: float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Label channels [3, A, R'] uint8 {0, 1} and supervision mask [A, R'] uint8 {0, 1} for ``scan``.

    ``lidar_scans`` are the candidate scans (any order); each azimuth uses the one nearest its time,
    provided it is within ``max_gap_us``. Frames: poses are ``T_enu_radar`` / ``T_enu_lidar``.
    Each point labels rows ``a +- footprint_rows`` (circularly) and bins ``b - footprint_bins`` to
    ``b + footprint_bins + behind_bins`` (each one count, or one per class in channel order), within the
    supervision mask. With ``vote`` the drawn static points vote per footprint-sized polar cell; with
    ``vote_cells`` a drawn static point also needs at least as many points of its class as of any other
    static class in its world cell. ``doppler_beta_s``
    moves each point's range by ``-beta * v_r`` as the radar shows it (module docstring).
    """
    per_class, behind = (_per_class(v, name) for v, name in ((footprint_bins, "footprint_bins"),
                                                             (behind_bins, "behind_bins")))
    A, Rp = scan.num_azimuths, grid.num_bins
    labels = np.zeros((len(CLASSES), A, Rp), dtype=np.uint8)
    mask = np.zeros((A, Rp), dtype=np.uint8)
    az = scan.azimuth_rad
    az_t = scan.azimuth_t_us
    if not lidar_scans:
        return labels, mask
    cand_t = np.array([s.t_us for s in lidar_scans], dtype=np.int64)
    gap = np.abs(az_t[:, None] - cand_t[None, :])  # [A, C]
    nearest = np.argmin(gap, axis=1)
    seen = gap[np.arange(A), nearest] <= max_gap_us
    mask[:] = (seen & scan.valid)[:, None] & grid.supervised_bins()[None, :]

    # local frame: the radar at the scan's own time (float64 ENU keeps 1e-9 m; local keeps magnitudes small)
    origin = inverse(radar_track.at(np.array([scan.t_us]))[0])
    xyz = np.concatenate([s.world(lidar_track) for s in lidar_scans])
    if len(xyz) == 0:
        return labels, mask
    cls = np.concatenate([s.label for s in lidar_scans])
    src = np.concatenate([np.full(len(s.xyz), j, dtype=np.int64) for j, s in enumerate(lidar_scans)])
    if vote_cells is not None:  # the wide vote, in the world frame: drop the outvoted static points up front
        keep = vote_cells.wins(xyz, cls)  # other classes are kept
        xyz, cls, src = xyz[keep], cls[keep], src[keep]
    is_static = np.isin(cls, np.asarray(static_classes, dtype=cls.dtype))
    p_local = xyz @ origin[:3, :3].T + origin[:3, 3]  # radar frame at scan time
    # drop points far outside the supervised ring before the per-azimuth work (margin: 5 m of ego
    # motion within one sweep, more than 15 m/s x 0.25 s)
    r0 = np.hypot(p_local[:, 0], p_local[:, 1])
    near_ring = (r0 >= grid.min_range_m - 5.0) & (r0 < grid.max_range_m + 5.0)
    p_local, cls, src, is_static = p_local[near_ring], cls[near_ring], src[near_ring], is_static[near_ring]
    # first guess of the azimuth from the scan-time frame, then move each point to its azimuth's time
    a0 = nearest_azimuth(np.arctan2(p_local[:, 1], p_local[:, 0]), az)
    T_local_radar = radar_track.at(az_t, origin)  # [A, 4, 4] radar at each azimuth time, local frame
    T_radar_local = inverse(T_local_radar)
    p = _transform(T_radar_local[a0], p_local)
    a = nearest_azimuth(np.arctan2(p[:, 1], p[:, 0]), az)
    r = np.hypot(p[:, 0], p[:, 1])
    if doppler_beta_s:
        v_radar = radar_velocity(radar_track, az_t, T_local_radar, origin)  # [A, 3] in the radar frame
        ray = p / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-9)
        r = r - doppler_beta_s * np.einsum("ni,ni->n", ray, v_radar[a])
    b = np.floor(r / grid.bin_size_m).astype(np.int64)
    from_scan = src == nearest[a]
    if accumulate_us > 0:  # static classes also from every scan within accumulate_us of the azimuth
        from_scan |= is_static & (np.abs(cand_t[src] - az_t[a]) <= accumulate_us)
    ok = from_scan & seen[a] & (r >= grid.min_range_m) & (r < grid.max_range_m) & (b < Rp)
    if vote:  # cells as large as the widest static footprint
        cell = (2 * footprint_rows + 1, 2 * int(max(per_class[c - 1] for c in static_classes)) + 1)
        ok &= static_vote(cls, a, b, ok & is_static, Rp, static_classes, *cell)
    for c, (bins, back) in enumerate(zip(per_class, behind, strict=True)):
        sel = ok & (cls == c + 1)
        paint_footprint(labels, np.full(int(sel.sum()), c), a[sel], b[sel], footprint_rows, int(bins), int(back))
    labels &= mask[None]
    return labels, mask


def _per_class(value: int | tuple[int, ...], name: str) -> tuple[int, ...]:
    """One bin count for every class, or one per class in channel order."""
    out = (value,) * len(CLASSES) if np.ndim(value) == 0 else tuple(value)
    if len(out) != len(CLASSES):
        raise ValueError(f"{name}: {len(out)} counts for {len(CLASSES)} classes")
    return out


def radar_velocity(
    radar_track: PoseTrack, t_us: np.ndarray, T_local_radar: np.ndarray, origin: np.ndarray, half_step_us: int = 20_000
) -> np.ndarray:
    """[N, 3] the radar's velocity (m/s) at ``t_us`` in its own frame there (``T_local_radar`` [N, 4, 4],
    the poses at ``t_us`` in the local frame ``origin``): a central difference of the track over
    +-``half_step_us`` (the track ends clamp it to a one-sided one)."""
    t = np.asarray(t_us, dtype=np.int64)
    lo = np.maximum(t - half_step_us, radar_track.t_us[0])
    hi = np.minimum(t + half_step_us, radar_track.t_us[-1])
    dt = np.maximum(hi - lo, 1) * 1e-6
    v_local = (radar_track.at(hi, origin)[:, :3, 3] - radar_track.at(lo, origin)[:, :3, 3]) / dt[:, None]
    return np.einsum("nji,nj->ni", T_local_radar[:, :3, :3], v_local)  # R^T v


class SequenceRenderer:
    """Renders every radar scan of a sequence from its LiDAR scans and their refined labels.

    ``labels_t_us`` [L] are the labelled LiDAR scan times; ``read_labels(j)`` returns the
    (label, keep) arrays of labelled scan ``j`` in the ``.bin`` point order; ``read_lidar(t_us)``
    the raw [N, 6] scan. LiDAR scans are cached while consecutive radar scans share them.
    """

    def __init__(
        self,
        grid: PolarGrid,
        radar_track: PoseTrack,
        lidar_track: PoseTrack,
        labels_t_us: np.ndarray,
        read_labels,
        read_lidar,
        *,
        max_gap_us: int = 100_000,
        footprint_rows: int = 0,
        footprint_bins: int | tuple[int, ...] = 0,
        behind_bins: int | tuple[int, ...] = 0,
        accumulate_us: int = 0,
        vote: bool = False,
        vote_us: int = 0,
        vote_cell_m: float = 1.0,
        doppler_beta_s: float = 0.0,
    ):
        self.accumulate_us, self.vote, self.vote_us = int(accumulate_us), bool(vote), int(vote_us)
        self.vote_cell_m = float(vote_cell_m)
        self._cells: dict[int, VoteCells] = {}
        self.footprint_rows, self.footprint_bins, self.behind_bins = int(footprint_rows), footprint_bins, behind_bins
        self.doppler_beta_s = float(doppler_beta_s)
        self.grid, self.radar_track, self.lidar_track = grid, radar_track, lidar_track
        self.labels_t_us = np.asarray(labels_t_us, dtype=np.int64)
        self.read_labels, self.read_lidar = read_labels, read_lidar
        self.max_gap_us = int(max_gap_us)
        self._cache: dict[int, LabelledLidarScan] = {}

    def _lidar(self, j: int) -> LabelledLidarScan:
        if j not in self._cache:
            t = int(self.labels_t_us[j])
            label, keep = self.read_labels(j)
            self._cache[j] = LabelledLidarScan.from_raw(t, self.read_lidar(t), label, keep)
        return self._cache[j]

    def candidates(self, scan: RadarScan) -> list[int]:
        """Labelled LiDAR scans within ``max_gap_us`` of any azimuth of ``scan``."""
        return self._within(scan, max(self.max_gap_us, self.accumulate_us))

    def voters(self, scan: RadarScan) -> list[int]:
        """Labelled LiDAR scans within ``vote_us`` of any azimuth of ``scan`` (none with ``vote_us`` 0)."""
        return self._within(scan, self.vote_us) if self.vote_us > 0 else []

    def _within(self, scan: RadarScan, reach: int) -> list[int]:
        lo = int(scan.azimuth_t_us.min()) - reach
        hi = int(scan.azimuth_t_us.max()) + reach
        i0, i1 = np.searchsorted(self.labels_t_us, [lo, hi + 1])
        return list(range(int(i0), int(i1)))

    def _vote_cells(self, j: int) -> VoteCells:
        if j not in self._cells:
            s = self._lidar(j)
            self._cells[j] = VoteCells.of_points(s.world(self.lidar_track), s.label, self.vote_cell_m, STATIC_CLASSES)
        return self._cells[j]

    def render(self, scan: RadarScan) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(power [A, R'] uint8, labels [3, A, R'] uint8, mask [A, R'] uint8) of one radar scan."""
        cand, vote = self.candidates(scan), self.voters(scan)
        keep = set(cand) | set(vote)  # a voting scan stays loaded until it has drawn too
        for j in [j for j in self._cache if j not in keep]:
            del self._cache[j]
        cells = None
        if vote:
            for j in [j for j in self._cells if j not in vote]:
                del self._cells[j]
            cells = VoteCells.merge([self._vote_cells(j) for j in vote], self.vote_cell_m, STATIC_CLASSES)
        labels, mask = render_scan(
            scan,
            [self._lidar(j) for j in cand],
            self.radar_track,
            self.lidar_track,
            self.grid,
            max_gap_us=self.max_gap_us,
            footprint_rows=self.footprint_rows,
            footprint_bins=self.footprint_bins,
            behind_bins=self.behind_bins,
            accumulate_us=self.accumulate_us,
            vote=self.vote,
            vote_cells=cells,
            doppler_beta_s=self.doppler_beta_s,
        )
        return pool_power(scan.power, self.grid.range_pool), labels, mask
