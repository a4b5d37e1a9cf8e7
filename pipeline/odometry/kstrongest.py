"""k strongest returns per azimuth above ``z_min``: the CFEAR filter.

Input is the raw polar power [A, R] uint8 of a scan; output are points in the radar frame
(``x = r cos az, y = r sin az``, ``r = (b + 0.5) * resolution``) with their power and time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.io.radar_png import RadarScan


@dataclass
class FilteredPoints:
    """Points kept by the filter. ``xy_m`` [N, 2] float64 radar frame, ``intensity`` [N] float64
    (raw 0-255), ``t_us`` [N] int64 the azimuth time, ``azimuth_index`` / ``bin_index`` [N] int64."""

    xy_m: np.ndarray
    intensity: np.ndarray
    t_us: np.ndarray
    azimuth_index: np.ndarray
    bin_index: np.ndarray

    def __len__(self) -> int:
        return int(self.xy_m.shape[0])


def kstrongest_indices(
    power: np.ndarray, k: int, z_min: float, min_bin: int = 0, row_mask: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(azimuth, bin) indices of the ``k`` strongest bins of each row with power > ``z_min``.

    ``power`` [A, R]; bins below ``min_bin`` and rows where ``row_mask`` is False are ignored.
    Results are sorted by (azimuth, bin). For uint8 power (the raw scale) the selection is exact
    with ties broken towards the nearer bin, by a per-row histogram of the bins above ``z_min``
    (linear in their number); other dtypes use ``np.argpartition`` (ties arbitrary).
    """
    p = np.asarray(power)
    a_n = p.shape[0]
    if min_bin > 0:
        p = p[:, min_bin:]
    if k <= 0 or a_n == 0 or p.shape[1] == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    if p.dtype == np.uint8:
        rows, cols = _kstrongest_uint8(p, k, z_min)
    else:
        rows, cols = _kstrongest_argpartition(p, k, z_min)
    if row_mask is not None:
        keep = np.asarray(row_mask, bool)[rows]
        rows, cols = rows[keep], cols[keep]
    return rows, cols + min_bin


def _kstrongest_argpartition(p: np.ndarray, k: int, z_min: float) -> tuple[np.ndarray, np.ndarray]:
    a_n, r_n = p.shape
    k_eff = min(k, r_n)
    top = np.argpartition(p, r_n - k_eff, axis=1)[:, -k_eff:] if k_eff < r_n else np.broadcast_to(np.arange(r_n), (a_n, r_n))
    keep = np.take_along_axis(p, top, axis=1) > z_min
    rows = np.broadcast_to(np.arange(a_n)[:, None], top.shape)[keep].astype(np.int64)
    cols = top[keep].astype(np.int64)
    order = np.lexsort((cols, rows))
    return rows[order], cols[order]


def _candidates_uint8(p: np.ndarray, z_min: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rows, cols, values) of the bins of uint8 ``p`` [A, R] above ``z_min``, sorted by (row, bin)."""
    a_n, r_n = p.shape
    flat = np.ascontiguousarray(p).reshape(-1)
    thr = np.floor(z_min)  # for integers, p > z_min is p > floor(z_min): compared as uint8, 5x faster
    if thr >= 255:
        cand = np.zeros(0, np.int64)
    elif thr < 0:
        cand = np.arange(flat.size)
    else:
        cand = np.flatnonzero(flat > np.uint8(thr))
    rows = cand // r_n
    return rows, cand - rows * r_n, flat[cand]


def _kstrongest_uint8(p: np.ndarray, k: int, z_min: float) -> tuple[np.ndarray, np.ndarray]:
    rows, cols, values = _candidates_uint8(p, z_min)
    return kstrongest_of_candidates(rows, cols, values, p.shape[0], k)


def kstrongest_with_counts(
    power: np.ndarray, k: int, z_min: float, min_bin: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``kstrongest_indices(power, k, z_min, min_bin)`` and, per row [A], how many bins of the whole row
    (``min_bin`` ignored) exceed ``z_min``; for uint8 power both from one pass over the image."""
    p = np.asarray(power)
    if p.dtype != np.uint8 or k <= 0 or p.shape[0] == 0 or p.shape[1] <= min_bin:
        rows, cols = kstrongest_indices(p, k, z_min, min_bin)
        return rows, cols, np.add.reduce((p > z_min).view(np.uint8), axis=1, dtype=np.int32)  # count_nonzero, 2x faster
    r, c, v = _candidates_uint8(p, z_min)
    counts = np.bincount(r, minlength=p.shape[0])
    if min_bin > 0:
        near = c >= min_bin
        r, c, v = r[near], c[near], v[near]
    rows, cols = kstrongest_of_candidates(r, c, v, p.shape[0], k)
    return rows, cols, counts


