"""The fused FRF kernel (Numba) and the NumPy route of the modal sum: both against
independent per-frequency complex solves, against each other, on the paths of
``_modal`` (several inputs, linear outputs, ill-conditioned samples solved directly)."""

from __future__ import annotations

import importlib
import subprocess
import sys

import numpy as np
import pytest

from helpers import asymmetric
from suspension import InputError, Parameters, matrices
from suspension.solvers import frf_kernel
from suspension.solvers.frf import PAPER_LOAD, frf, road_frf
from suspension.model.equations import road_input_matrices

frf_module = importlib.import_module("suspension.solvers.frf")  # (suspension.frf is the function)

needs_numba = pytest.mark.skipif(not frf_kernel.available(),
                                 reason="Numba is not installed: only the NumPy route exists")
ROUTES = [pytest.param(True, id="kernel", marks=needs_numba), pytest.param(False, id="numpy")]


def _solve_reference(M, R, K, F0, F1, w):
    """Independent: one numpy.linalg.solve of (K - w^2 M + i w R) H = F0 + i w F1 per
    sample and frequency; F0, F1 (n, d, m) -> (n, nf, m, d)."""
    n, nf, m, d = M.shape[0], w.size, F0.shape[-1], M.shape[-1]
    out = np.empty((n, nf, m, d), dtype=complex)
    for i in range(n):
        for k, wk in enumerate(w):
            out[i, k] = np.linalg.solve(K[i] - wk**2 * M[i] + 1j * wk * R[i],
                                        F0[i] + 1j * wk * F1[i]).T
    return out


def _overdamped(n_base: int = 0) -> Parameters:
    """Asymmetric platforms whose strut dampers grow from 1x to 300x: from all modes
    underdamped to eight real eigenvalues (overdamped wheel hop)."""
    d = asymmetric(np.random.default_rng(7 + n_base), n=6).to_dict()
    for c in ("dd", "di", "td", "ti"):
        d[f"R_{c}"] = d[f"R_{c}"] * np.array([1.0, 10.0, 30.0, 60.0, 100.0, 300.0])
    return Parameters(**d)


def _force_numpy_route(monkeypatch):
    monkeypatch.setattr(frf_kernel, "numba", None)
    assert not frf_kernel.available()


def _rel(a, b):
    """Largest difference per sample, relative to the sample's largest reference entry."""
    axes = tuple(range(1, b.ndim))
    return float((np.abs(a - b).max(axis=axes) / np.abs(b).max(axis=axes)).max())


@pytest.mark.parametrize("kernel", ROUTES)
@pytest.mark.parametrize("seed", [0, 1])
def test_frf_routes_match_direct_solves(kernel, seed, monkeypatch):
    """frf() with loads and road inputs (f0 and f1 both nonzero), by either route,
    against per-frequency solves of the full complex system."""
    if not kernel:
        _force_numpy_route(monkeypatch)
    p = asymmetric(np.random.default_rng(seed), n=5)
    f_hz = np.linspace(0.0, 40.0, 257)
    load = {"F_dd": 1.0, "F_ti": -0.5, "M_yy": 0.3}
    road = {"z0_dd": 0.01, "z0_td": -0.02}
    H = frf(p, f_hz, load=load, road=road).H
    M, R, K = matrices(p)
    Kz, Rz = road_input_matrices(p)
    z = np.array([0.01, 0, -0.02, 0])
    f0 = np.zeros(7)
    f0[[0, 3, 6]] = [1.0, -0.5, 0.3]
    F0 = (f0 + Kz @ z)[..., None]
    F1 = (Rz @ z)[..., None]
    ref = _solve_reference(M, R, K, F0, F1, 2 * np.pi * f_hz)[:, :, 0, :]
    assert _rel(H, ref) < 1e-9


