"""Typed parameters: one pydantic model per ``params.yaml`` section, ``extra="forbid"`` on all.

The library only defines the models; ``stages.common.load_params`` reads the file.
Add a stage's section as a ``Section`` subclass and a field of ``Params``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator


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

    def store(self, artifact: str, sequence: str) -> Path:
        """Path of a per-sequence zarr store: ``<work_dir>/<artifact>/<sequence>.zarr``.

        One folder per artifact, so a stage can depend on all of an artifact (``data/work/bev``)
        without depending on what later stages write.
        """
        return Path(self.work_dir) / artifact / f"{sequence}.zarr"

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


def _check_variants(names: list[str]) -> list[str]:
    from pipeline.odometry.variants import parse_variant

    for n in names:
        parse_variant(n)
    if len(set(names)) != len(names):
        raise ValueError(f"variants repeat: {names}")
    return names


class OdometryParams(Section):
    """CFEAR-3 radar odometry (``run_odometry``); defaults are the Boreas settings of SPEC §4."""

    out_dir: str = Field("data/odometry", description="<out_dir>/<variant>/<sequence>.txt")
    raw_variants: list[str] = Field(default_factory=lambda: ["cfear3", "imu"])
    semantic_variants: list[str] = Field(default_factory=lambda: [
        "none_removed", "vehicle_removed", "only_building",
        "none_removed_imu", "vehicle_removed_imu", "only_building_imu"])
    k: int = Field(12, ge=1, description="strongest returns kept per azimuth")
    z_min: float = Field(60.0, ge=0, le=255, description="minimum power, raw 0-255 scale")
    min_range_m: float = Field(2.5, ge=0)
    resolution_m: float = Field(3.0, gt=0, description="surface-point grid r")
    min_points: int = Field(6, ge=3)
    max_condition: float = Field(1e5, gt=1)
    keyframes: int = Field(10, ge=1)
    keyframe_dist_m: float = Field(1.5, gt=0)
    keyframe_rot_deg: float = Field(5.0, gt=0)
    motion_compensation: bool = True
    compensation_passes: int = Field(2, ge=1, le=5)
    cost: Literal["p2l", "p2d"] = "p2l"
    loss: Literal["huber", "cauchy", "none"] = "cauchy"
    loss_scale: float = Field(0.1, gt=0)
    radius_m: float = Field(2.0, gt=0)
    radius_first_m: float = Field(4.0, gt=0)
    max_normal_angle_deg: float = Field(30.0, gt=0, le=90)
    max_rounds: int = Field(8, ge=1)
    iterations_per_round: int = Field(4, ge=1)
    gyro_sigma_rad: float = Field(0.005, gt=0)
    gyro_bias_from_start: bool = True
    gyro_min_still_s: float = Field(1.0, gt=0)
    gyro_bias_gain: float = Field(0.02, ge=0, le=1, description="per-scan gain of the running gyro bias estimate")
    max_speed_mps: float = Field(40.0, gt=0)
    max_yaw_rate_rps: float = Field(2.0, gt=0)
    max_accel_mps2: float = Field(20.0, gt=0)
    saturated_row_fraction: float = Field(0.5, gt=0, le=1)
    saturated_scan_fraction: float = Field(0.5, gt=0, le=1)
    gap_factor: float = Field(1.5, gt=1)
    min_surfels: int = Field(10, ge=1)

    @field_validator("raw_variants", "semantic_variants")
    @classmethod
    def _variants(cls, v: list[str]) -> list[str]:
        return _check_variants(v)

    @model_validator(mode="after")
    def _split(self) -> OdometryParams:
        from pipeline.odometry.variants import parse_variant

        wrong = [n for n in self.raw_variants if parse_variant(n).semantic]
        wrong += [n for n in self.semantic_variants if not parse_variant(n).semantic]
        if wrong:
            raise ValueError(f"variants {wrong} are listed under the wrong key (raw_variants: cfear3, imu; "
                             "semantic_variants: the masked ones)")
        return self


class EvaluateOdometryParams(Section):
    """KITTI drift of every variant on the test sequences (``evaluate_odometry``)."""

    variants: list[str] = Field(default_factory=lambda: [
        "cfear3", "none_removed", "vehicle_removed", "only_building",
        "imu", "none_removed_imu", "vehicle_removed_imu", "only_building_imu"],
        description="table rows, in order")
    step: int = Field(4, ge=1, description="a segment starts every `step` frames")
    planar: bool = Field(True, description="2-D (SE(2)) errors, as for radar")
    baseline: str = "cfear3"
    best: str = Field("only_building_imu", description="variant whose gain over the baseline Fig. 10 plots")
    mse_variant: str = Field("only_building", description="masked radar compared with raw radar (Fig. 10)")
    metrics_path: str = "data/metrics/odometry.json"
    report_dir: str = "data/reports/odometry"

    @field_validator("variants")
    @classmethod
    def _variants(cls, v: list[str]) -> list[str]:
        return _check_variants(v)


class Params(Section):
    """The whole ``params.yaml``."""

    data: DataParams = Field(default_factory=DataParams)
    segment_ground: SegmentGroundParams = Field(default_factory=lambda: SegmentGroundParams())
    label_lidar: LabelLidarParams = Field(default_factory=lambda: LabelLidarParams())
    refine_labels: RefineLabelsParams = Field(default_factory=lambda: RefineLabelsParams())
    evaluate_labels: EvaluateLabelsParams = Field(default_factory=lambda: EvaluateLabelsParams())
    render_bev: RenderBevParams = Field(default_factory=RenderBevParams)
    train: TrainParams = Field(default_factory=TrainParams)
    segment_radar: SegmentRadarParams = Field(default_factory=SegmentRadarParams)
    evaluate_segmentation: EvaluateSegmentationParams = Field(default_factory=EvaluateSegmentationParams)
    odometry: OdometryParams = Field(default_factory=OdometryParams)
    evaluate_odometry: EvaluateOdometryParams = Field(default_factory=EvaluateOdometryParams)



# ----------------------------------------------------------------------------- lidar labels (issue 4)
FOUR_CLASSES = ("noise", "vehicle", "vegetation", "building")


def _default_table(taxonomy: str) -> dict[str, str]:
    from pipeline.lidar.taxonomy import DEFAULT_TABLES

    return dict(DEFAULT_TABLES[taxonomy])


class PatchworkParams(Section):
    """Patchwork++ (pypatchworkpp.Parameters) settings, lidar frame, metres."""

    sensor_height: float = Field(1.723, gt=0, description="lidar height above the ground")
    max_range: float = Field(80.0, gt=0, description="points beyond are not ground candidates")
    min_range: float = Field(2.7, ge=0, description="points nearer are not ground candidates")
    th_dist: float = Field(0.125, gt=0, description="plane distance threshold")
    uprightness_thr: float = Field(0.707, gt=0, le=1, description="min |normal z| of a ground patch")
    num_iter: int = Field(3, ge=1, description="plane-fit iterations")
    enable_RNR: bool = Field(False, description="reflected-noise removal (needs 0..1 intensities)")
    enable_RVPF: bool = Field(True, description="region-wise vertical plane fitting")
    enable_TGR: bool = Field(True, description="temporal ground revert")

    @model_validator(mode="after")
    def _ranges(self) -> PatchworkParams:
        if self.min_range >= self.max_range:
            raise ValueError(f"min_range {self.min_range} must be below max_range {self.max_range}")
        return self


class FovParams(Section):
    """The radar's field of view as seen from the radar origin."""

    half_vfov_deg: float = Field(1.8, gt=0, le=45, description="vertical FOV, degrees either side of horizontal")
    max_range_m: float | None = Field(None, gt=0, description="radar range: farther points are outside "
                                      "(null: range bins x resolution of the sequence's first radar scan)")


