"""The "platform+seat" variant: the platform carrying a seat-and-occupant mass (issue 12).

An eighth DOF ``u_seat`` (last): a mass ``M_seat`` guided vertically above its
mount point S on the plate, at ``(x_seat, y_seat)`` in the plate frame from the
CG, on a spring ``K_seat`` (free length ``L_seat``) and a damper ``R_seat``
between S and the mass, loaded by ``F_seat``. Every expected value here is
written from the physics (energies, lever arms), never taken from the code under
test; the generated modules are checked against the SymPy matrices.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from sympy.physics.mechanics import ReferenceFrame

from derive import symbols as s
from derive.platform import I_zz, derive, road_input_matrices, state_space_rhs
from suspension._generated import VARIANTS, casadi_seat_model, numpy_seat_model

p = s.params
SEAT = "platform+seat"
NAMES = s.parameter_names(SEAT)
U_NAMES = s.load_names(SEAT) + s.ROAD_NAMES + s.ROAD_RATE_NAMES
#: The input symbols by name: loads, road elevations and rates.
INPUTS = {**s.loads, **s.road, **s.road_rate}

#: Order of magnitude of each parameter (SI units), by name or by name prefix.
SCALES = {"K_arb": 3e5, "M_seat": 90.0, "K_seat": 1.4e4, "R_seat": 700.0, "L_seat": 0.3,
          "x_seat": 0.5, "y_seat": 0.5, "M_s": 1.6e4, "M": 400.0, "I": 1.2e4, "K": 1.5e5,
          "Kn": 1.2e6, "R": 1.2e4, "Rn": 1.6e4, "b": 1.0, "e": 1.0, "L": 0.5, "Ln": 0.2,
          "g": 9.81}


def _scale(name):
    for key in (name, name.rsplit("_", 1)[0], name.split("_")[0]):
        if key in SCALES:
            return SCALES[key]
    raise KeyError(name)


def _random_values(rng, n=None):
    """Every parameter of the seat variant near its physical scale, drawn independently
    (an asymmetric platform); the seat's position takes either sign."""
    values = {name: _scale(name) * rng.uniform(0.3, 1.7, n) for name in NAMES}
    for name in ("x_seat", "y_seat"):
        values[name] = values[name] * rng.choice([-1.0, 1.0], n)
    return values


def _symbolic(values):
    return {p[k]: float(v) for k, v in values.items()}


@pytest.fixture(scope="module")
def d():
    return derive(SEAT)


@pytest.fixture(scope="module")
def platform():
    return derive("platform")


