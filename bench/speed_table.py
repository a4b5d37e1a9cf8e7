"""Issue 14's speed table in one command: runs the benches that measure each figure and prints them beside
their targets, each with the command that gave it.

- ``make repro`` from a fresh clone, install included: read from ``results/stage_times.md``, which
  ``bench/timed_repro.py --install-s S`` writes in a fresh clone (about 25 min: not rerun here). That file
  also has every stage's peak memory and seconds per km of driving.
- no-op ``dvc repro`` and ``dvc status``: ``bench/bench_dvc_noop.py`` (needs an up-to-date pipeline);
- odometry inside the stage, per variant per core: ``bench/bench_odometry_stage.py --scans 200``;
- radar PNG decode: ``bench/bench_io.py`` (the default world's files as stored);
- ``segment_radar`` on one worker and on every core (the scaling): ``bench/bench_radarseg.py --sequence <first
  test drive> --workers 1 0``;
- ``refine_labels`` on 124k-point scans: ``bench/bench_labels.py``.

Takes about 4 min on 2 cores; run it on an otherwise idle machine (every figure is a wall-clock rate).
Run: python bench/speed_table.py
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]

# (figure, target, aim, command, pattern of the value in the command's output, unit)
BENCHES = [
    ("no-op `dvc repro`", "< 5 s", "< 2 s", ["bench/bench_dvc_noop.py"], r"dvc repro \(no-op\)\s+median\s+([\d.]+) s", "s"),
    ("no-op `dvc status`", "< 2 s", "", ["bench/bench_dvc_noop.py"], r"dvc status\s+median\s+([\d.]+) s", "s"),
    ("odometry in the stage, semantic variants, per variant per core (2 workers)", ">= 40", ">= 68",
     ["bench/bench_odometry_stage.py", "--scans", "200"],
     r"semantic \(6 variants\), workers 2: ([\d.]+) scans/s per variant per core", "scans/s"),
    ("odometry in the stage, raw variants, per variant per core (2 workers)", ">= 40", ">= 68",
     ["bench/bench_odometry_stage.py", "--scans", "200"],
     r"raw \(2 variants\), workers 2: ([\d.]+) scans/s per variant per core", "scans/s"),
    ("odometry, semantic variants, 1 -> 2 workers speed-up", "", "", ["bench/bench_odometry_stage.py", "--scans", "200"],
     r"semantic: 1 -> 2 workers speed-up x([\d.]+)", "x"),
    ("radar PNG decode (default world, files as stored)", ">= 100", ">= 200", ["bench/bench_io.py"],
     r"default world, files as stored: ([\d.]+) scans/s wall", "scans/s"),
    ("`segment_radar` stage, all cores (test drive, float32)", ">= 12", ">= 16",
     ["bench/bench_radarseg.py", "--sequence", "{test}", "--precision", "float32", "--workers", "1", "0"],
     r"segment_radar stage, float32, all cores[^:]*: ([\d.]+) full scans/s", "scans/s"),
    ("`segment_radar`, 1 -> all-core workers speed-up", "", "",
     ["bench/bench_radarseg.py", "--sequence", "{test}", "--precision", "float32", "--workers", "1", "0"],
     r"segment_radar, float32: \d+ -> \d+ workers speed-up x([\d.]+)", "x"),
    ("`render_bev` stage, end to end (test drive)", ">= 50", "",
     ["bench/bench_radarseg.py", "--sequence", "{test}", "--precision", "float32", "--workers", "1", "0"],
     r"render_bev stage: ([\d.]+) scans/s", "scans/s"),
    ("`refine_labels` on 124k-point scans (one core)", ">= 5", ">= 10", ["bench/bench_labels.py"],
     r"124137 points.*?refine_labels scope=nonground:\s+([\d.]+) scans/s", "scans/s"),
]


def repro_figure(path: Path = ROOT / "results" / "stage_times.md") -> tuple[str, str]:
    """(value, source) of the make repro figure from timed_repro's table."""
    if not path.exists():
        return "not measured", "results/stage_times.md missing: run bench/timed_repro.py in a fresh clone"
    head = path.read_text().splitlines()[0]
    m = re.search(r"\*\*([\d.]+) min\*\* in all( \(make repro\))?", head)
    if not m:
        return "unreadable", f"{path}: no total in its first line"
    what = "install included" if m.group(2) else "dvc repro only, install not included"
    return f"{m.group(1)} min ({what})", "results/stage_times.md (bench/timed_repro.py --install-s S, fresh clone)"


def main() -> None:
    test = yaml.safe_load((ROOT / "params.yaml").read_text())["data"]["test"][0]
    outputs: dict[tuple[str, ...], str] = {}
    rows = []
    value, cmd = repro_figure()
    rows.append(("`make repro` from a fresh clone", value, "<= 25 min", "<= 15 min", cmd))
    for figure, target, aim, args, pattern, unit in BENCHES:
        argv = tuple(a.format(test=test) for a in args)
        if argv not in outputs:
            print(f"running {' '.join(argv)} ...", file=sys.stderr, flush=True)
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True)
            out = (r.stdout + r.stderr).replace("\r", "\n")
            if r.returncode != 0:
                out += f"\n(exit {r.returncode})"
            outputs[argv] = out
            print(f"  {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
        m = re.search(pattern, outputs[argv], re.S)
        value = f"{m.group(1)} {unit}" if m else "not found in the output (see the command)"
        rows.append((figure, value, target, aim, "python " + " ".join(argv)))
    print("| figure | measured | target | aim | command |")
    print("|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
