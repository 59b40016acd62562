"""The Newton-Euler derivation against the paper's printed Eqs. (2)-(7) and the physics.

Every place where the printed equations and the physics disagree is stated
here as an explicit, tested difference, and explained in derive/README.md.
The anti-roll bars (issue 12) are not in the paper: the printed equations are
compared at ``K_arb_d = K_arb_t = 0``, and the bars' contribution is tested on
its own, as the Hessian of their potential energy. These tests concern the
platform variant only (its 40 parameters); the seat variant has its own file,
tests/test_seat_derivation.py.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from sympy.physics.mechanics import ReferenceFrame

from derive import paper, symbols as s
from derive.platform import I_zz, derive, road_input_matrices, state_space_rhs

p = s.params

#: The platform's applied loads (s.loads also holds the seat's F_seat).
PLATFORM_LOADS = tuple(s.loads[name] for name in s.LOAD_NAMES)

#: The paper has no anti-roll bars: its printed equations are the model at zero bar rates.
NO_BARS = {p["K_arb_d"]: 0, p["K_arb_t"]: 0}


def bar_energy(u):
    """Potential energy of the two anti-roll bars, written from their definition.

    Each bar is a torsion spring twisted by the difference between the plate's roll
    and the axle's roll ``(u_left - u_right) / track`` (positive roll lifts the left).
    """
    energy = 0
    for axle, right, left in (("d", "dd", "di"), ("t", "td", "ti")):
        track = p[f"b_{right}"] + p[f"b_{left}"]
        twist = u["phi_xx"] - (u[f"u_{left}"] - u[f"u_{right}"]) / track
        energy += sp.Rational(1, 2) * p[f"K_arb_{axle}"] * twist**2
    return energy


@pytest.fixture(scope="module")
def d():
    return derive()


@pytest.mark.parametrize(
    "name, printed",
    [("M", paper.mass_matrix), ("R", paper.damping_matrix), ("K", paper.stiffness_matrix)],
)
def test_matrices_match_paper_entry_by_entry(d, name, printed):
    """Eqs. (2)-(6) as printed, which have no anti-roll bars: the model at K_arb = 0."""
    derived = getattr(d, name).subs(NO_BARS)
    P = printed()
    for i in range(7):
        for j in range(7):
            diff = sp.simplify(derived[i, j] - P[i, j])
            assert diff == 0, f"{name}[{i},{j}]: derived {derived[i, j]} vs printed {P[i, j]}"


def test_anti_roll_bars_add_the_hessian_of_their_energy_to_K(d):
    """The bars' stated difference from the paper: K gains exactly the Hessian of
    ``1/2 K_arb (phi_xx - (u_left - u_right)/track)^2`` per axle; M, R and F do not
    change (the bars are untwisted at q = 0, so they hold no preload)."""
    q = sp.Matrix(sp.symbols("x0:7", real=True))
    expected = sp.hessian(bar_energy(dict(zip(s.DOF_NAMES, q))), q)
    assert (d.K - d.K.subs(NO_BARS) - expected).applyfunc(sp.expand) == sp.zeros(7, 7)
    bars = set(NO_BARS)
    for mat in (d.M, d.R, d.F):
        assert not mat.free_symbols & bars
    # Sign convention, by hand: the front bar's roll stiffness is K_arb_d, and the bar
    # resists a plate roll relative to the front axle with opposite forces on the wheels.
    track = p["b_dd"] + p["b_di"]
    assert sp.expand(expected[5, 5] - p["K_arb_d"] - p["K_arb_t"]) == 0
    assert sp.simplify(expected[5, 1] + p["K_arb_d"] / track) == 0
    assert sp.simplify(expected[5, 0] - p["K_arb_d"] / track) == 0
    assert sp.simplify(expected[1, 1] - p["K_arb_d"] / track**2) == 0
    # A rigid roll of the whole vehicle (wheels following the plate) twists no bar.
    phi = sp.Symbol("phi")
    rigid = sp.Matrix([-p["b_dd"] * phi, p["b_di"] * phi, -p["b_td"] * phi, p["b_ti"] * phi,
                       0, phi, 0])
    assert (expected * rigid).applyfunc(sp.simplify) == sp.zeros(7, 1)


def test_force_matches_paper_on_flat_road(d):
    flat = {z: 0 for z in (*s.road.values(), *s.road_rate.values())}
    diff = (d.F.subs(flat) - paper.force_vector().subs(flat)).applyfunc(sp.simplify)
    assert diff == sp.zeros(7, 1)


def test_force_differs_from_paper_in_road_terms_exactly(d):
    """Difference 1 (sign of z0) and difference 2 (missing tire-damper term).

    Physics: the tire of corner c is compressed by ``Ln - (u_c - z0_c)`` and its
    damper resists ``du_c - dz0_c``, so F_c holds ``+Kn z0 + Rn dz0``. The paper
    prints ``Kn [Ln - z0]`` (z0 enters with the opposite sign, i.e. as if z0 were
    positive downward) and has no ``Rn dz0`` term at all.
    """
    diff = (d.F - paper.force_vector()).applyfunc(sp.expand)
    expected = sp.Matrix(
        [2 * p[f"Kn_{c}"] * s.road[f"z0_{c}"] + p[f"Rn_{c}"] * s.road_rate[f"dz0_{c}"]
         for c in s.CORNERS] + [0, 0, 0]
    )
    assert (diff - expected).applyfunc(sp.expand) == sp.zeros(7, 1)


def test_release_from_zero_is_not_from_uncompressed_springs(d):
    """Difference 3: U(0) = 0 does not leave the springs at their free lengths.

    With the free lengths in F (Eq. 7), U measures absolute heights above the
    road, so U = 0 is the configuration with every spring at zero length. The
    springs are at their free length at U_free = (Ln, ..., Ln + L, 0, 0) when
    all suspension free lengths are equal; there the spring part of F vanishes.
    """
    zero_g = {p["g"]: 0}
    F_at_zero = d.F.subs(zero_g).subs({x: 0 for x in (*PLATFORM_LOADS, *s.road.values(), *s.road_rate.values())})
    assert F_at_zero != sp.zeros(7, 1)
    equal_L = {p[f"L_{c}"]: p["L_dd"] for c in s.CORNERS}
    equal_Ln = {p[f"Ln_{c}"]: p["Ln_dd"] for c in s.CORNERS}
    U_free = sp.Matrix([p["Ln_dd"]] * 4 + [p["Ln_dd"] + p["L_dd"], 0, 0])
    residual = (d.K * U_free - F_at_zero).subs(equal_L).subs(equal_Ln).applyfunc(sp.expand)
    assert residual == sp.zeros(7, 1)


def test_polar_inertia_and_angles_vanish_from_linear_model(d):
    """Small-angle step: I_zz and trig functions live only in the nonlinear equations."""
    assert I_zz in d.equations.free_symbols
    assert d.equations.atoms(sp.sin) and d.equations.atoms(sp.cos)
    for mat in (d.M, d.R, d.K, d.F):
        assert I_zz not in mat.free_symbols
        assert not mat.atoms(sp.sin, sp.cos)


def test_linearisation_error_is_second_order(d):
    """f(eps*x) = F - K eps q - R eps dq - M eps ddq + O(eps^2) in a random direction."""
    rng = np.random.default_rng(1)
    values = _random_asymmetric(rng)
    values[I_zz] = 2.5e4 * rng.uniform(0.3, 1.7)
    inputs = {x: float(rng.normal()) for x in (*PLATFORM_LOADS, *s.road.values(), *s.road_rate.values())}
    direction = {x: float(rng.normal()) for x in (*d.q, *d.dq, *d.ddq)}
    f = sp.lambdify([sp.Symbol("eps")], d.equations.subs(values).subs(inputs).subs(
        {x: sp.Symbol("eps") * v for x, v in direction.items()}), "numpy")
    lin = (d.F - d.M * d.ddq - d.R * d.dq - d.K * d.q).subs(values).subs(inputs)
    lin_f = sp.lambdify([sp.Symbol("eps")], lin.subs({x: sp.Symbol("eps") * v for x, v in direction.items()}), "numpy")
    # Physical scales: heights of eps metres and angles of eps radians; eps small
    # enough that the cubic terms (preloads times rotations) are negligible.
    errors = [np.max(np.abs(np.asarray(f(e), float) - np.asarray(lin_f(e), float))) for e in (1e-3, 1e-4)]
    assert errors[0] > 0  # the model is genuinely nonlinear in the angles
    assert errors[1] / errors[0] == pytest.approx(1e-2, rel=0.05)  # quadratic


def test_newton_euler_agrees_with_lagrange(d):
    """An independent derivation: Lagrange's equations from energies.

    T, V and Rayleigh's dissipation D are written from the same kinematics; M,
    K and R are their Hessians at the reference configuration and F collects the
    gradient of -V plus the generalised applied forces. V holds the anti-roll
    bars' energy (K_arb are kept symbolic, not set to zero).
    """
    q = sp.Matrix(sp.symbols("x0:7", real=True))
    v = sp.Matrix(sp.symbols("v0:7", real=True))
    u = dict(zip(s.DOF_NAMES, q))
    du = dict(zip(s.DOF_NAMES, v))
    N = ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (u["phi_xx"], N.x))
    P = A.orientnew("P", "Axis", (u["phi_yy"], A.y))
    omega = du["phi_xx"] * N.x + du["phi_yy"] * A.y
    T = sp.Rational(1, 2) * p["M_s"] * du["u_ss"] ** 2 + sp.Rational(1, 2) * (
        p["I_xx"] * omega.dot(P.x) ** 2 + p["I_yy"] * omega.dot(P.y) ** 2 + I_zz * omega.dot(P.z) ** 2
    )
    V = p["M_s"] * p["g"] * u["u_ss"] + bar_energy(u)
    D = 0
    applied = sp.zeros(7, 1)
    for c in s.CORNERS:
        x, y = s.corner_location(c)
        i = s.DOF_NAMES.index(f"u_{c}")
        height = u["u_ss"] + (x * P.x + y * P.y).dot(N.z)
        height_rate = sum(sp.diff(height, qi) * vi for qi, vi in zip(q, v))
        T += sp.Rational(1, 2) * p[f"M_{c}"] * du[f"u_{c}"] ** 2
        V += p[f"M_{c}"] * p["g"] * u[f"u_{c}"]
        V += sp.Rational(1, 2) * p[f"K_{c}"] * (p[f"L_{c}"] - (height - u[f"u_{c}"])) ** 2
        V += sp.Rational(1, 2) * p[f"Kn_{c}"] * (p[f"Ln_{c}"] - (u[f"u_{c}"] - s.road[f"z0_{c}"])) ** 2
        D += sp.Rational(1, 2) * p[f"R_{c}"] * (height_rate - du[f"u_{c}"]) ** 2
        D += sp.Rational(1, 2) * p[f"Rn_{c}"] * (du[f"u_{c}"] - s.road_rate[f"dz0_{c}"]) ** 2
        applied[i] = s.loads[f"F_{c}"]
    applied[4], applied[5], applied[6] = s.loads["F_ss"], s.loads["M_xx"], s.loads["M_yy"]
    at0 = {x: 0 for x in (*q, *v)}
    M = sp.hessian(T, v).subs(at0)
    K = sp.hessian(V, q).subs(at0)
    R = sp.hessian(D, v).subs(at0)
    F = (-sp.Matrix([V]).jacobian(q).T - sp.Matrix([D]).jacobian(v).T + applied).subs(at0)
    for mine, theirs in ((d.M, M), (d.R, R), (d.K, K), (d.F, F)):
        assert (mine - theirs).applyfunc(sp.expand) == sp.zeros(*mine.shape)


def test_symmetry(d):
    for mat in (d.M, d.R, d.K):
        assert (mat - mat.T).applyfunc(sp.expand) == sp.zeros(7, 7)


def _scale(name):
    """Order of magnitude of a platform parameter (SI units)."""
    if name.startswith("K_arb"):
        return 3e5
    kind = name.split("_")[0]
    return {"M": 400.0, "I": 1.2e4, "K": 1.5e5, "Kn": 1.2e6, "R": 1.2e4, "Rn": 1.6e4,
            "b": 1.0, "e": 1.0, "L": 0.5, "Ln": 0.2, "g": 9.81}[kind]


def _random_asymmetric(rng):
    """Every platform parameter (s.PARAMETER_NAMES, bars included) drawn independently."""
    values = {p[name]: _scale(name) * rng.uniform(0.3, 1.7) for name in s.PARAMETER_NAMES}
    values[p["M_s"]] = 16000.0 * rng.uniform(0.5, 1.5)
    return values


@pytest.mark.parametrize("seed", range(5))
def test_mass_and_stiffness_positive_definite_for_asymmetric_platforms(d, seed):
    rng = np.random.default_rng(seed)
    values = _random_asymmetric(rng)
    assert values[p["e_d"]] != values[p["e_t"]]
    assert len({values[p[f"b_{c}"]] for c in s.CORNERS}) == 4
    for mat in (d.M, d.K):
        numeric = np.array(mat.subs(values), dtype=float)
        assert np.all(np.linalg.eigvalsh(numeric) > 0)
    damping = np.array(d.R.subs(values), dtype=float)
    assert np.all(np.linalg.eigvalsh(damping) > 0)  # with all dampers present


def test_road_input_matrices_are_jacobians(d):
    Kz, Rz = road_input_matrices()
    for k, c in enumerate(s.CORNERS):
        i = s.DOF_NAMES.index(f"u_{c}")
        assert Kz[i, k] == p[f"Kn_{c}"] and Rz[i, k] == p[f"Rn_{c}"]
    assert sum(abs(e) for e in Kz) == sum(p[f"Kn_{c}"] for c in s.CORNERS)


def test_state_space_rhs_is_first_order_form(d):
    x, u, rhs = state_space_rhs()
    assert x.shape == (14, 1) and u.shape == (15, 1) and rhs.shape == (14, 1)
    lhs = d.M * sp.Matrix(rhs[7:]) + d.R * d.dq + d.K * d.q - d.F
    assert lhs.applyfunc(sp.simplify) == sp.zeros(7, 1)
    assert sp.Matrix(rhs[:7]) == d.dq
