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
from typing import Any

_POOL: ThreadPoolExecutor | None = None
_CONTROLLER = None


def _blas_single_thread():
    global _CONTROLLER
    if _CONTROLLER is None:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = ThreadpoolController()
    return _CONTROLLER.limit(limits=1, user_api="blas")


_GLOBAL_LIMIT = None


#: The most threads ``SUSPENSION_THREADS`` or ``NUMBA_NUM_THREADS`` may ask for: far above
#: any machine's cores, and small enough for every thread pool and BLAS library to take
#: (a C int would not take 10^20; Numba starts all of its threads at once).
MAX_THREADS = 4096


def _thread_count(name: str, what: str) -> int | None:
    """Environment variable ``name`` as a whole number in 1..MAX_THREADS, None if unset
    (or empty); anything else is refused (InputError) naming it."""
    env = os.environ.get(name, "").strip()
    if not env:
        return None
    try:
        k = int(env)
    except ValueError:
        k = 0
    if not 1 <= k <= MAX_THREADS:
        from suspension.errors import InputError

        raise InputError(f"{name} is {env!r}; it must be a whole number from 1 to "
                         f"{MAX_THREADS} ({what}), or unset")
    return k


def configured_threads() -> int | None:
    """``SUSPENSION_THREADS`` as a whole number in 1..:data:`MAX_THREADS`, or None when
    it is not set."""
    return _thread_count("SUSPENSION_THREADS", "the threads the package and its BLAS may use")


def check_thread_settings() -> None:
    """Refuse, before any work, a ``SUSPENSION_THREADS`` or ``NUMBA_NUM_THREADS`` that
    would fail later (Numba refuses 0 when it loads, and would start 10^8 threads if
    told to; unparsable values it ignores with a warning): what the CLI calls first."""
    configured_threads()
    _thread_count("NUMBA_NUM_THREADS", "Numba's threads for the compiled kernels")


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


def import_numba() -> Any:
    """Numba, or None when the compiled kernels cannot run here: Numba not installed,
    or its JIT disabled (``NUMBA_DISABLE_JIT=1``: the kernels would run as Python
    loops, far slower than the NumPy routes, and agree with the compiled ones only to
    round-off). Every kernel and the checkpoints' record of the route ask this, so a
    run records the route it actually takes.

    Raises
    ------
    InputError
        Numba refuses its environment (``NUMBA_NUM_THREADS=0`` fails its import).
    """
    try:
        check_thread_settings()
        import numba
    except ImportError:
        return None
    except ValueError as exc:  # Numba's own refusal of its environment
        from suspension.errors import InputError

        if isinstance(exc, InputError):
            raise
        raise InputError(f"Numba cannot load here: {exc} (see NUMBA_NUM_THREADS and the "
                         "other NUMBA_* settings)") from None
    return None if numba.config.DISABLE_JIT else numba


def numba_threads() -> None:
    """Give Numba's parallel kernels the package's thread count (never more than
    Numba was started with); call before a kernel runs."""
    import numba

    numba.set_num_threads(max(1, min(n_threads(), numba.config.NUMBA_NUM_THREADS)))
