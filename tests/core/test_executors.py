"""hetform.core.executors: the names of executors, ``chunks``, and ``map`` (order, each task
once, the shared argument, the window of tasks in flight, one BLAS thread, errors, Dask
missing) on the serial and the process executors.  The Dask executors against real clusters:
tests/integration/test_executors_dask.py."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

from hetform.core import executors as E
from hetform.core.errors import UsageError
from hetform.core.executors import (
    FORMS,
    INSTALL_HINT,
    SERIAL,
    WINDOW_PER_WORKER,
    Executor,
    ExecutorSpec,
    ProcessExecutor,
    chunks,
    import_distributed,
    open_executor,
    parse_executor,
)

ROOT = Path(__file__).resolve().parents[2]
LOCAL = ("serial", "processes:2")


# ------------------------------------------------------------------ parse_executor
@pytest.mark.parametrize(
    "text, spec",
    [
        ("serial", ExecutorSpec("serial", None, None)),
        ("  serial\n", ExecutorSpec("serial", None, None)),
        ("processes", ExecutorSpec("processes", None, None)),
        ("processes:1", ExecutorSpec("processes", 1, None)),
        ("processes:12", ExecutorSpec("processes", 12, None)),
        ("dask-local", ExecutorSpec("dask-local", None, None)),
        ("dask-local:3", ExecutorSpec("dask-local", 3, None)),
        ("dask://10.0.0.5:8786", ExecutorSpec("dask", None, "10.0.0.5:8786")),
        (
            "dask://scheduler.example-1.org:1",
            ExecutorSpec("dask", None, "scheduler.example-1.org:1"),
        ),
        ("dask://localhost:65535", ExecutorSpec("dask", None, "localhost:65535")),
        ("dask://[::1]:8786", ExecutorSpec("dask", None, "[::1]:8786")),
    ],
)
def test_parse_executor_accepts(text, spec):
    got = parse_executor(text)
    assert got == spec
    assert type(got) is ExecutorSpec
    assert parse_executor(str(got)) == got  # str() writes a name parse_executor reads back
    assert got.serial == (spec.kind == "serial")


def test_executor_names_print_as_written():
    assert str(parse_executor("serial")) == "serial"
    assert str(parse_executor("processes")) == "processes"
    assert str(parse_executor("processes:4")) == "processes:4"
    assert str(parse_executor("dask-local:2")) == "dask-local:2"
    assert str(parse_executor("dask://10.0.0.5:8786")) == "dask://10.0.0.5:8786"
    assert parse_executor("serial") is SERIAL


UNKNOWN = [
    "",
    "threads",
    "Serial",
    "processes:",
    "processes:-1",
    "processes:2.5",
    "processes=2",
    "process:2",
    "dask",
    "dask-local:x",
    "local",
]


@pytest.mark.parametrize("text", UNKNOWN)
def test_parse_executor_rejects_unknown_names_saying_what_to_write(text):
    with pytest.raises(UsageError) as exc:
        parse_executor(text)
    msg = str(exc.value)
    assert msg == f"--executor {text!r}: unknown executor; write {FORMS}"
    assert FORMS == "serial, processes[:N], dask://HOST:PORT or dask-local[:N]"


@pytest.mark.parametrize(
    "text",
    [
        "dask://10.0.0.5",
        "dask://:8786",
        "dask://host:port",
        "tcp://10.0.0.5:8786",
        "dask://h:123456",
    ],
)
def test_parse_executor_rejects_bad_addresses_with_an_example(text):
    with pytest.raises(UsageError) as exc:
        parse_executor(text)
    assert str(exc.value) == (
        f"--executor {text!r}: unknown executor; write the scheduler as dask://HOST:PORT, "
        "e.g. dask://10.0.0.5:8786"
    )


@pytest.mark.parametrize("text", ["dask://localhost:0", "dask://localhost:65536", "dask://h:99999"])
def test_parse_executor_port_range(text):
    with pytest.raises(UsageError, match="the port must be 1 to 65535") as exc:
        parse_executor(text)
    assert str(exc.value).startswith(f"--executor {text!r}: ")


@pytest.mark.parametrize("text", ["processes:0", "dask-local:0", "processes:00"])
def test_parse_executor_rejects_zero_workers(text):
    with pytest.raises(UsageError) as exc:
        parse_executor(text)
    assert str(exc.value) == f"--executor {text!r}: the number of workers must be at least 1"


def test_parse_executor_names_the_source():
    source = "pyproject.toml: key `tool.hetform.executor`"
    with pytest.raises(UsageError) as exc:
        parse_executor("threads", source=source)
    assert str(exc.value).startswith(f"{source} 'threads': unknown executor; write serial,")


def test_parse_executor_does_not_need_dask(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    assert parse_executor("dask-local:2") == ExecutorSpec("dask-local", 2)
    assert parse_executor("dask://h:1") == ExecutorSpec("dask", None, "h:1")


# ------------------------------------------------------------------ chunks
@pytest.mark.parametrize(
    "total, size, want",
    [
        (10, 3, [(0, 3), (3, 6), (6, 9), (9, 10)]),
        (6, 3, [(0, 3), (3, 6)]),
        (3, 10, [(0, 3)]),
        (1, 1, [(0, 1)]),
        (0, 4, []),
        (256, 256, [(0, 256)]),
    ],
)
def test_chunks(total, size, want):
    assert chunks(total, size) == want


@pytest.mark.parametrize("size", [0, -3])
def test_chunks_of_a_size_below_one_still_cover_the_range(size):
    from hetform.analyses.robustness import robustness
    from hetform.io.spec import load_spec

    got = chunks(3, size)
    covered = [i for a, b in got for i in range(a, b)]
    f = load_spec(ROOT / "specs" / "six-agents.yaml").formation
    try:
        search = robustness(f, chunk=size).assignments
    except (UsageError, ValueError):  # refusing the chunk is as good as honouring it
        search = None
    assert covered == [0, 1, 2]
    assert search is None or (search.evaluated == search.total == 64 and search.exhaustive)


@pytest.mark.parametrize("total, size", [(1 << 12, 256), (1000, 7), (17, 16), (5, 1)])
def test_chunks_cover_the_range_once_in_order(total, size):
    got = chunks(total, size)
    assert [i for a, b in got for i in range(a, b)] == list(range(total))
    assert all(b - a == size for a, b in got[:-1]) and 0 < got[-1][1] - got[-1][0] <= size


# ------------------------------------------------------------------ open_executor
def test_open_executor_kinds_and_workers():
    with open_executor(None) as ex:
        assert type(ex) is Executor and ex.spec == SERIAL and ex.workers == 1
    with open_executor("serial") as ex:
        assert type(ex) is Executor and ex.workers == 1
    with open_executor("processes:3") as ex:
        assert isinstance(ex, ProcessExecutor)
        assert ex.spec == ExecutorSpec("processes", 3) and ex.workers == 3
    with open_executor(ExecutorSpec("processes")) as ex:
        assert ex.workers == len(os.sched_getaffinity(0))
    with pytest.raises(UsageError, match="unknown executor"):
        open_executor("threads")


# ------------------------------------------------------------------ map: tasks
def _square_logged(shared: dict, item: int) -> tuple[int, str, float, int]:
    """Item 0 takes longest, so that later items finish first on two workers; every call is
    logged (one line per call, appended) to count how often each item ran."""
    time.sleep(0.4 if item == 0 else 0.01 * (item % 3))
    with open(shared["log"], "a", encoding="utf-8") as fh:
        fh.write(f"{item}\n")
    return item * item, shared["tag"], time.monotonic(), os.getpid()


def _with_shared(shared: object, item: int) -> tuple[object, int]:
    if isinstance(shared, np.ndarray):
        return float(shared.sum()), item
    return shared, item


def _tiny(shared: None, item: int) -> int:
    time.sleep(0.002)
    return -item


def _blas_threads(shared: None, item: int) -> tuple[int, list[int]]:
    return item, sorted(
        {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}
    )


def _fail_at_three(shared: None, item: int) -> int:
    if item == 3:
        raise ValueError(f"boom {item}")
    return item


@pytest.mark.parametrize("name", LOCAL)
def test_map_keeps_item_order_and_runs_each_item_once(name, tmp_path):
    log = tmp_path / "calls.log"
    items = list(range(20))
    with open_executor(name) as ex:
        out = list(ex.map(_square_logged, items, shared={"log": str(log), "tag": "t"}))
    assert [o[0] for o in out] == [i * i for i in items]
    assert all(o[1] == "t" for o in out)
    calls = [int(x) for x in log.read_text().split()]
    assert sorted(calls) == items  # every item ran, and exactly once
    pids = {o[3] for o in out}
    ends = [o[2] for o in out]
    if name == "serial":
        assert pids == {os.getpid()}
        assert ends == sorted(ends) and calls == items
    else:
        assert len(pids) == 2 and os.getpid() not in pids
        # the results came back in item order although they did not finish in it
        assert min(ends[1:]) < ends[0] and calls != items


@pytest.mark.parametrize("name", LOCAL)
def test_map_delivers_the_shared_argument_to_every_task(name):
    big = np.arange(10_000, dtype=float)
    with open_executor(name) as ex:
        assert list(ex.map(_with_shared, range(6), shared={"a": 1})) == [
            ({"a": 1}, i) for i in range(6)
        ]
        # a second map on the same executor gets its own shared argument
        assert list(ex.map(_with_shared, range(6), shared=("b", 2))) == [
            (("b", 2), i) for i in range(6)
        ]
        assert list(ex.map(_with_shared, range(3))) == [(None, 0), (None, 1), (None, 2)]
        assert list(ex.map(_with_shared, [7], shared=big)) == [(float(big.sum()), 7)]
        assert list(ex.map(_with_shared, [], shared=1)) == []


@pytest.mark.parametrize("name", LOCAL)
def test_map_window_bounds_the_items_taken_ahead(name):
    pulled = 0

    def items():
        nonlocal pulled
        for i in range(60):
            pulled += 1
            yield i

    with open_executor(name) as ex:
        window = WINDOW_PER_WORKER * ex.workers
        seen: list[int] = []
        got = []
        for r in ex.map(_tiny, items()):
            seen.append(pulled)
            got.append(r)
    assert got == [-i for i in range(60)]
    assert pulled == 60
    # before the k-th result is given, at most window + 1 + k items have been taken
    assert all(p <= window + 1 + k for k, p in enumerate(seen)), seen
    if name == "serial":
        assert seen == [k + 1 for k in range(60)]  # one item at a time
    else:
        assert window == 2 * WINDOW_PER_WORKER
        assert seen[0] > ex.workers  # both workers were kept busy before the first result


@pytest.mark.parametrize("name", LOCAL)
def test_every_task_runs_with_one_blas_thread(name):
    if not any(lib["user_api"] == "blas" for lib in threadpool_info()):
        pytest.skip("no BLAS found by threadpoolctl")
    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads(None, -1)[1]
        with open_executor(name) as ex:
            out = list(ex.map(_blas_threads, range(8)))
        after = _blas_threads(None, -1)[1]
    assert before == [2]  # the caller's setting: the test can tell one thread from two
    assert out == [(i, [1]) for i in range(8)]
    assert after == before  # given back


@pytest.mark.parametrize("name", LOCAL)
def test_map_raises_the_task_error(name):
    got = []
    with open_executor(name) as ex:
        with pytest.raises(ValueError, match="boom 3"):
            for r in ex.map(_fail_at_three, range(10)):
                got.append(r)
    assert got == [0, 1, 2]


# ------------------------------------------------------------------ Dask missing
@pytest.mark.parametrize("name", ["dask-local:1", "dask-local", "dask://127.0.0.1:8786"])
def test_missing_dask_says_how_to_install_it(monkeypatch, name):
    monkeypatch.setitem(sys.modules, "distributed", None)  # `import distributed` fails
    spec = parse_executor(name)
    want = (
        f"--executor {spec} needs Dask's distributed scheduler, which is not installed; "
        f"install it with `{INSTALL_HINT}` (or use --executor processes)"
    )
    with pytest.raises(UsageError) as exc:
        import_distributed(spec)
    assert str(exc.value) == want
    with pytest.raises(UsageError) as exc:
        open_executor(name)
    assert str(exc.value) == want
    assert INSTALL_HINT == "pip install 'hetform[distributed]'"


def test_missing_dask_through_import_hook(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_dask(name, *args, **kwargs):
        if name == "distributed" or name.startswith("distributed."):
            raise ModuleNotFoundError(f"No module named {name!r}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    with pytest.raises(UsageError, match=r"install it with `pip install 'hetform\[distributed\]'`"):
        open_executor("dask-local:1")


def test_serial_and_processes_do_not_import_dask():
    code = (
        "import sys\n"
        "from hetform.core.executors import open_executor\n"
        "from hetform.cli import app\n"
        "from tests.core.test_executors import _tiny\n"
        "for name in ('serial', 'processes:1'):\n"
        "    with open_executor(name) as ex:\n"
        "        assert list(ex.map(_tiny, range(3))) == [0, -1, -2]\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_connect_timeout_default():
    assert E.CONNECT_TIMEOUT == 10.0
