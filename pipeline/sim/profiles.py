"""Named simulation profiles: the default dataset and the ``tiny`` one tests use."""

from __future__ import annotations

from pipeline.config.sim import SimLidarParams, SimRadarParams, SimSequenceParams, SimulateParams


def tiny_profile(num_sequences: int = 1, route_length_m: float = 14.0) -> SimulateParams:
    """A small city, a short radar range and a few seconds of driving: for tests.

    The LiDAR keeps the default resolution (32 x 512): alignment checks need its real point density,
    and casting it is cheap. The radar keeps 5 rays across the beam so 3 lie inside the -3 dB width.
    """
    seqs = [SimSequenceParams(name=f"boreas-2024-06-0{3 + k}-10-15", seed=100 + k, route_length_m=route_length_m,
                              weather="clear" if k == 0 else "rain") for k in range(num_sequences)]
    return SimulateParams(world_seed=3, world_size_m=250.0, profile="tiny", sequences=seqs, workers=1,
                          lidar=SimLidarParams(beams=32, azimuth_steps=512),
                          radar=SimRadarParams(azimuths=400, range_bins=1200, rays_horizontal=5, rays_vertical=2,
                                               compress_level=1))


def resolve(cfg: SimulateParams) -> SimulateParams:
    """Apply the named profile: ``tiny`` replaces the sensors and city size by the tiny ones."""
    if cfg.profile == "tiny":
        t = tiny_profile()
        return cfg.model_copy(update={"lidar": t.lidar, "radar": t.radar, "world_size_m": t.world_size_m})
    return cfg
