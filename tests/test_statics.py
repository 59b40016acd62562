"""equilibrium(): the lever rule, spring sag, and consistency with K U = F."""

from __future__ import annotations

import numpy as np
import pytest

from suspension import ParameterError, Parameters, force, matrices
from suspension.solvers.statics import equilibrium


@pytest.mark.parametrize("e_d, e_t", [(0.8, 1.2), (1.5, 0.7)])
def test_axle_loads_follow_the_lever_rule(e_d, e_t):
    """Laterally symmetric platform: each front strut carries M_s g e_t / (2 (e_d + e_t)),
    each front tire that plus its own wheel's weight; likewise at the rear."""
    p = Parameters.paper().replace(e_d=e_d, e_t=e_t)
    eq = equilibrium(p)
    W = p.M_s * p.g
    front, rear = W * e_t / (2 * (e_d + e_t)), W * e_d / (2 * (e_d + e_t))
    np.testing.assert_allclose(eq.strut_compression_m, np.array([front, front, rear, rear]) / p.K_dd, rtol=1e-10)
    wheel = p.M_dd * p.g
    np.testing.assert_allclose(eq.tire_compression_m, (np.array([front, front, rear, rear]) + wheel) / p.Kn_dd,
                               rtol=1e-10)


def test_equilibrium_with_loads_and_road_solves_K_U_F():
    p = Parameters.paper().replace(K_dd=[1.4e5, 1.7e5], b_ti=[0.9, 1.1])
    loads = {"F_ss": -2e4, "M_xx": 500.0}
    z0 = {"z0_dd": 0.05}
    eq = equilibrium(p, loads=loads, z0=z0)
    M, R, K = matrices(p)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", K, eq.U), force(p, loads=loads, z0=z0), rtol=1e-10, atol=1e-6)
    # a bump of 5 cm under the right front tire lifts that wheel by nearly as much
    flat = equilibrium(p, loads=loads)
    lift = eq.U[:, 0] - flat.U[:, 0]
    assert np.all((lift > 0.03) & (lift < 0.05))
    np.testing.assert_allclose(eq.tire_compression_m[:, 0] - flat.tire_compression_m[:, 0],
                               0.05 - lift, rtol=1e-10)


# -- issue 10: platforms no solver can trust, and equilibria that are not physical ----
CORNERS = ("dd", "di", "td", "ti")


def _solvers():
    from suspension import frf, modes, transient
    from suspension.solvers.frf import PAPER_LOAD

    t = np.linspace(0.0, 0.1, 11)
    return {
        "modes": lambda p: modes(p),
        "frf": lambda p: frf(p, [0.5, 5.0], load=PAPER_LOAD),
        "transient": lambda p: transient(p, t),
        "equilibrium": lambda p: equilibrium(p),
    }


@pytest.mark.parametrize("solver", ["modes", "frf", "transient", "equilibrium"])
@pytest.mark.parametrize(
    "change, message",
    [
        ({"K_dd": 1e300}, r"the stiffness matrix K is ill-conditioned: condition number inf "
                          r"\(numerically singular\) > 1e\+12; its largest diagonal entry "
                          r"K\[u_dd, u_dd\] = 1e\+300 N/m comes mostly from K_dd = 1e\+300 N/m"),
        ({"M_dd": 1e-300}, r"the mass matrix M is ill-conditioned: condition number 1.6e\+304 > "
                           r"1e\+12, from M_s = 1.6e\+04 kg down to M_dd = 1e-300 kg"),
        ({f"b_{c}": 1e-300 for c in CORNERS},
         r"M, R and K cannot be evaluated: a denominator underflows to 0; the smallest "
         r"parameters are b_dd = 1e-300 m, b_di = 1e-300 m"),
        ({"K_dd": 1e308, "Kn_dd": 1e308}, r"M, R and K overflow: the largest parameters are "
                                          r"K_dd = 1e\+308 N/m, Kn_dd = 1e\+308 N/m"),
        ({"e_d": 1e200}, r"M, R and K overflow: the largest parameter is e_d = 1e\+200 m"),
        ({**{f"M_{c}": 1e-300 for c in CORNERS}, "M_s": 1e-300, "I_xx": 1e-300, "I_yy": 1e-300},
         r"time scales are too far apart for the solvers: .*condition number 1.53e\+306 > "
         r"1e\+12; the fastest, omega\^2 = K/M = 1.36e\+306 1/s\^2 of u_dd, comes from "
         r"Kn_dd = 1.21e\+06 N/m over M_dd = 1e-300 kg"),
        ({f"R_{c}": 1e300 for c in CORNERS}, r"time scales .* the fastest, the damping rate "
                                             r"R/M = 2.86e\+297 1/s of u_dd, comes from R_dd"),
        ({**{f"K_{c}": 1e-300 for c in CORNERS}, **{f"Kn_{c}": 1e-300 for c in CORNERS}},
         r"time scales .*the slowest, omega\^2 = K/M = 2.5e-304 1/s\^2 of u_ss, comes from "
         r"K_dd = 1e-300 N/m over M_s = 1.6e\+04 kg"),
    ],
)
def test_ill_conditioned_platforms_are_refused_by_every_solver(solver, change, message):
    with pytest.raises(ParameterError, match=message):
        _solvers()[solver](Parameters.paper().replace(**change))


