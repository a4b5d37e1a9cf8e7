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


def kstrongest_indices(power: np.ndarray, k: int, z_min: float, min_bin: int = 0,
                       row_mask: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(azimuth, bin) indices of the ``k`` strongest bins of each row with power > ``z_min``.

    ``power`` [A, R]; bins below ``min_bin`` and rows where ``row_mask`` is False are ignored.
    Ties are broken arbitrarily (as by ``np.argpartition``). Results are sorted by (azimuth, bin).
    """
    p = np.asarray(power)
    a_n, r_n = p.shape
    if min_bin > 0:
        p = p[:, min_bin:]
    k_eff = min(k, p.shape[1])
    if k_eff <= 0 or a_n == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    if k_eff < p.shape[1]:
        top = np.argpartition(p, p.shape[1] - k_eff, axis=1)[:, -k_eff:]
    else:
        top = np.broadcast_to(np.arange(p.shape[1]), (a_n, k_eff))
    vals = np.take_along_axis(p, top, axis=1)
    keep = vals > z_min
    if row_mask is not None:
        keep &= np.asarray(row_mask, bool)[:, None]
    rows = np.broadcast_to(np.arange(a_n)[:, None], top.shape)[keep]
    cols = top[keep].astype(np.int64) + min_bin
    order = np.lexsort((cols, rows))
    return rows[order].astype(np.int64), cols[order]


def kstrongest_image(power: np.ndarray, k: int, z_min: float, min_bin: int = 0) -> np.ndarray:
    """[A, R] copy of ``power`` keeping only the k strongest bins above ``z_min`` per azimuth (rest 0)."""
    rows, cols = kstrongest_indices(power, k, z_min, min_bin)
    out = np.zeros_like(power)
    out[rows, cols] = power[rows, cols]
    return out


def kstrongest_points(scan: RadarScan, k: int, z_min: float, min_range_m: float = 0.0,
                      power: np.ndarray | None = None, row_mask: np.ndarray | None = None) -> FilteredPoints:
    """k strongest returns of ``scan`` (or of ``power`` [A, R], e.g. a masked copy) as radar-frame points.

    ``row_mask`` [A] bool drops whole azimuths (invalid or saturated rows).
    """
    pw = scan.power if power is None else power
    min_bin = int(np.ceil(min_range_m / scan.resolution_m - 0.5)) if min_range_m > 0 else 0
    rows, cols = kstrongest_indices(pw, k, z_min, max(min_bin, 0), row_mask)
    r = (cols + 0.5) * scan.resolution_m
    az = scan.azimuth_rad[rows]
    xy = np.stack([r * np.cos(az), r * np.sin(az)], axis=1)
    return FilteredPoints(xy_m=xy, intensity=pw[rows, cols].astype(np.float64),
                          t_us=np.asarray(scan.azimuth_t_us, np.int64)[rows], azimuth_index=rows, bin_index=cols)
