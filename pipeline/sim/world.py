"""The procedural city: street graph, blocks, buildings, vegetation and street furniture.

Everything is in the local world frame ``w``: metres east (x), north (y) and up (z) of the
city origin (``CityOrigin``); ENU/UTM coordinates are ``w`` plus the origin's easting,
northing and altitude. Deterministic from the world seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely import affinity
from shapely.geometry import LineString, Polygon, box

ROAD_HALF_WIDTH_M = 6.0  # centre line to curb: 3.5 m lane + 2.5 m parking
LANE_OFFSET_M = 1.75  # lane centre right of the centre line
PARKING_OFFSET_M = 4.8  # parked car centre right of the centre line
SIDEWALK_M = 3.0
CURB_HEIGHT_M = 0.15


@dataclass(frozen=True)
class CityOrigin:
    """Where the local frame sits: UTM 17N easting/northing/altitude (metres) of ``w = 0``."""

    easting_m: float = 622_000.0
    northing_m: float = 4_848_500.0  # about 43.78 N, -79.47 E (north Toronto)
    altitude_m: float = 170.0


@dataclass
class Terrain:
    """Gentle hills: height above the origin altitude as a sum of long-wavelength sinusoids."""

    amp_m: np.ndarray
    kx: np.ndarray
    ky: np.ndarray
    phase: np.ndarray

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        arg = x[..., None] * self.kx + y[..., None] * self.ky + self.phase
        return np.sum(self.amp_m * np.sin(arg), axis=-1)

    def gradient(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        c = self.amp_m * np.cos(x[..., None] * self.kx + y[..., None] * self.ky + self.phase)
        return np.sum(c * self.kx, -1), np.sum(c * self.ky, -1)


@dataclass
class Building:
    footprint: Polygon  # world xy
    height_m: float
    base_z_m: float
    material: str  # brick | concrete | glass
    obj_id: int


@dataclass
class Tree:
    xy: np.ndarray  # [2]
    trunk_radius_m: float
    trunk_height_m: float  # canopy base above ground
    canopy_radius_m: np.ndarray  # [3] ellipsoid semi-axes
    base_z_m: float
    obj_id: int


@dataclass
class BoxObject:
    """An oriented box standing on the ground: hedges, fence panels, sign plates."""

    center_xy: np.ndarray  # [2]
    yaw_rad: float
    size_m: np.ndarray  # [3] length (along yaw), width, height
    base_z_m: float  # bottom of the box
    raw_class: int  # SemanticKITTI raw id
    material: str
    obj_id: int


@dataclass
class Pole:
    xy: np.ndarray
    radius_m: float
    height_m: float
    base_z_m: float
    raw_class: int
    obj_id: int


@dataclass
class StreetGraph:
    """Junctions (nodes) and two-way streets (edges) between them."""

    nodes_xy: np.ndarray  # [N, 2]
    edges: np.ndarray  # [E, 2] node indices
    grid_shape: tuple[int, int]

    def neighbours(self, n: int) -> list[int]:
        out = [int(b) for a, b in self.edges if a == n] + [int(a) for a, b in self.edges if b == n]
        return sorted(out)


@dataclass
class World:
    origin: CityOrigin
    size_m: float
    terrain: Terrain
    streets: StreetGraph
    curb_polygons: list[Polygon]  # raised blocks (sidewalk + lots), world xy
    buildings: list[Building] = field(default_factory=list)
    trees: list[Tree] = field(default_factory=list)
    boxes: list[BoxObject] = field(default_factory=list)
    poles: list[Pole] = field(default_factory=list)
    next_obj_id: int = 1

    def new_id(self) -> int:
        self.next_obj_id += 1
        return self.next_obj_id - 1

    def ground_z(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return self.terrain.height(x, y)


def _grid_lines(rng: np.random.Generator, half: float) -> np.ndarray:
    lines = [-half]
    while lines[-1] < half - 60:
        lines.append(lines[-1] + rng.uniform(70.0, 125.0))
    lines[-1] = min(lines[-1], half)
    return np.array(lines)


def _footprint(rng: np.random.Generator, width: float, depth: float) -> Polygon:
    """A footprint in the lot frame (x along the street, y away from it), origin at the lot's front centre."""
    kind = rng.choice(["rect", "L", "U", "chamfer", "step"], p=[0.3, 0.25, 0.15, 0.15, 0.15])
    w2 = width / 2
    rect = box(-w2, 0.0, w2, depth)
    if kind == "L":
        cut = box(rng.uniform(-w2 * 0.2, w2 * 0.4), depth * rng.uniform(0.35, 0.6), w2 + 1, depth + 1)
        return rect.difference(cut)
    if kind == "U" and width > 16 and depth > 12:
        cut = box(-w2 * 0.45, depth * 0.5, w2 * 0.45, depth + 1)
        return rect.difference(cut)
    if kind == "chamfer":
        c = min(width, depth) * rng.uniform(0.15, 0.3)
        return Polygon([(-w2 + c, 0), (w2 - c, 0), (w2, c), (w2, depth), (-w2, depth), (-w2, c)])
    if kind == "step":
        return rect.union(box(-w2 * 0.6, -rng.uniform(1.5, 3.5), w2 * 0.3, 1.0))
    return rect


