"""The training loop of the radar U-Net: random range windows inside LiDAR range, AdamW, focal + dice.

Seeded and resumable: the model is initialised from ``seed``; the windows of epoch ``e`` are
drawn from ``default_rng([seed, e])``, so resuming after epoch ``e`` reproduces an uninterrupted
run. A checkpoint (model, optimiser, history, fingerprint of the config and data) is written
after every epoch; a checkpoint with another fingerprint is ignored (a new experiment).
Data-parallel when ``torch.distributed`` is initialised: every rank draws the same global batch
and trains on its share (rank r takes samples r, r + world, ...); rank 0 validates and writes.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from pipeline.atomic import atomic_path
from pipeline.errors import DataFormatError, RadsegError
from pipeline.radarseg import CLASSES
from pipeline.radarseg.data import BevSet
from pipeline.radarseg.metrics import IoUAccumulator
from pipeline.radarseg.unet import UNetSpec

log = logging.getLogger(__name__)
CHECKPOINT_NAME = "last.pt"


@dataclass(frozen=True)
class TrainConfig:
    seed: int = 0
    lr: float = 1e-4
    weight_decay: float = 1e-6
    betas: tuple[float, float] = (0.9, 0.999)
    epochs: int = 10
    steps_per_epoch: int = 50
    batch_size: int = 8
    window_bins: int = 64
    focal_alpha: float = 0.25
    focal_gamma: float = 2.0
    focal_weight: float = 1.0
    dice_weight: float = 1.0
    threshold: float = 0.5
    val_scans: int = 8  # at most this many validation scans per epoch
    foreground_fraction: float = 0.0  # share of windows placed around a labelled bin (class-balanced)
    lr_schedule: str = "constant"  # constant | cosine (linear warm-up, then cosine decay to lr / 100)
    warmup_steps: int = 0


def lr_factor(step: int, total: int, schedule: str, warmup: int) -> float:
    """Multiplier of the base learning rate at optimiser step ``step`` of ``total``."""
    if warmup and step < warmup:
        return (step + 1) / warmup
    if schedule == "constant":
        return 1.0
    if schedule == "cosine":
        t = (step - warmup) / max(1, total - warmup)
        return 0.01 + 0.99 * 0.5 * (1.0 + np.cos(np.pi * min(1.0, t)))
    raise ValueError(f"unknown learning-rate schedule {schedule!r} (constant | cosine)")


class ForegroundIndex:
    """Labelled bins of a training set per class, (scan, azimuth, bin), to centre windows on."""

    def __init__(self, data: BevSet):
        self.per_class = []
        for c in range(data.labels.shape[1]):
            s, a, b = np.nonzero(data.labels[:, c])
            self.per_class.append((s, a, b))

    def draw(
        self, rng: np.random.Generator, n: int, num_azimuths: int, num_bins: int, window: int
    ) -> np.ndarray:
        """[n, 4] windows (scan, first bin, azimuth roll, mirror) each containing a labelled bin of a
        class drawn uniformly among the classes that have any; the bin lands at a random place in the
        window and at a random azimuth."""
        classes = [c for c, (s, _, _) in enumerate(self.per_class) if len(s)]
        out = np.zeros((n, 4), dtype=np.int64)
        if not classes or n == 0:
            return out[:0]
        cls = rng.choice(classes, n)
        for k in range(n):
            s, a, b = self.per_class[cls[k]]
            j = rng.integers(0, len(s))
            lo = max(0, int(b[j]) - window + 1)
            hi = min(int(b[j]), max(num_bins - window, 0))
            b0 = rng.integers(lo, hi + 1) if hi >= lo else max(hi, 0)
            out[k] = (s[j], b0, rng.integers(0, num_azimuths), rng.integers(0, 2))
        return out


def draw_windows(
    rng: np.random.Generator, n_scans: int, num_azimuths: int, num_bins: int, window: int, batch: int
) -> np.ndarray:
    """[batch, 4] int64: scan index, first range bin, azimuth roll, mirror flag (0/1)."""
    return np.stack(
        [
            rng.integers(0, n_scans, batch),
            rng.integers(0, max(num_bins - window, 0) + 1, batch),
            rng.integers(0, num_azimuths, batch),
            rng.integers(0, 2, batch),
        ],
        axis=1,
    )


def make_batch(data: BevSet, windows: np.ndarray, window: int):
    """Tensors power [b, 1, A, W] float, labels [b, 3, A, W] float, mask [b, A, W] float."""
    import torch

    pw, lb, mk = [], [], []
    for s, b0, roll, flip in windows:
        sl = slice(int(b0), int(b0) + window)
        p, lab, m = data.power[s, :, sl], data.labels[s, :, :, sl], data.mask[s, :, sl]
        if p.shape[-1] < window:  # supervised range shorter than a window: zero-pad, unsupervised
            pad = window - p.shape[-1]
            p, m = np.pad(p, ((0, 0), (0, pad))), np.pad(m, ((0, 0), (0, pad)))
            lab = np.pad(lab, ((0, 0), (0, 0), (0, pad)))
        p, lab, m = np.roll(p, roll, 0), np.roll(lab, roll, 1), np.roll(m, roll, 0)
        if flip:  # mirror the azimuth order: the scan of the mirrored world
            p, lab, m = p[::-1], lab[:, ::-1], m[::-1]
        pw.append(p)
        lb.append(lab)
        mk.append(m)
    t = lambda xs: torch.from_numpy(np.ascontiguousarray(np.stack(xs))).float()  # noqa: E731
    return t(pw).unsqueeze(1), t(lb), t(mk)


def validate(model, data: BevSet, cfg: TrainConfig, overlap: float = 0.5) -> np.ndarray:
    """IoU per class [3] of sliding-window predictions on ``data`` inside its supervision mask."""
    from pipeline.radarseg.sliding import predict_scan

    acc = IoUAccumulator(len(CLASSES))
    n = min(len(data), cfg.val_scans)
    idx = np.linspace(0, len(data) - 1, n).round().astype(int) if n else []
    for i in idx:
        prob = predict_scan(model, data.power[i], window=cfg.window_bins, overlap=overlap)
        acc.add(prob >= cfg.threshold, data.labels[i].astype(bool), data.mask[i])
    return acc.iou()


def save_checkpoint(path: Path, payload: dict) -> None:
    import torch

    with atomic_path(path) as tmp:
        torch.save(payload, tmp)


def load_checkpoint(path: Path) -> dict:
    import torch

    try:
        return torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # torch raises several types for a bad file
        raise DataFormatError(path, f"not a readable checkpoint ({type(exc).__name__}: {exc})") from exc


def train(
    spec: UNetSpec,
    cfg: TrainConfig,
    train_set: BevSet,
    val_set: BevSet,
    checkpoint_dir: Path,
    *,
    fingerprint: str,
    on_epoch: Callable[[int, dict], None] | None = None,
    rank: int = 0,
    world: int = 1,
    max_epochs: int | None = None,
    device=None,
) -> tuple[object, list[dict]]:
    """Train and return (model, history); history holds one dict of metrics per epoch.

    ``on_epoch(epoch, metrics)`` is called on rank 0 for every epoch, replayed ones included.
    ``max_epochs`` stops this call after that many new epochs (a job with a wall-time limit); the
    next call with the same fingerprint resumes, so ``len(history) < cfg.epochs`` means unfinished.
    ``device`` (a ``torch.device``; default the CPU) runs the model and batches there, the forward pass under
    ``training_autocast`` (bfloat16 on CUDA, nothing on the CPU).
    """
    import torch

    from pipeline.radarseg.losses import dice_loss, focal_loss
    from pipeline.radarseg.unet import RadarUNet

    if len(train_set) == 0:
        raise RadsegError(
            "training set is empty: no bev scans in the training sequences (check data.train and "
            "that render_bev wrote scans for them)"
        )
    if cfg.batch_size % world:
        raise RadsegError(f"train.batch_size {cfg.batch_size} is not divisible by the {world} processes")
    if cfg.window_bins % 2**spec.depth:
        raise RadsegError(
            f"train.window_bins {cfg.window_bins} must be a multiple of 2**depth = {2**spec.depth}"
        )
    from pipeline.radarseg.device import training_autocast

    device = torch.device("cpu") if device is None else torch.device(device)
    torch.manual_seed(cfg.seed)
    model = RadarUNet(spec).to(device)  # before the optimiser: its state lives beside the weights
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay, betas=cfg.betas)
    history: list[dict] = []
    ckpt = checkpoint_dir / CHECKPOINT_NAME
    if ckpt.exists():
        state = load_checkpoint(ckpt)
        if state.get("fingerprint") == fingerprint:
            model.load_state_dict(state["model"])
            opt.load_state_dict(state["optimizer"])
            history = list(state["history"])
            log.info("resuming from %s after epoch %d", ckpt, len(history))
        else:
            log.info("ignoring %s: it belongs to another configuration or data", ckpt)
    if rank == 0 and on_epoch is not None:
        for e, h in enumerate(history):
            on_epoch(e, h)
    net = model
    if world > 1:
        from torch.nn.parallel import DistributedDataParallel

        net = DistributedDataParallel(model, device_ids=[device.index] if device.type == "cuda" else None)
    A, R = train_set.power.shape[1], train_set.power.shape[2]
    n_fg = int(round(cfg.batch_size * cfg.foreground_fraction))
    fg = ForegroundIndex(train_set) if n_fg else None
    total_steps = cfg.epochs * cfg.steps_per_epoch
    lr_factor(0, total_steps, cfg.lr_schedule, cfg.warmup_steps)  # unknown schedule: fail before training
    last = cfg.epochs if max_epochs is None else min(cfg.epochs, len(history) + max_epochs)
    for epoch in range(len(history), last):
        t0 = time.perf_counter()
        rng = np.random.default_rng([cfg.seed, epoch])
        net.train()
        losses = []
        for k in range(cfg.steps_per_epoch):
            f = lr_factor(epoch * cfg.steps_per_epoch + k, total_steps, cfg.lr_schedule, cfg.warmup_steps)
            for group in opt.param_groups:
                group["lr"] = cfg.lr * f
            win = draw_windows(rng, len(train_set), A, R, cfg.window_bins, cfg.batch_size - n_fg)
            if fg is not None:
                win = np.concatenate([win, fg.draw(rng, n_fg, A, R, cfg.window_bins)])
            x, y, m = (t.to(device) for t in make_batch(train_set, win[rank::world], cfg.window_bins))
            with training_autocast(device):
                logits = net(x)
            logits = logits.float()  # the losses in float32 (a no-op on the CPU)
            focal = focal_loss(logits, y, m, alpha=cfg.focal_alpha, gamma=cfg.focal_gamma)
            dice = dice_loss(logits, y, m)
            loss = cfg.focal_weight * focal + cfg.dice_weight * dice  # the paper's loss: equal weights
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            losses.append([float(loss.detach()), float(focal.detach()), float(dice.detach())])
        loss_t = torch.tensor(np.mean(losses, axis=0))
        if world > 1:
            import torch.distributed as dist

            loss_t = loss_t.to(device)  # nccl reduces device tensors
            dist.all_reduce(loss_t)
            loss_t = loss_t.cpu() / world
        metrics = {
            "loss": float(loss_t[0]),
            "focal": float(loss_t[1]),
            "dice": float(loss_t[2]),
            "lr": float(opt.param_groups[0]["lr"]),
        }
        # timings go to the log only: the history is saved in the model, whose bytes must not vary run to run
        log.info("epoch %d: %.1f s", epoch + 1, time.perf_counter() - t0)
        if rank == 0:
            iou = validate(model, val_set, cfg) if len(val_set) else np.full(len(CLASSES), np.nan)
            metrics.update({f"val_iou_{c}": float(v) for c, v in zip(spec.classes, iou, strict=True)})
            history.append(metrics)
            save_checkpoint(
                ckpt,
                {
                    "fingerprint": fingerprint,
                    "model": model.state_dict(),
                    "optimizer": opt.state_dict(),
                    "history": history,
                    "spec": spec.to_dict(),
                    "config": asdict(cfg),
                },
            )
            log.info("epoch %d: %s", epoch, metrics)
            if on_epoch is not None:
                on_epoch(epoch, metrics)
        else:
            history.append(metrics)
        if world > 1:
            import torch.distributed as dist

            dist.barrier()
    return model, history


def save_model(path: Path, model, spec: UNetSpec, extra: dict) -> None:
    """The deliverable: spec + weights + whatever the consumers need (grid, config)."""
    state = model.state_dict()
    if any(v.device.type != "cpu" for v in state.values()):  # a model trained on a GPU loads anywhere
        state = {k: v.cpu() for k, v in state.items()}
    save_checkpoint(path, {"spec": spec.to_dict(), "model": state, **extra})


def load_model(path: str | Path, expected: UNetSpec | None = None):
    """(model in eval mode, payload) from ``model.pt``; DataFormatError if it does not fit the architecture."""
    from pipeline.radarseg.unet import RadarUNet

    path = Path(path)
    if not path.exists():
        raise DataFormatError(path, "model file does not exist (run the train stage first)")
    payload = load_checkpoint(path)
    if not isinstance(payload, dict) or "spec" not in payload or "model" not in payload:
        raise DataFormatError(path, "not a radseg U-Net checkpoint (no 'spec'/'model' entries)")
    try:
        spec = UNetSpec.from_dict(payload["spec"])
    except (KeyError, TypeError, ValueError) as exc:
        raise DataFormatError(
            path, f"checkpoint architecture spec is malformed: {payload['spec']!r}"
        ) from exc
    if expected is not None and spec != expected:
        raise DataFormatError(path, f"checkpoint architecture {spec} differs from the expected {expected}")
    model = RadarUNet(spec)
    try:
        model.load_state_dict(payload["model"], strict=True)
    except RuntimeError as exc:
        first = str(exc).splitlines()[0:3]
        raise DataFormatError(
            path,
            f"checkpoint weights were saved by another architecture than its spec {spec} ({' '.join(first)})",
        ) from exc
    model.eval()
    return model, payload
