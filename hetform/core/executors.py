"""Where independent tasks run: here, in local processes, or on a Dask cluster.

``hetform robustness``, ``simulate``, ``check`` and ``generate --count`` split their work
into independent tasks (assignments, runs, merge steps, files, specs).  An executor runs
them and gives the results back **in task order**, whatever order they finish in, so every
reduction (a count, a best value, a list) sees them in the same order and the output does
not depend on the executor or the number of workers.  A task never draws a random number
that is not derived from the run's seed and its own index.

Executors, by the text that names them (``--executor``, or ``executor = "..."`` in
``[tool.hetform]`` / ``.hetform.toml``):

``serial``
    In this process, one task after the other (the default).
``processes[:N]``
    ``N`` local processes (:class:`concurrent.futures.ProcessPoolExecutor`; default: one
    per CPU).
``dask://HOST:PORT``
    An existing Dask cluster (``dask scheduler`` and ``dask worker`` started by the user;
    every worker needs the same hetform installed).  A scheduler that does not answer
    within :data:`CONNECT_TIMEOUT` seconds is a usage error naming the address.
``dask-local[:N]``
    A ``distributed.LocalCluster`` of ``N`` single-threaded worker processes (default: one
    per CPU), started for the command and stopped after it.

Dask (``pip install 'hetform[distributed]'``) is imported only by the two ``dask``
executors.  Its scheduler re-runs the tasks of a worker that dies (up to its
``distributed.scheduler.allowed-failures``, 3 by default), so no result is lost and none
counted twice: a result is taken once, from the future of its task.

Every task runs with one BLAS thread (:func:`hetform.core.threads.one_blas_thread`) in
every executor, the serial one included: a multi-threaded BLAS sums in another order, and
the same task must give the same last bits wherever it runs (on workers with the same
CPU and libraries; a cluster of different machines may differ in the last bits).

At most :data:`WINDOW_PER_WORKER` tasks per worker are submitted ahead of the one whose
result is awaited: memory stays bounded however many tasks there are (``robustness
--exhaustive`` on 24 agents has 2^24 assignments in 2^16 tasks).
"""

from __future__ import annotations

import os
import re
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, TypeVar

from threadpoolctl import ThreadpoolController

from hetform.core.errors import HetformError, UsageError
from hetform.core.threads import BLAS_THREADS

T = TypeVar("T")
R = TypeVar("R")

#: Worker settings of the ``dask-local`` cluster hetform starts (a user's cluster keeps its
#: own), so that a task runs as fast as in a plain process (``processes``); measured on the
#: ``check`` of a 1,000-agent spec, 16 tasks: 49.7 s of task CPU with Dask's defaults,
#: 41.7 s in plain processes.
#:
#: * No ``MALLOC_TRIM_THRESHOLD_`` (Dask sets 65536 for the worker processes, to hand freed
#:   memory back to the system sooner).  Any value set disables glibc's sliding mmap
#:   threshold: every array of 128 KiB or more is then mapped and unmapped afresh, and its
#:   pages fault in again each time (3.2 million minor page faults in those tasks against
#:   0.16 million).  A value set in hetform's own environment still goes through.
#: * The statistical profiler, the event-loop tick and the memory monitor wake each worker's
#:   event loop about 160 times a second (every 10, 20 and 100 ms); with as many workers as
#:   cores every wake pre-empts a task (3,000-5,000 involuntary context switches per worker
#:   in 7 s of tasks; 300-500 with these settings).  Nobody sees the profiles (the local
#:   cluster has no dashboard) nor the tick warnings (its logs are silenced below ERROR); a
#:   one-second memory monitor still pauses and restarts a worker that outgrows its share.
LOCAL_WORKER_CONFIG: dict[str, Any] = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1000ms",
    "distributed.worker.memory.monitor-interval": "1000ms",
}

