"""OpenStreetMap XML of the synthetic city, with the flaws of real maps.

Building outlines are offset (a metre or two, per map and per building), simplified, and a few
buildings are missing or invented. Streets are ``highway=residential`` ways. Lat/lon come
from UTM zone 17N (EPSG:32617) via pyproj.
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
from shapely import affinity
from shapely.geometry import Polygon, box

from pipeline.atomic import write_text_atomic
from pipeline.sim.world import World

UTM17N = "EPSG:32617"


def flawed_footprints(world: World, rng: np.random.Generator, missing: float = 0.04, extra: float = 0.03,
                      offset_m: float = 1.5, simplify_m: float = 1.2) -> list[Polygon]:
    """The building outlines as the map has them (world frame)."""
    shift = rng.normal(0, 1, 2)
    shift = shift / np.linalg.norm(shift) * offset_m
    out = []
    for b in world.buildings:
        if rng.random() < missing:
            continue
        fp = b.footprint.simplify(simplify_m, preserve_topology=True)
        fp = affinity.translate(fp, *(shift + rng.normal(0, 0.3, 2)))
        out.append(fp)
    for _ in range(int(round(extra * len(world.buildings)))):
        curb = world.curb_polygons[int(rng.integers(len(world.curb_polygons)))]
        x0, y0, x1, y1 = curb.bounds
        c = rng.uniform([x0, y0], [x1, y1])
        fake = affinity.rotate(box(-6, -5, 6, 5), float(rng.uniform(0, 90)), origin=(0, 0))
        out.append(affinity.translate(fake, *c))
    return out


def write_osm(path: str | Path, world: World, seed: int) -> Path:
    """Write ``map.osm`` for ``world`` (buildings and streets)."""
    from pyproj import Transformer

    rng = np.random.default_rng(np.random.SeedSequence([seed, 9]))
    to_ll = Transformer.from_crs(UTM17N, "EPSG:4326", always_xy=True)
    o = world.origin
    nodes: list[str] = []
    ways: list[str] = []
    nid = [0]

    def add_nodes(xy: np.ndarray) -> list[int]:
        lon, lat = to_ll.transform(xy[:, 0] + o.easting_m, xy[:, 1] + o.northing_m)
        ids = []
        for la, lo in zip(lat, lon, strict=True):
            nid[0] += 1
            nodes.append(f'  <node id="{nid[0]}" version="1" lat="{la:.8f}" lon="{lo:.8f}"/>')
            ids.append(nid[0])
        return ids

    wid = 1_000_000
    for fp in flawed_footprints(world, rng):
        ring = np.asarray(fp.exterior.coords)[:-1]
        ids = add_nodes(ring)
        wid += 1
        refs = "".join(f'<nd ref="{i}"/>' for i in ids + ids[:1])
        ways.append(f'  <way id="{wid}" version="1">{refs}<tag k="building" v="yes"/></way>')
    g = world.streets
    node_ids = add_nodes(g.nodes_xy)
    for k, (a, b) in enumerate(g.edges):
        wid += 1
        name = quoteattr(f"Sim Street {k}")
        ways.append(f'  <way id="{wid}" version="1"><nd ref="{node_ids[a]}"/><nd ref="{node_ids[b]}"/>'
                    f'<tag k="highway" v="residential"/><tag k="name" v={name}/></way>')
    lon, lat = to_ll.transform(o.easting_m + np.array([-1, 1]) * world.size_m, o.northing_m + np.array([-1, 1])
                               * world.size_m)
    text = "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<osm version="0.6" generator="radseg simulate">',
        f'  <bounds minlat="{lat[0]:.7f}" minlon="{lon[0]:.7f}" maxlat="{lat[1]:.7f}" maxlon="{lon[1]:.7f}"/>',
        *nodes, *ways, "</osm>", ""])
    return write_text_atomic(path, text)
