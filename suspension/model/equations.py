"""The linear model of Eq. (1), ``M U'' + R U' + K U = F``, evaluated through a backend.

Shape convention (used throughout the package): samples first. Scalar
parameters give ``(d, d)`` matrices and ``(d,)`` vectors; parameters holding
``n`` samples give ``(n, d, d)`` and ``(n, d)``, where ``d`` is the number of
DOFs of the parameters' model variant (``params.dof_names``): 7 for the paper's
platform, 8 with a seated occupant (``u_seat`` last).

Two backends evaluate the same generated expressions: ``"numpy"`` (vectorised
over samples, the default) and ``"casadi"`` (the ``casadi.Function`` objects,
mapped over samples; CasADi is imported only when asked for).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Union

import numpy as np

import importlib
from types import ModuleType

from suspension._generated import (
    DOF_NAMES,
    ROAD_NAMES,
    ROAD_RATE_NAMES,
    VARIANTS,
)
from suspension.errors import BackendError, InputError, ParameterError
from suspension.model.parameters import Parameters, real_array

BACKENDS = ("numpy", "casadi")

VectorInput = Union[None, float, Sequence[float], np.ndarray, Mapping[str, Any]]


def _check_backend(backend: str) -> None:
    if backend not in BACKENDS:
        raise BackendError(
            f"backend is {backend!r}; it must be one of {', '.join(map(repr, BACKENDS))}"
        )


def _check_params(params: Any) -> Parameters:
    if not isinstance(params, Parameters):
        held = ("a System: it holds its matrices (system.M, system.R, system.K) and its "
                "force (system.force()); its parameters are system.params"
                if type(params).__name__ == "System" else f"a {type(params).__name__}")
        raise TypeError(f"params is {held}; it must be a suspension.Parameters")
    return params


def as_vector(
    arg: str, value: VectorInput, names: Sequence[str], n_samples: int | None
) -> np.ndarray:
    """Normalise a load or road input to an array of shape ``(len(names),)`` or ``(n, len(names))``.

    Parameters
    ----------
    arg : str
        Argument name, for error messages.
    value : None, mapping, or array-like
        None (all zero); a mapping from some of ``names`` to scalars or
        per-sample arrays; or an array of shape ``(k,)`` or ``(n_samples, k)``.
    names : sequence of str
        The component names, in order (``k = len(names)``).
    n_samples : int or None
        Number of parameter samples, or None for scalar parameters.
    """
    k = len(names)
    if value is None:
        return np.zeros(k)
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - set(names))
        if unknown:
            hint = ("; it acts on the seated occupant of the variant 'platform+seat'"
                    if unknown[0] in ("F_seat", "u_seat") else "")
            raise InputError(
                f"{arg} has unknown component {unknown[0]!r}; allowed are {', '.join(names)}"
                f"{hint}"
            )
        parts = [real_array(f"{arg}[{name!r}]", value.get(name, 0.0), InputError,
                            "a real number or a 1-D array of real numbers")
                 for name in names]
        try:
            out = np.stack(np.broadcast_arrays(*parts), axis=-1)
        except ValueError:
            raise InputError(f"{arg} components do not broadcast together") from None
    else:
        out = real_array(arg, value, InputError,
                         f"{len(names)} real numbers ({', '.join(names)}) or a mapping of them")
    allowed = f"({k},)" + (f" or ({n_samples}, {k})" if n_samples else "")
    if out.ndim == 0 or out.shape[-1] != k or out.ndim > 2:
        raise InputError(f"{arg} has shape {out.shape}; it must have shape {allowed}")
    if out.ndim == 2 and out.shape[0] != (n_samples or 1):
        raise InputError(f"{arg} has shape {out.shape}; it must have shape {allowed}")
    if out.ndim == 2 and n_samples is None:
        out = out[0]
    if not np.all(np.isfinite(out)):
        raise InputError(f"{arg} holds a non-finite value; every entry must be finite")
    return out


def generated_module(variant: str, backend: str = "numpy") -> ModuleType:
    """The generated module of a model variant (``"numpy"`` or ``"casadi"``)."""
    v = VARIANTS[variant]
    name = v.numpy_module if backend == "numpy" else v.casadi_module
    return importlib.import_module(f"suspension._generated.{name}")


def _casadi_eval(name: str, params: Parameters, u: np.ndarray | None = None) -> np.ndarray:
    """Evaluate a generated CasADi function over the samples; samples-first output."""
    f = generated_module(params.variant, "casadi").functions()[name]
    P = params.as_array().T  # (n_params, n)
    n = P.shape[1]
    fm = f.map(n) if n > 1 else f
    args = [P] if u is None else [P, np.broadcast_to(u, (n, u.shape[-1])).T]
    out = np.array(fm(*args))  # (rows, cols * n)
    rows = f.size1_out(0)
    cols = f.size2_out(0)
    out = out.reshape(rows, n, cols).transpose(1, 0, 2)
    if cols == 1:
        out = out[..., 0]
    return out if params.n_samples is not None else out[0]


def matrices(
    params: Parameters, backend: str = "numpy"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, damping and stiffness matrices of Eq. (1).

    Parameters
    ----------
    params : Parameters
        Scalar parameters or ``n`` samples.
    backend : {"numpy", "casadi"}
        Which generated implementation evaluates them.

    Returns
    -------
    M, R, K : numpy.ndarray
        Each ``(d, d)`` for scalar parameters, ``(n, d, d)`` for ``n`` samples;
        rows and columns in the order of ``params.dof_names`` (``d`` = 7 for the
        platform, 8 with a seat).

    Examples
    --------
    >>> M, R, K = matrices(Parameters.paper())
    >>> M.shape, float(K[0, 0])
    ((7, 7), 1364913.0)
    >>> matrices(Parameters.paper().with_seat())[0].shape
    (8, 8)
    """
    params = _check_params(params)
    _check_backend(backend)
    if backend == "casadi":
        out = tuple(
            _casadi_eval(name, params)
            for name in ("mass_matrix", "damping_matrix", "stiffness_matrix")
        )
    else:
        a = params.args()
        numpy_model = generated_module(params.variant)
        with _overflow_guard(params, "M, R and K"):
            out = (
                numpy_model.mass_matrix(*a),
                numpy_model.damping_matrix(*a),
                numpy_model.stiffness_matrix(*a),
            )
    _check_finite(params, "M, R and K", 2, *out)
    return out  # type: ignore[return-value]


