"""Streaming statistics: Chan's merge, histogram counts and percentiles against NumPy."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from suspension.engine.statistics import (
    StreamingStats,
    _histogram,
    conv_curve,
    exact_percentiles,
    histogram_edges,
    reference_block,
)


def test_merged_blocks_equal_whole_sample_moments():
    rng = np.random.default_rng(0)
    x = rng.gamma(3.0, 2.0, size=(1003, 4, 3)) + 1e6  # offset: tests conditioning
    blocks = [x[i:i + 97] for i in range(0, 1003, 97)]
    lo, hi = histogram_edges(blocks[0])
    s = StreamingStats.from_block(blocks[0], lo, hi, bins=64)
    for b in blocks[1:]:
        s = s.merge(StreamingStats.from_block(b, lo, hi, bins=64))
    assert s.n == 1003
    np.testing.assert_allclose(s.mean, x.mean(axis=0), rtol=1e-14)
    np.testing.assert_allclose(s.var, x.var(axis=0, ddof=1), rtol=1e-9)
    np.testing.assert_array_equal(s.min, x.min(axis=0))
    np.testing.assert_array_equal(s.max, x.max(axis=0))
    assert np.all(s.hist.sum(axis=-1) == 1003)
    median = s.percentiles([50.0])[0]
    width = (hi - lo) / 64
    assert np.all(np.abs(median - np.median(x, axis=0)) <= width)


def test_out_of_range_values_are_counted_in_open_end_bins():
    lo, hi = np.array([0.0]), np.array([1.0])
    x = np.array([[-5.0], [0.5], [7.0], [0.25]])
    s = StreamingStats.from_block(x, lo, hi, bins=4)
    assert s.hist[0].tolist() == [1, 0, 1, 1, 0, 1]
    assert s.percentiles([0.0, 100.0])[:, 0].tolist() == [-5.0, 7.0]


def _reference_counts(x, lo, hi, bins):
    """Counts per point from np.histogram: below lo, the bins of [lo, hi), at or above hi."""
    flat, lo_f, hi_f = x.reshape(x.shape[0], -1), lo.reshape(-1), hi.reshape(-1)
    out = np.zeros((flat.shape[1], bins + 2), dtype=np.int64)
    for p in range(flat.shape[1]):
        v = flat[:, p]
        inner = v[(v >= lo_f[p]) & (v < hi_f[p])]
        out[p, 1:-1] = np.histogram(inner, bins=bins, range=(lo_f[p], hi_f[p]))[0]
        out[p, 0] = np.sum(v < lo_f[p])
        out[p, -1] = np.sum(v >= hi_f[p])
    return out.reshape(x.shape[1:] + (bins + 2,))


@pytest.mark.parametrize("n", [1, 37, 250, 700])
@pytest.mark.parametrize("outside", [False, True])
def test_histogram_counts_equal_numpy_histogram_per_point(n, outside):
    """Values at bin centres (jittered by a quarter bin, so that no rounding of an edge
    can matter), on the edge lo itself, and far outside the edges. (A value on hi
    itself may round into the last inner bin: exactly representable edges below.)"""
    rng = np.random.default_rng(n + 7 * outside)
    bins = 32
    lo = rng.uniform(-3.0, 3.0, size=(5, 3))
    hi = lo + rng.uniform(0.1, 4.0, size=(5, 3))
    width = (hi - lo) / bins
    k = rng.integers(0, bins, size=(n, 5, 3))
    x = lo + (k + 0.5 + rng.uniform(-0.25, 0.25, size=k.shape)) * width
    if outside:
        x[0, 0, 0] = lo[0, 0]  # the lower edge is inside
        pick = rng.random(x.shape) < 0.1
        x[pick] = np.where(rng.random(x.shape) < 0.5, lo - 1e3, hi + 1e3)[pick]
    expected = _reference_counts(x, lo, hi, bins)
    for chunk in (1, 16, 64, 1000):
        counts = _histogram(x, lo, hi, bins, chunk=chunk)
        assert counts.dtype == np.min_scalar_type(n)
        np.testing.assert_array_equal(counts, expected)


def test_histogram_bins_of_exactly_representable_edges():
    """Edges at integers (width 1): every integer value is on an edge and belongs to the
    bin above it, as np.histogram says; the last inner bin ends before hi."""
    lo, hi = np.array([0.0, -8.0]), np.array([16.0, 8.0])
    x = np.array([[v, v - 8.0] for v in np.arange(-2.0, 19.0, 0.5)])
    np.testing.assert_array_equal(_histogram(x, lo, hi, 16), _reference_counts(x, lo, hi, 16))


@pytest.mark.parametrize("shape", [(250,), (250, 1, 1), (97, 4, 3), (250, 200, 7), (1, 5)])
def test_block_moments_are_those_of_the_plain_numpy_expressions(shape):
    """Bit for bit: the scratch-array computation of a block's mean and m2 is the
    definition's order of operations, on values of very different magnitudes."""
    rng = np.random.default_rng(len(shape))
    x = rng.lognormal(0.0, 6.0, size=shape) * rng.choice([-1.0, 1.0], size=shape) + 1e7
    for _ in range(2):  # and again, in the scratch arrays the first call left
        s = StreamingStats.from_block(x)
        mean, m2 = reference_block(x)
        np.testing.assert_array_equal(s.mean, mean)
        np.testing.assert_array_equal(s.m2, m2)
        np.testing.assert_array_equal(s.min, x.min(axis=0))
        np.testing.assert_array_equal(s.max, x.max(axis=0))


