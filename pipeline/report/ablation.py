"""The ablation table: DVC experiments against their baseline, one row each, from ``dvc exp show --json``.

Input is the parsed JSON DVC 3 prints (a list: the ``workspace`` entry, then one entry per commit shown,
each with ``experiments``: groups whose ``revs[0]`` holds ``data.params`` and ``data.metrics`` by file,
``{"params.yaml": {"data": {...}}}``, ``{"results/metrics.json": {"data": {...}}}``, and an ``executor``
that says ``queued`` / ``running`` while the experiment has no results). The baseline is the first
commit shown (HEAD), or the workspace when no commit is. Each row names the params the experiment
changed (``-S`` syntax) and the headline figures, with the change against the baseline.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any

from pipeline.report.document import Section, Table, fmt, table_markdown

PARAMS_FILE = "params.yaml"
METRICS_FILE = "results/metrics.json"

# (nested key in results/metrics.json, column header, digits): the figures an ablation moves
HEADLINE_COLUMNS: tuple[tuple[str, str, int], ...] = (
    ("labels.refined.vegetation_iou", "refined labels veg IoU", 3),
    ("labels.refined.building_iou", "refined labels bld IoU", 3),
    ("segmentation.clear.vehicle_iou", "radar veh IoU", 3),
    ("segmentation.clear.vegetation_iou", "radar veg IoU", 3),
    ("segmentation.clear.building_iou", "radar bld IoU", 3),
    ("odometry.cfear3.trans_drift_pct", "CFEAR-3 drift %", 3),
    ("odometry.only_building_imu.trans_drift_pct", "only building + IMU drift %", 3),
    ("localization.hong.mean_error_m", "Hong error m", 2),
    ("localization.semantic_odometry.mean_error_m", "semantic odometry error m", 2),
)

# (param, value) -> what the paper calls that ablation (README, "Experiments, sweeps and ablations")
ABLATIONS: dict[tuple[str, Any], str] = {
    ("segment_ground.fov.enabled", False): "no radar-FOV filter",
    ("refine_labels.enabled", False): "no label refinement",
    ("train.dice_weight", 0): "focal loss only",
    ("train.focal_weight", 0): "dice loss only",
}

COMMANDS = """dvc exp run --queue -S segment_ground.fov.enabled=false   # no radar-FOV filter
dvc exp run --queue -S refine_labels.enabled=false        # no label refinement
dvc exp run --queue -S train.dice_weight=0                # focal loss only
dvc exp run --queue -S train.focal_weight=0               # dice loss only
dvc exp run --queue -S train.lr=3e-4                      # learning-rate sweep
dvc exp run --queue -S train.lr=3e-3
dvc queue start -j 2
python -m stages.report_ablation                          # this table, once the queue is done"""


@dataclass
class Experiment:
    name: str
    rev: str
    params: dict[str, Any] = field(default_factory=dict)   # flat dotted keys of params.yaml
    metrics: dict[str, Any] = field(default_factory=dict)  # flat dotted keys of results/metrics.json
    state: str = "done"                                    # done | queued | running | failed | ...


