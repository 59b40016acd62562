"""Mergeable statistics of batched responses: exact mean/variance, envelopes, percentiles.

Mean and variance are merged with Chan, Golub and LeVeque's pairwise update,
which is exact up to round-off and associative enough that merging the same
blocks in the same order gives the same bits whatever process computed each
block. Percentiles are exact when the responses are kept; otherwise they are
estimated from a histogram per point with fixed edges (set from the first
block, widened by half its spread on each side) plus two open end bins
bounded by the running minimum and maximum. The estimate follows NumPy's
definition (linear interpolation between two order statistics), each order
statistic placed in the bin that holds it, so its error is at most one bin
width, ``(hi - lo) / bins``, where both order statistics fall inside the edges,
and at most the open end bin's extent where one does not (see
:meth:`StreamingStats.percentiles`); the 0th and 100th are exact.

A block's statistics are computed in scratch arrays that each thread keeps
from block to block (:class:`_Scratch`): fresh temporaries the size of a block
(allocated and paged in for every operation) cost more than the arithmetic.
The operations are NumPy's, in the same order as the plain expressions they
replace (:func:`reference_block`), so the bits are the same; the histogram
counts are integers, exact whichever way they are counted.

A fused Numba kernel (:mod:`suspension.engine.stats_kernel`) gives the same bits in
about half the time, but loading Numba costs about 90 MB of resident memory (its
import and LLVM), which a 10^6-sample Monte Carlo cannot afford within 300 MB
(measured: 352 MB against 253 MB, ``benchmarks/bench_engine.py``): the engine
uses it only when Numba is loaded already.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np


def exact_percentiles(x: np.ndarray, levels: np.ndarray) -> np.ndarray:
    """``np.percentile(x, levels, axis=0)`` (its default, linear method), the same bits,
    from one sort of each point's samples instead of a partition per call.

    ``np.percentile`` partitions a copy of ``x`` around every order statistic the
    levels need, point by point along the strided sample axis, which costs about
    three sorts. Here the samples are sorted once, the two order statistics of each
    level are read off, and they are interpolated with NumPy's own formula
    (``numpy.lib._function_base_impl._lerp``): the result depends only on those
    order statistics, so the bits are the same (but for the sign of a zero: a sort
    and a partition may leave either of -0.0 and 0.0, which compare equal, at an
    order statistic). A point with a NaN sample gets NaN, as in NumPy.

    Parameters
    ----------
    x : ndarray (N, ...)
        Samples along the first axis; floating point.
    levels : ndarray (Q,)
        Percentile levels in [0, 100].

    Returns
    -------
    ndarray (Q, ...)

    >>> x = np.random.default_rng(0).standard_normal((101, 3, 2))
    >>> levels = np.array([0.0, 2.5, 50.0, 97.5, 100.0])
    >>> bool(np.array_equal(exact_percentiles(x, levels), np.percentile(x, levels, axis=0)))
    True
    """
    x = np.asarray(x)
    levels = np.asarray(levels)
    q = np.true_divide(levels, 100)  # as NumPy divides them (float32 levels: in float32)
    if (x.dtype != np.float64 or q.dtype != np.float64 or levels.ndim != 1 or x.ndim < 1
            or x.shape[0] == 0
            or not np.all((q >= 0) & (q <= 1))):  # NumPy's (and its refusal of such levels)
        return np.percentile(x, levels, axis=0)
    n = x.shape[0]
    # NumPy's indices and weights for the linear method (Hyndman and Fan's 7th)
    virtual = (n - 1) * q
    prev = np.floor(virtual)
    nxt = prev + 1
    top = virtual >= n - 1  # NumPy takes the last one twice (levels in [0, 100] here)
    prev[top] = -1
    nxt[top] = -1
    prev, nxt = prev.astype(np.intp), nxt.astype(np.intp)
    gamma = np.asarray(virtual - prev, dtype=virtual.dtype).reshape(
        (-1,) + (1,) * (x.ndim - 1))
    s = np.sort(x, axis=0)  # NaNs last, as after NumPy's partition
    a, b = s[prev], s[nxt]
    diff = b - a
    out = np.add(a, diff * gamma)
    np.subtract(b, diff * (1 - gamma), out=out, where=gamma >= 0.5, casting="unsafe")
    np.copyto(out, s[-1], where=np.isnan(s[-1]))
    return out


def histogram_edges(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges ``lo, hi`` per point from a pilot block ``x`` of shape (b, ...)."""
    lo, hi = x.min(axis=0), x.max(axis=0)
    span = hi - lo
    span = np.where(span > 0, span, np.maximum(np.abs(hi), 1e-300) * 1e-3 + 1e-300)
    return lo - 0.5 * span, hi + 0.5 * span


