"""Command-line interface: load, call one library function, render, set the exit code.

Exit codes: 0 every file certified, 1 a finding of severity error, 2 usage
error (bad option, missing file, nothing matched), 3 internal error.
"""

from __future__ import annotations

import sys
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console

from hetform import __version__
from hetform.check import STATUS_CERTIFIED, FileReport, check_path
from hetform.errors import UsageError
from hetform.report import render_json, render_text

EXIT_OK, EXIT_FINDINGS, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Design and certification of formations with heterogeneous (distance / bearing) sensing.",
)


class Format(str, Enum):
    text = "text"
    json = "json"


def _version(value: bool) -> None:
    if value:
        typer.echo(f"hetform {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """hetform reads YAML formation specs and answers with evidence."""


def collect_paths(paths: list[Path]) -> list[Path]:
    """Files named, and ``*.yaml`` / ``*.yml`` below directories (sorted); UsageError if none."""
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(q for q in p.rglob("*") if q.suffix in (".yaml", ".yml") and q.is_file())
            out.extend(found)
        elif p.exists():
            out.append(p)
        else:
            raise UsageError(f"{p}: no such file or directory")
    if not out:
        raise UsageError("no spec files matched (looked for *.yaml and *.yml)")
    return out


def _err(msg: str) -> None:
    Console(stderr=True).print(f"hetform: {msg}", style="red", highlight=False, markup=False)


@app.command()
def check(
    paths: list[Path] = typer.Argument(..., help="Spec files or directories (searched for *.yaml, *.yml)."),
    fmt: Format = typer.Option(Format.text, "--format", "-f", help="Output format."),
    brief: bool = typer.Option(False, "--brief", "-b", help="Only verdict lines and findings."),
) -> None:
    """Validate specs; verdicts on rigidity, persistence, leaders, realizations and merge order."""
    try:
        files = collect_paths(paths)
    except UsageError as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_USAGE) from None
    reports: list[FileReport] = []
    for p in files:
        try:
            reports.append(check_path(p))
        except OSError as exc:
            _err(f"{p}: cannot read: {exc.strerror or exc}")
            raise typer.Exit(EXIT_USAGE) from None
    if fmt is Format.json:
        sys.stdout.write(render_json(reports))
    else:
        render_text(reports, Console(highlight=False, soft_wrap=True), details=not brief)
    bad = any(r.status != STATUS_CERTIFIED for r in reports)
    raise typer.Exit(EXIT_FINDINGS if bad else EXIT_OK)


def main() -> None:
    """Console-script entry point: never lets a traceback reach the user."""
    try:
        rc = app(standalone_mode=False)
    except typer.Exit as exc:  # normal termination with a code
        sys.exit(exc.exit_code)
    except SystemExit:
        raise
    except Exception as exc:  # noqa: BLE001 - last line of defence
        import click

        if isinstance(exc, click.exceptions.UsageError):
            exc.show()
            sys.exit(EXIT_USAGE)
        if isinstance(exc, click.exceptions.Abort):
            sys.exit(EXIT_USAGE)
        if isinstance(exc, click.ClickException):
            exc.show()
            sys.exit(EXIT_USAGE)
        _err(f"internal error: {type(exc).__name__}: {exc} (please report this)")
        sys.exit(EXIT_INTERNAL)
    sys.exit(rc if isinstance(rc, int) else EXIT_OK)
