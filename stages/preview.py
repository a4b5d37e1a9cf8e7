"""radseg preview SEQ --scan N --out file.png: radar (Cartesian), its ground truth, LiDAR BEV, map, trajectory."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, cli_errors, load_params


@cli_errors
def main(
    seq: Annotated[str, typer.Argument(help="sequence folder, or a sequence name under data.raw_dir")],
    scan: Annotated[int, typer.Option(help="radar scan index")] = 0,
    out: Annotated[Path, typer.Option(help="PNG to write")] = Path("preview.png"),
    osm: Annotated[Path | None, typer.Option(help="OSM map (default: map.osm beside the sequence)")] = None,
    half_m: Annotated[float, typer.Option(help="half side of the bird's-eye panels (m)")] = 80.0,
    params: Annotated[Path, typer.Option(help="params.yaml (for data.raw_dir)")] = DEFAULT_PARAMS,
) -> None:
    """Write one PNG showing radar scan ``scan`` of ``seq`` with the nearest LiDAR scan and the map."""
    import numpy as np

    from pipeline.atomic import write_bytes_atomic
    from pipeline.errors import ConfigError
    from pipeline.io.groundtruth import read_radar_mask_png
    from pipeline.io.osm import read_osm_buildings
    from pipeline.io.sequence import open_sequence
    from pipeline.preview import render_preview

    root = Path(seq)
    if not root.is_dir():
        root = Path(load_params(params).data.raw_dir) / seq
    if not root.is_dir():
        raise ConfigError(f"{seq}: neither a folder nor a sequence under data.raw_dir")
    s = open_sequence(root)
    n = len(s.radar_times_us)
    if not 0 <= scan < n:
        raise ConfigError(f"{root}: --scan {scan} out of range (the sequence has {n} radar scans)")
    radar = s.radar(scan)
    gt_path = root / "groundtruth" / "radar" / f"{radar.t_us}.png"
    gt = read_radar_mask_png(gt_path) if gt_path.exists() else None
    pts = None
    T_enu_lidar = None
    if len(s.lidar_times_us):
        j = int(np.argmin(np.abs(s.lidar_times_us - radar.t_us)))
        pts = s.lidar(j)
        lp = s.lidar_poses()
        if lp is not None:
            T_enu_lidar = lp.T_enu_sensor()[j]
    rp = s.radar_poses()
    traj = rp.xyz_enu_m if rp is not None else None
    osm_path = osm or root.parent / "map.osm"
    rings = read_osm_buildings(osm_path) if osm_path.exists() else []
    png = render_preview(radar, s.T_radar_lidar(), pts, gt, traj, scan, T_enu_lidar, rings,
                         title=f"{s.name} radar scan {scan} (t = {radar.t_us} us)", half_m=half_m)
    write_bytes_atomic(out, png)
    typer.echo(f"wrote {out} ({len(png) / 1024:.0f} KB)")


if __name__ == "__main__":
    typer.run(main)
