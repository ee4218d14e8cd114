"""What every command shares: exit codes, consoles, error lines, progress bars, loading a
spec or exiting 2 with its findings, and writing a result to a file (atomically) or stdout."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import typer
from rich.console import Console

from hetform.io.strict_yaml import read_limited
from hetform.io.writespec import write_text_atomic

#: Exit codes: 0 certified / done, 1 findings, 2 usage (bad input, unreadable or unwritable
#: file), 3 internal error.
EXIT_OK, EXIT_FINDINGS, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


def console() -> Console:
    """Standard output; at least 100 columns when it is not a terminal (CI logs, pipes)."""
    con = Console(highlight=False, soft_wrap=True)
    if not con.is_terminal:
        con = Console(highlight=False, soft_wrap=True, width=max(con.width, 100))
    return con


def err(msg: str) -> None:
    Console(stderr=True, soft_wrap=True).print(
        f"hetform: {msg}", style="red", highlight=False, markup=False
    )


def read_stdin() -> bytes | None:
    """Standard input as bytes (decoded later exactly as a file is); None when too large."""
    stream = getattr(sys.stdin, "buffer", None)
    if stream is None:
        stream = io.BytesIO(sys.stdin.read().encode("utf-8"))
    return read_limited(stream)


def dynamics_spec(spec: Path):  # type: ignore[no-untyped-def]
    """Load a spec for simulation: (formation, shape) or exit 2 with a clear message."""
    from hetform.dynamics import resolve_gains
    from hetform.geometry.shape import realize

    f = valid_formation(spec)
    missing = [f.edge_key(e) for e in f.edges if e.gain is None]
    if missing:
        more = f" and {len(missing) - 3} more" if len(missing) > 3 else ""
        err(
            f"{spec}: edge(s) {', '.join(missing[:3])}{more} have no gain; run `hetform gains "
            f"{spec} --write-spec OUT.yaml` to fill in certified gains, then use OUT.yaml"
        )
        raise typer.Exit(EXIT_USAGE)
    try:
        resolve_gains(f, None)
    except ValueError as exc:
        err(f"{spec}: {exc}")
        raise typer.Exit(EXIT_USAGE) from None
    shape = realize(f)
    if shape.positions is None:
        err(
            f"{spec}: the constraints have no realization, so there is no target shape to "
            "simulate towards; see `hetform check`"
        )
        raise typer.Exit(EXIT_USAGE)
    return f, shape


def progress(label: str):  # type: ignore[no-untyped-def]
    """A rich progress bar on stderr (only on a terminal) and its callback."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    con = Console(stderr=True)
    prog = Progress(
        TextColumn(label),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeRemainingColumn(),
        console=con,
        transient=True,
        disable=not con.is_terminal,
    )
    task = prog.add_task(label, total=1.0)

    def cb(done: float, total: float) -> None:
        prog.update(task, completed=done / total if total else 1.0)

    return prog, cb


def emit(text: str | None, output: Path | None, render) -> None:  # type: ignore[no-untyped-def]
    """Write ``text`` (or the rich rendering) to ``output`` atomically, or to stdout."""
    if text is None:
        if output is None:
            render(console())
            return
        buf = io.StringIO()
        render(Console(file=buf, highlight=False, soft_wrap=True, width=100, color_system=None))
        text = buf.getvalue()
    write_output(text, output)


def write_output(text: str, output: Path | None) -> None:
    """``text`` to ``output`` atomically (exit 2 naming the file when it cannot be written), or
    to standard output: the one place a command's result is written."""
    if output is None:
        if text:
            sys.stdout.write(text)
        return
    try:
        write_text_atomic(text, output)
    except OSError as exc:
        err(f"{output}: cannot write: {exc.strerror or exc}")
        raise typer.Exit(EXIT_USAGE) from None


def require_file(spec: Path) -> None:
    """Exit 2 naming ``spec`` unless it is an existing regular file."""
    if not spec.is_file():
        err(f"{spec}: no such file" if not spec.exists() else f"{spec}: not a file")
        raise typer.Exit(EXIT_USAGE)


def valid_formation(spec: Path, *, subject: bool = False):  # type: ignore[no-untyped-def]
    """Load a spec, or exit naming the file (and line:col of each finding).

    The one place an invalid spec is handled, with two documented outcomes: for the commands
    whose *subject* is the spec (``draw``; ``check`` and ``gains`` report findings in their
    own report), its findings are the result -- on stdout, exit 1; for the commands that take
    it as the *input* of a dynamic analysis (``simulate``, ``equilibria``, ``robustness``,
    ``subject=False``) an invalid spec is bad input -- findings on stderr, exit 2.
    """
    from hetform.io.spec import load_spec
    from hetform.render.text import print_findings

    require_file(spec)
    try:
        loaded = load_spec(spec)
    except OSError as exc:
        err(f"{spec}: cannot read: {exc.strerror or exc}")
        raise typer.Exit(EXIT_USAGE) from None
    if loaded.formation is None or not loaded.ok:
        stream = console() if subject else Console(stderr=True, soft_wrap=True)
        print_findings(stream, str(spec), loaded.findings)
        raise typer.Exit(EXIT_FINDINGS if subject else EXIT_USAGE)
    return loaded.formation


def picture_path(path: Path) -> None:
    """Exit 2 unless ``path`` has a picture suffix matplotlib writes (.png, .svg, .pdf)."""
    from hetform.render.draw import output_format

    try:
        output_format(path)
    except ValueError as exc:
        err(str(exc))
        raise typer.Exit(EXIT_USAGE) from None
