"""The FRF's fused kernel against the memory floor, the NumPy route and a solve loop.

    python benchmarks/bench_frf_kernel.py [--samples 1000] [--freqs 1000] [--loop-samples 20]
                                          [--repeat 9] [--no-compile]

``frf()`` of the paper's first study (Gamma samples, delta = 0.05; unit forces on the
right front and right rear masses) on ``--samples`` x ``--freqs`` x 7 DOFs, timed
``--repeat`` times with, in each round, one run of each of:

- the memory floor: allocating the complex output and writing it once
  (``np.empty`` + ``fill``), what any method that returns the result pays;
- ``frf()`` with the compiled kernel (Numba) and with the NumPy route (the kernel
  switched off as when Numba is missing);

and once a per-sample loop of ``numpy.linalg.solve`` over the frequencies, what a user
would write (run on ``--loop-samples`` samples and scaled). Medians and their ratios
are printed; the machine is shared, so read the ratios. Then the stages of ``frf()``
one after the other in one thread on the whole batch (where the time goes), and the
kernel's first-call cost in fresh processes: compiling (empty Numba cache) and loading
it from the cache.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_solvers import paper_samples  # noqa: E402

from suspension import matrices
from suspension.solvers import frf_kernel  # noqa: E402
from suspension.solvers.frf import PAPER_LOAD, frf  # noqa: E402
from suspension.model.conditioning import check_conditioning  # noqa: E402
from suspension.model.statespace import state_matrices  # noqa: E402

frf_module = importlib.import_module("suspension.solvers.frf")  # (suspension.frf is the function)


@contextlib.contextmanager
def numpy_route():
    """frf() as it runs without Numba."""
    saved = frf_kernel.numba
    frf_kernel.numba = None
    try:
        yield
    finally:
        frf_kernel.numba = saved


def floor(n: int, nf: int) -> np.ndarray:
    H = np.empty((n, nf, 7), dtype=complex)
    H.fill(1.0)
    return H


def solve_loop(p, f_hz, n_loop):
    M, R, K = matrices(p)
    f = np.zeros(7)
    f[[0, 2]] = 1.0
    w = 2 * np.pi * f_hz
    out = np.empty((n_loop, w.size, 7), dtype=complex)
    t0 = time.perf_counter()
    for i in range(n_loop):
        for k, wk in enumerate(w):
            out[i, k] = np.linalg.solve(K[i] - wk**2 * M[i] + 1j * wk * R[i], f)
    return time.perf_counter() - t0, out


def rel(a, b) -> float:
    """Largest difference per sample relative to the sample's largest |H|, worst sample."""
    return float((np.abs(a - b).max(axis=(1, 2)) / np.abs(b).max(axis=(1, 2))).max())


def main_rows(n: int, nf: int, n_loop: int, repeat: int) -> None:
    p = paper_samples(n)
    f_hz = np.linspace(0.1, 30.0, nf)
    cases = {
        "memory floor (np.empty + fill of the output)": lambda: floor(n, nf),
        "frf(), compiled kernel": lambda: frf(p, f_hz, load=PAPER_LOAD),
    }

    def numpy_frf():
        with numpy_route():
            return frf(p, f_hz, load=PAPER_LOAD)

    cases["frf(), NumPy route"] = numpy_frf
    results = {name: fn() for name, fn in cases.items()}  # warm up (and compile)
    times = defaultdict(list)
    for _ in range(repeat):  # interleaved, so that the machine's noise hits all alike
        for name, fn in cases.items():
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    med = {name: statistics.median(v) for name, v in times.items()}
    loop_s, loop_H = solve_loop(p, f_hz, n_loop)
    loop_s *= n / n_loop
    names = list(cases)
    fl, kern, nump = (med[k] for k in names)
    Hk = results["frf(), compiled kernel"].H
    Hn = results["frf(), NumPy route"].H
    scaled = "" if n_loop == n else f" (scaled from {n_loop})"
    best = {name: min(v) for name, v in times.items()}
    rows = [
        (f"memory floor ({n} x {nf} x 7 complex128, {n * nf * 7 * 16 / 1e6:.0f} MB)", fl,
         best[names[0]], ""),
        ("frf(), compiled kernel", kern, best[names[1]], f"{kern / fl:.2f}x the floor"),
        ("frf(), NumPy route", nump, best[names[2]],
         f"{nump / fl:.2f}x the floor; {nump / kern:.2f}x the kernel"),
        ("numpy.linalg.solve loop" + scaled, loop_s, loop_s,
         f"{loop_s / kern:.0f}x the kernel, {loop_s / nump:.0f}x the NumPy route"),
    ]
    width = max(len(r[0]) for r in rows)
    kernel_on = "on" if frf_kernel.available() else "OFF (Numba missing: both rows are NumPy)"
    print(f"medians of {repeat} interleaved runs (best in the next column), "
          f"{os.environ.get('SUSPENSION_THREADS', 'all')} threads, kernel {kernel_on}")
    print(f"{'case':<{width}}  {'median s':>9}  {'best s':>9}  notes")
    for name, sec, low, note in rows:
        print(f"{name:<{width}}  {sec:9.4f}  {low:9.4f}  {note}")
    print(f"max rel diff to the solve loop ({n_loop} samples): kernel {rel(Hk[:n_loop], loop_H):.1e}, "
          f"NumPy route {rel(Hn[:n_loop], loop_H):.1e}; kernel to NumPy route ({n} samples) "
          f"{rel(Hk, Hn):.1e}")
    breakdown(p, f_hz, repeat)


