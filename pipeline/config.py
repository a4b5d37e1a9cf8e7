"""Typed parameters: one pydantic model per ``params.yaml`` section, ``extra="forbid"`` on all.

The library only defines the models; ``stages.common.load_params`` reads the file.
Add a stage's section as a ``Section`` subclass and a field of ``Params``.
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator


class Section(BaseModel):
    """Base of every params section: unknown keys are errors, values are validated on assignment."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


class DataParams(Section):
    """Where the sequences live and how they split."""

    raw_dir: str = Field("data/raw", description="folder holding one sub-folder per sequence")
    work_dir: str = Field("data/work", description="per-sequence intermediate stores (zarr)")
    dataset: str = Field("boreas", description="layout of the sequence folders: boreas | oxford")
    sequences: list[str] = Field(default_factory=list, description="every sequence the pipeline runs on")
    train: list[str] = Field(default_factory=list, description="training split (subset of sequences)")
    test: list[str] = Field(default_factory=list, description="test split (subset of sequences)")

    @model_validator(mode="after")
    def _splits_are_subsets(self) -> DataParams:
        known = set(self.sequences)
        for split in ("train", "test"):
            extra = [s for s in getattr(self, split) if s not in known]
            if extra:
                raise ValueError(
                    f"data.{split} names {extra} which are not in data.sequences {self.sequences}"
                )
        overlap = set(self.train) & set(self.test)
        if overlap:
            raise ValueError(f"sequences {sorted(overlap)} are in both data.train and data.test")
        if self.dataset not in ("boreas", "oxford"):
            raise ValueError(f"data.dataset must be 'boreas' or 'oxford', got {self.dataset!r}")
        return self


class RenderBevParams(Section):
    """``render_bev``: LiDAR labels projected into the radar's polar grid."""

    range_pool: int = Field(4, ge=1, le=64, description="pool this many raw range bins into one BEV bin")
    min_range_m: float = Field(2.5, ge=0, description="no supervision nearer than this (m)")
    max_range_m: float = Field(80.0, gt=0, description="LiDAR supervision range (m)")
    max_gap_ms: float = Field(100.0, gt=0, description="an azimuth needs a LiDAR scan within this time (ms)")
    time_quantum_us: int = Field(
        1000, ge=1, description="point/azimuth times rounded to this for pose lookup"
    )

    @model_validator(mode="after")
    def _range_order(self) -> RenderBevParams:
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
    focal_alpha: float = Field(0.25, le=1, description="focal loss positive-class weight (<0 disables)")
    focal_gamma: float = Field(2.0, ge=0, description="focal loss focusing exponent")
    val_fraction: float = Field(
        0.15, ge=0, lt=1, description="last fraction of each training sequence held out"
    )
    val_scans: int = Field(8, ge=1, description="validation scans evaluated per epoch (evenly spaced)")
    threads: int = Field(0, ge=0, description="torch threads per process; 0 = cores / processes")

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
    variants: dict[str, list[str]] = Field(
        default_factory=lambda: {
            "none_removed": ["vehicle", "vegetation", "building"],
            "vehicle_removed": ["vegetation", "building"],
            "only_building": ["building"],
        },
        description="masked radar image name -> classes whose bins are kept",
    )


class EvaluateSegmentationParams(Section):
    """``evaluate_segmentation``: IoU tables and overlay pictures."""

    weather_sequences: list[str] = Field(default_factory=list, description="test sequences in rain/snow")
    overlay_scans: int = Field(3, ge=0, description="overlay PNGs per test sequence")


class Params(Section):
    """The whole ``params.yaml``."""

    data: DataParams = Field(default_factory=DataParams)
    render_bev: RenderBevParams = Field(default_factory=RenderBevParams)
    train: TrainParams = Field(default_factory=TrainParams)
    segment_radar: SegmentRadarParams = Field(default_factory=SegmentRadarParams)
    evaluate_segmentation: EvaluateSegmentationParams = Field(default_factory=EvaluateSegmentationParams)
