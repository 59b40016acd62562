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


class MatrixSample:
    """Parameters whose M, R and K are given as sampled matrices ``(n, d, d)`` (the
    nonparametric model's, :mod:`suspension.nonparametric`), everything else (the
    loads, the road input) from the parameters. Every solver takes it where it takes
    :class:`Parameters`; attributes not set here are the parameters'.

    The random matrices act on the motion about the parameters' own static state
    ``U_S = K_p^-1 F_p``: the force is ``F_p + (K - K_p) U_S``, so that the static
    state stays the parameters' (with the absolute heights of Eq. 7, F holds the
    springs' ``K L`` terms; a random K against the parameters' F would move the
    static state by metres) and the random operator governs the dynamics."""

    def __init__(self, params: Parameters, M: np.ndarray, R: np.ndarray, K: np.ndarray,
                 K_params: np.ndarray | None = None) -> None:
        if not isinstance(params, Parameters):
            raise TypeError(f"params is a {type(params).__name__}; it must be a Parameters")
        d = len(params.dof_names)
        for name, A in (("M", M), ("R", R), ("K", K)):
            if A.ndim != 3 or A.shape[1:] != (d, d):
                raise InputError(f"{name} has shape {A.shape}; it must be (n, {d}, {d})")
        n = M.shape[0]
        if params.n_samples not in (None, n) or R.shape[0] != n or K.shape[0] != n:
            raise InputError("the sampled matrices and the parameters must hold the same "
                             "number of samples")
        self.params, self.M, self.R, self.K = params, M, R, K
        Kp = matrices(params)[2] if K_params is None else K_params
        U_S = np.linalg.solve(Kp, force(params)[..., None])  # (n or 1, d, 1)
        self.static_offset = ((K - Kp) @ U_S)[..., 0]        # (n, d)

    @property
    def n_samples(self) -> int:
        return self.M.shape[0]

    def sample(self, i: int) -> Parameters:
        """The parameters of sample ``i`` (for messages; the matrices are not kept)."""
        return self.params.sample(i) if self.params.n_samples is not None else self.params

    def __getattr__(self, name: str) -> Any:
        if name in ("params", "M", "R", "K", "static_offset") or name.startswith("__"):
            raise AttributeError(name)  # not set yet (e.g. while unpickling)
        return getattr(self.params, name)


def _check_params(params: Any) -> Parameters:
    if not isinstance(params, (Parameters, MatrixSample)):
        raise TypeError(
            f"params is a {type(params).__name__}; it must be a suspension.Parameters"
        )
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
    if isinstance(params, MatrixSample):
        return params.M, params.R, params.K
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
    if isinstance(params, MatrixSample):  # the parameters' F, about their static state
        return force(params.params, loads, z0, dz0, backend) + params.static_offset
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


#: Largest condition number of M or K the solvers accept (about 1e-4 of 1 / eps).
COND_LIMIT = 1e12

#: The parameter behind each diagonal entry of M (Eq. 2 is diagonal).
_MASS_NAMES = ("M_dd", "M_di", "M_td", "M_ti", "M_s", "I_xx", "I_yy", "M_seat")
_CORNERS = ("dd", "di", "td", "ti")
#: The unit of each diagonal entry of K (the seat's DOF last).
_K_UNITS = ("N/m",) * 5 + ("N m/rad",) * 2 + ("N/m",)


