"""One BLAS thread for hetform's dense linear algebra.

hetform's heavy work is many dense LAPACK calls on blocks of at most a few hundred
coordinates (Schur forms, eigenvalues, Lyapunov solves, one per merge step), plus its
own worker threads where problems are independent (:data:`hetform.synthesis.settings.RECHECK_THREADS`).
A multi-threaded BLAS pays its synchronization on every one of those calls, and its
threads compete with hetform's: on the 2-core machine of the README's benchmarks,
``gains`` on a 500-agent formation took 60 s with OpenBLAS's default two threads and
24 s with one, ``check`` on a 10,000-agent spec 18 s and 12 s (same verdicts; the
numbers agree to the last few bits, summation order aside).  So the library's entry
points that do this work run with :data:`BLAS_THREADS` BLAS threads (``threadpoolctl``,
which finds the BLAS that numpy and scipy load, each has its own, and restores the
previous setting afterwards: a caller's own numpy code is not affected).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

from threadpoolctl import threadpool_limits

#: BLAS threads inside :func:`one_blas_thread` functions.
BLAS_THREADS = 1

P = ParamSpec("P")
R = TypeVar("R")


def one_blas_thread(fn: Callable[P, R]) -> Callable[P, R]:
    """``fn`` run with :data:`BLAS_THREADS` BLAS threads (the previous limit restored after)."""

    @functools.wraps(fn)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper
