"""radseg train: the radar U-Net on the training sequences' bev.zarr stores -> data/models/unet/.

Validates on the ``data.val`` sequences' stores (the whole training sequences train); only when
``data.val`` is empty on the last ``train.val_fraction`` of each training sequence (logged).

Runs on CUDA when torch sees a GPU (``compute.device``; bfloat16 mixed precision there), else on the CPU.
Runs data-parallel under ``torchrun --nproc_per_node=N -m stages.train`` (gloo backend on CPU, nccl and one
GPU per process on CUDA); rank 0 writes the checkpoint, the dvclive curves and the model. A rerun resumes from the last
epoch checkpoint if it was written for the same configuration and data.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import shutil
import time
from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, cli_errors, load_params, save_resolved

log = logging.getLogger(__name__)


@cli_errors
def main(
    params_path: Annotated[Path, typer.Option("--params", help="params file")] = DEFAULT_PARAMS,
    out_dir: Annotated[Path, typer.Option(help="model folder (model.pt + config.json)")] = Path(
        "data/models/unet"
    ),
    checkpoint_dir: Annotated[
        Path, typer.Option(help="per-epoch checkpoints (kept between runs for resuming)")
    ] = Path("data/models/unet_checkpoints"),
    live_dir: Annotated[Path, typer.Option(help="dvclive folder: per-epoch metrics and plots")] = Path(
        "data/live/train"
    ),
    max_epochs: Annotated[
        int | None,
        typer.Option(
            min=1,
            help="stop after this many epochs in this run (a job with a time limit); the next run resumes. "
            "An unfinished run writes the checkpoint but no model",
        ),
    ] = None,
) -> None:
    """Train the polar U-Net with focal + dice on random range windows inside LiDAR range."""
    import torch
    import torch.distributed as dist

    from pipeline.atomic import atomic_path
    from pipeline.errors import RadsegError
    from pipeline.radarseg.data import load_sets, open_bev
    from pipeline.radarseg.device import resolve_device
    from pipeline.radarseg.train import TrainConfig, save_model, train
    from pipeline.radarseg.unet import UNetSpec

    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    params = load_params(params_path)
    p = params.train
    if not params.data.train:
        raise RadsegError(f"{params_path}: data.train is empty: no training sequences to train on")
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    device = resolve_device(params.compute.device)
    if device.type == "cuda" and world > 1:  # one GPU per process
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", "0")))
        torch.cuda.set_device(device)
    if world > 1 and not dist.is_initialized():
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    log.info("training on %s%s", device, " (bfloat16 mixed precision)" if device.type == "cuda" else "")
    torch.set_num_threads(p.threads or max(1, (os.cpu_count() or 1) // world))

    stores = [open_bev(params.data.store("bev", s)) for s in params.data.train]
    val_stores = [open_bev(params.data.store("bev", s)) for s in params.data.val]
    if val_stores:
        log.info("validating on the data.val sequences %s; training on all of %s", params.data.val, params.data.train)
    else:
        log.warning("data.val is empty: validating on the last %.0f %% of each training sequence (train.val_fraction)",
                    100 * p.val_fraction)
    train_set, val_set = load_sets(stores, p.val_fraction, val_stores)
    log.info("training on %d scans, validating on %d", len(train_set), len(val_set))
    spec = UNetSpec(width=p.width, depth=p.depth)
    cfg = TrainConfig(
        seed=p.seed,
        lr=p.lr,
        weight_decay=p.weight_decay,
        betas=(p.beta1, p.beta2),
        epochs=p.epochs,
        steps_per_epoch=p.steps_per_epoch,
        batch_size=p.batch_size,
        window_bins=p.window_bins,
        focal_alpha=p.focal_alpha,
        focal_gamma=p.focal_gamma,
        focal_weight=p.focal_weight,
        dice_weight=p.dice_weight,
        val_scans=p.val_scans,
        foreground_fraction=p.foreground_fraction,
        lr_schedule=p.lr_schedule,
        warmup_steps=p.warmup_steps,
    )
    data_id = [
        {"sequence": s, "t_us_sum": int(st.t_us.sum()), "scans": len(st), "attrs": dict(st.group.attrs)}
        for s, st in zip(params.data.train, stores, strict=True)
    ]
    val_id = [
        {"sequence": s, "t_us_sum": int(st.t_us.sum()), "scans": len(st)}
        for s, st in zip(params.data.val, val_stores, strict=True)
    ]
    # the arrays' content too: re-rendered labels (same scans, same attrs) must not resume an old run
    content = {"train": train_set.digest(), "val": val_set.digest()}
    # more epochs continue a constant schedule exactly, but change every step of a cosine one
    ident = {
        "train": p.model_dump(exclude={"threads", "epochs"} if p.lr_schedule == "constant" else {"threads"}),
        "data": data_id,
        "val": val_id,  # the validation split chooses the curves (and, later, the model): part of the run
        "content": content,
        "world": world,
    }
    fingerprint = hashlib.sha256(json.dumps(ident, sort_keys=True, default=str).encode()).hexdigest()

    live = None
    if rank == 0:
        from dvclive import Live

        shutil.rmtree(live_dir, ignore_errors=True)  # replayed from the checkpoint history on resume
        live = Live(dir=str(live_dir), save_dvc_exp=False, dvcyaml=None, report=None)

    def on_epoch(epoch: int, m: dict) -> None:
        live.log_metric("train/loss", m["loss"])
        for k in ("focal", "dice", "lr"):
            if k in m:
                live.log_metric(f"train/{k}", m[k])
        for c in spec.classes:
            v = m.get(f"val_iou_{c}", float("nan"))
            live.log_metric(f"val/iou_{c}", 0.0 if math.isnan(v) else v)
        live.next_step()

    t0 = time.perf_counter()
    model, history = train(
        spec,
        cfg,
        train_set,
        val_set,
        checkpoint_dir,
        fingerprint=fingerprint,
        on_epoch=on_epoch if live else None,
        rank=rank,
        world=world,
        max_epochs=max_epochs,
        device=device,
    )
    if len(history) < p.epochs:
        if rank == 0:
            live.end()
            log.warning(
                "stopped after epoch %d of %d (--max-epochs %d): no model written; rerun to resume from %s",
                len(history),
                p.epochs,
                max_epochs,
                checkpoint_dir,
            )
        return
    if rank == 0:
        train_time = time.perf_counter() - t0
        g = stores[0].grid
        with atomic_path(out_dir, is_dir=True) as tmp:
            save_model(
                tmp / "model.pt",
                model,
                spec,
                {
                    "range_pool": g.range_pool,
                    "resolution_m": g.resolution_m,
                    "max_range_m": g.max_range_m,
                    "window_bins": p.window_bins,
                    "history": history,
                    "fingerprint": fingerprint,
                },
            )
        save_resolved(out_dir, data=params.data, train=p)
        live.end()
        log.info(
            "trained %d epochs (%d scans, %d validation) in %.1f s on %d process(es)",
            len(history),
            len(train_set),
            len(val_set),
            train_time,
            world,
        )
    if world > 1:
        dist.barrier()
        dist.destroy_process_group()


if __name__ == "__main__":
    typer.run(main)
