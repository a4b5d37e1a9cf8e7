"""A fast reader for 8-bit grayscale PNGs such as Navtech radar scans.

Radar PNGs are large (400 x 3371) and decoding them is inflate-bound; libdeflate (the
``deflate`` package) inflates about twice as fast as zlib. Rows filtered with None, Sub or
Up are unfiltered with vectorised numpy; a file using Average or Paeth filters, interlacing
or another pixel format returns None so the caller can fall back to Pillow (libpng).
"""

from __future__ import annotations

import struct

import numpy as np

_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def decode_gray8(data: bytes) -> np.ndarray | None:
    """Decode an 8-bit grayscale, non-interlaced PNG to [H, W] uint8, or None if not handled here.

    Raises ValueError for a file that is not a well-formed PNG.
    """
    import deflate

    if not data.startswith(_SIGNATURE):
        raise ValueError("missing PNG signature")
    pos, idat, width, height = 8, [], 0, 0
    n_data = len(data)
    while pos + 8 <= n_data:
        (length,) = struct.unpack_from(">I", data, pos)
        ctype = data[pos + 4: pos + 8]
        body = pos + 8
        if body + length + 4 > n_data:
            raise ValueError(f"chunk {ctype!r} is truncated")
        if ctype == b"IHDR":
            width, height, depth, color, _comp, _filt, interlace = struct.unpack_from(">IIBBBBB", data, body)
            if depth != 8 or color != 0 or interlace != 0:
                return None
        elif ctype == b"IDAT":
            idat.append(data[body: body + length])
        elif ctype == b"IEND":
            break
        pos = body + length + 4
    else:
        raise ValueError("no IEND chunk (file truncated)")
    if not width or not height or not idat:
        raise ValueError("missing IHDR or IDAT")
    stride = width + 1
    try:
        raw = deflate.zlib_decompress(b"".join(idat), height * stride)
    except deflate.DeflateError as exc:
        raise ValueError(f"corrupt image data ({exc})") from exc
    if len(raw) != height * stride:
        raise ValueError(f"image data has {len(raw)} bytes, expected {height * stride}")
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(height, stride)
    filters = rows[:, 0]
    if np.any(filters > 2):
        return None
    out = np.array(rows[:, 1:])
    sub = np.flatnonzero(filters == 1)
    if len(sub):
        out[sub] = np.cumsum(out[sub], axis=1, dtype=np.uint8)
    up = filters == 2
    if up.any():
        # runs of consecutive Up rows: each adds the reconstructed row above it
        starts = np.flatnonzero(up & ~np.concatenate([[False], up[:-1]]))
        ends = np.flatnonzero(up & ~np.concatenate([up[1:], [False]])) + 1
        for s, e in zip(starts, ends, strict=True):
            block = np.cumsum(out[s:e], axis=0, dtype=np.uint8)
            if s > 0:
                block += out[s - 1]
            out[s:e] = block
    return out
