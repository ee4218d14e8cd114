"""Exceptions and warnings of hetform.

One small hierarchy rooted at :class:`HetformError`.  Predicates never raise
when a property simply fails to hold: they return ``False`` or a result object
whose fields say why.  Exceptions are for input that cannot be analysed at all.
"""

from __future__ import annotations


class HetformError(Exception):
    """Root of every error hetform raises on purpose."""


class SpecError(HetformError, ValueError):
    """A spec file cannot be read or is invalid.

    Parameters
    ----------
    message : str
        What is wrong and what to write instead.
    path : str, optional
        The file the spec came from.
    line, column : int, optional
        1-based location of the offending YAML node.
    rule : str
        Stable rule id of the finding (see ``hetform.findings.RULES``).
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
        rule: str = "spec-invalid",
    ) -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.line = line
        self.column = column
        self.rule = rule

    def __str__(self) -> str:
        where = self.path or "<spec>"
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        return f"{where}: {self.message} [{self.rule}]"


class UsageError(HetformError):
    """The command line asks for something impossible (missing file, bad option)."""


class HetformWarning(UserWarning):
    """Base class of hetform's warnings."""


class AmbiguousRealizationWarning(HetformWarning):
    """The target shape is not determined by the spec alone."""
