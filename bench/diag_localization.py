"""Where and how a localization variant loses the map: a timeline of one drive on one map draw.

Runs ``localize_osm`` for ``--variants`` on one drive (``data.val`` by default, or a purpose-made drive of
``bench/sim_localization_drives.py`` with ``--raw-dir``) against draw ``--draw`` of the synthetic map, with
``--set localization.<section>.<key>=value`` overrides, and prints per variant:

- a timeline every ``--every`` scans: distance driven, 2-D error, lateral / longitudinal / yaw error, and over the
  scans since the last row how many registrations were accepted / rejected, the mean applied correction and
  the associations the continuity changed;
- where the error first exceeds ``--lost-m`` (the map is lost), and the scans before it that took the error
  from under 2 m to over ``--lost-m``, each with its registration's correction and continuity changes.

Choose nothing from a test drive; this reads validation or purpose-made drives only. ``--keep DIR`` keeps the
inputs (``segment_radar``, ``run_odometry``) in DIR and reuses them on the next call.

    python bench/diag_localization.py --raw-dir /tmp/locdrives --sequence boreas-2024-06-09-10-00 --draw 4 \
        --variants hong,hong_continuity --set localization.continuity.reach_m=1 --keep /tmp/diag
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

from tune_localization import (  # noqa: E402
    drive_scan_errors,
    inputs_of,
    inputs_params,
    make_inputs,
    map_draw,
    variants_of,
    with_raw_dir,
)
from tuning import quiet_stages, val_split  # noqa: E402

from stages.common import load_params  # noqa: E402

INPUT_FREE = ("localization", "build_map", "evaluate_localization")  # params sections the kept inputs do not use


def _set(r: dict, text: str) -> None:
    key, _, value = text.partition("=")
    parts = key.split(".")
    if len(parts) != 3 or parts[0] != "localization":
        raise SystemExit(f"diag_localization: --set wants localization.<section>.<key>=value, got {text!r}")
    section = r["localization"].get(parts[1])
    if not isinstance(section, dict):
        raise SystemExit(f"diag_localization: no parameter section localization.{parts[1]}")
    section[parts[2]] = yaml.safe_load(value)


def read_log(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = {}
    for k in rows[0]:
        try:
            out[k] = np.array([float(r[k]) if r[k] not in ("True", "False") else r[k] == "True" for r in rows])
        except ValueError:
            out[k] = np.array([r[k] for r in rows])
    return out


def timeline(e: dict, lg: dict, every: int, lost_m: float) -> list[str]:
    """The lines printed for one variant (``e``: ``per_scan_errors``, ``lg``: its log.csv columns)."""
    err, dist = e["error_m"], e["distance_m"]
    corr = np.hypot(lg["corr_dx_m"], lg["corr_dy_m"])
    reg, rej, chg = lg["registered"].astype(bool), lg["rejected"].astype(bool), lg["continuity_changed"]
    yaw = np.degrees(e["yaw_rad"])
    lines = ["   scan  driven m  error m  lat m  lon m  yaw deg  reg/rej  mean corr m  changed"]
    for a in range(0, len(err), every):
        b = min(a + every, len(err))
        c = corr[a:b][reg[a:b]]
        lines.append(f"  {a:5d}  {dist[a]:8.1f}  {err[a]:7.2f}  {e['lateral_m'][a]:+5.1f}  {e['longitudinal_m'][a]:+5.1f}"
                     f"  {yaw[a]:+7.2f}  {reg[a:b].sum():3d}/{rej[a:b].sum():<3d}  {c.mean() if len(c) else 0.0:11.2f}"
                     f"  {int(chg[a:b].sum()):7d}")
    over = np.flatnonzero(err > lost_m)
    if not len(over):
        lines.append(f"  kept the map: maximum error {err.max():.2f} m (<= {lost_m:g} m)")
        return lines
    i = int(over[0])
    below = np.flatnonzero(err[:i] < 2.0)
    s = int(below[-1]) if len(below) else 0
    lines.append(f"  lost the map at scan {i} ({dist[i]:.0f} m driven): error {err[i]:.2f} m; "
                 f"from scan {s} (error {err[s]:.2f} m):")
    for j in range(s, i + 1):
        lines.append(f"    {j:5d}  error {err[j]:6.2f}  lat {e['lateral_m'][j]:+6.2f}  lon {e['longitudinal_m'][j]:+6.2f}"
                     f"  yaw {yaw[j]:+6.2f}  {'reg' if reg[j] else 'rej' if rej[j] else '---'}  corr {lg['corr_dx_m'][j]:+5.2f} "
                     f"{lg['corr_dy_m'][j]:+5.2f} {lg['corr_dyaw_rad'][j]:+.3f}  assoc {int(lg['associations'][j]):3d}"
                     f"  changed {int(chg[j]):3d}  obs {int(lg['observable'][j])}  {lg['reason'][j]}")
    return lines


def main(argv: list[str] | None = None) -> None:
    from pipeline.sim.dataset import city
    from stages.build_map import main as build_map
    from stages.localize_osm import main as localize_osm

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--model-dir", type=Path, default=ROOT / "data/models/unet")
    ap.add_argument("--raw-dir", type=Path, default=None, help="purpose-made drives (default: data.val)")
    ap.add_argument("--sequence", default="", help="the drive (default: the first of data.val)")
    ap.add_argument("--draw", type=int, default=0, help="map draw k (seed world_seed + 1000 k; 0: the params' map)")
    ap.add_argument("--variants", default="hong,hong_continuity")
    ap.add_argument("--set", action="append", default=[], metavar="localization.SECTION.KEY=VALUE")
    ap.add_argument("--every", type=int, default=50, help="scans per timeline row")
    ap.add_argument("--lost-m", type=float, default=10.0)
    ap.add_argument("--keep", type=Path, default=None, help="keep (and reuse) the inputs in this folder")
    args = ap.parse_args(argv)
    p = load_params(args.params)
    if args.raw_dir is not None:
        p = with_raw_dir(p, args.raw_dir)
        seq = args.sequence
    else:
        seq = args.sequence or val_split(p, "diag_localization")[0]
    if not seq or seq in p.data.test:
        raise SystemExit("diag_localization: name a validation or purpose-made drive (never a test drive)")
    variants = variants_of(p, args.variants, "diag_localization")
    odometries, segment = inputs_of(p, variants)
    base = yaml.safe_load(Path(args.params).read_text())
    with contextlib.ExitStack() as stack:
        d = str(args.keep) if args.keep else stack.enter_context(tempfile.TemporaryDirectory())
        Path(d).mkdir(parents=True, exist_ok=True)
        tag = "_".join(odometries) + ("" if segment else "_peaks")  # peaks only: no segment_radar
        cached = Path(d) / tag / f"inputs_{seq}.yaml"
        # the kept inputs are reused while the settings that made them are unchanged; the localization's own
        # settings always come from --params (a kept file once carried its whole params, and later runs
        # silently localized with the settings of the day the inputs were made)
        made_by = {k: v for k, v in base.items() if k not in INPUT_FREE} | {"raw_dir": str(args.raw_dir),
                                                                          "model_dir": str(args.model_dir)}
        if cached.exists() and yaml.safe_load(cached.read_text()) == made_by:
            q = inputs_params(base, p, str(cached.parent))
        else:
            cached.parent.mkdir(parents=True, exist_ok=True)
            q = make_inputs(base, p, [seq], str(cached.parent), odometries, args.model_dir if segment else None)
            cached.write_text(yaml.safe_dump(made_by))
        r = yaml.safe_load(yaml.safe_dump(q))
        for s in args.set:
            _set(r, s)
        if args.draw:
            world = city(p.simulate.world_seed, p.simulate.world_size_m)
            r["build_map"]["osm"] = str(map_draw(Path(d) / f"draw{args.draw}.osm", world, p, args.draw))
        r["build_map"]["out_dir"] = f"{d}/map{args.draw}"
        r["localization"]["out_dir"] = out = f"{d}/loc"
        pfile = Path(d) / "params_diag.yaml"
        pfile.write_text(yaml.safe_dump(r))
        with quiet_stages(f"build_map / localize_osm on {seq}"):
            build_map(sequence=seq, params=pfile)
            localize_osm(sequence=seq, variant=variants, params=pfile)
        print(f"{seq}, map draw {args.draw}, overrides {args.set or 'none'}")
        for v in variants:
            e = drive_scan_errors(p, seq, Path(out) / v / f"{seq}.txt")
            print(f"{v}: mean error {e['error_m'].mean():.3f} m, max {e['error_m'].max():.2f} m")
            print("\n".join(timeline(e, read_log(Path(out) / v / seq / "log.csv"), args.every, args.lost_m)))


if __name__ == "__main__":
    main()
