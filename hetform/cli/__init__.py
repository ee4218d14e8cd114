"""The command line: :mod:`~hetform.cli.common` (what every command shares) and
:mod:`~hetform.cli.commands` (the typer app; ``hetform = hetform.cli:main``)."""

from hetform.cli.commands import app, main

__all__ = ["app", "main"]
