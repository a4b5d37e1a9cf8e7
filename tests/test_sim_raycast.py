"""The ray caster: Embree's hit triangle, the distance in float64 from that triangle's plane."""

import numpy as np


def _wall(x_m: float) -> np.ndarray:
    """Two triangles of a wall in the plane x = x_m (vertices exact in float32)."""
    return np.array([[[x_m, -60, -20], [x_m, 60, -20], [x_m, 60, 20]], [[x_m, -60, -20], [x_m, 60, 20], [x_m, -60, 20]]])


def test_the_hit_distance_is_the_float64_plane_distance_not_embrees_float32_one():
    """Oblique rays onto a wall at x = 10.25 m: the distance is 10.25 / cos(angle) to float64 precision. Embree's
    float32 distance is off by ~1e-6 m, so a caster that returned it would fail the 1e-12 bound."""
    from pipeline.sim.raycast import RayScene

    scene = RayScene(_wall(10.25))
    ang = np.deg2rad(np.linspace(-70, 70, 141))
    el = np.deg2rad(np.linspace(-30, 30, 141))
    dirs = np.c_[np.cos(el) * np.cos(ang), np.cos(el) * np.sin(ang), np.sin(el)]
    origins = np.zeros((len(dirs), 3))
    dist, tri = scene.cast(origins, dirs)
    expect = 10.25 / dirs[:, 0]
    assert np.all(tri >= 0)
    assert np.max(np.abs(dist - expect)) < 1e-12
    raw = scene._scene.run(origins.astype(np.float32), dirs.astype(np.float32), output=1)["tfar"]
    assert np.max(np.abs(raw.astype(np.float64) - expect)) > 1e-7  # what the recomputation removes


def test_misses_ranges_and_an_empty_scene():
    from pipeline.sim.raycast import RayScene, nearest_of

    scene = RayScene(_wall(10.25))
    origins = np.zeros((3, 3))
    dirs = np.array([[1.0, 0, 0], [-1.0, 0, 0], [0.6, 0.8, 0]])  # hits at 10.25, misses, hits at 10.25 / 0.6
    dist, tri = scene.cast(origins, dirs)
    assert dist[0] == 10.25 and np.isinf(dist[1]) and tri[1] == -1
    assert abs(dist[2] - 10.25 / 0.6) < 1e-12
    d, t = scene.cast(origins, dirs, max_range_m=12.0)  # the range gate reads the recomputed distance
    assert d[0] == 10.25 and np.isinf(d[2]) and t[2] == -1
    d0, t0 = RayScene(np.zeros((0, 3, 3))).cast(origins, dirs)
    assert np.all(np.isinf(d0)) and np.all(t0 == -1)
    near = RayScene(_wall(5.0)).cast(origins, dirs)
    merged, _, second = nearest_of(dist, tri, *near)
    assert merged[0] == 5.0 and second[0] and not second[1]


def test_a_grazing_ray_keeps_embrees_distance():
    """A ray that grazes a triangle's plane is ill-conditioned for the plane distance; Embree's is kept."""
    from pipeline.sim.raycast import GRAZING_COS, RayScene

    scene = RayScene(_wall(10.25))
    o = np.array([[10.25 - 1e-9, 0.0, 0.0]])
    d = np.array([[1e-9, 1.0, 0.0]])
    d /= np.linalg.norm(d)
    assert abs(d[0, 0]) < GRAZING_COS
    out = scene._plane_distance(o, d, np.array([0]), np.array([7.0]))
    assert out[0] == 7.0
