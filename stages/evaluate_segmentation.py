"""radseg evaluate_segmentation: IoU tables of the radar segmentation on the test sequences.

Writes ``data/metrics/segmentation.json`` (overall: clear-weather test sequences pooled, and the
rain/snow ones separately), ``data/metrics/segmentation_per_sequence.json`` and overlay PNGs in
``data/reports/segmentation/``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, cli_errors, load_params, save_resolved

log = logging.getLogger(__name__)


_W: dict = {}  # one worker's inputs (pipeline.parallel.map_scans)


def _init(params_path: str, sequence: str) -> None:
    import numpy as np

    from pipeline.errors import DataFormatError
    from pipeline.radarseg.data import open_bev
    from pipeline.store import open_store

    params = load_params(params_path)
    bev = open_bev(params.data.store("bev", sequence))
    seg_path = params.data.store("radar_seg", sequence)
    seg = open_store(seg_path)
    if not np.array_equal(np.asarray(seg["t_us"][:]), bev.t_us):
        raise DataFormatError(seg_path, f"scan times differ from {bev.path} (rerun segment_radar)")
    if tuple(seg["prob"].shape) != tuple(bev.group["labels"].shape):
        raise DataFormatError(seg_path, f"prob shape {seg['prob'].shape} differs from the labels' "
                              f"{bev.group['labels'].shape} in {bev.path}")
    _W.update(bev=bev, prob=seg["prob"], t_us=bev.t_us, thr=params.segment_radar.threshold,
              gt_dir=Path(params.data.raw_dir) / sequence / "groundtruth" / "radar")


def _one(i: int):
    """The IoU counts of scan i (a SequenceEvaluation of one scan)."""
    import numpy as np

    from pipeline.errors import DataFormatError
    from pipeline.io.groundtruth import read_radar_mask_png
    from pipeline.radarseg.evaluate import SequenceEvaluation

    w = _W
    power, labels, mask = w["bev"].read(i)
    prob = np.asarray(w["prob"][i])
    gt = None
    gt_file = w["gt_dir"] / f"{int(w['t_us'][i])}.png"
    if gt_file.exists():
        gt = read_radar_mask_png(gt_file)
        if gt.shape[0] != power.shape[0]:
            raise DataFormatError(gt_file, f"ground truth {gt.shape} does not match the radar's azimuths")
    ev = SequenceEvaluation()
    ev.add(prob, labels, mask, w["bev"].grid, w["thr"], gt)
    return ev


@cli_errors
def main(
    params_path: Annotated[Path, typer.Option("--params", help="params file")] = DEFAULT_PARAMS,
    metrics_path: Annotated[Path, typer.Option(help="overall metrics JSON")] = Path(
        "data/metrics/segmentation.json"
    ),
    per_sequence_path: Annotated[Path, typer.Option(help="per-sequence metrics JSON")] = Path(
        "data/metrics/segmentation_per_sequence.json"
    ),
    report_dir: Annotated[Path, typer.Option(help="overlay PNGs")] = Path("data/reports/segmentation"),
) -> None:
    """IoU per class vs LiDAR labels (inside the mask) and vs radar ground truth (inside/beyond LiDAR range)."""
    import numpy as np
    from PIL import Image

    from pipeline.atomic import atomic_path, write_text_atomic
    from pipeline.errors import RadsegError
    from pipeline.parallel import map_scans
    from pipeline.radarseg.evaluate import SequenceEvaluation, overlay

    params = load_params(params_path)
    cfg = params.evaluate_segmentation
    thr = params.segment_radar.threshold
    if not params.data.test:
        raise RadsegError(f"{params_path}: data.test is empty: no test sequences to evaluate")
    unknown = [s for s in cfg.weather_sequences if s not in params.data.test]
    if unknown:
        raise RadsegError(
            f"{params_path}: evaluate_segmentation.weather_sequences {unknown} are not in data.test"
        )
    per_seq: dict[str, float | None] = {}
    clear, weather = SequenceEvaluation(), SequenceEvaluation()
    pictures: dict[str, np.ndarray] = {}
    for s in params.data.test:
        _init(str(params_path), s)  # checks the inputs here, before any worker starts
        bev = _W["bev"]
        ev = SequenceEvaluation()
        for one in map_scans(_init, (str(params_path), s), _one, len(bev), params.compute.resolved(),
                             f"evaluate_segmentation {s}"):
            ev.merge(one)
        picks = set(np.linspace(0, len(bev) - 1, min(cfg.overlay_scans, len(bev))).round().astype(int).tolist())
        for i in sorted(picks) if cfg.overlay_scans else []:
            power, labels, mask = bev.read(i)
            prob = np.asarray(_W["prob"][i])
            pictures[f"{s}_{int(bev.t_us[i])}.png"] = overlay(power, prob >= thr * 255, labels, mask)
        per_seq.update(ev.metrics(f"{s}/"))
        (weather if s in cfg.weather_sequences else clear).merge(ev)
    overall = clear.metrics("")
    if cfg.weather_sequences:
        overall.update(weather.metrics("weather_"))
    write_text_atomic(metrics_path, json.dumps(overall, indent=2, sort_keys=True) + "\n")
    write_text_atomic(per_sequence_path, json.dumps(per_seq, indent=2, sort_keys=True) + "\n")
    with atomic_path(report_dir, is_dir=True) as tmp:
        for name, img in pictures.items():
            Image.fromarray(img).save(tmp / name)
    save_resolved(report_dir, data=params.data, segment_radar=params.segment_radar, evaluate_segmentation=cfg)
    log.info("overall: %s", overall)


if __name__ == "__main__":
    typer.run(main)
