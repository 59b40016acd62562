"""The independent multibody check (the paper's Fig. 2, with Exudyn instead of Working Model 3D)."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import asymmetric
from suspension import matrices
from suspension.solvers.transient import transient

pytest.importorskip("exudyn")
from suspension.solvers.multibody import exudyn_linearised, exudyn_transient  # noqa: E402

T5 = np.linspace(0.0, 5.0, 2501)
NO_TIRE_DAMPING = {f"Rn_{c}": 0.0 for c in ("dd", "di", "td", "ti")}


def _relative_errors(params, t=T5):
    ours = transient(params, t).U
    theirs = exudyn_transient(params, t, step_s=2e-4).U
    peak = np.abs(ours).max(axis=0)
    # A DOF that does not move (roll of the laterally symmetric paper platform)
    # is compared absolutely, against 1e-9 rad.
    return np.abs(theirs - ours).max(axis=0) / np.maximum(peak, 1e-7), peak


def test_release_of_paper_platform_agrees_within_one_percent(release):
    err, peak = _relative_errors(release)
    assert peak[4] > 0.5  # the plate rises by more than half a metre: a real test
    assert np.all(err < 0.01), dict(zip(range(7), err))


def test_release_of_asymmetric_platform_agrees_within_one_percent():
    p = asymmetric(np.random.default_rng(11)).replace(**NO_TIRE_DAMPING)
    err, peak = _relative_errors(p)
    assert peak[5] > 0.01  # it rolls as well as pitches
    assert np.all(err < 0.01), dict(zip(range(7), err))


def test_remaining_gap_is_geometric_nonlinearity(release):
    """Halving every motion (free lengths and gravity) quarters the relative gap
    of the pitch. The linearisation drops no quadratic term (the first neglected
    term of sin(phi) is phi^3/6), so the gap of a correct linear model is cubic
    in amplitude and its relative size quadratic: finite rotations, not a
    modelling error."""
    t = np.linspace(0.0, 2.0, 1001)
    small = release.replace(g=release.g / 2, **{f"{k}_{c}": getattr(release, f"{k}_{c}") / 2
                                                for k in ("L", "Ln") for c in ("dd", "di", "td", "ti")})
    big_err, _ = _relative_errors(release, t)
    small_err, _ = _relative_errors(small, t)
    assert small_err[6] / big_err[6] == pytest.approx(0.25, rel=0.15)


@pytest.mark.parametrize("seed", [None, 3])
def test_exudyn_linearisation_equals_our_matrices(seed):
    p = asymmetric(np.random.default_rng(seed)) if seed is not None else release_params()
    lin = exudyn_linearised(p)
    M, R, K = matrices(p)
    np.testing.assert_allclose(lin.M, M, rtol=1e-10, atol=1e-9 * np.abs(M).max())
    np.testing.assert_allclose(lin.K, K, rtol=1e-8, atol=1e-8 * np.abs(K).max())
    np.testing.assert_allclose(lin.D, R, rtol=1e-8, atol=1e-8 * np.abs(R).max())


def release_params():
    from suspension import Parameters

    return Parameters.paper()


def test_applied_loads_map_to_the_same_generalised_forces():
    """Corner forces, a plate force, roll and pitch moments on an asymmetric platform.

    Compared is the part of the response the loads cause (loaded minus unloaded
    run, in each engine), at a quarter of the release amplitude so that finite
    rotations stay small. Together the loads agree within 1 % of that part's
    peak; one at a time, where the load-induced part is small beside the
    release, within 10 %; a wrong sign or axis would be off by 100 % or more."""
    p = asymmetric(np.random.default_rng(4)).replace(**NO_TIRE_DAMPING)
    p = p.replace(g=p.g / 4, **{f"{k}_{c}": getattr(p, f"{k}_{c}") / 4
                                for k in ("L", "Ln") for c in ("dd", "di", "td", "ti")})
    t = np.linspace(0.0, 3.0, 1501)
    ours0 = transient(p, t).U
    theirs0 = exudyn_transient(p, t, step_s=2e-4).U
    every = {"F_di": 3e3, "F_ti": -2e3, "F_ss": -4e4, "M_xx": 6e3, "M_yy": -8e3}
    for loads, tol in [(every, 0.01)] + [({k: v}, 0.10) for k, v in every.items()]:
        ours = transient(p, t, loads=loads).U - ours0
        theirs = exudyn_transient(p, t, loads=loads, step_s=2e-4).U - theirs0
        err = np.abs(theirs - ours).max(axis=0) / np.abs(ours).max(axis=0)
        assert np.all(err < tol), (loads, err)


# --- Anti-roll bars (issue 12) ------------------------------------------------

BARS = {"K_arb_d": 3.0e5, "K_arb_t": 1.5e5}  # N m/rad
NO_BARS = {"K_arb_d": 0.0, "K_arb_t": 0.0}
NO_DAMPING = {f"{k}_{c}": 0.0 for k in ("R", "Rn") for c in ("dd", "di", "td", "ti")}
#: An asymmetric start about the static equilibrium: unequal corners (m), heave
#: (m), a roll of 0.01 rad and a pitch of -0.004 rad.
KICK = np.array([0.02, -0.015, -0.01, 0.012, 0.01, 0.01, -0.004])


@pytest.mark.parametrize("seed", [None, 3])
def test_exudyn_linearisation_with_anti_roll_bars_equals_our_matrices(seed):
    base = asymmetric(np.random.default_rng(seed)) if seed is not None else release_params()
    p = base.replace(**BARS)
    lin = exudyn_linearised(p)
    M, R, K = matrices(p)
    assert lin.K_exudyn.shape == (38, 38)  # roll frame (7) and two axles (6 each) added
    np.testing.assert_allclose(lin.M, M, rtol=1e-10, atol=1e-9 * np.abs(M).max())
    np.testing.assert_allclose(lin.K, K, rtol=1e-8, atol=1e-8 * np.abs(K).max())
    np.testing.assert_allclose(lin.D, R, rtol=1e-8, atol=1e-8 * np.abs(R).max())
    # the bars are in K, far beyond the tolerance: K_arb / track^2 on the corners
    bars_only = K - matrices(base)[2]
    assert np.abs(bars_only).max() > 1e-2 * np.abs(K).max()


def test_without_anti_roll_bars_the_model_has_no_bar_items():
    assert exudyn_linearised(release_params()).K_exudyn.shape == (19, 19)


def _about_equilibrium(params, t, dU0=None, kick=KICK):
    """Both engines from ``U_S + kick`` (our static equilibrium), minus ``U_S``."""
    U_S = transient(params, t[:2]).U_static
    ours = transient(params, t, U0=U_S + kick, dU0=dU0).U - U_S
    theirs = exudyn_transient(params, t, U0=U_S + kick, dU0=dU0, step_s=2e-4).U - U_S
    return ours, theirs


def test_release_with_anti_roll_bars_from_asymmetric_start_agrees_within_one_percent():
    """Released from an asymmetric start, within 1 % of each peak.

    Both bars on the asymmetric platform of the release test above (its static
    angles are below 0.01 rad), released at rest from its static equilibrium
    plus ``KICK``. Compared is the motion about the equilibrium: every DOF's
    largest difference over 3 s, relative to that DOF's peak, is below 1 %
    (measured: 0.054 % at most, in pitch; 0.19 % for the same start without
    bars). The bars matter: our response without them differs by more than 5 %
    of every DOF's peak and by 30 % in roll (measured: 6-50 %), so an Exudyn
    model whose bars did nothing would fail."""
    t = np.linspace(0.0, 3.0, 1501)
    base = asymmetric(np.random.default_rng(11)).replace(**NO_TIRE_DAMPING)
    ours, theirs = _about_equilibrium(base.replace(**BARS), t)
    peak = np.abs(ours).max(axis=0)
    assert peak[5] >= 0.01 and np.all(peak > 1e-3)
    err = np.abs(theirs - ours).max(axis=0) / peak
    assert np.all(err < 0.01), dict(zip(range(7), err))
    U_S0 = transient(base, t[:2]).U_static
    without = transient(base, t, U0=U_S0 + KICK).U - U_S0
    effect = np.abs(without - ours).max(axis=0) / peak
    assert np.all(effect > 0.05) and effect[5] > 0.30, dict(zip(range(7), effect))


def test_initial_velocities_map_to_the_same_motion():
    """``dU0`` (corner, heave, roll and pitch rates) reaches Exudyn's nodes,
    Euler parameters and the bars' axles consistently: within 0.1 %."""
    t = np.linspace(0.0, 1.5, 751)
    p = asymmetric(np.random.default_rng(11)).replace(**NO_TIRE_DAMPING, **BARS)
    dU0 = np.array([0.1, -0.2, 0.15, -0.05, 0.05, 0.1, -0.08])
    ours, theirs = _about_equilibrium(p, t, dU0=dU0, kick=np.zeros(7))
    err = np.abs(theirs - ours).max(axis=0) / np.abs(ours).max(axis=0)
    assert np.all(err < 1e-3), dict(zip(range(7), err))


