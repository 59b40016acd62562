"""A fused kernel for one block's statistics: the moments and the histogram counts of
every point, a few dozen points at a time while their samples are in cache, the same
numbers as :meth:`suspension.engine.statistics.StreamingStats.from_block`, bit for bit;
about twice as fast (1.3 against 2.8 ms for a block of 250 samples x 1400 points).

Bit for bit because the kernel sums in NumPy's order: a reduction over the sample
axis of a C-ordered ``(b, points)`` array adds the samples one after the other,
and so does the kernel (checked in ``tests/test_stats_kernel.py``; with a single
point NumPy sums pairwise instead, and the NumPy route is used). The minimum and
the maximum are NumPy's (which of two signed zeros is the minimum is NumPy's to
say). The counts are integers, exact whichever way they are counted.

The kernel needs Numba (``pip install "suspension[fast]"``), and loading Numba
costs about 90 MB of resident memory: more than the kernel saves in a Monte Carlo
whose memory is bounded (a 10^6-sample FRF run within 300 MB). So the engine uses
it only when Numba is loaded in the process already (:func:`use`), by another
compiled kernel (the ride measures'), and never loads Numba for it.
"""

from __future__ import annotations

import functools
import importlib.util
import sys

import numpy as np

from suspension.engine.statistics import StreamingStats

#: Points at a time: their samples stay in cache for the three passes, their counts
#: in the first-level cache.
CHUNK = 64

_kernel = None


@functools.cache
def available() -> bool:
    """Whether Numba is installed (without importing it)."""
    return importlib.util.find_spec("numba") is not None


def use(kernel: bool | None = None) -> bool:
    """The route to take: ``kernel`` if given, else the kernel when Numba is already
    loaded in this process (its memory is paid for) with its JIT on, and NumPy
    otherwise."""
    if kernel is None:  # (a disabled JIT would run the kernel as Python loops)
        loaded = sys.modules.get("numba")
        return (loaded is not None and available()
                and not getattr(getattr(loaded, "config", None), "DISABLE_JIT", False))
    return bool(kernel)


def _stats_py(x, x0, lo, inv, bins, count, inside, mean, m2, counts):  # pragma: no cover
    """Per point ``p`` (:data:`CHUNK` points at a time): ``mean[p], m2[p]`` as
    :func:`suspension.engine.statistics.reference_block` computes them, and the
    histogram counts ``counts[p]`` (when ``count``)."""
    b, P = x.shape
    for c in range((P + CHUNK - 1) // CHUNK):
        p0 = c * CHUNK
        w = min(P, p0 + CHUNK) - p0
        shift = np.zeros(w)
        for i in range(b):  # sample after sample, as NumPy's reduction adds them
            for j in range(w):
                shift[j] += x[i, p0 + j] - x0[p0 + j]
        for j in range(w):
            shift[j] = shift[j] / b
            mean[p0 + j] = x0[p0 + j] + shift[j]
        sq = np.zeros(w)
        for i in range(b):
            for j in range(w):
                e = (x[i, p0 + j] - x0[p0 + j]) - shift[j]
                sq[j] += e * e
        for j in range(w):
            m2[p0 + j] = sq[j]
        if count:  # CHUNK rows of bins + 2 counts: in the first-level cache
            for i in range(b):
                for j in range(w):
                    p = p0 + j
                    u = (x[i, p] - lo[p]) * inv[p]
                    if inside:  # u in [0, bins]: the floor is the truncation
                        k = int(u)
                    else:
                        f = np.floor(u)
                        if f < -1.0:
                            f = -1.0
                        elif f > bins:
                            f = float(bins)
                        k = int(f)
                    counts[p, k + 1] += 1


def _compiled():
    # One thread: a block takes about a millisecond, and Numba's parallel loops on a
    # shared two-core machine were as fast when both cores were free, and 6x slower
    # whenever another process held one of them (a task waits for the slowest).
    global _kernel
    if _kernel is None:
        import numba

        from suspension._numba_cache import guarded

        _kernel = guarded(numba.njit(cache=True, nogil=True)(_stats_py))
    return _kernel


def supported(x: np.ndarray) -> bool:
    """Blocks the kernel computes bit for bit: float64, at least two points."""
    return x.dtype == np.float64 and x.ndim >= 2 and int(np.prod(x.shape[1:])) >= 2


def from_block(x: np.ndarray, lo: np.ndarray | None = None, hi: np.ndarray | None = None,
               bins: int = 0) -> StreamingStats:
    """:meth:`StreamingStats.from_block` by the kernel (``x`` must be :func:`supported`)."""
    b, shape = x.shape[0], x.shape[1:]
    P = int(np.prod(shape))
    flat = np.ascontiguousarray(x).reshape(b, P)
    low, high = x.min(axis=0), x.max(axis=0)
    count = bool(bins) and lo is not None
    width = bins + 2 if count else 1
    counts = np.zeros((P, width), dtype=np.min_scalar_type(b) if count else np.uint8)
    if count:
        inside = bool(np.all(low >= lo) and np.all(high < hi))
        edge = np.ascontiguousarray(np.broadcast_to(lo, shape), dtype=np.float64).reshape(P)
        inv = np.ascontiguousarray(np.broadcast_to(bins / (hi - lo), shape),
                                   dtype=np.float64).reshape(P)
    else:
        inside, edge, inv = True, np.zeros(P), np.ones(P)
    mean, m2 = np.empty(P), np.empty(P)
    _compiled()(flat, flat[0], edge, inv, int(bins), count, inside, mean, m2, counts)
    hist = counts.reshape(shape + (width,)) if count else None
    return StreamingStats(b, mean.reshape(shape), m2.reshape(shape), low, high, hist, lo, hi)


__all__ = ["CHUNK", "available", "from_block", "supported", "use"]
