"""How long the enumerations of human-readable reports are: capped (the default) or complete.

The text and Markdown reports cap long lists (``#1, #2, ... and 116 more (all in --format
json)``, the first 64 safe assignments, 8 lines per moving formation); the JSON documents
always hold every item in their data.  ``hetform ... --verbose`` lifts the caps for one
command: it runs the command inside :func:`full_lists`, and every place that caps a list asks
:func:`list_limit` for its limit.  Finding messages are written when the analysis runs, so
the analyses read the setting too (this module is below them); a task run by an executor
gets it with its arguments and runs inside :func:`full_lists` (e.g. ``batch._check_task``).

The setting is a :class:`contextvars.ContextVar`: a library caller may use ``with
full_lists(): ...`` as well, and it never leaks out of the ``with`` block.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

_FULL_LISTS: ContextVar[bool] = ContextVar("hetform_full_lists", default=False)


def full_lists_on() -> bool:
    """Whether lists are shown complete (inside :func:`full_lists`)."""
    return _FULL_LISTS.get()


@contextmanager
def full_lists(on: bool = True) -> Iterator[None]:
    """Inside the block every capped list is complete (``on=False``: capped, the default)."""
    token = _FULL_LISTS.set(on)
    try:
        yield
    finally:
        _FULL_LISTS.reset(token)


def list_limit(limit: int) -> int:
    """``limit``, or no limit (``sys.maxsize``) inside :func:`full_lists`: use it both to
    slice (``items[:list_limit(N)]``) and to ask whether items were left out."""
    return sys.maxsize if _FULL_LISTS.get() else limit
