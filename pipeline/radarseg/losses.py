"""Focal + Dice (equal weights), multi-label sigmoid, restricted to supervised bins.

Tensors: ``logits`` and ``target`` [B, C, A, R] (target in {0, 1}), ``mask`` [B, A, R] (1 = supervised).
"""

from __future__ import annotations

import torch
from torch.nn import functional as F


def focal_loss(
    logits: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, *, alpha: float = 0.25, gamma: float = 2.0
) -> torch.Tensor:
    """Sigmoid focal loss (Lin et al.) averaged over supervised bins and classes.

    ``alpha < 0`` disables the class-balance weight; with ``gamma = 0`` it is binary cross-entropy.
    """
    target = target.float()
    m = mask.unsqueeze(1).float().expand_as(logits)
    ce = F.binary_cross_entropy_with_logits(logits, target, reduction="none")
    p = torch.sigmoid(logits)
    p_t = p * target + (1 - p) * (1 - target)
    loss = ce * (1 - p_t) ** gamma
    if alpha >= 0:
        loss = loss * (alpha * target + (1 - alpha) * (1 - target))
    return (loss * m).sum() / m.sum().clamp(min=1.0)


def dice_loss(
    logits: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, *, smooth: float = 1.0
) -> torch.Tensor:
    """Soft Dice loss per class over the batch's supervised bins, averaged over classes."""
    target = target.float()
    m = mask.unsqueeze(1).float()
    p = torch.sigmoid(logits) * m
    t = target * m
    dims = (0, 2, 3)
    inter = (p * t).sum(dims)
    denom = p.sum(dims) + t.sum(dims)
    return (1 - (2 * inter + smooth) / (denom + smooth)).mean()


def segmentation_loss(
    logits: torch.Tensor, target: torch.Tensor, mask: torch.Tensor, *, alpha: float = 0.25, gamma: float = 2.0
) -> torch.Tensor:
    """The paper's loss: focal + dice with equal weights."""
    return focal_loss(logits, target, mask, alpha=alpha, gamma=gamma) + dice_loss(logits, target, mask)
