"""Typed parameters: one pydantic model per ``params.yaml`` section, ``extra="forbid"`` on all.

The library only defines the models; ``stages.common.load_params`` reads the file. Sections live
beside the stages they configure (``sim``, ``lidar``, ``radar``, ``odometry``); a new stage adds
its section class there and one field here.
"""

from __future__ import annotations

from pydantic import Field

from pipeline.config.base import ComputeParams, DataParams, Section
from pipeline.config.lidar import EvaluateLabelsParams, LabelLidarParams, RefineLabelsParams, SegmentGroundParams
from pipeline.config.localization import EvaluateLocalizationParams, LocalizationParams
from pipeline.config.map import BuildMapParams
from pipeline.config.odometry import EvaluateOdometryParams, OdometryParams
from pipeline.config.radar import EvaluateSegmentationParams, RenderBevParams, SegmentRadarParams, TrainParams
from pipeline.config.report import ReportParams
from pipeline.config.sim import SimulateParams


class Params(Section):
    """The whole ``params.yaml``."""

    data: DataParams = Field(default_factory=DataParams)
    compute: ComputeParams = Field(default_factory=ComputeParams)
    simulate: SimulateParams = Field(default_factory=SimulateParams)
    segment_ground: SegmentGroundParams = Field(default_factory=SegmentGroundParams)
    label_lidar: LabelLidarParams = Field(default_factory=LabelLidarParams)
    refine_labels: RefineLabelsParams = Field(default_factory=RefineLabelsParams)
    evaluate_labels: EvaluateLabelsParams = Field(default_factory=EvaluateLabelsParams)
    render_bev: RenderBevParams = Field(default_factory=RenderBevParams)
    train: TrainParams = Field(default_factory=TrainParams)
    segment_radar: SegmentRadarParams = Field(default_factory=SegmentRadarParams)
    evaluate_segmentation: EvaluateSegmentationParams = Field(default_factory=EvaluateSegmentationParams)
    odometry: OdometryParams = Field(default_factory=OdometryParams)
    evaluate_odometry: EvaluateOdometryParams = Field(default_factory=EvaluateOdometryParams)
    report: ReportParams = Field(default_factory=ReportParams)
    build_map: BuildMapParams = Field(default_factory=BuildMapParams)
    localization: LocalizationParams = Field(default_factory=LocalizationParams)
    evaluate_localization: EvaluateLocalizationParams = Field(default_factory=EvaluateLocalizationParams)


__all__ = ["Params", "Section", "DataParams"]
