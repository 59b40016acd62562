"""A fused kernel for the ride measures: modal sums, wheelbase delays, track sums and
the frequency integrals in one pass per sample, with nothing of size
``n x n_freqs`` ever stored.

:func:`ride_integrals` gives the same numbers as integrating
:func:`suspension.comfort.road_spectra` (checked in ``tests/test_ride.py``), about
twice as fast and in a fraction of the memory. It uses Numba when it is installed
(``pip install "suspension[fast]"``); without it, or for platforms whose modal basis
is ill-conditioned, :class:`~suspension.ride.RideAnalysis` uses the NumPy route.
"""

from __future__ import annotations

import numpy as np

from suspension.comfort import TRACK_WHEELS, ride_outputs
from suspension._parallel import numba_threads
from suspension.frf import modal_basis, road_input_matrices
from suspension.model import check_conditioning, matrices
from suspension.parameters import Parameters, corner_values

try:  # an optional accelerator: the NumPy route gives the same numbers
    import numba
    from numba import prange
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None
    prange = range


def available() -> bool:
    """Whether the compiled kernel can run here (Numba installed)."""
    return numba is not None


def _integrals_py(lam, coef, lag_tau, Kn, Rn, front, rear, w, weight, wk2, out):
    """Per sample: ``out[i, r] = int S_r`` over the grid (trapezoidal ``weight``
    includes the road PSD); r = seat acceleration (Wk-weighted), 4 strut deflections,
    4 tire forces, and with a seated occupant the plate point's acceleration
    (Wk-weighted). ``coef[i, j, m, r]``: modal coefficient of input m, output r."""
    n, ns = lam.shape
    nf = w.size
    nr = coef.shape[3]
    for i in prange(n):
        acc = np.zeros(nr)
        u = np.empty(ns, dtype=np.complex128)
        p = np.zeros(nr)
        for f in range(nf):
            wf = w[f]
            for j in range(ns):
                u[j] = 1.0 / (1j * wf - lam[i, j])
            p[:] = 0.0
            for t in range(2):
                fi, ri = front[t], rear[t]
                lag = np.exp(-1j * wf * lag_tau[i, t])
                for r in range(nr):
                    s = 0j
                    for j in range(ns):
                        s += u[j] * (coef[i, j, fi, r] + lag * coef[i, j, ri, r])
                    if 5 <= r < 9:
                        k = r - 5
                        if k == fi:
                            s += 1.0
                        elif k == ri:
                            s += lag
                        s *= Kn[i, k] + 1j * wf * Rn[i, k]
                    elif r == 0 or r == 9:
                        s *= -wf * wf
                    p[r] += s.real * s.real + s.imag * s.imag
            for r in range(nr):
                if r == 0 or r == 9:
                    acc[r] += weight[f] * wk2[f] * p[r]
                else:
                    acc[r] += weight[f] * p[r]
        for r in range(nr):
            out[i, r] = acc[r]


_kernel = (numba.njit(parallel=True, cache=True)(_integrals_py) if numba is not None else None)


def ride_integrals(params: Parameters, f: np.ndarray, S_z: np.ndarray, wk2: np.ndarray,
                   seat_xy: tuple[float, float], speed_mps: float,
                   backend: str = "numpy") -> tuple[np.ndarray, np.ndarray]:
    """``(I, good)``: the integrals ``(n, r)`` (seat a_w^2, strut deflection^2 x 4, tire
    force^2 x 4, and with an occupant the plate point's a_w^2) for the samples whose modal basis is well conditioned (``good``),
    NaN elsewhere (the caller uses the NumPy route for those)."""
    n = params.n_samples or 1
    M, R, K = matrices(params, backend=backend)
    check_conditioning(params, M, K, R)
    nd = M.shape[-1]
    M, R, K = (np.broadcast_to(a, (n, nd, nd)) for a in (M, R, K))
    Kz, Rz = (np.broadcast_to(a, (n, nd, 4)) for a in road_input_matrices(params))
    lam, V, Vinv, B, good = modal_basis(M, R, K)
    L, xs = ride_outputs(params, seat_xy)
    VinvB = Vinv @ B
    c = VinvB @ Kz + lam[:, :, None] * (VinvB @ Rz)                # (n, 2d, 4)
    Vout = L @ V[:, :nd, :]                                         # (n, r, 2d)
    coef = np.ascontiguousarray(c[:, :, :, None] * np.swapaxes(Vout, 1, 2)[:, :, None, :])
    front, rear = (np.array(side) for side in zip(*TRACK_WHEELS))
    tau = (xs[:, front] - xs[:, rear]) / speed_mps                  # (n, 2 tracks)
    Kn, Rn = corner_values(params, "Kn"), corner_values(params, "Rn")
    w = 2 * np.pi * f
    trap = np.zeros(f.size)
    d = np.diff(f)
    trap[:-1] += d / 2
    trap[1:] += d / 2
    weight = trap * S_z
    out = np.full((n, L.shape[1]), np.nan)
    if np.any(good):
        sub = np.empty((int(good.sum()), L.shape[1]))
        numba_threads()
        _kernel(np.ascontiguousarray(lam[good]), coef[good], np.ascontiguousarray(tau[good]),
                np.ascontiguousarray(Kn[good]), np.ascontiguousarray(Rn[good]), front, rear,
                w, weight, np.ascontiguousarray(wk2), sub)
        out[good] = sub
    return out, good
