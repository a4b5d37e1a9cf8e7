"""radseg segment_radar --sequence SEQ: sliding-window U-Net over every radar scan -> radar_seg.zarr.

Writes ``t_us`` [S], ``prob`` [S, 3, A, R'] uint8 (probability * 255, pooled grid) and, at the raw
radar resolution, ``masked/<variant>`` [S, A, R] uint8: the radar power with every bin zeroed
whose predicted classes are not among the variant's (what odometry reads).

The network runs on ``compute.device`` (CUDA when torch sees a GPU: then in this one process). On the CPU,
with ``compute.workers`` above one, the scans run in that many processes (``segment_radar.threads`` torch
threads each; 0: cores / processes), one shard of scans per task, each process writing its own shards of
the store: on two cores two single-threaded networks go faster than one on two threads. A scan's result
does not depend on the process or thread count (a test checks).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, cli_errors, load_params, save_resolved

_W: dict = {}  # one worker process's segmenter, sequence and output arrays


def _segmenter(params_path: Path, model_dir: Path):
    """(params, RadarSegmenter, model) from the params file and the trained model folder, the network on
    ``compute.device``."""
    from pipeline.errors import ConfigError
    from pipeline.radarseg.device import resolve_device
    from pipeline.radarseg.segment import RadarSegmenter
    from pipeline.radarseg.train import load_model

    params = load_params(params_path)
    device = resolve_device(params.compute.device)
    cfg = params.segment_radar
    model, payload = load_model(model_dir / "model.pt")
    try:
        seg = RadarSegmenter(
            model,
            range_pool=int(payload["range_pool"]),
            window_bins=cfg.window_bins,
            overlap=cfg.overlap,
            batch=cfg.batch,
            threshold=cfg.threshold,
            mask_threshold=cfg.mask_threshold,
            mask_dilate_m=cfg.mask_dilate_m,
            variants=cfg.variants,
            precision=cfg.precision,
            device=device,
        )
    except ValueError as exc:
        raise ConfigError(f"{params_path}: segment_radar: {exc}") from None
    return params, seg, model


def _init(params_path: str, model_dir: str, sequence: str, store: str, threads: int) -> None:
    import torch
    import zarr

    from pipeline.io.sequence import open_sequence

    torch.set_num_threads(threads)
    params, seg, _ = _segmenter(Path(params_path), Path(model_dir))
    g = zarr.open_group(store, mode="r+")
    arrays = {"prob": g["prob"], **{f"masked/{v}": g["masked"][v] for v in params.segment_radar.variants}}
    _W.update(seg=seg, seq=open_sequence(Path(params.data.raw_dir) / sequence, params.data.dataset), arrays=arrays)


def _shard(bounds: tuple[int, int]) -> int:
    """Segment scans [a, b) (whole shards of the store) and write them; returns how many."""
    import numpy as np

    a, b = bounds
    seg, seq, arrays = _W["seg"], _W["seq"], _W["arrays"]
    out: dict[str, list] = {k: [] for k in arrays}
    for i in range(a, b):
        scan = seq.radar(i)
        prob_u8, images = seg.segment(scan.power, scan.resolution_m)
        out["prob"].append(prob_u8)
        for v, img in images.items():
            out[f"masked/{v}"].append(img)
    for k, v in out.items():
        arrays[k][a:b] = np.stack(v)
    return b - a


@cli_errors
def main(
    sequence: Annotated[str, typer.Option(help="sequence name (a folder under data.raw_dir)")],
    params_path: Annotated[Path, typer.Option("--params", help="params file")] = DEFAULT_PARAMS,
    model_dir: Annotated[Path, typer.Option(help="trained model folder")] = Path("data/models/unet"),
) -> None:
    """Segment every radar scan of a sequence over its whole range."""
    import numpy as np
    import torch
    from tqdm import tqdm

    from pipeline.io.sequence import open_sequence
    from pipeline.radarseg.pipelining import BatchWriter, prefetch
    from pipeline.store import SCANS_PER_SHARD, atomic_store, create_dense

    params, seg, model = _segmenter(params_path, model_dir)
    cfg = params.segment_radar
    cores = os.cpu_count() or 1
    seq = open_sequence(Path(params.data.raw_dir) / sequence, params.data.dataset)
    t_us = seq.radar_times_us
    first = seq.radar(0)
    A, R = first.power.shape
    Rp = -(-R // seg.range_pool)
    out = params.data.store("radar_seg", sequence)
    with atomic_store(out) as g:
        g.create_array("t_us", data=np.asarray(t_us, dtype=np.int64), chunks=(len(t_us),))
        lvl = cfg.compress_level
        arrays = {"prob": create_dense(g, "prob", (len(t_us), len(model.spec.classes), A, Rp), "uint8", level=lvl)}
        masked = g.require_group("masked")
        for v in cfg.variants:
            arrays[f"masked/{v}"] = create_dense(masked, v, (len(t_us), A, R), "uint8", level=lvl)
        g.attrs.update(
            {
                "classes": list(model.spec.classes),
                "range_pool": seg.range_pool,
                "resolution_m": first.resolution_m,
                "num_bins_raw": R,
                "threshold": cfg.threshold,
                "mask_threshold": seg.mask_threshold,
                "mask_dilate_m": seg.mask_dilate_m,
                "variants": cfg.variants,
            }
        )
        workers = max(1, min(params.compute.resolved(), -(-len(t_us) // SCANS_PER_SHARD)))
        if seg.model.device.type != "cpu":
            workers = 1  # one process owns the GPU
        desc = f"segment_radar {sequence}"
        if workers == 1:
            torch.set_num_threads(cfg.threads or cores)
            scans = prefetch(lambda i: first if i == 0 else seq.radar(i), len(t_us))
            with BatchWriter(arrays, batch=8) as writer:
                for i, scan in enumerate(tqdm(scans, total=len(t_us), desc=desc, unit="scan")):
                    prob_u8, images = seg.segment(scan.power, scan.resolution_m)
                    writer.add(i, {"prob": prob_u8, **{f"masked/{v}": img for v, img in images.items()}})
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            shards = [(a, min(a + SCANS_PER_SHARD, len(t_us))) for a in range(0, len(t_us), SCANS_PER_SHARD)]
            threads = cfg.threads or max(1, cores // workers)
            init = (str(params_path), str(model_dir), sequence, str(g.store.root), threads)
            with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_init,
                                     initargs=init) as pool, \
                    tqdm(total=len(t_us), desc=f"{desc} ({workers} workers)", unit="scan") as bar:
                for n in pool.map(_shard, shards):
                    bar.update(n)
    save_resolved(out, sequence, data=params.data, segment_radar=cfg)


if __name__ == "__main__":
    typer.run(main)
