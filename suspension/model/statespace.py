"""First-order form of Eq. (1) and its exact discretisation.

With ``x = [U, U']`` the model reads ``x' = A x + B f(t)``, ``A = [[0, I],
[-M^-1 K, -M^-1 R]]``, ``B = [[0], [M^-1]]``. All functions take stacks of
matrices, samples first: ``(n, d, d) -> (n, 2d, 2d)`` for a model of ``d`` DOFs
(7 for the platform, 8 with a seat).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

def state_matrices(M: np.ndarray, R: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``A`` (n, 2d, 2d) and ``B`` (n, 2d, d) of the first-order form."""
    Minv = np.linalg.inv(M)
    n, d = M.shape[:-2], M.shape[-1]
    A = np.zeros(n + (2 * d, 2 * d))
    A[..., :d, d:] = np.eye(d)
    A[..., d:, :d] = -Minv @ K
    A[..., d:, d:] = -Minv @ R
    B = np.zeros(n + (2 * d, d))
    B[..., d:, :] = Minv
    return A, B


def discretise(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact discretisation with a first-order hold (piecewise-linear input).

    Over one step ``x[k+1] = Phi x[k] + G0 f[k] + G1 f[k+1]`` holds exactly when
    ``f`` is linear between the samples. Computed from one matrix exponential of
    the block matrix ``[[A, B, 0], [0, 0, I], [0, 0, 0]] dt`` per sample (Van
    Loan's method).

    Returns
    -------
    Phi : (n, 2d, 2d)
    G0, G1 : (n, 2d, d)
    """
    ns, m = A.shape[-1], B.shape[-1]
    batch = A.shape[:-2]
    Z = np.zeros(batch + (ns + 2 * m, ns + 2 * m))
    Z[..., :ns, :ns] = A * dt
    Z[..., :ns, ns:ns + m] = B * dt
    Z[..., ns:ns + m, ns + m:] = np.eye(m) * dt
    E = expm(Z)
    Phi = E[..., :ns, :ns]
    E01 = E[..., :ns, ns:ns + m]
    E02 = E[..., :ns, ns + m:] / dt
    return Phi, E01 - E02, E02
