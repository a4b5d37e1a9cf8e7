"""Choose the localization settings that are ours (not Radar-OSM's published values) on the validation split,
by how closely the map-based variants follow the map.

For every ``data.val`` sequence it runs the real stages once into a temporary folder: ``segment_radar``
(the trained model of ``--model-dir``), ``run_odometry`` for the odometry the variants read (``cfear3`` and
``only_building_imu`` by default) and ``build_map``. Then, for each setting, ``localize_osm`` with every
map variant of ``--variants`` and its 2-D position errors against the INS. The score is the mean, over those
variants and sequences, of ``evaluate_localization``'s ``offset_removed_mean_m``: the mean error once the
drive's constant offset is removed (the baseline and the method share the setting, so neither is tuned
against the other). Why not the plain mean error, which the script prints too: the synthetic map, like OSM,
is drawn a constant offset (1.5 m) away from the buildings, and the filter starts at the true first pose;
every setting that makes the filter follow the map less (a registration gate under the offset, a larger
point sigma) then scores better on the plain error while the localizer stops using the map. On
``boreas-2024-06-08-15-30`` a 1 m gate took the plain mean error from 1.50 to 1.20 m that way.
The filter's map-offset state (``filter.offset_init_sigma_m``, ``filter.q_offset_m2``) is the exception:
it is there to remove that offset, which the offset-removed score cannot see, so it is scored with
``--score plain``; check then that the offset-removed error (printed beside) does not grow, i.e. that the
localizer still follows the map.

A coordinate search (``bench/tuning.py``) goes one key at a time and extends a grid while its best value
lies on an edge. Neither the training nor the test drives are touched.

Beside the score, each setting prints the issue's other per-drive targets on these drives: per variant, in
how many drive-maps it ends nearer the truth than dead reckoning (``odometry_only``, run alongside) and
in how many its error stays bounded (the second half's p95 at most 1.25 times the first half's).
It also prints on how many drive-maps 0, 1, .., all of the variants are unbounded together (the map's flaws
decide boundedness when the counts pile up at 0 and at all), and each variant's mean error by tenth of the drive
(drift grows; a bounded error goes flat).

On a map whose outlines are displaced per building (the default synthetic map's roof traces) the score of a
single drive and map moves by a metre between neighbouring settings: which walls the filter locks onto
decides it. ``--map-draws N`` scores every setting on N maps of the synthetic city: the params' map and N-1
more draws of ``simulate.osm``'s flaws (seeds ``world_seed + 1000 k``), so a setting is chosen for how it
handles such a map, not one map's accidents (synthetic world only).

    python bench/tune_localization.py                      # the default grids below
    python bench/tune_localization.py --only registration.loss_scale_m --grid registration.loss_scale_m=0.3,0.5
    python bench/tune_localization.py --map-draws 3
    python bench/tune_localization.py --map-draws 8 --score plain --only filter.offset_init_sigma_m,filter.q_offset_m2
    python bench/tune_localization.py --raw-dir /tmp/locdrives --sequences boreas-2024-06-09-10-00,boreas-2024-06-10-14-00
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import stages  # noqa: E402,F401  the stages' CPU code paths, pinned before numpy loads (stages/cpu_pins.py)

# isort: split
import numpy as np  # noqa: E402
import yaml  # noqa: E402
from tuning import add_search_args, coordinate_search, grids_from_args, quiet_stages, val_split  # noqa: E402

from stages.common import load_params  # noqa: E402

# localization.<section>.<key>: every value here is "our choice" in params.yaml (Radar-OSM publishes the rest),
# and the Radar-OSM values the offset state (ours) changes the balance of: the process and measurement noise.
# filter.q_yaw_rad2 reaches only the variants whose odometry has no filter.q_yaw_by_odometry_rad2 entry (in
# params.yaml: all but semantic_odometry); that one is chosen by scoring its variant alone (docs/localization.md)
GRID = {
    "registration.loss_scale_m": [0.25, 0.5, 1.0],
    "registration.point_sigma_m": [0.25, 0.5, 1.0],
    "registration.lateral_starts_m": [0.0, 1.0, 1.5],  # also register from beside the prediction (0: off)
    "registration.coarse_distance_m": [0.0, 3.0, 4.0],  # the first round's gate, shrinking to max_distance_m (0: off)
    "surface.max_flatness": [0.2, 0.3, 0.45],
    "filter.gate_m": [2.0, 3.0, 4.5],
    "continuity.up_weight": [1.0, 2.0, 4.0],
    "continuity.down_weight": [0.05, 0.2, 0.5],
    "continuity.bonus_m": [0.0, 0.5, 1.0],
    "continuity.reach_m": [0.0, 1.0, 2.0],
    "continuity.memory_scans": [4, 8, 20],
    "continuity.confirm_scans": [1, 3, 5],  # a wall is tracked after this many registrations used it
    "continuity.side_of": ["points", "wall"],  # a track's side: its points' majority, or the wall's own
    "filter.q_yaw_rad2": [0.017, 0.001, 0.0001],
    "filter.q_lateral_m2": [0.17, 0.04, 0.01],
    "filter.q_longitudinal_m2": [0.4, 0.1, 0.025],
    "filter.offset_init_sigma_m": [0.0, 1.5, 3.0],  # the map-offset state: score with --score plain (docstring)
    "filter.q_offset_m2": [1e-5, 1e-4, 1e-3],
    "filter.sigma_lateral_m": [0.4, 0.8, 1.6],  # Radar-OSM's 0.8 was set without the offset state; the variants
    # whose features filter.sigma_lateral_by_features_m names keep its value (params.yaml: the semantic ones)
    "filter.q_distance_m": [0.0, 10.0],  # the pose noise per 10 m driven instead of per 1.25 s (0: per time)
    "filter.heading_bias_sigma_rad_m": [0.0, 1e-4, 3e-4],  # the odometry's heading-rate bias as a state (0: none)
    "filter.q_heading_bias": [1e-10, 1e-9, 1e-8],
    "filter.normal_yaw_sigma_rad": [0.0, 0.02, 0.05],  # the heading from the normals (0: off)
    "filter.sigma_yaw_rad": [0.05, 0.1, 0.2],  # the registration's heading sigma floor (Radar-OSM: 0.1 rad)
    "filter.init_sigma_rad": [0.002, 0.005, 0.02],  # the heading sigma about the first INS pose
    "filter.building_sigma_m": [0.0, 1.0, 2.0],  # per-building outline shifts as filter states (0: none)
    "filter.building_memory_scans": [8, 20, 60],
    "filter.building_store": [False, True],  # a marginalised building's shift comes back when the drive does
    "filter.building_moves_walls": [False, True],  # associate against where the building states put the walls
}
BOUNDS = {"registration.loss_scale_m": (0.05, 5.0), "registration.point_sigma_m": (0.05, 5.0),
          "registration.lateral_starts_m": (0.0, 10.0), "registration.coarse_distance_m": (0.0, 10.0),
          "surface.max_flatness": (0.05, 1.0), "filter.gate_m": (0.5, 20.0), "continuity.up_weight": (1.0, 20.0),
          "continuity.down_weight": (0.0, 1.0), "continuity.bonus_m": (0.0, 2.0),
          "continuity.reach_m": (0.0, 8.0), "continuity.memory_scans": (1, 400),
          "filter.q_yaw_rad2": (1e-7, 0.1), "filter.q_lateral_m2": (1e-4, 2.0),
          "filter.q_longitudinal_m2": (1e-4, 4.0), "filter.offset_init_sigma_m": (0.0, 20.0),
          "filter.q_offset_m2": (1e-7, 1.0), "filter.sigma_lateral_m": (0.05, 10.0),
          "filter.sigma_yaw_rad": (0.005, 3.0), "filter.normal_yaw_sigma_rad": (0.0, 1.0), "filter.q_distance_m": (0.0, 100.0),
          "filter.init_sigma_rad": (1e-4, 0.2),
          "filter.heading_bias_sigma_rad_m": (0.0, 0.01), "filter.q_heading_bias": (0.0, 1e-4),
          "filter.building_sigma_m": (0.0, 20.0), "filter.building_memory_scans": (1, 4000)}
MAP_VARIANTS = ["hong", "hong_continuity", "semantic_data", "semantic_odometry"]


def _get(loc: dict, key: str):
    section, name = key.split(".")
    return loc[section][name]


def _has(loc: dict, key: str) -> bool:
    section, name = key.split(".")
    return isinstance(loc.get(section), dict) and name in loc[section]


def read_with_ins(p, seq_name: str, txt: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t_us, poses, the INS radar poses at those scans) of a trajectory in the Boreas odometry format on
    ``seq_name``; poses are [S, 4, 4]."""
    from pipeline.io.odometry_format import read_boreas_odometry
    from pipeline.io.sequence import open_sequence

    gt = open_sequence(p.data.sequence_dir(seq_name), p.data.dataset).radar_poses()
    index = {int(t): i for i, t in enumerate(gt.t_us)}
    t, T = read_boreas_odometry(txt)
    return t, T, gt.T_enu_sensor()[[index[int(x)] for x in t]]


