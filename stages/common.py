"""What every stage shares: loading and validating params, error handling, resolved configs."""

from __future__ import annotations

import functools
import json
import logging
import sys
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


def save_resolved(out_dir: str | Path, **sections: BaseModel) -> Path:
    """Write the resolved config of a stage as ``<out_dir>/config.json`` (atomically)."""
    out = Path(out_dir) / "config.json"
    payload = {name: model.model_dump(mode="json") for name, model in sections.items()}
    return write_text_atomic(out, json.dumps(payload, indent=2, sort_keys=True) + "\n")


def cli_errors(fn: F) -> F:
    """Turn radseg's own errors into a one-paragraph message and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except RadsegError as exc:
            err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False, soft_wrap=True)
            sys.exit(2)

    return wrapper  # type: ignore[return-value]
