"""How far the radar's own distortions move a registration against a flawless map, with and without deskewing.

A Navtech scan sweeps for 0.25 s: at 10 m/s the vehicle moves 2.5 m and a return shows where the vehicle was at
its azimuth's time, not at the scan's. Its chirp also couples range and Doppler, so a return shows nearer by
``beta * v_r`` (Boreas: 0.049 s; 0.6 m for a wall ahead at 12 m/s). ``localization.deskew`` undoes both with the
odometry's velocity (``pipeline.localization.features.deskew``).

For each drive this script writes the synthetic city's map with no flaws at all (no offset, jitter,
simplification, roof traces, missing or invented buildings), so a registration started at the INS pose should
stay there. It stacks each scan's peaks with the INS poses as the localizer stacks them with the odometry,
registers every fourth scan from the INS pose (``localization.registration``), and prints the registration's
correction in the vehicle frame (longitudinal, lateral, heading), whose mean is the features' bias and whose rms
is what a filter fed with them has to average out, for four settings: none, motion only, Doppler only, both. The
INS is used as the truth here, for evaluation only; no stage reads it. Synthetic world only (the flawless map).

    python bench/localization_deskew.py                                       # data.val
    python bench/localization_deskew.py --raw-dir /tmp/locdrives4 --sequences boreas-2024-06-09-10-00
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "bench"))

import stages  # noqa: E402,F401  the stages' CPU code paths, pinned before numpy loads (stages/cpu_pins.py)

# isort: split
import numpy as np  # noqa: E402
from tune_localization import add_drive_args, drives_of  # noqa: E402

from stages.common import load_params  # noqa: E402

SETTINGS = {"none": (False, 0.0), "motion": (True, 0.0), "doppler": (False, None), "both": (True, None)}
FLAWLESS = {"offset_m": 0.0, "building_sigma_m": 0.0, "simplify_m": 0.0, "missing": 0.0, "invented": 0.0,
            "roof_traced": 0.0}


def flawless_walls(p, d: Path):
    """The city's walls from a map.osm with no flaws."""
    from pipeline.config.sim import SimOsmParams
    from pipeline.localization.map import build_wall_map
    from pipeline.sim.dataset import city
    from pipeline.sim.osm import write_osm

    world = city(p.simulate.world_seed, p.simulate.world_size_m)
    osm = write_osm(d / "flawless.osm", world, p.simulate.world_seed, SimOsmParams(**FLAWLESS))
    b = p.build_map
    return build_wall_map(osm, b.crs, b.party_wall_tol_m, b.party_wall_angle_deg, b.min_wall_m, b.inner_rings)[0]


def registration_errors(p, seq_name: str, walls, every: int = 4) -> dict[str, np.ndarray]:
    """Per setting, [K, 3] (longitudinal m, lateral m, heading rad) of the registrations from the INS pose."""
    from pipeline.io.sequence import open_sequence
    from pipeline.localization.features import ScanStack, deskew, peak_points, surface_points
    from pipeline.localization.localizer import odometry_velocity, planar_from_radar
    from pipeline.localization.registration import register
    from pipeline.odometry import se2

    L = p.localization
    seq = open_sequence(p.data.sequence_dir(seq_name), p.data.dataset)
    gt = seq.radar_poses()
    t = np.asarray(seq.radar_times_us, np.int64)
    at = {int(x): i for i, x in enumerate(gt.t_us)}
    T = gt.T_enu_sensor()
    planar = [planar_from_radar(T[at[int(x)]]) for x in t]
    X, flip = np.array([q[0] for q in planar]), planar[0][1]
    vel = odometry_velocity(X, t)
    beta = L.deskew.doppler_beta_s or 0.049
    stacks = {k: ScanStack(L.surface.stack_scans) for k in SETTINGS}
    out = {k: [] for k in SETTINGS}
    for i in range(len(t)):
        scan = seq.radar(i)
        pts, _, row = peak_points(scan.power * scan.valid[:, None], scan.azimuth_rad, scan.resolution_m, L.peaks,
                                  flip, with_rows=True)
        dt = (scan.azimuth_t_us[row] - scan.t_us) * 1e-6
        for k, (motion, b) in SETTINGS.items():
            b = beta if b is None else b
            stacked = stacks[k].add(deskew(pts, dt, vel[i], b, motion), X[i])
            if i % every:
                continue
            sp = surface_points(stacked, L.surface)
            R = se2.rot(X[i, 2])
            res = register(walls, sp.xy @ R.T + X[i, :2], sp.normal @ R.T, X[i, :2], L.registration)
            if res.ok:
                lon, lat = se2.rot(-X[i, 2]) @ res.delta[:2]
                out[k].append((lon, lat, res.delta[2]))
    return {k: np.array(v).reshape(-1, 3) for k, v in out.items()}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--params", type=Path, default=ROOT / "params.yaml")
    ap.add_argument("--every", type=int, default=4, help="register every this many scans")
    add_drive_args(ap)
    args = ap.parse_args(argv)
    p, seqs = drives_of(load_params(args.params), args, "localization_deskew")
    print(f"registration from the INS pose on a flawless map, every {args.every}th scan; Doppler beta "
          f"{p.localization.deskew.doppler_beta_s or 0.049} s; mean / rms of the correction (m, m, deg)")
    print(f"{'drive':26s} {'deskew':8s} {'scans':>5s} {'longitudinal':>15s} {'lateral':>15s} {'heading deg':>15s}")
    result = {}
    with tempfile.TemporaryDirectory() as d:
        walls = flawless_walls(p, Path(d))
        for s in seqs:
            t0 = time.perf_counter()
            errs = registration_errors(p, s, walls, args.every)
            for k, e in errs.items():
                m, r = e.mean(axis=0), np.sqrt(np.mean(e**2, axis=0))
                m[2], r[2] = np.degrees(m[2]), np.degrees(r[2])
                print(f"{s:26s} {k:8s} {len(e):5d} " + " ".join(f"{a:+7.3f} /{b:6.3f}" for a, b in zip(m, r, strict=True)))
                result[(s, k)] = (m, r)
            print(f"  ({time.perf_counter() - t0:.0f} s)", flush=True)
    return result


if __name__ == "__main__":
    main()