def _diagonal_terms(p: Parameters, j: int, kind: str = "K") -> list[tuple[float, str]]:
    """The terms of the diagonal entry ``K[j, j]`` (Eq. 4; ``kind="R"``: ``R[j, j]``,
    Eq. 3) of one scalar platform, each with the parameters it comes from."""
    unit = "N/m" if kind == "K" else "N s/m"

    def name(stem: str) -> str:
        return f"{stem}_{c} = {getattr(p, f'{stem}_{c}'):.3g} {unit}"

    def seat(arm: str | None) -> list[tuple[float, str]]:
        if not p.has_seat:
            return []
        k = getattr(p, f"{kind}_seat")
        text = f"{kind}_seat = {k:.3g} {unit}"
        if arm is None:
            return [(k, text)]
        a = getattr(p, arm)
        return [(k * a * a, f"{text} with {arm} = {a:.3g} m")]

    if j == 7:
        return seat(None)
    if j < 4:
        c = _CORNERS[j]
        terms = [(getattr(p, f"{kind}_{c}"), name(kind)), (getattr(p, f"{kind}n_{c}"), name(kind + "n"))]
        if kind == "K":
            axle = c[0]
            track = getattr(p, f"b_{axle}d") + getattr(p, f"b_{axle}i")
            k = getattr(p, f"K_arb_{axle}")
            terms.append((k / track**2, f"K_arb_{axle} = {k:.3g} N m/rad over its track "
                                        f"{track:.3g} m squared"))
        return terms
    terms = seat({4: None, 5: "y_seat", 6: "x_seat"}[j])
    if j == 5 and kind == "K":
        terms += [(p.K_arb_d, f"K_arb_d = {p.K_arb_d:.3g} N m/rad"),
                  (p.K_arb_t, f"K_arb_t = {p.K_arb_t:.3g} N m/rad")]
    for c in _CORNERS:
        k = getattr(p, f"{kind}_{c}")
        if j == 4:
            terms.append((k, name(kind)))
        elif j == 5:
            b = getattr(p, f"b_{c}")
            terms.append((k * b * b, f"{name(kind)} with b_{c} = {b:.3g} m"))
        else:
            arm = "e_d" if c[0] == "d" else "e_t"
            e = getattr(p, arm)
            terms.append((k * e * e, f"{name(kind)} with {arm} = {e:.3g} m"))
    return terms


def _dominant(p: Parameters, j: int, kind: str = "K") -> str:
    return max(_diagonal_terms(p, j, kind), key=lambda t: t[0])[1]


def _mass(p: Parameters, j: int) -> str:
    name = _MASS_NAMES[j]
    return f"{name} = {getattr(p, name):.3g} {'kg m^2' if name[0] == 'I' else 'kg'}"


def _eigenvalue_bounds(K3: np.ndarray, finite: np.ndarray,
                       exact: bool) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the extreme eigenvalues of each K (NaN where K is not
    finite): exact from ``eigvalsh`` if asked, else from a Cholesky factor L,
    ``lambda_max <= trace(K)`` and ``lambda_min >= det(K) / trace(K)^6`` (all
    eigenvalues positive); -inf / inf where K is not positive definite."""
    n = K3.shape[-1]
    lo = np.full(K3.shape[0], np.nan)
    hi = np.full(K3.shape[0], np.nan)
    if exact:
        if np.any(finite):
            w = np.linalg.eigvalsh(K3[finite])
            lo[finite], hi[finite] = w[:, 0], w[:, -1]
        return lo, hi
    try:
        L = np.linalg.cholesky(K3 if finite.all() else np.where(finite[:, None, None], K3,
                                                                np.eye(n)))
    except np.linalg.LinAlgError:  # some K not positive definite: let eigvalsh say which
        return np.full(K3.shape[0], -np.inf), np.full(K3.shape[0], np.inf)
    trace = np.trace(K3, axis1=-2, axis2=-1)
    log_det = 2.0 * np.log(np.diagonal(L, axis1=-2, axis2=-1)).sum(axis=-1)
    lo = np.where(finite, np.exp(log_det - (n - 1) * np.log(trace)), np.nan)
    hi = np.where(finite, trace, np.nan)
    return lo, hi


def _natural_rates(K3: np.ndarray, m: np.ndarray,
                   finite: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest and smallest omega^2 of each sample (inf / 0 where they overflow)."""
    fast = np.full(K3.shape[0], np.inf)
    slow = np.zeros(K3.shape[0])
    r = 1.0 / np.sqrt(m)
    S = K3 * r[:, :, None] * r[:, None, :]
    ok = finite & np.isfinite(S).all(axis=(-2, -1))
    if np.any(ok):
        w = np.linalg.eigvalsh(S[ok])
        fast[ok], slow[ok] = w[:, -1], w[:, 0]
    return fast, slow


