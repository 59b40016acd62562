"""Mergeable statistics of batched responses: exact mean/variance, envelopes, percentiles.

Mean and variance are merged with Chan, Golub and LeVeque's pairwise update,
which is exact up to round-off and associative enough that merging the same
blocks in the same order gives the same bits whatever process computed each
block. Percentiles are exact when the responses are kept; otherwise they are
estimated from a histogram per point with fixed edges (set from the first
block, widened by half its spread on each side) plus two open end bins
bounded by the running minimum and maximum. The estimate interpolates
linearly inside a bin, so its error is at most one bin width,
``(hi - lo) / bins``, for quantiles that fall inside the edges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def histogram_edges(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges ``lo, hi`` per point from a pilot block ``x`` of shape (b, ...)."""
    lo, hi = x.min(axis=0), x.max(axis=0)
    span = hi - lo
    span = np.where(span > 0, span, np.maximum(np.abs(hi), 1e-300) * 1e-3 + 1e-300)
    return lo - 0.5 * span, hi + 0.5 * span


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
        # Shifted by the first sample: better conditioned, and exact when all
        # samples are equal (a deterministic response has zero spread, exactly).
        shifted = x - x[0]
        mean = x[0] + shifted.mean(axis=0)
        m2 = ((shifted - shifted.mean(axis=0)) ** 2).sum(axis=0)
        hist = None
        if bins and lo is not None:
            hist = _histogram(x, lo, hi, bins)
        return cls(x.shape[0], mean, m2, x.min(axis=0), x.max(axis=0), hist, lo, hi)

    def merge(self, other: StreamingStats) -> StreamingStats:
        """Combine with the statistics of disjoint further samples."""
        n = self.n + other.n
        delta = other.mean - self.mean
        mean = self.mean + delta * (other.n / n)
        m2 = self.m2 + other.m2 + delta**2 * (self.n * other.n / n)
        # Counts add exactly, so a histogram may be carried by any one block of a
        # batch (None counts as empty).
        if self.hist is None or other.hist is None:
            hist = self.hist if other.hist is None else other.hist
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
        """Histogram estimate of percentiles ``q`` (0..100): shape ``(len(q), ...)``."""
        if self.hist is None:
            raise ValueError("no histogram was accumulated")
        hist = self.hist.astype(np.int64, copy=False)
        bins = hist.shape[-1] - 2
        width = (self.hi - self.lo) / bins
        cum = np.cumsum(hist, axis=-1)
        out = []
        for qk in np.atleast_1d(q):
            rank = qk / 100.0 * self.n
            idx = np.argmax(cum >= max(rank, 1e-12), axis=-1)
            below = np.take_along_axis(cum, idx[..., None], axis=-1)[..., 0]
            count = np.take_along_axis(hist, idx[..., None], axis=-1)[..., 0]
            frac = np.where(count > 0, (rank - (below - count)) / np.maximum(count, 1), 0.0)
            inner_left = self.lo + (idx - 1) * width
            left = np.where(idx == 0, self.min, np.where(idx == bins + 1, self.hi, inner_left))
            right = np.where(idx == 0, np.minimum(self.lo, self.max),
                             np.where(idx == bins + 1, self.max, inner_left + width))
            est = left + np.clip(frac, 0.0, 1.0) * (right - left)
            out.append(np.clip(est, self.min, self.max))
        return np.stack(out)


def conv_curve(energies: np.ndarray) -> np.ndarray:
    """Eq. (12) for N = 1..len(energies) from the per-sample integrals."""
    return np.sqrt(np.cumsum(energies) / np.arange(1, energies.size + 1))


def _histogram(x: np.ndarray, lo: np.ndarray, hi: np.ndarray, bins: int,
               chunk: int = 256) -> np.ndarray:
    """Counts per point: bin 0 below ``lo``, 1..bins inside, bins+1 at or above ``hi``.

    Counted ``chunk`` samples at a time, so the temporaries stay in cache; in the
    smallest unsigned integer type that holds ``len(x)`` (a block's counts fit in
    one byte, which keeps per-block histograms small on the wire).
    """
    pts = int(np.prod(x.shape[1:]))
    offsets = (np.arange(pts) * (bins + 2))[None, :]
    inv_width = bins / (hi - lo)
    counts = np.zeros(pts * (bins + 2), dtype=np.int64)
    for s0 in range(0, x.shape[0], chunk):
        part = x[s0:s0 + chunk]
        idx = np.floor((part - lo) * inv_width)
        np.clip(idx + 1, 0, bins + 1, out=idx)
        flat = idx.astype(np.int64).reshape(part.shape[0], pts) + offsets
        counts += np.bincount(flat.ravel(), minlength=pts * (bins + 2))
    dtype = np.min_scalar_type(x.shape[0])
    return counts.astype(dtype).reshape(x.shape[1:] + (bins + 2,))