def _lagrange():
    """M, R, K, F of the platform with seat from energies, written independently.

    Finite rotations for the plate (roll about N.x, then pitch about the rolled
    y axis); every spring and damper acts vertically between its end points:
    strut tops and the seat mount on the plate at ``u_ss + (x P.x + y P.y).N.z``.
    """
    n = 8
    q = sp.Matrix(sp.symbols(f"x0:{n}", real=True))
    v = sp.Matrix(sp.symbols(f"v0:{n}", real=True))
    names = ("u_dd", "u_di", "u_td", "u_ti", "u_ss", "phi_xx", "phi_yy", "u_seat")
    u, du = dict(zip(names, q)), dict(zip(names, v))
    N = ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (u["phi_xx"], N.x))
    P = A.orientnew("P", "Axis", (u["phi_yy"], A.y))
    omega = du["phi_xx"] * N.x + du["phi_yy"] * A.y
    half = sp.Rational(1, 2)

    def rate(height):
        return sum(sp.diff(height, qi) * vi for qi, vi in zip(q, v))

    T = half * p["M_s"] * du["u_ss"] ** 2 + half * (
        p["I_xx"] * omega.dot(P.x) ** 2 + p["I_yy"] * omega.dot(P.y) ** 2 + I_zz * omega.dot(P.z) ** 2
    )
    V = p["M_s"] * p["g"] * u["u_ss"]
    D = 0
    applied = sp.zeros(n, 1)
    corners = {"dd": (p["e_d"], -p["b_dd"]), "di": (p["e_d"], p["b_di"]),
               "td": (-p["e_t"], -p["b_td"]), "ti": (-p["e_t"], p["b_ti"])}
    for c, (x, y) in corners.items():
        height = u["u_ss"] + (x * P.x + y * P.y).dot(N.z)
        T += half * p[f"M_{c}"] * du[f"u_{c}"] ** 2
        V += p[f"M_{c}"] * p["g"] * u[f"u_{c}"]
        V += half * p[f"K_{c}"] * (p[f"L_{c}"] - (height - u[f"u_{c}"])) ** 2
        V += half * p[f"Kn_{c}"] * (p[f"Ln_{c}"] - (u[f"u_{c}"] - s.road[f"z0_{c}"])) ** 2
        D += half * p[f"R_{c}"] * (rate(height) - du[f"u_{c}"]) ** 2
        D += half * p[f"Rn_{c}"] * (du[f"u_{c}"] - s.road_rate[f"dz0_{c}"]) ** 2
    # Anti-roll bars: plate roll against axle roll.
    for axle, right, left in (("d", "dd", "di"), ("t", "td", "ti")):
        track = p[f"b_{right}"] + p[f"b_{left}"]
        V += half * p[f"K_arb_{axle}"] * (u["phi_xx"] - (u[f"u_{left}"] - u[f"u_{right}"]) / track) ** 2
    # The seat: mass above its mount S, spring and damper between them.
    mount = u["u_ss"] + (p["x_seat"] * P.x + p["y_seat"] * P.y).dot(N.z)
    T += half * p["M_seat"] * du["u_seat"] ** 2
    V += p["M_seat"] * p["g"] * u["u_seat"]
    V += half * p["K_seat"] * (p["L_seat"] - (u["u_seat"] - mount)) ** 2
    D += half * p["R_seat"] * (du["u_seat"] - rate(mount)) ** 2
    for i, name in enumerate(("F_dd", "F_di", "F_td", "F_ti", "F_ss", "M_xx", "M_yy", "F_seat")):
        applied[i] = s.loads[name]
    at0 = {x: 0 for x in (*q, *v)}
    M = sp.hessian(T, v).subs(at0)
    K = sp.hessian(V, q).subs(at0)
    R = sp.hessian(D, v).subs(at0)
    F = (-sp.Matrix([V]).jacobian(q).T - sp.Matrix([D]).jacobian(v).T + applied).subs(at0)
    return M, R, K, F


def _is_zero(mat):
    return mat.applyfunc(sp.expand) == sp.zeros(*mat.shape)


def test_names_of_the_variant():
    assert s.dof_names(SEAT) == s.DOF_NAMES + ("u_seat",)
    assert s.parameter_names(SEAT) == s.PARAMETER_NAMES + (
        "M_seat", "K_seat", "R_seat", "L_seat", "x_seat", "y_seat")
    assert s.load_names(SEAT) == s.LOAD_NAMES + ("F_seat",)
    assert p["x_seat"].is_real and p["x_seat"].is_positive is None
    assert p["y_seat"].is_real and p["y_seat"].is_positive is None
    for name in ("M_seat", "K_seat", "R_seat", "L_seat"):
        assert p[name].is_positive
    for name, variant in VARIANTS.items():
        assert variant.dof_names == s.dof_names(name)
        assert variant.parameter_names == s.parameter_names(name)
        assert variant.load_names == s.load_names(name)
    assert VARIANTS[SEAT].numpy_module == "numpy_seat_model"
    assert VARIANTS[SEAT].casadi_module == "casadi_seat_model"


def test_newton_euler_agrees_with_lagrange(d):
    """An independent derivation from T, V and Rayleigh's D gives the same M, R, K, F."""
    for mine, theirs in zip((d.M, d.R, d.K, d.F), _lagrange()):
        assert mine.shape == theirs.shape
        assert _is_zero(mine - theirs)


