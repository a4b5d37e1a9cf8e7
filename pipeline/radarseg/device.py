"""Where the network runs: CUDA when torch sees a GPU (``compute.device: auto``), the CPU otherwise.

One code path for both: the model and each batch are moved to the device, and on CUDA the training
forward pass runs under bfloat16 autocast (mixed precision; no loss scaling needed, and the losses are
computed in float32). On the CPU nothing changes: no autocast, the same float32 arithmetic as before
the device switch existed, so CPU results are byte-identical.
"""

from __future__ import annotations

import contextlib

from pipeline.errors import ConfigError

DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str):
    """The ``torch.device`` for ``compute.device`` ``name``; ConfigError for ``cuda`` without a usable GPU."""
    import torch

    if name not in DEVICES:
        raise ConfigError(f"compute.device must be one of {', '.join(DEVICES)}, got {name!r}")
    has_cuda = bool(torch.cuda.is_available())
    if name == "cuda" and not has_cuda:
        raise ConfigError("compute.device is cuda but torch sees no CUDA device (CPU build of torch, or no "
                          "GPU visible); use auto or cpu")
    if name == "cuda" or (name == "auto" and has_cuda):
        return torch.device("cuda", torch.cuda.current_device())
    return torch.device("cpu")


def training_autocast(device):
    """Mixed-precision context of the training forward pass: bfloat16 autocast on a CUDA device that
    supports it, nothing (full float32) elsewhere."""
    import torch

    if device.type == "cuda" and torch.cuda.is_bf16_supported():
        return torch.autocast("cuda", dtype=torch.bfloat16)
    return contextlib.nullcontext()


def module_device(model):
    """The device of a model's parameters (``model.device`` where the model says so; CPU without parameters)."""
    import torch

    dev = getattr(model, "device", None)
    if dev is not None:
        return dev
    try:
        return next(model.parameters()).device
    except (StopIteration, AttributeError):
        return torch.device("cpu")
