"""Parameters of the OSM localization stages: ``localization`` (localize_osm) and ``evaluate_localization``.

The library (``pipeline.localization``) takes these sections directly, so every default is written once.
Defaults are Radar-OSM's published values (Hong et al. 2023, SPEC §5) where it has one.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from pipeline.config.base import Section


class DeskewParams(Section):
    """Each feature point moved to where it lay at the scan's time (our addition; CFEAR-3 does the same for odometry)."""

    motion: bool = Field(
        False, description="motion compensation: a point measured at its azimuth's time, dt after the scan's time, is "
        "moved by the vehicle's motion over dt (the odometry's velocity, constant over the sweep); false: every "
        "point is taken as measured at the scan's time")
    doppler_beta_s: float = Field(
        0.0, ge=0, le=1, description="range-Doppler coupling of the radar's chirp (s): a return shows at r - beta * "
        "v_r, v_r the radar's velocity along the ray, so each point is moved back by beta * v_r along its ray "
        "(Boreas' Navtech: 0.049, as utiasASRL steam_icp); 0: no correction")


class PeakFeatureParams(Section):
    """Per-azimuth peaks of the radar power (Radar-OSM's feature extractor)."""

    prominence: float = Field(10.0, gt=0, description="scipy find_peaks prominence, raw 0-255 scale")
    min_spacing_m: float = Field(4.0, gt=0, description="minimum distance between two peaks of one beam")
    max_per_beam: int = Field(30, ge=1, description="strongest peaks kept per azimuth")
    min_intensity: float = Field(50.0, ge=0, le=255, description="absolute intensity gate")
    std_factor: float = Field(1.0, ge=0, description="peak above the beam's mean + std_factor * std")
    min_range_m: float = Field(3.0, ge=0, description="first metres cleared")
    max_range_m: float = Field(100.0, gt=0)


class SurfaceParams(Section):
    """Oriented surface points on a range-dependent grid, over a few stacked scans."""

    stack_scans: int = Field(5, ge=1, description="scans stacked with the odometry (this one included)")
    cell_near_m: float = Field(5.0, gt=0, description="grid cell size at and below range near_m")
    cell_far_m: float = Field(25.0, gt=0, description="grid cell size at and beyond range far_m")
    near_m: float = Field(30.0, ge=0)
    far_m: float = Field(140.0, gt=0)
    cell_levels: int = Field(5, ge=1, description="cell sizes between near and far (quantised, one grid each)")
    min_points: int = Field(5, ge=3, description="points a cell needs for a surface point")
    max_flatness: float = Field(0.3, gt=0, le=1, description="sqrt(lambda_min / lambda_max) a line-like cell stays under")

    @model_validator(mode="after")
    def _order(self) -> SurfaceParams:
        if self.far_m <= self.near_m or self.cell_far_m < self.cell_near_m:
            raise ValueError("need near_m < far_m and cell_near_m <= cell_far_m")
        return self


class RegistrationParams(Section):
    """Point-to-wall association and the robust 3-DoF alignment."""

    max_distance_m: float = Field(2.0, gt=0, description="association radius (Radar-OSM: < 2 m)")
    max_normal_angle_rad: float = Field(0.35, gt=0, le=3.1416, description="point and wall normals agree within")
    loss: Literal["huber", "cauchy"] = "cauchy"
    loss_scale_m: float = Field(0.5, gt=0)
    building_loss_scale_m: float = Field(
        0.0, ge=0, description="> 0: a building-level Cauchy of this scale (our addition): each building's points "
        "are weighted by 1 / (1 + (|o| / scale)^2), o the shift of its outline that best fits its points at the "
        "current step; a misplaced outline counts as one outlier, not many; 0: off")
    rounds: int = Field(5, ge=1, description="re-association rounds")
    iterations: int = Field(3, ge=1, description="Gauss-Newton steps per round")
    min_associations: int = Field(6, ge=1, description="fewer associated points: no registration (odometry only)")
    min_eigen_ratio: float = Field(0.05, gt=0, lt=1,
                                   description="a Hessian direction weaker than this fraction of the strongest is unobservable")
    point_sigma_m: float = Field(0.5, gt=0, description="noise of one surface point's wall distance")
    lateral_starts_m: float = Field(
        0.0, ge=0, description="> 0: each scan is also registered from the prediction moved this far to the left and "
        "to the right (our addition), and the fit of the lowest loss (RegistrationResult.cost) counts; 0: from the "
        "prediction only (Radar-OSM)")
    coarse_distance_m: float = Field(
        0.0, ge=0, description="> max_distance_m: the first round associates within this radius and the rounds' "
        "radius shrinks linearly to max_distance_m in the last (our addition: a wider reach, the fine gate's fit); "
        "0: every round at max_distance_m (Radar-OSM)")


