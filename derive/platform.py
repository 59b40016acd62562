"""Newton-Euler derivation of the 7-DOF suspension platform (and its 8-DOF variant with
a seated occupant).

The model of the paper's Sec. 2 and Fig. 1, built from free bodies:

* four **corner masses** (the effective unsprung masses of the wheels), each
  guided to move vertically above its tire contact point;
* a **rigid plate** (the sprung mass) with heave ``u_ss`` and finite rotations:
  roll ``phi_xx`` about the inertial x axis, then pitch ``phi_yy`` about the
  rolled y axis (a body-fixed x-y sequence). Guides remove surge, sway and yaw;
* at each corner a **suspension strut** (spring ``K``, damper ``R``, free length
  ``L``) acting vertically between the corner mass and the plate point above it,
  and a **tire** (spring ``Kn``, damper ``Rn``, free length ``Ln``) acting
  vertically between the road surface at elevation ``z0(t)`` and the corner mass.

Coordinates are absolute vertical positions above the road datum (the plate's
``u_ss`` is the height of its CG), so the free lengths and gravity appear in F,
as in the paper's Eq. (7). Axes follow ISO 8855 (x forward, y left, z up).

The nonlinear equations of motion are obtained body by body with Newton's and
Euler's laws, and the reactions of the ideal guides are eliminated by taking
the components of each body's equations along its free directions (the partial
velocities: ``N.z`` for a corner and for the plate's CG, ``N.x`` and the rolled
``A.y`` for the plate's rotations). The equations are then linearised about
the reference configuration ``q = dq/dt = 0`` by differentiation; that step,
and only that step, is where the small-angle assumption enters
(``sin(phi) -> phi``, ``cos(phi) -> 1``, gyroscopic terms ``omega x (I omega)``
dropped as second order).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import sympy as sp
from sympy.physics.mechanics import Point, ReferenceFrame, inertia

from derive import symbols as s


@dataclass(frozen=True)
class Derivation:
    """The derived model.

    Attributes
    ----------
    equations : sympy.Matrix
        Nonlinear equations of motion ``f(q, dq, ddq) = 0`` (one row per DOF, in the
        order of :data:`derive.symbols.DOF_NAMES`), written with plain symbols
        ``q``, ``dq``, ``ddq`` in place of the time functions.
    q, dq, ddq : sympy.Matrix
        The plain symbols standing for the coordinates and their derivatives.
    M, R, K : sympy.Matrix
        Linearised mass, damping and stiffness matrices (n x n, n = 7 or 8).
    F : sympy.Matrix
        Linearised force vector (n x 1): gravity, free lengths, applied loads
        and road inputs, so that ``M ddq + R dq + K q = F``.
    """

    equations: sp.Matrix
    q: sp.Matrix
    dq: sp.Matrix
    ddq: sp.Matrix
    M: sp.Matrix
    R: sp.Matrix
    K: sp.Matrix
    F: sp.Matrix


#: Polar inertia of the plate. It enters the nonlinear (gyroscopic) terms only
#: and must vanish from the linearised model; the generator checks that it does.
I_zz = sp.Symbol("I_zz", positive=True)


#: The force elements of each variant, in the order of :func:`element_forces`: the
#: struts and tires per corner (N, positive pushing their ends apart), the bars'
#: twist moments (N m) and the seat's spring-damper (N).
def element_names(variant: str = "platform") -> tuple[str, ...]:
    names = (*(f"strut_{c}" for c in s.CORNERS), *(f"tire_{c}" for c in s.CORNERS),
             "bar_d", "bar_t")
    return names + (("seat",) if variant == "platform+seat" else ())


def element_forces(variant: str = "platform") -> dict[str, sp.Symbol]:
    """Symbols standing for the element forces in :func:`nonlinear_structure`."""
    return {name: sp.Symbol(f"f_{name}", real=True) for name in element_names(variant)}


def _newton_euler_equations(variant: str = "platform",
                            symbolic_elements: bool = False) -> tuple[sp.Matrix, dict]:
    """Nonlinear equations of motion, one per generalised coordinate, and each force
    element's kinematics ``{name: (deflection, rate)}``: for a strut, tire or seat the
    compression (free length minus length, m) and its rate; for a bar its twist (rad)
    and rate. With ``symbolic_elements`` the element forces stay symbols
    (:func:`element_forces`) instead of the linear laws."""
    p, t = s.params, s.t
    forces = element_forces(variant)
    kinematics: dict[str, tuple[sp.Expr, sp.Expr]] = {}

    def law(name: str, stiffness: sp.Expr, deflection: sp.Expr, damping: sp.Expr,
            rate: sp.Expr) -> sp.Expr:
        kinematics[name] = (deflection, rate)
        return forces[name] if symbolic_elements else stiffness * deflection + damping * rate
    q = s.coordinates(variant)
    u = dict(zip(s.dof_names(variant), q))
    N = ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (u["phi_xx"], N.x))  # rolled frame
    P = A.orientnew("P", "Axis", (u["phi_yy"], A.y))  # plate frame
    O = Point("O")
    O.set_vel(N, 0)
    G = O.locatenew("G", u["u_ss"] * N.z)
    G.set_vel(N, G.pos_from(O).dt(N))

    gravity = -p["g"] * N.z
    plate_force = p["M_s"] * gravity + s.loads["F_ss"] * N.z
    # Applied moments whose generalised forces are M_xx (roll) and M_yy (pitch):
    # A.y is perpendicular to N.x, so the two components do not mix.
    plate_moment = s.loads["M_xx"] * N.x + s.loads["M_yy"] * A.y

    # Anti-roll bars: a torsion spring per axle between the plate's roll and the
    # axle's, ``(u_left - u_right) / track``. Its twist moment T acts on the plate
    # as -T about N.x and on the corner masses as the vertical pair +-T / track
    # (left up for T > 0), the generalised forces of its potential energy
    # ``1/2 K_arb (phi_xx - (u_left - u_right) / track)^2``.
    bar_force = {}
    for axle, (right, left) in (("d", ("dd", "di")), ("t", ("td", "ti"))):
        track = p[f"b_{right}"] + p[f"b_{left}"]
        twist = u["phi_xx"] - (u[f"u_{left}"] - u[f"u_{right}"]) / track
        moment = law(f"bar_{axle}", p[f"K_arb_{axle}"], twist, 0, twist.diff(t))
        plate_moment += -moment * N.x
        bar_force[left], bar_force[right] = moment / track, -moment / track

    equations = []
    for c in s.CORNERS:
        x, y = s.corner_location(c)
        uc = u[f"u_{c}"]
        C = O.locatenew(f"C_{c}", x * N.x + y * N.y + uc * N.z)  # corner mass
        C.set_vel(N, C.pos_from(O).dt(N))
        Q = G.locatenew(f"Q_{c}", x * P.x + y * P.y)  # strut top, on the plate
        Q.v2pt_theory(G, N, P)

        # Suspension strut: length and rate from the vertical separation of
        # its end points; positive force pushes the ends apart.
        length = Q.pos_from(C).dot(N.z)
        rate = (Q.vel(N) - C.vel(N)).dot(N.z)
        strut = law(f"strut_{c}", p[f"K_{c}"], p[f"L_{c}"] - length, p[f"R_{c}"], -rate)
        # Tire: from the road surface (elevation z0, rate dz0) to the corner.
        z0, dz0 = s.road[f"z0_{c}"], s.road_rate[f"dz0_{c}"]
        tire = law(f"tire_{c}", p[f"Kn_{c}"], p[f"Ln_{c}"] - (uc - z0), p[f"Rn_{c}"],
                   -(uc.diff(t) - dz0))

        # Newton, corner mass; its guide reacts in the horizontal plane only.
        m = p[f"M_{c}"]
        resultant = (m * gravity + (tire - strut + bar_force[c] + s.loads[f"F_{c}"]) * N.z)
        equations.append((resultant - m * C.acc(N)).dot(N.z))

        plate_force += strut * N.z
        plate_moment += Q.pos_from(G).cross(strut * N.z)

    if variant == "platform+seat":
        # Seat and occupant: a mass guided vertically above its mounting point S
        # on the plate, on a spring (free length L_seat) and a damper from S.
        x, y = p["x_seat"], p["y_seat"]
        C = O.locatenew("C_seat", x * N.x + y * N.y + u["u_seat"] * N.z)
        C.set_vel(N, C.pos_from(O).dt(N))
        S = G.locatenew("S", x * P.x + y * P.y)
        S.v2pt_theory(G, N, P)
        length = C.pos_from(S).dot(N.z)
        rate = (C.vel(N) - S.vel(N)).dot(N.z)
        seat = law("seat", p["K_seat"], p["L_seat"] - length, p["R_seat"], -rate)
        resultant = p["M_seat"] * gravity + (seat + s.loads["F_seat"]) * N.z
        seat_eq = (resultant - p["M_seat"] * C.acc(N)).dot(N.z)
        plate_force += -seat * N.z
        plate_moment += S.pos_from(G).cross(-seat * N.z)

    # Newton (heave) and Euler (roll, pitch) for the plate, about its CG.
    omega = P.ang_vel_in(N)
    I_G = inertia(P, p["I_xx"], p["I_yy"], I_zz)
    angular_momentum = I_G.dot(omega)
    heave = (plate_force - p["M_s"] * G.acc(N)).dot(N.z)
    euler = plate_moment - angular_momentum.dt(N)
    roll = euler.dot(omega.diff(u["phi_xx"].diff(t), N))
    pitch = euler.dot(omega.diff(u["phi_yy"].diff(t), N))

    rows = equations + [heave, roll, pitch]
    if variant == "platform+seat":
        rows.append(seat_eq)
    return sp.Matrix(rows), kinematics


def _expand(expr: sp.Expr) -> sp.Expr:
    """Expand products, keeping powers of sums such as ``(b_dd + b_di)**2`` whole."""
    return sp.expand(expr, multinomial=False)


def _plain(expr: sp.Matrix, q: sp.Matrix, dq: sp.Matrix, ddq: sp.Matrix,
           variant: str = "platform") -> sp.Matrix:
    """Replace q(t) and its derivatives by plain symbols (highest order first)."""
    t, qt = s.t, s.coordinates(variant)
    expr = expr.subs({qi.diff(t, 2): a for qi, a in zip(qt, ddq)})
    expr = expr.subs({qi.diff(t): v for qi, v in zip(qt, dq)})
    return expr.subs({qi: x for qi, x in zip(qt, q)})


@cache
def derive(variant: str = "platform") -> Derivation:
    """Derive the nonlinear equations and their linearisation.

    Parameters
    ----------
    variant : {"platform", "platform+seat"}
        The paper's 7-DOF platform, or the platform with a seated occupant
        (DOF ``u_seat`` last).

    Returns
    -------
    Derivation
        ``M``, ``R``, ``K``, ``F`` such that ``M ddq + R dq + K q = F`` is the
        linearisation of ``equations`` about ``q = dq = ddq = 0``.
    """
    n = len(s.dof_names(variant))
    q = sp.Matrix(sp.symbols(f"q0:{n}", real=True))
    dq = sp.Matrix(sp.symbols(f"dq0:{n}", real=True))
    ddq = sp.Matrix(sp.symbols(f"ddq0:{n}", real=True))
    f = _plain(_newton_euler_equations(variant)[0], q, dq, ddq, variant)

    # f = F - M ddq - R dq - K q + (higher order): linearise by differentiation.
    zero = {x: 0 for x in (*q, *dq, *ddq)}
    M = (-f.jacobian(ddq)).subs(zero).applyfunc(_expand)
    R = (-f.jacobian(dq)).subs(zero).applyfunc(_expand)
    K = (-f.jacobian(q)).subs(zero).applyfunc(_expand)
    F = f.subs(zero).applyfunc(_expand)
    return Derivation(equations=f, q=q, dq=dq, ddq=ddq, M=M, R=R, K=K, F=F)


@cache
def state_space_rhs(variant: str = "platform") -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """First-order form ``xdot = f(x, u, p)`` of the linearised model.

    Returns
    -------
    x, u, xdot : sympy.Matrix
        State ``x = [q, dq]`` (2 n), input ``u = [loads (n), z0 (4), dz0 (4)]``
        and the right-hand side (2 n), for the variant's ``n`` DOFs.
    """
    d = derive(variant)
    x = sp.Matrix([*d.q, *d.dq])
    u = sp.Matrix(
        [*(s.loads[k] for k in s.load_names(variant)), *s.road.values(), *s.road_rate.values()]
    )
    acc = d.M.LUsolve(d.F - d.R * d.dq - d.K * d.q).applyfunc(_expand)
    return x, u, sp.Matrix([*d.dq, *acc])


def road_input_matrices(variant: str = "platform") -> tuple[sp.Matrix, sp.Matrix]:
    """How the road enters F: ``F = F|flat + Kz z0 + Rz dz0``.

    Returns
    -------
    Kz, Rz : sympy.Matrix
        ``dF/dz0`` and ``dF/d(dz0)``, each n x 4 (corners in the order of
        :data:`derive.symbols.CORNERS`).
    """
    F = derive(variant).F
    Kz = F.jacobian(sp.Matrix(list(s.road.values())))
    Rz = F.jacobian(sp.Matrix(list(s.road_rate.values())))
    return Kz, Rz


@dataclass(frozen=True)
class NonlinearStructure:
    """The nonlinear equations split by what is known in closed form and what a solver
    supplies: ``M(q) ddq = h(q, dq, loads) + G(q) f``, with ``f`` the element forces
    (:func:`element_names`) and each element's kinematics.

    Attributes
    ----------
    q, dq : sympy.Matrix
        Plain symbols of the coordinates and rates.
    mass_diagonal : sympy.Matrix (n x 1)
        ``M(q)`` is diagonal (the corner masses, heave and the seat are vertical
        translations; the plate's roll inertia is ``I_xx cos^2 phi_yy + I_zz sin^2
        phi_yy``, its pitch inertia ``I_yy``); the generator checks it.
    bias : sympy.Matrix (n x 1)
        ``h``: gravity, applied loads and the gyroscopic terms.
    element_map : sympy.Matrix (n x e)
        ``G = dE/df``: how each element force enters the equations.
    deflection, rate : sympy.Matrix (e x 1)
        Each element's compression (struts, tires, seat; m) or twist (bars; rad), and
        its time derivative, in terms of ``q``, ``dq`` and the road.
    """

    q: sp.Matrix
    dq: sp.Matrix
    mass_diagonal: sp.Matrix
    bias: sp.Matrix
    element_map: sp.Matrix
    deflection: sp.Matrix
    rate: sp.Matrix


@cache
def nonlinear_structure(variant: str = "platform") -> NonlinearStructure:
    """The nonlinear model with its force elements left open (see
    :class:`NonlinearStructure`); the linear laws ``f = K deflection + R rate`` give
    back :func:`derive`'s equations (checked in the tests)."""
    n = len(s.dof_names(variant))
    q = sp.Matrix(sp.symbols(f"q0:{n}", real=True))
    dq = sp.Matrix(sp.symbols(f"dq0:{n}", real=True))
    ddq = sp.Matrix(sp.symbols(f"ddq0:{n}", real=True))
    E, kin = _newton_euler_equations(variant, symbolic_elements=True)
    E = _plain(E, q, dq, ddq, variant)
    forces = sp.Matrix(list(element_forces(variant).values()))
    M = (-E.jacobian(ddq)).applyfunc(sp.simplify)
    off = [M[i, j] for i in range(n) for j in range(n) if i != j and M[i, j] != 0]
    if off:  # pragma: no cover - guards the structure the runtime relies on
        raise ValueError(f"the nonlinear mass matrix is not diagonal: {off[:3]}")
    G = E.jacobian(forces).applyfunc(sp.simplify)
    zero = {**{a: 0 for a in ddq}, **{f: 0 for f in forces}}
    h = E.subs(zero).applyfunc(sp.simplify)
    names = element_names(variant)
    deflection = sp.Matrix([_plain(sp.Matrix([kin[k][0]]), q, dq, ddq, variant)[0]
                            for k in names]).applyfunc(sp.simplify)
    rate = sp.Matrix([_plain(sp.Matrix([kin[k][1]]), q, dq, ddq, variant)[0]
                      for k in names]).applyfunc(sp.simplify)
    return NonlinearStructure(q=q, dq=dq, mass_diagonal=sp.Matrix([M[i, i] for i in range(n)]),
                              bias=h, element_map=G, deflection=deflection, rate=rate)
