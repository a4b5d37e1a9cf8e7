"""Triangle meshes of the world with per-face class, object id and material.

``MeshParts`` collects triangles as [F, 3, 3] float64 vertex arrays in the world frame plus
per-face SemanticKITTI raw class, object id and material index. Two static variants exist:
the LiDAR scene (tree canopies as porous clouds of small leaves) and the radar scene (canopies
as solid, low-poly ellipsoids, since the radar sees vegetation as a mass).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Polygon

from pipeline.sim.world import CURB_HEIGHT_M, SIDEWALK_M, World

#: the block top's edge strip lies this far (m) above the grid cells it overlaps near the curb (``_block_tris``)
STRIP_LIFT_M = 0.01

# material name -> (lidar reflectivity 0..1, radar reflectivity dB, radar penetrable)
MATERIALS: dict[str, tuple[float, float, bool]] = {
    "asphalt": (0.12, -32.0, False),
    "concrete": (0.35, 0.0, False),
    "brick": (0.30, -2.0, False),
    "glass": (0.08, 4.0, False),
    "metal": (0.55, 8.0, False),
    "wood": (0.25, -8.0, False),
    "foliage": (0.45, -10.0, True),
    "bark": (0.20, -12.0, False),
    "grass": (0.30, -28.0, False),
    "sidewalk": (0.30, -26.0, False),
    "skin": (0.25, -14.0, False),
    "paint": (0.45, 5.0, False),  # car bodies
}
MATERIAL_NAMES = list(MATERIALS)
MAT = {name: i for i, name in enumerate(MATERIAL_NAMES)}
LIDAR_REFLECTIVITY = np.array([MATERIALS[m][0] for m in MATERIAL_NAMES])
RADAR_REFLECTIVITY_DB = np.array([MATERIALS[m][1] for m in MATERIAL_NAMES])
RADAR_PENETRABLE = np.array([MATERIALS[m][2] for m in MATERIAL_NAMES])

# SemanticKITTI raw ids -> radar GT bit (1 vehicle, 2 vegetation, 4 building, 0 otherwise)
RADAR_BIT = np.zeros(256, dtype=np.uint8)
RADAR_BIT[[10, 18, 20]] = 1
RADAR_BIT[[70, 71]] = 2
RADAR_BIT[[50, 51]] = 4


@dataclass
class MeshParts:
    """Growing list of triangles with their attributes."""

    tris: list[np.ndarray] = field(default_factory=list)
    cls: list[np.ndarray] = field(default_factory=list)
    obj: list[np.ndarray] = field(default_factory=list)
    mat: list[np.ndarray] = field(default_factory=list)

    def add(self, tris: np.ndarray, raw_class: int, obj_id: int, material: str) -> None:
        tris = np.asarray(tris, dtype=np.float64).reshape(-1, 3, 3)
        n = len(tris)
        self.tris.append(tris)
        self.cls.append(np.full(n, raw_class, np.uint16))
        self.obj.append(np.full(n, obj_id, np.uint16))
        self.mat.append(np.full(n, MAT[material], np.uint8))

    def extend(self, other: MeshParts) -> None:
        self.tris += other.tris
        self.cls += other.cls
        self.obj += other.obj
        self.mat += other.mat

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(tris [F,3,3] float64, class [F] uint16, object [F] uint16, material [F] uint8)."""
        if not self.tris:
            return (np.zeros((0, 3, 3)), np.zeros(0, np.uint16), np.zeros(0, np.uint16), np.zeros(0, np.uint8))
        return (np.concatenate(self.tris), np.concatenate(self.cls), np.concatenate(self.obj),
                np.concatenate(self.mat))


def quads(p00: np.ndarray, p10: np.ndarray, p11: np.ndarray, p01: np.ndarray) -> np.ndarray:
    """Two triangles per quad; inputs [..., 3]; output [2 * n, 3, 3]."""
    p00, p10, p11, p01 = (np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in (p00, p10, p11, p01))
    t1 = np.stack([p00, p10, p11], 1)
    t2 = np.stack([p00, p11, p01], 1)
    return np.concatenate([t1, t2])


def box_tris(center: np.ndarray, yaw: float, size: np.ndarray, base_z: float) -> np.ndarray:
    """The 12 triangles of an oriented box standing at ``base_z`` (size = length, width, height)."""
    lx, ly, h = size[0] / 2, size[1] / 2, size[2]
    c, s = np.cos(yaw), np.sin(yaw)
    corners = np.array([[-lx, -ly], [lx, -ly], [lx, ly], [-lx, ly]])
    xy = corners @ np.array([[c, s], [-s, c]]) + np.asarray(center)[:2]
    lo = np.column_stack([xy, np.full(4, base_z)])
    hi = np.column_stack([xy, np.full(4, base_z + h)])
    walls = [quads(lo[k], lo[(k + 1) % 4], hi[(k + 1) % 4], hi[k]) for k in range(4)]
    top = quads(hi[0], hi[1], hi[2], hi[3])
    bottom = quads(lo[0], lo[3], lo[2], lo[1])
    return np.concatenate(walls + [top, bottom])


