"""Polar sliding-window inference over the whole range (Kung et al. 2022).

The network is trained on range windows inside LiDAR range; at inference the same window
slides over every range bin, beyond the LiDAR range too. Windows span all azimuths, overlap
along range and are blended with a triangular weight that is low at window edges, so each bin's
probability is dominated by the windows that see it near their centre.
"""

from __future__ import annotations

import numpy as np


def window_starts(num_bins: int, window: int, overlap: float) -> list[int]:
    """Start columns of windows of ``window`` bins covering ``num_bins`` (>= window) with ``overlap``."""
    stride = max(1, int(round(window * (1.0 - overlap))))
    starts = list(range(0, max(num_bins - window, 0) + 1, stride))
    if starts[-1] + window < num_bins:
        starts.append(num_bins - window)
    return starts


def blend_weight(window: int) -> np.ndarray:
    """[window] triangular weight, peak 1 at the centre, 1/window at the edges (never zero)."""
    x = np.arange(window, dtype=np.float64)
    return (np.minimum(x + 1, window - x) / ((window + 1) // 2)).astype(np.float32)


def predict_scan(
    model, power: np.ndarray, *, window: int, overlap: float = 0.5, batch: int = 8
) -> np.ndarray:
    """Per-class probabilities [C, A, R] float32 of one polar scan ``power`` [A, R] (0-255).

    ``model`` maps [B, 1, A', W] power to [B, C, A', W] logits, with A' and W multiples of
    ``model.multiple``; ``window`` must be such a multiple. Azimuths are wrapped to a multiple
    when needed, range is zero-padded to at least one window. The windows go to the model's device
    (``pipeline.radarseg.device.module_device``), the probabilities come back to the CPU.
    """
    import torch

    from pipeline.radarseg.device import module_device

    m = int(getattr(model, "multiple", 1))
    if window % m:
        raise ValueError(f"window of {window} bins is not a multiple of the network's {m}")
    A, R = power.shape
    a_pad = (-A) % m
    x = np.asarray(power, dtype=np.float32)
    if a_pad:
        x = np.concatenate([x, x[:a_pad]], axis=0)  # wrap-around, consistent with the circular padding
    Rp = max(R, window)
    if Rp > R:
        x = np.pad(x, ((0, 0), (0, Rp - R)))
    starts = window_starts(Rp, window, overlap)
    w = blend_weight(window)
    acc = None
    wsum = np.zeros(Rp, dtype=np.float32)
    was_training = model.training
    model.eval()
    dev = module_device(model)
    with torch.inference_mode():
        xt = torch.from_numpy(x)
        for i in range(0, len(starts), batch):
            chunk = starts[i : i + batch]
            inp = torch.stack([xt[:, s : s + window] for s in chunk]).unsqueeze(1)  # [b, 1, A', W]
            if dev.type != "cpu":
                inp = inp.to(dev)
            if getattr(model, "channels_last", False):
                inp = inp.contiguous(memory_format=torch.channels_last)
            prob = torch.sigmoid(model(inp)).float().cpu().numpy()  # [b, C, A', W]; no copies on the CPU
            if acc is None:
                acc = np.zeros((prob.shape[1], x.shape[0], Rp), dtype=np.float32)
            for s, p in zip(chunk, prob, strict=True):
                acc[:, :, s : s + window] += p * w
                wsum[s : s + window] += w
    model.train(was_training)
    return acc[:, :A, :R] / wsum[None, None, :R]
