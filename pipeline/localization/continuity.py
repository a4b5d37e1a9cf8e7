"""The paper's continuity weighting: walls registered in earlier scans, and their side, weigh more.

A track is a wall that a registration used within the last ``memory_scans`` scans, with the side
(+1 left, -1 right of the vehicle) on which its points lay, once it is confirmed: used in
``confirm_scans`` scans, none more than ``memory_scans`` after the one before (the paper tracks the walls
"after registering the first few frames"; a single registration's wrong pairing then makes no track).
In the next association a point whose measured side (the sign of its y in the vehicle frame: a measurement, not the pose estimate)
agrees with a tracked wall's side prefers that wall (``bonus_m`` nearer) and weighs ``up_weight``;
a point that would pair with a tracked wall from the other side weighs ``down_weight`` and is
pushed away from it by the same bonus. A tracked wall seen from its own side also stays a candidate
``reach_m`` beyond the association gate (``max_distance_m``): the registration keeps following the
walls it followed, where the prediction has drifted off them by more than the gate, and where a
point has both a tracked wall and a nearer untracked one the choice between them is the bonus'.
``changed`` counts the points whose wall differs from the plain nearest-wall choice within the gate
(a point that only a tracked wall's reach associates counts as changed), ``contradicted`` the associations
weighed ``down_weight``.

A track's side (``side_of``) is either the majority side of the points registered to the wall, or the side of
the wall itself: of its segment's two ends in the vehicle frame at the predicted pose, none where they lie on
either side of the vehicle's heading line (a wall ahead or behind, whose points lie left and right alike).
"""

from __future__ import annotations

import numpy as np

from pipeline.config.localization import ContinuityParams, RegistrationParams
from pipeline.localization.registration import Association, candidate_pairs, nearest_per_point
from pipeline.localization.walls import WallMap


def point_sides(xy_vehicle: np.ndarray) -> np.ndarray:
    """[N] int8 side of points in the vehicle plane frame (x forward, y left): +1 left, -1 right."""
    return np.where(xy_vehicle[:, 1] >= 0, 1, -1).astype(np.int8)


def wall_sides(walls: WallMap, pose: np.ndarray) -> np.ndarray:
    """[W] int8 side of each wall from the vehicle at ``pose`` (x, y, yaw in the walls' frame): +1 when both ends
    of its segment lie to the left of the vehicle's heading line, -1 when both lie to the right, 0 otherwise."""
    left = np.array([-np.sin(pose[2]), np.cos(pose[2])])
    y0 = (walls.p0 - pose[:2]) @ left
    y1 = (walls.p1 - pose[:2]) @ left
    return np.where((y0 > 0) & (y1 > 0), 1, np.where((y0 < 0) & (y1 < 0), -1, 0)).astype(np.int8)


class ContinuityTracker:
    def __init__(self, cfg: ContinuityParams, n_walls: int):
        self.cfg = cfg
        self.side = np.zeros(n_walls, np.int8)  # the majority side at the wall's last use (0: never used)
        self.last = np.full(n_walls, -(10**9), np.int64)
        self.hits = np.zeros(n_walls, np.int64)  # scans that used the wall since its track last lapsed
        self.scan = 0
        self.changed = 0
        self.contradicted = 0

    def tracked(self) -> np.ndarray:
        """[W] bool: walls tracked at the current scan."""
        # hits >= confirm_scans >= 1 implies the wall was used, so it has a side
        return (self.scan - self.last <= self.cfg.memory_scans) & (self.hits >= self.cfg.confirm_scans)

    def associate(
        self, walls: WallMap, xy: np.ndarray, normal: np.ndarray, sides: np.ndarray, reg: RegistrationParams
    ) -> tuple[Association, np.ndarray]:
        """Association with the continuity preference and its per-association weights; sets ``changed``."""
        reach = self.cfg.reach_m
        wide = reg.model_copy(update={"max_distance_m": reg.max_distance_m + reach}) if reach > 0 else reg
        pi, wi, dist = candidate_pairs(walls, xy, normal, wide)
        tr = self.tracked()[wi] & (self.side[wi] != 0)  # a wall of no side (side_of: wall) is weighed as untracked
        same = tr & (self.side[wi] == sides[pi])
        contra = tr & ~same
        inside = dist <= reg.max_distance_m
        keep = inside | same  # beyond the gate only tracked walls from their own side
        pi, wi, dist, same, contra, inside = (v[keep] for v in (pi, wi, dist, same, contra, inside))
        score = dist - self.cfg.bonus_m * same + self.cfg.bonus_m * contra
        k = nearest_per_point(pi, wi, score)
        plain = np.flatnonzero(inside)[nearest_per_point(pi[inside], wi[inside], dist[inside])]
        plain_wall = np.full(len(xy), -1, np.int64)  # -1: no wall within the gate
        plain_wall[pi[plain]] = wi[plain]
        self.changed = int(np.count_nonzero(plain_wall[pi[k]] != wi[k]))
        self.contradicted = int(np.count_nonzero(contra[k]))
        w = np.where(same[k], self.cfg.up_weight, np.where(contra[k], self.cfg.down_weight, 1.0))
        return Association(pi[k], wi[k], dist[k]), w

    def update(self, a: Association | None, sides: np.ndarray, wall_side: np.ndarray | None = None) -> None:
        """After scan ``scan``: the walls of an accepted registration become (or stay) tracked with their side
        (``side_of``: the majority side of their points, or ``wall_side`` [W] of :func:`wall_sides`); then
        advance to the next scan."""
        if a is not None and len(a):
            used = np.unique(a.wall)
            lapsed = self.scan - self.last[used] > self.cfg.memory_scans
            self.hits[used] = np.where(lapsed, 0, self.hits[used]) + 1
            if self.cfg.side_of == "wall":
                if wall_side is None:
                    raise ValueError("continuity.side_of: wall needs the walls' sides (wall_sides)")
                self.side[used] = wall_side[used]
            else:
                vote = np.bincount(a.wall, weights=sides[a.point].astype(float), minlength=len(self.side))
                self.side[used] = np.where(vote[used] >= 0, 1, -1)
            self.last[used] = self.scan
        self.scan += 1
