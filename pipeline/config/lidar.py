"""Params of the LiDAR-label stages: segment_ground, label_lidar, refine_labels, evaluate_labels."""

from __future__ import annotations

from pydantic import Field, model_validator  # noqa: F401

from pipeline.config.base import Section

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

    enabled: bool = Field(True, description="false: no vertical-FOV cut (the paper's ablation); the range cut stays")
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
    """Ground truth with model-like errors (synthetic world only): pipeline/lidar/segmenters/simulated.py.

    Every ``*_rate`` is that of a near, dense point / patch / segment; it grows with the difficulty
    ``(1 + range_gain r / range_ref_m) (1 + sparsity_gain max(0, 1 - n / dense_neighbours))``."""

    groundtruth_dir: str = Field("groundtruth/lidar", description="per-scan .label files, relative to the sequence")
    range_ref_m: float = Field(50.0, gt=0, description="range at which the range factor is 1 + range_gain")
    range_gain: float = Field(1.0, ge=0, description="growth of every error rate with range")
    sparsity_gain: float = Field(1.0, ge=0, description="growth of every error rate for isolated points")
    density_radius_m: float = Field(1.5, gt=0, description="neighbours counted within this radius")
    dense_neighbours: int = Field(20, ge=1, description="a point with this many neighbours is not sparse")
    max_rate: float = Field(0.9, ge=0, le=1, description="cap of every rate after the difficulty factor")
    point_noise_rate: float = Field(0.003, ge=0, le=1, description="isolated points flipped to a random class")
    fine_patch_m: float = Field(0.75, gt=0, description="size of the fine patches (boundary bleeding, clusters)")
    boundary_m: float = Field(0.5, gt=0, description="a fine patch bleeds into another class within this")
    boundary_rate: float = Field(0.05, ge=0, le=1, description="fine patches taking the class they touch")
    vegetation_fine_to_building_rate: float = Field(0.02, ge=0, le=1, description="fine vegetation "
                                                    "patches labelled building (building clusters in trees)")
    patch_m: float = Field(3.0, gt=0, description="size of the patches")
    building_to_vegetation_rate: float = Field(0.03, ge=0, le=1, description="building patches as vegetation")
    vegetation_to_building_rate: float = Field(0.02, ge=0, le=1, description="vegetation patches as building")
    object_to_noise_rate: float = Field(0.02, ge=0, le=1, description="building / vegetation patches as noise")
    segment_link_m: float = Field(1.0, gt=0, description="points without an instance id join a segment "
                                  "through voxels of this size")
    vehicle_whole_rate: float = Field(0.04, ge=0, le=1, description="whole vehicles as building or noise")
    vehicle_to_building_share: float = Field(0.5, ge=0, le=1, description="share of those as building")
    vehicle_part_rate: float = Field(0.1, ge=0, le=1, description="vehicles with their top as building "
                                     "or their bottom as noise")
    vehicle_part_fraction: float = Field(0.3, gt=0, le=1, description="mean share of the height of that part")
    fence_to_vegetation_rate: float = Field(0.15, ge=0, le=1, description="whole fences as vegetation")
    hedge_to_fence_rate: float = Field(0.1, ge=0, le=1, description="low vegetation segments as fence")
    hedge_max_height_m: float = Field(2.0, gt=0, description="vegetation segments lower than this are hedges")
    noise_object_rate: float = Field(0.2, ge=0, le=1, description="poles, signs, persons as the nearest object")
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

    enabled: bool = Field(True, description="false: the raw labels pass through unchanged (the paper's ablation)")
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
    compare_every: int = Field(4, ge=1, description="score compare_segmenters on every n-th scan only (they run "
                               "their segmenter and the refinement again; the configured labels use every scan)")