class _overflow_guard:
    """Evaluate generated code quietly; Python-float overflow becomes a ParameterError."""

    def __init__(self, params: Parameters, what: str) -> None:
        self.params, self.what = params, what
        self.state = np.errstate(over="ignore", invalid="ignore")

    def __enter__(self) -> None:
        self.state.__enter__()

    def __exit__(self, kind, exc, tb) -> bool:
        self.state.__exit__(kind, exc, tb)
        if kind is OverflowError:
            raise ParameterError(
                f"{self.what} overflow: {_largest(self.params)}; the model's products of "
                "parameters must stay finite"
            ) from None
        if kind is ZeroDivisionError:  # e.g. a track (b_dd + b_di)^2 that underflows to 0
            raise ParameterError(
                f"{self.what} cannot be evaluated: a denominator underflows to 0; "
                f"{_smallest(self.params)}; the model's lengths (and their squares) must stay "
                "above the smallest float, about 1e-154 m"
            ) from None
        return False


def _largest(params: Parameters, i: int = 0) -> str:
    """The largest parameter values of sample ``i``, for overflow messages."""
    from suspension.model.parameters import UNITS

    values = {k: float(np.atleast_1d(v)[i if np.ndim(v) else 0])
              for k, v in params.to_dict().items()}
    ranked = sorted(values, key=lambda k: -abs(values[k]))
    huge = [k for k in ranked if abs(values[k]) > 1e100] or ranked[:1]
    return "the largest parameter" + ("s are " if len(huge) > 1 else " is ") + ", ".join(
        f"{k} = {values[k]:.3g} {UNITS[k]}" for k in huge[:3])


