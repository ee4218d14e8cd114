"""Command-line interface: load, call one library function, render, set the exit code.

Exit codes: 0 every file certified, 1 a finding of severity error, 2 usage
error (bad option, missing file, nothing matched), 3 internal error.
"""

from __future__ import annotations

import io
import os
import sys
from dataclasses import replace
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console

from hetform import __version__
from hetform.batch import check_sources, gather_sources
from hetform.check import (
    STATUS_CERTIFIED,
    FileReport,
    gains_path,
)
from hetform.config import ConfigError, find_config, load_config
from hetform.errors import HetformError, UsageError
from hetform.formats import (
    ALL_RULES,
    failing,
    render_github,
    render_junit,
    render_rules,
    render_sarif,
    render_schema,
)
from hetform.generate import grow
from hetform.report import (
    gains_markdown,
    render_gains_json,
    render_gains_text,
    render_json,
    render_text,
)
from hetform.writespec import formation_yaml, write_spec, write_text_atomic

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


class CheckFormat(str, Enum):
    text = "text"
    json = "json"
    github = "github"
    sarif = "sarif"
    junit = "junit"


def _read_stdin() -> bytes:
    """Standard input as bytes (decoded later exactly as a file is)."""
    stream = getattr(sys.stdin, "buffer", None)
    return stream.read() if stream is not None else sys.stdin.read().encode("utf-8")


def _plain_text(reports: list[FileReport], details: bool) -> str:
    buf = io.StringIO()
    con = Console(file=buf, highlight=False, soft_wrap=True, width=100, color_system=None)
    render_text(reports, con, details=details)
    return buf.getvalue()


@app.command()
def check(
    paths: list[Path] = typer.Argument(
        ...,
        help="Spec files, directories (searched for *.yaml, *.yml), globs (quoted, ** recurses) "
        "or - for standard input.",
    ),
    fmt: CheckFormat | None = typer.Option(
        None,
        "--format",
        "-f",
        help="Output format [default: github when GITHUB_ACTIONS=true, else text].",
        show_default=False,
    ),
    brief: bool = typer.Option(False, "--brief", "-b", help="Only verdict lines and findings."),
    output: Path | None = typer.Option(
        None, "--output", "-o", help="Write the report to this file (atomically), not stdout."
    ),
    strict: bool = typer.Option(False, "--strict", help="Warnings fail too (exit 1)."),
    allow_empty: bool = typer.Option(
        False, "--allow-empty", help="No spec file matched: exit 0 instead of 2."
    ),
    stdin_filename: str = typer.Option(
        "<stdin>", "--stdin-filename", help="The path reported for the spec read from -."
    ),
    config_file: Path | None = typer.Option(
        None,
        "--config",
        help="Severities and ignores from this TOML file [default: .hetform.toml or "
        "pyproject.toml [tool.hetform], searched from the current folder upwards].",
        show_default=False,
    ),
    jobs: int = typer.Option(
        1, "--jobs", "-j", min=0, help="Check files in N processes (0: one per CPU)."
    ),
) -> None:
    """Validate specs; verdicts on rigidity, persistence, leaders, realizations and merge order."""
    if fmt is None:
        fmt = CheckFormat.github if os.environ.get("GITHUB_ACTIONS") == "true" else CheckFormat.text
    try:
        config = (
            load_config(config_file, ALL_RULES)
            if config_file is not None
            else find_config(Path.cwd(), ALL_RULES)
        )
        config = replace(config, known=frozenset(ALL_RULES))  # inline ignore ids are checked
    except ConfigError as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_USAGE) from None
    try:
        sources = gather_sources(paths)
        if not sources and not allow_empty:
            raise UsageError("no spec files matched (looked for *.yaml and *.yml)")
        reports = check_sources(
            sources, config, jobs or os.cpu_count() or 1, stdin_filename, _read_stdin
        )
    except UsageError as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_USAGE) from None
    if not sources:
        Console(stderr=True, soft_wrap=True).print(
            "hetform: no spec files matched (looked for *.yaml and *.yml); --allow-empty",
            highlight=False,
            markup=False,
        )
    if fmt is CheckFormat.json:
        text = render_json(reports)
    elif fmt is CheckFormat.github:
        text = render_github(reports)
    elif fmt is CheckFormat.sarif:
        text = render_sarif(reports)
    elif fmt is CheckFormat.junit:
        text = render_junit(reports, strict=strict)
    elif output is not None:
        text = _plain_text(reports, not brief)
    else:
        text = ""
        render_text(reports, _console(), details=not brief)
    if output is not None:
        try:
            write_text_atomic(text, output)
        except OSError as exc:
            _err(f"{output}: cannot write: {exc.strerror or exc}")
            raise typer.Exit(EXIT_USAGE) from None
    elif text:
        sys.stdout.write(text)
    bad = any(failing(r, strict=strict) for r in reports)
    raise typer.Exit(EXIT_FINDINGS if bad else EXIT_OK)


@app.command()
def rules() -> None:
    """List every rule id hetform reports, with its one-line description."""
    sys.stdout.write(render_rules())


@app.command()
def schema() -> None:
    """Print the JSON Schema (draft 2020-12) of spec format 1, for editors and CI."""
    sys.stdout.write(render_schema())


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


@app.command()
def generate(
    agents: int = typer.Option(..., "--agents", "-n", min=2, help="Number of agents."),
    seed: int = typer.Option(0, "--seed", help="Random seed (same seed, same file)."),
    interconnection_share: float = typer.Option(
        0.3,
        "--interconnection-share",
        min=0.0,
        max=1.0,
        help="Probability that an agent joins by interconnection (C2) rather than unilaterally.",
    ),
    bearing_share: float = typer.Option(
        0.5, "--bearing-share", min=0.0, max=1.0, help="Probability that an agent senses bearing."
    ),
    gain: float = typer.Option(1.0, "--gain", min=0.0, help="Gain on every edge."),
    out: Path = typer.Option(..., "--output", "-o", help="The spec file to write."),
) -> None:
    """Write a random minimally persistent formation grown by the paper's merge cases."""
    f = grow(
        agents,
        seed=seed,
        interconnection_share=interconnection_share,
        bearing_share=bearing_share,
        gains=gain,
    )
    note = (
        f"generated by hetform {__version__}: hetform generate --agents {agents} --seed {seed} "
        f"--interconnection-share {interconnection_share:g} --bearing-share "
        f"{bearing_share:g} --gain {gain:g}"
    )
    try:
        write_text_atomic(formation_yaml(f, comment=note), out)
    except OSError as exc:
        _err(f"{out}: cannot write: {exc.strerror or exc}")
        raise typer.Exit(EXIT_USAGE) from None
    typer.echo(f"{out}: {f.n} agents, {f.m} edges, {len(f.merge or ())} merge steps")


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