def prism_tris(xy: np.ndarray, radius: float, z0: float, z1: float, sides: int = 6) -> np.ndarray:
    ang = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.column_stack([xy[0] + radius * np.cos(ang), xy[1] + radius * np.sin(ang)])
    lo = np.column_stack([ring, np.full(sides, z0)])
    hi = np.column_stack([ring, np.full(sides, z1)])
    return quads(lo, np.roll(lo, -1, 0), np.roll(hi, -1, 0), hi)


def _ellipsoid(center: np.ndarray, radii: np.ndarray, subdiv: int = 1) -> np.ndarray:
    import trimesh

    ico = trimesh.creation.icosphere(subdivisions=subdiv)
    v = ico.vertices * radii + center
    return v[ico.faces]


def _wall_tris(poly: Polygon, z0: float, z1: float) -> np.ndarray:
    out = []
    for ring in [poly.exterior, *poly.interiors]:
        xy = np.asarray(ring.coords)
        lo = np.column_stack([xy, np.full(len(xy), z0)])
        hi = np.column_stack([xy, np.full(len(xy), z1)])
        out.append(quads(lo[:-1], lo[1:], hi[1:], hi[:-1]))
    return np.concatenate(out)


def _heightfield(world: World, x0: float, x1: float, y0: float, y1: float, step: float,
                 dz: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of the terrain over a rectangle and their centroids' xy."""
    xs = np.linspace(x0, x1, max(2, int(np.ceil((x1 - x0) / step)) + 1))
    ys = np.linspace(y0, y1, max(2, int(np.ceil((y1 - y0) / step)) + 1))
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = world.ground_z(X, Y) + dz
    P = np.stack([X, Y, Z], -1)
    tris = quads(P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:])
    return tris, tris[:, :, :2].mean(1)


def _block_tris(world: World, curb: Polygon, step: float = 4.0) -> tuple[np.ndarray, np.ndarray]:
    """Raised block top (sidewalk ring and lawns) following the terrain, and its curb faces.

    Returns (triangles, raw class per triangle: 48 sidewalk, 72 terrain, 40 for the curb face).
    """
    from shapely import contains_xy

    x0, y0, x1, y1 = curb.bounds
    tris, cxy = _heightfield(world, x0, x1, y0, y1, step, CURB_HEIGHT_M)
    # keep cells lying wholly inside; the strip below closes the gap up to the curb line exactly
    vx, vy = tris[:, :, 0].reshape(-1), tris[:, :, 1].reshape(-1)
    keep = contains_xy(curb, vx, vy).reshape(-1, 3).all(1)
    inner = curb.buffer(-SIDEWALK_M, join_style="mitre")
    tris, cxy = tris[keep], cxy[keep]
    cls = np.where(contains_xy(inner, cxy[:, 0], cxy[:, 1]), 72, 48).astype(np.uint16)
    # edge strip: fine sidewalk cells along the boundary so the raised surface reaches the curb
    ring = np.asarray(curb.exterior.coords)
    seg = []
    for a, b in zip(ring[:-1], ring[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / 2.0)))
        t = np.linspace(0, 1, n + 1)[:, None]
        seg.append(a + (b - a) * t)
    edge_pts = np.concatenate(seg)
    cen = np.asarray(curb.centroid.coords[0])
    inset = edge_pts + (cen - edge_pts) / np.linalg.norm(cen - edge_pts, axis=1, keepdims=True) * step * 1.5
    z_e = world.ground_z(edge_pts[:, 0], edge_pts[:, 1])
    z_i = world.ground_z(inset[:, 0], inset[:, 1])
    # the strip overlaps the cells near the curb: it lies STRIP_LIFT_M above them, so that no ray meets two surfaces
    # within the ray caster's rounding (which of two coincident surfaces a ray hits would depend on Embree's kernels)
    top_o = np.column_stack([edge_pts, z_e + CURB_HEIGHT_M + STRIP_LIFT_M])
    top_i = np.column_stack([inset, z_i + CURB_HEIGHT_M + STRIP_LIFT_M])
    bot_o = np.column_stack([edge_pts, z_e - 0.02])
    strip = quads(top_o[:-1], top_o[1:], top_i[1:], top_i[:-1])
    face = quads(bot_o[:-1], bot_o[1:], top_o[1:], top_o[:-1])
    tris = np.concatenate([tris, strip, face])
    cls = np.concatenate([cls, np.full(len(strip), 48, np.uint16), np.full(len(face), 48, np.uint16)])
    return tris, cls


