"""The README's result tables, rendered from the metrics files, so no result in it is typed by hand.

``render_results`` turns the flat metrics dicts (``labels.json``, ``segmentation.json``,
``odometry.json``, ``localization.json``; any may be missing) into a markdown block; ``splice`` puts that
block between the ``<!-- results:start -->`` and ``<!-- results:end -->`` markers of a README text.
Every figure is printed with 3 decimals (Python's rounding of the stored float); a missing key is "–".
"""

from __future__ import annotations

import math
from collections.abc import Sequence

START = "<!-- results:start -->"
END = "<!-- results:end -->"
CLASSES = ("vehicle", "vegetation", "building")
PAPER_TABLE1 = {"vehicle": 0.200, "vegetation": 0.425, "building": 0.340}  # the paper's Table 1 (Boreas): cited


def fmt(v) -> str:
    """3 decimals, "–" for a missing or non-finite value."""
    if v is None or isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        return "–"
    return f"{v:.3f}"


def _row(title: str, cells: Sequence[str]) -> str:
    return f"| {title} | " + " | ".join(cells) + " |"


def _pair(m: dict, a: str, b: str, sep: str) -> list[str]:
    return [f"{fmt(m.get(a.format(c=c)))}{sep}{fmt(m.get(b.format(c=c)))}" for c in CLASSES]


def segmentation_table(labels: dict | None, seg: dict | None, *, segmenter: str, compare: Sequence[str] = ()) -> str:
    """Point IoU of the LiDAR labels (raw → refined) and the radar IoUs, one row per figure, classes as columns."""
    rows = ["| | " + " | ".join(CLASSES) + " |", "|---|" + "---:|" * len(CLASSES)]
    if labels:
        rows.append(_row(f"LiDAR labels, `{segmenter}` segmenter, raw → refined (point IoU in radar FOV, all sequences)",
                         _pair(labels, "overall_raw_iou_{c}", "overall_refined_iou_{c}", " → ")))
        every = int(labels.get("overall_compare_every") or 1)
        subset = f" (every {every}th scan)" if every > 1 else ""
        for name in compare:
            rows.append(_row(f"LiDAR labels, `{name}` segmenter, raw → refined{subset}",
                             _pair(labels, f"overall_{name}_raw_iou_{{c}}", f"overall_{name}_refined_iou_{{c}}", " → ")))
    if seg:
        w = any(k.startswith("weather_") for k in seg)
        rows.append(_row("Radar IoU vs LiDAR labels inside the mask (paper Table 1 metric), clear test",
                         [fmt(seg.get(f"lidar_iou_{c}")) for c in CLASSES]))
        if w:
            rows.append(_row("Radar IoU vs LiDAR labels, rain test", [fmt(seg.get(f"weather_lidar_iou_{c}")) for c in CLASSES]))
        rows.append(_row("Radar IoU vs radar ground truth, inside / beyond LiDAR range (clear)",
                         _pair(seg, "gt_inside_iou_{c}", "gt_beyond_iou_{c}", " / ")))
        if w:
            rows.append(_row("Radar IoU vs radar ground truth, inside / beyond LiDAR range (rain)",
                             _pair(seg, "weather_gt_inside_iou_{c}", "weather_gt_beyond_iou_{c}", " / ")))
            rows.append(_row("LiDAR supervision itself vs radar ground truth, clear / rain",
                             _pair(seg, "labels_vs_gt_iou_{c}", "weather_labels_vs_gt_iou_{c}", " / ")))
        else:
            rows.append(_row("LiDAR supervision itself vs radar ground truth",
                             [fmt(seg.get(f"labels_vs_gt_iou_{c}")) for c in CLASSES]))
    rows.append(_row("Paper, Boreas (Table 1)", [fmt(PAPER_TABLE1[c]) for c in CLASSES]))
    return "\n".join(rows) + "\n"


def _variants(m: dict, suffix: str) -> list[str]:
    """Variant names in the order their ``<variant>/mean/<suffix>`` keys first appear."""
    out: list[str] = []
    for k in m:
        parts = k.split("/")
        if len(parts) == 3 and parts[1] == "mean" and parts[2] == suffix and parts[0] not in out:
            out.append(parts[0])
    return out


def odometry_table(odo: dict, variants: Sequence[str] | None = None, labels: dict[str, str] | None = None) -> str:
    """Drift per variant: mean of the test sequences and pooled segments (translation %, rotation deg/100 m)."""
    variants = list(variants) if variants else _variants(odo, "trans_drift_pct")
    labels = labels or {}
    rows = ["| odometry (test sequences) | drift % (mean) | drift % (pooled) | rot. deg/100 m (mean) | vs baseline % |",
            "|---|---:|---:|---:|---:|"]
    for v in variants:
        imp = next((val for k, val in odo.items() if k.startswith(f"{v}/mean/improvement_over_")), None)
        rows.append(_row(labels.get(v, v), [fmt(odo.get(f"{v}/mean/trans_drift_pct")),
                                            fmt(odo.get(f"{v}/pooled/trans_drift_pct")),
                                            fmt(odo.get(f"{v}/mean/rot_drift_deg_per_100m")),
                                            fmt(imp)]))
    return "\n".join(rows) + "\n"


def localization_table(loc: dict) -> str:
    """Mean localization error (m) per variant: per test sequence and their mean."""
    variants = _variants(loc, "mean_error_m")
    seqs: list[str] = []
    for k in loc:
        parts = k.split("/")
        if len(parts) == 3 and parts[2] == "mean_error_m" and parts[1] != "mean" and parts[1] not in seqs:
            seqs.append(parts[1])
    rows = ["| localization, mean error (m) | " + " | ".join(seqs + ["mean", "mean, drive's offset removed"]) + " |",
            "|---|" + "---:|" * (len(seqs) + 2)]
    for v in variants:
        rows.append(_row(v, [fmt(loc.get(f"{v}/{s}/mean_error_m")) for s in [*seqs, "mean"]]
                         + [fmt(loc.get(f"{v}/mean/offset_removed_mean_m"))]))
    return "\n".join(rows) + "\n"


def render_results(labels: dict | None, seg: dict | None, odo: dict | None, loc: dict | None = None, *,
                   segmenter: str, compare: Sequence[str] = (), variants: Sequence[str] | None = None,
                   variant_labels: dict[str, str] | None = None) -> str:
    """The whole generated block (without the markers)."""
    parts = ["<!-- written by `python -m stages.report_readme` from data/metrics/*.json: do not edit -->\n"]
    if labels or seg:
        parts.append(segmentation_table(labels, seg, segmenter=segmenter, compare=compare))
    if odo:
        parts.append(odometry_table(odo, variants, variant_labels))
    if loc:
        parts.append(localization_table(loc))
    return "\n".join(parts)


def splice(text: str, block: str) -> str:
    """``text`` with everything between the START and END markers replaced by ``block``."""
    i, j = text.find(START), text.find(END)
    if i < 0 or j < 0 or j < i:
        raise ValueError(f"no '{START}' ... '{END}' markers (in this order)")
    return text[: i + len(START)] + "\n" + block.rstrip("\n") + "\n" + text[j:]


def current_block(text: str) -> str:
    """What lies between the markers now (as ``splice`` writes it)."""
    i, j = text.find(START), text.find(END)
    if i < 0 or j < 0 or j < i:
        raise ValueError(f"no '{START}' ... '{END}' markers (in this order)")
    return text[i + len(START) : j].strip("\n") + "\n"
