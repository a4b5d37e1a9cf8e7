"""The base of every params section, and the ``data`` section."""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


class Section(BaseModel):
    """Base of every params section: unknown keys are errors, values are validated on assignment."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


class ComputeParams(Section):
    """How many cores the per-scan stages use, and which device runs the network. No stage lists this section
    as a DVC param: the results are byte-identical for any number of workers (a test checks), so changing it
    reruns nothing; ``device`` picks the hardware (see its description)."""

    workers: int = Field(0, ge=0, le=256, description="processes for the per-scan loops of label_lidar, "
                         "refine_labels, evaluate_labels, segment_radar, evaluate_segmentation and localize_osm "
                         "(0: every core)")

    device: Literal["auto", "cpu", "cuda"] = Field(
        "auto", description="where train and segment_radar run the network: auto = CUDA when torch sees a GPU "
        "(training in bfloat16 mixed precision there), else the CPU. Hardware, not a result setting: a GPU's "
        "floats round differently from the CPU's, so its model and masks differ slightly")

    def resolved(self) -> int:
        import os

        return self.workers or (os.cpu_count() or 1)


class DataParams(Section):
    """Where the sequences live and how they split."""

    raw_dir: str = Field("data/raw", description="folder holding one sub-folder per sequence")
    work_dir: str = Field("data/work", description="per-sequence intermediate stores (zarr)")
    dataset: str = Field("boreas", description="layout of the sequence folders: boreas | oxford")
    sequences: list[str] = Field(default_factory=list, description="every sequence the pipeline runs on")
    train: list[str] = Field(default_factory=list, description="training split (subset of sequences)")
    val: list[str] = Field(default_factory=list, description="validation split (subset of sequences, disjoint "
                           "from train and test): neither trained on nor reported; for choosing thresholds")
    test: list[str] = Field(default_factory=list, description="test split (subset of sequences)")

    def sequence_dir(self, sequence: str) -> Path:
        """Folder of a raw sequence: ``<raw_dir>/<sequence>``."""
        return Path(self.raw_dir) / sequence

    def store(self, artifact: str, sequence: str) -> Path:
        """Path of a per-sequence zarr store: ``<work_dir>/<artifact>/<sequence>.zarr``.

        One folder per artifact, so a stage can depend on all of an artifact (``data/work/bev``)
        without depending on what later stages write.
        """
        return Path(self.work_dir) / artifact / f"{sequence}.zarr"

    @model_validator(mode="after")
    def _splits_are_subsets(self) -> DataParams:
        known = set(self.sequences)
        for split in ("train", "val", "test"):
            extra = [s for s in getattr(self, split) if s not in known]
            if extra:
                raise ValueError(
                    f"data.{split} names {extra} which are not in data.sequences {self.sequences}"
                )
        for a, b in (("train", "test"), ("val", "train"), ("val", "test")):
            overlap = set(getattr(self, a)) & set(getattr(self, b))
            if overlap:
                raise ValueError(f"sequences {sorted(overlap)} are in both data.{a} and data.{b}")
        if self.dataset not in ("boreas", "oxford"):
            raise ValueError(f"data.dataset must be 'boreas' or 'oxford', got {self.dataset!r}")
        return self
