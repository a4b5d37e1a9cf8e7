"""Params of the radar-segmentation stages: render_bev, train, segment_radar, evaluate_segmentation."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from pipeline.config.base import Section


class RenderBevParams(Section):
    """``render_bev``: LiDAR labels projected into the radar's polar grid."""

    range_pool: int = Field(4, ge=1, le=64, description="pool this many raw range bins into one BEV bin")
    min_range_m: float = Field(2.5, ge=0, description="no supervision nearer than this (m)")
    max_range_m: float = Field(80.0, gt=0, description="LiDAR supervision range (m)")
    max_gap_ms: float = Field(100.0, gt=0, description="an azimuth needs a LiDAR scan within this time (ms)")
    time_quantum_us: int = Field(
        1000, ge=1, description="point/azimuth times rounded to this for pose lookup"
    )
    label_azimuth_halfwidth_deg: float = Field(
        0.9, ge=0, description="each LiDAR point labels the azimuth rows within this angle (beam half-width)"
    )
    label_range_halfwidth_m: float | dict[Literal["vehicle", "vegetation", "building"], float] = Field(
        0.5,
        description="each LiDAR point labels the range bins within this distance (m): one value for every "
        "class, or one per class {vehicle: m, vegetation: m, building: m}",
    )
    label_range_behind_m: float | dict[Literal["vehicle", "vegetation", "building"], float] = Field(
        0.0,
        description="... and this much farther in range only (m; the radar sees into a canopy whose face is all "
        "the LiDAR sees): one value for every class, or one per class",
    )
    doppler_beta_s: float = Field(
        0.0,
        ge=0,
        le=1,
        description="labels drawn at the range the radar shows them, r - beta * v_r (s; v_r the radar's "
        "velocity along the ray from the INS track); 0 = at the geometric range",
    )
    accumulate_static_ms: float = Field(
        0.0,
        ge=0,
        description="static classes (vegetation, building) also come from every LiDAR scan within "
        "this time of the azimuth (ms); vehicles only from the nearest scan",
    )
    static_vote: bool = Field(
        False,
        description="in each footprint-sized cell, static points of the class with fewer points "
        "(vegetation vs building) are dropped: one scan's segmenter error is outvoted by its neighbours",
    )
    vote_window_ms: float = Field(
        0.0,
        ge=0,
        description="a drawn static point is also dropped when, over every LiDAR scan within this time of the "
        "radar scan, its world cell holds more points of the other static class (ms; 0 = off)",
    )
    vote_cell_m: float = Field(1.0, gt=0, description="side of the world ground-plane cells of that vote (m)")
    compress_level: int = Field(1, ge=0, le=9, description="zstd level of the bev.zarr arrays")

    @model_validator(mode="after")
    def _range_order(self) -> RenderBevParams:
        for name in ("label_range_halfwidth_m", "label_range_behind_m"):
            hw = getattr(self, name)
            values = hw.values() if isinstance(hw, dict) else [hw]
            if isinstance(hw, dict) and set(hw) != {"vehicle", "vegetation", "building"}:
                raise ValueError(f"render_bev.{name} names {sorted(hw)}: give vehicle, vegetation and building")
            if any(v < 0 for v in values):
                raise ValueError(f"render_bev.{name} {hw} must be >= 0")
        if self.min_range_m >= self.max_range_m:
            raise ValueError(
                f"render_bev.min_range_m {self.min_range_m} must be below max_range_m {self.max_range_m}"
            )
        return self


