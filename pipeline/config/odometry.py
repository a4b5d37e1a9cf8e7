"""Parameters of the odometry stages: ``odometry`` (run_odometry) and ``evaluate_odometry``."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, field_validator, model_validator

from pipeline.config.base import Section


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
    workers: int = Field(0, ge=0, le=256, description="processes running variants in parallel (0: every core); "
                         "results do not depend on it")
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
    gyro_prior: Literal["scan", "window", "heading"] = Field(
        "scan", description="what the gyro prior of std gyro_sigma_rad constrains: the heading increment per scan, "
        "the increment since the oldest keyframe, or the heading itself (the gyro integrated alone since the first "
        "scan); pipeline/odometry/cfear.py")
    gyro_bias_from_start: bool = True
    gyro_min_still_s: float = Field(1.0, gt=0)
    gyro_bias_prior_rps: float | None = Field(
        None, ge=0, description="std of the gyro's yaw bias (its grade); shrinks the stationary-start estimate "
        "towards 0 by its noise. None: the plain mean")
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
