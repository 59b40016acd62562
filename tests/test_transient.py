"""transient(): against solve_ivp, CasADi's CVODES, closed forms, and its input checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from helpers import asymmetric
from suspension import InputError, force, matrices
from suspension.model.equations import road_input_matrices
from suspension.solvers.transient import transient


def _ivp(params, t, forcing, x0=None):
    """Reference: DOP853 at tight tolerance on M U'' + R U' + K U = forcing(t)."""
    M, R, K = matrices(params)
    Minv = np.linalg.inv(M)

    def rhs(tt, x):
        return np.concatenate([x[7:], Minv @ (forcing(tt) - R @ x[7:] - K @ x[:7])])

    x0 = np.zeros(14) if x0 is None else x0
    sol = solve_ivp(rhs, (t[0], t[-1]), x0, t_eval=t, method="DOP853", rtol=1e-11, atol=1e-13)
    assert sol.success
    return sol.y[:7].T, sol.y[7:].T


def test_release_matches_solve_ivp(release):
    t = np.linspace(0.0, 5.0, 2001)
    r = transient(release, t, derivatives=True)
    F = force(release)
    U, dU = _ivp(release, t, lambda tt: F)
    peak = np.abs(U).max(axis=0)
    assert np.abs(r.U - U).max() < 1e-9 * peak.max()
    assert np.abs(r.dU - dU).max() < 1e-8 * np.abs(dU).max()
    # The release starts from U(0) = 0 and settles towards the static equilibrium.
    np.testing.assert_array_equal(r.U[0], 0.0)
    assert np.abs(r.U[-1] - r.U_static).max() < 0.02 * peak.max()


@pytest.mark.parametrize("seed", [0, 1])
def test_loads_and_road_on_asymmetric_platform_match_solve_ivp(seed):
    rng = np.random.default_rng(seed)
    p = asymmetric(rng)
    t = np.linspace(0.0, 3.0, 1501)
    # Piecewise-linear inputs (exact under a first-order hold): a load ramp on the
    # left rear mass, a pitch moment, and a road bump under the right front tire.
    loads = np.zeros((t.size, 7))
    loads[:, 3] = 2000.0 * np.clip(t - 0.5, 0.0, 1.0)
    loads[:, 6] = 1500.0
    z0 = np.zeros((t.size, 4))
    z0[:, 0] = 0.02 * np.interp(t, [0.0, 1.0, 1.1, 1.2, 3.0], [0.0, 0.0, 1.0, 0.0, 0.0])
    dz0 = np.gradient(z0, t, axis=0)
    U0 = rng.normal(scale=0.01, size=7)
    r = transient(p, t, U0=U0, loads=loads, z0=z0, dz0=dz0)
    F = force(p)
    Kz, Rz = road_input_matrices(p)
    # dz0 from np.gradient is piecewise constant between kinks; give the reference
    # the same piecewise-linear interpolant of every input.
    def forcing(tt):
        L = np.array([np.interp(tt, t, loads[:, j]) for j in range(7)])
        z = np.array([np.interp(tt, t, z0[:, j]) for j in range(4)])
        dz = np.array([np.interp(tt, t, dz0[:, j]) for j in range(4)])
        return F + L + Kz @ z + Rz @ dz

    U, _ = _ivp(p, t, forcing, np.concatenate([U0, np.zeros(7)]))
    scale = np.abs(U).max()
    assert np.abs(r.U - U).max() < 1e-7 * scale


