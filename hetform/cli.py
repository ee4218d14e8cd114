"""Command-line interface: load, call one library function, render, set the exit code.

Exit codes: 0 every file certified, 1 a finding of severity error, 2 usage
error (bad option, missing file, nothing matched), 3 internal error.
"""

from __future__ import annotations

import glob
import io
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from enum import Enum
from pathlib import Path

import typer
from rich.console import Console

from hetform import __version__, _yaml
from hetform.check import (
    STATUS_CERTIFIED,
    STATUS_ERROR,
    FileReport,
    check_text,
    gains_path,
)
from hetform.config import Config, ConfigError, apply_config, find_config, load_config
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


class CheckFormat(str, Enum):
    text = "text"
    json = "json"
    github = "github"
    sarif = "sarif"
    junit = "junit"


_GLOB_CHARS = "*?["
_SPEC_SUFFIXES = (".yaml", ".yml")


def expand_globs(paths: list[Path]) -> list[Path]:
    """Paths with ``*``, ``?`` or ``[`` that name no file expanded by :func:`glob.glob`
    (recursive ``**``; sorted; files kept only when ``*.yaml`` / ``*.yml``), duplicates dropped."""
    out: list[Path] = []
    seen: set[str] = set()
    for p in paths:
        s = str(p)
        if s != "-" and not p.exists() and any(c in s for c in _GLOB_CHARS):
            found = [
                Path(m)
                for m in sorted(glob.glob(s, recursive=True))
                if os.path.isdir(m) or m.endswith(_SPEC_SUFFIXES)
            ]
        else:
            found = [p]
        for q in found:
            key = "-" if str(q) == "-" else os.path.normpath(os.path.abspath(q))
            if key not in seen:
                seen.add(key)
                out.append(q)
    return out


def _check_stdin(name: str, config: Config) -> FileReport:
    """Check the spec on standard input (bytes decoded as :func:`hetform.spec.load_spec` does)."""
    stream = getattr(sys.stdin, "buffer", None)
    data = stream.read() if stream is not None else sys.stdin.read().encode("utf-8")
    return _check_bytes(data, name, config)


def _check_bytes(data: bytes, name: str, config: Config) -> FileReport:
    """:func:`hetform.check.check_path` on bytes already read, then :func:`apply_config`."""
    text, problem = _yaml.decode(data)
    if text is None:
        return FileReport(
            path=name, status=STATUS_ERROR, findings=(problem,) if problem is not None else ()
        )
    return apply_config(check_text(text, name), text, config)


def _check_file(src: str, config: Config) -> FileReport | str:
    """One file's report, or the message of an OSError reading it (run in worker processes)."""
    try:
        data = Path(src).read_bytes()
    except OSError as exc:
        return f"{src}: cannot read: {exc.strerror or exc}"
    return _check_bytes(data, src, config)


def _check_files(files: list[str], config: Config, jobs: int) -> list[FileReport | str]:
    """:func:`_check_file` of every file, in input order; ``jobs`` > 1: in that many processes."""
    jobs = min(jobs, len(files))
    if jobs <= 1:
        return [_check_file(f, config) for f in files]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(_check_file, files, [config] * len(files)))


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
    except ConfigError as exc:
        _err(str(exc))
        raise typer.Exit(EXIT_USAGE) from None
    if jobs == 0:
        jobs = os.cpu_count() or 1
    sources: list[Path | None] = []  # None: standard input
    seen: set[str] = set()
    for p in expand_globs(paths):
        if str(p) == "-":
            if None in sources:
                _err("- (standard input) is given twice")
                raise typer.Exit(EXIT_USAGE)
            sources.append(None)
            continue
        if not p.exists():
            _err(f"{p}: no such file or directory")
            raise typer.Exit(EXIT_USAGE)
        try:
            found = collect_paths([p])
        except UsageError:  # a directory without specs
            found = []
        for q in found:
            key = os.path.normpath(os.path.abspath(q))
            if key not in seen:
                seen.add(key)
                sources.append(q)
    if not sources:
        if allow_empty:
            files_note = "no spec files matched (looked for *.yaml and *.yml); --allow-empty"
            Console(stderr=True, soft_wrap=True).print(
                f"hetform: {files_note}", highlight=False, markup=False
            )
        else:
            _err("no spec files matched (looked for *.yaml and *.yml)")
            raise typer.Exit(EXIT_USAGE)
    files = [str(src) for src in sources if src is not None]
    checked = iter(_check_files(files, config, jobs))
    reports: list[FileReport] = []
    for src in sources:
        rep = _check_stdin(stdin_filename, config) if src is None else next(checked)
        if isinstance(rep, str):
            _err(rep)
            raise typer.Exit(EXIT_USAGE)
        reports.append(rep)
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