def test_platform_block_differs_by_the_seat_alone(d, platform):
    """The first 7 rows and columns are the platform's plus the seat's own terms.

    The mount's height is ``u_ss + y_seat phi_xx - x_seat phi_yy`` to first order
    (positive roll lifts the left, positive pitch lowers the front), so with
    ``w = (0, 0, 0, 0, 1, y_seat, -x_seat)`` the seat adds ``K_seat w w^T`` to K,
    ``R_seat w w^T`` to R, nothing to M, and its preload ``-K_seat L_seat w`` to F;
    the eighth row and column couple ``u_seat`` to the mount alone.
    """
    w = sp.Matrix([0, 0, 0, 0, 1, p["y_seat"], -p["x_seat"]])
    block = slice(0, 7)
    assert _is_zero(d.M[block, block] - platform.M)
    assert _is_zero(d.R[block, block] - platform.R - p["R_seat"] * w * w.T)
    assert _is_zero(d.K[block, block] - platform.K - p["K_seat"] * w * w.T)
    assert _is_zero(d.F[block, 0] - platform.F + p["K_seat"] * p["L_seat"] * w)
    assert _is_zero(d.M[7, :] - sp.Matrix([[0] * 7 + [p["M_seat"]]]))
    assert _is_zero(d.K[7, :] - p["K_seat"] * sp.Matrix([[*(-w), 1]]))
    assert _is_zero(d.R[7, :] - p["R_seat"] * sp.Matrix([[*(-w), 1]]))
    assert sp.expand(d.F[7] - (s.loads["F_seat"] - p["M_seat"] * p["g"]
                               + p["K_seat"] * p["L_seat"])) == 0


def test_symmetry(d):
    for mat in (d.M, d.R, d.K):
        assert mat.shape == (8, 8)
        assert _is_zero(mat - mat.T)


@pytest.mark.parametrize("seed", range(5))
def test_matrices_positive_definite_for_asymmetric_platforms_with_seat(d, seed):
    rng = np.random.default_rng(seed)
    values = _random_values(rng)
    assert values["e_d"] != values["e_t"]
    assert len({values[f"b_{c}"] for c in s.CORNERS}) == 4
    assert values["x_seat"] != 0 and values["y_seat"] != 0
    subs = _symbolic(values)
    for mat in (d.M, d.K, d.R):
        numeric = np.array(mat.subs(subs), dtype=float)
        assert np.all(np.linalg.eigvalsh(numeric) > 0)


def test_road_input_matrices(d):
    """The road acts on the tires only: the platform's rows, and a zero seat row."""
    Kz, Rz = road_input_matrices(SEAT)
    assert Kz.shape == Rz.shape == (8, 4)
    for k, c in enumerate(s.CORNERS):
        for i in range(8):
            is_tire = i == s.DOF_NAMES.index(f"u_{c}")
            assert Kz[i, k] == (p[f"Kn_{c}"] if is_tire else 0)
            assert Rz[i, k] == (p[f"Rn_{c}"] if is_tire else 0)
    assert Kz[7, :] == sp.zeros(1, 4) and Rz[7, :] == sp.zeros(1, 4)


def test_linearisation_error_is_second_order(d):
    """f(eps*x) = F - K eps q - R eps dq - M eps ddq + O(eps^2) in a random direction."""
    rng = np.random.default_rng(11)
    values = _symbolic(_random_values(rng))
    values[I_zz] = 2.5e4 * rng.uniform(0.3, 1.7)
    inputs = {INPUTS[k]: float(rng.normal()) for k in U_NAMES}
    eps = sp.Symbol("eps")
    direction = {x: eps * float(rng.normal()) for x in (*d.q, *d.dq, *d.ddq)}
    assert I_zz in d.equations.free_symbols and d.equations.atoms(sp.sin)
    f = sp.lambdify([eps], d.equations.subs(values).subs(inputs).subs(direction), "numpy")
    lin = (d.F - d.M * d.ddq - d.R * d.dq - d.K * d.q).subs(values).subs(inputs)
    lin_f = sp.lambdify([eps], lin.subs(direction), "numpy")
    errors = [np.max(np.abs(np.asarray(f(e), float) - np.asarray(lin_f(e), float)))
              for e in (1e-3, 1e-4)]
    assert errors[0] > 0  # genuinely nonlinear in the angles
    assert errors[1] / errors[0] == pytest.approx(1e-2, rel=0.05)  # quadratic
    for mat in (d.M, d.R, d.K, d.F):
        assert I_zz not in mat.free_symbols and not mat.atoms(sp.sin, sp.cos)


