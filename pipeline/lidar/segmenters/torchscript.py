"""A TorchScript model file: points [N, 4] float32 (x, y, z, intensity; lidar frame) in, logits [N, C] out.

Channel c of the logits is the class ``classes[c]``, a name of the model's taxonomy (from params,
or the scripted module's ``classes`` attribute). Runs on CPU in chunks of ``chunk_points``.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from pipeline.errors import ConfigError, DataFormatError
from pipeline.io.semantickitti import RAW_IDS
from pipeline.lidar.segmenters import ScanInput
from pipeline.lidar.taxonomy import NUSCENES_NAMES


def class_ids(taxonomy: str, classes: list[str]) -> np.ndarray:
    """Source id of each logit channel."""
    if taxonomy == "semantickitti":
        known = RAW_IDS
    elif taxonomy == "nuscenes":
        known = {n: i for i, n in enumerate(NUSCENES_NAMES)}
    else:
        raise ConfigError(f"torchscript taxonomy must be semantickitti or nuscenes, got {taxonomy!r}")
    bad = [c for c in classes if c not in known]
    if bad:
        raise ConfigError(f"torchscript classes {bad} are not {taxonomy} class names (known: {sorted(known)})")
    return np.array([known[c] for c in classes], dtype=np.int32)


class TorchscriptSegmenter:
    def __init__(self, model_path: str | Path, classes: list[str], taxonomy: str, chunk_points: int):
        import torch

        path = Path(model_path)
        if not path.is_file():
            raise DataFormatError(path, "TorchScript model file does not exist")
        try:
            with warnings.catch_warnings():  # torch marks jit as deprecated; the file format is still ours
                warnings.simplefilter("ignore", DeprecationWarning)
                self.model = torch.jit.load(str(path), map_location="cpu").eval()
        except RuntimeError as exc:
            raise DataFormatError(path, f"not a TorchScript model ({exc})") from exc
        if not classes:
            classes = list(getattr(self.model, "classes", []) or [])
        if not classes:
            raise ConfigError(f"{path}: no class list (set label_lidar.torchscript.classes or script a "
                              "`classes` attribute)")
        self.path = path
        self.taxonomy = taxonomy
        self.ids = class_ids(taxonomy, classes)
        self.chunk = chunk_points

    def __call__(self, scan: ScanInput) -> np.ndarray:
        import torch

        n = scan.points.shape[0]
        out = np.zeros(n, dtype=np.int32)
        idx = np.flatnonzero(scan.finite)
        x = torch.from_numpy(np.ascontiguousarray(scan.points[idx, :4], dtype=np.float32))
        with torch.inference_mode():
            for s in range(0, len(idx), self.chunk):
                logits = self.model(x[s: s + self.chunk])
                if logits.ndim != 2 or logits.shape[0] != min(self.chunk, len(idx) - s) \
                        or logits.shape[1] != len(self.ids):
                    raise DataFormatError(self.path, f"model returned logits of shape {tuple(logits.shape)}, "
                                          f"expected [{min(self.chunk, len(idx) - s)}, {len(self.ids)}]")
                out[idx[s: s + self.chunk]] = self.ids[logits.argmax(1).numpy()]
        return out


def build(cfg) -> TorchscriptSegmenter:
    return TorchscriptSegmenter(cfg.model, list(cfg.classes), cfg.taxonomy, cfg.chunk_points)
