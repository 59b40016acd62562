"""The static state of a platform: ``U_S = K^-1 F_S`` and the springs' static
compressions (what the static/dynamic split of Sec. 2, ``U = U_S + U_D``, and every
solver's absolute heights start from)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from suspension._generated import DOF_NAMES
from suspension.errors import ParameterError
from suspension.model.equations import _largest
from suspension.model.parameters import Parameters

CORNERS = ("dd", "di", "td", "ti")


@dataclass(frozen=True)
class EquilibriumResult:
    """The static state ``K U_S = F_S``.

    Attributes
    ----------
    U : ndarray, (n_samples, d) or (d,)
        Static displacements ``U_S`` (absolute heights, m; rotations, rad), ``d``
        DOFs (7, or 8 with a seat).
    F : ndarray, (n_samples, d) or (d,)
        The static force ``F_S`` it balances (Eq. 7 with the given loads/road).
    tire_compression_m, strut_compression_m : ndarray, (n_samples, 4) or (4,)
        Static compression of each tire (``Ln - (u_c - z0_c)``) and each
        suspension spring (``L - (plate point - u_c)``), corners dd, di, td, ti.
    dof_names : tuple of str
    seat_compression_m : ndarray, (n_samples,) or (), or None
        Static compression of the seat spring (``L_seat - (u_seat - mount
        height)``), its static deflection under the occupant; None without a seat.
    """

    U: np.ndarray
    F: np.ndarray
    tire_compression_m: np.ndarray
    strut_compression_m: np.ndarray
    dof_names: tuple[str, ...] = DOF_NAMES
    seat_compression_m: np.ndarray | None = None


def static_state(params: Parameters, K: np.ndarray, F: np.ndarray,
                 z0: Any = None) -> EquilibriumResult:
    """``U_S = K^-1 F`` and the springs' static compressions, from M, K already checked;
    a state or compression that overflows (absurd free lengths, g or loads over a soft
    K: F itself is finite) is a :class:`~suspension.errors.ParameterError`."""
    with np.errstate(over="ignore", invalid="ignore"):  # checked below, by sample
        try:
            U = np.linalg.solve(K, F[..., None])[..., 0]
        except np.linalg.LinAlgError:  # NumPy's name for a non-finite solution here
            U = np.full(np.broadcast_shapes(K.shape[:-1], F.shape), np.nan)
        z = np.zeros(4) if z0 is None else _road(params, z0)
        # broadcast: a batch may sample some free lengths and hold the others as scalars
        Ln = np.stack(np.broadcast_arrays(*[getattr(params, f"Ln_{c}") for c in CORNERS]),
                      axis=-1)
        tire = Ln - (U[..., :4] - z)
        strut = []
        for k, c in enumerate(CORNERS):
            x, y = params.corner_xy(c)
            plate_point = U[..., 4] + y * U[..., 5] - x * U[..., 6]
            strut.append(getattr(params, f"L_{c}") - (plate_point - U[..., k]))
        seat = None
        if params.has_seat:
            mount = U[..., 4] + params.y_seat * U[..., 5] - params.x_seat * U[..., 6]
            seat = params.L_seat - (U[..., 7] - mount)
    _check_finite_state(params, U, tire, strut, seat)
    return EquilibriumResult(U=U, F=F, tire_compression_m=tire,
                             strut_compression_m=np.stack(strut, axis=-1),
                             dof_names=params.dof_names, seat_compression_m=seat)


def _check_finite_state(params: Parameters, U, tire, strut, seat) -> None:
    n = params.n_samples or 1
    bad = np.zeros(n, dtype=bool)
    for part in (U, tire, *strut, *([] if seat is None else [seat])):
        part = np.asarray(part)
        rows = part.reshape(n, -1) if part.size >= n else np.broadcast_to(part, (n, 1))
        bad |= ~np.isfinite(rows).all(axis=1)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    where = "" if params.n_samples is None else f" in sample {i}"
    raise ParameterError(
        f"the static state overflows{where}: U_S = K^-1 F_S (or a spring's compression "
        f"from it) leaves the float range; {_largest(params, i)}; free lengths, g and the "
        "loads over the platform's stiffness must keep the static heights finite")


def _road(params: Parameters, z0: Any) -> np.ndarray:
    from suspension._generated import ROAD_NAMES
    from suspension.model.equations import as_vector

    return as_vector("z0", z0, ROAD_NAMES, params.n_samples)
