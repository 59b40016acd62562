"""The maximum-entropy model: moments, laws, samplers, streams and refusals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from suspension import DispersionError, InputError, Parameters
from suspension.uncertainty.parametric import BLOCK, DELTA_MAX, PAPER_VARIABLES, ProbabilisticModel


def test_paper_variables_in_paper_order():
    m = ProbabilisticModel.paper(0.05)
    assert m.variables == PAPER_VARIABLES
    assert PAPER_VARIABLES[8:12] == ("Rn_dd", "Rn_di", "Rn_td", "Rn_ti")  # V9-V12
    assert PAPER_VARIABLES[12:] == ("R_dd", "R_di", "R_td", "R_ti")  # V13-V16
    assert m.shape("K_dd") == pytest.approx(400.0)
    assert m.scale("K_dd") == pytest.approx(157913 * 0.0025)


def test_printed_density_is_the_gamma_law():
    """Eq. (10) evaluated as printed equals scipy's Gamma(1/delta^2, mean delta^2)."""
    m = ProbabilisticModel.paper(0.3)
    v = np.linspace(1e3, 4e5, 200)
    np.testing.assert_allclose(m.pdf("K_td", v), m.distribution("K_td").pdf(v), rtol=1e-10)
    assert m.pdf("K_td", [-1.0, 0.0]).tolist() == [0.0, 0.0]


@pytest.mark.parametrize("sampler", ["mc", "lhs", "sobol"])
@pytest.mark.parametrize("delta", [0.05, DELTA_MAX])
def test_sample_means_and_dispersions(sampler, delta):
    """Tolerances from the sample size: the mean of N draws has standard error
    delta*mean/sqrt(N); the sample coefficient of variation has relative standard
    error about sqrt((2 + 6 delta^2) / (4 N)) (Gamma excess kurtosis 6 delta^2).
    Four standard errors each (designs do better than that)."""
    n = 4000
    m = ProbabilisticModel.paper(delta)
    values = m.sample_values(0, n, seed=11, sampler=sampler, n_total=n)
    nominal = np.array([getattr(m.mean, v) for v in m.variables])
    mean_err = np.abs(values.mean(axis=0) / nominal - 1)
    assert np.all(mean_err < 4 * delta / np.sqrt(n))
    cov = values.std(axis=0, ddof=1) / values.mean(axis=0)
    assert np.all(np.abs(cov / delta - 1) < 4 * np.sqrt((2 + 6 * delta**2) / (4 * n)))


def test_kolmogorov_smirnov_against_scipy_gamma():
    m = ProbabilisticModel.paper({"K_dd": 0.2, "Rn_ti": DELTA_MAX, "R_di": 0.05})
    values = m.sample_values(0, 3000, seed=5)
    for j, name in enumerate(m.variables):
        p = stats.kstest(values[:, j], m.distribution(name).cdf).pvalue
        assert p > 1e-3, (name, p)


def test_latin_hypercube_is_stratified():
    m = ProbabilisticModel.paper(0.1)
    u = m.uniforms(0, 200, seed=3, sampler="lhs", n_total=200)
    for j in range(u.shape[1]):
        assert sorted(np.floor(u[:, j] * 200).astype(int)) == list(range(200))


@pytest.mark.parametrize("sampler", ["mc", "lhs", "sobol"])
def test_streams_do_not_depend_on_how_samples_are_requested(sampler):
    m = ProbabilisticModel.paper(0.1)
    n = 3 * BLOCK + 17
    whole = m.sample_values(0, n, seed=9, sampler=sampler, n_total=n)
    pieces = np.concatenate([m.sample_values(a, min(a + 101, n), 9, sampler, n)
                             for a in range(0, n, 101)])
    np.testing.assert_array_equal(whole, pieces)
    other = m.sample_values(0, n, seed=10, sampler=sampler, n_total=n)
    assert not np.array_equal(whole, other)


def test_other_parameters_can_be_uncertain():
    m = ProbabilisticModel(Parameters.paper(), {"M_s": 0.1, "e_d": 0.02, "K_dd": 0.05})
    assert m.variables == ("K_dd", "M_s", "e_d")
    p = m.sample(500, seed=1)
    assert p.n_samples == 500 and abs(np.mean(p.M_s) / 16000 - 1) < 4 * 0.1 / np.sqrt(500)
    assert p.K_di == 157913.0  # not declared: deterministic


