"""`hetform advise`: registered on :data:`hetform.cli.commands.app` (imported by :mod:`hetform.cli`)."""

from __future__ import annotations

from hetform.cli.commands import app  # noqa: F401  (the command registers itself on it)
