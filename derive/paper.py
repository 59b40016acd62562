"""The paper's Eqs. (2)-(7), transcribed as printed.

Kept apart from the derivation so that tests can compare the two entry by
entry. Nothing here is used to generate code. The paper prints only the upper
triangle of M, R and K ("sym"); the lower triangle is filled by symmetry.
"""

from __future__ import annotations

import sympy as sp

from derive import symbols as s

p = s.params
_load = s.loads
_road = s.road


def _symmetric(upper: list[list[sp.Expr]]) -> sp.Matrix:
    n = len(upper)
    full = sp.zeros(n, n)
    for i, row in enumerate(upper):
        for j, entry in enumerate(row, start=i):
            full[i, j] = full[j, i] = entry
    return full


def mass_matrix() -> sp.Matrix:
    """Eq. (2)."""
    return sp.diag(
        p["M_dd"], p["M_di"], p["M_td"], p["M_ti"], p["M_s"], p["I_xx"], p["I_yy"]
    )


def _coupled(sym: str, tire: str) -> sp.Matrix:
    """Eqs. (3)-(6): R (sym='R', tire='Rn') and K (sym='K', tire='Kn') share a form."""
    X = {c: p[f"{sym}_{c}"] for c in s.CORNERS}
    Xn = {c: p[f"{tire}_{c}"] for c in s.CORNERS}
    b = {c: p[f"b_{c}"] for c in s.CORNERS}
    e_d, e_t = p["e_d"], p["e_t"]
    X1, X2, X3, X4 = (X[c] + Xn[c] for c in s.CORNERS)
    dd, di, td, ti = (X[c] for c in s.CORNERS)
    Xss = dd + di + td + ti
    Xxy = b["dd"] * e_d * dd - b["di"] * e_d * di - b["td"] * e_t * td + b["ti"] * e_t * ti
    Xsy = e_t * ti - e_d * dd - e_d * di + e_t * td
    Xxx = b["dd"] ** 2 * dd + b["di"] ** 2 * di + b["td"] ** 2 * td + b["ti"] ** 2 * ti
    Xsx = b["ti"] * ti - b["dd"] * dd + b["di"] * di - b["td"] * td
    Xyy = e_d**2 * dd + e_d**2 * di + e_t**2 * td + e_t**2 * ti
    return _symmetric(
        [
            [X1, 0, 0, 0, -dd, b["dd"] * dd, e_d * dd],
            [X2, 0, 0, -di, -b["di"] * di, e_d * di],
            [X3, 0, -td, b["td"] * td, -e_t * td],
            [X4, -ti, -b["ti"] * ti, -e_t * ti],
            [Xss, Xsx, Xsy],
            [Xxx, Xxy],
            [Xyy],
        ]
    )


def damping_matrix() -> sp.Matrix:
    """Eqs. (3)-(4)."""
    return _coupled("R", "Rn")


def stiffness_matrix() -> sp.Matrix:
    """Eqs. (5)-(6)."""
    return _coupled("K", "Kn")


def force_vector() -> sp.Matrix:
    """Eq. (7), including its road terms ``Kn [Ln - z0(t)]`` as printed."""
    g = p["g"]
    rows = []
    for c in s.CORNERS:
        rows.append(
            _load[f"F_{c}"]
            - p[f"M_{c}"] * g
            + p[f"Kn_{c}"] * (p[f"Ln_{c}"] - _road[f"z0_{c}"])
            - p[f"K_{c}"] * p[f"L_{c}"]
        )
    KL = {c: p[f"K_{c}"] * p[f"L_{c}"] for c in s.CORNERS}
    b = {c: p[f"b_{c}"] for c in s.CORNERS}
    rows.append(_load["F_ss"] - p["M_s"] * g + sum(KL.values()))
    rows.append(
        _load["M_xx"]
        - b["dd"] * KL["dd"]
        + b["di"] * KL["di"]
        - b["td"] * KL["td"]
        + b["ti"] * KL["ti"]
    )
    rows.append(
        _load["M_yy"]
        - p["e_d"] * KL["dd"]
        - p["e_d"] * KL["di"]
        + p["e_t"] * KL["td"]
        + p["e_t"] * KL["ti"]
    )
    return sp.Matrix(rows)


#: Nominal values of the paper's Sec. 4 (SI units). The paper prints the rear
#: tire stiffness in "Ns/m"; it is a stiffness, N/m, like the front ones.
NOMINAL: dict[str, float] = {
    **{f"M_{c}": 350.0 for c in s.CORNERS},
    "M_s": 16000.0,
    "I_xx": 10000.0,
    "I_yy": 16000.0,
    **{f"K_{c}": 157913.0 for c in s.CORNERS},
    **{f"Kn_{c}": 1.207e6 for c in s.CORNERS},
    **{f"R_{c}": 12566.0 for c in s.CORNERS},
    **{f"Rn_{c}": 16500.0 for c in s.CORNERS},
    **{f"b_{c}": 1.0 for c in s.CORNERS},
    "e_d": 0.8,
    "e_t": 1.2,
    **{f"L_{c}": 0.5 for c in s.CORNERS},
    **{f"Ln_{c}": 0.2 for c in s.CORNERS},
    "g": 9.81,
    # The paper's platform has no anti-roll bars.
    "K_arb_d": 0.0,
    "K_arb_t": 0.0,
}
