"""A light U-Net over polar radar: wrap-around padding along azimuth, zero padding along range.

Input is raw power [B, 1, azimuth, range] on the 0-255 scale (uint8 or float); the model
normalises it itself, so callers never need to know the constants. Output: [B, C, A, R] logits,
one independent (sigmoid) channel per class. ``A`` and ``R`` must be multiples of ``2 ** depth``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn
from torch.nn import functional as F

from pipeline.radarseg import CLASSES

POWER_MEAN = 50.0  # mean/std of the synthetic Boreas power inside LiDAR range (measured 51 / 21);
POWER_STD = 25.0  # a fixed affine map, not learned


@dataclass(frozen=True)
class UNetSpec:
    """What defines the architecture; stored in every checkpoint and checked on load."""

    width: int = 8
    depth: int = 3
    classes: tuple[str, ...] = CLASSES

    def to_dict(self) -> dict:
        d = asdict(self)
        d["classes"] = list(self.classes)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> UNetSpec:
        return cls(width=int(d["width"]), depth=int(d["depth"]), classes=tuple(d["classes"]))


class PolarConv(nn.Module):
    """3x3 convolution padded circularly along azimuth (dim 2) and with zeros along range (dim 3)."""

    def __init__(self, cin: int, cout: int):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, 3, padding=(0, 1), bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = torch.cat([x[:, :, -1:], x, x[:, :, :1]], dim=2)  # wrap azimuth: row -1 and row A
        return self.conv(x)


def _block(cin: int, cout: int) -> nn.Sequential:
    return nn.Sequential(
        PolarConv(cin, cout),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
        PolarConv(cout, cout),
        nn.BatchNorm2d(cout),
        nn.ReLU(inplace=True),
    )


class RadarUNet(nn.Module):
    """U-Net with ``depth`` down/up levels, channels ``width * 2**level``."""

    def __init__(self, spec: UNetSpec = UNetSpec()):
        super().__init__()
        if spec.width < 1 or spec.depth < 1:
            raise ValueError(f"U-Net width and depth must be >= 1, got {spec.width}, {spec.depth}")
        self.spec = spec
        w = [spec.width * 2**i for i in range(spec.depth + 1)]
        self.enc = nn.ModuleList([_block(1, w[0])] + [_block(w[i], w[i + 1]) for i in range(spec.depth)])
        self.up = nn.ModuleList([nn.ConvTranspose2d(w[i + 1], w[i], 2, stride=2) for i in range(spec.depth)])
        self.dec = nn.ModuleList([_block(2 * w[i], w[i]) for i in range(spec.depth)])
        self.head = nn.Conv2d(w[0], len(spec.classes), 1)
        # start from the class prior (about 1 % positives, Lin et al.'s focal-loss init): an output
        # near 0.5 everywhere would make the dice loss flat at ~1 and the first steps all "less of it"
        nn.init.constant_(self.head.bias, -4.6)

    @property
    def multiple(self) -> int:
        return 2**self.spec.depth

    def forward(self, power: torch.Tensor) -> torch.Tensor:
        # power is [B, 1, azimuth, range], 0-255
        if power.dim() != 4 or power.shape[1] != 1:
            raise ValueError(f"U-Net input must be [B, 1, azimuth, range], got {tuple(power.shape)}")
        a, r = power.shape[-2:]
        if a % self.multiple or r % self.multiple:
            raise ValueError(f"U-Net input {a}x{r} must be a multiple of {self.multiple} in both axes")
        x = (power.float() - POWER_MEAN) / POWER_STD
        skips = []
        for i, enc in enumerate(self.enc):
            x = enc(x if i == 0 else F.max_pool2d(x, 2))
            skips.append(x)
        x = skips.pop()
        for i in reversed(range(self.spec.depth)):
            x = self.dec[i](torch.cat([self.up[i](x), skips.pop()], dim=1))
        return self.head(x)


def prepare_for_inference(model: RadarUNet) -> RadarUNet:
    """A copy of ``model`` for fast CPU inference: batch norms folded into the convolutions before
    them (eval statistics), weights in channels-last memory format (about 1.5x faster on CPU)."""
    import copy

    model = copy.deepcopy(model).eval()
    with torch.no_grad():
        for seq in model.modules():
            if not isinstance(seq, nn.Sequential):
                continue
            for i in range(len(seq) - 1):
                conv, bn = seq[i], seq[i + 1]
                if isinstance(conv, PolarConv) and isinstance(bn, nn.BatchNorm2d):
                    scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                    conv.conv.weight.mul_(scale[:, None, None, None])
                    conv.conv.bias = nn.Parameter(bn.bias - bn.running_mean * scale)
                    seq[i + 1] = nn.Identity()
    model = model.to(memory_format=torch.channels_last)
    model.channels_last = True
    return model


class FrozenInference:
    """``prepare_for_inference(model)`` traced and frozen by TorchScript once per input shape: the same
    float32 arithmetic in fewer, fused kernels (logits equal to the eager model's; about 15 % faster on CPU).

    ``precision="bfloat16"`` runs the eager model under CPU autocast instead: about twice as fast where the
    CPU has bf16 matrix units (AVX-512 BF16, AMX), probabilities within a few thousandths of float32's, so
    the masks and everything after them change slightly (and can differ between CPUs). Callable like the
    model; has its ``multiple``, ``channels_last``, ``training``, ``eval()`` and ``train()``.
    """

    def __init__(self, model: RadarUNet, precision: str = "float32", device=None):
        if precision not in ("float32", "bfloat16"):
            raise ValueError(f"precision must be float32 or bfloat16, got {precision!r}")
        self.device = torch.device("cpu") if device is None else torch.device(device)
        self.model = prepare_for_inference(model).to(self.device)
        self.precision = precision
        self.multiple, self.channels_last, self.training = self.model.multiple, True, False
        self._frozen: dict[tuple[int, ...], torch.jit.ScriptModule] = {}

    def eval(self) -> FrozenInference:
        return self

    def train(self, mode: bool = True) -> FrozenInference:
        if mode:
            raise RuntimeError("FrozenInference is for inference only")
        return self

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        if self.precision == "bfloat16":
            with torch.inference_mode(), torch.autocast(self.device.type, dtype=torch.bfloat16):
                return self.model(x).float()
        key = tuple(x.shape)
        if key not in self._frozen:
            import warnings

            with warnings.catch_warnings(), torch.inference_mode():
                warnings.simplefilter("ignore", torch.jit.TracerWarning)  # the shape checks, fixed per trace
                self._frozen[key] = torch.jit.freeze(torch.jit.trace(self.model, x, check_trace=False))
        with torch.inference_mode():
            return self._frozen[key](x)
