"""The report's sections: the paper's tables with our figures beside the published ones.

Every number comes from the metrics files passed in (flat-key dicts as the evaluation stages write
them) or from ``paper.py``; nothing is typed in here.
"""

from __future__ import annotations

from pathlib import Path

from pipeline.report import paper
from pipeline.report.document import Section, Table, fmt
from pipeline.report.headline import CLASSES, _num, _split

TABLE1_ORDER = ("building", "vehicle", "vegetation")  # the paper's column order


def _pct_change(new: float | None, old: float | None) -> str:
    if new is None or old is None or old == 0:
        return "–"
    return f"{100 * (new - old) / old:+.1f} %"


def table1(seg: dict) -> Section:
    rows = []
    for label, prefix in (("radseg, clear test drives, vs LiDAR labels (Table 1 metric)", "lidar"),
                          ("radseg, weather test drives, vs LiDAR labels", "weather_lidar"),
                          ("radseg, clear, vs radar truth inside LiDAR range", "gt_inside"),
                          ("radseg, clear, vs radar truth beyond LiDAR range", "gt_beyond"),
                          ("LiDAR labels themselves vs radar truth, clear", "labels_vs_gt")):
        vals = [_num(seg.get(f"{prefix}_iou_{c}")) for c in TABLE1_ORDER]
        if any(v is not None for v in vals):
            rows.append([label] + [fmt(v) for v in vals])
    for ds in ("boreas", "oxford"):
        rows.append([f"paper, {ds.capitalize()}"] + [fmt(paper.TABLE1_IOU[ds][c]) for c in TABLE1_ORDER])
    return Section("Table 1: radar segmentation (IoU)",
                   "The paper can only score against LiDAR labels inside LiDAR range; the synthetic world "
                   "also has the radar's own truth, inside and beyond that range.",
                   [Table(["", *TABLE1_ORDER], rows)])


def refinement(labels: dict) -> Section:
    rows = []
    prefixes = sorted({k[len("overall_"):-len("_raw_iou_vehicle")] for k in labels
                       if k.startswith("overall_") and k.endswith("_raw_iou_vehicle") and k != "overall_raw_iou_vehicle"})
    for name, pre in [("configured segmenter", "overall_")] + [(p, f"overall_{p}_") for p in prefixes]:
        cells = []
        for c in CLASSES:
            raw, ref = _num(labels.get(f"{pre}raw_iou_{c}")), _num(labels.get(f"{pre}refined_iou_{c}"))
            cells.append(f"{fmt(raw)} → {fmt(ref)}")
        if any(c != "– → –" for c in cells):
            rows.append([name, *cells])
    every = int(_num(labels.get("overall_compare_every")) or 1)
    subset = f" The other segmenters are scored on every {every}th scan." if every > 1 else ""
    return Section("Label refinement (Algorithm 1): LiDAR point IoU, raw → refined",
                   "Inside the radar's vertical field of view, every sequence with ground truth pooled." + subset,
                   [Table(["segmenter", *CLASSES], rows)])


def _drift(odo: dict, variant: str, seq: str) -> tuple[float | None, float | None]:
    return _num(odo.get(f"{variant}/{seq}/trans_drift_pct")), _num(odo.get(f"{variant}/{seq}/rot_drift_deg_per_100m"))


def _variants(metrics: dict) -> list[str]:
    seen: list[str] = []
    for k in metrics:
        s = _split(k)
        if s and s[0] not in seen:
            seen.append(s[0])
    return seen


def _sequences(metrics: dict, variant: str) -> list[str]:
    return [s[1] for k in metrics if (s := _split(k)) and s[0] == variant and s[2] in ("trans_drift_pct", "mean_error_m")
            and s[1] not in ("mean", "pooled")]


