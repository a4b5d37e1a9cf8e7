"""radseg segment_radar --sequence SEQ: sliding-window U-Net over every radar scan -> radar_seg.zarr.

Writes ``t_us`` [S], ``prob`` [S, 3, A, R'] uint8 (probability * 255, pooled grid) and, at the raw
radar resolution, ``masked/<variant>`` [S, A, R] uint8: the radar power with every bin zeroed
whose predicted classes are not among the variant's (what odometry reads).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer

from stages.common import DEFAULT_PARAMS, cli_errors, load_params, save_resolved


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

    from pipeline.errors import ConfigError
    from pipeline.io.sequence import open_sequence
    from pipeline.radarseg.pipelining import BatchWriter, prefetch
    from pipeline.radarseg.segment import RadarSegmenter
    from pipeline.radarseg.train import load_model
    from pipeline.store import atomic_store, create_dense

    params = load_params(params_path)
    cfg = params.segment_radar
    torch.set_num_threads(cfg.threads or (os.cpu_count() or 1))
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
            variants=cfg.variants,
            precision=cfg.precision,
        )
    except ValueError as exc:
        raise ConfigError(f"{params_path}: segment_radar: {exc}") from None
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
                "variants": cfg.variants,
            }
        )
        scans = prefetch(lambda i: first if i == 0 else seq.radar(i), len(t_us))
        with BatchWriter(arrays, batch=8) as writer:
            for i, scan in enumerate(tqdm(scans, total=len(t_us), desc=f"segment_radar {sequence}", unit="scan")):
                prob_u8, images = seg.segment(scan.power)
                writer.add(i, {"prob": prob_u8, **{f"masked/{v}": img for v, img in images.items()}})
    save_resolved(out, data=params.data, segment_radar=cfg)


if __name__ == "__main__":
    typer.run(main)