def drive_scan_errors(p, seq_name: str, txt: Path) -> dict:
    """``per_scan_errors`` (``pipeline.metrics.localization``) of a localization trajectory (Boreas odometry
    format) against the INS of ``seq_name``."""
    from pipeline.metrics.localization import per_scan_errors

    _, T, ins = read_with_ins(p, seq_name, txt)
    return per_scan_errors(T, ins)


def drive_errors(p, seq_name: str, txt: Path):
    """``LocError`` (``pipeline.metrics.localization``) of a localization trajectory against the INS."""
    from pipeline.metrics.localization import summarize

    return summarize(drive_scan_errors(p, seq_name, txt))


def variants_of(p, text: str, script: str) -> list[str]:
    """The localization variants of a comma-separated ``--variants``; exits naming ``script`` on an unknown one."""
    variants = [v for v in text.split(",") if v]
    unknown = [v for v in variants if v not in p.localization.definitions]
    if unknown:
        raise SystemExit(f"{script}: unknown localization variant(s) {unknown}")
    return variants


def inputs_of(p, variants: list[str]) -> tuple[list[str], bool]:
    """(the odometry variants that localization ``variants`` read, whether ``segment_radar`` must run for them:
    a variant takes the building radar's points, or its odometry runs on the masked radar)."""
    defs = p.localization.definitions
    odometries = sorted({defs[v].odometry for v in variants})
    segment = any(defs[v].features == "semantic" for v in variants) or bool(
        set(odometries) & set(p.odometry.semantic_variants))
    return odometries, segment


