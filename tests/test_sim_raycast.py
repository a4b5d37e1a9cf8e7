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
    raw, _ = scene.embree_hits(origins, dirs)
    assert np.max(np.abs(raw - expect)) > 1e-7  # what the recomputation removes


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
    out = scene.plane_distance(o, d, np.array([0]), np.array([7.0]))
    assert out[0] == 7.0


def test_the_float64_distance_does_not_depend_on_embrees_instruction_set():
    """The same rays through Embree capped at each instruction set this CPU has (SSE4.2 and AVX2 here; AVX-512 too
    on a CPU with it), on a small synthetic city. Embree's own float32 distances differ between the kernels on many
    rays (the difference two machines see); ``RayScene.cast``'s float64 distances are the same bytes on every ray
    whose triangle is the same, and the triangle differs on at most 1 ray in 10 000."""
    from pipeline.sim.dataset import city_parts
    from pipeline.sim.embree_isa import cpu_isas
    from pipeline.sim.raycast import RayScene

    isas = cpu_isas()
    assert len(isas) >= 2, f"an x86-64 CPU without AVX2 and FMA has one Embree kernel set only: {isas}"
    tris = city_parts(3, 250.0, 1.0)[0].arrays()[0]
    rng = np.random.default_rng(7)
    n = 30_000
    origins = np.c_[rng.uniform(-70, 70, (n, 2)), np.full(n, 1.8)]
    az, el = rng.uniform(0, 2 * np.pi, n), np.deg2rad(rng.uniform(-25, 15, n))
    dirs = np.c_[np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]
    runs = {}
    for isa in isas:
        scene = RayScene(tris, embree_config=f"max_isa={isa}")
        runs[isa] = (scene.embree_hits(origins, dirs)[0], *scene.cast(origins, dirs))
    ref_raw, ref_d, ref_t = runs[isas[0]]
    assert np.isfinite(ref_d).sum() > n / 2
    embree = RayScene(tris)  # the simulator's own path (embreex, the CPU's widest kernels)
    raw, _ = embree.embree_hits(origins, dirs)
    assert np.array_equal(raw, runs[isas[-1]][0])  # ... is the widest capped kernel set, bit for bit
    for isa in isas[1:]:
        raw, d, t = runs[isa]
        assert np.sum(raw != ref_raw) > n / 20, f"{isa}: the kernels should round Embree's distance differently"
        same = t == ref_t
        assert np.sum(~same) <= n // 10_000, f"{isa}: {np.sum(~same)} rays hit another triangle"
        assert np.array_equal(d[same], ref_d[same]), f"{isa}: float64 distances differ on the same triangles"


def test_a_sequence_is_the_same_bytes_under_sse42_and_avx2(tmp_path):
    """The tests' tiny sequence (3 s at rest, 14 m driven) written with Embree capped at SSE4.2 and at AVX2, the two
    kernel sets of every x86-64 CPU with AVX2: every file is the same bytes. (With Embree's own float32 distance,
    ``float64_distance=False``, 77 of its 222 files differ; AVX-512, where a CPU has it, is compared ray by ray in
    the test above and file by file in ``bench/raycast_isa.py``.)"""
    import functools
    import hashlib
    from unittest import mock

    from pipeline.sim import simulate_sequence
    from pipeline.sim.embree_isa import cpu_isas
    from pipeline.sim.profiles import tiny_profile
    from pipeline.sim.raycast import RayScene

    assert {"sse4.2", "avx2"} <= set(cpu_isas()), "the CPU must have AVX2 and FMA"
    cfg = tiny_profile(num_sequences=1)
    digests = {}
    for isa in ("sse4.2", "avx2"):
        out = tmp_path / isa
        out.mkdir()
        with mock.patch("pipeline.sim.writer.RayScene", functools.partial(RayScene, embree_config=f"max_isa={isa}")):
            seq = simulate_sequence(cfg, cfg.sequences[0], out, progress=False)
        digests[isa] = {p.relative_to(seq).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
                        for p in sorted(seq.rglob("*")) if p.is_file()}
    assert len(digests["avx2"]) > 100 and any(k.startswith("radar/") for k in digests["avx2"])
    differ = sorted(k for k, v in digests["sse4.2"].items() if digests["avx2"].get(k) != v)
    assert digests["sse4.2"].keys() == digests["avx2"].keys() and not differ, differ[:5]
