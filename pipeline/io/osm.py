"""Building outlines from an OpenStreetMap XML file, in UTM metres (no network).

A small reader for ``map.osm`` (closed ``building=*`` ways); for anything richer use osmnx's
``features_from_xml``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pipeline.errors import DataFormatError

UTM17N = "EPSG:32617"


def read_osm_buildings(path: str | Path, crs: str = UTM17N) -> list[np.ndarray]:
    """Closed building ways of ``path`` as [K, 2] (easting, northing) rings in ``crs``."""
    from pyproj import Transformer

    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise DataFormatError(path, f"cannot read OSM XML ({exc})") from exc
    ids, lat, lon = [], [], []
    for n in root.iter("node"):
        ids.append(int(n.get("id")))
        lat.append(float(n.get("lat")))
        lon.append(float(n.get("lon")))
    if not ids:
        return []
    to_utm = Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    e, no = to_utm.transform(np.asarray(lon), np.asarray(lat))
    index = {k: i for i, k in enumerate(ids)}
    xy = np.column_stack([e, no])
    rings = []
    for w in root.iter("way"):
        if not any(t.get("k") == "building" for t in w.iter("tag")):
            continue
        try:
            refs = [index[int(nd.get("ref"))] for nd in w.iter("nd")]
        except KeyError as exc:
            raise DataFormatError(path, f"way {w.get('id')} refers to a missing node {exc}") from None
        if len(refs) >= 4 and refs[0] == refs[-1]:
            rings.append(xy[refs])
    return rings
