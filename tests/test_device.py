"""compute.device: which device the network runs on, and that the CPU path stays the CPU path.

This machine has no GPU: the CUDA branch is checked for its choice of device only (torch.cuda is
monkeypatched), never run.
"""

from __future__ import annotations

import contextlib

import numpy as np
import pytest
import torch

from pipeline.errors import ConfigError
from pipeline.radarseg.device import module_device, resolve_device, training_autocast
from pipeline.radarseg.unet import FrozenInference, RadarUNet, UNetSpec


@pytest.fixture
def no_gpu(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)


def test_auto_and_cpu_pick_the_cpu_without_a_gpu(no_gpu):
    assert resolve_device("auto") == torch.device("cpu")
    assert resolve_device("cpu") == torch.device("cpu")


def test_cuda_without_a_gpu_is_a_clear_error(no_gpu):
    with pytest.raises(ConfigError, match="compute.device is cuda but torch sees no CUDA device"):
        resolve_device("cuda")
    with pytest.raises(ConfigError, match="compute.device must be one of auto, cpu, cuda"):
        resolve_device("gpu")


def test_auto_picks_cuda_where_torch_sees_one(monkeypatch):
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "current_device", lambda: 1)
    assert resolve_device("auto") == torch.device("cuda", 1)
    assert resolve_device("cpu") == torch.device("cpu")  # cpu stays cpu on a GPU machine


def test_no_autocast_on_the_cpu():
    assert isinstance(training_autocast(torch.device("cpu")), contextlib.nullcontext)


def test_models_say_where_they_are():
    model = RadarUNet(UNetSpec(width=4, depth=2))
    assert module_device(model) == torch.device("cpu")
    frozen = FrozenInference(model)
    assert module_device(frozen) == frozen.device == torch.device("cpu")


def test_params_accept_the_devices_and_reject_others():
    from pipeline.config.base import ComputeParams

    assert ComputeParams().device == "auto"
    assert ComputeParams(device="cuda").device == "cuda"
    with pytest.raises(ValueError, match="device"):
        ComputeParams(device="tpu")


def test_predict_scan_on_the_cpu_returns_numpy_probabilities():
    from pipeline.radarseg.sliding import predict_scan

    torch.manual_seed(0)
    model = RadarUNet(UNetSpec(width=4, depth=2)).eval()
    power = np.random.default_rng(0).integers(0, 255, (16, 40)).astype(np.uint8)
    eager = predict_scan(model, power, window=16, overlap=0.25)
    frozen = predict_scan(FrozenInference(model), power, window=16, overlap=0.25)
    assert eager.shape == frozen.shape == (3, 16, 40) and eager.dtype == np.float32
    np.testing.assert_allclose(eager, frozen, atol=1e-5)
