"""Shared fixtures. ``tiny_world``: a raw folder with two tiny simulated sequences and map.osm."""

from __future__ import annotations

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def tiny_world(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Raw dir with two tiny sequences (clear, rain; 3 s at rest, then 14 m driven) and ``map.osm``, made once."""
    from pipeline.sim import simulate_dataset
    from pipeline.sim.profiles import tiny_profile

    out = tmp_path_factory.mktemp("tiny_world")
    simulate_dataset(tiny_profile(num_sequences=2), out, progress=False)
    return out


@pytest.fixture(scope="session")
def tiny_cfg():
    from pipeline.sim.profiles import tiny_profile

    return tiny_profile(num_sequences=2)