BOUNDED_RATIO = 1.25  # issue 11: p95 of a drive's second half at most this times the first half's


def bounded(r) -> bool:
    """Issue 11's bounded target for one run (a ``LocError``): its second half's p95 at most ``BOUNDED_RATIO``
    times its first half's."""
    return r.p95_second_half_m / r.p95_first_half_m <= BOUNDED_RATIO


def target_counts(runs: dict[str, list], dead: list) -> list[str]:
    """Issue 11's two per-drive targets besides the mean error, counted over the drive-maps of one setting:
    how many of a variant's runs (``LocError`` per drive and map, in the order of ``dead``, dead reckoning's
    ``LocError`` of the same drives) end nearer the truth than dead reckoning, and how many are bounded (the
    second half's p95 at most ``BOUNDED_RATIO`` times the first's). A report, not the score."""
    lines = []
    for v, rs in runs.items():
        below = sum(r.end_error_m < o.end_error_m for r, o in zip(rs, dead, strict=True))
        ratio = [r.p95_second_half_m / r.p95_first_half_m for r in rs]
        n_bounded = sum(bounded(r) for r in rs)
        lines.append(f"{v}: end below dead reckoning {below}/{len(rs)}, bounded {n_bounded}/{len(rs)} "
                     f"(p95 2nd/1st half median {np.median(ratio):.2f}x, max {max(ratio):.2f}x)")
    return lines


def bounded_together(runs: dict[str, list]) -> str:
    """How the unbounded runs fall on the drive-maps: the number of drive-maps on which 0, 1, .., all of the
    variants are unbounded (``runs`` as ``target_counts``'). Where the map's flaws decide boundedness, the
    counts pile up at 0 and at all; where a variant's own filter drifts, at 1."""
    rs = list(runs.values())
    unbounded = np.array([[not bounded(r) for r in v] for v in rs])
    counts = np.bincount(unbounded.sum(axis=0), minlength=len(rs) + 1)
    return (f"unbounded together: drive-maps with 0..{len(rs)} of the {len(rs)} variants unbounded "
            + " / ".join(str(int(c)) for c in counts))


def error_by_tenth(errors: list[np.ndarray]) -> str:
    """The mean over a variant's runs of the mean error in each tenth of the drive (``errors``: the per-scan
    2-D errors of each run): flat from some tenth on is a bounded error, growing is drift."""
    tenths = np.array([[part.mean() for part in np.array_split(e, 10)] for e in errors])
    return " ".join(f"{x:.2f}" for x in tenths.mean(axis=0)) + " m"


