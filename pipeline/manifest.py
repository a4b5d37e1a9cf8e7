"""Content manifests of a raw sequence folder: a few small files that change when, and only when, its data do.

A Boreas sequence holds thousands of files (one per LiDAR and radar scan). When each per-scan stage
lists such a folder as a DVC dependency, every ``dvc status`` walks and looks up every file once per
stage that depends on it. The ``index_raw`` stage walks each sequence once and writes

* ``<out>/<seq>.json``: the digest of every file of the sequence,
* ``<out>/<seq>/<part>.json`` for each of :data:`PARTS`: the digest of that sub-folder's files,

and the per-scan stages depend on these instead. A manifest is the MD5 over the sorted
``(relative path, size, MD5 of the content)`` of its files, plus the file and byte counts, so
re-writing identical data (a re-run of ``simulate``) leaves every manifest, and so every stage
downstream, untouched.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from pipeline.errors import DataFormatError

PARTS = ("lidar", "radar", "groundtruth")  # the sub-folders stages depend on separately
_BLOCK = 1 << 22


def file_md5(path: Path) -> str:
    h = hashlib.md5(usedforsecurity=False)
    with open(path, "rb") as f:
        while block := f.read(_BLOCK):
            h.update(block)
    return h.hexdigest()


def _files(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file() and not p.name.startswith("."))


def digest(entries: Iterable[tuple[str, int, str]]) -> dict:
    """The manifest of ``(relative path, size, md5)`` entries: counts and one MD5 over the sorted list."""
    entries = sorted(entries)
    h = hashlib.md5(usedforsecurity=False)
    for rel, size, md5 in entries:
        h.update(f"{rel}\t{size}\t{md5}\n".encode())
    return {"files": len(entries), "bytes": int(sum(e[1] for e in entries)), "md5": h.hexdigest()}


def sequence_manifests(seq_dir: str | Path, *, workers: int = 2) -> dict[str, dict]:
    """``{"": whole sequence, "lidar": ..., "radar": ..., "groundtruth": ...}`` for one sequence folder.

    A part the sequence does not have (real data has no ``groundtruth/``) gets an empty manifest
    (0 files), so that stages depending on it still resolve. Raises DataFormatError for a folder
    that does not exist or holds no file.
    """
    seq_dir = Path(seq_dir)
    if not seq_dir.is_dir():
        raise DataFormatError(seq_dir, "sequence folder does not exist")
    files = _files(seq_dir)
    if not files:
        raise DataFormatError(seq_dir, "sequence folder holds no file")
    with ThreadPoolExecutor(max(1, workers)) as pool:  # hashlib releases the GIL on large blocks
        md5s = list(pool.map(file_md5, files))
    entries = [(f.relative_to(seq_dir).as_posix(), f.stat().st_size, m) for f, m in zip(files, md5s, strict=True)]
    out = {"": digest(entries)}
    for part in PARTS:
        out[part] = digest(e for e in entries if e[0].startswith(part + "/"))
    return out


def manifest_text(manifest: dict) -> str:
    return json.dumps(manifest, indent=1, sort_keys=True) + "\n"