def static_parts(world: World, *, radar: bool, foliage_density: float = 1.0, seed: int = 0) -> MeshParts:
    """Every static part of the city. ``radar`` selects solid canopies instead of porous leaves."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, 2]))
    parts = MeshParts()
    half = world.size_m / 2 + 160.0
    tris, _ = _heightfield(world, -half, half, -half, half, 5.0 if not radar else 10.0)
    parts.add(tris, 40, 0, "asphalt")
    for curb in world.curb_polygons:
        tris, cls = _block_tris(world, curb)
        for c, mat in ((48, "sidewalk"), (72, "grass")):
            sel = cls == c
            if sel.any():
                parts.add(tris[sel], c, 0, mat)
    for b in world.buildings:
        parts.add(_wall_tris(b.footprint, b.base_z_m, b.base_z_m + b.height_m), 50, b.obj_id, b.material)
    for t in world.trees:
        parts.add(prism_tris(t.xy, t.trunk_radius_m, t.base_z_m, t.base_z_m + t.trunk_height_m + 1.0), 71,
                  t.obj_id, "bark")
        center = np.array([t.xy[0], t.xy[1], t.base_z_m + t.trunk_height_m + t.canopy_radius_m[2]])
        if radar:
            parts.add(_ellipsoid(center, t.canopy_radius_m, 1), 70, t.obj_id, "foliage")
        else:
            parts.add(leaf_cloud(rng, center, t.canopy_radius_m, foliage_density), 70, t.obj_id, "foliage")
    for bx in world.boxes:
        parts.add(box_tris(bx.center_xy, bx.yaw_rad, bx.size_m, bx.base_z_m), bx.raw_class, bx.obj_id, bx.material)
    for p in world.poles:
        parts.add(prism_tris(p.xy, p.radius_m, p.base_z_m, p.base_z_m + p.height_m), p.raw_class, p.obj_id, "metal")
    return parts


def leaf_cloud(rng: np.random.Generator, center: np.ndarray, radii: np.ndarray, density: float = 1.0,
               leaf_m: float = 0.5, mean_free_path_m: float = 1.3) -> np.ndarray:
    """Random small triangles filling an ellipsoid so that rays travel ``mean_free_path_m`` on average.

    A leaf of area a seen at random orientation blocks a/2 on average; n leaves per m^3 give a mean
    free path of 1 / (n a / 2).
    """
    area = np.sqrt(3) / 4 * leaf_m**2
    vol = 4 / 3 * np.pi * float(np.prod(radii))
    n = int(vol * density / (mean_free_path_m * area / 2))
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    r = rng.random(n) ** (1 / 3)
    c = center + u * r[:, None] * radii
    a = rng.normal(size=(n, 3))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(a, rng.normal(size=(n, 3)))
    b /= np.linalg.norm(b, axis=1, keepdims=True)
    v0 = c + a * leaf_m * 0.577
    v1 = c + (-0.5 * a + 0.866 * b) * leaf_m * 0.577
    v2 = c + (-0.5 * a - 0.866 * b) * leaf_m * 0.577
    return np.stack([v0, v1, v2], 1)


def vehicle_tris(center_xy: np.ndarray, yaw: float, kind: str, base_z: float) -> list[tuple[np.ndarray, str]]:
    """Body and cabin boxes of a vehicle kind (car | van | truck | bus)."""
    c, s = np.cos(yaw), np.sin(yaw)
    fwd = np.array([c, s])
    if kind == "car":
        body = box_tris(center_xy, yaw, np.array([4.5, 1.8, 0.75]), base_z + 0.3)
        cabin = box_tris(center_xy - fwd * 0.3, yaw, np.array([2.4, 1.6, 0.55]), base_z + 1.05)
        return [(body, "paint"), (cabin, "glass")]
    if kind == "van":
        return [(box_tris(center_xy, yaw, np.array([5.2, 2.0, 1.8]), base_z + 0.3), "paint")]
    if kind == "truck":
        cab = box_tris(center_xy + fwd * 3.3, yaw, np.array([2.2, 2.4, 2.6]), base_z + 0.4)
        cargo = box_tris(center_xy - fwd * 1.2, yaw, np.array([6.5, 2.5, 3.2]), base_z + 0.5)
        return [(cab, "paint"), (cargo, "metal")]
    return [(box_tris(center_xy, yaw, np.array([12.0, 2.55, 2.9]), base_z + 0.35), "paint")]


VEHICLE_CLASS = {"car": 10, "van": 20, "truck": 18, "bus": 20}
VEHICLE_HALF_LENGTH = {"car": 2.3, "van": 2.6, "truck": 4.5, "bus": 6.0}