class FilterParams(Section):
    """The SE(2) EKF in the map frame."""

    q_longitudinal_m2: float = Field(0.4, ge=0, description="process noise per q_period_s (Radar-OSM)")
    q_lateral_m2: float = Field(0.17, ge=0)
    q_yaw_rad2: float = Field(0.017, ge=0)
    q_period_s: float = Field(1.25, gt=0)
    q_distance_m: float = Field(
        0.0, ge=0, description="> 0: the pose's process noise (q_longitudinal_m2, q_lateral_m2, q_yaw_rad2) is per "
        "this many metres driven, as an odometry's drift is (our addition); 0: per q_period_s (Radar-OSM)")
    sigma_lateral_m: float = Field(0.8, gt=0, description="measurement sigma floor, position (Radar-OSM lateral)")
    sigma_yaw_rad: float = Field(0.1, gt=0, description="measurement sigma floor, heading (Radar-OSM)")
    normal_yaw_sigma_rad: float = Field(
        0.0, ge=0, description="> 0: each registration also measures the heading from its points' normals against "
        "their walls' (the median turn; our addition), with this sigma added to its standard error: a misplaced "
        "outline is moved, not turned, so the walls' directions hold where their positions mislead; 0: off")
    init_sigma_m: float = Field(0.5, gt=0, description="initial position sigma (first INS pose)")
    init_sigma_rad: float = Field(0.02, gt=0)
    gate_m: float = Field(3.0, gt=0, description="registration correction larger than this is rejected")
    gate_rad: float = Field(0.2, gt=0)
    offset_init_sigma_m: float = Field(
        0.0, ge=0, description="prior sigma of the map's translation offset, a state of the filter (our addition); "
        "0: no offset state (Radar-OSM's EKF)")
    q_offset_m2: float = Field(0.0, ge=0, description="random walk of the map offset per q_period_s (m^2)")
    heading_bias_sigma_rad_m: float = Field(
        0.0, ge=0, description="prior sigma of the odometry's heading-rate bias (rad per metre driven), a filter "
        "state (our addition): the odometry's yaw increment less bias x distance is the motion; 0: no bias state")
    q_heading_bias: float = Field(0.0, ge=0, description="random walk of that bias per q_period_s ((rad/m)^2)")
    building_sigma_m: float = Field(
        0.0, ge=0, description="prior sigma of each registered building's own outline shift, a filter state while "
        "in use (our addition); 0: no building states")
    building_memory_scans: int = Field(
        20, ge=1, description="a building state is marginalised out this many scans after a registration last used it")
    building_store: bool = Field(
        False, description="keep a marginalised building's learnt shift (mean and marginal covariance) and give it "
        "back as the prior when a registration uses the building again, instead of zero and building_sigma_m")
    building_moves_walls: bool = Field(
        False, description="associate and register against each building state's walls moved by its estimated "
        "shift (where the filter believes the building is), not the map's outline")
    q_yaw_by_odometry_rad2: dict[str, Annotated[float, Field(ge=0)]] = Field(
        default_factory=dict, description="q_yaw_rad2 of the variants predicting with these odometry variants (a "
        "gyro-aided odometry's heading drifts far less): odometry name -> rad^2 per q_period_s")
    sigma_lateral_by_features_m: dict[Literal["peaks", "semantic"], Annotated[float, Field(gt=0)]] = Field(
        default_factory=dict, description="sigma_lateral_m of the variants registering these features (the "
        "building radar's points lie on walls more often than the raw peaks do): features -> m")

    def for_variant(self, variant: LocalizationVariant) -> FilterParams:
        """These settings for ``variant``: its own ``filter`` values over these, then its odometry's yaw noise
        (``q_yaw_by_odometry_rad2``) and its features' measurement sigma (``sigma_lateral_by_features_m``) unless
        it gives ``q_yaw_rad2`` or ``sigma_lateral_m`` itself. A variant whose own ``filter`` sets one of the two
        maps to ``{}`` opts out of it and follows ``q_yaw_rad2`` or ``sigma_lateral_m`` as they change."""
        own = variant.filter
        f = FilterParams.model_validate({**self.model_dump(), **own}) if own else self
        update: dict[str, float] = {}
        if variant.odometry in f.q_yaw_by_odometry_rad2 and "q_yaw_rad2" not in own:
            update["q_yaw_rad2"] = f.q_yaw_by_odometry_rad2[variant.odometry]
        if variant.features in f.sigma_lateral_by_features_m and "sigma_lateral_m" not in own:
            update["sigma_lateral_m"] = f.sigma_lateral_by_features_m[variant.features]
        return f.model_copy(update=update) if update else f


