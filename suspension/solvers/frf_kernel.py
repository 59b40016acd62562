"""A fused kernel for the modal sum of :func:`suspension.solvers.frf.frf`: the response is
written straight into the output, with nothing of size ``n x n_freqs x 2d`` ever stored.

The eigenvalues of a real state matrix come in exact conjugate pairs (LAPACK returns
them adjacent, the one with ``Im > 0`` first, and NumPy builds the second member and
its eigenvector as the exact conjugates of the first), and so do the coefficients of
a real input. One pair ``lambda = a + i b`` with coefficient ``C = p + i q`` gives

    C / (i w - lambda) + conj(C) / (i w - conj(lambda))
        = (A + i w P) / D(w),   A = -2 (p a + q b),  P = 2 p,
          D(w) = (a^2 + b^2 - w^2) - 2 i a w,

and a real eigenvalue ``a`` with its real coefficient ``p`` the same expression with
``A = -p a``, ``P = p`` (then ``D = (i w - a)^2``). Each output at each frequency is
then a sum over the d pairs of four real multiply-adds, half the work of the sum over
the 2d modes, in real arithmetic. The coefficients come from the same modal basis as
the NumPy route (:func:`suspension.solvers.frf.modal_basis`); the two routes agree to
round-off, about 1e-13 of each sample's largest response (``tests/test_frf_kernel.py``
checks both against direct solves and against each other).

The kernel uses Numba when it is installed (``pip install "suspension[fast]"``),
compiled on first use and cached on disk; without it ``frf`` takes the NumPy route.
The kernel runs in its caller's thread and releases the GIL: ``frf`` and
``road_frf`` already spread their chunks of samples over ``SUSPENSION_THREADS``
threads (:mod:`suspension._parallel`), so the thread setting holds as it is, and a
parallel (``prange``) kernel would only nest a second pool inside those threads.
"""

from __future__ import annotations

import numpy as np

from suspension._numba_cache import guarded
from suspension._parallel import import_numba

# An optional accelerator (the NumPy route gives the same numbers to round-off): None
# without Numba, or with its JIT disabled (then the NumPy route is faster).
numba = import_numba()

#: Frequencies per block of the kernel. A compile-time constant: with it LLVM
#: vectorises the inner loops about 1.8x better than with a runtime block size.
_BLOCK = 128


def available() -> bool:
    """Whether the compiled kernel can run here (Numba installed)."""
    return numba is not None


def pair_terms(lam: np.ndarray, C: np.ndarray):
    """The sum's terms, one per conjugate pair (at its first member) or real
    eigenvalue: ``(alpha, mag2, A, P, keep)`` with ``alpha = Re(lambda)``, ``mag2 =
    |lambda|^2``, ``keep`` (False at second members, which have no term of their own)
    ``(k, 2d)`` and ``A``, ``P`` ``(k, 2d, q)``; ``None`` when the eigenvalues are not
    in LAPACK's exact pair layout (then the caller sums the modes one by one).

    ``lam`` ``(k, 2d)`` eigenvalues, ``C`` ``(k, 2d, q)`` modal coefficients
    (coefficient of mode j in output q).
    """
    im = lam.imag
    first, second = im > 0, im < 0
    # Each first member is followed by its exact conjugate, and each second member
    # preceded by it (np.linalg.eig of a real matrix always gives this layout).
    pair = first[:, :-1]
    if (first[:, -1].any() or second[:, 0].any()
            or not np.array_equal(second[:, 1:], pair)
            or np.any(lam[:, 1:][pair] != lam[:, :-1][pair].conj())):
        return None
    # A pair's coefficient: the mean of its own and its partner's conjugate (equal
    # but for round-off in V^-1).
    Cp = C.copy()
    Cp[:, :-1] = np.where(pair[:, :, None], 0.5 * (C[:, :-1] + C[:, 1:].conj()), C[:, :-1])
    a = lam.real
    weight = np.where(first, 2.0, np.where(second, 0.0, 1.0))[:, :, None]
    A = -weight * (Cp.real * a[:, :, None] + Cp.imag * im[:, :, None])
    P = weight * Cp.real
    return (np.ascontiguousarray(a), np.ascontiguousarray(a * a + im * im),
            np.ascontiguousarray(A), np.ascontiguousarray(P), np.ascontiguousarray(~second))


