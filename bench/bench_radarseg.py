"""Bench: render_bev scans/s (target >= 50) and segment_radar full scans/s (target >= 8) at default params.

Uses the tests' tiny moving world at Boreas size (400 azimuths, 1344 raw bins = 80 m), 2 torch threads.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.config import Params  # noqa: E402
from pipeline.io.sequence import open_sequence  # noqa: E402
from pipeline.radarseg.bev import PolarGrid, PoseTrack, SequenceRenderer  # noqa: E402
from pipeline.radarseg.segment import RadarSegmenter  # noqa: E402
from pipeline.radarseg.unet import RadarUNet, UNetSpec  # noqa: E402
from pipeline.store import Ragged, open_store  # noqa: E402
from tests.radarseg_world import write_world  # noqa: E402


def main() -> None:
    torch.set_num_threads(2)
    p = Params()
    with tempfile.TemporaryDirectory() as d:
        root, lab_path = write_world(Path(d) / "raw", Path(d) / "work" / "labels.zarr", radar_scans=8, azimuths=400, bins=3360)
        seq = open_sequence(root)
        lab = open_store(lab_path)
        lab_t = np.asarray(lab["t_us"][:])
        label, keep = Ragged(lab, "label"), Ragged(lab, "keep")
        idx = {int(t): i for i, t in enumerate(seq.lidar_times_us)}
        rp, lp = seq.radar_poses(), seq.lidar_poses()
        scans = [seq.radar(i) for i in range(len(seq.radar_times_us))]
        grid = PolarGrid(scans[0].num_bins, scans[0].resolution_m, p.render_bev.range_pool,
                         p.render_bev.min_range_m, p.render_bev.max_range_m)
        rend = SequenceRenderer(grid, PoseTrack(rp.t_us, rp.T_enu_sensor()), PoseTrack(lp.t_us, lp.T_enu_sensor()),
                                lab_t, lambda j: (label[j], keep[j]), lambda t: seq.lidar(idx[t]))
        t0 = time.perf_counter()
        for s in scans:
            rend.render(s)
        dt = time.perf_counter() - t0
        print(f"render_bev: {len(scans) / dt:.1f} scans/s (400 x 3360 raw bins, pool {grid.range_pool}, "
              f"decoded scans, ~2.7k labelled points per lidar scan)")
        t0 = time.perf_counter()
        for i in range(len(scans)):
            seq.radar(i)
        print(f"radar PNG read: {len(scans) / (time.perf_counter() - t0):.1f} scans/s")
        tp, sp = p.train, p.segment_radar
        model = RadarUNet(UNetSpec(tp.width, tp.depth)).eval()
        seg = RadarSegmenter(model, range_pool=grid.range_pool, window_bins=sp.window_bins, overlap=sp.overlap,
                             batch=sp.batch, threshold=sp.threshold, variants=sp.variants)
        seg.segment(scans[0].power)
        t0 = time.perf_counter()
        for s in scans:
            seg.segment(s.power)
        dt = time.perf_counter() - t0
        print(f"segment_radar: {len(scans) / dt:.1f} full scans/s (400 x 3360 raw = 400 x {grid.num_bins} pooled, "
              f"width {tp.width}, depth {tp.depth}, window {sp.window_bins}, overlap {sp.overlap})")


if __name__ == "__main__":
    main()