class ContinuityParams(Section):
    """The paper's continuity weighting of walls registered in earlier scans."""

    memory_scans: int = Field(8, ge=1, description="a wall stays tracked this many scans after it was last used")
    confirm_scans: int = Field(
        1, ge=1, description="a wall becomes tracked once registrations used it in this many scans, each within "
        "memory_scans of the one before (1: at its first use)")
    up_weight: float = Field(2.0, ge=1, description="weight of a point on a tracked wall, same side")
    down_weight: float = Field(0.2, gt=0, le=1, description="weight of a point whose side contradicts the track")
    bonus_m: float = Field(0.5, ge=0, description="a tracked, same-side wall counts this much nearer in association")
    reach_m: float = Field(
        0.0, ge=0, description="a tracked, same-side wall stays a candidate this much beyond the association gate")
    side_of: Literal["points", "wall"] = Field(
        "points", description="a track's side: points, the majority side of the points registered to the wall; wall, "
        "the side of the wall's segment from the vehicle (none where it crosses the vehicle's heading line, a wall "
        "ahead or behind: no weighting)")


class LocalizationVariant(Section):
    """One row of Table 5: which points, which odometry, continuity or not."""

    features: Literal["none", "peaks", "semantic"] = Field(description="none: dead reckoning")
    odometry: str = Field(description="odometry variant whose <seq>.txt gives the increments")
    continuity: bool = False
    filter: dict[str, Any] = Field(
        default_factory=dict, description="this variant's own values of `filter` keys (an ablation of the filter, "
        "e.g. Radar-OSM's pose-only EKF: offset_init_sigma_m 0, building_sigma_m 0)")

    @model_validator(mode="after")
    def _filter_keys(self) -> LocalizationVariant:
        unknown = sorted(set(self.filter) - set(FilterParams.model_fields))
        if unknown:
            raise ValueError(f"filter keys {unknown} are not localization.filter settings "
                             f"(known: {sorted(FilterParams.model_fields)})")
        FilterParams.model_validate(self.filter)  # each value checked as the filter section checks it
        # a variant's own per-odometry / per-features map can name only its own odometry / features ({}: opt out)
        for key, mine in (("q_yaw_by_odometry_rad2", self.odometry), ("sigma_lateral_by_features_m", self.features)):
            stray = sorted(set(self.filter.get(key) or {}) - {mine})
            if stray:
                raise ValueError(f"filter.{key} of this variant names {stray}, not its own {mine!r} "
                                 "(give {} to opt out of the section's map)")
        return self


