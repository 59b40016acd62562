"""Modal analysis: undamped modes from ``K phi = w^2 M phi``, damped modes from the state space."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from suspension._generated import DOF_NAMES
from suspension.model.system import System, assembled
from suspension.model.parameters import UNIT_OF, Parameters
from suspension.model.statespace import state_matrices

_CORNER_WORDS = {"dd": "right front", "di": "left front", "td": "right rear", "ti": "left rear"}
_PLATE_WORDS = {4: "heave", 5: "roll", 6: "pitch"}


@dataclass(frozen=True)
class ModalResult:
    """Natural frequencies and modes.

    Attributes
    ----------
    freqs_hz : ndarray, (n_samples, d) or (d,)
        Undamped natural frequencies, Hz, ascending (``d`` DOFs: 7, or 8 with a
        seat).
    shapes : ndarray, (n_samples, d, d) or (d, d)
        Mass-normalised mode shapes, ``shapes[..., :, j]`` for mode j
        (``phi^T M phi = I``); sign fixed so the largest component is positive.
    labels : ndarray of str, (n_samples, d) or (d,)
        What each undamped mode is: ``seat bounce`` when the seat holds most of
        the kinetic energy, ``plate heave``, ``plate roll``,
        ``plate pitch`` when the plate does, else
        wheel hop (one corner), axle hop or tramp (the two wheels of an axle in
        or out of phase), or ``wheel hop (mixed)``.
    eigenvalues : ndarray, complex, (n_samples, 2d) or (2d,)
        Eigenvalues of the state matrix, sorted by magnitude. An underdamped
        mode appears as a conjugate pair, an overdamped one as two real values.
    damped_freqs_hz : ndarray, (n_samples, 2d) or (2d,)
        ``|Im(lambda)| / 2 pi`` for each eigenvalue, Hz.
    damping_ratios : ndarray, (n_samples, 2d) or (2d,)
        ``-Re(lambda) / |lambda|`` for each eigenvalue (1 for a real one).
    kinetic_fractions : ndarray, (n_samples, d, d) or (d, d)
        Share of each DOF in each undamped mode's kinetic energy,
        ``M_ii phi_ij^2``; columns sum to 1.
    mode_damping_ratios, mode_damped_freqs_hz, mode_natural_freqs_hz : ndarray, (n_samples, d) or (d,)
        The damped modes paired with the undamped ones (column j belongs to
        undamped mode j): damping ratio, damped frequency ``Im(lambda)/2 pi``
        (0 when overdamped) and natural frequency ``|lambda|/2 pi`` (for an
        overdamped mode, ``sqrt(lambda_1 lambda_2)/2 pi`` and
        ``zeta = -(lambda_1 + lambda_2) / (2 sqrt(lambda_1 lambda_2))`` from its
        two real eigenvalues).
    mode_mac : ndarray, (n_samples, d) or (d,)
        Modal assurance criterion between each undamped shape and the
        displacement part of the damped eigenvector paired with it (1: same shape).
    """

    freqs_hz: np.ndarray
    shapes: np.ndarray
    labels: np.ndarray
    eigenvalues: np.ndarray
    damped_freqs_hz: np.ndarray
    damping_ratios: np.ndarray
    kinetic_fractions: np.ndarray
    mode_damping_ratios: np.ndarray
    mode_damped_freqs_hz: np.ndarray
    mode_natural_freqs_hz: np.ndarray
    mode_mac: np.ndarray
    dof_names: tuple[str, ...] = DOF_NAMES

    def to_xarray(self):
        """An ``xarray.Dataset`` with coordinates ``sample`` (if any), ``mode``, ``dof``."""
        import xarray as xr

        lead = ("sample",) if self.freqs_hz.ndim == 2 else ()
        ratio = "1"
        return xr.Dataset(
            {
                "freqs_hz": (lead + ("mode",), self.freqs_hz,
                             {"units": "Hz", "long_name": "undamped natural frequency"}),
                "shapes": (lead + ("dof", "mode"), self.shapes,
                           {"long_name": "mass-normalised undamped mode shape (phi^T M phi = I)",
                            "comment": "unit: the DOF's (m or rad) per sqrt(kg) of modal mass; "
                                       "see dof_units"}),
                "labels": (lead + ("mode",), self.labels,
                           {"long_name": "what each undamped mode is"}),
                "damped_freqs_hz": (lead + ("eigenvalue",), self.damped_freqs_hz,
                                    {"units": "Hz", "long_name": "damped frequency "
                                     "|Im(lambda)|/2 pi of each state-matrix eigenvalue"}),
                "damping_ratios": (lead + ("eigenvalue",), self.damping_ratios,
                                   {"units": ratio, "long_name": "damping ratio "
                                    "-Re(lambda)/|lambda| of each state-matrix eigenvalue"}),
                "mode_damping_ratios": (lead + ("mode",), self.mode_damping_ratios,
                                        {"units": ratio, "long_name": "damping ratio of the "
                                         "damped mode paired with each undamped mode"}),
                "mode_damped_freqs_hz": (lead + ("mode",), self.mode_damped_freqs_hz,
                                         {"units": "Hz", "long_name": "damped frequency of the "
                                          "damped mode paired with each undamped mode"}),
            },
            coords={"dof": list(self.dof_names), "mode": np.arange(len(self.dof_names)),
                    "dof_units": ("dof", [UNIT_OF[d] for d in self.dof_names],
                                  {"long_name": "unit of each DOF"})},
            attrs={"title": "modal analysis: natural frequencies, damping and mode shapes"},
        )


def _label(fraction: np.ndarray, shape: np.ndarray) -> str:
    """Name one mode from its kinetic-energy shares and its shape (DOFs in the
    variant's order: four corners, heave, roll, pitch, then the seat if any)."""
    if fraction.size > 7 and fraction[7] > 0.5:
        return "seat bounce"
    plate = fraction[4:7].sum()
    if plate > 0.5:
        return "plate " + _PLATE_WORDS[4 + int(np.argmax(fraction[4:7]))]
    corners = list(_CORNER_WORDS)
    share = fraction[:4] / fraction[:4].sum()
    active = [i for i in range(4) if share[i] > 0.2]
    if len(active) == 1:
        return f"wheel hop, {_CORNER_WORDS[corners[active[0]]]}"
    if len(active) == 2:
        a, b = active
        axle = {(0, 1): "front", (2, 3): "rear"}.get((a, b))
        if axle is not None:
            in_phase = shape[a] * shape[b] > 0
            return f"{axle} axle {'hop' if in_phase else 'tramp'}"
    return "wheel hop (mixed)"


def _pair(lam: np.ndarray, disp: np.ndarray, shapes: np.ndarray, mdiag: np.ndarray) -> dict:
    """Pair damped eigenvalues with undamped modes by shape (MAC, optimal assignment;
    ``mdiag`` the mass matrices ``(n, d, d)``).

    Candidates are the eigenvalues with Im >= 0 (one of each conjugate pair,
    every real one); an overdamped mode is described by the two real
    eigenvalues whose shapes match it best.
    """
    from scipy.optimize import linear_sum_assignment

    n, nd = lam.shape[0], disp.shape[1]
    out = {k: np.empty((n, nd)) for k in ("mode_damping_ratios", "mode_damped_freqs_hz",
                                            "mode_natural_freqs_hz", "mode_mac")}
    for i in range(n):
        li = lam[i]
        real = np.abs(li.imag) <= 1e-9 * np.maximum(np.abs(li), 1e-300)
        cand = np.flatnonzero((li.imag > 0) | real)
        psi = disp[i][:, cand]  # (d, c)
        Mpsi = mdiag[i] @ psi
        mac = np.abs(shapes[i].T @ Mpsi) ** 2 / np.real(np.sum(np.conj(psi) * Mpsi, axis=0))[None]
        rows, cols = linear_sum_assignment(-mac)
        used = set(cand[cols])
        for j, c in zip(rows, cols):
            k = cand[c]
            out["mode_mac"][i, j] = mac[j, c]
            if not real[k]:
                w = abs(li[k])
                out["mode_natural_freqs_hz"][i, j] = w / (2 * np.pi)
                out["mode_damped_freqs_hz"][i, j] = li[k].imag / (2 * np.pi)
                out["mode_damping_ratios"][i, j] = -li[k].real / w
                continue
            # overdamped: its partner is the best-matching real eigenvalue left over
            others = [c2 for c2 in range(cand.size)
                      if real[cand[c2]] and cand[c2] not in used]
            if others:
                c2 = max(others, key=lambda q: mac[j, q])
                used.add(cand[c2])
                l1, l2 = li[k].real, li[cand[c2]].real
                # the platform is stable: a real eigenvalue above 0 is the round-off of
                # one near 0 (tiny against the others, as with a damper of 1e9 N s/m)
                l1, l2 = min(l1, 0.0), min(l2, 0.0)
                w = np.sqrt(l1 * l2)
                zeta = -(l1 + l2) / (2 * w) if w > 0 else 1.0
            else:  # pragma: no cover - a lone real eigenvalue (critically damped limit)
                w, zeta = abs(li[k].real), 1.0
            out["mode_natural_freqs_hz"][i, j] = w / (2 * np.pi)
            out["mode_damped_freqs_hz"][i, j] = 0.0
            out["mode_damping_ratios"][i, j] = zeta
    return out


def _undamped(M: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """``K phi = w^2 M phi`` for ``(n, d, d)`` matrices: ``w^2`` ascending, the
    mass-normalised shapes, and whether every M is diagonal."""
    diagonal = bool(np.all(M == np.diagonal(M, axis1=1, axis2=2)[:, :, None]
                           * np.eye(M.shape[-1])))
    if diagonal:  # M is diagonal (Eq. 2): scale to a symmetric standard eigenproblem
        m_isqrt = 1.0 / np.sqrt(np.diagonal(M, axis1=1, axis2=2))
        S = K * m_isqrt[:, :, None] * m_isqrt[:, None, :]
        w2, V = np.linalg.eigh(S)
        shapes = V * m_isqrt[:, :, None]
    else:  # a full M (sampled matrices): through its Cholesky factor M = C C^T
        C = np.linalg.cholesky(M)
        Ci = np.linalg.inv(C)
        w2, V = np.linalg.eigh(Ci @ K @ np.swapaxes(Ci, 1, 2))
        shapes = np.swapaxes(Ci, 1, 2) @ V
    return w2, shapes, diagonal


def natural_frequencies(params: Parameters | System, backend: str = "numpy") -> np.ndarray:
    """The undamped natural frequencies (Hz, ascending) alone: ``modes(params).freqs_hz``
    to the bit, without the labels, the damped modes and their pairing (for quantities
    such as ``frequency:1``).

    >>> f = natural_frequencies(Parameters.paper())
    >>> bool(np.array_equal(f, modes(Parameters.paper()).freqs_hz))
    True
    """
    system = assembled(params, backend)
    w2, _, _ = _undamped(*(a if a.ndim == 3 else a[None] for a in (system.M, system.K)))
    freqs = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    return freqs if system.n_samples is not None else freqs[0]


def modes(params: Parameters | System, backend: str = "numpy") -> ModalResult:
    """Undamped and damped modes of the platform.

    Parameters
    ----------
    params : Parameters or System
        One platform or ``n`` samples, or their assembled system.
    backend : {"numpy", "casadi"}

    Returns
    -------
    ModalResult

    Examples
    --------
    >>> m = modes(Parameters.paper())
    >>> [round(float(f), 2) for f in m.freqs_hz[:3]], [str(s) for s in m.labels[:3]]
    ([0.85, 1.04, 1.19], ['plate heave', 'plate pitch', 'plate roll'])
    """
    system = assembled(params, backend)
    scalar = system.n_samples is None
    M, R, K = (a if a.ndim == 3 else a[None] for a in (system.M, system.R, system.K))
    w2, shapes, diagonal = _undamped(M, K)
    idx = np.argmax(np.abs(shapes), axis=1)
    sign = np.sign(np.take_along_axis(shapes, idx[:, None, :], axis=1))
    shapes = shapes * sign
    # kinetic-energy shares phi_i (M phi)_i (columns sum to 1): M_ii phi_i^2 for diagonal M
    fractions = (np.diagonal(M, axis1=1, axis2=2)[:, :, None] * shapes**2 if diagonal
                 else shapes * (M @ shapes))
    freqs = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    labels = np.array(
        [[_label(fractions[i, :, j], shapes[i, :, j]) for j in range(M.shape[-1])]
         for i in range(shapes.shape[0])]
    )
    A, _ = state_matrices(M, R, K)
    lam, vec = np.linalg.eig(A)
    paired = _pair(lam, vec[:, :M.shape[-1], :], shapes, M)
    order = np.lexsort((-lam.imag, np.abs(lam)), axis=-1)
    lam = np.take_along_axis(lam, order, axis=-1)
    absl = np.abs(lam)
    out = ModalResult(
        freqs_hz=freqs,
        shapes=shapes,
        labels=labels,
        eigenvalues=lam,
        damped_freqs_hz=np.abs(lam.imag) / (2 * np.pi),
        damping_ratios=np.where(absl > 0, -lam.real / np.where(absl > 0, absl, 1.0), 0.0),
        kinetic_fractions=fractions,
        **paired,
        dof_names=system.dof_names,
    )
    if scalar:
        out = ModalResult(**{k: (v[0] if isinstance(v, np.ndarray) else v)
                             for k, v in out.__dict__.items()})
    return out