def test_state_space_rhs_is_first_order_form(d):
    x, u, rhs = state_space_rhs(SEAT)
    assert x.shape == (16, 1) and u.shape == (16, 1) and rhs.shape == (16, 1)
    assert list(x) == [*d.q, *d.dq]
    assert list(u) == [s.loads[k] for k in s.load_names(SEAT)] + list(s.road.values()) + list(
        s.road_rate.values())
    assert sp.Matrix(rhs[:8]) == d.dq
    residual = d.M * sp.Matrix(rhs[8:]) + d.R * d.dq + d.K * d.q - d.F
    assert residual.applyfunc(sp.cancel) == sp.zeros(8, 1)  # rational in the parameters


def test_numpy_casadi_and_sympy_agree_on_random_parameters(d):
    rng = np.random.default_rng(17)
    n = 4
    values = _random_values(rng, n)
    inputs = {name: rng.normal(size=n) for name in U_NAMES}
    Kz, Rz = road_input_matrices(SEAT)
    symbolic = {"mass_matrix": d.M, "damping_matrix": d.R, "stiffness_matrix": d.K,
                "road_stiffness_matrix": Kz, "road_damping_matrix": Rz}
    funcs = casadi_seat_model.functions()
    args = [values[k] for k in NAMES]
    for name, mat in symbolic.items():
        np_out = getattr(numpy_seat_model, name)(*args)
        assert np_out.shape == (n,) + mat.shape
        for i in range(n):
            direct = np.array(mat.subs({p[k]: values[k][i] for k in NAMES}), dtype=float)
            cas = np.array(funcs[name]([values[k][i] for k in NAMES]))
            np.testing.assert_allclose(np_out[i], direct, rtol=1e-13, atol=1e-12)
            np.testing.assert_allclose(cas, direct, rtol=1e-13, atol=1e-12)
    F_np = numpy_seat_model.force_vector(*args, *[inputs[k] for k in U_NAMES])
    assert F_np.shape == (n, 8)
    for i in range(n):
        subs = {p[k]: values[k][i] for k in NAMES}
        subs.update({INPUTS[k]: inputs[k][i] for k in U_NAMES})
        direct = np.array(d.F.subs(subs), dtype=float)[:, 0]
        cas = np.array(funcs["force_vector"]([values[k][i] for k in NAMES],
                                             [inputs[k][i] for k in U_NAMES]))[:, 0]
        np.testing.assert_allclose(F_np[i], direct, rtol=1e-13)
        np.testing.assert_allclose(cas, direct, rtol=1e-13)


def test_casadi_rhs_matches_numpy_matrices():
    rng = np.random.default_rng(5)
    values = _random_values(rng)
    args = [values[k] for k in NAMES]
    x = rng.normal(size=16)
    u = rng.normal(size=16)
    M = numpy_seat_model.mass_matrix(*args)
    R = numpy_seat_model.damping_matrix(*args)
    K = numpy_seat_model.stiffness_matrix(*args)
    F = numpy_seat_model.force_vector(*args, *u)
    expected = np.concatenate([x[8:], np.linalg.solve(M, F - R @ x[8:] - K @ x[:8])])
    got = np.array(casadi_seat_model.functions()["rhs"](x, u, args))[:, 0]
    assert got.shape == (16,)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