def test_block_statistics_in_threads_equal_those_in_one_thread():
    rng = np.random.default_rng(5)
    blocks = [rng.normal(size=(250, 20, 7)) * (k + 1) for k in range(8)]
    lo, hi = histogram_edges(blocks[0])
    alone = [StreamingStats.from_block(b, lo, hi, bins=64) for b in blocks]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(lambda b: StreamingStats.from_block(b, lo, hi, bins=64),
                                 blocks * 3))
    for a, b in zip(alone * 3, together):
        for name in ("mean", "m2", "min", "max", "hist"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_merging_in_place_gives_the_same_statistics_and_leaves_the_blocks_alone():
    rng = np.random.default_rng(11)
    x = rng.normal(size=(1000, 6, 2))
    lo, hi = histogram_edges(x[:250])
    blocks = [StreamingStats.from_block(x[i:i + 250], lo, hi, bins=16) for i in range(0, 1000, 250)]
    kept = [b.hist.copy() for b in blocks]
    plain = running = blocks[0]
    for b in blocks[1:]:
        plain = plain.merge(b)
        running = running.merge(b, in_place=True)
    for name in ("mean", "m2", "min", "max", "hist"):
        np.testing.assert_array_equal(getattr(plain, name), getattr(running, name))
    for b, h in zip(blocks, kept):
        np.testing.assert_array_equal(b.hist, h)
    np.testing.assert_array_equal(running.hist, np.sum(kept, axis=0))


@pytest.mark.parametrize("n", [0, 1, 5, 1000])
def test_conv_curve_is_eq_12_computed_directly(n):
    e = np.random.default_rng(n).gamma(2.0, 3.0, size=n)
    direct = np.sqrt(np.cumsum(e) / np.arange(1, n + 1))
    np.testing.assert_array_equal(conv_curve(e, chunk=7), direct)
    np.testing.assert_array_equal(conv_curve(e), direct)


@given(st.integers(1, 60), st.integers(0, 2), st.integers(0, 2**32 - 1),
       st.lists(st.floats(0.0, 100.0), min_size=1, max_size=9), st.booleans())
@settings(max_examples=150, deadline=None)
def test_exact_percentiles_are_numpys_bits(n, ties, seed, levels, specials):
    """exact_percentiles against np.percentile (axis 0, linear): the same bits for any
    sample count, levels (0 and 100 included), ties, infinities and NaNs."""
    rng = np.random.default_rng(seed)
    x = rng.standard_normal((n, 5, 3)) * 10.0 ** rng.integers(-8, 8, (1, 5, 3))
    if ties:
        x = np.round(x, ties)  # many equal values
    if specials and n > 1:
        x[rng.integers(0, n), 0, 0] = np.nan
        x[rng.integers(0, n), 1, 1] = np.inf
        x[rng.integers(0, n), 2, 2] = -np.inf
    q = np.asarray(sorted({0.0, 100.0, *levels}))
    with np.errstate(invalid="ignore"):  # inf - inf in NumPy's interpolation, and here
        want = np.percentile(x, q, axis=0)
        got = exact_percentiles(x, q)
    assert got.shape == want.shape
    np.testing.assert_array_equal(got, want)  # NaN where NumPy has NaN
    # the same bits, but for the sign of a zero: -0.0 and 0.0 compare equal, so a sort
    # and a partition may leave either one at an order statistic
    same_bits = got.view(np.int64) == want.view(np.int64)
    assert np.all(same_bits | np.isnan(want) | (want == 0))


def test_exact_percentiles_fall_back_to_numpy_for_other_inputs():
    x = np.arange(12, dtype=np.float32).reshape(6, 2)
    np.testing.assert_array_equal(exact_percentiles(x, [10.0, 90.0]),
                                  np.percentile(x, [10.0, 90.0], axis=0))