def _modal_sum_py(alpha, mag2, A, P, keep, w, rows, out):
    """``out[rows[i], f, 2 s], out[rows[i], f, 2 s + 1]`` = Re, Im of
    ``sum_t (A[i, t, s] + i w_f P[i, t, s]) / D_t(w_f)`` over the terms ``keep[i, t]``
    (``out`` is the real view of the complex result, ``(N, n_freqs, 2 q)``).
    Frequencies go in blocks: for each term ``1 / D`` once per frequency, then the
    multiply-adds of every output, vectorised over the block's frequencies into an
    accumulator that stays in cache (two terms per pass, which halves the
    accumulator's loads and stores); the block is written out once, in the output's
    order."""
    nf = w.size
    nq = A.shape[2]
    n_modes = alpha.shape[1]
    G = np.empty((n_modes, 4, _BLOCK))  # Re, Im of 1 / D and w times them, per term
    acc = np.empty((2 * nq, _BLOCK))
    terms = np.empty(n_modes, dtype=np.int64)
    for i in range(rows.size):
        o = out[rows[i]]
        nt = 0
        for t in range(n_modes):
            if keep[i, t]:
                terms[nt] = t
                nt += 1
        for f0 in range(0, nf, _BLOCK):
            nb = min(_BLOCK, nf - f0)
            for u in range(nt):
                m2 = mag2[i, terms[u]]
                a2 = 2.0 * alpha[i, terms[u]]
                gr, gi, wgr, wgi = G[u, 0], G[u, 1], G[u, 2], G[u, 3]
                for k in range(nb):
                    wf = w[f0 + k]
                    dr = m2 - wf * wf
                    di = a2 * wf          # 1 / D = (dr + i di) / (dr^2 + di^2)
                    inv = 1.0 / (dr * dr + di * di)
                    g1 = dr * inv
                    g2 = di * inv
                    gr[k] = g1
                    gi[k] = g2
                    wgr[k] = wf * g1
                    wgi[k] = wf * g2
            for s in range(nq):
                re, im = acc[2 * s], acc[2 * s + 1]
                re[:nb] = 0.0
                im[:nb] = 0.0
                u = 0
                while u + 1 < nt:
                    t1, t2 = terms[u], terms[u + 1]
                    a1, p1, a2, p2 = A[i, t1, s], P[i, t1, s], A[i, t2, s], P[i, t2, s]
                    g1r, g1i, w1r, w1i = G[u, 0], G[u, 1], G[u, 2], G[u, 3]
                    g2r, g2i, w2r, w2i = G[u + 1, 0], G[u + 1, 1], G[u + 1, 2], G[u + 1, 3]
                    for k in range(nb):
                        re[k] += (a1 * g1r[k] - p1 * w1i[k]) + (a2 * g2r[k] - p2 * w2i[k])
                        im[k] += (a1 * g1i[k] + p1 * w1r[k]) + (a2 * g2i[k] + p2 * w2r[k])
                    u += 2
                if u < nt:
                    a1, p1 = A[i, terms[u], s], P[i, terms[u], s]
                    g1r, g1i, w1r, w1i = G[u, 0], G[u, 1], G[u, 2], G[u, 3]
                    for k in range(nb):
                        re[k] += a1 * g1r[k] - p1 * w1i[k]
                        im[k] += a1 * g1i[k] + p1 * w1r[k]
            for k in range(nb):
                for j in range(2 * nq):
                    o[f0 + k, j] = acc[j, k]


# Compiled on first call (njit is lazy), cached on disk for later processes.
# error_model="numpy": a zero denominator (an undamped mode hit exactly) gives inf
# like the NumPy route instead of raising, and keeps the loops vectorisable.
# fastmath "contract" only: multiply-adds may fuse (FMA), nothing is reordered.
_kernel = (guarded(numba.njit(nogil=True, cache=True, error_model="numpy",
                              fastmath={"contract"})(_modal_sum_py))
           if numba is not None else None)


def modal_sum(lam: np.ndarray, C: np.ndarray, w: np.ndarray, out: np.ndarray,
              rows: np.ndarray) -> bool:
    """Write the modal sum ``sum_j C[i, j, :] / (i w - lam[i, j])`` into
    ``out[rows[i]]`` (``out`` complex, C-contiguous ``(N, n_freqs, q)``; ``lam`` ``(k, 2d)``,
    ``C`` ``(k, 2d, q)``, ``rows`` ``(k,)``). Returns False, writing nothing, when the
    kernel cannot run (no Numba, or eigenvalues not in exact conjugate pairs)."""
    if _kernel is None or numba is None:
        return False
    terms = pair_terms(lam, C)
    if terms is None:
        return False
    if not (out.dtype == np.complex128 and out.flags.c_contiguous and out.ndim == 3):
        raise ValueError("out must be a C-contiguous complex128 array (N, n_freqs, q)")
    _kernel(*terms, np.ascontiguousarray(w, dtype=float),
            np.ascontiguousarray(rows, dtype=np.int64), out.view(np.float64))
    return True
