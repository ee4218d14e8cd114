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
from hetform.check import STATUS_CERTIFIED, FileReport, check_path, gains_path
from hetform.errors import HetformError, UsageError
from hetform.report import (
    gains_markdown,
    render_gains_json,
    render_gains_text,
    render_json,
    render_text,
)
from hetform.writespec import write_spec, write_text_atomic

EXIT_OK, EXIT_FINDINGS, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3

app = typer.Typer(
    add_completion=False,
    pretty_exceptions_enable=False,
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
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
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


def _console() -> Console:
    """Standard output; at least 100 columns when it is not a terminal (CI logs, pipes)."""
    con = Console(highlight=False, soft_wrap=True)
    if not con.is_terminal:
        con = Console(highlight=False, soft_wrap=True, width=max(con.width, 100))
    return con


def _err(msg: str) -> None:
    Console(stderr=True, soft_wrap=True).print(
        f"hetform: {msg}", style="red", highlight=False, markup=False
    )


@app.command()
def check(
    paths: list[Path] = typer.Argument(
        ..., help="Spec files or directories (searched for *.yaml, *.yml)."
    ),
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
        render_text(reports, _console(), details=not brief)
    bad = any(r.status != STATUS_CERTIFIED for r in reports)
    raise typer.Exit(EXIT_FINDINGS if bad else EXIT_OK)


@app.command()
def gains(
    spec: Path = typer.Argument(..., help="The spec file."),
    fmt: Format = typer.Option(Format.text, "--format", "-f", help="Output format."),
    report: Path | None = typer.Option(None, "--report", help="Write a Markdown stability report."),
    write: Path | None = typer.Option(
        None, "--write-spec", help="Write the spec with the gains filled in."
    ),
    overwrite: bool = typer.Option(
        False, "--overwrite", help="Allow --write-spec to replace the input."
    ),
    min_rate: float | None = typer.Option(
        None, "--min-rate", min=0.0, help="Required decay rate of every merged formation."
    ),
    gain_range: tuple[float, float] | None = typer.Option(
        None, "--gain-range", help="Gain search range LO HI."
    ),
    maximize: bool = typer.Option(
        False, "--maximize-rate", help="Choose the free gains that maximise the final decay rate."
    ),
    per_edge: bool = typer.Option(
        False, "--per-edge", help="With --maximize-rate: one gain per edge, not per step."
    ),
) -> None:
    """Per merge step: exact minimal gain, the paper's bound, gains to use, certificates, margins."""
    if gain_range is not None and not (0 < gain_range[0] < gain_range[1]):
        _err("--gain-range needs 0 < LO < HI")
        raise typer.Exit(EXIT_USAGE)
    if not spec.is_file():
        _err(f"{spec}: no such file" if not spec.exists() else f"{spec}: not a file")
        raise typer.Exit(EXIT_USAGE)
    try:
        g = gains_path(
            spec,
            gain_range=gain_range,
            min_rate=min_rate,
            maximize_rate=maximize,
            per_edge=per_edge,
        )
    except OSError as exc:
        _err(f"{spec}: cannot read: {exc.strerror or exc}")
        raise typer.Exit(EXIT_USAGE) from None
    if fmt is Format.json:
        sys.stdout.write(render_gains_json([g]))
    else:
        render_gains_text([g], _console())
    try:
        if report is not None:
            write_text_atomic(gains_markdown(g), report)
        if write is not None and g.result is not None:
            write_spec(
                spec.read_text(encoding="utf-8-sig"),
                g.result.gains,
                write,
                source_path=spec,
                overwrite_input=overwrite,
            )
    except (HetformError, OSError) as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_USAGE) from None
    raise typer.Exit(EXIT_OK if g.status == STATUS_CERTIFIED else EXIT_FINDINGS)


def main() -> None:
    """Console-script entry point: never lets a traceback reach the user.

    typer/click handle usage errors themselves (exit 2) and ``typer.Exit``; any
    other exception is an internal error (exit 3), reported in one line.
    """
    try:
        app()
    except SystemExit:
        raise
    except Exception as exc:  # noqa: BLE001 - last line of defence
        _err(f"internal error: {type(exc).__name__}: {exc} (please report this)")
        sys.exit(EXIT_INTERNAL)