def add_drive_args(ap: argparse.ArgumentParser) -> None:
    """``--raw-dir`` / ``--sequences``: purpose-made drives in place of ``data.val`` (see :func:`drives_of`)."""
    ap.add_argument("--raw-dir", type=Path, default=None,
                    help="use purpose-made drives in this folder instead of data.val (with --sequences; "
                         "bench/sim_localization_drives.py writes drives shaped like the test drives)")
    ap.add_argument("--sequences", default="", help="comma-separated drives of --raw-dir (never a test drive)")


def drives_of(p, args, script: str):
    """(params, drives): ``data.val``, or with ``--raw-dir`` the ``--sequences`` there and params whose
    ``data.raw_dir`` points at that folder (so the errors read those drives' INS)."""
    if args.raw_dir is None:
        return p, val_split(p, script)
    seqs = [x for x in args.sequences.split(",") if x]
    if not seqs or set(seqs) & set(p.data.test):
        raise SystemExit(f"{script}: --raw-dir needs --sequences, none of them a test drive")
    return with_raw_dir(p, args.raw_dir), seqs


def with_raw_dir(p, raw_dir: Path):
    """Params whose ``data.raw_dir`` is ``raw_dir`` (purpose-made drives: the errors read their INS)."""
    return p.model_copy(update={"data": p.data.model_copy(update={"raw_dir": str(Path(raw_dir).resolve())})})


def draw_seed(p, k: int) -> int:
    """Seed of draw ``k`` of the synthetic map: ``world_seed + 1000 k`` (k = 0 is the pipeline's map)."""
    return p.simulate.world_seed + 1000 * k


def map_draw(path: Path, world, p, k: int, cfg=None) -> Path:
    """Write draw ``k`` of the synthetic map with the flaws ``cfg`` (default ``simulate.osm``)."""
    from pipeline.sim.osm import write_osm

    return write_osm(path, world, draw_seed(p, k), cfg or p.simulate.osm)


def inputs_params(base: dict, p, d: str) -> dict:
    """The params dict ``base`` pointing at the inputs that :func:`make_inputs` writes into folder ``d``."""
    q = yaml.safe_load(yaml.safe_dump(base))
    q["data"].update(raw_dir=str(Path(p.data.raw_dir).resolve()), work_dir=f"{d}/work")
    q["odometry"]["out_dir"] = f"{d}/odometry"
    q["build_map"]["out_dir"] = f"{d}/map"
    q["localization"]["odometry_dir"] = f"{d}/odometry"
    return q


def make_inputs(base: dict, p, seqs: list[str], d: str, odometries: list[str], model_dir: Path | None) -> dict:
    """Run ``segment_radar`` (not with ``model_dir`` None: see :func:`inputs_of`) and ``run_odometry``
    (``odometries``) on ``seqs`` into the temporary folder ``d`` (the inputs every localization run shares,
    made once) and return the params dict pointing at them."""
    from stages.run_odometry import main as run_odometry
    from stages.segment_radar import main as segment_radar

    q = inputs_params(base, p, d)
    pfile = Path(d) / "params_inputs.yaml"
    pfile.write_text(yaml.safe_dump(q))
    for s in seqs:
        with quiet_stages(f"segment_radar / run_odometry on {s}"):
            if model_dir is not None:
                segment_radar(sequence=s, params_path=pfile, model_dir=model_dir)
            run_odometry(sequence=s, variants=",".join(odometries), params=pfile)
    return q


