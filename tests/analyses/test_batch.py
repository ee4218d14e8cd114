"""``file_groups``: how ``check`` of many files cuts them into tasks."""

from __future__ import annotations

import pytest

from hetform.analyses import batch
from hetform.analyses.batch import FILES_PER_TASK, TASKS_PER_WORKER, file_groups


@pytest.mark.parametrize("count", [0, 1, 7, 31, 32, 33, 100, 255, 256, 257, 1000, 4099])
@pytest.mark.parametrize("workers", [1, 2, 3, 8])
def test_groups_keep_every_file_once_in_order_and_balance_the_workers(count, workers):
    files = [f"dir/g-{i}.yaml" for i in range(count)]
    groups = file_groups(files, workers)
    assert [f for g in groups for f in g] == files
    sizes = [len(g) for g in groups]
    assert all(1 <= s <= FILES_PER_TASK for s in sizes)
    assert all(s == sizes[0] for s in sizes[:-1])  # only the last one may be short
    if count >= TASKS_PER_WORKER * workers:
        assert len(groups) >= TASKS_PER_WORKER * workers or sizes[0] == 1
    else:  # too few files to group: one task each
        assert sizes == [1] * count
    if count >= FILES_PER_TASK * TASKS_PER_WORKER * workers:  # enough: full groups
        assert sizes[0] == FILES_PER_TASK


def test_grouping_changes_no_report(monkeypatch, tmp_path):
    """The reports of a folder are the same checked one file per task or four per task."""
    from hetform.analyses.batch import check_sources, gather_sources
    from hetform.analyses.config import Config
    from hetform.analyses.generate import grow
    from hetform.core.executors import Executor
    from hetform.io.writespec import formation_yaml
    from hetform.render.json import render_json

    for i in range(8):
        f = grow(5 + i, seed=i, interconnection_share=0.3, bearing_share=0.5, gains=1.0)
        (tmp_path / f"g-{i}.yaml").write_text(formation_yaml(f), encoding="utf-8")
    (tmp_path / "broken.yaml").write_text("hetform: 1\nagents: [\n", encoding="utf-8")
    sources = gather_sources([tmp_path])
    seen: list[int] = []

    class Counting(Executor):
        workers = 2

        def map(self, fn, items, shared=None):  # type: ignore[no-untyped-def]
            items = list(items)
            seen.append(len(items))
            return super().map(fn, items, shared)

    def run() -> str:
        return render_json(check_sources(sources, Config(), Counting(), "-", lambda: b""))

    one_each = run()
    monkeypatch.setattr(batch, "TASKS_PER_WORKER", 1)
    grouped = run()
    assert seen == [9, 3]  # 9 files: one per task, then 4 + 4 + 1
    assert grouped == one_each
    assert one_each.count('"path"') >= 9
