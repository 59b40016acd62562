"""The compiled statistics kernel: the NumPy route's numbers bit for bit, histogram
counts against np.histogram, the route the engine takes, the same results either way."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from suspension.engine import stats_kernel
from suspension.analyses.contract import FrequencyAnalysis, TransientAnalysis
from suspension.engine.montecarlo import monte_carlo
from suspension.engine.statistics import StreamingStats, histogram_edges, reference_block
from suspension.uncertainty.parametric import BLOCK, ProbabilisticModel

from test_statistics import _reference_counts

pytestmark = pytest.mark.skipif(not stats_kernel.available(), reason="needs Numba")

FIELDS = ("mean", "m2", "min", "max", "hist")


def _same(a: StreamingStats, b: StreamingStats) -> None:
    assert a.n == b.n
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if x is None or y is None:
            assert x is None and y is None, name
        else:
            assert x.dtype == y.dtype and x.shape == y.shape, name
            np.testing.assert_array_equal(x, y, err_msg=name)


@pytest.mark.parametrize("shape", [(250, 2), (250, 7), (97, 4, 3), (250, 200, 7), (300, 65),
                                   (1, 5)])
@pytest.mark.parametrize("outside", [False, True])
def test_kernel_equals_the_numpy_route_bit_for_bit(shape, outside):
    """Values of very different magnitudes (the order of the sums shows in the last
    bits), edges from a pilot part of the block, values beyond them or not."""
    rng = np.random.default_rng(sum(shape) + outside)
    x = rng.lognormal(0.0, 6.0, size=shape) * rng.choice([-1.0, 1.0], size=shape) + 1e7
    lo, hi = histogram_edges(x if not outside else x[: max(1, shape[0] // 5)])
    for bins in (0, 1, 64):
        _same(stats_kernel.from_block(x, lo, hi, bins), StreamingStats.from_block(x, lo, hi, bins))
    kernel = stats_kernel.from_block(x)
    mean, m2 = reference_block(x)
    np.testing.assert_array_equal(kernel.mean, mean)
    np.testing.assert_array_equal(kernel.m2, m2)


@pytest.mark.parametrize("n", [1, 250, 700])
def test_kernel_counts_equal_numpy_histogram_per_point(n):
    rng = np.random.default_rng(n)
    bins = 32
    lo = rng.uniform(-3.0, 3.0, size=(9, 3))
    hi = lo + rng.uniform(0.1, 4.0, size=(9, 3))
    k = rng.integers(0, bins, size=(n, 9, 3))
    x = lo + (k + 0.5 + rng.uniform(-0.25, 0.25, size=k.shape)) * (hi - lo) / bins
    for outside in (False, True):
        if outside:
            pick = rng.random(x.shape) < 0.1
            x[pick] = np.where(rng.random(x.shape) < 0.5, lo - 1e3, hi + 1e3)[pick]
        counts = stats_kernel.from_block(x, lo, hi, bins).hist
        assert counts.dtype == np.min_scalar_type(n)
        np.testing.assert_array_equal(counts, _reference_counts(x, lo, hi, bins))


def test_a_single_point_or_another_dtype_is_left_to_numpy():
    """NumPy sums a single column pairwise; the kernel adds one sample after another."""
    assert not stats_kernel.supported(np.zeros((250, 1)))
    assert not stats_kernel.supported(np.zeros((250, 1, 1)))
    assert not stats_kernel.supported(np.zeros((250, 4), dtype=np.float32))
    assert stats_kernel.supported(np.zeros((250, 2)))


def test_the_engine_never_loads_numba_for_the_statistics():
    """Loading Numba costs about 90 MB; the kernel is used only when it is loaded (a
    transient study loads no compiled kernel; an FRF study loads Numba for the FRF
    kernel, and then its statistics use it too)."""
    code = ("import sys, numpy as np, suspension as s\n"
            "from suspension.engine import stats_kernel\n"
            "r = s.monte_carlo(s.ProbabilisticModel.paper(0.05), "
            "s.TransientAnalysis(np.linspace(0, 1, 51)), 300, seed=1)\n"
            "before = ('numba' in sys.modules, stats_kernel.use())\n"
            "import numba\n"
            "print(before, stats_kernel.use(), stats_kernel.use(False))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, check=True).stdout
    assert out.strip() == "(False, False) True False"


@pytest.mark.parametrize("analysis", [FrequencyAnalysis(np.geomspace(0.2, 25.0, 60)),
                                      TransientAnalysis(np.linspace(0.0, 1.0, 101))])
def test_monte_carlo_is_the_same_by_either_route(monkeypatch, analysis):
    model = ProbabilisticModel.paper(0.1)
    runs = {}
    for route in (False, True):
        monkeypatch.setattr(stats_kernel, "use", lambda kernel=None, route=route: route)
        runs[route] = monte_carlo(model, analysis, 3 * BLOCK + 17, seed=4, batch_size=500)
    for name in ("mean", "std", "min", "max", "percentiles", "band_low", "band_high", "conv"):
        np.testing.assert_array_equal(getattr(runs[False], name), getattr(runs[True], name))
