"""The ``radseg`` command: one subcommand per stage (the DVC stages call the same functions)."""

from __future__ import annotations

import importlib

import typer

app = typer.Typer(
    help="radseg: semantic spinning radar from free LiDAR labels. Each subcommand is one DVC stage; "
    "run `dvc repro` to chain them.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)



@app.callback()
def _root() -> None:
    """radseg: one subcommand per pipeline stage."""


# (subcommand, module under stages/) in pipeline order. A new stage is one line here.
STAGES: list[tuple[str, str]] = [
    ("inspect", "inspect_sequence"),
    ("simulate", "simulate"),
    ("index_raw", "index_raw"),
    ("preview", "preview"),
    ("segment_ground", "segment_ground"),
    ("label_lidar", "label_lidar"),
    ("refine_labels", "refine_labels"),
    ("evaluate_labels", "evaluate_labels"),
    ("render_bev", "render_bev"),
    ("train", "train"),
    ("segment_radar", "segment_radar"),
    ("evaluate_segmentation", "evaluate_segmentation"),
    ("run_odometry", "run_odometry"),
    ("evaluate_odometry", "evaluate_odometry"),
    ("build_map", "build_map"),
    ("fetch_map", "fetch_map"),  # real data, needs internet; never run by dvc
    ("localize_osm", "localize_osm"),
    ("evaluate_localization", "evaluate_localization"),
    ("report", "report"),
    ("report_readme", "report_readme"),
    ("report_ablation", "report_ablation"),  # after `dvc exp run` experiments; never run by dvc
]

for _name, _module in STAGES:
    app.command(_name)(importlib.import_module(f"stages.{_module}").main)
for _alias in ("build-map", "fetch-map"):  # the map commands as issue 11 spells them
    app.command(_alias, hidden=True)(importlib.import_module(f"stages.{_alias.replace('-', '_')}").main)


if __name__ == "__main__":
    app()