class _Scratch(threading.local):
    """Per-thread work arrays, reused while the block shape stays the same; one
    larger than :attr:`KEEP_BYTES` is allocated for the call and not kept."""

    KEEP_BYTES = 16_000_000

    def get(self, name: str, shape: tuple[int, ...], dtype) -> np.ndarray:
        a = self.__dict__.get(name)
        if a is None or a.shape != shape or a.dtype != dtype:
            a = np.empty(shape, dtype)
            if a.nbytes <= self.KEEP_BYTES:
                self.__dict__[name] = a
            else:
                self.__dict__.pop(name, None)
        return a


_SCRATCH = _Scratch()


def _moments(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``mean, m2`` of a float64 block, bit for bit those of :func:`reference_block`."""
    # Shifted by the first sample: better conditioned, and exact when all
    # samples are equal (a deterministic response has zero spread, exactly).
    d = np.subtract(x, x[0], out=_SCRATCH.get("moments", x.shape, np.float64))
    # x.mean(axis=0) is add.reduce over axis 0, then a division by the count
    shift = np.add.reduce(d, axis=0) / x.shape[0]
    mean = x[0] + shift
    np.subtract(d, shift, out=d)
    np.multiply(d, d, out=d)  # what ** 2 computes
    return mean, np.add.reduce(d, axis=0)


def reference_block(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``mean, m2`` of a block as plain NumPy expressions (the definition)."""
    shifted = x - x[0]
    mean = x[0] + shifted.mean(axis=0)
    m2 = ((shifted - shifted.mean(axis=0)) ** 2).sum(axis=0)
    return mean, m2


@dataclass
class StreamingStats:
    """Running statistics over samples of an array-valued response."""

    n: int
    mean: np.ndarray
    m2: np.ndarray
    min: np.ndarray
    max: np.ndarray
    hist: np.ndarray | None = None  # (..., bins + 2) counts; end bins are open
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None

    @classmethod
    def from_block(cls, x: np.ndarray, lo: np.ndarray | None = None,
                   hi: np.ndarray | None = None, bins: int = 0) -> StreamingStats:
        """Statistics of one block ``x`` of shape ``(b, ...)``."""
        x = np.asarray(x)
        mean, m2 = _moments(x) if x.dtype == np.float64 else reference_block(x)
        low, high = x.min(axis=0), x.max(axis=0)
        hist = None
        if bins and lo is not None:
            hist = _histogram(x, lo, hi, bins, envelope=(low, high))
        return cls(x.shape[0], mean, m2, low, high, hist, lo, hi)

    def merge(self, other: StreamingStats, in_place: bool = False) -> StreamingStats:
        """Combine with the statistics of disjoint further samples.

        ``in_place=True`` adds the counts into this histogram's memory when it is
        already int64 (the caller owns it: a running total, as
        :class:`suspension.engine.checkpoint.RunState` keeps); the numbers are the same.
        """
        n = self.n + other.n
        delta = other.mean - self.mean
        mean = self.mean + delta * (other.n / n)
        m2 = self.m2 + other.m2 + delta**2 * (self.n * other.n / n)
        # Counts add exactly, so a histogram may be carried by any one block of a
        # batch (None counts as empty).
        if self.hist is None or other.hist is None:
            hist = self.hist if other.hist is None else other.hist
        elif in_place and self.hist.dtype == np.int64 and self.hist.flags.writeable:
            hist = np.add(self.hist, other.hist, out=self.hist)
        else:  # per-block counts may be small integers: accumulate in int64
            hist = self.hist.astype(np.int64, copy=False) + other.hist
        return StreamingStats(n, mean, m2, np.minimum(self.min, other.min),
                              np.maximum(self.max, other.max), hist, self.lo, self.hi)

    @property
    def var(self) -> np.ndarray:
        """Unbiased sample variance (0 for a single sample)."""
        return self.m2 / (self.n - 1) if self.n > 1 else np.zeros_like(self.m2)

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(self.var)

    def percentiles(self, q: np.ndarray) -> np.ndarray:
        """Histogram estimate of percentiles ``q`` (0..100): shape ``(len(q), ...)``.

        NumPy's percentile (its linear method) interpolates between the order
        statistics of ranks ``j = floor((N - 1) q / 100)`` and ``j + 1`` (from 0) with
        the weight ``(N - 1) q / 100 - j``; here each of the two is estimated in the
        bin that holds it (found from the cumulative counts), and the estimates are
        interpolated with the same weight. An order statistic and its estimate share
        a bin, so each is off by at most that bin's extent, and so is their
        interpolation: at most one bin width ``(hi - lo) / bins`` when both lie
        inside the edges, at most the open end bin's extent (``lo - min`` or ``max -
        hi``) otherwise. Ranks 0 and N - 1 are the exact minimum and maximum.
        """
        if self.hist is None:
            raise ValueError("no histogram was accumulated")
        hist = self.hist.astype(np.int64, copy=False)
        cum = np.cumsum(hist, axis=-1)
        quantiles = np.true_divide(np.atleast_1d(q), 100)  # as NumPy divides them
        out = []
        for qk in quantiles:
            virtual = (self.n - 1) * qk
            j = int(np.floor(virtual))
            if j >= self.n - 1:  # the top: NumPy takes the last one (q = 100)
                j, weight = self.n - 1, 0.0
            else:
                weight = float(virtual - j)
            est = self._order_statistic(j, hist, cum)
            if weight > 0:
                est = est + weight * (self._order_statistic(j + 1, hist, cum) - est)
            out.append(np.clip(est, self.min, self.max))
        return np.stack(out)

    def _order_statistic(self, j: int, hist: np.ndarray, cum: np.ndarray) -> np.ndarray:
        """Estimate of the order statistic of rank ``j`` (from 0) at every point: in its
        bin, at the middle of its share of the bin's count (the bins' samples spread
        evenly), the bin cut to the envelope ``[min, max]``."""
        if j == 0:
            return self.min
        if j == self.n - 1:
            return self.max
        bins = hist.shape[-1] - 2
        width = (self.hi - self.lo) / bins
        r = j + 1  # 1-based: the bin where the cumulative count first reaches r
        idx = np.argmax(cum >= r, axis=-1)
        count = np.take_along_axis(hist, idx[..., None], axis=-1)[..., 0]
        before = np.take_along_axis(cum, idx[..., None], axis=-1)[..., 0] - count
        inner = self.lo + (idx - 1) * width
        left = np.where(idx == 0, self.min, np.where(idx == bins + 1, self.hi, inner))
        right = np.where(idx == 0, self.lo, np.where(idx == bins + 1, self.max, inner + width))
        left, right = np.maximum(left, self.min), np.minimum(right, self.max)
        return left + (r - before - 0.5) / np.maximum(count, 1) * (right - left)


def conv_curve(energies: np.ndarray, chunk: int = 1 << 16) -> np.ndarray:
    """Eq. (12) for N = 1..len(energies) from the per-sample integrals.

    ``sqrt(cumsum(energies) / N)``, computed in the one output array (the counts
    ``N`` a chunk at a time), so that nothing else of the run's length is allocated.
    """
    out = np.cumsum(energies).astype(np.float64, copy=False)
    for k0 in range(0, out.size, chunk):
        part = out[k0:k0 + chunk]
        np.true_divide(part, np.arange(k0 + 1, k0 + 1 + part.size, dtype=np.float64),
                       out=part)
    return np.sqrt(out, out=out)


def _histogram(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, bins: int,
               chunk: int = 64, envelope: tuple[np.ndarray, np.ndarray] | None = None
               ) -> np.ndarray:
    """Counts per point: bin 0 below ``lo``, 1..bins inside, bins+1 at or above ``hi``.

    A sample falls in bin ``clip(floor((x - lo) * bins / (hi - lo)) + 1, 0, bins + 1)``.
    Counted ``chunk`` samples at a time in per-thread scratch arrays small enough to
    stay in cache; in the smallest unsigned integer type that holds ``len(x)`` (a
    block's counts fit in one byte, which keeps per-block histograms small on the
    wire). ``envelope``: the block's ``(min, max)`` over axis 0, if known.
    """
    shape = x.shape[1:]
    pts = int(np.prod(shape))
    width = bins + 2
    dtype = np.min_scalar_type(x.shape[0])
    counts = np.zeros(pts * width, dtype=dtype)
    if x.shape[0] == 0:
        return counts.reshape(shape + (width,))
    inv_width = bins / (hi - lo)
    # Inside [lo, hi) the bin is trunc(u) + 1 (u >= 0 there, and rounding is monotonic,
    # so u <= bins): the floor and the clip can be left out. Else floor(u) + 1 clipped
    # to [0, bins + 1], which is floor(u) clipped to [-1, bins], plus 1 (integers in
    # float64, exactly). Either way each point's offset in the flat counts goes in too.
    low, high = (x.min(axis=0), x.max(axis=0)) if envelope is None else envelope
    inside = bool(np.all(low >= lo) and np.all(high < hi))
    first = np.arange(pts, dtype=np.intp) * width + 1
    if not inside:
        first = first.astype(np.float64)
    first = first.reshape(shape)
    one = dtype.type(1)
    for s0 in range(0, x.shape[0], chunk):
        part = x[s0:s0 + chunk]
        u = np.subtract(part, lo, out=_SCRATCH.get("hist", part.shape, np.float64))
        np.multiply(u, inv_width, out=u)
        flat = _SCRATCH.get("bin", part.shape, np.intp)
        if inside:
            np.copyto(flat, u, casting="unsafe")  # truncation
            np.add(flat, first, out=flat)
        else:
            np.floor(u, out=u)
            np.clip(u, -1.0, float(bins), out=u)
            np.add(u, first, out=u)
            np.copyto(flat, u, casting="unsafe")
        np.add.at(counts, flat.reshape(-1), one)
    return counts.reshape(shape + (width,))
