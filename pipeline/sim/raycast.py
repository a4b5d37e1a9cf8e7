"""Ray casting with Embree (embreex): first hits of many rays against a triangle soup.

Coordinates are the local world frame (metres around the city origin) so float32 keeps
millimetre precision. ``RayScene.cast`` returns the hit distance and the triangle index.
"""

from __future__ import annotations

import numpy as np


class RayScene:
    """A static Embree scene over triangles [F, 3, 3] (world frame, metres)."""

    def __init__(self, tris: np.ndarray):
        from embreex import mesh_construction, rtcore_scene

        self.num_faces = int(len(tris))
        self._scene = rtcore_scene.EmbreeScene()
        if self.num_faces:
            mesh_construction.TriangleMesh(self._scene, np.ascontiguousarray(tris, dtype=np.float32))
            n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
            self.normals = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
        else:
            self.normals = np.zeros((0, 3))

    def cast(self, origins: np.ndarray, dirs: np.ndarray, max_range_m: float = np.inf
             ) -> tuple[np.ndarray, np.ndarray]:
        """First hits: (distance [N] float64, inf for a miss; triangle index [N] int64, -1 for a miss).

        ``dirs`` must be unit vectors.
        """
        n = len(origins)
        if self.num_faces == 0 or n == 0:
            return np.full(n, np.inf), np.full(n, -1, dtype=np.int64)
        res = self._scene.run(np.ascontiguousarray(origins, dtype=np.float32),
                              np.ascontiguousarray(dirs, dtype=np.float32), output=1)
        tri = res["primID"].astype(np.int64)
        dist = res["tfar"].astype(np.float64)
        miss = (tri < 0) | (dist > max_range_m)
        dist[miss] = np.inf
        tri[miss] = -1
        return dist, tri


def nearest_of(d1: np.ndarray, i1: np.ndarray, d2: np.ndarray, i2: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge the hits of two scenes: (distance, triangle index, True where scene 2 is nearer)."""
    second = d2 < d1
    return np.where(second, d2, d1), np.where(second, i2, i1), second
