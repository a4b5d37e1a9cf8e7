"""A no-op `dvc status` and `dvc repro` on this repository: wall seconds, median of ``--runs`` (default 3).

Meaningful after a complete `dvc repro` (the pipeline up to date); when it is not, it prints the stages
DVC reports and times `dvc status` only (a `dvc repro` would run them). Also prints the number of
stages and of files under ``data/`` (what a status looks at). Target (issue 14): < 5 s, aim < 2 s.
Run: python bench/bench_dvc_noop.py [--runs N]
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _arg(name: str, default):
    return type(default)(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def _timed(cmd: list[str]) -> tuple[float, str]:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    return time.perf_counter() - t0, r.stdout + r.stderr


def main() -> None:
    runs = _arg("--runs", 3)
    dvc = str(Path(sys.executable).with_name("dvc"))
    os.environ["PATH"] = str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", "")
    _, out = _timed([dvc, "status"])
    up_to_date = "up to date" in out
    if not up_to_date:
        print("WARNING: the pipeline is not up to date (run `dvc repro` first); timing `dvc status` only:")
        print("\n".join(out.splitlines()[:20]))
    n_stages = len(subprocess.run([dvc, "stage", "list", "--name-only"], cwd=ROOT, capture_output=True,
                                  text=True).stdout.split())
    data = ROOT / "data"
    n_files = sum(len(f) for _, _, f in os.walk(data)) if data.exists() else 0
    print(f"{n_stages} stages; {n_files} files under data/")
    cmds = [("dvc status", [dvc, "status"])] + ([("dvc repro (no-op)", [dvc, "repro"])] if up_to_date else [])
    for name, cmd in cmds:
        times = [_timed(cmd)[0] for _ in range(runs)]
        print(f"{name:20s} median {statistics.median(times):5.2f} s  (runs: {', '.join(f'{t:.2f}' for t in times)})")


if __name__ == "__main__":
    main()