def build_world(seed: int, size_m: float = 600.0, vegetation: float = 1.0) -> World:
    """Generate the city from ``seed`` (same seed -> same world)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
    half = size_m / 2
    terrain = Terrain(
        amp_m=rng.uniform(0.8, 2.5, 3),
        kx=rng.uniform(-1, 1, 3) * 2 * np.pi / rng.uniform(400, 900, 3),
        ky=rng.uniform(-1, 1, 3) * 2 * np.pi / rng.uniform(400, 900, 3),
        phase=rng.uniform(0, 2 * np.pi, 3),
    )
    gx, gy = _grid_lines(rng, half), _grid_lines(rng, half)
    nx, ny = len(gx), len(gy)
    xx, yy = np.meshgrid(gx, gy, indexing="ij")
    nodes = np.stack([xx, yy], -1) + rng.uniform(-4, 4, (nx, ny, 2))
    nodes_flat = nodes.reshape(-1, 2)
    edges = []
    for i in range(nx):
        for j in range(ny):
            if i + 1 < nx:
                edges.append((i * ny + j, (i + 1) * ny + j))
            if j + 1 < ny:
                edges.append((i * ny + j, i * ny + j + 1))
    streets = StreetGraph(nodes_flat, np.array(edges, dtype=np.int64), (nx, ny))
    world = World(CityOrigin(), size_m, terrain, streets, [])

    for i in range(nx - 1):
        for j in range(ny - 1):
            quad = Polygon([nodes[i, j], nodes[i + 1, j], nodes[i + 1, j + 1], nodes[i, j + 1]])
            curb = quad.buffer(-ROAD_HALF_WIDTH_M, join_style="mitre")
            if curb.is_empty or curb.area < 400:
                continue
            world.curb_polygons.append(curb)
            _populate_block(world, rng, curb, vegetation)
    return world


def _populate_block(world: World, rng: np.random.Generator, curb: Polygon, vegetation: float) -> None:
    """Buildings along each side of the block, with trees, hedges, fences, poles and signs between."""
    lots = curb.buffer(-SIDEWALK_M, join_style="mitre")
    placed: list[Polygon] = []
    coords = np.asarray(curb.exterior.coords)[:-1]
    if curb.exterior.is_ccw is False:
        coords = coords[::-1]
    centroid = np.asarray(curb.centroid.coords[0])
    for k in range(len(coords)):
        a, b = coords[k], coords[(k + 1) % len(coords)]
        side = b - a
        length = float(np.linalg.norm(side))
        u = side / length
        inward = np.array([-u[1], u[0]])
        if np.dot(centroid - a, inward) < 0:
            inward = -inward
        yaw = float(np.arctan2(u[1], u[0]))
        # street furniture on the sidewalk (1 m inside the curb)
        s = rng.uniform(4, 15)
        while s < length - 4:
            p = a + u * s + inward * 0.8
            r = rng.random()
            z = float(world.ground_z(*p)) + CURB_HEIGHT_M
            if r < 0.45 * vegetation:
                _add_tree(world, rng, p, z, street=True)
            elif r < 0.65:
                world.poles.append(Pole(p, 0.12, rng.uniform(6, 9), z, 80, world.new_id()))
            elif r < 0.75:
                world.poles.append(Pole(p, 0.04, 2.2, z, 80, world.new_id()))
                world.boxes.append(BoxObject(p + inward * 0.05, yaw, np.array([0.7, 0.05, 0.7]), z + 2.0, 81,
                                             "metal", world.new_id()))
            s += rng.uniform(9, 20)
        # lots: walk along the side
        s = rng.uniform(2, 8)
        while s < length - 10:
            width = rng.uniform(10, 22) if rng.random() < 0.75 else rng.uniform(22, 34)
            if s + width > length - 4:
                break
            depth = rng.uniform(10, 26)
            setback = rng.uniform(1.5, 9.0)
            mid = a + u * (s + width / 2) + inward * (SIDEWALK_M + setback)
            r = rng.random()
            if r < 0.8:
                fp = _footprint(rng, width, depth)
                fp = affinity.rotate(fp, yaw + rng.normal(0, 0.04), origin=(0, 0), use_radians=True)
                fp = affinity.translate(fp, *mid)
                # the lot frame's +y must point into the block: flip if rotation put it outward
                if np.dot(np.asarray(fp.centroid.coords[0]) - mid, inward) < 0:
                    fp = affinity.rotate(fp, np.pi, origin=tuple(mid), use_radians=True)
                fp = fp.simplify(0.05)
                if fp.is_valid and lots.contains(fp) and not any(fp.buffer(1.0).intersects(q) for q in placed):
                    xy = np.asarray(fp.exterior.coords)
                    base = float(world.ground_z(xy[:, 0], xy[:, 1]).min()) - 0.3
                    h = rng.uniform(4, 14) if rng.random() < 0.6 else rng.uniform(14, 40)
                    mat = str(rng.choice(["brick", "concrete", "glass"], p=[0.45, 0.35, 0.2]))
                    world.buildings.append(Building(fp, float(h), base, mat, world.new_id()))
                    placed.append(fp)
                    # hedge or fence along the front
                    fr = rng.random()
                    front = a + u * (s + width / 2) + inward * (SIDEWALK_M + 0.6)
                    z = float(world.ground_z(*front)) + CURB_HEIGHT_M
                    if fr < 0.3 * vegetation:
                        world.boxes.append(BoxObject(front, yaw, np.array([width * 0.8, rng.uniform(0.7, 1.2),
                                                     rng.uniform(0.9, 1.8)]), z, 70, "foliage", world.new_id()))
                    elif fr < 0.5:
                        _add_fence(world, rng, front, yaw, u, width * 0.9, z)
            else:
                for _ in range(int(rng.integers(1, 4) * vegetation + 0.5)):
                    p = mid + u * rng.uniform(-width / 3, width / 3) + inward * rng.uniform(0, depth / 2)
                    if lots.contains(_pt(p)) and not any(q.buffer(4).contains(_pt(p)) for q in placed):
                        _add_tree(world, rng, p, float(world.ground_z(*p)) + CURB_HEIGHT_M, street=False)
                if rng.random() < 0.5:
                    front = a + u * (s + width / 2) + inward * (SIDEWALK_M + 0.4)
                    _add_fence(world, rng, front, yaw, u, width * 0.9,
                               float(world.ground_z(*front)) + CURB_HEIGHT_M)
            s += width + rng.uniform(1, 5)


def _pt(p: np.ndarray):
    from shapely.geometry import Point

    return Point(float(p[0]), float(p[1]))


def _add_tree(world: World, rng: np.random.Generator, p: np.ndarray, z: float, street: bool) -> None:
    rc = rng.uniform(1.8, 3.2) if street else rng.uniform(2.5, 5.0)
    world.trees.append(Tree(np.asarray(p, dtype=np.float64), rng.uniform(0.12, 0.3), rng.uniform(2.0, 3.5),
                            np.array([rc, rc * rng.uniform(0.85, 1.15), rc * rng.uniform(0.8, 1.3)]), z,
                            world.new_id()))


def _add_fence(world: World, rng: np.random.Generator, center: np.ndarray, yaw: float, u: np.ndarray,
               length: float, z: float) -> None:
    """A fence as panels of about 2.5 m with posts; metal or wood."""
    n = max(1, int(length / 2.5))
    h = rng.uniform(1.1, 2.0)
    mat = str(rng.choice(["metal", "wood"]))
    oid = world.new_id()
    for k in range(n):
        c = center + u * ((k + 0.5) * length / n - length / 2)
        world.boxes.append(BoxObject(c, yaw, np.array([length / n - 0.05, 0.05, h]), z, 51, mat, oid))


def street_centerline(world: World, a: int, b: int) -> LineString:
    return LineString([world.streets.nodes_xy[a], world.streets.nodes_xy[b]])


def box_footprint(bx: BoxObject) -> Polygon:
    """The xy outline of an oriented box (world frame)."""
    lx, ly = bx.size_m[0] / 2, bx.size_m[1] / 2
    fp = affinity.rotate(box(-lx, -ly, lx, ly), bx.yaw_rad, origin=(0, 0), use_radians=True)
    return affinity.translate(fp, float(bx.center_xy[0]), float(bx.center_xy[1]))


def building_class_outlines(world: World):
    """Outlines (shapely lines, world xy) of every structure of the building class: walls and fences.

    The four-class taxonomy maps SemanticKITTI building (50) and fence (51) to building (SPEC §1).
    """
    from shapely.ops import unary_union

    rings = [b.footprint.exterior for b in world.buildings]
    rings += [box_footprint(bx).exterior for bx in world.boxes if bx.raw_class == 51]
    return unary_union(rings)