#: Seconds to wait for a Dask scheduler (``dask://HOST:PORT``) before giving up (exit 2).
CONNECT_TIMEOUT = 10.0
#: Tasks submitted per worker ahead of the result awaited (bounds memory and keeps every
#: worker busy while the oldest task finishes).
WINDOW_PER_WORKER = 4
#: How to install the optional Dask dependency (said when it is missing).
INSTALL_HINT = "pip install 'hetform[distributed]'"

KINDS = ("serial", "processes", "dask", "dask-local")
#: What to write, in error messages.
FORMS = "serial, processes[:N], dask://HOST:PORT or dask-local[:N]"


class ExecutorError(HetformError, RuntimeError):
    """The executor failed while the work ran (e.g. the cluster lost a task's workers)."""


@dataclass(frozen=True)
class ExecutorSpec:
    """A parsed executor name (:func:`parse_executor`).

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    workers : int or None
        ``N`` of ``processes:N`` / ``dask-local:N`` (None: one per CPU; 1 for serial).
    address : str or None
        ``HOST:PORT`` of ``dask://HOST:PORT``.
    """

    kind: str
    workers: int | None = None
    address: str | None = None

    def __str__(self) -> str:
        if self.kind == "dask":
            return f"dask://{self.address}"
        return self.kind + (f":{self.workers}" if self.workers is not None else "")

    @property
    def serial(self) -> bool:
        return self.kind == "serial"


SERIAL = ExecutorSpec("serial")

_WORKERS = re.compile(r"^(processes|dask-local)(?::(\d+))?$")
_ADDRESS = re.compile(r"^dask://([A-Za-z0-9._\-]+|\[[0-9A-Fa-f:.]+\]):(\d{1,5})$")


def parse_executor(text: str, *, source: str = "--executor") -> ExecutorSpec:
    """The executor named by ``text``; :class:`~hetform.core.errors.UsageError` naming
    ``source`` and saying what to write otherwise.

    Examples
    --------
    >>> parse_executor("processes:2")
    ExecutorSpec(kind='processes', workers=2, address=None)
    >>> str(parse_executor("dask://10.0.0.5:8786"))
    'dask://10.0.0.5:8786'
    """
    s = text.strip()
    if s == "serial":
        return SERIAL
    m = _WORKERS.match(s)
    if m:
        n = None if m.group(2) is None else int(m.group(2))
        if n is not None and n < 1:
            raise UsageError(f"{source} {text!r}: the number of workers must be at least 1")
        return ExecutorSpec(m.group(1), n)
    m = _ADDRESS.match(s)
    if m:
        port = int(m.group(2))
        if not 0 < port < 65536:
            raise UsageError(f"{source} {text!r}: the port must be 1 to 65535")
        return ExecutorSpec("dask", None, f"{m.group(1)}:{port}")
    if s.startswith("dask://") or s.startswith("tcp://"):
        hint = "write the scheduler as dask://HOST:PORT, e.g. dask://10.0.0.5:8786"
    else:
        hint = f"write {FORMS}"
    raise UsageError(f"{source} {text!r}: unknown executor; {hint}")


def _cpus() -> int:
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


# ------------------------------------------------------------------- the task wrapper
_CONTROLLER: list[ThreadpoolController] = []


def _call(fn: Callable[[Any, T], R], shared: Any, item: T) -> R:
    """``fn(shared, item)`` with :data:`~hetform.core.threads.BLAS_THREADS` BLAS threads.

    One ``ThreadpoolController`` per process, made at the first task after numpy's and
    scipy's BLAS are loaded (making one scans the loaded libraries: ~2 ms, per task otherwise).
    """
    if not _CONTROLLER:
        import scipy.linalg  # noqa: F401  (loads scipy's BLAS before the scan)

        _CONTROLLER.append(ThreadpoolController())
    with _CONTROLLER[0].limit(limits=BLAS_THREADS, user_api="blas"):
        return fn(shared, item)


_SHARED: dict[int, Any] = {}


def _init_shared(key: int, shared: Any) -> None:
    """ProcessPoolExecutor initializer: the shared argument, sent once per process."""
    _SHARED[key] = shared


