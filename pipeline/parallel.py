"""Per-scan loops over worker processes: results in scan order, identical to one worker.

A stage module defines ``init(*args)`` (opens its inputs into module globals, once per worker) and
``one(i)`` (the work of scan ``i``, a pure function of the inputs and ``i``; any randomness seeded per
scan). ``map_scans`` runs them in ``workers`` spawned processes (spawn, not fork: zarr keeps an event
loop thread that a forked child would inherit half-locked), or inline for one worker. The numpy,
scipy and Patchwork++ work of these loops holds the GIL for much of its time, so threads would not scale.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from tqdm import tqdm


def map_scans(init: Callable[..., None], init_args: Sequence[Any], one: Callable[[int], Any], n: int,
              workers: int, desc: str) -> list[Any]:
    """``[one(0), ..., one(n - 1)]``, computed in ``workers`` processes after ``init(*init_args)`` in each.

    The caller has run ``init(*init_args)`` in this process already (it needs the inputs' sizes, and
    checks them before any worker starts), so one worker computes in this process without a second init.
    """
    workers = max(1, min(int(workers), n))
    if workers == 1:
        return [one(i) for i in tqdm(range(n), desc=desc, unit="scan")]
    chunk = max(1, min(16, n // (4 * workers)))  # few enough round trips, small enough to balance the load
    with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=init,
                             initargs=tuple(init_args)) as pool:
        return list(tqdm(pool.map(one, range(n), chunksize=chunk), total=n, desc=f"{desc} ({workers} workers)",
                         unit="scan"))
