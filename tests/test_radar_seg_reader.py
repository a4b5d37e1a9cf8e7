"""Reader of segment_radar's masked radar store."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import DataFormatError
from pipeline.io.radar_seg import MaskedRadar
from pipeline.store import atomic_store, write_dense


def _store(path, n=4, shape=(8, 16)):
    rng = np.random.default_rng(0)
    t = 1_633_082_400_000_000 + np.arange(n, dtype=np.int64) * 250_000
    data = {
        m: rng.integers(0, 256, (n, *shape)).astype(np.uint8)
        for m in ("none_removed", "vehicle_removed", "only_building")
    }
    with atomic_store(path) as g:
        write_dense(g, "t_us", t)
        for m, d in data.items():
            write_dense(g, f"masked/{m}", d)
    return t, data


def test_lookup_by_time(tmp_path):
    t, data = _store(tmp_path / "radar_seg.zarr")
    r = MaskedRadar(tmp_path / "radar_seg.zarr", "only_building")
    assert np.array_equal(r.power(int(t[2]), (8, 16)), data["only_building"][2])
    with pytest.raises(DataFormatError, match="no scan at"):
        r.power(int(t[0]) + 1)
    with pytest.raises(DataFormatError, match="raw radar scan is"):
        r.power(int(t[0]), (8, 17))


def test_missing_store_or_variant(tmp_path):
    with pytest.raises(DataFormatError, match="does not exist"):
        MaskedRadar(tmp_path / "nope.zarr", "only_building")
    _store(tmp_path / "s.zarr")
    with pytest.raises(DataFormatError, match="masked/buildings"):
        MaskedRadar(tmp_path / "s.zarr", "buildings")
