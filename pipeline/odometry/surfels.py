"""Oriented surface points (CFEAR): one per occupied grid cell, from the points within ``r`` of its sample.

Per cell of a square grid of side ``r`` the sample is the mean of the cell's points; every point
within ``r`` of the sample contributes to an intensity-weighted mean and 2x2 covariance (weight
``intensity - z_min``). The normal is the eigenvector of the smallest eigenvalue. A surface point is
valid with at least ``min_points`` neighbours and a covariance whose condition number is below
``max_condition``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Surfels:
    """Oriented surface points in one frame. ``mean_m`` [M, 2], ``normal`` [M, 2] unit,
    ``cov_m2`` [M, 2, 2], ``weight`` [M] summed point weights, ``count`` [M] neighbours."""

    mean_m: np.ndarray
    normal: np.ndarray
    cov_m2: np.ndarray
    weight: np.ndarray
    count: np.ndarray

    def __len__(self) -> int:
        return int(self.mean_m.shape[0])

    def transformed(self, x: float, y: float, theta: float) -> Surfels:
        """The same surface points expressed in a frame where this one sits at pose (x, y, theta)."""
        c, s = np.cos(theta), np.sin(theta)
        R = np.array([[c, -s], [s, c]])
        return Surfels(
            self.mean_m @ R.T + np.array([x, y]),
            self.normal @ R.T,
            R @ self.cov_m2 @ R.T,
            self.weight,
            self.count,
        )

    @staticmethod
    def empty() -> Surfels:
        return Surfels(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2, 2)), np.zeros(0), np.zeros(0, np.int64))


def eig2x2(cov: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closed-form eigen-decomposition of stacked symmetric 2x2 matrices [M, 2, 2].

    Returns (lambda_small [M], lambda_large [M], unit eigenvector of lambda_small [M, 2]).
    """
    a, b, d = cov[:, 0, 0], cov[:, 0, 1], cov[:, 1, 1]
    half_tr = 0.5 * (a + d)
    disc = np.sqrt(np.maximum(0.25 * (a - d) ** 2 + b * b, 0.0))
    lam_small, lam_large = half_tr - disc, half_tr + disc
    # eigenvector of lam_small: (b, lam_small - a) or (lam_small - d, b); pick the better conditioned
    v1 = np.stack([b, lam_small - a], 1)
    v2 = np.stack([lam_small - d, b], 1)
    use2 = np.linalg.norm(v2, axis=1) > np.linalg.norm(v1, axis=1)
    v = np.where(use2[:, None], v2, v1)
    n = np.linalg.norm(v, axis=1)
    degenerate = n < 1e-12  # isotropic: any direction
    v = np.where(degenerate[:, None], np.array([1.0, 0.0]), v / np.where(degenerate, 1.0, n)[:, None])
    return lam_small, lam_large, v


def neighbourhoods(xy_m: np.ndarray, resolution_m: float) -> tuple[np.ndarray, np.ndarray, int]:
    """(cell index, point index) of every point within ``resolution_m`` of a cell's sample, and the cell count.

    Cells are the occupied squares of side ``resolution_m``; a cell's sample is the mean of its points.
    """
    from scipy.spatial import cKDTree

    xy = np.asarray(xy_m, np.float64)
    cell = np.floor(xy / resolution_m).astype(np.int64)
    cell -= cell.min(axis=0)
    _, inv = np.unique(cell[:, 0] * (int(cell[:, 1].max()) + 1) + cell[:, 1], return_inverse=True)
    n_cells = int(inv.max()) + 1
    cnt = np.bincount(inv, minlength=n_cells).astype(np.float64)
    samples = np.stack([np.bincount(inv, xy[:, 0], n_cells), np.bincount(inv, xy[:, 1], n_cells)], 1)
    samples /= cnt[:, None]
    pairs = cKDTree(samples).sparse_distance_matrix(cKDTree(xy), resolution_m, output_type="ndarray")
    return pairs["i"].astype(np.int64), pairs["j"].astype(np.int64), n_cells


def compute_surfels(
    xy_m: np.ndarray,
    intensity: np.ndarray,
    *,
    resolution_m: float,
    z_min: float,
    min_points: int = 6,
    max_condition: float = 1e5,
    neighbourhood: tuple[np.ndarray, np.ndarray, int] | None = None,
) -> Surfels:
    """Oriented surface points of the points ``xy_m`` [N, 2] with raw ``intensity`` [N].

    Batched: cell means by ``bincount``, neighbourhoods from one ``cKDTree.sparse_distance_matrix``.
    ``neighbourhood`` (from :func:`neighbourhoods`) reuses the pairs found for slightly different
    positions of the same points, e.g. before a refined motion compensation.
    """
    xy = np.asarray(xy_m, np.float64)
    if len(xy) < min_points:
        return Surfels.empty()
    w_pt = np.maximum(np.asarray(intensity, np.float64) - z_min, 1e-6)
    ci, pj, n_cells = neighbourhoods(xy, resolution_m) if neighbourhood is None else neighbourhood
    w = w_pt[pj]
    wsum = np.bincount(ci, w, n_cells)
    count = np.bincount(ci, minlength=n_cells)
    safe = np.where(wsum > 0, wsum, 1.0)
    px, py = xy[pj, 0], xy[pj, 1]
    mx = np.bincount(ci, w * px, n_cells) / safe
    my = np.bincount(ci, w * py, n_cells) / safe
    dx, dy = px - mx[ci], py - my[ci]
    sxx = np.bincount(ci, w * dx * dx, n_cells) / safe
    sxy = np.bincount(ci, w * dx * dy, n_cells) / safe
    syy = np.bincount(ci, w * dy * dy, n_cells) / safe
    cov = np.stack([np.stack([sxx, sxy], 1), np.stack([sxy, syy], 1)], 1)
    lam_s, lam_l, normal = eig2x2(cov)
    valid = (count >= min_points) & (lam_l > 0) & (lam_l < max_condition * np.maximum(lam_s, 0.0))
    return Surfels(
        mean_m=np.stack([mx, my], 1)[valid],
        normal=normal[valid],
        cov_m2=cov[valid],
        weight=wsum[valid],
        count=count[valid],
    )