class TrainParams(Section):
    """``train``: the radar U-Net (``dvc exp run -S train.lr=3e-4``)."""

    seed: int = Field(0, description="seeds the weights and the window sampling")
    lr: float = Field(1e-4, gt=0, description="AdamW learning rate")
    weight_decay: float = Field(1e-6, ge=0, description="AdamW weight decay")
    beta1: float = Field(0.9, gt=0, lt=1, description="AdamW beta1")
    beta2: float = Field(0.999, gt=0, lt=1, description="AdamW beta2")
    width: int = Field(8, ge=1, le=128, description="channels of the first U-Net level (doubling per level)")
    depth: int = Field(3, ge=1, le=6, description="U-Net down/up levels")
    epochs: int = Field(12, ge=1, description="epochs")
    steps_per_epoch: int = Field(60, ge=1, description="optimiser steps per epoch")
    batch_size: int = Field(8, ge=1, description="windows per step (global, over all processes)")
    window_bins: int = Field(64, ge=8, description="range window (pooled bins); a multiple of 2**depth")
    focal_weight: float = Field(1.0, ge=0, description="weight of the focal loss (the paper: 1; 0 = dice only)")
    dice_weight: float = Field(1.0, ge=0, description="weight of the dice loss (the paper: 1; 0 = focal only)")
    focal_alpha: float = Field(0.25, le=1, description="focal loss positive-class weight (<0 disables)")
    focal_gamma: float = Field(2.0, ge=0, description="focal loss focusing exponent")
    val_fraction: float = Field(
        0.15, ge=0, lt=1, description="last fraction of each training sequence held out"
    )
    val_scans: int = Field(8, ge=1, description="validation scans evaluated per epoch (evenly spaced)")
    threads: int = Field(2, ge=0, description="torch threads of the training process (a result setting: the threads "
                         "split the convolutions' sums); 0 = cores / processes, a model that depends on the machine")
    foreground_fraction: float = Field(
        0.0, ge=0, le=1, description="share of windows placed around a labelled bin (class-balanced)"
    )
    lr_schedule: Literal["constant", "cosine"] = Field("constant", description="learning-rate schedule")
    warmup_steps: int = Field(0, ge=0, description="linear learning-rate warm-up steps")

    @model_validator(mode="after")
    def _some_loss(self) -> TrainParams:
        if self.focal_weight + self.dice_weight <= 0:
            raise ValueError("train.focal_weight and train.dice_weight are both 0: nothing to train on")
        return self

    @model_validator(mode="after")
    def _window_fits(self) -> TrainParams:
        if self.window_bins % 2**self.depth:
            raise ValueError(
                f"train.window_bins {self.window_bins} must be a multiple of 2**depth = {2**self.depth}"
            )
        return self


class SegmentRadarParams(Section):
    """``segment_radar``: sliding-window inference and the masked radar images odometry reads."""

    window_bins: int = Field(256, ge=8, description="sliding window along range (pooled bins)")
    overlap: float = Field(0.25, ge=0, lt=1, description="fraction of a window shared with the next")
    batch: int = Field(8, ge=1, description="windows per forward pass")
    threshold: float = Field(0.5, gt=0, lt=1, description="probability above which a bin has the class")
    mask_threshold: float | None = Field(
        None,
        gt=0,
        lt=1,
        description="probability above which a bin is kept in the masked radar images odometry reads "
        "(null: threshold)",
    )
    mask_dilate_m: float = Field(
        0.0,
        ge=0,
        le=5,
        description="each kept run of bins of the masked images widened by this along range (m): the returns "
        "a wall spreads around its thin predicted line stay",
    )
    variants: dict[str, list[str]] = Field(
        default_factory=lambda: {
            "none_removed": ["vehicle", "vegetation", "building"],
            "vehicle_removed": ["vegetation", "building"],
            "only_building": ["building"],
        },
        description="masked radar image name -> classes whose bins are kept",
    )
    threads: int = Field(1, ge=0, description="torch threads per process (compute.workers processes); 1: masks "
                         "independent of the number of processes; 0 = cores / processes")
    precision: Literal["float32", "bfloat16"] = Field(
        "float32", description="network arithmetic: float32 as trained, or bfloat16 (CPU autocast; faster on CPUs "
        "with bf16 units, probabilities change by a few thousandths)")
    compress_level: int = Field(1, ge=0, le=9, description="zstd level of radar_seg.zarr")


class EvaluateSegmentationParams(Section):
    """``evaluate_segmentation``: IoU tables and overlay pictures."""

    weather_sequences: list[str] = Field(default_factory=list, description="test sequences in rain/snow")
    overlay_scans: int = Field(3, ge=0, description="overlay PNGs per test sequence")
