"""Shared test set-up."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _no_github_actions(monkeypatch: pytest.MonkeyPatch) -> None:
    """`hetform check` defaults to GitHub annotations under GITHUB_ACTIONS=true; tests that
    want another format say so, so the suite gives the same results inside a workflow."""
    monkeypatch.delenv("GITHUB_ACTIONS", raising=False)
