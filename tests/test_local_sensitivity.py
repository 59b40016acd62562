"""Local sensitivities by CasADi AD against central finite differences of the NumPy model."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from helpers import asymmetric
from suspension import PAPER_LOAD, PARAMETER_NAMES, InputError, Parameters, frf, modes
from suspension.sensitivity.local import local_sensitivity

QUANTITIES = ["frequency:1", "frequency:3", "frequency:6", "frf:u_dd@5.0", "frf:u_ss@0.9",
              "peak:u_dd", "peak:u_ss", "peak_frequency:u_ss"]


def _peak_numpy(p, dof):
    """Peak of |H| by bounded scalar search on the NumPy FRF (independent of CasADi)."""
    grid = np.geomspace(0.1, 30, 2000)
    mag = np.abs(frf(p, grid, load=PAPER_LOAD).H[:, dof])
    i = int(np.argmax(mag))
    res = minimize_scalar(lambda f: -abs(frf(p, [f], load=PAPER_LOAD).H[0, dof]),
                          bounds=(grid[i - 1], grid[i + 1]), method="bounded",
                          options={"xatol": 1e-12})
    return res.x, -res.fun


def _numpy_quantity(p, q):
    kind, arg = q.split(":")
    if kind == "frequency":
        return modes(p).freqs_hz[int(arg) - 1]
    if kind == "frf":
        dof, f = arg.split("@")
        return abs(frf(p, [float(f)], load=PAPER_LOAD).H[0, ("u_dd", "u_di", "u_td", "u_ti", "u_ss").index(dof)])
    f_star, peak = _peak_numpy(p, ("u_dd", "u_di", "u_td", "u_ti", "u_ss").index(arg))
    return peak if kind == "peak" else f_star


@pytest.mark.parametrize("params", [Parameters.paper(), asymmetric(np.random.default_rng(8))],
                         ids=["paper", "asymmetric"])
def test_ad_matches_central_differences(params):
    r = local_sensitivity(params, QUANTITIES)
    check = ["K_dd", "Kn_td", "R_di", "Rn_ti", "M_s", "I_yy", "e_d", "b_ti", "M_dd"]
    for qi, q in enumerate(QUANTITIES):
        if q.startswith("peak"):
            # the bounded search resolves the peak to ~1e-12 in f; its value is smooth
            h_rel, tol = 1e-4, 1e-5
        else:
            h_rel, tol = 1e-5, 1e-6
        assert r.values[qi] == pytest.approx(_numpy_quantity(params, q), rel=1e-9)
        scale = np.abs(r.gradient[qi] * params.as_array()[0]).max()
        for name in check:
            j = PARAMETER_NAMES.index(name)
            v = getattr(params, name)
            # central differences with one Richardson step (error O(h^4)): the
            # nearly repeated wheel-hop frequencies of the symmetric platform curve
            # too sharply for plain central differences at this step
            def central(h):
                up = _numpy_quantity(params.replace(**{name: v + h}), q)
                down = _numpy_quantity(params.replace(**{name: v - h}), q)
                return (up - down) / (2 * h)

            h = h_rel * v
            fd = (4 * central(h / 2) - central(h)) / 3
            # relative to the quantity's largest normalised sensitivity
            assert abs(fd - r.gradient[qi, j]) * v <= tol * scale, (q, name, fd, r.gradient[qi, j])


def test_elasticities_and_ranking():
    r = local_sensitivity(Parameters.paper(), ["frequency:1", "peak:u_dd"])
    # a spring-mass frequency scales as sqrt(k/m): elasticities of the stiffnesses
    # add to +1/2 and of the masses to -1/2 (dimensional analysis)
    e = dict(zip(r.parameters, r.elasticity[0]))
    stiff = sum(v for k, v in e.items() if k.startswith(("K_", "Kn_")))
    mass = sum(v for k, v in e.items() if k.startswith(("M_", "I_")))
    assert stiff == pytest.approx(0.5, abs=1e-9) and mass == pytest.approx(-0.5, abs=1e-9)
    assert r.ranking("peak:u_dd")[0][0] == "Kn_dd"


def test_bad_input():
    p = Parameters.paper()
    with pytest.raises(InputError, match="'u_zz' is not a DOF"):
        local_sensitivity(p, ["frf:u_zz"])
    with pytest.raises(InputError, match="the mode must be 1..7"):
        local_sensitivity(p, ["frequency:²"])
    with pytest.raises(InputError, match="the mode must be 1..7"):
        local_sensitivity(p, ["frequency:9"])
    with pytest.raises(InputError, match="not samples"):
        local_sensitivity(p.replace(K_dd=[1e5, 2e5]), ["frequency:1"])
    with pytest.raises(InputError, match="unknown kind 'rms'"):
        local_sensitivity(p, ["rms:u_dd"])


def test_a_frf_curve_reads_as_in_the_sobol_quantities():
    """``frf:u_dd`` is the whole curve in both consumers: here one entry per frequency of
    the grid, each equal to ``frf:u_dd@F``."""
    from suspension import Parameters

    p = Parameters.paper()
    f = np.array([1.0, 5.0, 12.0])
    curve = local_sensitivity(p, ["frf:u_dd"], freqs_hz=f)
    assert curve.quantities == ("frf:u_dd@1", "frf:u_dd@5", "frf:u_dd@12")
    points = local_sensitivity(p, ["frf:u_dd@1", "frf:u_dd@5", "frf:u_dd@12"])
    np.testing.assert_array_equal(curve.gradient, points.gradient)
    np.testing.assert_array_equal(curve.values, points.values)


def test_any_analysis_by_central_differences_agrees_with_ad():
    """An Analysis (here the quantities' own) differentiated by central differences in
    one batch agrees with CasADi's AD of the same quantities."""
    from suspension import Parameters
    from suspension.sensitivity.quantities import Quantities

    p = Parameters.paper()
    ad = local_sensitivity(p, ["frequency:1", "frequency:2"])  # simple eigenvalues
    fd = local_sensitivity(p, Quantities(["frequency:1", "frequency:2"]))
    assert fd.quantities == ("frequency:1", "frequency:2")
    np.testing.assert_allclose(fd.values, ad.values, rtol=1e-12)
    scale = np.abs(ad.gradient).max(axis=1, keepdims=True)
    np.testing.assert_allclose(fd.gradient / scale, ad.gradient / scale, atol=1e-6)


def test_ride_measures_have_elasticities():
    from suspension import Parameters, RideAnalysis

    r = local_sensitivity(Parameters.paper(), RideAnalysis("C", 20.0))
    assert r.quantities[0] == "a_w" and r.gradient.shape == (13, len(Parameters.paper().names)) == (13, 40)
    # comfort: a softer suspension spring rides softer (positive elasticity of a_w in K)
    assert dict(r.ranking("a_w"))["K_dd"] > 0
    # the rear tire's dynamic load relative to its static load falls with more rear mass
    assert dict(r.ranking("tire_load_td"))["M_s"] < 0
