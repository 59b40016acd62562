"""Conditioning of the assembled matrices: which platforms no solver can trust.

:func:`check_conditioning` refuses, before any solve, a platform whose M, K or state
matrix is too ill-conditioned for about four significant digits to survive round-off,
naming the sample, the condition number and the parameters behind the extreme entries.
"""

from __future__ import annotations

import numpy as np

from suspension.errors import ParameterError
from suspension.model.parameters import Parameters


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


__all__ = ["COND_LIMIT", "check_conditioning"]