def _smallest(params: Parameters, i: int = 0) -> str:
    """The smallest nonzero parameter values of sample ``i``, for underflow messages."""
    from suspension.model.parameters import UNITS

    values = {k: float(np.atleast_1d(v)[i if np.ndim(v) else 0])
              for k, v in params.to_dict().items() if np.any(v != 0)}
    ranked = sorted(values, key=lambda k: abs(values[k]))
    tiny = [k for k in ranked if abs(values[k]) < 1e-100] or ranked[:1]
    return "the smallest parameter" + ("s are " if len(tiny) > 1 else " is ") + ", ".join(
        f"{k} = {values[k]:.3g} {UNITS[k]}" for k in tiny[:3])


def _check_finite(params: Parameters, what: str, core: int, *arrays: np.ndarray) -> None:
    """Refuse results that overflowed (finite parameters whose products are not);
    ``core`` is the number of trailing axes of one sample's result."""
    for a in arrays:
        ok = np.atleast_1d(np.isfinite(a).all(axis=tuple(range(-core, 0))))
        if not np.all(ok):
            i = int(np.argmin(ok))
            where = "" if params.n_samples is None else f" in sample {i}"
            raise ParameterError(
                f"{what} overflow{where}: {_largest(params, i)}; the model's products of "
                "parameters must stay finite"
            )


def force(
    params: Parameters,
    loads: VectorInput = None,
    z0: VectorInput = None,
    dz0: VectorInput = None,
    backend: str = "numpy",
) -> np.ndarray:
    """Force vector F of Eq. (1) at one instant.

    Parameters
    ----------
    params : Parameters
        Scalar parameters or ``n`` samples.
    loads : mapping or array-like, optional
        Applied loads ``F_dd, F_di, F_td, F_ti, F_ss`` (N) and ``M_xx, M_yy``
        (N m), and ``F_seat`` (N) with a seat: a mapping by name, or an array
        ``(d,)`` or ``(n, d)`` (``params.load_names``). Default 0.
    z0 : mapping or array-like, optional
        Road elevation under each tire (m, positive up), keys ``z0_dd`` ... or an
        array ``(4,)`` / ``(n, 4)``. Default: flat road.
    dz0 : mapping or array-like, optional
        Road elevation rates (m/s), keys ``dz0_dd`` ... or an array. Default 0.
    backend : {"numpy", "casadi"}

    Returns
    -------
    numpy.ndarray
        ``(d,)`` or ``(n, d)``. With no loads and a flat road this is the static
        force of Eq. (7): gravity and the springs' free lengths.

    Examples
    --------
    >>> F = force(Parameters.paper())
    >>> round(float(F[4]), 1)  # -M_s g + sum K L
    158866.0
    """
    params = _check_params(params)
    _check_backend(backend)
    n = params.n_samples
    L = as_vector("loads", loads, params.load_names, n)
    Z = as_vector("z0", z0, ROAD_NAMES, n)
    dZ = as_vector("dz0", dz0, ROAD_RATE_NAMES, n)
    what = "F" + (" (with the given loads and road)" if any(
        v is not None for v in (loads, z0, dz0)) else "")
    if backend == "casadi":
        lead = np.broadcast_shapes(L.shape[:-1], Z.shape[:-1], dZ.shape[:-1])
        u = np.concatenate(
            [np.broadcast_to(a, lead + a.shape[-1:]) for a in (L, Z, dZ)], axis=-1
        )
        F = _casadi_eval("force_vector", params, u)
    else:
        with _overflow_guard(params, what):
            F = generated_module(params.variant).force_vector(
                *params.args(), *np.moveaxis(L, -1, 0), *np.moveaxis(Z, -1, 0),
                *np.moveaxis(dZ, -1, 0),
            )
    _check_finite(params, what, 1, F)
    return F


def road_input_matrices(params: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """How the road enters F: ``F = F_flat + Kz @ z0 + Rz @ dz0``.

    Returns
    -------
    Kz, Rz : numpy.ndarray
        ``(d, 4)`` or ``(n, d, 4)``; columns are the corners ``dd, di, td, ti``.
    """
    params = _check_params(params)
    a = params.args()
    numpy_model = generated_module(params.variant)
    with _overflow_guard(params, "the road input matrices"):
        out = numpy_model.road_stiffness_matrix(*a), numpy_model.road_damping_matrix(*a)
    _check_finite(params, "the road input matrices", 2, *out)
    return out


__all__ = ["BACKENDS", "DOF_NAMES", "as_vector", "force",
           "generated_module", "matrices", "road_input_matrices"]
