"""Reports of the odometry evaluation: the paper's Table 2 layout, trajectory and Fig. 10 plots."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from pipeline.atomic import atomic_path, write_text_atomic
from pipeline.metrics.drift import Drift


def _fmt(v: float, bold: bool) -> str:
    s = "n/a" if not math.isfinite(v) else f"{v:.3f}"
    return f"**{s}**" if bold and math.isfinite(v) else s


def table2_markdown(
    drift: dict[str, dict[str, Drift]],
    variants: list[str],
    sequences: list[str],
    labels: dict[str, str],
    mean_key: str = "mean",
) -> str:
    """Variants (rows) x sequences (Trans. % / Rot. deg/100 m column pairs), best of each column in bold.

    ``drift[variant][sequence]``; ``drift[variant][mean_key]`` is the last column pair when present.
    """
    cols = list(sequences) + ([mean_key] if any(mean_key in drift[v] for v in variants) else [])
    head = "| Method | " + " | ".join(f"{c} Trans. [%] | {c} Rot. [deg/100m]" for c in cols) + " |"
    sep = "|---|" + "---:|---:|" * len(cols)
    best = {}
    for c in cols:
        for j, attr in enumerate(("trans_pct", "rot_deg_per_100m")):
            vals = [getattr(drift[v][c], attr) for v in variants if c in drift[v]]
            vals = [x for x in vals if math.isfinite(x)]
            best[c, j] = min(vals) if vals else float("nan")
    lines = [head, sep]
    for v in variants:
        cells = []
        for c in cols:
            d = drift[v].get(c)
            for j, attr in enumerate(("trans_pct", "rot_deg_per_100m")):
                x = getattr(d, attr) if d is not None else float("nan")
                cells.append(_fmt(x, math.isfinite(x) and x == best[c, j]))
        lines.append(f"| {labels.get(v, v)} | " + " | ".join(cells) + " |")
    note = (
        "\nTranslational drift in %, rotational in deg/100 m, KITTI segments of 100-800 m; "
        f"'{mean_key}' is the mean of the per-sequence figures. Best of each column in bold.\n"
    )
    return "\n".join(lines) + "\n" + note


def _savefig(fig, path: Path) -> Path:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
    return path


def plot_trajectories(
    path: str | Path,
    title: str,
    xy_gt: np.ndarray,
    xy_by_variant: dict[str, np.ndarray],
    labels: dict[str, str],
) -> Path:
    """Ground truth and every variant's (x, y) [N, 2] in one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    o = xy_gt[0]
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    ax.plot(xy_gt[:, 0] - o[0], xy_gt[:, 1] - o[1], "k-", lw=2.5, label="ground truth")
    for v, xy in xy_by_variant.items():
        ax.plot(xy[:, 0] - o[0], xy[:, 1] - o[1], lw=1.2, label=labels.get(v, v))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east from start [m]")
    ax.set_ylabel("north from start [m]")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    out = _savefig(fig, Path(path))
    plt.close(fig)
    return out


def plot_mse_vs_improvement(
    path: str | Path, sequences: list[str], mse: list[float], improvement_pct: list[float]
) -> Path:
    """The paper's Fig. 10: k-strongest MSE (bars) and drift improvement in % (line) per sequence."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(max(4, 1.3 * len(sequences)), 4))
    x = np.arange(len(sequences))
    ax.bar(x, mse, color="tab:blue", label="MSE raw vs enhanced (k-strongest)")
    ax.set_ylabel("MSE")
    ax.set_xticks(x, sequences, rotation=30, ha="right", fontsize=8)
    ax2 = ax.twinx()
    ax2.plot(x, improvement_pct, "o-", color="tab:red", label="translation drift improvement")
    ax2.set_ylabel("improvement [%]")
    fig.legend(loc="upper left", fontsize=7)
    out = _savefig(fig, Path(path))
    plt.close(fig)
    return out


def write_markdown(path: str | Path, text: str) -> Path:
    return write_text_atomic(path, text)