def test_conditioning_names_the_first_bad_sample():
    from suspension.model.conditioning import check_conditioning

    p = Parameters.paper().replace(K_dd=[1.5e5, 1.6e5, 1e300, 1e300])
    with pytest.raises(ParameterError, match=r"K is ill-conditioned in sample 2: condition number"):
        equilibrium(p)
    p = p.replace(M_di=[350, 350, 1e-300, 350])
    M, R, K = matrices(p)
    assert M.shape == (4, 7, 7)
    with pytest.raises(ParameterError, match=r"M is ill-conditioned in sample 2: condition number "
                                             r"1.6e\+304 > 1e\+12, from M_s = 1.6e\+04 kg down "
                                             r"to M_di = 1e-300 kg"):
        check_conditioning(p, M, K, R)
    ok = Parameters.paper().replace(K_dd=[1.5e5, 1.6e5])
    check_conditioning(ok, *matrices(ok)[::2])  # (n, 7, 7) batches that are fine pass


def test_sampled_platforms_pass_the_conditioning_check():
    """Gamma samples at the largest dispersion on all 16 variables are all accepted."""
    from suspension import modes
    from suspension.uncertainty.parametric import DELTA_MAX, ProbabilisticModel

    p = ProbabilisticModel.paper(DELTA_MAX).sample(2000, seed=3)
    assert np.all(np.isfinite(modes(p).freqs_hz))


@pytest.mark.parametrize(
    "change, loads, message",
    [
        ({"Ln_dd": 0.0}, None,
         r"at equilibrium the right front corner mass \(dd\) rests 0.0361 m below the road under "
         r"it: its tire is compressed by 0.0361 m, more than its free length Ln_dd = 0 m; look at "
         r"Ln_dd, the tire stiffness Kn_dd = 1.207e\+06 N/m and the load it carries"),
        ({"L_td": 0.0}, None,
         r"the plate rests 0.0883 m below the right rear corner mass \(td\): the suspension "
         r"spring is compressed by 0.0883 m, more than its free length L_td = 0 m; look at L_td, "
         r"the spring stiffness K_td = 1.579e\+05 N/m"),
        ({}, {"F_ss": 3e5},
         r"the right front tire \(dd\) is in tension: stretched 0.0327 m beyond its free length "
         r"Ln_dd = 0.2 m, it would pull the wheel down with 3.948e\+04 N, but tires carry no "
         r"tension; look at the loads and road given, the spring balance across the diagonals "
         r"\(K_dd = .* against K_ti = "),
        ({"g": 0.0, "L_dd": 0.0, "Ln_dd": 0.0}, None, r"the right front tire \(dd\) is in tension"),
        ({"K_dd": [1.5e5, 1.5e4]}, None, r"^sample 1: at equilibrium the plate rests 0.511 m below "
                                         r"the right front corner mass \(dd\)"),
    ],
)
def test_unphysical_equilibria_are_refused(change, loads, message):
    p = Parameters.paper().replace(**change)
    with pytest.raises(ParameterError, match=message):
        equilibrium(p, loads=loads)
    eq = equilibrium(p, loads=loads, check=False)  # the linear solution, on request
    assert np.all(np.isfinite(eq.U))


def test_weightless_platform_rests_at_its_free_lengths():
    eq = equilibrium(Parameters.paper().replace(g=0.0))  # compressions 0 up to round-off
    np.testing.assert_allclose(eq.tire_compression_m, 0.0, atol=1e-12)


def test_transient_and_sampled_platforms_skip_the_physical_check():
    """transient() needs U_S for its split whatever the physics, and Gamma samples at the
    largest dispersion cross the physical limits legitimately (see equilibrium's notes)."""
    from suspension import transient
    from suspension.uncertainty.parametric import DELTA_MAX, ProbabilisticModel

    p = ProbabilisticModel.paper(DELTA_MAX).sample(500, seed=3)
    eq = equilibrium(p, check=False)
    assert np.any(eq.strut_compression_m > 0.5)  # some soft struts sag past L = 0.5 m
    r = transient(p, np.linspace(0.0, 0.05, 51), U0="static")
    np.testing.assert_allclose(r.U[:, -1], eq.U, rtol=1e-9, atol=1e-12)  # at rest in U_S
    with pytest.raises(ParameterError, match=r"^sample \d+: at equilibrium"):
        equilibrium(p)
