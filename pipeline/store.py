"""Zarr helpers shared by every stage: per-sequence stores, ragged per-scan arrays, atomic writes.

Layout of a ragged array ``name`` inside a group: ``name/values`` holds every scan's rows
concatenated along axis 0, ``name/offsets`` ([S + 1] int64) where scan i is
``values[offsets[i]:offsets[i + 1]]``. Per-scan arrays are chunked one scan per chunk (so a reader
decodes only the scan it asks for), and the chunks are grouped into **shards**, one file per
``SCANS_PER_SHARD`` scans, with flat chunk keys (``3.0.0``, no folder per chunk index). A default
world's stores hold about 70 000 files one chunk per file, and DVC walks every one of them on each
``dvc status``; sharded they hold about 2 000. Everything is zstd-compressed (Blosc, byte shuffle).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import zarr
from zarr.codecs import BloscCodec

from pipeline.atomic import atomic_path
from pipeline.errors import DataFormatError

SCANS_PER_SHARD = 16        # dense [S, ...] arrays written scan by scan (BatchWriter writes whole shards)
RAGGED_SCANS_PER_SHARD = 64  # ragged values, written in one go
SMALL_CHUNK_BYTES = 4 << 20  # arrays of small rows (t_us) are chunked this many bytes at a time
FLAT_KEYS = {"name": "v2", "separator": "."}


def zstd(level: int = 3) -> BloscCodec:
    return BloscCodec(cname="zstd", clevel=level, shuffle="shuffle")


@contextlib.contextmanager
def atomic_store(path: str | Path) -> Iterator[zarr.Group]:
    """Create a zarr group in a temporary folder beside ``path``; rename it into place on success."""
    with atomic_path(path, is_dir=True) as tmp:
        yield zarr.open_group(str(tmp), mode="w")


def open_store(path: str | Path) -> zarr.Group:
    """Open an existing store read-only, with a clear error if it is missing or not zarr."""
    path = Path(path)
    if not path.exists():
        raise DataFormatError(path, "zarr store does not exist (run the stage that writes it first)")
    try:
        return zarr.open_group(str(path), mode="r")
    except Exception as exc:  # zarr raises several types for a folder that is not a store
        raise DataFormatError(path, f"not a zarr store ({type(exc).__name__}: {exc})") from exc


def write_ragged(group: zarr.Group, name: str, scans: Sequence[np.ndarray], *, level: int = 3) -> None:
    """Store per-scan arrays of equal trailing shape and dtype as ``name/values`` + ``name/offsets``."""
    if len(scans) == 0:
        raise ValueError(f"{name}: no scans to write")
    trailing = {a.shape[1:] for a in scans}
    dtypes = {np.asarray(a).dtype for a in scans}
    if len(trailing) != 1 or len(dtypes) != 1:
        raise ValueError(f"{name}: scans differ in trailing shape {trailing} or dtype {dtypes}")
    lengths = np.array([len(a) for a in scans], dtype=np.int64)
    offsets = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    values = np.concatenate([np.asarray(a) for a in scans], axis=0)
    chunk0 = int(max(1, lengths.max()))
    sub = group.require_group(name)
    sub.create_array("values", data=values, chunks=(chunk0, *values.shape[1:]),
                     shards=(chunk0 * RAGGED_SCANS_PER_SHARD, *values.shape[1:]), compressors=zstd(level),
                     chunk_key_encoding=FLAT_KEYS)
    sub.create_array("offsets", data=offsets, chunks=(len(offsets),), compressors=zstd(level),
                     chunk_key_encoding=FLAT_KEYS)


class Ragged:
    """Read access to a ragged array: ``len(r)`` scans, ``r[i]`` the rows of scan i."""

    def __init__(self, group: zarr.Group, name: str):
        try:
            sub = group[name]
            self.values = sub["values"]
            self.offsets = np.asarray(sub["offsets"][:], dtype=np.int64)
        except KeyError:
            raise DataFormatError(Path(str(group.store)) / name, "ragged array is missing (values/offsets)") from None
        if self.offsets[-1] != self.values.shape[0] or np.any(np.diff(self.offsets) < 0):
            raise DataFormatError(Path(str(group.store)) / name,
                                  f"offsets end at {self.offsets[-1]} but values has {self.values.shape[0]} rows")

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def __getitem__(self, i: int) -> np.ndarray:
        if not -len(self) <= i < len(self):
            raise IndexError(i)
        i %= len(self)
        return np.asarray(self.values[self.offsets[i]: self.offsets[i + 1]])

    def all(self) -> np.ndarray:
        return np.asarray(self.values[:])


def write_dense(group: zarr.Group, name: str, data: np.ndarray, *, level: int = 3) -> zarr.Array:
    """Store a [S, ...] array: one scan per chunk, sharded; small rows (e.g. ``t_us``) in few chunks."""
    data = np.asarray(data)
    row_bytes = max(1, data.dtype.itemsize * int(np.prod(data.shape[1:], dtype=np.int64)))
    trailing = data.shape[1:]
    if row_bytes * SCANS_PER_SHARD <= SMALL_CHUNK_BYTES:
        rows = int(max(1, min(len(data), SMALL_CHUNK_BYTES // row_bytes)))
        return group.create_array(name, data=data, chunks=(rows, *trailing), compressors=zstd(level),
                                  chunk_key_encoding=FLAT_KEYS)
    return group.create_array(name, data=data, chunks=(1, *trailing), shards=(SCANS_PER_SHARD, *trailing),
                              compressors=zstd(level), chunk_key_encoding=FLAT_KEYS)


def create_dense(group: zarr.Group, name: str, shape: tuple[int, ...], dtype: str | np.dtype,
                 *, level: int = 3) -> zarr.Array:
    """An empty [S, ...] array chunked one scan per chunk, ``SCANS_PER_SHARD`` scans per shard file.

    Write it a whole shard at a time (``pipeline.radarseg.pipelining.BatchWriter`` does): a write of
    part of a shard reads and rewrites the shard. Every chunk is written even when it is all zeros:
    zarr's emptiness check costs about twice the compression of a chunk (3.6 vs 1.2 ms per 1 MB label
    chunk), and an all-zero chunk compresses to a few hundred bytes.
    """
    return group.create_array(name, shape=shape, dtype=dtype, chunks=(1, *shape[1:]),
                              shards=(SCANS_PER_SHARD, *shape[1:]), compressors=zstd(level),
                              chunk_key_encoding=FLAT_KEYS, fill_value=0, config={"write_empty_chunks": True})