def _default_definitions() -> dict[str, LocalizationVariant]:
    # Radar-OSM's EKF: the pose alone (no offset, building or heading-bias state)
    pose_only = {"offset_init_sigma_m": 0.0, "building_sigma_m": 0.0, "heading_bias_sigma_rad_m": 0.0}
    published = {**pose_only, "q_longitudinal_m2": 0.4, "q_lateral_m2": 0.17, "q_yaw_rad2": 0.017,
                 "sigma_lateral_m": 0.8, "sigma_yaw_rad": 0.1,  # ... with Radar-OSM's own noise and measurements
                 "normal_yaw_sigma_rad": 0.0}
    rows = [("odometry_only", "none", "cfear3", False, {}), ("hong", "peaks", "cfear3", False, {}),
            ("hong_continuity", "peaks", "cfear3", True, {}), ("hong_pose_only", "peaks", "cfear3", False, pose_only),
            ("hong_pose_only_continuity", "peaks", "cfear3", True, pose_only),
            ("hong_radar_osm", "peaks", "cfear3", False, published),
            ("semantic_data", "semantic", "cfear3", True, {}),
            ("semantic_odometry", "semantic", "only_building_imu", True, {}),
            ("semantic_odometry_pose_only", "semantic", "only_building_imu", True, pose_only)]
    return {n: LocalizationVariant(features=f, odometry=o, continuity=c, filter=dict(fo)) for n, f, o, c, fo in rows}


class LocalizationParams(Section):
    """Localization against the OSM wall map (``localize_osm``)."""

    out_dir: str = Field("data/localization", description="<out_dir>/<variant>/<seq>.{tum,txt} and <seq>/")
    odometry_dir: str = Field("data/odometry", description="<odometry_dir>/<variant>/<seq>.txt")
    semantic_source: str = Field("only_building", description="masked/<name> of the radar_seg store (semantic points)")
    map_margin_m: float = Field(50.0, ge=0, description="the trajectory must stay this close to the map's walls' bounds")
    variants: list[str] = Field(default_factory=lambda: list(_default_definitions()),
                                description="variants run (the DVC matrix), each defined in `definitions`")
    definitions: dict[str, LocalizationVariant] = Field(default_factory=_default_definitions)
    deskew: DeskewParams = Field(default_factory=DeskewParams)
    peaks: PeakFeatureParams = Field(default_factory=PeakFeatureParams)
    surface: SurfaceParams = Field(default_factory=SurfaceParams)
    registration: RegistrationParams = Field(default_factory=RegistrationParams)
    filter: FilterParams = Field(default_factory=FilterParams)
    continuity: ContinuityParams = Field(default_factory=ContinuityParams)

    @model_validator(mode="after")
    def _defined(self) -> LocalizationParams:
        if len(set(self.variants)) != len(self.variants):
            raise ValueError(f"variants repeat: {self.variants}")
        missing = [v for v in self.variants if v not in self.definitions]
        if missing:
            raise ValueError(f"variants {missing} have no entry in localization.definitions")
        # the filter's per-odometry / per-features maps name only what some variant uses
        for key, attr, what in (("q_yaw_by_odometry_rad2", "odometry", "odometry {} is"),
                                ("sigma_lateral_by_features_m", "features", "features {} are")):
            used = {getattr(d, attr) for d in self.definitions.values()}
            stray = sorted(set(getattr(self.filter, key)) - used)
            if stray:
                raise ValueError(f"filter.{key}: {what.format(stray)} used by no variant in "
                                 f"localization.definitions (they use {sorted(used)})")
        return self


class EvaluateLocalizationParams(Section):
    """Position error of every localization variant on the test sequences (``evaluate_localization``)."""

    baseline: str = Field("hong", description="variant the improvement is measured against")
    best: str = Field("semantic_odometry")
    metrics_path: str = "data/metrics/localization.json"
    report_dir: str = "data/reports/localization"