@pytest.mark.parametrize("kernel", ROUTES)
def test_overdamped_modes_real_eigenvalues(kernel):
    """Real eigenvalues (no conjugate partner) enter the pair sum with weight 1."""
    p = _overdamped()
    M, R, K = matrices(p)
    lam = frf_module.modal_basis(M, R, K)[0]
    assert (lam.imag == 0).sum(axis=1).tolist() == [0, 8, 8, 8, 8, 8]
    rng = np.random.default_rng(3)
    f0, f1 = rng.normal(size=(6, 7)), rng.normal(size=(6, 7))
    w = 2 * np.pi * np.linspace(0.0, 40.0, 201)
    H = frf_module._modal(M, R, K, f0, f1, w, kernel=kernel)
    ref = _solve_reference(M, R, K, f0[..., None], f1[..., None], w)[:, :, 0, :]
    assert _rel(H, ref) < 1e-9


@needs_numba
@pytest.mark.parametrize("params", ["asymmetric", "overdamped"])
def test_kernel_and_numpy_route_agree_to_round_off(params):
    p = asymmetric(np.random.default_rng(11), n=40) if params == "asymmetric" else _overdamped()
    M, R, K = matrices(p)
    rng = np.random.default_rng(5)
    f0, f1 = rng.normal(size=(p.n_samples, 7)), rng.normal(size=(p.n_samples, 7))
    w = 2 * np.pi * np.geomspace(0.05, 60.0, 333)
    fast = frf_module._modal(M, R, K, f0, f1, w, kernel=True)
    slow = frf_module._modal(M, R, K, f0, f1, w, kernel=False)
    assert _rel(fast, slow) < 1e-12


@pytest.mark.parametrize("kernel", ROUTES)
def test_several_inputs_and_linear_outputs(kernel):
    """``f0.ndim == 3`` (m inputs at once) and ``outputs`` (r linear combinations of
    the DOFs) against the solves, mapped by the same outputs."""
    p = asymmetric(np.random.default_rng(2), n=4)
    M, R, K = matrices(p)
    rng = np.random.default_rng(8)
    F0, F1 = rng.normal(size=(4, 7, 3)), rng.normal(size=(4, 7, 3))
    L = rng.normal(size=(4, 5, 7))
    w = 2 * np.pi * np.linspace(0.1, 30.0, 97)
    ref = _solve_reference(M, R, K, F0, F1, w)                       # (n, nf, m, d)
    H = frf_module._modal(M, R, K, F0, F1, w, kernel=kernel)
    assert H.shape == (4, 97, 3, 7)
    assert _rel(H, ref) < 1e-9
    Y = frf_module._modal(M, R, K, F0, F1, w, outputs=L, kernel=kernel)
    assert Y.shape == (4, 97, 3, 5)
    assert _rel(Y, np.einsum("nfmk,nrk->nfmr", ref, L)) < 1e-9
    one = frf_module._modal(M, R, K, F0[..., 0], F1[..., 0], w, outputs=L, kernel=kernel)
    assert one.shape == (4, 97, 1, 5)                                # outputs keep the input axis
    np.testing.assert_allclose(one[:, :, 0], Y[:, :, 0], rtol=0, atol=1e-14 * np.abs(Y).max())


@needs_numba
def test_road_frf_routes_agree(monkeypatch):
    """road_frf (four inputs, with and without outputs) by both routes."""
    p = asymmetric(np.random.default_rng(6), n=9)
    f_hz = np.linspace(0.2, 25.0, 120)
    L = np.random.default_rng(1).normal(size=(9, 3, 7))
    fast, fast_out = road_frf(p, f_hz), road_frf(p, f_hz, outputs=L)
    _force_numpy_route(monkeypatch)
    slow, slow_out = road_frf(p, f_hz), road_frf(p, f_hz, outputs=L)
    assert _rel(fast, slow) < 1e-12
    assert _rel(fast_out, slow_out) < 1e-12


