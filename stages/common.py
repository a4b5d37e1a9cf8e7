"""What every stage shares: loading and validating params, error handling, resolved configs."""

from __future__ import annotations

import functools
import inspect
import json
import logging
import resource
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, TypeVar

import typer
import yaml
from pydantic import BaseModel, ValidationError
from rich.console import Console
from rich.markup import escape

from pipeline.atomic import write_text_atomic
from pipeline.config import Params
from pipeline.errors import ConfigError, RadsegError

err_console = Console(stderr=True)

# Options every stage shares, so their --help reads the same everywhere.
SequenceOpt = Annotated[str, typer.Option("--sequence", help="sequence name (a folder under data.raw_dir)")]
ParamsOpt = Annotated[Path, typer.Option("--params", help="params file")]


def setup_logging() -> None:
    """One log format for every stage (INFO and above, to stderr)."""
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
F = TypeVar("F", bound=Callable[..., Any])
DEFAULT_PARAMS = Path("params.yaml")


def _format_validation(path: Path, exc: ValidationError, raw: dict) -> str:
    lines = [f"{path}: invalid parameters"]
    for e in exc.errors():
        key = ".".join(str(p) for p in e["loc"])
        node: Any = raw
        for p in e["loc"]:
            node = node.get(p) if isinstance(node, dict) else None
        if e["type"] == "extra_forbidden":
            lines.append(f"  {key}: unknown key (value {node!r}); check the spelling against the section's keys")
        else:
            lines.append(f"  {key} = {node!r}: {e['msg']}")
    return "\n".join(lines)


def load_params(path: str | Path = DEFAULT_PARAMS) -> Params:
    """Read and validate ``params.yaml``; raises ConfigError naming each bad key."""
    path = Path(path)
    try:
        raw = yaml.safe_load(path.read_text()) or {}
    except FileNotFoundError:
        raise ConfigError(f"{path}: file does not exist") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML ({exc})") from exc
    if not isinstance(raw, dict):
        raise ConfigError(f"{path}: top level must be a mapping of sections, got {type(raw).__name__}")
    try:
        return Params.model_validate(raw)
    except ValidationError as exc:
        raise ConfigError(_format_validation(path, exc, raw)) from None


SPLIT_FIELDS = ("sequences", "train", "val", "test")  # data fields a per-sequence stage does not read


def save_resolved(out_dir: str | Path, sequence: str | None = None, **sections: BaseModel) -> Path:
    """Write the resolved config of a stage as ``<out_dir>/config.json`` (atomically).

    A per-sequence stage passes its ``sequence``: its ``data`` section then records that sequence
    instead of the split lists, which it does not read, so a change of split leaves its output
    byte-identical (DVC does not rerun it, and a fresh clone's store equals the kept one).
    """
    out = Path(out_dir) / "config.json"
    payload = {name: model.model_dump(mode="json") for name, model in sections.items()}
    if sequence is not None and "data" in payload:
        payload["data"] = {k: v for k, v in payload["data"].items() if k not in SPLIT_FIELDS} | {"sequence": sequence}
    return write_text_atomic(out, json.dumps(payload, indent=2, sort_keys=True) + "\n")


def cli_errors(fn: F) -> F:
    """Turn radseg's own errors into a one-paragraph message and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            out = fn(*args, **kwargs)
        except RadsegError as exc:
            err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            sys.exit(2)
        log_resources(Path(inspect.getfile(fn)).stem, time.perf_counter() - t0, time.process_time() - c0)
        return out

    return wrapper  # type: ignore[return-value]


def log_resources(name: str, wall_s: float, cpu_s: float) -> None:
    """One stderr line per finished stage: wall and CPU seconds, peak memory (this process, and its workers).

    ``bench/timed_repro.py`` collects these lines from a ``dvc repro`` into the time-per-stage table.
    """
    self_ = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = cpu_s + kids.ru_utime + kids.ru_stime
    print(f"radseg-resources {name}: wall {wall_s:.1f} s, cpu {cpu:.1f} s, peak_rss {self_.ru_maxrss / 1024:.0f} MB,"
          f" workers_peak_rss {kids.ru_maxrss / 1024:.0f} MB", file=sys.stderr, flush=True)
