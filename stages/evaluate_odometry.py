"""radseg evaluate_odometry: KITTI drift of every odometry variant on the test sequences.

Reads ``<odometry.out_dir>/<variant>/<seq>.txt`` and the ground truth ``applanix/radar_poses.csv``
(evaluation is the only stage that reads it). Writes the DVC metrics JSON (flat keys
``<variant>/<seq>/trans_drift_pct``, ``.../rot_drift_deg_per_100m``, ``<variant>/mean/...`` = mean
of the per-sequence figures as pyboreas reports, ``<variant>/pooled/...`` = all segments pooled as
the KITTI devkit reports), and in ``report_dir``: ``table2.md``, ``trajectories/<seq>.png``,
``fig10_mse.png`` + ``fig10.json``, ``config.json``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import typer

from stages.common import DEFAULT_PARAMS, ParamsOpt, cli_errors, load_params, save_resolved, setup_logging

log = logging.getLogger("radseg.evaluate_odometry")


@cli_errors
def main(params: ParamsOpt = DEFAULT_PARAMS) -> None:
    """Drift per sequence and variant, the Table 2 layout, trajectory plots and the Fig. 10 analysis."""
    import numpy as np

    from pipeline.atomic import write_text_atomic
    from pipeline.errors import ConfigError, DataFormatError
    from pipeline.io.odometry_format import read_boreas_odometry
    from pipeline.io.sequence import open_sequence
    from pipeline.metrics.drift import (
        Drift,
        mean_over_sequences,
        planar_ground_truth,
        pooled,
        segment_errors,
        summarize,
    )
    from pipeline.metrics.odometry_report import plot_mse_vs_improvement, plot_trajectories, table2_markdown
    from pipeline.odometry.variants import LABELS

    setup_logging()
    cfg = load_params(params)
    ev, od = cfg.evaluate_odometry, cfg.odometry
    seqs = list(cfg.data.test)
    if not seqs:
        raise ConfigError(f"{params}: data.test is empty; there is nothing to evaluate")
    report = Path(ev.report_dir)
    drift: dict[str, dict[str, Drift]] = {v: {} for v in ev.variants}
    segs: dict[str, list] = {v: [] for v in ev.variants}
    metrics: dict[str, float] = {}
    for s in seqs:
        seq = open_sequence(cfg.data.sequence_dir(s), cfg.data.dataset)
        gt = seq.radar_poses()
        if gt is None:
            raise DataFormatError(
                seq.root / "applanix" / "radar_poses.csv", "ground-truth radar poses are missing"
            )
        T_gt_all = planar_ground_truth(gt.rpy_rad, gt.xyz_enu_m) if ev.planar else gt.T_enu_sensor()
        xy_runs = {}
        xy_gt = None
        for v in ev.variants:
            t_pred, T_pred = read_boreas_odometry(Path(od.out_dir) / v / f"{s}.txt")
            common, i_gt, i_pr = np.intersect1d(gt.t_us, t_pred, return_indices=True)
            if len(common) < 2:
                raise DataFormatError(
                    Path(od.out_dir) / v / f"{s}.txt",
                    f"only {len(common)} of its times match the ground truth of {s}",
                )
            if len(common) < len(t_pred):
                log.warning(
                    "%s/%s: %d predicted times have no ground truth and are not evaluated",
                    v,
                    s,
                    len(t_pred) - len(common),
                )
            Tg, Tp = T_gt_all[i_gt], T_pred[i_pr]
            seg = segment_errors(Tg, Tp, step=ev.step, planar_2d=ev.planar)
            d = summarize(seg)
            drift[v][s], segs[v] = d, segs[v] + [seg]
            metrics[f"{v}/{s}/trans_drift_pct"] = d.trans_pct
            metrics[f"{v}/{s}/rot_drift_deg_per_100m"] = d.rot_deg_per_100m
            metrics[f"{v}/{s}/segments"] = d.segments
            aligned = Tg[0] @ np.linalg.inv(Tp[0]) @ Tp  # start both at the first ground-truth pose
            xy_runs[v] = aligned[:, :2, 3]
            xy_gt = Tg[:, :2, 3] if xy_gt is None or len(Tg) > len(xy_gt) else xy_gt
        plot_trajectories(report / "trajectories" / f"{s}.png", s, xy_gt, xy_runs, LABELS)
    for v in ev.variants:
        m, pool = mean_over_sequences([drift[v][s] for s in seqs]), pooled(segs[v])
        drift[v]["mean"] = m
        metrics[f"{v}/mean/trans_drift_pct"] = m.trans_pct
        metrics[f"{v}/mean/rot_drift_deg_per_100m"] = m.rot_deg_per_100m
        metrics[f"{v}/pooled/trans_drift_pct"] = pool.trans_pct
        metrics[f"{v}/pooled/rot_drift_deg_per_100m"] = pool.rot_deg_per_100m
    if ev.baseline in ev.variants and ev.best in ev.variants:
        b, g = drift[ev.baseline]["mean"].trans_pct, drift[ev.best]["mean"].trans_pct
        metrics[f"{ev.best}/mean/improvement_over_{ev.baseline}_pct"] = 100 * (b - g) / b
    (report).mkdir(parents=True, exist_ok=True)
    write_text_atomic(report / "table2.md", table2_markdown(drift, ev.variants, seqs, LABELS))

    if ev.mse_variant in ev.variants and ev.baseline in ev.variants and ev.best in ev.variants:
        mse, imp = [], []
        for s in seqs:
            path = Path(od.out_dir) / ev.mse_variant / s / "kstrongest_mse.json"
            try:
                mse.append(float(json.loads(path.read_text())["kstrongest_mse"]))
            except FileNotFoundError:
                raise DataFormatError(
                    path, "missing (run_odometry writes it for semantic variants)"
                ) from None
            b, g = drift[ev.baseline][s].trans_pct, drift[ev.best][s].trans_pct
            imp.append(100 * (b - g) / b)
            metrics[f"{ev.mse_variant}/{s}/kstrongest_mse"] = mse[-1]
        plot_mse_vs_improvement(report / "fig10_mse.png", seqs, mse, imp)
        write_text_atomic(
            report / "fig10.json",
            json.dumps(
                [
                    {"sequence": s, "kstrongest_mse": m, "trans_improvement_pct": i}
                    for s, m, i in zip(seqs, mse, imp, strict=True)
                ],
                indent=2,
            )
            + "\n",
        )
    else:
        log.info(
            "Fig. 10 skipped: evaluate_odometry.variants lacks %s, %s or %s",
            ev.mse_variant,
            ev.baseline,
            ev.best,
        )
    clean = {k: (float(v) if np.isfinite(v) else None) for k, v in metrics.items()}
    write_text_atomic(Path(ev.metrics_path), json.dumps(clean, indent=2, sort_keys=True) + "\n")
    save_resolved(report, data=cfg.data, odometry=od, evaluate_odometry=ev)
    for v in ev.variants:
        m = drift[v]["mean"]
        log.info("%-22s mean trans %.3f %%  rot %.3f deg/100m", v, m.trans_pct, m.rot_deg_per_100m)


if __name__ == "__main__":
    typer.run(main)