def _call_shared(key: int, fn: Callable[[Any, T], R], item: T) -> R:
    return _call(fn, _SHARED[key], item)


# ------------------------------------------------------------------------ executors
class Executor:
    """Runs ``fn(shared, item)`` for every item; :meth:`map` yields the results in item order.

    ``fn`` must be a module-level function (it is pickled for processes and Dask workers),
    ``shared`` (sent once per worker, not once per task) and the items picklable.
    """

    spec: ExecutorSpec = SERIAL
    workers: int = 1

    def map(self, fn: Callable[[Any, T], R], items: Iterable[T], shared: Any = None) -> Iterator[R]:
        for item in items:
            yield _call(fn, shared, item)

    def close(self) -> None:
        """Stop what was started (processes, a local cluster); idempotent."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _in_order(
    submit: Callable[[T], Any], result: Callable[[Any], R], items: Iterable[T], window: int
) -> Iterator[R]:
    """Submit items at most ``window`` ahead of the oldest, yield results oldest first."""
    pending: deque[Any] = deque()
    it = iter(items)
    for item in it:
        pending.append(submit(item))
        if len(pending) >= window:
            break
    for item in it:
        yield result(pending.popleft())
        pending.append(submit(item))
    while pending:
        yield result(pending.popleft())


class ProcessExecutor(Executor):
    """``processes[:N]``: a :class:`~concurrent.futures.ProcessPoolExecutor` per :meth:`map`."""

    def __init__(self, spec: ExecutorSpec) -> None:
        self.spec = spec
        self.workers = spec.workers or _cpus()

    def map(self, fn: Callable[[Any, T], R], items: Iterable[T], shared: Any = None) -> Iterator[R]:
        key = id(shared)
        with ProcessPoolExecutor(
            max_workers=self.workers, initializer=_init_shared, initargs=(key, shared)
        ) as pool:

            def submit(item: T) -> Future[R]:
                return pool.submit(_call_shared, key, fn, item)

            yield from _in_order(
                submit, lambda f: f.result(), items, WINDOW_PER_WORKER * self.workers
            )


#: What every task needs, loaded by a fresh ``dask-local`` worker (spawned, not forked like
#: the ``processes`` ones, it starts with nothing but Dask: 0.85 s of imports, mostly scipy's)
#: while hetform does the part that comes before the tasks (parsing, the target shape, ...).
WARM_MODULES = ("numpy", "scipy.linalg", "scipy.optimize", "scipy.sparse.linalg", "scipy.stats")


def _warm() -> int:
    import importlib

    for name in WARM_MODULES:
        importlib.import_module(name)
    return len(WARM_MODULES)


class DaskExecutor(Executor):
    """``dask://HOST:PORT`` or ``dask-local[:N]``: a ``distributed.Client``."""

    def __init__(self, spec: ExecutorSpec) -> None:
        distributed = import_distributed(spec)
        self.spec = spec
        self._cluster = None
        self._warming: list[Any] = []  # the warm-up tasks' futures, kept until they ran
        if spec.kind == "dask-local":
            import warnings

            n = spec.workers or _cpus()
            with warnings.catch_warnings():  # "Port 8787 is already in use": no dashboard here
                warnings.simplefilter("ignore", UserWarning)
                self._cluster = self._local_cluster(distributed, n)
            address: Any = self._cluster
        else:
            address = f"tcp://{spec.address}"
        self._connect(distributed, spec, address)

    @staticmethod
    def _local_cluster(distributed: Any, n: int) -> Any:
        """A LocalCluster of ``n`` one-thread worker processes, no dashboard, quiet logs.

        Its nannies hand the configuration in force to the worker processes they start, so
        :data:`LOCAL_WORKER_CONFIG` set here reaches the workers (and only this cluster's).
        """
        import logging

        import dask

        with dask.config.set(LOCAL_WORKER_CONFIG):
            return distributed.LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )

    def _connect(self, distributed: Any, spec: ExecutorSpec, address: Any) -> None:
        try:
            self.client = distributed.Client(address, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as exc:
            self.close()
            raise UsageError(
                f"--executor {spec}: no Dask scheduler answered at {spec.address} within "
                f"{CONNECT_TIMEOUT:g} s ({type(exc).__name__}); start one there with "
                f"`dask scheduler --port {str(spec.address).rsplit(':', 1)[1]}` and workers with "
                f"`dask worker tcp://{spec.address}`, or use --executor dask-local"
            ) from None
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        if spec.kind == "dask-local":  # fresh workers: load the libraries while hetform works
            self._warming = [
                self.client.submit(_warm, pure=False, workers=[w])
                for w in self.client.scheduler_info().get("workers", {})
            ]
        if spec.kind == "dask":
            try:
                _check_workers(self.client, spec)
            except UsageError:
                self.close()
                raise

    def map(self, fn: Callable[[Any, T], R], items: Iterable[T], shared: Any = None) -> Iterator[R]:
        client = self.client
        # a list of one: scatter would send a tuple's items as separate pieces of data
        shared_f = client.scatter([shared], broadcast=True)[0] if shared is not None else None

        def submit(item: T) -> Any:
            return client.submit(_call, fn, shared_f, item, pure=False)

        def result(fut: Any) -> R:
            try:
                return fut.result()  # type: ignore[no-any-return]
            except Exception as exc:
                if type(exc).__name__ == "KilledWorker":
                    raise ExecutorError(
                        f"--executor {self.spec}: the cluster lost the workers running a task "
                        f"too often ({exc}); hetform stops rather than give a partial result"
                    ) from None
                raise

        yield from _in_order(submit, result, items, WINDOW_PER_WORKER * self.workers)

    def close(self) -> None:
        client = getattr(self, "client", None)
        self._warming = []
        if client is not None:
            client.close()
            self.client = None
        if self._cluster is not None:
            self._cluster.close()
            self._cluster = None


def import_distributed(spec: ExecutorSpec) -> Any:
    """``distributed``, or a UsageError saying how to install it."""
    try:
        import distributed
    except ImportError:
        raise UsageError(
            f"--executor {spec} needs Dask's distributed scheduler, which is not installed; "
            f"install it with `{INSTALL_HINT}` (or use --executor processes)"
        ) from None
    return distributed


def _worker_version() -> str:
    import hetform

    return hetform.__version__


def _check_workers(client: Any, spec: ExecutorSpec) -> None:
    """Every worker of a user's cluster runs this hetform version (else a UsageError)."""
    import hetform

    if not client.scheduler_info().get("workers"):
        raise UsageError(
            f"--executor {spec}: the scheduler has no workers; start some with "
            f"`dask worker tcp://{spec.address}`"
        )
    try:
        versions = client.run(_worker_version)
    except Exception as exc:  # noqa: BLE001 - a worker without hetform raises ImportError
        raise UsageError(
            f"--executor {spec}: a worker cannot import hetform ({type(exc).__name__}: {exc}); "
            f"install hetform {hetform.__version__} on every worker"
        ) from None
    bad = {w: v for w, v in versions.items() if v != hetform.__version__}
    if bad:
        w, v = next(iter(bad.items()))
        raise UsageError(
            f"--executor {spec}: worker {w} runs hetform {v}, this is {hetform.__version__}; "
            "install the same version on every worker"
        )


def open_executor(spec: ExecutorSpec | str | None) -> Executor:
    """The executor for ``spec`` (None: serial), ready to :meth:`~Executor.map`; use it as a
    context manager so that processes and clusters are stopped."""
    if spec is None:
        spec = SERIAL
    if isinstance(spec, str):
        spec = parse_executor(spec)
    if spec.kind == "serial":
        return Executor()
    if spec.kind == "processes":
        return ProcessExecutor(spec)
    return DaskExecutor(spec)


def chunks(total: int, size: int) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` covering ``range(total)`` in pieces of ``size`` (the last shorter)."""
    size = max(1, size)
    return [(a, min(a + size, total)) for a in range(0, total, size)]