def table2(odo: dict, title: str, published: dict, baseline: str = "cfear3") -> Section:
    variants = _variants(odo)
    seqs = _sequences(odo, variants[0]) if variants else []
    base_ours = _num(odo.get(f"{baseline}/mean/trans_drift_pct"))
    base_paper = paper.table2_mean(published, baseline)
    rows = []
    for v in variants:
        ours = [_drift(odo, v, s) for s in seqs]
        mean = _drift(odo, v, "mean")
        pub = paper.table2_mean(published, v)
        rows.append([v] + [f"{fmt(t)} / {fmt(r)}" for t, r in ours] + [f"{fmt(mean[0])} / {fmt(mean[1])}",
                    _pct_change(mean[0], base_ours), "–" if pub is None else f"{pub[0]:.3f} / {pub[1]:.3f}",
                    "–" if pub is None or base_paper is None else _pct_change(pub[0], base_paper[0])])
    header = ["variant", *[f"{s} trans % / rot °/100 m" for s in seqs], "mean", f"vs {baseline}",
              "paper mean", f"paper vs {baseline}"]
    return Section(title, "KITTI drift over 100–800 m segments (2-D, a segment every 4 scans), per test drive and "
                   "the mean over drives (pyboreas' convention); the paper's mean is over its six Boreas sequences.",
                   [Table(header, rows)])


def fig10(odo: dict, variant: str, best: str, baseline: str = "cfear3") -> Section:
    rows = []
    for k, v in odo.items():
        s = _split(k)
        if s and s[0] == variant and s[2] == "kstrongest_mse":
            b, g = _num(odo.get(f"{baseline}/{s[1]}/trans_drift_pct")), _num(odo.get(f"{best}/{s[1]}/trans_drift_pct"))
            rows.append([s[1], fmt(_num(v), 1), _pct_change(g, b)])
    return Section(f"Fig. 10: k-strongest MSE of raw vs {variant} radar, and the odometry gain",
                   f"Gain: {best} against {baseline}, translational drift.",
                   [Table(["test drive", "k-strongest MSE", f"{best} vs {baseline}"], rows)])


def table5(loc: dict) -> Section:
    variants = _variants(loc)
    seqs = _sequences(loc, variants[0]) if variants else []
    hong = _num(loc.get("hong/mean/mean_error_m"))
    pub = paper.TABLE5_POSITION_ERROR_M["boreas"]
    rows = []
    for v in variants:
        mean = _num(loc.get(f"{v}/mean/mean_error_m"))
        p = paper.mean(pub[v]) if v in pub else None
        rows.append([v] + [fmt(_num(loc.get(f"{v}/{s}/mean_error_m")), 2) for s in seqs]
                    + [fmt(mean, 2), _pct_change(mean, hong), fmt(p, 2),
                       _pct_change(p, paper.mean(pub["hong"])) if p is not None else "–",
                       fmt(_num(loc.get(f"{v}/mean/offset_removed_mean_m")), 2)])
    header = ["variant", *seqs, "mean", "vs hong", "paper Boreas mean", "paper vs hong", "mean, offset removed"]
    return Section("Table 5: OSM localization, average position error (m)",
                   "2-D distance to the INS position at every radar scan, pose tracking from the first INS pose. "
                   "Last column: the mean error once each drive's constant offset is removed (the map's own "
                   "misplacement, which no variant can see; docs/localization.md).",
                   [Table(header, rows)])


def weather(seg: dict, odo: dict | None, weather_seqs: list[str], clear_seqs: list[str]) -> Section:
    rows = []
    for label, prefix in (("radar vs LiDAR labels", "lidar"), ("radar vs radar truth, inside LiDAR range", "gt_inside"),
                          ("LiDAR labels vs radar truth", "labels_vs_gt")):
        for c in CLASSES:
            a, b = _num(seg.get(f"{prefix}_iou_{c}")), _num(seg.get(f"weather_{prefix}_iou_{c}"))
            if a is not None or b is not None:
                rows.append([f"{label}: {c} IoU", fmt(a), fmt(b)])
    if odo:
        for v in ("cfear3", "only_building_imu"):
            for key, unit in (("trans_drift_pct", "%"), ("rot_drift_deg_per_100m", "°/100 m")):
                a = [_num(odo.get(f"{v}/{s}/{key}")) for s in clear_seqs]
                b = [_num(odo.get(f"{v}/{s}/{key}")) for s in weather_seqs]
                if any(x is not None for x in a + b):
                    rows.append([f"{v} drift ({unit})", " / ".join(fmt(x) for x in a), " / ".join(fmt(x) for x in b)])
    return Section("Weather: clear against rain/snow test drives", "",
                   [Table(["figure", "clear", "weather"], rows)])


def pictures(title: str, paths: list[Path], caption: str) -> Section:
    return Section(title, images=[(f"{caption}: {p.stem}", p) for p in paths])
