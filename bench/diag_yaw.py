"""Where CFEAR-3's steady yaw error comes from (docs/odometry.md, "The steady yaw error").

Runs ``cfear3`` (no gyro) on the validation and training drives (never the test drives) in several
settings and records, per scan, the yaw error of the scan's increment against the ground truth
(deg), the ground-truth speed (m/s) and yaw rate (rad/s), and the left/right balance of the yaw
information of the scan's surface points ((right - left) / all of sum (p x n)^2, radar frame: x
forward, y right, z down). Purpose-made drives (bench/sim_yaw_drives.py) join with ``--extra
LABEL=RAW_DIR``. Settings:

- ``baseline``: params.yaml's odometry.
- ``no_compensation``: motion compensation off (the sweep's distortion left in).
- ``doppler``: the k-strongest returns moved back by the simulated radar's Doppler range shift,
  ``+ beta * v_r`` along the ray (``v_r`` the radar's velocity along it, from the motion estimate;
  ``beta`` = simulate.radar.doppler_beta_s), before motion compensation.
- ``mirrored``: every scan mirrored left/right (azimuth a -> -a, each azimuth's time kept), scored
  against the mirrored ground truth: the exact mirror image of the drive (scene, lane side and sweep
  direction mirrored together). An error that follows the data flips sign; a handedness of the
  odometry code itself (a sign slip favouring one turning direction) would keep it.

Prints a table per drive and setting (final yaw error, yaw error per 100 m on straight driving,
correlations of the per-metre yaw error with speed and balance) and saves the figure
``docs/img/yaw_error_diagnosis.png``.

    PYTHONPATH=$PWD python bench/diag_yaw.py --params params.yaml [--drives val,train]
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

SETTINGS = ("baseline", "no_compensation", "doppler", "mirrored")


def mirror_scan(scan):
    """The scan mirrored about its x axis: azimuth a -> -a (encoder negated), each row's time and power kept
    (the mirror image of the measurement, the sweep's direction mirrored with it)."""
    from pipeline.io.radar_png import ENCODER_SIZE

    enc = (ENCODER_SIZE - np.asarray(scan.encoder, np.int64)) % ENCODER_SIZE
    return dataclasses.replace(scan, encoder=enc.astype(np.asarray(scan.encoder).dtype))


@contextlib.contextmanager
def doppler_corrected(beta_s: float):
    """Patch the CFEAR loop's motion compensation to first undo a Doppler range shift of ``-beta_s * v_r``."""
    import pipeline.odometry.cfear as cfear
    from pipeline.localization.features import undo_doppler

    plain = cfear.motion_compensate

    def with_doppler(xy_m, dt_s, velocity):
        return plain(undo_doppler(xy_m, velocity, beta_s), dt_s, velocity)

    cfear.motion_compensate = with_doppler
    try:
        yield
    finally:
        cfear.motion_compensate = plain


def heading(T: np.ndarray) -> np.ndarray:
    return np.unwrap(np.arctan2(T[:, 1, 0], T[:, 0, 0]))


def run(drive, cfg, setting: str, beta_s: float, mirror: bool) -> dict:
    from pipeline.odometry.cfear import run_sequence
    from pipeline.odometry.kstrongest import kstrongest_points

    scans = [mirror_scan(s) for s in drive["scans"]] if mirror else drive["scans"]
    ctx = doppler_corrected(beta_s) if setting == "doppler" else contextlib.nullcontext()
    with ctx:
        _, T, _ = run_sequence(scans, cfg)
    T_gt = drive["T_gt"]
    Rg = np.linalg.inv(T_gt[0]) @ T_gt
    th_gt = heading(Rg) * (-1 if mirror else 1)
    th = heading(np.linalg.inv(T[0]) @ T)
    t_s = drive["t_us"] * 1e-6
    ds = np.r_[0.0, np.linalg.norm(np.diff(Rg[:, :2, 3], axis=0), axis=1)]
    dt = np.r_[np.nan, np.diff(t_s)]
    e_inc = np.rad2deg(np.r_[0.0, np.diff(th - th_gt)])  # deg per scan
    from pipeline.odometry.surfels import compute_surfels

    bal = []
    for s in scans:  # yaw information of the surface points, right (y > 0) against left
        p = kstrongest_points(s, cfg.k, cfg.z_min, cfg.min_range_m)
        sf = compute_surfels(p.xy_m, p.intensity, resolution_m=cfg.resolution_m, z_min=cfg.z_min,
                             min_points=cfg.min_points, max_condition=cfg.max_condition)
        p_, n_ = sf.mean_m, sf.normal
        info = (p_[:, 0] * n_[:, 1] - p_[:, 1] * n_[:, 0]) ** 2  # (d residual / d theta)^2, point to line
        right, left = info[sf.mean_m[:, 1] > 0].sum(), info[sf.mean_m[:, 1] < 0].sum()
        bal.append((right - left) / max(right + left, 1e-9))
    return {"setting": setting, "yaw_err_deg": np.rad2deg(th - th_gt), "e_inc_deg": e_inc, "ds_m": ds,
            "speed_mps": ds / dt, "yaw_rate_rps": np.r_[np.nan, np.diff(th_gt)] / dt, "balance": np.array(bal),
            "dist_m": np.cumsum(ds)}


def summary(r: dict) -> dict:
    straight = (np.abs(r["yaw_rate_rps"]) < 0.02) & (r["speed_mps"] > 1.0)
    per_m = r["e_inc_deg"][straight] / r["ds_m"][straight]
    per100 = 100.0 * np.sum(r["e_inc_deg"][straight]) / max(np.sum(r["ds_m"][straight]), 1e-9)
    turning = (np.abs(r["yaw_rate_rps"]) >= 0.02) & (r["speed_mps"] > 1.0)
    per100_turn = 100.0 * np.sum(r["e_inc_deg"][turning]) / max(np.sum(r["ds_m"][turning]), 1e-9)
    return {"final": float(r["yaw_err_deg"][-1]), "straight_per100": float(per100),
            "turn_per100": float(per100_turn), "straight_m": float(np.sum(r["ds_m"][straight])),
            "corr_speed": float(np.corrcoef(per_m, r["speed_mps"][straight])[0, 1]),
            "corr_balance": float(np.corrcoef(per_m, r["balance"][straight])[0, 1]),
            "mean_balance": float(np.mean(r["balance"][straight]))}


def _short(name: str) -> str:
    return name.replace("boreas-2024-", "")


def figure(results: dict, out: Path) -> None:
    """Three panels: yaw error along each drive (baseline, Doppler-corrected, mirrored with its sign flipped);
    the straight-driving yaw error rate of every drive and setting; per-scan rate against left/right balance."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(17, 5.2))
    styles = {"baseline": "-", "doppler": "--", "mirrored": ":", "no_compensation": "-."}
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    names = list(results)
    for k, name in enumerate(names):
        c = colours[k % len(colours)]
        for r in results[name]:
            if r["setting"] == "no_compensation":
                continue
            sign, tag = (-1, "mirrored (sign flipped)") if r["setting"] == "mirrored" else (1, r["setting"])
            ax[0].plot(r["dist_m"], sign * r["yaw_err_deg"], styles[r["setting"]], color=c, lw=1.2,
                       label=f"{_short(name)} {tag}")
    settings = [s for s in ("baseline", "doppler", "mirrored", "no_compensation")
                if any(r["setting"] == s for runs in results.values() for r in runs)]
    width = 0.8 / len(settings)
    for j, st in enumerate(settings):
        vals = [next((summary(r)["straight_per100"] for r in results[n] if r["setting"] == st), np.nan) for n in names]
        ax[1].bar(np.arange(len(names)) + (j - (len(settings) - 1) / 2) * width, vals, width, label=st)
    ax[1].set_xticks(np.arange(len(names)), [_short(n) for n in names], rotation=30, ha="right", fontsize=8)
    ax[1].axhline(0, color="k", lw=0.8)
    for k, name in enumerate(names):
        b = results[name][0]
        straight = (np.abs(b["yaw_rate_rps"]) < 0.02) & (b["speed_mps"] > 3.0)
        per_m = 100 * b["e_inc_deg"][straight] / b["ds_m"][straight]
        bal = b["balance"][straight]
        ax[2].scatter(bal, per_m, s=5, alpha=0.35, color=colours[k % len(colours)])
        edges = np.quantile(bal, np.linspace(0, 1, 6)) if len(bal) >= 25 else np.array([])
        if len(edges):
            idx = np.clip(np.digitize(bal, edges[1:-1]), 0, 4)
            ax[2].plot([np.mean(bal[idx == i]) for i in range(5)], [np.mean(per_m[idx == i]) for i in range(5)],
                       "o-", color=colours[k % len(colours)], label=f"{_short(name)} (quintile means)")
    ax[0].set(title="CFEAR-3 (no gyro): yaw error along the drive", xlabel="distance driven (m)",
              ylabel="yaw error (deg)")
    ax[1].set(title="yaw error rate while driving straight", ylabel="yaw error per distance (deg/100 m)")
    ax[2].set(title="straight, > 3 m/s: per-scan yaw error rate vs left/right balance (baseline)",
              xlabel="(right - left) / all yaw information of the surface points", ylabel="yaw error rate (deg/100 m)")
    ax[2].set_ylim(-10, 10)
    ax[2].title.set_fontsize(9)
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=6.5)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> None:
    from pipeline.io.sequence import open_sequence
    from pipeline.metrics.drift import planar_ground_truth
    from stages.common import load_params
    from stages.run_odometry import cfear_config

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--drives", default="val,train", help="splits to run on (val, train; never test)")
    ap.add_argument("--settings", default=",".join(SETTINGS))
    ap.add_argument("--extra", action="append", default=[], metavar="LABEL=RAW_DIR",
                    help="a purpose-made drive folder holding the sequence of the same name (repeatable)")
    ap.add_argument("--extra-settings", default="baseline,doppler")
    ap.add_argument("--out", type=Path, default=ROOT / "docs/img/yaw_error_diagnosis.png")
    args = ap.parse_args(argv)
    p = load_params(args.params)
    splits = [s for s in args.drives.split(",") if s]
    if "test" in splits:
        raise SystemExit("diag_yaw: never on the test drives")
    names = [(n, p.data.sequence_dir(n), args.settings) for s in splits for n in getattr(p.data, s)]
    for item in args.extra:
        label, _, raw = item.partition("=")
        for d in sorted(Path(raw).iterdir()):
            if d.is_dir():
                if d.name in p.data.test:
                    raise SystemExit("diag_yaw: never on the test drives")
                names.append((f"{label}:{d.name}", d, args.extra_settings))
    cfg = cfear_config(p.odometry)
    beta = p.simulate.radar.doppler_beta_s
    results = {}
    print(f"{'drive':<32} {'setting':<16} {'final yaw':>10} {'straight':>10} {'turns':>10} {'straight m':>10} "
          f"{'corr v':>7} {'corr bal':>8} {'bal':>6}")
    print(f"{'':<32} {'':<16} {'(deg)':>10} {'deg/100m':>10} {'deg/100m':>10}")
    for name, folder, settings in names:
        seq = open_sequence(folder, p.data.dataset)
        t = seq.radar_times_us
        gt = seq.radar_poses()
        T_all = planar_ground_truth(gt.rpy_rad, gt.xyz_enu_m)
        _, i_gt, i_scan = np.intersect1d(gt.t_us, t, return_indices=True)
        drive = {"scans": [seq.radar(i) for i in range(len(t))], "t_us": np.asarray(t, np.int64),
                 "T_gt": T_all[i_gt[np.argsort(i_scan)]]}
        runs = []
        for setting in [s for s in settings.split(",") if s]:
            c = dataclasses.replace(cfg, motion_compensation=setting != "no_compensation")
            r = run(drive, c, setting, beta, mirror=setting == "mirrored")
            runs.append(r)
            s = summary(r)
            print(f"{name:<32} {setting:<16} {s['final']:>+10.3f} {s['straight_per100']:>+10.3f} "
                  f"{s['turn_per100']:>+10.3f} {s['straight_m']:>10.0f} {s['corr_speed']:>+7.2f} "
                  f"{s['corr_balance']:>+8.2f} {s['mean_balance']:>+6.2f}", flush=True)
        results[name] = runs
    figure(results, args.out)


if __name__ == "__main__":
    main()
