"""radseg evaluate-labels: IoU of raw and refined lidar labels vs ground truth, plus BEV pictures.

For every sequence of ``data.sequences`` that has ``<groundtruth_dir>/<t_us>.label`` files, counts
points inside the radar FOV (``keep`` of labels.zarr: finite, non-ground, in radar FOV), per
sequence and pooled over all. Also scores each segmenter in ``compare_segmenters`` (raw and
refined with the same thresholds) on the same points of every ``compare_every``-th scan (they run their
segmenter and the refinement again). The per-scan loop runs in ``compute.workers`` processes. Writes a flat metrics JSON, one
before/after BEV PNG per sequence (its middle scan; errors in magenta where truth exists) and, in the
reports folder, the confusion matrices (rows truth, columns predicted; noise, vehicle, vegetation,
building) of the raw and refined labels, per sequence and pooled: ``confusion.json``
(``{kind: {sequence | "overall": {truth: {predicted: points}}}}``) and ``confusion.txt`` (also logged).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.evaluate_labels")


_W: dict = {}  # one worker's inputs (pipeline.parallel.map_scans)


def _init(params_path: str, sequence: str) -> None:
    from pipeline.io.sequence import open_sequence
    from pipeline.lidar.segmenters import get_segmenter
    from pipeline.lidar.taxonomy import class_lut
    from pipeline.store import Ragged, open_store
    from stages.label_lidar import open_ground
    from stages.refine_labels import refine_config

    p = load_params(params_path)
    seq = open_sequence(p.data.sequence_dir(sequence), p.data.dataset)
    t_us, finite, ground, _ = open_ground(p.data.store("ground", sequence), seq.lidar_times_us)
    ref_store = open_store(p.data.store("labels", sequence))
    others = {}
    for name in p.evaluate_labels.compare_segmenters:
        seg = get_segmenter(name, getattr(p.label_lidar, name, None))
        others[name] = (seg, class_lut(seg.taxonomy, getattr(p.label_lidar.class_map, seg.taxonomy)))
    _W.update(p=p, seq=seq, t_us=t_us, finite=finite, ground=ground, others=others,
              raw=Ragged(open_store(p.data.store("labels_raw", sequence)), "label"),
              refined=Ragged(ref_store, "label"), keep=Ragged(ref_store, "keep"),
              gt_dir=seq.root / p.evaluate_labels.groundtruth_dir, rcfg=refine_config(p.refine_labels),
              gt_lut=class_lut("semantickitti", p.label_lidar.class_map.semantickitti))


def _one(i: int) -> dict:
    """{kind: 4x4 confusion} of scan i; the compared segmenters only on every compare_every-th scan."""
    from pipeline.io.semantickitti import read_label
    from pipeline.lidar.metrics import confusion
    from pipeline.lidar.refine import refine
    from pipeline.lidar.segmenters import ScanInput
    from pipeline.lidar.taxonomy import to_classes

    w, p = _W, _W["p"]
    k = w["keep"][i]
    t = int(w["t_us"][i])
    gt = to_classes(read_label(w["gt_dir"] / f"{t}.label", len(k))[0], w["gt_lut"])
    out = {"raw": confusion(w["raw"][i][k], gt[k]), "refined": confusion(w["refined"][i][k], gt[k])}
    if i % p.evaluate_labels.compare_every == 0 and w["others"]:
        pts = w["seq"].lidar(i)
        fin, gnd = w["finite"][i], w["ground"][i]
        for name, (seg, lut) in w["others"].items():
            lab = to_classes(seg(ScanInput(pts, fin, gnd, t, w["seq"].root)), lut)
            lab[~fin] = 0
            scope = k if p.refine_labels.scope == "fov" else fin & ~gnd
            lab_ref, _ = refine(pts[:, :3], lab, w["rcfg"], mask=scope)
            out[f"{name}_raw"] = confusion(lab[k], gt[k])
            out[f"{name}_refined"] = confusion(lab_ref[k], gt[k])
    return out


@cli_errors
def main(params: ParamsOpt = DEFAULT_PARAMS) -> None:
    """Score raw vs refined lidar labels against ground truth and draw BEV pictures."""
    import numpy as np
    from PIL import Image

    from pipeline.atomic import atomic_path, write_text_atomic
    from pipeline.io.semantickitti import read_label
    from pipeline.lidar.bev import bev_panel, side_by_side
    from pipeline.lidar.metrics import confusion_table, format_confusion, iou_report
    from pipeline.lidar.taxonomy import to_classes
    from pipeline.parallel import map_scans

    setup_logging()
    p = load_params(params)
    cfg = p.evaluate_labels
    kinds = ["raw", "refined"] + [f"{n}_{s}" for n in cfg.compare_segmenters for s in ("raw", "refined")]
    pooled = {k: np.zeros((4, 4), dtype=np.int64) for k in kinds}
    metrics: dict[str, float] = {}
    tables: dict[str, dict] = {k: {} for k in kinds}  # kind -> sequence | overall -> truth -> predicted -> points
    text: list[str] = []
    reports = Path(cfg.reports_dir)
    looked: list[Path] = []  # truth folders that do not exist (real data has none)
    with atomic_path(reports, is_dir=True) as tmp_reports:
        tmp_reports.mkdir(parents=True, exist_ok=True)
        for sequence in p.data.sequences:
            _init(str(params), sequence)
            seq, t_us, keep = _W["seq"], _W["t_us"], _W["keep"]
            has_gt = _W["gt_dir"].is_dir()
            if not has_gt:
                looked.append(_W["gt_dir"])
            cms = {k: np.zeros((4, 4), dtype=np.int64) for k in kinds}
            if has_gt:
                for scan_cms in map_scans(_init, (str(params), sequence), _one, len(t_us), p.compute.resolved(),
                                          f"evaluate_labels {sequence}"):
                    for kind, cm in scan_cms.items():
                        cms[kind] += cm
            mid = len(t_us) // 2
            k = keep[mid]
            gt = (to_classes(read_label(_W["gt_dir"] / f"{t_us[mid]}.label", len(k))[0], _W["gt_lut"])
                  if has_gt else None)
            xy = seq.lidar(mid)[:, :2]
            panels = [bev_panel(xy, lab, k, gt, cfg.bev_half_width_m, cfg.bev_px_per_m)
                      for lab in (_W["raw"][mid], _W["refined"][mid])]
            img = side_by_side(panels, [f"{sequence} {t_us[mid]}: raw {p.label_lidar.segmenter} labels",
                                        "after refinement (Algorithm 1)"])
            Image.fromarray(img).save(tmp_reports / f"{sequence}.png")
            if has_gt:
                for kind, cm in cms.items():
                    pooled[kind] += cm
                    metrics.update({f"{sequence}_{key}": v for key, v in iou_report(cm, kind).items()})
                    tables[kind][sequence] = confusion_table(cm)
                    text.append(f"{sequence} {kind} (rows truth, columns predicted):\n{format_confusion(cm)}")
        if any(cm.sum() for cm in pooled.values()):
            for kind, cm in pooled.items():
                metrics.update({f"overall_{key}": v for key, v in iou_report(cm, kind).items()})
                tables[kind]["overall"] = confusion_table(cm)
                text.append(f"overall {kind} (rows truth, columns predicted):\n{format_confusion(cm)}")
                if kind in ("raw", "refined"):
                    log.info("confusion of the %s labels, all sequences (rows truth, columns predicted):\n%s",
                             kind, format_confusion(cm))
            for c in ("vehicle", "vegetation", "building"):
                metrics[f"overall_refine_gain_iou_{c}"] = (metrics[f"overall_refined_iou_{c}"]
                                                           - metrics[f"overall_raw_iou_{c}"])
            metrics["overall_points_evaluated"] = int(pooled["raw"].sum())
            metrics["overall_compare_every"] = int(cfg.compare_every)
        else:
            log.warning("no sequence has per-point LiDAR ground truth (none of %s exists; only the synthetic world "
                        "writes it): the metrics file is empty", ", ".join(str(g) for g in looked))
        (tmp_reports / "confusion.json").write_text(json.dumps(tables, indent=2) + "\n")
        (tmp_reports / "confusion.txt").write_text("\n\n".join(text) + "\n")
    clean = {k: (None if isinstance(v, float) and np.isnan(v) else v) for k, v in sorted(metrics.items())}
    write_text_atomic(cfg.metrics, json.dumps(clean, indent=2) + "\n")
    save_resolved(reports, evaluate_labels=cfg, refine_labels=p.refine_labels, label_lidar=p.label_lidar)
    for c in ("vehicle", "vegetation", "building"):
        if f"overall_raw_iou_{c}" in metrics:
            log.info("IoU %s: raw %.3f -> refined %.3f", c, metrics[f"overall_raw_iou_{c}"],
                     metrics[f"overall_refined_iou_{c}"])


if __name__ == "__main__":
    typer.run(main)