def breakdown(p, f_hz, repeat: int) -> None:
    """frf()'s stages on the whole batch, one after the other, in this thread."""
    n = p.n_samples
    w = 2 * np.pi * f_hz
    f0 = np.zeros((n, 7))
    f0[:, [0, 2]] = 1.0
    M, R, K = matrices(p)
    A, _ = state_matrices(M, R, K)
    lam, V, Vinv, B, good = frf_module.modal_basis(M, R, K)

    def coefficients():  # as _modal computes them (f1 = 0 here)
        return ((Vinv @ B @ f0[..., None])[:, :, :, None]
                * np.swapaxes(V[:, :7, :], 1, 2)[:, :, None, :]).reshape(n, 14, 7)

    C = coefficients()
    rows = np.arange(n)
    out = np.empty((n, w.size, 7), dtype=complex)
    stages = {
        "matrices + conditioning check": lambda: check_conditioning(p, *matrices(p)),
        "modal basis: eig": lambda: np.linalg.eig(A),
        "modal basis: all (state matrices, eig, inv, cond)":
            lambda: frf_module.modal_basis(M, R, K),
        "coefficients and pair terms": lambda: frf_kernel.pair_terms(lam, coefficients()),
    }
    if frf_kernel.available():
        stages["kernel into a written output"] = lambda: frf_kernel.modal_sum(lam, C, w, out, rows)
        stages["kernel into a fresh output"] = lambda: frf_kernel.modal_sum(
            lam, C, w, np.empty((n, w.size, 7), dtype=complex), rows)
    stages["NumPy modal sum (for comparison)"] = lambda: frf_module._modal_sum_numpy(
        lam, C, w, 1, 7)
    os.environ["SUSPENSION_THREADS"], saved = "1", os.environ.get("SUSPENSION_THREADS")
    try:
        stages["frf(), one thread"] = lambda: frf(p, f_hz, load=PAPER_LOAD)
        times = defaultdict(list)
        for fn in stages.values():
            fn()
        for _ in range(repeat):
            for name, fn in stages.items():
                t0 = time.perf_counter()
                fn()
                times[name].append(time.perf_counter() - t0)
    finally:
        if saved is None:
            del os.environ["SUSPENSION_THREADS"]
        else:
            os.environ["SUSPENSION_THREADS"] = saved
    total = statistics.median(times["frf(), one thread"])
    print(f"\nstages of frf(), one thread, whole batch (medians of {repeat}; share of "
          f"frf() in one thread):")
    width = max(len(k) for k in stages)
    for name in stages:
        t = statistics.median(times[name])
        print(f"  {name:<{width}}  {t:9.4f}  {100 * t / total:5.1f} %")


FIRST_CALL = """
import sys, time, numpy as np
t0 = time.perf_counter()
import suspension as s
t1 = time.perf_counter()
if sys.argv[1] == "numpy":
    from suspension.solvers import frf_kernel
    frf_kernel.numba = None
p = s.Parameters.paper()
s.frf(p, [1.0, 2.0], load=s.PAPER_LOAD)
t2 = time.perf_counter()
s.frf(p, [1.0, 2.0], load=s.PAPER_LOAD)
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def first_call() -> None:
    """The kernel's one-off costs in fresh processes: compile, then load from the cache."""
    if not frf_kernel.available():
        return
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        got = []
        for route in ("kernel", "kernel", "numpy"):  # compile, load from the cache, no Numba
            r = subprocess.run([sys.executable, "-c", FIRST_CALL, route], env=env, check=True,
                               capture_output=True, text=True)
            got.append([float(x) for x in r.stdout.split()])
    (imp, cold, warm), (_, cached, _), (_, plain, _) = got
    print(f"\nfirst FRF in a fresh process (paper platform, 2 frequencies): {cold:.2f} s "
          f"compiling the kernel (empty Numba cache), {cached:.2f} s loading it from the "
          f"cache, {plain:.2f} s by the NumPy route; later calls {1e3 * warm:.1f} ms. "
          f"`import suspension` {imp:.2f} s (Numba waits for the first FRF)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--freqs", type=int, default=1000)
    ap.add_argument("--loop-samples", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--no-compile", action="store_true", help="skip the first-call timing")
    a = ap.parse_args()
    main_rows(a.samples, a.freqs, min(a.loop_samples, a.samples), a.repeat)
    if not a.no_compile:
        first_call()


if __name__ == "__main__":
    main()