class SegmentGroundParams(Section):
    patchwork: PatchworkParams = Field(default_factory=PatchworkParams)
    fov: FovParams = Field(default_factory=FovParams)


class GeometricParams(Section):
    """Shape-feature segmenter (no weights)."""

    voxel_m: float = Field(0.25, gt=0, description="feature voxel size")
    feature_radius_m: float = Field(0.75, gt=0, description="neighbourhood radius of the shape features")
    cluster_voxel_m: float = Field(1.0, gt=0, description="voxels closer than this are one cluster")
    ref_range_m: float = Field(10.0, gt=0, description="beyond this range the cluster radius grows with range")
    feature_ref_range_m: float = Field(20.0, gt=0, description="beyond this range the feature radius grows")
    min_cluster_points: int = Field(15, ge=1, description="smaller clusters are noise")
    vehicle_length_m: tuple[float, float] = Field((2.5, 13.0), description="vehicle footprint long side range")
    vehicle_width_m: tuple[float, float] = Field((0.0, 3.2), description="vehicle footprint short side range")
    vehicle_height_m: tuple[float, float] = Field((1.0, 4.2), description="vehicle top above ground range")
    planar_thr: float = Field(0.5, gt=0, lt=1, description="planarity (s2-s3)/s1 above this is a surface")
    scatter_thr: float = Field(0.25, gt=0, lt=1, description="scatter s3/s1 above this is vegetation")
    building_min_height_m: float = Field(2.5, gt=0, description="structures taller than this are buildings")
    pole_max_width_m: float = Field(0.8, gt=0, description="thin tall clusters narrower than this are poles")
    low_height_m: float = Field(0.25, ge=0, description="points lower above the ground are other-object")
    sparse_max_neighbours: int = Field(6, ge=0, description="high voxels with at most this many neighbour "
                                       "voxels (and no surface) are vegetation")


