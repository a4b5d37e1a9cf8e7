"""Overlap I/O with compute in per-scan stages: read ahead in a thread, write in batches in a thread.

PNG inflate and zarr compression release the GIL, so on two cores a reader thread and a writer
thread run beside the numpy/torch work of the main thread.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np


def prefetch(read: Callable[[int], object], n: int, *, ahead: int = 4, workers: int = 2) -> Iterator[object]:
    """Yield ``read(0) .. read(n - 1)`` in order, computing up to ``ahead`` of them in ``workers`` threads."""
    if ahead <= 0:
        for i in range(n):
            yield read(i)
        return
    with ThreadPoolExecutor(max(1, workers), thread_name_prefix="prefetch") as pool:
        pending: deque[Future] = deque()
        nxt = 0
        while nxt < n and len(pending) < ahead:
            pending.append(pool.submit(read, nxt))
            nxt += 1
        while pending:
            item = pending.popleft().result()
            if nxt < n:
                pending.append(pool.submit(read, nxt))
                nxt += 1
            yield item


class BatchWriter:
    """Collects per-scan arrays and writes them ``batch`` scans at a time to [S, ...] zarr arrays.

    Writing runs in one background thread; ``close()`` (or leaving the ``with`` block) flushes
    and re-raises the first error a write hit. ``batch`` is rounded up to a multiple of the arrays'
    shard length along scans, so that every write fills whole shards (a partial-shard write would
    read the shard back and rewrite it).
    """

    def __init__(self, arrays: dict, batch: int = 16):
        shard = max((int(getattr(a, "shards", None)[0]) for a in arrays.values()
                     if getattr(a, "shards", None)), default=1)
        self.arrays, self.batch = arrays, -(-max(1, int(batch)) // shard) * shard
        self._buf: dict[str, list[np.ndarray]] = {k: [] for k in arrays}
        self._start = 0
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="writer")
        self._futures: list[Future] = []

    def add(self, i: int, items: dict[str, np.ndarray]) -> None:
        """Scan ``i`` (scans must come in order 0, 1, ...)."""
        if i != self._start + len(self._buf[next(iter(self._buf))]):
            raise ValueError(f"scan {i} written out of order")
        for k, v in items.items():
            self._buf[k].append(v)
        if len(self._buf[next(iter(self._buf))]) >= self.batch:
            self._flush()

    def _flush(self) -> None:
        n = len(self._buf[next(iter(self._buf))])
        if not n:
            return
        start, buf = self._start, {k: np.stack(v) for k, v in self._buf.items()}
        self._buf = {k: [] for k in self.arrays}
        self._start += n
        self._futures = [f for f in self._futures if not f.done() or f.result() is not None]
        self._futures.append(self._pool.submit(self._write, start, buf))
        while len(self._futures) > 2:  # bound the memory held by queued batches
            self._futures.pop(0).result()

    def _write(self, start: int, buf: dict[str, np.ndarray]) -> None:
        for k, v in buf.items():
            self.arrays[k][start : start + len(v)] = v

    def close(self) -> None:
        try:
            self._flush()
            for f in self._futures:
                f.result()
        finally:
            self._pool.shutdown(wait=True)

    def __enter__(self) -> BatchWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            self._pool.shutdown(wait=True, cancel_futures=True)
