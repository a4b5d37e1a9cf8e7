"""One radar scan in, class probabilities and semantically masked radar images out."""

from __future__ import annotations

import numpy as np

from pipeline.radarseg.bev import pool_power, unpool_range
from pipeline.radarseg.sliding import predict_scan


class RadarSegmenter:
    """Sliding-window segmentation of raw polar scans, and the masked images per semantic variant.

    The network runs frozen (``FrozenInference``): float32 as trained, or ``precision="bfloat16"``, on
    ``device`` (default the CPU).

    ``variants`` maps a name to the classes whose bins are kept; a class the model was not
    trained for is a ValueError. ``mask_dilate_m`` (metres, rounded to whole pooled bins) widens each kept run
    of bins by that much on either side along range, so a wall's range-spread returns around a thin predicted
    wall stay.
    """

    def __init__(
        self,
        model,
        *,
        range_pool: int,
        window_bins: int,
        overlap: float = 0.25,
        batch: int = 8,
        threshold: float = 0.5,
        mask_threshold: float | None = None,
        mask_dilate_m: float = 0.0,
        variants: dict[str, list[str]] | None = None,
        precision: str = "float32",
        device=None,
    ):
        from pipeline.radarseg.unet import FrozenInference

        self.model = FrozenInference(model, precision, device)
        self.range_pool, self.window, self.overlap = int(range_pool), window_bins, overlap
        self.batch, self.threshold = batch, threshold
        self.mask_threshold = threshold if mask_threshold is None else mask_threshold
        self.mask_dilate_m = float(mask_dilate_m)
        classes = list(model.spec.classes)
        self.variants: dict[str, np.ndarray] = {}
        for name, keep in (variants or {}).items():
            unknown = [c for c in keep if c not in classes]
            if unknown:
                raise ValueError(
                    f"variant {name!r} asks for class(es) {unknown} the model does not have "
                    f"(it has {classes})"
                )
            self.variants[name] = np.array([classes.index(c) for c in keep], dtype=np.int64)
        if window_bins % model.multiple:
            raise ValueError(f"window_bins {window_bins} is not a multiple of the model's {model.multiple}")

    def probabilities(self, power: np.ndarray) -> np.ndarray:
        """[C, A, R'] float32 probabilities on the pooled grid of raw ``power`` [A, R] uint8."""
        return predict_scan(
            self.model,
            pool_power(power, self.range_pool),
            window=self.window,
            overlap=self.overlap,
            batch=self.batch,
        )

    def segment(
        self, power: np.ndarray, resolution_m: float | None = None
    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """(prob [C, A, R'] uint8 = round(p * 255), {variant: masked power [A, R] uint8}); ``resolution_m``
        (the raw bin size) is needed only with ``mask_dilate_m``."""
        prob = self.probabilities(power)
        prob_u8 = np.round(prob * 255.0).astype(np.uint8)
        hit = prob >= self.mask_threshold  # [C, A, R'] on the pooled grid
        grow = 0
        if self.mask_dilate_m > 0:
            if resolution_m is None:
                raise ValueError("mask_dilate_m needs the scan's resolution_m")
            grow = int(round(self.mask_dilate_m / (resolution_m * self.range_pool)))
        images = {}
        for name, idx in self.variants.items():
            kept = dilate_range(hit[idx].any(axis=0), grow)
            keep = unpool_range(kept, self.range_pool, power.shape[1])  # [A, R] bool
            images[name] = power * keep  # uint8 * bool stays uint8
        return prob_u8, images


def dilate_range(mask: np.ndarray, bins: int) -> np.ndarray:
    """[A, R] bool, each True widened by ``bins`` along the last axis (clipped at the ends)."""
    if bins <= 0:
        return mask
    out = mask.copy()
    for k in range(1, bins + 1):
        out[:, k:] |= mask[:, :-k]
        out[:, :-k] |= mask[:, k:]
    return out