class LabelFilesParams(Section):
    """Label files from disk, one per scan named by the scan stem."""

    folder: str = Field("data/raw/{sequence}/predictions", description="folder; {sequence} is replaced")
    format: str = Field("semantickitti", description="semantickitti (.label uint32) | nuscenes (.bin uint8)")
    nuscenes_index: str = Field("general32", description="nuscenes files hold: general32 | challenge16 ids")

    @model_validator(mode="after")
    def _choices(self) -> LabelFilesParams:
        if self.format not in ("semantickitti", "nuscenes"):
            raise ValueError(f"format must be semantickitti or nuscenes, got {self.format!r}")
        if self.nuscenes_index not in ("general32", "challenge16"):
            raise ValueError(f"nuscenes_index must be general32 or challenge16, got {self.nuscenes_index!r}")
        return self


class TorchscriptParams(Section):
    """A scripted model: points [N, 4] (x, y, z, intensity) in, logits [N, C] out."""

    model: str = Field("data/models/lidar_seg.pt", description="torch.jit file")
    classes: list[str] = Field(default_factory=list, description="taxonomy name of each logit channel "
                               "(empty: the model's `classes` attribute)")
    taxonomy: str = Field("semantickitti", description="semantickitti | nuscenes")
    chunk_points: int = Field(200_000, ge=1, description="points per forward pass")


class SimulatedParams(Section):
    """Ground truth with model-like errors (synthetic world only)."""

    groundtruth_dir: str = Field("groundtruth/lidar", description="per-scan .label files, relative to the sequence")
    building_patch_fraction: float = Field(0.2, ge=0, le=1, description="share of building points turned "
                                           "vegetation, in patches")
    patch_radius_m: float = Field(2.5, gt=0, description="radius of one building->vegetation patch")
    veg_scatter_fraction: float = Field(0.1, ge=0, le=1, description="share of vegetation points labelled building")
    seed: int = Field(0, description="random seed (combined with the scan time)")


class ClassMapParams(Section):
    """Source class name -> radseg class (noise | vehicle | vegetation | building), SPEC section 1."""

    semantickitti: dict[str, str] = Field(default_factory=lambda: _default_table("semantickitti"))
    nuscenes: dict[str, str] = Field(default_factory=lambda: _default_table("nuscenes"))

    @model_validator(mode="after")
    def _complete(self) -> ClassMapParams:
        from pipeline.lidar.taxonomy import check_table

        for name in ("semantickitti", "nuscenes"):
            check_table(name, getattr(self, name))
        return self


class LabelLidarParams(Section):
    segmenter: str = Field("simulated", description="geometric | labels | torchscript | simulated")
    geometric: GeometricParams = Field(default_factory=GeometricParams)
    labels: LabelFilesParams = Field(default_factory=LabelFilesParams)
    torchscript: TorchscriptParams = Field(default_factory=TorchscriptParams)
    simulated: SimulatedParams = Field(default_factory=SimulatedParams)
    class_map: ClassMapParams = Field(default_factory=ClassMapParams)


class RefineLabelsParams(Section):
    """Algorithm 1 thresholds."""

    eps_m: float = Field(1.5, gt=0, description="DBSCAN eps over vegetation points")
    min_samples: int = Field(5, ge=1, description="DBSCAN min_samples")
    min_cluster_points: int = Field(10, ge=1, description="clusters with fewer points get no box")
    aabb_margin_m: float = Field(0.0, ge=0, description="shrink each box by this on every side")
    aabb_relabel: list[str] = Field(default_factory=lambda: ["noise", "building"],
                                    description="classes a vegetation box may turn into vegetation")
    radius_m: float = Field(1.6, gt=0, description="r: neighbourhood radius of the structure test")
    min_neighbours: int = Field(10, ge=2, description="n: test when the neighbourhood has more points")
    linear_ratio: float = Field(0.05, gt=0, le=1, description="linear if s2/s1 below this")
    planar_ratio: float = Field(0.1, gt=0, le=1, description="planar if s3/s2 below this")
    scope: str = Field("nonground", description="points that take part: fov (non-ground in radar FOV) | nonground")

    @model_validator(mode="after")
    def _choices(self) -> RefineLabelsParams:
        bad = [c for c in self.aabb_relabel if c not in FOUR_CLASSES or c == "vegetation"]
        if bad:
            raise ValueError(f"aabb_relabel entries {bad} must be among noise, vehicle, building")
        if self.scope not in ("fov", "nonground"):
            raise ValueError(f"scope must be fov or nonground, got {self.scope!r}")
        return self


class EvaluateLabelsParams(Section):
    groundtruth_dir: str = Field("groundtruth/lidar", description="per-scan truth, relative to the sequence")
    metrics: str = Field("data/metrics/labels.json", description="metrics JSON written")
    reports_dir: str = Field("data/reports/labels", description="folder of the BEV PNGs")
    bev_half_width_m: float = Field(50.0, gt=0, description="BEV picture covers +-this around the lidar")
    bev_px_per_m: float = Field(8.0, gt=0, description="BEV picture resolution")
    compare_segmenters: list[str] = Field(default_factory=lambda: ["geometric"],
                                          description="also score these segmenters (raw and refined)")