@pytest.mark.parametrize("kernel", ROUTES)
def test_ill_conditioned_samples_are_solved_directly(kernel, monkeypatch):
    """Samples whose modal basis is not trusted (``good`` False) come from _direct,
    bit for bit, next to the modal sum of the others; all of them, or every other one."""
    p = asymmetric(np.random.default_rng(4), n=6)
    M, R, K = matrices(p)
    rng = np.random.default_rng(9)
    f0, f1 = rng.normal(size=(6, 7)), rng.normal(size=(6, 7))
    w = 2 * np.pi * np.linspace(0.5, 20.0, 50)
    modal = frf_module._modal(M, R, K, f0, f1, w, kernel=kernel)
    direct = frf_module._direct(M, R, K, f0, f1, w)
    real_basis = frf_module.modal_basis

    def every_other_bad(M, R, K):
        *basis, good = real_basis(M, R, K)
        good = good.copy()
        good[1::2] = False
        return (*basis, good)

    monkeypatch.setattr(frf_module, "modal_basis", every_other_bad)
    mixed = frf_module._modal(M, R, K, f0, f1, w, kernel=kernel)
    np.testing.assert_array_equal(mixed[1::2], direct[1::2])
    np.testing.assert_allclose(mixed[0::2], modal[0::2], rtol=0,
                               atol=1e-14 * np.abs(modal).max())
    monkeypatch.setattr(frf_module, "modal_basis", real_basis)
    monkeypatch.setattr(frf_module, "_COND_LIMIT", 0.0)       # every sample falls back
    np.testing.assert_array_equal(frf_module._modal(M, R, K, f0, f1, w, kernel=kernel), direct)


@needs_numba
def test_eigenvalues_out_of_pair_layout_take_the_numpy_route(monkeypatch):
    """The kernel relies on LAPACK's layout (each pair adjacent, exact conjugates); a
    basis that breaks it is summed mode by mode instead, by the NumPy route."""
    p = asymmetric(np.random.default_rng(1), n=3)
    M, R, K = matrices(p)
    lam, V, Vinv, B, good = frf_module.modal_basis(M, R, K)
    assert frf_kernel.pair_terms(lam, np.ones(lam.shape + (1,))) is not None
    lam2 = lam.copy()
    lam2[1, 1] += 1e-9           # no longer the exact conjugate of its partner
    assert frf_kernel.pair_terms(lam2, np.ones(lam.shape + (1,))) is None
    swapped = lam.copy()
    swapped[:, [0, 1]] = swapped[:, [1, 0]]  # Im < 0 first
    assert frf_kernel.pair_terms(swapped, np.ones(lam.shape + (1,))) is None
    monkeypatch.setattr(frf_module, "modal_basis", lambda M, R, K: (lam2, V, Vinv, B, good))
    w = 2 * np.pi * np.linspace(0.5, 20.0, 30)
    f0, f1 = np.ones((3, 7)), np.zeros((3, 7))
    np.testing.assert_array_equal(frf_module._modal(M, R, K, f0, f1, w, kernel=True),
                                  frf_module._modal(M, R, K, f0, f1, w, kernel=False))


@needs_numba
def test_out_argument_and_thread_count_do_not_change_the_result(monkeypatch):
    p = asymmetric(np.random.default_rng(12), n=64)
    f_hz = np.linspace(0.1, 30.0, 200)
    M, R, K = matrices(p)
    f0 = np.zeros((64, 7))
    f0[:, [0, 2]] = 1.0
    w = 2 * np.pi * f_hz
    ref = frf_module._modal(M, R, K, f0, np.zeros_like(f0), w)
    buf = np.full(ref.shape, np.nan, dtype=complex)
    assert frf_module._modal(M, R, K, f0, np.zeros_like(f0), w, out=buf) is buf
    np.testing.assert_array_equal(buf, ref)
    many = frf(p, f_hz, load=PAPER_LOAD).H
    monkeypatch.setenv("SUSPENSION_THREADS", "1")
    np.testing.assert_array_equal(frf(p, f_hz, load=PAPER_LOAD).H, many)
    np.testing.assert_array_equal(many, ref)


def test_kernel_true_without_numba_is_refused(monkeypatch):
    _force_numpy_route(monkeypatch)
    p = asymmetric(np.random.default_rng(0), n=2)
    M, R, K = matrices(p)
    with pytest.raises(InputError, match="kernel=True needs Numba"):
        frf_module._modal(M, R, K, np.ones((2, 7)), np.zeros((2, 7)), np.array([1.0]),
                          kernel=True)
    assert frf(p, [1.0, 2.0], load=PAPER_LOAD).H.shape == (2, 2, 7)   # NumPy route


def test_import_does_not_load_numba():
    """Numba (and the kernel's compilation) wait for the first FRF."""
    code = "import sys, suspension; print('numba' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd="/")
    assert out.stdout.split() == ["False"]
