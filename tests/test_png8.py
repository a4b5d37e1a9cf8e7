"""The fast grayscale PNG decoder agrees with Pillow on every filter type, and falls back where it must."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest
from PIL import Image

from pipeline.io.png8 import decode_gray8
from pipeline.io.radar_png import read_radar_png
from tests.helpers import T0_US, make_radar_scan


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def _filter_row(kind: int, row: np.ndarray, prev: np.ndarray) -> np.ndarray:
    r, p = row.astype(np.int32), prev.astype(np.int32)
    left = np.concatenate([[0], r[:-1]])
    upleft = np.concatenate([[0], p[:-1]])
    if kind == 0:
        pred = np.zeros_like(r)
    elif kind == 1:
        pred = left
    elif kind == 2:
        pred = p
    elif kind == 3:
        pred = (left + p) // 2
    else:
        est = left + p - upleft
        pa, pb, pc = np.abs(est - left), np.abs(est - p), np.abs(est - upleft)
        pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, p, upleft))
    return ((r - pred) % 256).astype(np.uint8)


def png_with_filters(img: np.ndarray, filters: list[int]) -> bytes:
    h, w = img.shape
    prev = np.zeros(w, np.uint8)
    raw = bytearray()
    for i in range(h):
        raw.append(filters[i % len(filters)])
        raw += _filter_row(filters[i % len(filters)], img[i], prev).tobytes()
        prev = img[i]
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", ihdr) + _chunk(b"IDAT", zlib.compress(bytes(raw), 6))
            + _chunk(b"IEND", b""))


@pytest.mark.parametrize("filters", [[0], [1], [2], [1, 2, 2, 0, 2], [2, 2, 2, 1]])
def test_fast_path_matches_pillow(tmp_path, filters):
    img = np.random.default_rng(0).integers(0, 256, (37, 53), dtype=np.uint8)
    data = png_with_filters(img, filters)
    np.testing.assert_array_equal(decode_gray8(data), img)
    p = tmp_path / "x.png"
    p.write_bytes(data)
    np.testing.assert_array_equal(np.asarray(Image.open(p)), img)  # the hand-made file is valid


@pytest.mark.parametrize("filters", [[3], [4], [1, 4]])
def test_average_and_paeth_fall_back_to_pillow(tmp_path, filters):
    scan = make_radar_scan(bins=64)
    from pipeline.io.radar_png import encode_radar_image

    img = encode_radar_image(scan)
    data = png_with_filters(img, filters)
    assert decode_gray8(data) is None
    p = tmp_path / f"{T0_US}.png"
    p.write_bytes(data)
    np.testing.assert_array_equal(read_radar_png(p).power, scan.power)


def test_truncated_png_is_an_error():
    img = np.zeros((10, 20), np.uint8)
    data = png_with_filters(img, [0])
    with pytest.raises(ValueError, match="truncated|IEND"):
        decode_gray8(data[:-20])
    with pytest.raises(ValueError, match="signature"):
        decode_gray8(b"GIF89a")