def test_callable_load_converges_at_second_order(release):
    """A smooth callable is held piecewise-linearly: error ~ dt^2."""
    load = lambda tt: np.array([800.0 * np.sin(7.0 * tt), 0, 0, 0, 0, 300.0 * np.cos(3.0 * tt), 0])
    F = force(release)
    t_ref = np.linspace(0.0, 2.0, 401)
    U, _ = _ivp(release, t_ref, lambda tt: F + load(tt))
    errors = []
    for n in (201, 401):
        t = np.linspace(0.0, 2.0, n)
        r = transient(release, t, loads=load)
        errors.append(np.abs(r.U - U[:: (400 // (n - 1))]).max())
    assert errors[1] / errors[0] == pytest.approx(0.25, rel=0.15)


def test_casadi_cvodes_on_generated_rhs_agrees():
    """Another engine: CasADi's CVODES integrating the generated xdot = f(x, u, p)."""
    casadi = pytest.importorskip("casadi")
    from suspension._generated import casadi_model

    p = asymmetric(np.random.default_rng(5))
    rhs = casadi_model.functions()["rhs"]
    x = casadi.SX.sym("x", 14)
    u = np.zeros(15)
    u[0], u[6] = 500.0, -200.0  # F_dd, M_yy
    ode = rhs(x, u, p.as_array()[0])
    t = np.linspace(0.0, 2.0, 201)
    F = casadi.integrator("F", "cvodes", {"x": x, "ode": ode}, 0.0, t[1:],
                          {"abstol": 1e-12, "reltol": 1e-12})
    X = np.array(F(x0=np.zeros(14))["xf"]).T
    r = transient(p, t, loads=u[:7])
    assert np.abs(r.U[1:] - X[:, :7]).max() < 1e-8 * np.abs(X[:, :7]).max()


def test_batched_equals_one_by_one():
    rng = np.random.default_rng(2)
    p = asymmetric(rng, n=3)
    t = np.linspace(0.0, 1.0, 101)
    r = transient(p, t, derivatives=True)
    assert r.U.shape == (3, 101, 7) and r.ddU.shape == (3, 101, 7)
    for i in range(3):
        ri = transient(p.sample(i), t, derivatives=True)
        np.testing.assert_allclose(r.U[i], ri.U, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(r.ddU[i], ri.ddU, rtol=1e-10, atol=1e-9)


def test_accelerations_satisfy_equation_of_motion(release):
    t = np.linspace(0.0, 1.0, 501)
    loads = np.zeros((t.size, 7))
    loads[:, 4] = 1e4 * t
    r = transient(release, t, loads=loads, derivatives=True)
    M, R, K = matrices(release)
    residual = r.ddU @ M.T + r.dU @ R.T + r.U @ K.T - (force(release) + loads)
    assert np.abs(residual).max() < 1e-8 * np.abs(force(release)).max()
    # and the accelerations are the derivative of the velocities: central
    # differences err by about dt^2/6 |d3 dU/dt3| <= dt^2/6 w_max^2 max|ddU|,
    # with w_max = 2 pi 12 Hz above the highest natural frequency (9.95 Hz).
    fd = np.gradient(r.dU, t, axis=0)[1:-1]
    dt = t[1] - t[0]
    bound = dt**2 / 6 * (2 * np.pi * 12.0) ** 2 * np.abs(r.ddU).max()
    assert np.abs(fd - r.ddU[1:-1]).max() < bound


def test_static_dynamic_split(release):
    t = np.linspace(0.0, 2.0, 401)
    full = transient(release, t)
    dynamic = transient(release, t, U0=-full.U_static, part="dynamic")
    np.testing.assert_allclose(full.U, full.U_static + dynamic.U, atol=1e-12)
    at_rest = transient(release, t, U0="static")
    np.testing.assert_allclose(at_rest.U, np.broadcast_to(full.U_static, at_rest.U.shape),
                               atol=1e-12)
    # U_S solves K U_S = F_S
    M, R, K = matrices(release)
    np.testing.assert_allclose(K @ full.U_static, force(release), rtol=1e-12, atol=1e-9)


def test_step_load_settles_to_static_deflection(paper):
    """A step load from equilibrium settles at K^-1 (F_S + load), a closed form."""
    t = np.linspace(0.0, 30.0, 3001)
    step = {"F_ss": -5e4, "M_xx": 2e3}
    r = transient(paper, t, U0="static", loads=step)
    M, R, K = matrices(paper)
    target = np.linalg.solve(K, force(paper, loads=step))
    np.testing.assert_allclose(r.U[-1], target, atol=1e-9)


def test_to_xarray(release):
    r = transient(release.replace(K_dd=[1.5e5, 1.6e5]), np.linspace(0, 0.1, 11), derivatives=True)
    ds = r.to_xarray()
    assert ds["U"].dims == ("sample", "time", "dof")
    assert list(ds["dof"].values)[4] == "u_ss"
    np.testing.assert_array_equal(ds["U"].values, r.U)


@pytest.mark.parametrize(
    "t, message",
    [
        (np.array([0.0, 0.1, 0.1, 0.2]), r"t is not strictly increasing: t\[1\] = 0.1 s"),
        (np.array([0.0, 0.1, 0.25, 0.3]), r"t is not uniform"),
        (np.array([1.0]), r"t has shape \(1,\)"),
        (np.array([0.0, np.nan]), r"t holds a non-finite value"),
    ],
)
def test_bad_time_grids(release, t, message):
    with pytest.raises(InputError, match=message):
        transient(release, t)


def test_bad_inputs(release):
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(InputError, match=r"loads as a time series has shape \(5, 7\); it must have shape \(11, 7\)"):
        transient(release, t, loads=np.zeros((5, 7)))
    with pytest.raises(InputError, match=r"loads has shape \(3,\)"):
        transient(release, t, loads=[1.0, 2.0, 3.0])
    with pytest.raises(InputError, match=r"part is 'static'"):
        transient(release, t, part="static")
    with pytest.raises(InputError, match=r"U0 is 'rest'"):
        transient(release, t, U0="rest")
    with pytest.raises(InputError, match=r"z0 as a time series has shape \(11, 2\)"):
        transient(release, t, z0=lambda tt: [0.0, 0.0])
    with pytest.raises(InputError, match=r"z0\(t\) failed"):
        transient(release, t, z0=lambda tt: 1.0 / 0.0)


def _road_case(n: int, T: int):
    from suspension import ProbabilisticModel

    p = ProbabilisticModel.paper(0.05).sample(n, seed=2)
    t = np.linspace(0.0, 2.0, T)
    z0 = np.zeros((n, t.size, 4))  # a different road under every sample
    rng = np.random.default_rng(3)
    z0[:, :, 0] = 0.02 * np.sin(2 * np.pi * rng.uniform(1, 4, (n, 1)) * t)
    return p, t, z0


def test_road_response_does_not_depend_on_the_chunking(monkeypatch):
    """The forcing is built a few samples at a time; tiny chunks give the same bits
    (samples' roads differ, dz0 is differentiated per chunk)."""
    import importlib

    tr = importlib.import_module("suspension.solvers.transient")  # the package exports a function too

    p, t, z0 = _road_case(40, 301)
    whole = tr.transient(p, t, z0=z0, derivatives=True)
    monkeypatch.setattr(tr, "_STEP_ENTRIES", 1)  # one sample per chunk
    monkeypatch.setattr(tr, "_MIN_STEP_ENTRIES", 1)
    pieces = tr.transient(p, t, z0=z0, derivatives=True)
    for a, b in ((whole.U, pieces.U), (whole.dU, pieces.dU), (whole.ddU, pieces.ddU)):
        np.testing.assert_array_equal(a, b)
    # and sample 7 alone is sample 7 of the batch (its own road)
    one = tr.transient(p.sample(7), t, z0=z0[7])
    np.testing.assert_allclose(one.U, whole.U[7], rtol=0, atol=1e-12 * np.abs(whole.U).max())


def test_road_response_memory_stays_near_its_output():
    """Issue 17: the road-input transient's peak memory within 2x its output (NumPy
    reports its allocations to tracemalloc; the inputs are allocated before)."""
    import tracemalloc

    p, t, z0 = _road_case(200, 2001)
    transient(p, t[:3], z0=z0[:, :3])  # warm caches outside the measurement
    tracemalloc.start()
    try:
        r = transient(p, t, z0=z0)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 2.0 * r.U.nbytes, (peak / r.U.nbytes)
