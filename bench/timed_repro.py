"""Time every stage of a ``dvc repro``: wall and CPU seconds, peak memory, seconds per km of driving.

Runs ``dvc repro`` (extra arguments are passed on, e.g. ``--force``) with the venv first on PATH, echoes
its output, and reads two kinds of line from it: DVC's ``Running stage 'NAME':`` (where a stage starts)
and the ``radseg-resources`` line every radseg stage prints when it ends (``stages.common.log_resources``:
wall, CPU of the process and its workers, peak RSS). Per-sequence stages are also given in seconds per
km of that drive (its length from ``applanix/radar_poses.csv``), so that a user can predict a run on
real data: the drives have three lengths (380, 820, 1250 m), which shows whether a cost grows linearly.

Writes ``results/stage_times.md`` (the table, with the command, machine and date) and, with ``--readme``,
copies it into README.md between ``<!-- stage-times:start -->`` and ``<!-- stage-times:end -->``.
Run: python bench/timed_repro.py [--readme] [--install-s S] [dvc repro args...]
     (``--install-s``: the seconds a fresh clone's ``make install`` took, added to the total: ``make repro``)
     python bench/timed_repro.py [--readme] --from-log LOG... (the table of saved runs' output; a stage in several
     logs counts once, its last run; the total is then the sum of the stages' own wall times)
"""

from __future__ import annotations

import csv
import datetime as dt
import os
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
START = re.compile(r"Running stage '([^']+)'")
RES = re.compile(r"radseg-resources (\S+): wall ([\d.]+) s, cpu ([\d.]+) s, peak_rss (\d+) MB, "
                 r"workers_peak_rss (\d+) MB")
MARK = ("<!-- stage-times:start -->", "<!-- stage-times:end -->")


def drive_km(raw_dir: Path, seq: str) -> float | None:
    path = raw_dir / seq / "applanix" / "radar_poses.csv"
    if not path.exists():
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    xy = np.array([[float(r["easting"]), float(r["northing"])] for r in rows])
    return float(np.linalg.norm(np.diff(xy, axis=0), axis=1).sum() / 1000.0)


def parse(lines: list[tuple[float, str]]) -> list[dict]:
    """Stages in run order: name, wall (between its start and the next stage's), resources if printed."""
    stages: list[dict] = []
    for t, line in lines:
        m = START.search(line)
        if m:
            stages.append({"stage": m.group(1), "start": t})
            continue
        r = RES.search(line)
        if r and stages:
            stages[-1].update(wall_s=float(r.group(2)), cpu_s=float(r.group(3)),
                              rss_mb=int(r.group(4)), workers_rss_mb=int(r.group(5)))
    return stages


def table(stages: list[dict], total_s: float, raw_dir: Path, cmd: str, install_s: float | None = None) -> str:
    km_cache: dict[str, float | None] = {}
    where = f"on {os.cpu_count()} cores ({platform.processor() or platform.machine()}), {dt.date.today().isoformat()}"
    if install_s is None:
        head = f"`{cmd}` {where}: **{total_s / 60:.1f} min** in all."
    else:  # a fresh clone's make repro: the install, then the repro
        head = (f"`make install` {install_s:.0f} s + `{cmd}` {total_s / 60:.1f} min {where}: "
                f"**{(install_s + total_s) / 60:.1f} min** in all (make repro).")
    out = [head, "",
           "| stage | wall s | CPU s | peak MB (workers) | s per km |", "|---|---|---|---|---|"]
    for s in stages:
        seq = s["stage"].split("@", 1)[1] if "@" in s["stage"] else None
        if seq and seq not in km_cache:
            km_cache[seq] = drive_km(raw_dir, seq)
        km = km_cache.get(seq) if seq else None
        wall = s.get("wall_s")
        per_km = f"{wall / km:.0f} ({km:.2f} km)" if wall is not None and km else ""
        if wall is None:
            out.append(f"| `{s['stage']}` | (no radseg stage line) | | | |")
            continue
        workers = f" ({s['workers_rss_mb']})" if s.get("workers_rss_mb") else ""
        out.append(f"| `{s['stage']}` | {wall:.1f} | {s['cpu_s']:.1f} | {s['rss_mb']}{workers} | {per_km} |")
    return "\n".join(out) + "\n"


def _write(text: str) -> None:
    (ROOT / "results").mkdir(exist_ok=True)
    (ROOT / "results" / "stage_times.md").write_text(text)
    print(text)
    if "--readme" in sys.argv:
        readme = ROOT / "README.md"
        s = readme.read_text()
        a, b = s.index(MARK[0]) + len(MARK[0]), s.index(MARK[1])
        readme.write_text(s[:a] + "\n" + text + s[b:])


def _raw_dir() -> Path:
    import yaml

    return ROOT / yaml.safe_load((ROOT / "params.yaml").read_text())["data"]["raw_dir"]


def main() -> None:
    if "--from-log" in sys.argv:  # the table of earlier runs' echoed output (several logs: one run in parts)
        logs = [Path(a) for a in sys.argv[sys.argv.index("--from-log") + 1:] if not a.startswith("--")]
        lines = [(0.0, ln) for f in logs for ln in f.read_text(errors="replace").replace("\r", "\n").splitlines()]
        last = {s["stage"]: s for s in parse(lines)}  # a stage run again in a later log: its last run counts
        stages = list(last.values())
        total = sum(s.get("wall_s", 0.0) for s in stages)
        ran = {s["stage"].split("@")[0] for s in stages}
        skipped = [n for n in ("simulate", "build_map") if n not in ran]
        note = f"; not run (cached): {', '.join(skipped)}" if skipped else ""
        _write(table(stages, total, _raw_dir(), f"dvc repro, in {len(logs)} runs{note}"))
        return
    install_s = None
    argv = sys.argv[1:]
    if "--install-s" in argv:  # seconds the caller's `make install` took (a fresh clone): part of the total
        k = argv.index("--install-s")
        install_s = float(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    args = [a for a in argv if a != "--readme"]
    env = dict(os.environ, PATH=str(Path(sys.executable).parent) + os.pathsep + os.environ.get("PATH", ""))
    cmd = ["dvc", "repro", *args]
    t0 = time.perf_counter()
    lines: list[tuple[float, str]] = []
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            bufsize=1)
    assert proc.stdout is not None
    for line in proc.stdout:
        sys.stdout.write(line)
        lines.append((time.perf_counter() - t0, line))
    rc = proc.wait()
    total = time.perf_counter() - t0
    if rc != 0:
        sys.exit(f"{' '.join(cmd)} failed (exit {rc}); no table written")
    _write(table(parse(lines), total, _raw_dir(), " ".join(cmd), install_s))


if __name__ == "__main__":
    main()