def kstrongest_of_candidates(
    rows: np.ndarray, cols: np.ndarray, values: np.ndarray, num_rows: int, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """The k largest ``values`` (uint8) of each row among candidate bins sorted by (row, bin), ties broken
    towards the nearer bin: (rows, cols) of the kept ones, in the same order.

    Every kept bin is a candidate (the k-th largest value of a row with k candidates is itself one), so
    the selection only looks at the candidates: a per-row histogram of their values gives each row's
    threshold ``tau`` (the k-th largest; -1 with fewer than k candidates, which keeps them all)."""
    hist = np.bincount(rows * 256 + values, minlength=num_rows * 256).reshape(num_rows, 256)
    at_least = np.cumsum(hist[:, ::-1], axis=1)[:, ::-1]  # [A, 256]: candidates with value >= v
    tau = np.count_nonzero(at_least >= k, axis=1) - 1  # per row: the k-th largest value (-1: fewer than k)
    above = np.where(tau >= 0, at_least[np.arange(num_rows), np.clip(tau + 1, 0, 255)] * (tau < 255), 0)
    need = k - above  # ties at tau to take, nearest bins first
    t = tau[rows]
    v = values.astype(np.int16)
    keep = v > t
    tie = np.flatnonzero(v == t)  # t is -1 in rows with fewer than k: never a tie there
    if len(tie):
        t_rows = rows[tie]
        rank = np.arange(1, len(tie) + 1) - np.searchsorted(t_rows, np.arange(num_rows))[t_rows]
        keep[tie[rank <= need[t_rows]]] = True
    return rows[keep], cols[keep]


def min_bin_for(min_range_m: float, resolution_m: float) -> int:
    """First range bin whose centre is at least ``min_range_m`` away."""
    return max(0, int(np.ceil(min_range_m / resolution_m - 0.5))) if min_range_m > 0 else 0


def kstrongest_image(
    power: np.ndarray, k: int, z_min: float, min_bin: int = 0, indices: tuple[np.ndarray, np.ndarray] | None = None
) -> np.ndarray:
    """[A, R] copy of ``power`` keeping only the k strongest bins above ``z_min`` per azimuth (rest 0).

    ``indices``: ``kstrongest_indices(power, k, z_min, min_bin)`` when already computed."""
    rows, cols = kstrongest_indices(power, k, z_min, min_bin) if indices is None else indices
    out = np.zeros_like(power)
    out[rows, cols] = power[rows, cols]
    return out


def kstrongest_points(
    scan: RadarScan,
    k: int,
    z_min: float,
    min_range_m: float = 0.0,
    power: np.ndarray | None = None,
    row_mask: np.ndarray | None = None,
    indices: tuple[np.ndarray, np.ndarray] | None = None,
) -> FilteredPoints:
    """k strongest returns of ``scan`` (or of ``power`` [A, R], e.g. a masked copy) as radar-frame points.

    ``row_mask`` [A] bool drops whole azimuths (invalid or saturated rows). ``indices``: the selection
    ``kstrongest_indices(pw, k, z_min, min_bin_for(min_range_m, resolution))`` (no row mask) when already
    computed, e.g. shared by variants that read the same power.
    """
    pw = scan.power if power is None else power
    if indices is None:
        rows, cols = kstrongest_indices(pw, k, z_min, min_bin_for(min_range_m, scan.resolution_m), row_mask)
    else:
        rows, cols = indices
        if row_mask is not None:
            keep = np.asarray(row_mask, bool)[rows]
            rows, cols = rows[keep], cols[keep]
    r = (cols + 0.5) * scan.resolution_m
    az = scan.azimuth_rad[rows]
    xy = np.stack([r * np.cos(az), r * np.sin(az)], axis=1)
    return FilteredPoints(
        xy_m=xy,
        intensity=pw[rows, cols].astype(np.float64),
        t_us=np.asarray(scan.azimuth_t_us, np.int64)[rows],
        azimuth_index=rows,
        bin_index=cols,
    )