def flatten(d: Any, prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``; a non-dict is one value under ``prefix``."""
    if not isinstance(d, dict):
        return {prefix: d} if prefix else {}
    out: dict[str, Any] = {}
    for k, v in d.items():
        out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def _file_data(section: Any, name: str) -> dict:
    entry = (section or {}).get(name) or {}
    return entry.get("data") or {}


def _experiment(rev: dict, name: str | None, state: str, params_file: str, metrics_file: str) -> Experiment:
    data = rev.get("data") or {}
    params = flatten(_file_data(data.get("params"), params_file))
    metrics = flatten(_file_data(data.get("metrics"), metrics_file))
    if rev.get("error"):
        state = "failed"
    return Experiment(name or rev.get("name") or str(rev.get("rev", ""))[:7], str(rev.get("rev", "")), params,
                      metrics, state)


def parse_exp_show(entries: list, params_file: str = PARAMS_FILE,
                   metrics_file: str = METRICS_FILE) -> tuple[Experiment | None, list[Experiment]]:
    """(baseline, its experiments in the order DVC lists them) from ``dvc exp show --json``."""
    if not isinstance(entries, list):
        raise ValueError(f"dvc exp show --json gives a list of revisions, got {type(entries).__name__}")
    commits = [e for e in entries if isinstance(e, dict) and e.get("rev") != "workspace"]
    base_entry = commits[0] if commits else next((e for e in entries if isinstance(e, dict)), None)
    if base_entry is None:
        return None, []
    baseline = _experiment(base_entry, base_entry.get("name") or "workspace", "done", params_file, metrics_file)
    exps = []
    for group in base_entry.get("experiments") or []:
        revs = group.get("revs") or []
        if not revs:
            continue
        executor = group.get("executor")
        state = (executor.get("state") if isinstance(executor, dict) else None) or "done"
        exps.append(_experiment(revs[0], group.get("name"), "done" if state == "success" else state,
                                params_file, metrics_file))
    return baseline, exps


def _value(v: Any) -> str:
    """A param value as ``dvc exp run -S`` takes it (YAML: false, null, 0.0003)."""
    return json.dumps(v) if isinstance(v, bool) or v is None else str(v)


def changed_params(baseline: dict[str, Any], exp: dict[str, Any]) -> dict[str, Any]:
    """Params whose value differs from the baseline's (added keys too; removed ones as None)."""
    keys = list(exp) + [k for k in baseline if k not in exp]
    return {k: exp.get(k) for k in keys if baseline.get(k) != exp.get(k) or (k in baseline) != (k in exp)}


def _ablation_name(key: str, value: Any) -> str | None:
    for (k, v), name in ABLATIONS.items():  # compared by type too: False is not 0 here
        if k == key and isinstance(value, bool) == isinstance(v, bool) and value == v:
            return name
    return None


def describe(changes: dict[str, Any]) -> str:
    """``-S`` assignments of the changes, with the paper's name of a known ablation in front."""
    if not changes:
        return "(no param change)"
    names = [n for k, v in changes.items() if (n := _ablation_name(k, v))]
    sets = ", ".join(f"`{k}={_value(v)}`" for k, v in changes.items())
    return f"{'; '.join(names)}: {sets}" if names else sets


def _cell(v: Any, base: Any, digits: int, is_base: bool) -> str:
    if not isinstance(v, int | float) or isinstance(v, bool):
        return "–"
    if is_base or not isinstance(base, int | float) or isinstance(base, bool):
        return fmt(float(v), digits)
    return f"{fmt(float(v), digits)} ({float(v) - float(base):+.{digits}f})"


def ablation_table(entries: list, columns: tuple[tuple[str, str, int], ...] = HEADLINE_COLUMNS,
                   params_file: str = PARAMS_FILE, metrics_file: str = METRICS_FILE) -> str | None:
    """Markdown table of the baseline and every experiment of ``dvc exp show --json``; None without experiments.

    One row per experiment: its name, the params it changed against the baseline, then each headline
    figure (with its change against the baseline in brackets); a column no row has is left out.
    """
    baseline, exps = parse_exp_show(entries, params_file, metrics_file)
    if baseline is None or not exps:
        return None
    return table_markdown(_table(baseline, exps, columns))


def _table(baseline: Experiment, exps: list[Experiment], columns) -> Table:
    cols = [c for c in columns if any(c[0] in e.metrics for e in [baseline, *exps])]
    rows = [[f"{baseline.name} (baseline)", "–"] + [_cell(baseline.metrics.get(k), None, d, True) for k, _, d in cols]]
    for e in exps:
        what = describe(changed_params(baseline.params, e.params))
        if e.state != "done":
            what += f" ({e.state})"
        rows.append([e.name, what] + [_cell(e.metrics.get(k), baseline.metrics.get(k), d, False) for k, _, d in cols])
    return Table(["experiment", "changed params", *[h for _, h, _ in cols]], rows, align_right_from=2)


def ablation_section(entries: list | None, why_none: str = "") -> Section:
    """The report section: the table, or, without experiments, that there are none and how to run them."""
    baseline, exps = parse_exp_show(entries) if entries is not None else (None, [])
    title = "Ablations: DVC experiments against the baseline"
    if baseline is None or not exps:
        reason = f" ({why_none})" if why_none else ""
        return Section(title, f"No DVC experiments exist{reason}. The paper's ablations and the learning-rate sweep "
                       f"are queued and run with:\n\n```bash\n{COMMANDS}\n```")
    return Section(title, f"Baseline: {baseline.name} ({baseline.rev[:7]}); in brackets each figure's change "
                   "against it. Figures from `results/metrics.json` of each experiment (`dvc exp show`).",
                   [_table(baseline, exps, HEADLINE_COLUMNS)])
