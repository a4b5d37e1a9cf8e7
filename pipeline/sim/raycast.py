"""Ray casting with Embree (embreex): first hits of many rays against a triangle soup.

Coordinates are the local world frame (metres around the city origin) so float32 keeps
millimetre precision. ``RayScene.cast`` returns the hit distance and the triangle index.

Embree finds the hit triangle; the distance is then recomputed in float64 from that triangle's plane. Embree picks
its AVX2 or AVX-512 kernels from the CPU, embreex cannot cap them, and the two round the float32 distance
differently (``bench/raycast_agreement.py``: 445 of 770 hits on the default city) while agreeing on the triangle.
The recomputed distance is element-wise float64 arithmetic on the triangle's vertices and the ray, so it is the
same bytes on any CPU whose Embree reports the same triangle. The kernels can report another triangle where two
surfaces coincide to within their rounding, so the synthetic world keeps its surfaces apart (``meshes.STRIP_LIFT_M``).
``bench/raycast_isa.py`` compares Embree's instruction sets on one machine (``pipeline.sim.embree_isa``).
"""

from __future__ import annotations

import numpy as np

#: |cos| of the angle between a ray and its triangle's normal below which the plane distance is ill-conditioned
#: (the ray grazes the plane); Embree's own distance is kept there
GRAZING_COS = 1e-6


class RayScene:
    """A static Embree scene over triangles [F, 3, 3] (world frame, metres)."""

    def __init__(self, tris: np.ndarray, embree_config: str | None = None, float64_distance: bool = True):
        """``embree_config``: None casts with embreex (Embree's widest kernels, the simulator's path); a device
        configuration such as ``"max_isa=sse4.2"`` casts through ``pipeline.sim.embree_isa.IsaScene`` instead, one
        ray per call. ``float64_distance`` False returns Embree's own float32 distance. The simulator uses the
        defaults; the others are for probes (``bench/raycast_isa.py``, ``tests/test_sim_raycast.py``)."""
        self.num_faces = int(len(tris))
        self.float64_distance = float64_distance
        self._isa = None
        if self.num_faces:
            tris32 = np.ascontiguousarray(tris, dtype=np.float32)
            if embree_config is None:
                from embreex import mesh_construction, rtcore_scene

                self._scene = rtcore_scene.EmbreeScene()  # robust (watertight) by embreex's default
                mesh_construction.TriangleMesh(self._scene, tris32)
            else:
                from pipeline.sim.embree_isa import IsaScene

                self._isa = IsaScene(tris32, embree_config)
            v = tris32.astype(np.float64)  # the vertices Embree intersects
            n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
            self.normals = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
            nn = self.normals
            #: each triangle's plane n . x = offset, with the unit normal above
            self.offsets = nn[:, 0] * v[:, 0, 0] + nn[:, 1] * v[:, 0, 1] + nn[:, 2] * v[:, 0, 2]
        else:
            self.normals = np.zeros((0, 3))
            self.offsets = np.zeros(0)

    def embree_hits(self, origins: np.ndarray, dirs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Embree's own answer: (float32 distance as float64, inf for a miss; triangle index, -1 for a miss)."""
        o32 = np.ascontiguousarray(origins, dtype=np.float32)
        d32 = np.ascontiguousarray(dirs, dtype=np.float32)
        if self._isa is not None:
            return self._isa.first_hits(o32, d32)
        res = self._scene.run(o32, d32, output=1)
        tri = res["primID"].astype(np.int64)
        return np.where(tri >= 0, res["tfar"].astype(np.float64), np.inf), np.where(tri >= 0, tri, -1)

    def cast(self, origins: np.ndarray, dirs: np.ndarray, max_range_m: float = np.inf
             ) -> tuple[np.ndarray, np.ndarray]:
        """First hits: (distance [N] float64, inf for a miss; triangle index [N] int64, -1 for a miss).

        ``dirs`` must be unit vectors. The distance is that of the hit triangle's plane along the ray, in float64
        (Embree's float32 distance only where the ray grazes the plane).
        """
        n = len(origins)
        if self.num_faces == 0 or n == 0:
            return np.full(n, np.inf), np.full(n, -1, dtype=np.int64)
        dist, tri = self.embree_hits(origins, dirs)
        if self.float64_distance:
            hit = np.flatnonzero(tri >= 0)
            dist[hit] = self.plane_distance(np.asarray(origins, np.float64)[hit], np.asarray(dirs, np.float64)[hit],
                                            tri[hit], dist[hit])
        miss = (tri < 0) | (dist > max_range_m)
        dist[miss] = np.inf
        tri[miss] = -1
        return dist, tri

    def plane_distance(self, o: np.ndarray, d: np.ndarray, tri: np.ndarray, fallback: np.ndarray) -> np.ndarray:
        """Distance along each ray (origin ``o``, unit direction ``d``) to the plane of triangle ``tri``, written
        out element by element so that no reduction's summation order depends on the CPU."""
        nrm = self.normals[tri]
        den = nrm[:, 0] * d[:, 0] + nrm[:, 1] * d[:, 1] + nrm[:, 2] * d[:, 2]
        num = self.offsets[tri] - (nrm[:, 0] * o[:, 0] + nrm[:, 1] * o[:, 1] + nrm[:, 2] * o[:, 2])
        ok = np.abs(den) > GRAZING_COS
        return np.where(ok, num / np.where(ok, den, 1.0), fallback)


def nearest_of(d1: np.ndarray, i1: np.ndarray, d2: np.ndarray, i2: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Merge the hits of two scenes: (distance, triangle index, True where scene 2 is nearer)."""
    second = d2 < d1
    return np.where(second, d2, d1), np.where(second, i2, i1), second