def main(argv: list[str] | None = None) -> dict:
    from pipeline.metrics.localization import summarize
    from stages.build_map import main as build_map
    from stages.localize_osm import main as localize_osm

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--model-dir", type=Path, default=ROOT / "data/models/unet")
    ap.add_argument("--variants", default=",".join(MAP_VARIANTS), help="map variants scored (comma-separated)")
    ap.add_argument("--score", choices=["offset_removed", "plain"], default="offset_removed",
                    help="offset_removed (default): how closely the variants follow the map; plain: the mean error "
                         "against the INS, for the filter's map-offset state (filter.offset_init_sigma_m)")
    ap.add_argument("--map-draws", type=int, default=1,
                    help="score on this many draws of the synthetic map (1: the params' map only)")
    add_drive_args(ap)
    add_search_args(ap)
    args = ap.parse_args(argv)
    p, seqs = drives_of(load_params(args.params), args, "tune_localization")
    grids = grids_from_args(args, GRID)
    variants = variants_of(p, args.variants, "tune_localization")
    odometries, segment = inputs_of(p, variants)
    base = yaml.safe_load(Path(args.params).read_text())
    # the search starts from the params' values: a key they lack stops here, before minutes of input making
    lacking = [k for k in grids if not _has(base["localization"], k)]
    if lacking:
        raise SystemExit(f"tune_localization: {args.params} has no localization setting {lacking} to start from")
    start = {k: _get(base["localization"], k) for k in grids}
    split = "validation split" if args.raw_dir is None else "purpose-made validation drives"
    scored = "mean error m" if args.score == "plain" else "mean error m with the drive's constant offset removed"
    field = "mean_error_m" if args.score == "plain" else "offset_removed_mean_m"  # the LocError field scored
    print(f"{split} {seqs}; variants {variants} (odometry {odometries}); score: -({scored}) over variants and "
          "sequences, higher is better; shown: mean error / offset removed", flush=True)
    with tempfile.TemporaryDirectory() as d:
        q = make_inputs(base, p, seqs, d, odometries, args.model_dir if segment else None)
        q["localization"]["variants"] = ["odometry_only", *variants]  # dead reckoning: the end-error target
        maps = [None]  # None: the params' build_map.osm
        if args.map_draws > 1:
            from pipeline.sim.dataset import city

            world = city(p.simulate.world_seed, p.simulate.world_size_m)
            maps += [str(map_draw(Path(d) / f"draw{k}.osm", world, p, k)) for k in range(1, args.map_draws)]
        for s in seqs:
            for k, osm in enumerate(maps):
                m = yaml.safe_load(yaml.safe_dump(q))
                m["build_map"]["out_dir"] = f"{d}/map{k}"
                if osm is not None:
                    m["build_map"]["osm"] = osm
                mfile = Path(d) / f"params_map{k}.yaml"
                mfile.write_text(yaml.safe_dump(m))
                with quiet_stages(f"build_map on {s}, map {k}"):
                    build_map(sequence=s, params=mfile)
        runs = [0]

        def score(setting: dict) -> float:
            runs[0] += 1
            r = yaml.safe_load(yaml.safe_dump(q))
            for key, value in setting.items():
                section, name = key.split(".")
                r["localization"][section][name] = value
            errors, runs_of, dead = [], {v: [] for v in variants}, []
            tenths = {v: [] for v in variants}  # per-scan errors of each run, for error_by_tenth
            label = ", ".join(f"{k}={v}" for k, v in setting.items())
            print(f"    {label}", flush=True)
            for k in range(len(maps)):
                r["build_map"]["out_dir"] = f"{d}/map{k}"
                r["localization"]["out_dir"] = out = f"{d}/loc{runs[0]}_{k}"
                pfile = Path(d) / f"params{runs[0]}_{k}.yaml"
                pfile.write_text(yaml.safe_dump(r))
                for s in seqs:
                    with quiet_stages(f"localize_osm on {s}, map {k}"):
                        localize_osm(sequence=s, variant=r["localization"]["variants"], params=pfile)
                    scan = {v: drive_scan_errors(p, s, Path(out) / v / f"{s}.txt") for v in variants}
                    row = {v: summarize(e) for v, e in scan.items()}
                    for v, e in scan.items():
                        tenths[v].append(e["error_m"])
                    dead.append(drive_errors(p, s, Path(out) / "odometry_only" / f"{s}.txt"))
                    for v, e in row.items():
                        runs_of[v].append(e)
                        errors.append(getattr(e, field))
                    print(f"      {s}" + (f" map {k}" if len(maps) > 1 else "") + ": "
                          + "  ".join(f"{v} {e.mean_error_m:.4f} / {e.offset_removed_mean_m:.4f} m"
                                      for v, e in row.items()), flush=True)
            print("\n".join(f"      targets, {t}" for t in target_counts(runs_of, dead)), flush=True)
            print(f"      targets, {bounded_together(runs_of)}", flush=True)
            print("\n".join(f"      mean error by tenth of the drive, {v}: {error_by_tenth(e)}"
                             for v, e in tenths.items()), flush=True)
            return -float(np.mean(errors))

        best, final = coordinate_search(start, grids, score, rounds=args.rounds, bounds=BOUNDS,
                                        max_extend=args.max_extend)
    print("chosen: " + ", ".join(f"localization.{k}={best[k]}" for k in grids) + f"   ({scored} {-final:.4f})")
    return best


if __name__ == "__main__":
    main()
