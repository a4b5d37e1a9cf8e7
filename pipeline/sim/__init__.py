"""The synthetic driving world: a procedural city, drives through it, and Boreas-format sensor data.

``simulate_dataset(cfg, out_dir)`` writes every sequence of ``cfg`` (a ``SimulateParams``) plus
``map.osm``; see ``docs/conventions.md`` for the files.
"""

from pipeline.sim.dataset import simulate_dataset, simulate_sequence

__all__ = ["simulate_dataset", "simulate_sequence"]