def check_conditioning(params: Parameters, M: np.ndarray, K: np.ndarray,
                       R: np.ndarray | None = None, limit: float = COND_LIMIT,
                       exact: bool = False) -> None:
    """Refuse platforms whose matrices no solver can trust, before solving.

    Three condition numbers must stay within ``limit`` (1e12, so that about four
    significant digits survive round-off):

    * ``M``'s: M is diagonal (Eq. 2), so the ratio of its largest to its
      smallest diagonal entry;
    * ``K``'s, from its eigenvalues (K is symmetric, and positive definite for
      positive springs); an overflowing K is refused too;
    * the first-order form's (SI units), ``A = [[0, I], [-M^-1 K, -M^-1 R]]``:
      its natural rates ``omega^2`` (``eig(M^-1/2 K M^-1/2)``) and damping
      rates ``diag(R) / diag(M)`` must not stray further than ``limit``
      from the identity block, i.e. from 1 (a platform with all masses at 1e-300
      kg has well-conditioned M and K but rates no matrix exponential survives).

    Batched over samples; raises :class:`~suspension.errors.ParameterError`
    naming the first bad sample, the condition number and the parameters behind
    the extreme entries. Cost: one batched Cholesky factorisation of K, whose
    determinant and K's trace bound its eigenvalues (``trace / lambda_min <=
    trace^d / det``); only when these bounds cannot vouch for the platform are
    the eigenvalues computed (``exact=True`` always computes them).

    Parameters
    ----------
    params : Parameters
        The platform(s) the matrices were built from (for the message).
    M, K : ndarray, (d, d) or (n, d, d)
        From :func:`matrices`.
    R : ndarray, (d, d) or (n, d, d), optional
        Also check the damping rates.
    """
    M3 = M if M.ndim == 3 else M[None]
    K3 = K if K.ndim == 3 else K[None]
    m = np.diagonal(M3, axis1=-2, axis2=-1)
    finite = np.isfinite(K3).all(axis=(-2, -1))
    with np.errstate(divide="ignore", over="ignore", invalid="ignore", under="ignore"):
        m_max, m_min = m.max(axis=-1), m.min(axis=-1)
        m_cond = m_max / m_min
        lam_lo, lam_hi = _eigenvalue_bounds(K3, finite, exact)
        k_cond = np.where(lam_lo > 0, lam_hi / lam_lo, np.inf)
        if exact:  # the natural rates omega^2 themselves: eig(M^-1/2 K M^-1/2)
            fast, slow = _natural_rates(K3, m, finite)
        else:
            fast = lam_hi / m_min  # omega^2 <= lambda_max(K) / min(M)
            slow = lam_lo / m_max  # omega^2 >= lambda_min(K) / max(M)
        if R is not None:
            R3 = R if R.ndim == 3 else R[None]
            fast = np.maximum(fast, (np.diagonal(R3, axis1=-2, axis2=-1) / m).max(axis=-1))
        a_cond = np.maximum(fast, 1.0) / np.minimum(slow, 1.0)
    bad = ~(m_cond <= limit) | ~(k_cond <= limit) | ~(a_cond <= limit)
    if bad.any() and not exact:  # the bounds could not vouch for these: decide exactly
        return check_conditioning(params, M, K, R, limit, exact=True)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    where = "" if params.n_samples is None else f" in sample {i}"
    p = params.sample(i) if params.n_samples is not None else params
    if not m_cond[i] <= limit:
        hi, lo = int(np.argmax(m[i])), int(np.argmin(m[i]))
        raise ParameterError(
            f"the mass matrix M is ill-conditioned{where}: condition number {m_cond[i]:.3g} > "
            f"{limit:.0e}, from {_mass(p, hi)} down to {_mass(p, lo)}; bring the masses and "
            f"inertias within a factor {limit:.0e} of each other"
        )
    d = np.diagonal(K3[i])
    units = _K_UNITS
    dofs = p.dof_names
    if not finite[i]:
        j = int(np.argmax(~np.isfinite(d))) if not np.all(np.isfinite(d)) else int(np.argmax(np.abs(d)))
        raise ParameterError(
            f"the stiffness matrix K overflows{where}: K[{dofs[j]}, {dofs[j]}] is "
            f"{d[j]:g}, mostly from {_dominant(p, j)}; stiffnesses and distances must keep "
            "K finite"
        )
    if not k_cond[i] <= limit:
        hi, lo = int(np.argmax(d)), int(np.argmin(d))
        cond = f"{k_cond[i]:.3g}" + (" (numerically singular)" if not np.isfinite(k_cond[i]) else "")
        raise ParameterError(
            f"the stiffness matrix K is ill-conditioned{where}: condition number {cond} > "
            f"{limit:.0e}; its largest diagonal entry K[{dofs[hi]}, {dofs[hi]}] = "
            f"{d[hi]:.3g} {units[hi]} comes mostly from {_dominant(p, hi)}, its smallest "
            f"K[{dofs[lo]}, {dofs[lo]}] = {d[lo]:.3g} {units[lo]} from "
            f"{_dominant(p, lo)}; bring these within a factor {limit:.0e} of each other"
        )
    with np.errstate(divide="ignore", over="ignore", invalid="ignore", under="ignore"):
        k_rate = d / m[i]
        r_rate = np.diagonal(R3[i]) / m[i] if R is not None else np.zeros(d.size)
    parts = []
    if fast[i] > 1.0:  # the largest entry of M^-1 K or M^-1 R
        j = int(np.argmax(np.maximum(k_rate, r_rate)))
        if R is not None and r_rate[j] > k_rate[j]:
            parts.append(f"the fastest, the damping rate R/M = {r_rate[j]:.3g} 1/s of "
                         f"{dofs[j]}, comes from {_dominant(p, j, 'R')} over {_mass(p, j)}")
        else:
            parts.append(f"the fastest, omega^2 = K/M = {k_rate[j]:.3g} 1/s^2 of "
                         f"{dofs[j]}, comes from {_dominant(p, j)} over {_mass(p, j)}")
    if slow[i] < 1.0:
        j = int(np.argmin(k_rate))
        parts.append(f"the slowest, omega^2 = K/M = {k_rate[j]:.3g} 1/s^2 of {dofs[j]}, "
                     f"comes from {_dominant(p, j)} over {_mass(p, j)}")
    raise ParameterError(
        f"the platform's time scales are too far apart for the solvers{where}: in SI units "
        f"its state matrix [[0, I], [-M^-1 K, -M^-1 R]] mixes the identity with rates from "
        f"{slow[i]:.3g} to {fast[i]:.3g} (omega^2 in 1/s^2, R/M in 1/s), condition number "
        f"{a_cond[i]:.3g} > {limit:.0e}; " + "; ".join(parts)
    )


def road_input_matrices(params: Parameters) -> tuple[np.ndarray, np.ndarray]:
    """How the road enters F: ``F = F_flat + Kz @ z0 + Rz @ dz0``.

    Returns
    -------
    Kz, Rz : numpy.ndarray
        ``(d, 4)`` or ``(n, d, 4)``; columns are the corners ``dd, di, td, ti``.
    """
    params = _check_params(params)
    if isinstance(params, MatrixSample):
        params = params.params
    a = params.args()
    numpy_model = generated_module(params.variant)
    with _overflow_guard(params, "the road input matrices"):
        out = numpy_model.road_stiffness_matrix(*a), numpy_model.road_damping_matrix(*a)
    _check_finite(params, "the road input matrices", 2, *out)
    return out


__all__ = ["BACKENDS", "COND_LIMIT", "DOF_NAMES", "as_vector", "check_conditioning", "force",
           "generated_module", "matrices", "road_input_matrices"]
