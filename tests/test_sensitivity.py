"""Global sensitivity: Ishigami's analytic indices, SALib's estimates, zero for absent factors."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import norm

from suspension import InputError, ProbabilisticModel
from suspension.sensitivity.quantities import Quantities
from suspension.sensitivity.sobol import estimate, saltelli_uniforms, sobol_indices, split_design

A_ISH, B_ISH = 7.0, 0.1


def ishigami(x):
    return np.sin(x[:, 0]) + A_ISH * np.sin(x[:, 1]) ** 2 + B_ISH * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices():
    """Analytic first-order and total indices (Ishigami and Homma 1990)."""
    a, b, pi = A_ISH, B_ISH, np.pi
    V1 = 0.5 * (1 + b * pi**4 / 5) ** 2
    V2 = a**2 / 8
    V13 = 8 * b**2 * pi**8 / 225
    V = V1 + V2 + V13
    return np.array([V1, V2, 0.0]) / V, np.array([V1 + V13, V2, V13]) / V


def test_estimators_recover_ishigami_within_bootstrap_intervals():
    u = saltelli_uniforms(3, 4096, seed=3)
    Y = ishigami(-np.pi + 2 * np.pi * u)
    ix = estimate(*split_design(Y, 3), bootstrap=300, rng=np.random.default_rng(5))
    S1, ST = ishigami_indices()
    assert np.all(np.abs(ix.S1 - S1) <= ix.S1_conf), (ix.S1, S1, ix.S1_conf)
    assert np.all(np.abs(ix.ST - ST) <= ix.ST_conf), (ix.ST, ST, ix.ST_conf)
    assert np.all(ix.S1_conf < 0.05) and np.all(ix.ST_conf < 0.05)


def test_point_estimates_equal_salib():
    from SALib.analyze import sobol as salib

    u = saltelli_uniforms(3, 1024, seed=1)
    Y = ishigami(-np.pi + 2 * np.pi * u)
    problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-np.pi, np.pi]] * 3}
    ref = salib.analyze(problem, Y, calc_second_order=False, num_resamples=100, seed=2)
    ours = estimate(*split_design(Y, 3), bootstrap=100)
    np.testing.assert_allclose(ours.S1, ref["S1"], rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ours.ST, ref["ST"], rtol=1e-10, atol=1e-12)
    # bootstrap intervals are random; they agree in size
    np.testing.assert_allclose(ours.ST_conf, ref["ST_conf"], rtol=0.35)


def test_curve_indices_equal_pointwise_scalar_indices():
    """Indices of a whole curve are the scalar estimator applied at each point."""
    u = saltelli_uniforms(3, 256, seed=4)
    x = -np.pi + 2 * np.pi * u
    curve = np.stack([ishigami(x) * (1 + k) + k * x[:, 1] for k in range(4)], axis=1)
    whole = estimate(*split_design(curve, 3), bootstrap=10)
    for k in range(4):
        point = estimate(*split_design(curve[:, k], 3), bootstrap=10)
        np.testing.assert_allclose(whole.S1[:, k], point.S1, rtol=1e-10, atol=1e-13)
        np.testing.assert_allclose(whole.ST[:, k], point.ST, rtol=1e-10, atol=1e-13)


@pytest.fixture(scope="module")
def platform_study():
    model = ProbabilisticModel.paper(0.1)
    q = Quantities(["frequency:1", "peak:u_dd", "rms:u_ss", "frf:u_dd",
                    ("front spring", lambda p: np.asarray(p.K_dd) + np.asarray(p.K_di))],
                   freqs_hz=np.geomspace(0.3, 25, 120))
    return sobol_indices(model, q, n_base=256, seed=2, bootstrap=100)


def test_progress_bar_of_the_runs_when_asked_and_quiet_otherwise(capsys):
    from suspension import Parameters

    model = ProbabilisticModel(Parameters.paper(), {"K_dd": 0.05, "K_di": 0.05})
    q = Quantities(["frequency:1"])
    kw = dict(n_base=32, bootstrap=5, batch_size=40)
    quiet = sobol_indices(model, q, progress=False, **kw)
    assert capsys.readouterr().err == ""
    loud = sobol_indices(model, q, progress=True, **kw)
    err = capsys.readouterr().err
    runs = 32 * (2 + 2)  # N (D + 2), D = 2 variables
    assert "Sobol'" in err and f"{runs}/{runs}" in err and "run" in err
    # the bar changes nothing
    np.testing.assert_array_equal(quiet.indices["frequency:1"].ST, loud.indices["frequency:1"].ST)


def test_parameters_that_do_not_enter_get_zero(platform_study):
    r = platform_study
    dampers = [j for j, v in enumerate(r.variables) if v.startswith(("R_", "Rn_"))]
    ix = r.indices["frequency:1"]  # undamped frequencies ignore damping
    np.testing.assert_array_equal(ix.ST[dampers], 0.0)
    assert np.all(np.abs(ix.S1[dampers]) <= ix.S1_conf[dampers] + 1e-12)
    user = r.indices["front spring"]
    others = [j for j, v in enumerate(r.variables) if v not in ("K_dd", "K_di")]
    np.testing.assert_array_equal(user.ST[others], 0.0)
    # an additive quantity: first-order indices sum to one, each near a half
    assert user.S1.sum() == pytest.approx(1.0, abs=0.05)


def test_platform_indices_are_sensible(platform_study):
    r = platform_study
    assert r.indices["frf:u_dd"].S1.shape == (16, 120)
    ranking = r.ranking("frequency:1")
    assert {ranking[0][0], ranking[1][0]} <= {"K_dd", "K_di", "K_td", "K_ti"}
    ds = r.to_xarray()
    assert ds["sobol_index_curve"].dims == ("index", "curve", "variable", "frequency")
    np.testing.assert_array_equal(ds["sobol_index_curve"].sel(index="ST", curve="frf:u_dd"),
                                  r.indices["frf:u_dd"].ST)
    np.testing.assert_array_equal(ds["sobol_index"].sel(index="S1", quantity="frequency:1"),
                                  r.indices["frequency:1"].S1)


def test_curves_on_different_grids_keep_their_own_frequency_axis():
    from suspension.sensitivity.sobol import Indices, SobolResult

    one = lambda n: Indices(*(np.full((2, n), 0.5),) * 4, coords=np.arange(n, dtype=float))  # noqa: E731
    ds = SobolResult(("K_dd", "R_dd"), {"frf:u_dd": one(3), "frf:u_ss": one(4)}, 64, 0.95,
                     1).to_xarray()
    assert ds["sobol_index_frf_u_ss"].dims == ("index", "variable", "frequency_frf_u_ss")
    assert ds["frequency_frf_u_ss"].size == 4 and "quantity" not in ds.dims


def test_bad_input():
    model = ProbabilisticModel.paper(0.05)
    q = Quantities(["peak:u_dd"])
    with pytest.raises(InputError, match="n_base is 8; it must be an integer >= 32"):
        sobol_indices(model, q, n_base=8)
    with pytest.raises(InputError, match="unknown kind 'max'"):
        Quantities(["max:u_dd"])
    with pytest.raises(InputError, match="'u_xx' is not a DOF"):
        Quantities(["peak:u_xx"])
    bad = Quantities([("vector", lambda p: np.zeros((np.size(p.K_dd), 2)))])
    with pytest.raises(InputError, match="a quantity must be scalar per sample"):
        sobol_indices(model, bad, n_base=32, bootstrap=5)
    r = sobol_indices(ProbabilisticModel.paper({"K_dd": 0.1}),
                      Quantities(["frf:u_dd"], freqs_hz=np.geomspace(1, 10, 5)), n_base=32,
                      bootstrap=5)
    with pytest.raises(InputError, match="is a curve; rank a scalar quantity"):
        r.ranking("frf:u_dd")
    with pytest.raises(InputError, match="no uncertain variable"):
        sobol_indices(ProbabilisticModel.paper(0.0), q, n_base=32)


def _estimate_joined(A, B, AB, bootstrap, rng):
    """The estimator with its per-row contributions built as blocks and joined (as it
    was written before they went in place): the reference of the bits."""
    n, d = A.shape[0], AB.shape[0]
    trailing = A.shape[1:]
    scale = np.concatenate([A, B, AB.reshape((-1,) + trailing)])
    mu, sd = scale.mean(axis=0), scale.std(axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    a, b, ab = ((A - mu) / sd).reshape(n, -1), ((B - mu) / sd).reshape(n, -1), \
        ((AB - mu) / sd).reshape(d, n, -1)
    p = a.shape[1]
    g = np.concatenate([a + b, a * a + b * b,
                        np.moveaxis(b[None] * (ab - a[None]), 0, 1).reshape(n, d * p),
                        np.moveaxis(0.5 * (a[None] - ab) ** 2, 0, 1).reshape(n, d * p)], axis=1)
    draws = rng.integers(0, n, (bootstrap, n))
    W = np.empty((bootstrap + 1, n))
    W[0] = 1.0
    for k in range(bootstrap):
        W[k + 1] = np.bincount(draws[k], minlength=n)
    return (W @ g) / n


@pytest.mark.parametrize("n, d, trailing", [(256, 16, ()), (64, 1, ()), (64, 3, (5,)),
                                            (128, 16, (40,)), (32, 4, (2, 3))])
def test_estimator_sums_are_the_joined_blocks_to_the_bit(n, d, trailing):
    """The in-place contributions give the bootstrap sums of the joined blocks exactly
    (same operations, same memory layout for the product), on outputs spanning
    decades."""
    rng = np.random.default_rng(n + d)
    Y = np.exp(3.0 * rng.standard_normal((n * (d + 2),) + trailing))
    A, B, AB = split_design(Y, d)
    ref = _estimate_joined(A, B, AB, 50, np.random.default_rng(7))
    ix = estimate(A, B, AB, bootstrap=50, rng=np.random.default_rng(7))
    # the point estimates and intervals follow from the sums as estimate() does
    z = norm.ppf(0.975)
    p = int(np.prod(trailing, dtype=int))
    mean_x = ref[:, :p] / 2
    var = ref[:, p:2 * p] / 2 - mean_x**2
    ok = var > np.finfo(float).eps
    var = np.where(ok, var, 1.0)
    st = np.where(ok[:, None, :], ref[:, 2 * p + d * p:].reshape(-1, d, p) / var[:, None, :], 0.0)
    s1 = np.where(ok[:, None, :], ref[:, 2 * p:2 * p + d * p].reshape(-1, d, p) / var[:, None, :],
                  0.0)
    shape = (d,) + trailing
    assert np.array_equal(ix.S1, s1[0].reshape(shape))
    assert np.array_equal(ix.ST, st[0].reshape(shape))
    assert np.array_equal(ix.S1_conf, (z * s1[1:].std(axis=0, ddof=1)).reshape(shape))
    assert np.array_equal(ix.ST_conf, (z * st[1:].std(axis=0, ddof=1)).reshape(shape))
