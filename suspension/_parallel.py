"""Run independent per-sample work over the machine's cores with threads.

NumPy releases the GIL inside its kernels, so chunks of samples processed in
threads overlap. Each chunk writes a disjoint slice, so results do not depend
on the number of threads. While the chunks run, the BLAS library is limited to
one thread (threadpoolctl): its own threads would otherwise compete with ours
for the same cores. ``SUSPENSION_THREADS=k`` caps both: the package's threads and,
for every BLAS call of the process, BLAS's (:func:`apply_thread_setting`); the
compiled kernels take :func:`numba_threads`.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

_POOL: ThreadPoolExecutor | None = None
_CONTROLLER = None


def _blas_single_thread():
    global _CONTROLLER
    if _CONTROLLER is None:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")


_GLOBAL_LIMIT = None


def configured_threads() -> int | None:
    """``SUSPENSION_THREADS`` as a positive integer, or None when it is not set."""
    env = os.environ.get("SUSPENSION_THREADS", "").strip()
    if not env:
        return None
    try:
        k = int(env)
    except ValueError:
        k = 0
    if k < 1:
        from suspension.errors import InputError

        raise InputError(f"SUSPENSION_THREADS is {env!r}; it must be a whole number >= 1 "
                         "(the threads the package and its BLAS may use)")
    return k


def apply_thread_setting() -> None:
    """Honour ``SUSPENSION_THREADS`` for the whole process: BLAS/LAPACK (OpenBLAS, MKL)
    get at most that many threads for every call, not only inside :func:`for_chunks`
    (called once, when the package is imported; without the setting nothing changes)."""
    global _GLOBAL_LIMIT
    try:
        k = configured_threads()
    except Exception:  # refused where the threads are used, and by the CLI up front
        return         # (one line, exit 2): importing the package must not fail on it
    if k is None or _GLOBAL_LIMIT is not None:
        return
    import scipy.linalg  # noqa: F401  - load SciPy's own BLAS too, so that it is capped
    from threadpoolctl import threadpool_limits

    _GLOBAL_LIMIT = threadpool_limits(limits=k, user_api="blas")


def n_threads() -> int:
    """Threads used: ``SUSPENSION_THREADS`` if set, else the usable CPU count."""
    k = configured_threads()
    if k is not None:
        return k
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def for_chunks(fn: Callable[[slice], None], n: int, min_chunk: int = 1) -> None:
    """Call ``fn(slice)`` over contiguous chunks covering ``range(n)``, in threads,
    each under the caller's NumPy floating-point error handling (``np.errstate``
    is per thread: a worker would otherwise warn where the caller chose not to)."""
    global _POOL
    k = min(n_threads(), max(1, n // max(1, min_chunk)))
    if k <= 1:  # told to use one thread: BLAS too
        with _blas_single_thread() if configured_threads() == 1 else contextlib.nullcontext():
            fn(slice(0, n))
        return
    if _POOL is None or _POOL._max_workers < k:  # type: ignore[attr-defined]
        _POOL = ThreadPoolExecutor(max_workers=k, thread_name_prefix="suspension")
    bounds = [n * i // k for i in range(k + 1)]
    import numpy as np

    handling = np.geterr()

    def run(sl: slice) -> None:
        with np.errstate(**handling):
            fn(sl)

    with _blas_single_thread():
        futures = [_POOL.submit(run, slice(a, b)) for a, b in zip(bounds[:-1], bounds[1:])]
        for f in futures:
            f.result()


def numba_threads() -> None:
    """Give Numba's parallel kernels the package's thread count (never more than
    Numba was started with); call before a kernel runs."""
    import numba

    numba.set_num_threads(max(1, min(n_threads(), numba.config.NUMBA_NUM_THREADS)))