def test_anti_roll_bar_moment_reaches_the_plate_about_the_inertial_x_axis():
    """The bars' generalised forces are those of their energy, not only near U = 0.

    At rest at 0.05 rad of roll and 0.3 rad of pitch, with unequal corners and no
    damping, the bars change only the initial accelerations: by the pair
    ``+-T / (track M_c)`` at the corners and ``-(T_d + T_t) / I`` in roll, with
    ``I = I_xx cos^2 + I_zz sin^2`` of the pitch and none in heave or pitch.
    A torsion spring measured about the pitched plate's x axis would be 4.5 %
    weak here (cos 0.3); Exudyn agrees within 1e-4 (measured 3e-6)."""
    p = release_params().replace(**NO_DAMPING, **BARS)
    roll, pitch = 0.05, 0.3
    U0 = np.array([0.01, 0.03, -0.02, 0.0, 0.0, roll, pitch])
    t = np.array([0.0, 1e-4])
    moved = {k: exudyn_transient(p.replace(**bars), t, U0=U0, step_s=1e-6).U[1] - U0
             for k, bars in (("with", BARS), ("without", NO_BARS))}
    acc = 2.0 * (moved["with"] - moved["without"]) / t[1] ** 2
    track_d, track_t = p.b_dd + p.b_di, p.b_td + p.b_ti
    T_d = p.K_arb_d * (roll - (U0[1] - U0[0]) / track_d)
    T_t = p.K_arb_t * (roll - (U0[3] - U0[2]) / track_t)
    I_roll = p.I_xx * np.cos(pitch) ** 2 + (p.I_xx + p.I_yy) * np.sin(pitch) ** 2
    expected = np.array([-T_d / track_d / p.M_dd, T_d / track_d / p.M_di,
                         -T_t / track_t / p.M_td, T_t / track_t / p.M_ti,
                         0.0, -(T_d + T_t) / I_roll, 0.0])
    np.testing.assert_allclose(acc, expected, rtol=0, atol=1e-4 * np.abs(expected).max())


def _roll_frequency(params):
    lin = exudyn_linearised(params)
    w2, V = np.linalg.eig(np.linalg.solve(lin.M, lin.K))
    energy = V * (lin.M @ V)
    roll_mode = np.argmax(energy[5] / energy.sum(axis=0))  # most of its energy in roll
    return np.sqrt(w2[roll_mode].real) / (2 * np.pi)


def test_anti_roll_bars_stiffen_the_roll_mode():
    """The paper's platform rolls at 1.19 Hz; the bars raise that to 1.49 Hz."""
    without, with_bars = (_roll_frequency(release_params().replace(**b)) for b in (NO_BARS, BARS))
    assert without == pytest.approx(1.19, abs=0.01)
    assert with_bars > 1.2 * without
