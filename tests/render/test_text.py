"""The text renderers' module keeps the names it had before the Markdown reports and the
shared cells moved out (:mod:`hetform.render.markdown`, :mod:`hetform.render.cells`)."""

from __future__ import annotations

from hetform.render import cells, markdown, text


def test_text_reexports_the_markdown_reports_and_the_shared_cells():
    for name in ("gains_markdown", "robustness_markdown"):
        assert getattr(text, name) is getattr(markdown, name), name
    for name in (
        "finding_line",
        "gains_rows",
        "GAINS_COLUMNS",
        "ROBUST_LIST_LIMIT",
        "robustness_summary",
    ):
        assert getattr(text, name) is getattr(cells, name), name
