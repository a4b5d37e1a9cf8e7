"""CFEAR-3 odometry inside the run_odometry stage: scans/s per variant per core, and the 1 -> 2 worker scaling.

Copies the first ``--scans`` radar scans of a sequence (default: the first test drive of ``data/raw``) with
its IMU and calibration (never the ground truth) into a temporary project, re-written by today's
``write_radar_png`` unless ``--as-stored``, and a stand-in ``radar_seg`` store (the raw power with weak
bins zeroed, as masked radar looks) for the semantic variants. Then it calls the stage itself
(``stages.run_odometry.main``: params, decoding, gyro priors, odometry, writing every output) for:

- ``one variant per call``: cfear3 alone, as the old per-variant DVC matrix ran it (each call decodes the PNGs);
- ``raw`` (cfear3, imu) and ``semantic`` (six masked variants) with ``odometry.workers`` 1 and 2.

Prints wall scans/s per variant per core (scans x variants / wall / workers) and per CPU second (parent and
worker processes: the figure least affected by other load). Target (issue 14): >= 40 per variant per core.
Run: PYTHONPATH=. python bench/bench_odometry_stage.py [--seq DIR] [--scans N] [--as-stored]
"""

from __future__ import annotations

import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import resource  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import zlib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _arg(name: str, default):
    return type(default)(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def make_project(src: Path, dst: Path, n_scans: int, rewrite: bool) -> tuple[Path, str]:
    """A temporary project with ``n_scans`` scans of ``src``; returns (params path, sequence name)."""
    from pipeline.io.radar_png import read_radar_png, write_radar_png
    from pipeline.store import atomic_store, write_dense

    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    seq = src.name
    raw = dst / "raw" / seq
    (raw / "radar").mkdir(parents=True)
    shutil.copytree(src / "calib", raw / "calib")
    (raw / "applanix").mkdir()
    shutil.copy(src / "applanix" / "imu.csv", raw / "applanix" / "imu.csv")
    files = sorted((src / "radar").glob("*.png"))[:n_scans]
    t_us, power = [], []
    level = params["simulate"]["radar"]["compress_level"]
    for f in files:
        scan = read_radar_png(f)
        if rewrite:  # exactly as the simulator writes them
            write_radar_png(raw / "radar" / f.name, scan, compress_level=level, compress_type=zlib.Z_RLE)
        else:
            shutil.copy(f, raw / "radar" / f.name)
        t_us.append(scan.t_us)
        power.append(scan.power)
    power = np.stack(power)
    with atomic_store(dst / "work" / "radar_seg" / f"{seq}.zarr") as g:
        write_dense(g, "t_us", np.asarray(t_us, np.int64))
        for m, cut in (("none_removed", 0), ("vehicle_removed", 70), ("only_building", 90)):
            q = power.copy()
            q[q < cut] = 0
            write_dense(g, f"masked/{m}", q)
    params["data"].update(raw_dir=str(dst / "raw"), work_dir=str(dst / "work"), sequences=[seq], train=[], val=[], test=[seq])
    params["odometry"]["out_dir"] = str(dst / "odometry")
    path = dst / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    return path, seq


def timed(fn) -> tuple[float, float]:
    """(wall s, CPU s of this process and its finished children) of ``fn()``."""
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    child = (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)
    return time.perf_counter() - t0, time.process_time() - c0 + child


def main() -> None:
    import logging

    import scipy.spatial  # noqa: F401  (imports paid before timing: the stage pays them once, not per variant)
    import tqdm  # noqa: F401

    import pipeline.io.radar_seg  # noqa: F401
    import pipeline.odometry.gyro  # noqa: F401
    import pipeline.odometry.lockstep  # noqa: F401
    from stages.run_odometry import main as run

    raw_root = ROOT / "data" / "raw"
    test = yaml.safe_load((ROOT / "params.yaml").read_text())["data"]["test"]
    src = Path(_arg("--seq", str(raw_root / test[0])))
    n_scans = _arg("--scans", 100)
    rewrite = "--as-stored" not in sys.argv
    with tempfile.TemporaryDirectory() as d:
        params, seq = make_project(src, Path(d), n_scans, rewrite)
        logging.disable(logging.INFO)
        cfg = yaml.safe_load(params.read_text())

        def with_workers(w: int) -> Path:
            cfg["odometry"]["workers"] = w
            p = Path(d) / f"params_w{w}.yaml"
            p.write_text(yaml.safe_dump(cfg))
            return p

        pngs = "re-written by write_radar_png (None rows)" if rewrite else "as stored"
        size = np.mean([f.stat().st_size for f in (Path(d) / "raw" / seq / "radar").glob("*.png")]) / 1e6
        print(f"{seq}: first {n_scans} scans, PNGs {pngs} ({size:.3f} MB/scan); cores here: {os.cpu_count()}")
        p1 = with_workers(1)
        wall, cpu = timed(lambda: run(sequence=seq, variants="cfear3", params=p1))
        print(f"one variant per call (cfear3; the old matrix stage without start-up): {n_scans / wall:.1f} scans/s wall, "
              f"{n_scans / cpu:.1f} per CPU s")
        for group, n_var in (("raw", 2), ("semantic", 6)):
            rates = {}
            for w in (1, 2):
                p = with_workers(w)
                wall, cpu = timed(lambda p=p, group=group: run(sequence=seq, variants=group, params=p))
                rates[w] = n_scans * n_var / wall
                print(f"{group} ({n_var} variants), workers {w}: {rates[w] / w:.1f} scans/s per variant per core wall "
                      f"({rates[w]:.1f} variant-scans/s), {n_scans * n_var / cpu:.1f} per CPU s [target >= 40]")
            print(f"{group}: 1 -> 2 workers speed-up x{rates[2] / rates[1]:.2f}")


if __name__ == "__main__":
    main()
