"""Per-drive actors: parked cars, moving vehicles that keep their lane, pedestrians.

Parked cars and standing pedestrians are static for a drive; moving vehicles and walking
pedestrians are meshed per time by :func:`dynamic_parts`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.sim.meshes import VEHICLE_CLASS, MeshParts, box_tris, vehicle_tris
from pipeline.sim.trajectory import Drive, DriveStyle, random_route
from pipeline.sim.world import PARKING_OFFSET_M, ROAD_HALF_WIDTH_M, SIDEWALK_M, World


@dataclass
class Mover:
    drive: Drive
    kind: str
    obj_id: int
    t0_s: float  # drive time at sequence time 0


@dataclass
class Walker:
    start_xy: np.ndarray
    direction: np.ndarray  # unit [2]
    length_m: float
    speed_mps: float
    phase_s: float
    obj_id: int


@dataclass
class Actors:
    static: MeshParts
    movers: list[Mover]
    walkers: list[Walker]


def _kind(rng: np.random.Generator, moving: bool) -> str:
    if moving:
        return str(rng.choice(["car", "van", "truck", "bus"], p=[0.7, 0.15, 0.08, 0.07]))
    return str(rng.choice(["car", "van"], p=[0.85, 0.15]))


def make_actors(world: World, rng: np.random.Generator, density: float, duration_s: float,
                first_id: int = 40000) -> Actors:
    """Parked cars along the curbs, moving vehicles and pedestrians, scaled by ``density``."""
    static = MeshParts()
    oid = first_id
    nodes = world.streets.nodes_xy
    for a, b in world.streets.edges:
        pa, pb = nodes[a], nodes[b]
        d = pb - pa
        length = float(np.linalg.norm(d))
        u = d / length
        for side in (1.0, -1.0):
            right = np.array([u[1], -u[0]]) * side
            yaw = float(np.arctan2(u[1], u[0])) + (0.0 if side > 0 else np.pi)
            s = 14.0 + rng.uniform(0, 6)
            while s < length - 14.0:
                if rng.random() < 0.45 * density:
                    kind = _kind(rng, moving=False)
                    c = pa + u * s + right * (PARKING_OFFSET_M + rng.normal(0, 0.1))
                    z = float(world.ground_z(*c))
                    for tris, mat in vehicle_tris(c, yaw + rng.normal(0, 0.03), kind, z):
                        static.add(tris, VEHICLE_CLASS[kind], oid, mat)
                    oid += 1
                s += rng.uniform(6.0, 9.0)
            # standing pedestrians on the sidewalk
            for _ in range(rng.poisson(0.4 * density)):
                c = pa + u * rng.uniform(10, length - 10) + right * (ROAD_HALF_WIDTH_M + rng.uniform(0.5, SIDEWALK_M))
                static.add(box_tris(c, rng.uniform(0, np.pi), np.array([0.45, 0.35, 1.7]),
                                    float(world.ground_z(*c)) + 0.15), 30, oid, "skin")
                oid += 1
    movers = []
    n_move = int(round(len(world.streets.edges) * 0.18 * density))
    style = DriveStyle(v_max_mps=11.0, stop_prob=0.5, height_m=0.0)
    for _ in range(n_move):
        route = random_route(world, rng, 13.0 * duration_s + 200.0)
        drive = Drive(world, route, rng, style)
        movers.append(Mover(drive, _kind(rng, moving=True), oid, rng.uniform(0, 20)))
        oid += 1
    walkers = []
    for _ in range(int(round(len(world.streets.edges) * 0.3 * density))):
        a, b = world.streets.edges[rng.integers(len(world.streets.edges))]
        pa, pb = nodes[a], nodes[b]
        u = (pb - pa) / np.linalg.norm(pb - pa)
        right = np.array([u[1], -u[0]]) * rng.choice([-1.0, 1.0])
        start = pa + u * 12 + right * (ROAD_HALF_WIDTH_M + rng.uniform(0.8, SIDEWALK_M - 0.5))
        walkers.append(Walker(start, u, float(np.linalg.norm(pb - pa)) - 24, rng.uniform(0.9, 1.6),
                              rng.uniform(0, 100), oid))
        oid += 1
    return Actors(static, movers, walkers)


_TEMPLATES: dict[str, list[tuple[np.ndarray, str]]] = {}
PEDESTRIAN_SIZE_M = np.array([0.45, 0.35, 1.7])


def _template(kind: str) -> list[tuple[np.ndarray, str]]:
    """Triangles of an actor kind in its own frame (at the origin, yaw 0, on z = 0), built once."""
    if kind not in _TEMPLATES:
        if kind == "pedestrian":
            _TEMPLATES[kind] = [(box_tris(np.zeros(2), 0.0, PEDESTRIAN_SIZE_M, 0.15), "skin")]
        else:
            _TEMPLATES[kind] = vehicle_tris(np.zeros(2), 0.0, kind, 0.0)
    return _TEMPLATES[kind]


def _place(tris: np.ndarray, xy: np.ndarray, yaw: float, z: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return tris @ R.T + np.array([xy[0], xy[1], z])


def dynamic_parts(world: World, actors: Actors, t_s: float, ego_xy: np.ndarray, clear_m: float = 7.0) -> MeshParts:
    """Meshes of the moving vehicles and walking pedestrians at sequence time ``t_s``.

    Vehicles within ``clear_m`` of the ego vehicle are left out (the simulator has no collision
    avoidance; a car overlapping the ego would blind the sensors).
    """
    parts = MeshParts()
    for m in actors.movers:
        tt = np.array([min(t_s + m.t0_s, m.drive.duration_s)])
        xy, h = m.drive.planar(tt)
        if np.linalg.norm(xy[0] - ego_xy) < clear_m:
            continue
        z = float(world.ground_z(*xy[0]))
        for tris, mat in _template(m.kind):
            parts.add(_place(tris, xy[0], float(h[0]), z), VEHICLE_CLASS[m.kind], m.obj_id, mat)
    for w in actors.walkers:
        d = (t_s + w.phase_s) * w.speed_mps % (2 * w.length_m)
        d = d if d < w.length_m else 2 * w.length_m - d
        c = w.start_xy + w.direction * d
        (tris, mat), = _template("pedestrian")
        parts.add(_place(tris, c, float(np.arctan2(w.direction[1], w.direction[0])), float(world.ground_z(*c))),
                  30, w.obj_id, mat)
    return parts