@pytest.mark.parametrize(
    "dispersions, message",
    [
        ({"K_dd": 0.6}, r"delta for K_dd is 0.6; it must lie in \[0, 1/sqrt\(3\)\]"),
        ({"R_ti": -0.1}, r"delta for R_ti is -0.1"),
        ({"K_front": 0.1}, r"unknown variable 'K_front'"),
        ({"g": 0.1}, r"g cannot be uncertain"),
        ({"Rn_dd": "big"}, r"delta for Rn_dd is 'big'"),
    ],
)
def test_bad_dispersions(dispersions, message):
    with pytest.raises(DispersionError, match=message):
        ProbabilisticModel(Parameters.paper(), dispersions)


def test_zero_mean_needs_zero_dispersion():
    release = Parameters.paper().replace(Rn_dd=0.0)
    with pytest.raises(DispersionError, match="Rn_dd has mean 0"):
        ProbabilisticModel(release, {"Rn_dd": 0.05})
    assert ProbabilisticModel(release, {"Rn_dd": 0.0}).variables == ()


def test_bad_sampling_requests():
    m = ProbabilisticModel.paper(0.05)
    with pytest.raises(InputError, match="n_samples is 0"):
        m.sample(0, seed=1)
    with pytest.raises(InputError, match="sampler is 'halton'"):
        m.sample(10, seed=1, sampler="halton")


@pytest.mark.parametrize(
    "dispersions, message",
    [
        ({"K_dd": "0.05"}, r"delta for K_dd is '0.05'; it must be a number in \[0, 1/sqrt\(3\)\]"),
        ({"K_dd": True}, r"delta for K_dd is True; it must be a number"),
        ({"K_dd": None}, r"delta for K_dd is None"),
        ({"K_dd": np.array([0.1, 0.2])}, r"delta for K_dd is array\(\[0.1, 0.2\]\)"),
        ({"K_dd": float("nan")}, r"delta for K_dd is nan; it must lie in"),
        ({"K_dd": 1e-200}, r"delta for K_dd is 1e-200; it must be 0 \(deterministic\) or at "
                           r"least 1e-12"),
        ({3: 0.1}, r"unknown variable 3"),
    ],
)
def test_dispersions_refuse_numbers_as_text_booleans_and_tiny_deltas(dispersions, message):
    with pytest.raises(DispersionError, match=message):
        ProbabilisticModel(Parameters.paper(), dispersions)


def test_dispersions_must_be_a_mapping():
    with pytest.raises(DispersionError, match=r"dispersions is \[\('K_dd', 0.1\)\]; it must be a "
                                              r"mapping"):
        ProbabilisticModel(Parameters.paper(), [("K_dd", 0.1)])


@pytest.mark.parametrize(
    "seed, message",
    [
        (2**63, r"seed is 9223372036854775808; it must be an integer in \[0, 2\*\*63 - 1\]"),
        (2**64, r"seed is 18446744073709551616"),
        (np.uint64(2**64 - 1), r"seed is np.uint64\(18446744073709551615\)"),
        (-1, r"seed is -1"),
        (True, r"seed is True"),
        (1.0, r"seed is 1.0"),
        ("1", r"seed is '1'"),
    ],
)
def test_seeds_must_fit_a_netcdf_int64(seed, message):
    from suspension.uncertainty.parametric import check_seed

    with pytest.raises(InputError, match=message):
        check_seed(seed)


def test_largest_seed_is_accepted_and_samples():
    from suspension.uncertainty.parametric import SEED_MAX, check_seed

    assert check_seed(SEED_MAX) == 2**63 - 1 and check_seed(np.int64(7)) == 7
    m = ProbabilisticModel.paper(0.05)
    assert m.sample(3, seed=SEED_MAX).n_samples == 3
    with pytest.raises(InputError, match=r"seed is 9223372036854775808"):
        m.sample(3, seed=SEED_MAX + 1)  # the sampler checks its seed too


def test_accessors_and_samplers_refuse_bad_arguments():
    m = ProbabilisticModel.paper(0.05)
    with pytest.raises(DispersionError, match=r"unknown variable 'K_xx'"):
        m.delta("K_xx")
    with pytest.raises(DispersionError, match=r"M_s is deterministic \(delta = 0\)"):
        m.shape("M_s")  # was a ZeroDivisionError
    with pytest.raises(InputError, match=r"start is '0'; sample indices must be integers"):
        m.sample(3, seed=1, start="0")
    with pytest.raises(InputError, match=r"sampler is \['mc'\]"):
        m.sample(3, seed=1, sampler=["mc"])
    with pytest.raises(InputError, match=r"values has shape \(3, 2\); it must be \(n, 16\)"):
        m.parameters(np.zeros((3, 2)))
    with pytest.raises(InputError, match=r"u is \[\['0.5'\]\]"):
        m.quantile([["0.5"]])
    with pytest.raises(InputError, match=r"n_total is 2; it must be an integer >= 3"):
        m.sample_values(0, 3, seed=1, sampler="lhs", n_total=2)
