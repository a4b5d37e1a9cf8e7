"""radseg report_ablation: the ablation table of the DVC experiments -> results/ablation.md (run after experiments).

Not a DVC stage: what it reads (``dvc exp show --json``: every experiment's params and headline
``results/metrics.json``) lies outside any stage's deps, and a stage's output must not change when a
sibling experiment finishes. Run it once the queue is done (``dvc queue start -j 2``, then
``dvc queue status``). Without DVC, outside a DVC repository, or with no experiments yet, the file
says that no experiments exist and gives the commands that run the paper's ablations.
``--exp-json`` reads a saved ``dvc exp show --json`` instead of running DVC.
"""

from __future__ import annotations

import json
import logging
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Annotated

import typer

from stages.common import cli_errors, setup_logging

log = logging.getLogger("radseg.report_ablation")


def dvc_command() -> list[str] | None:
    """How to run DVC here: the ``dvc`` on PATH, else this interpreter's ``dvc`` module, else None."""
    import importlib.util

    exe = shutil.which("dvc")
    if exe:
        return [exe]
    return [sys.executable, "-m", "dvc"] if importlib.util.find_spec("dvc") else None


def exp_show_json(repo: Path, timeout_s: float = 300.0) -> tuple[list | None, str]:
    """(parsed ``dvc exp show --json`` of ``repo``, "") or (None, why not)."""
    cmd = dvc_command()
    if cmd is None:
        return None, "DVC is not installed"
    try:
        r = subprocess.run([*cmd, "exp", "show", "--json"], cwd=repo, capture_output=True, text=True,
                           timeout=timeout_s)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return None, f"`dvc exp show --json` did not run ({exc})"
    if r.returncode != 0:
        msg = (r.stderr.strip().splitlines() or ["no message"])[-1]
        return None, f"`dvc exp show --json` exited {r.returncode}: {msg}"
    try:
        return json.loads(r.stdout), ""
    except json.JSONDecodeError as exc:
        return None, f"`dvc exp show --json` printed no JSON ({exc})"


@cli_errors
def main(
    out: Annotated[Path, typer.Option(help="the Markdown file to write")] = Path("results/ablation.md"),
    exp_json: Annotated[Path | None, typer.Option(
        help="a saved `dvc exp show --json` to read instead of running DVC")] = None,
    repo: Annotated[Path, typer.Option(help="the DVC repository whose experiments to show")] = Path("."),
) -> None:
    """Write the ablation table: every DVC experiment's changed params and headline figures against the baseline."""
    from pipeline.atomic import write_text_atomic
    from pipeline.errors import DataFormatError
    from pipeline.report.ablation import ablation_section, parse_exp_show
    from pipeline.report.document import to_markdown

    setup_logging()
    if exp_json is not None:
        try:
            entries, why = json.loads(exp_json.read_text()), ""
        except FileNotFoundError:
            raise DataFormatError(exp_json, "file does not exist") from None
        except json.JSONDecodeError as exc:
            raise DataFormatError(exp_json, f"is not valid JSON ({exc})") from None
    else:
        entries, why = exp_show_json(repo)
        if entries is None:
            log.warning("no experiments to show: %s", why)
    try:
        baseline, exps = parse_exp_show(entries) if entries is not None else (None, [])
        section = ablation_section(entries, why)
    except (ValueError, AttributeError, TypeError) as exc:
        raise DataFormatError(exp_json or Path("dvc exp show --json"), f"is not dvc exp show's JSON ({exc})") from None
    intro = ("The paper's ablations (README, \"Experiments, sweeps and ablations\") as DVC experiments, written by "
             "`python -m stages.report_ablation` from `dvc exp show --json`.")
    write_text_atomic(out, to_markdown("radseg ablations", intro, [section], out.parent))
    log.info("%s: %d experiment(s) against %s", out, len(exps), baseline.name if baseline else "no baseline")


if __name__ == "__main__":
    typer.run(main)
