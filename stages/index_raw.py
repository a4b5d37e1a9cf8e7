"""radseg index_raw: content manifests of every raw sequence (DVC stage; what the per-scan stages depend on).

Reads every file under ``<data.raw_dir>/<sequence>/`` for each of ``data.sequences``. Writes the folder
``<data.work_dir>/manifest/``: ``<sequence>.json`` (the whole sequence) and ``<sequence>/lidar.json``,
``radar.json``, ``groundtruth.json`` (see ``pipeline.manifest``). A manifest changes only when the
content of its files does, so a stage that depends on ``manifest/<seq>/radar.json`` reruns exactly
when that sequence's radar changed, and ``dvc status`` looks at a few small files instead of walking
thousands of scans once per stage. Nothing is written when a sequence folder is missing or empty.
"""

from __future__ import annotations

import logging
import os
import time
from pathlib import Path

import typer
from tqdm import tqdm

from stages.common import DEFAULT_PARAMS, ParamsOpt, cli_errors, load_params, setup_logging

log = logging.getLogger("radseg.index_raw")


@cli_errors
def main(params: ParamsOpt = DEFAULT_PARAMS) -> None:
    """Hash every raw sequence's files into small per-sequence manifests under <work_dir>/manifest."""
    from pipeline.atomic import atomic_path
    from pipeline.errors import ConfigError
    from pipeline.manifest import manifest_text, sequence_manifests

    setup_logging()
    cfg = load_params(params)
    if not cfg.data.sequences:
        raise ConfigError(f"{params}: data.sequences is empty: nothing to index")
    t0 = time.perf_counter()
    out = Path(cfg.data.work_dir) / "manifest"
    total = 0
    with atomic_path(out, is_dir=True) as tmp:
        for seq in tqdm(cfg.data.sequences, desc="index_raw", unit="seq"):
            parts = sequence_manifests(cfg.data.sequence_dir(seq), workers=os.cpu_count() or 1)
            total += parts[""]["bytes"]
            (tmp / f"{seq}.json").write_text(manifest_text(parts[""]))
            (tmp / seq).mkdir()
            for part, m in parts.items():
                if part:
                    (tmp / seq / f"{part}.json").write_text(manifest_text(m))
    dt = time.perf_counter() - t0
    log.info("%d sequences, %.2f GB hashed in %.1f s", len(cfg.data.sequences), total / 1e9, dt)


if __name__ == "__main__":
    typer.run(main)
