"""What the ``bench/tune_*.py`` scripts share: the validation split they choose on, a grid search that
extends its grid while the best value lies on an edge, and the command-line options that replace a grid
(the smoke test in ``tests/test_tuning_scripts.py`` runs every script with tiny grids).

Every script chooses on ``data.val`` only: never on the training drives (in-sample for anything learnt
from them) and never on the test drives (they only report).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import math
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any


@contextlib.contextmanager
def quiet_stages(what: str) -> Iterator[None]:
    """Hide the stages' stderr (progress bars, resource lines) while they run; when one fails (an exception, or
    a non-zero exit as ``cli_errors`` gives), print what it wrote there, its error message included, first."""
    buf = io.StringIO()
    try:
        with contextlib.redirect_stderr(buf):
            yield
    except BaseException as exc:
        if not (isinstance(exc, SystemExit) and exc.code in (0, None)):
            tail = buf.getvalue()[-4000:].replace("\r", "\n")
            print(f"{what} failed; the stage wrote:\n{tail}", file=sys.stderr, flush=True)
        raise


def val_split(params, script: str) -> list[str]:
    """``data.val``; exits with a message naming the script when it is empty."""
    if not params.data.val:
        raise SystemExit(
            f"{script}: data.val is empty; the tuning scripts choose on the validation split only "
            "(list a drive that is neither trained on nor reported in data.val)"
        )
    return list(params.data.val)


def every_nth(n: int, every: int, max_scans: int):
    """[K] indices 0, every, 2 every, ... of n scans, thinned evenly to at most ``max_scans`` (0: no limit)."""
    import numpy as np

    idx = np.arange(0, n, every)
    if max_scans and len(idx) > max_scans:
        idx = idx[np.linspace(0, len(idx) - 1, max_scans).round().astype(int)]
    return idx


def labelled_lidar_scans(p, sequences: list[str], every: int, max_scans: int, script: str):
    """Yield (sequence, seq, i, finite, ground, keep, nonground, gt) for every ``every``-th LiDAR scan of
    ``sequences``: ``segment_ground``'s flags, keep = in-FOV non-ground, gt = ground-truth classes [N].
    Exits naming ``script`` when a sequence has no ground-truth labels."""
    from pipeline.io.semantickitti import read_label
    from pipeline.io.sequence import open_sequence
    from pipeline.lidar.taxonomy import class_lut, to_classes
    from stages.label_lidar import open_ground

    gt_lut = class_lut("semantickitti", p.label_lidar.class_map.semantickitti)
    for name in sequences:
        seq = open_sequence(p.data.sequence_dir(name), p.data.dataset)
        gt_dir = seq.root / p.evaluate_labels.groundtruth_dir
        if not gt_dir.is_dir():
            raise SystemExit(f"{gt_dir}: no ground-truth labels; {script} needs them on the validation split")
        t_us, finite, ground, fov = open_ground(p.data.store("ground", name), seq.lidar_times_us)
        for i in every_nth(len(t_us), every, max_scans):
            nonground = finite[i] & ~ground[i]
            keep = nonground & fov[i]
            gt = to_classes(read_label(gt_dir / f"{t_us[i]}.label", len(keep))[0], gt_lut)
            yield name, seq, int(i), finite[i], ground[i], keep, nonground, gt


def add_search_args(ap: argparse.ArgumentParser, default_rounds: int = 1) -> None:
    """``--grid KEY=v1,v2,..`` (repeatable), ``--only KEY,..``, ``--rounds``, ``--max-extend``."""
    ap.add_argument("--grid", action="append", default=[], metavar="KEY=V1,V2,..",
                    help="replace the grid of KEY (repeatable)")
    ap.add_argument("--only", default="", metavar="KEY,..", help="search only these keys")
    ap.add_argument("--rounds", type=int, default=default_rounds, help="passes over the keys")
    ap.add_argument("--max-extend", type=int, default=4,
                    help="values added at most per key while the best lies on an edge of its grid")


def _parse(text: str, like: Any) -> Any:
    if isinstance(like, bool):
        if text.lower() not in ("true", "false"):
            raise SystemExit(f"--grid: {text!r} is not true/false")
        return text.lower() == "true"
    if isinstance(like, int):
        return int(text)
    if isinstance(like, float):
        return float(text)
    return text


def grids_from_args(args: argparse.Namespace, default: dict[str, list]) -> dict[str, list]:
    """The default grids with ``--grid`` replacements, restricted to ``--only``; unknown keys exit."""
    grids = {k: list(v) for k, v in default.items()}
    for item in args.grid:
        key, sep, values = item.partition("=")
        if not sep or key not in default:
            raise SystemExit(f"--grid {item!r}: expected KEY=V1,V2,.. with KEY one of {sorted(default)}")
        grids[key] = [_parse(v, default[key][0]) for v in values.split(",") if v]
    if args.only:
        keys = [k for k in args.only.split(",") if k]
        bad = [k for k in keys if k not in default]
        if bad:
            raise SystemExit(f"--only {bad}: not among {sorted(default)}")
        grids = {k: grids[k] for k in keys}
    return grids


def _numeric(values: Sequence) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def next_value(values: Sequence, side: int, bounds: tuple[float, float] | None = None) -> float | int | None:
    """The value one step beyond the low (``side`` -1) or high (+1) edge of the sorted numeric grid
    ``values``, by the spacing of the two edge values (by the edge value's own size for a one-value grid),
    clipped to ``bounds`` (inclusive); None when there is nowhere new to go."""
    v = sorted(values)
    edge = v[0] if side < 0 else v[-1]
    step = (v[1] - v[0] if side < 0 else v[-1] - v[-2]) if len(v) > 1 else (abs(edge) / 2 or 1)
    new = edge + side * step
    if bounds is not None:
        lo, hi = bounds
        new = min(max(new, lo), hi)
    new = int(round(new)) if all(isinstance(x, int) for x in v) else float(f"{new:.10g}")
    if any(math.isclose(new, x, rel_tol=1e-9, abs_tol=1e-12) for x in v):
        return None
    return new


@dataclass
class Search1D:
    """One key's search: every value tried and its score (higher is better)."""

    key: str
    scores: dict = field(default_factory=dict)
    extended: list = field(default_factory=list)

    @property
    def best(self):
        # the highest score; ties go to the value met first (the incumbent is tried first)
        return max(self.scores, key=lambda v: (self.scores[v], -list(self.scores).index(v)))

    def table(self, fmt: str = ".4f") -> str:
        order = sorted(self.scores) if _numeric(list(self.scores)) else list(self.scores)
        cells = [f"{v}: {self.scores[v]:{fmt}}" + (" *" if v == self.best else "") for v in order]
        ext = f"   (extended by {self.extended}: the best lay on an edge)" if self.extended else ""
        if _numeric(order) and len(order) > 1 and self.best in (order[0], order[-1]):
            ext += "   [the best is still on an edge: a bound or --max-extend stopped the search]"
        return f"  {self.key:>22}  " + "   ".join(cells) + ext


def search_1d(key: str, values: Sequence, score: Callable[[Any], float], *, first=None,
              bounds: tuple[float, float] | None = None, max_extend: int = 4) -> Search1D:
    """Score every value of the grid (``first``, the incumbent, before the others); while the best
    numeric value lies on an edge of the values tried, try the next one beyond it (``next_value``),
    at most ``max_extend`` times."""
    s = Search1D(key)
    for v in ([first] if first is not None else []) + [v for v in values if v != first]:
        if v not in s.scores:
            s.scores[v] = score(v)
    if not _numeric(list(s.scores)):
        return s
    while len(s.extended) < max_extend:
        tried = sorted(s.scores)
        b = s.best
        sides = ([-1] if b == tried[0] else []) + ([1] if b == tried[-1] else [])
        new = next((n for n in (next_value(tried, d, bounds) for d in sides) if n is not None), None)
        if new is None:  # the best is inside the values tried, or the bounds are reached
            break
        s.scores[new] = score(new)
        s.extended.append(new)
    return s


class CachedScore:
    """``fn(config)`` memoised by the config's items, so a coordinate search never rescores a setting."""

    def __init__(self, fn: Callable[[dict], float]):
        self.fn, self.cache = fn, {}

    def __call__(self, config: dict) -> float:
        key = tuple(sorted((k, repr(v)) for k, v in config.items()))
        if key not in self.cache:
            self.cache[key] = self.fn(config)
        return self.cache[key]


def coordinate_search(start: dict, grids: dict[str, list], score: Callable[[dict], float], *, rounds: int = 1,
                      bounds: dict[str, tuple[float, float]] | None = None, max_extend: int = 4,
                      log: Callable[[str], None] = print) -> tuple[dict, float]:
    """Search one key at a time (``search_1d``) from ``start``, keeping each key's best; ``rounds`` passes.
    Prints each key's grid with its scores and the chosen value; returns (best config, its score)."""
    cached = CachedScore(score)
    best = dict(start)
    for r in range(rounds):
        log(f"round {r + 1} of {rounds}")
        for key, values in grids.items():
            res = search_1d(key, values, lambda v, k=key: cached({**best, k: v}), first=best[key],
                            bounds=(bounds or {}).get(key), max_extend=max_extend)
            best[key] = res.best
            log(res.table())
    final = cached(best)
    log("chosen: " + ", ".join(f"{k}={best[k]}" for k in grids) + f"   (score {final:.4f})")
    return best, final
