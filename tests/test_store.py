"""Zarr stores: sharded, flat-keyed per-scan arrays read back exactly and hold few files."""

from __future__ import annotations

import numpy as np

from pipeline.radarseg.pipelining import BatchWriter
from pipeline.store import SCANS_PER_SHARD, Ragged, atomic_store, create_dense, open_store, write_dense, write_ragged


def _files(path):
    return [p for p in path.rglob("*") if p.is_file()]


def test_ragged_dense_and_batched_arrays_round_trip_in_few_files(tmp_path):
    rng = np.random.default_rng(0)
    S = 37
    scans = [rng.integers(0, 4, size=int(n), dtype=np.uint8) for n in rng.integers(0, 500, size=S)]
    dense = rng.normal(size=(S, 3, 5)).astype(np.float32)
    batched = rng.integers(0, 255, size=(S, 4, 6), dtype=np.uint8)
    path = tmp_path / "s.zarr"
    with atomic_store(path) as g:
        write_ragged(g, "label", scans)
        write_dense(g, "t_us", np.arange(S, dtype=np.int64))
        write_dense(g, "x", dense)
        arr = {"b": create_dense(g, "b", batched.shape, "uint8")}
        with BatchWriter(arr, batch=5) as w:       # rounded up to whole shards
            assert w.batch % SCANS_PER_SHARD == 0
            for i in range(S):
                w.add(i, {"b": batched[i]})
    g = open_store(path)
    r = Ragged(g, "label")
    assert len(r) == S and all(np.array_equal(r[i], scans[i]) for i in range(S))
    assert np.array_equal(g["t_us"][:], np.arange(S)) and np.array_equal(g["x"][:], dense)
    assert np.array_equal(g["b"][:], batched) and np.array_equal(g["b"][7], batched[7])
    assert g["b"].chunks == (1, 4, 6)                   # a reader still decodes one scan at a time
    # one chunk per scan would be 37 + 37 + 37 + 37 files; sharded and flat-keyed it is a handful
    assert len(_files(path)) < 20, sorted(str(p.relative_to(path)) for p in _files(path))
    assert not [p for p in path.rglob("*") if p.is_dir() and p.name == "c"]   # no folder per chunk index
