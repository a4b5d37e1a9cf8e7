"""Bird's-eye-view pictures of labelled lidar points (before/after refinement, errors highlighted)."""

from __future__ import annotations

import numpy as np

# RGB per class: noise grey, vehicle blue, vegetation green, building orange
CLASS_RGB = np.array([[150, 150, 150], [40, 110, 255], [40, 200, 60], [255, 150, 30]], dtype=np.uint8)
CONTEXT_RGB = np.array([55, 55, 55], dtype=np.uint8)  # points outside the evaluated set
ERROR_RGB = np.array([255, 0, 255], dtype=np.uint8)  # label differs from ground truth


def bev_panel(xy: np.ndarray, labels: np.ndarray, keep: np.ndarray, gt: np.ndarray | None,
              half_width_m: float, px_per_m: float) -> np.ndarray:
    """[H, W, 3] uint8 top view (x up, y left) of points xy [N, 2] in metres around the origin.

    Kept points (2x2 pixels) are coloured by ``labels``, or magenta where ``gt`` is given and
    differs (drawn last, so errors stand out); other points are single dark-grey pixels.
    """
    size = int(round(2 * half_width_m * px_per_m))
    img = np.zeros((size, size, 3), dtype=np.uint8)
    row = np.floor((half_width_m - xy[:, 0]) * px_per_m).astype(np.int64)
    col = np.floor((half_width_m - xy[:, 1]) * px_per_m).astype(np.int64)
    inside = (row >= 0) & (row < size) & (col >= 0) & (col < size) & np.all(np.isfinite(xy), axis=1)
    ctx = inside & ~keep
    img[row[ctx], col[ctx]] = CONTEXT_RGB
    k = inside & keep
    e = k & (labels != gt) if gt is not None else np.zeros_like(k)
    for sel, rgb in ((k & ~e, CLASS_RGB[labels[k & ~e]]), (e, ERROR_RGB)):  # errors drawn last
        for dr in (0, 1):
            for dc in (0, 1):
                img[np.clip(row[sel] + dr, 0, size - 1), np.clip(col[sel] + dc, 0, size - 1)] = rgb
    return img


LEGEND = "grey noise, blue vehicle, green vegetation, orange building, magenta wrong, dark: not in radar FOV / ground"


def side_by_side(panels: list[np.ndarray], titles: list[str], gap_px: int = 8) -> np.ndarray:
    """Panels next to each other with a title strip above each (PIL's default font)."""
    from PIL import Image, ImageDraw

    h = max(p.shape[0] for p in panels)
    w = sum(p.shape[1] for p in panels) + gap_px * (len(panels) - 1)
    canvas = Image.new("RGB", (w, h + 36), (255, 255, 255))
    draw = ImageDraw.Draw(canvas)
    x = 0
    for p, t in zip(panels, titles, strict=True):
        canvas.paste(Image.fromarray(p), (x, 20))
        draw.text((x + 4, 4), t, fill=(0, 0, 0))
        x += p.shape[1] + gap_px
    draw.text((4, h + 22), LEGEND, fill=(0, 0, 0))
    return np.asarray(canvas)
