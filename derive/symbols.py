"""Names and SymPy symbols of the 7-DOF platform and its variants: the project's public
contract.

Every name here is an ASCII form of the paper's notation. The orders are fixed:
the generated functions take their arguments in these orders, and
``suspension`` re-exports the tuples from the generated module so that the
runtime never needs this module (or SymPy).

Axes follow ISO 8855: x forward, y to the left, z up. Corner suffixes:
``dd`` right front, ``di`` left front, ``td`` right rear, ``ti`` left rear
(Spanish *delantero/trasero derecho/izquierdo*).
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

CORNERS: tuple[str, ...] = ("dd", "di", "td", "ti")

#: Degrees of freedom, in the order of the paper's vector U (Eq. 7).
DOF_NAMES: tuple[str, ...] = (
    "u_dd", "u_di", "u_td", "u_ti", "u_ss", "phi_xx", "phi_yy",
)

#: Model parameters, in the order every generated function takes them.
PARAMETER_NAMES: tuple[str, ...] = (
    "M_dd", "M_di", "M_td", "M_ti", "M_s", "I_xx", "I_yy",
    "K_dd", "K_di", "K_td", "K_ti",
    "Kn_dd", "Kn_di", "Kn_td", "Kn_ti",
    "R_dd", "R_di", "R_td", "R_ti",
    "Rn_dd", "Rn_di", "Rn_td", "Rn_ti",
    "b_dd", "b_di", "b_td", "b_ti", "e_d", "e_t",
    "L_dd", "L_di", "L_td", "L_ti",
    "Ln_dd", "Ln_di", "Ln_td", "Ln_ti",
    "g",
    "K_arb_d", "K_arb_t",
)

#: The model variants generated from the derivation: the paper's platform, and
#: the platform carrying a seated occupant (an eighth DOF).
VARIANTS: tuple[str, ...] = ("platform", "platform+seat")

#: The seated occupant: seat-and-occupant mass on a spring and damper standing on
#: the plate at ``(x_seat, y_seat)`` (m, from the plate's CG, ISO 8855 axes), with
#: the spring's free length ``L_seat``.
SEAT_PARAMETER_NAMES: tuple[str, ...] = (
    "M_seat", "K_seat", "R_seat", "L_seat", "x_seat", "y_seat",
)
SEAT_DOF_NAMES: tuple[str, ...] = DOF_NAMES + ("u_seat",)
SEAT_LOAD_NAMES: tuple[str, ...] = ("F_dd", "F_di", "F_td", "F_ti", "F_ss", "M_xx", "M_yy",
                                    "F_seat")

#: Applied loads: vertical forces on the corner masses and the plate (N), and
#: moments about the roll and pitch axes of the plate (N m).
LOAD_NAMES: tuple[str, ...] = ("F_dd", "F_di", "F_td", "F_ti", "F_ss", "M_xx", "M_yy")

#: Road elevation under each tire (m, positive up).
ROAD_NAMES: tuple[str, ...] = tuple(f"z0_{c}" for c in CORNERS)

#: Road elevation rates (m/s), entering through the tire dampers.
ROAD_RATE_NAMES: tuple[str, ...] = tuple(f"dz0_{c}" for c in CORNERS)

params: dict[str, sp.Symbol] = {
    name: sp.Symbol(name, positive=True) for name in PARAMETER_NAMES + SEAT_PARAMETER_NAMES
    if name not in ("x_seat", "y_seat")
}
params.update({name: sp.Symbol(name, real=True) for name in ("x_seat", "y_seat")})
loads: dict[str, sp.Symbol] = {name: sp.Symbol(name, real=True) for name in SEAT_LOAD_NAMES}
road: dict[str, sp.Symbol] = {name: sp.Symbol(name, real=True) for name in ROAD_NAMES}
road_rate: dict[str, sp.Symbol] = {
    name: sp.Symbol(name, real=True) for name in ROAD_RATE_NAMES
}

#: Generalised coordinates as functions of time (for the derivation).
q = sp.Matrix(dynamicsymbols(" ".join(DOF_NAMES)))
#: Time.
t = dynamicsymbols._t


def _check_variant(variant: str) -> None:
    if variant not in VARIANTS:
        raise ValueError(f"variant is {variant!r}; it must be one of {', '.join(VARIANTS)}")


def dof_names(variant: str = "platform") -> tuple[str, ...]:
    """The DOFs of a model variant, in the order of its vectors."""
    _check_variant(variant)
    return DOF_NAMES if variant == "platform" else SEAT_DOF_NAMES


def parameter_names(variant: str = "platform") -> tuple[str, ...]:
    """The parameters of a model variant, in its generated functions' argument order."""
    _check_variant(variant)
    return PARAMETER_NAMES if variant == "platform" else PARAMETER_NAMES + SEAT_PARAMETER_NAMES


def load_names(variant: str = "platform") -> tuple[str, ...]:
    """The applied loads of a model variant (one per DOF)."""
    _check_variant(variant)
    return LOAD_NAMES if variant == "platform" else SEAT_LOAD_NAMES


def coordinates(variant: str = "platform") -> sp.Matrix:
    """The generalised coordinates of a variant as functions of time."""
    return sp.Matrix(dynamicsymbols(" ".join(dof_names(variant))))


def corner_location(corner: str) -> tuple[sp.Expr, sp.Expr]:
    """Plan position (x, y) of a corner's attachment point relative to the plate's CG.

    Front corners lie ``e_d`` ahead of the CG, rear corners ``e_t`` behind it;
    left corners ``b`` to the left (+y), right corners ``b`` to the right (-y).
    """
    x = params["e_d"] if corner[0] == "d" else -params["e_t"]
    b = params[f"b_{corner}"]
    y = -b if corner[1] == "d" else b
    return x, y
