"""Static equilibrium and the static/dynamic split of Sec. 2 (``U = U_S + U_D``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from suspension.errors import ParameterError
from suspension.model.parameters import Parameters
from suspension.model.static import CORNERS, EquilibriumResult, _road, static_state
from suspension.model.system import System, assembled


def equilibrium(params: Parameters | System, loads: Any = None, z0: Any = None,
                backend: str = "numpy", check: bool = True) -> EquilibriumResult:
    """Static equilibrium of Eq. (1): solve ``K U_S = F_S``.

    Parameters
    ----------
    params : Parameters or System
        One platform or ``n`` samples, or their assembled system
        (:class:`~suspension.model.system.System`).
    loads, z0 : optional
        Constant loads and road elevations (see :func:`suspension.force`);
        by default none and a flat road, the paper's static case.
    backend : {"numpy", "casadi"}
    check : bool
        Refuse (:class:`~suspension.errors.ParameterError`, naming the first bad
        sample, the corner, the value and the parameters to look at) an
        equilibrium that is not a physical state with the package's absolute
        heights: a corner mass below the road under it (tire compressed by more
        than its free length ``Ln``), the plate below a corner mass (suspension
        spring compressed by more than ``L``) or a tire in tension (tires carry
        no tension). ``check=False`` returns the linear model's solution anyway.
        Singular or ill-conditioned M or K are refused either way
        (:func:`suspension.model.conditioning.check_conditioning`).

    Returns
    -------
    EquilibriumResult

    Notes
    -----
    :func:`suspension.transient` (and so the Monte Carlo engine) computes the
    same state for its static/dynamic split without this physical check: with
    the paper's free lengths, Gamma-sampled platforms at the largest dispersion
    (1/sqrt(3) on the springs) cross it legitimately (a soft strut sags by more
    than ``L = 0.5 m`` in a large share of samples, a stiff diagonal lifts a tire
    in a few per mille) while their linear dynamics stay well defined.

    Examples
    --------
    >>> eq = equilibrium(Parameters.paper())
    >>> round(float(eq.tire_compression_m[0]), 4)  # front tire: lever-rule share + wheel
    0.0419
    """
    system = assembled(params, backend)
    params = system.params
    if loads is None and z0 is None:
        eq = system.static
    else:
        eq = static_state(params, system.K, system.force(loads=loads, z0=z0), z0)
    if check:
        _check_physical(params, eq, None if z0 is None else _road(params, z0),
                        given=loads is not None or z0 is not None)
    return eq


_WORDS = {"dd": "right front", "di": "left front", "td": "right rear", "ti": "left rear"}
_DIAGONAL = {"dd": "ti", "di": "td", "td": "di", "ti": "dd"}
#: Round-off allowance of the checks, relative to the heights involved.
_RTOL = 1e-9


def _check_physical(params: Parameters, eq: EquilibriumResult, z: np.ndarray | None,
                    given: bool) -> None:
    """Raise ParameterError for the first sample whose equilibrium is not physical."""
    Ln = np.stack(np.broadcast_arrays(*[getattr(params, f"Ln_{c}") for c in CORNERS]), axis=-1)
    L = np.stack(np.broadcast_arrays(*[getattr(params, f"L_{c}") for c in CORNERS]), axis=-1)
    tire = np.atleast_2d(eq.tire_compression_m)
    strut = np.atleast_2d(eq.strut_compression_m)
    U = np.atleast_2d(eq.U)
    zz = np.zeros(4) if z is None else z
    scale = _RTOL * (np.abs(U[:, :4]) + np.abs(U[:, 4:5]) + np.abs(np.atleast_2d(zz))
                     + np.abs(np.atleast_2d(Ln)) + np.abs(np.atleast_2d(L)))
    scale = np.maximum(scale, 1e-300)
    below = tire - Ln > scale       # corner mass below the road under it
    tension = tire < -scale         # tire longer than its free length
    sunk = strut - L > scale        # plate point below its corner mass
    bad = below | tension | sunk
    if eq.seat_compression_m is not None:
        seat = np.atleast_1d(eq.seat_compression_m)
        L_seat = np.broadcast_to(params.L_seat, seat.shape)
        low = seat - L_seat > _RTOL * (np.abs(U[:, 7]) + np.abs(U[:, 4]) + L_seat) + 1e-300
        if low.any() and not bad.any(axis=1)[: int(np.argmax(low)) + 1].any():
            i = int(np.argmax(low))
            where = "" if params.n_samples is None else f"sample {i}: "
            p = params.sample(i) if params.n_samples is not None else params
            raise ParameterError(
                f"{where}at equilibrium the seat rests {seat[i] - p.L_seat:.3g} m below its "
                f"mount on the plate: its spring is compressed by {seat[i]:.3g} m, more than its "
                f"free length L_seat = {p.L_seat:g} m; look at L_seat, K_seat = {p.K_seat:.4g} "
                f"N/m and M_seat = {p.M_seat:g} kg (static deflection M_seat g / K_seat = "
                f"{p.M_seat * p.g / p.K_seat:.3g} m)"
            )
    if not bad.any():
        return
    i, k = (int(v) for v in np.argwhere(bad)[0])
    c = CORNERS[k]
    where = "" if params.n_samples is None else f"sample {i}: "
    p = params.sample(i) if params.n_samples is not None else params
    extra = " and the loads and road given" if given else ""
    loads = (f"the load it carries (M_s = {p.M_s:g} kg, M_{c} = {getattr(p, f'M_{c}'):g} kg, "
             f"g = {p.g:g} m/s^2, e_d = {p.e_d:g} m, e_t = {p.e_t:g} m{extra})")
    Ln_c, L_c = getattr(p, f"Ln_{c}"), getattr(p, f"L_{c}")
    if below[i, k]:
        raise ParameterError(
            f"{where}at equilibrium the {_WORDS[c]} corner mass ({c}) rests "
            f"{tire[i, k] - Ln_c:.3g} m below the road under it: its tire is compressed by "
            f"{tire[i, k]:.3g} m, more than its free length Ln_{c} = {Ln_c:g} m; look at "
            f"Ln_{c}, the tire stiffness Kn_{c} = {getattr(p, f'Kn_{c}'):.4g} N/m and {loads}"
        )
    if tension[i, k]:
        o = _DIAGONAL[c]
        raise ParameterError(
            f"{where}at equilibrium the {_WORDS[c]} tire ({c}) is in tension: stretched "
            f"{-tire[i, k]:.3g} m beyond its free length Ln_{c} = {Ln_c:g} m, it would pull "
            f"the wheel down with {-tire[i, k] * getattr(p, f'Kn_{c}'):.4g} N, but tires carry "
            f"no tension; look at {'the loads and road given, ' if given else ''}the spring "
            f"balance across the diagonals (K_{c} = {getattr(p, f'K_{c}'):.4g} N/m and Kn_{c} = "
            f"{getattr(p, f'Kn_{c}'):.4g} N/m against K_{o} = {getattr(p, f'K_{o}'):.4g} N/m and "
            f"Kn_{o} = {getattr(p, f'Kn_{o}'):.4g} N/m), the free lengths L_*, Ln_* and the "
            "geometry (b_*, e_d, e_t)"
        )
    raise ParameterError(
        f"{where}at equilibrium the plate rests {strut[i, k] - L_c:.3g} m below the "
        f"{_WORDS[c]} corner mass ({c}): the suspension spring is compressed by "
        f"{strut[i, k]:.3g} m, more than its free length L_{c} = {L_c:g} m; look at L_{c}, "
        f"the spring stiffness K_{c} = {getattr(p, f'K_{c}'):.4g} N/m and {loads}"
    )
