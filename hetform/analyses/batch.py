"""Which spec files a command line names, and checking them (in parallel when asked).

Library side of ``hetform check``'s inputs: directories are searched for
``*.yaml`` / ``*.yml``, globs are expanded, ``-`` is standard input, every file is
checked with :func:`hetform.analyses.check.check_text` after decoding exactly as
:func:`hetform.io.spec.load_spec` does, and the configuration
(:func:`hetform.analyses.config.apply_config`) is applied.  Problems with the inputs
themselves (a path that names nothing) raise :class:`UsageError`; a file that exists
but cannot be read (no permission, a symbolic-link loop, a broken link) is reported
as a ``spec-unreadable`` finding and the other files are still checked.
"""

from __future__ import annotations

import errno
import glob
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from hetform.analyses.check import STATUS_ERROR, FileReport, check_text
from hetform.analyses.config import Config, apply_config
from hetform.core.errors import UsageError
from hetform.core.model import Finding
from hetform.io import strict_yaml as _yaml


def collect_paths(paths: list[Path]) -> list[Path]:
    """Files named, and ``*.yaml`` / ``*.yml`` below directories (sorted); UsageError if none."""
    out: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(
                q
                for q in p.rglob("*")
                if q.suffix in (".yaml", ".yml") and (q.is_file() or _dangling(q))
            )
            out.extend(found)
        elif p.exists() or _dangling(p):
            out.append(p)
        else:
            raise UsageError(f"{p}: no such file or directory")
    if not out:
        raise UsageError("no spec files matched (looked for *.yaml and *.yml)")
    return out


def _dangling(p: Path) -> bool:
    """True for a symbolic link that leads nowhere (broken, or a loop): a file that cannot be read."""
    return p.is_symlink() and not p.exists()


def unreadable_reason(path: str, exc: OSError) -> str:
    """Why ``path`` cannot be read, in words, with what to do about it."""
    if exc.errno == errno.ELOOP:
        return (
            "it is a symbolic-link loop (too many levels of symbolic links); point the link "
            "at a spec file or remove it"
        )
    if exc.errno == errno.ENOENT and os.path.islink(path):
        return (
            f"it is a broken symbolic link (to {os.readlink(path)!r}, which does not exist); "
            "point the link at a spec file or remove it"
        )
    if exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied; make the file readable (e.g. chmod a+r) or exclude it"
    return f"{exc.strerror or exc}"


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


def _check_bytes(data: bytes | None, name: str, config: Config) -> FileReport:
    """:func:`hetform.analyses.check.check_path` on bytes already read (None: too large), then
    :func:`apply_config`."""
    if data is None:
        return FileReport(path=name, status=STATUS_ERROR, findings=(_yaml.too_large(),))
    text, problem = _yaml.decode(data)
    if text is None:
        return FileReport(
            path=name, status=STATUS_ERROR, findings=(problem,) if problem is not None else ()
        )
    return apply_config(check_text(text, name), text, config)


def _check_file(src: str, config: Config) -> FileReport:
    """One file's report; an OSError reading it is a ``spec-unreadable`` finding (run in workers)."""
    try:
        with open(src, "rb") as fh:
            data = _yaml.read_limited(fh)
    except OSError as exc:
        finding = Finding(
            "spec-unreadable", "error", f"cannot read the file: {unreadable_reason(src, exc)}"
        )
        return FileReport(path=src, status=STATUS_ERROR, findings=(finding,))
    if data is None:
        return FileReport(path=src, status=STATUS_ERROR, findings=(_yaml.too_large(),))
    return _check_bytes(data, src, config)


def _check_files(files: list[str], config: Config, jobs: int) -> list[FileReport]:
    """:func:`_check_file` of every file, in input order; ``jobs`` > 1: in that many processes."""
    jobs = min(jobs, len(files))
    if jobs <= 1:
        return [_check_file(f, config) for f in files]
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(_check_file, files, [config] * len(files)))


def gather_sources(paths: list[Path]) -> list[Path | None]:
    """The spec files named by ``paths`` in order, without duplicates; None stands for ``-``.

    Raises UsageError for a path that does not exist or ``-`` given twice; a
    directory without specs contributes nothing.
    """
    sources: list[Path | None] = []
    seen: set[str] = set()
    for p in expand_globs(paths):
        if str(p) == "-":
            if None in sources:
                raise UsageError("- (standard input) is given twice")
            sources.append(None)
            continue
        if not p.exists() and not _dangling(p):
            raise UsageError(f"{p}: no such file or directory")
        try:
            found = collect_paths([p])
        except UsageError:  # a directory without specs
            found = []
        for q in found:
            key = os.path.normpath(os.path.abspath(q))
            if key not in seen:
                seen.add(key)
                sources.append(q)
    return sources


def check_sources(
    sources: list[Path | None],
    config: Config,
    jobs: int,
    stdin_name: str,
    read_stdin: Callable[[], bytes | None],
) -> list[FileReport]:
    """Reports of every source, in order (files in ``jobs`` processes)."""
    files = [str(src) for src in sources if src is not None]
    checked = iter(_check_files(files, config, jobs))
    reports: list[FileReport] = []
    for src in sources:
        rep = _check_bytes(read_stdin(), stdin_name, config) if src is None else next(checked)
        reports.append(rep)
    return reports
