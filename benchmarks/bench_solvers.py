"""Side-by-side speed of the batched solvers against what a user would otherwise write.

    python benchmarks/bench_solvers.py [--samples 1000] [--loop-samples 40] [--repeat 5]

Transient: 1000 samples of the paper's release case (5 s, dt = 1 ms, all 7
DOFs kept) against a per-sample ``solve_ivp`` loop (RK45, rtol 1e-8, atol
1e-10) and against the time NumPy needs to fill an output array of the same
size (the memory floor). FRF: 1000 samples x 1000 frequencies x 7 DOFs against
a per-sample loop of ``numpy.linalg.solve`` over frequencies. Road input: the same
transient with a 3 Hz road profile under one tire, sampled on t, against the
``solve_ivp`` loop with the profile interpolated in the right-hand side.

The loops cost the same for every sample, so they run on ``--loop-samples``
samples and are scaled to the full count (``--loop-samples`` equal to
``--samples`` runs them whole). Our solvers are timed ``--repeat`` times and
the median is printed; the machine is shared, so read the ratios.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

from suspension import Parameters, force, matrices
from suspension.solvers.frf import PAPER_LOAD, frf
from suspension.solvers.transient import transient

UNCERTAIN = [f"{k}_{c}" for k in ("K", "Kn", "Rn", "R") for c in ("dd", "di", "td", "ti")]


def paper_samples(n: int, seed: int = 0, release: bool = False) -> Parameters:
    """The paper's first study: Gamma samples, delta = 0.05, of the 16 variables."""
    rng = np.random.default_rng(seed)
    base = Parameters.paper()
    delta = 0.05
    changes = {k: rng.gamma(1 / delta**2, getattr(base, k) * delta**2, n) for k in UNCERTAIN}
    if release:
        changes.update({f"Rn_{c}": 0.0 for c in ("dd", "di", "td", "ti")})
    return base.replace(**changes)


def median_time(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def ivp_loop(p: Parameters, t: np.ndarray, extra, ours_U: np.ndarray, n: int,
             n_loop: int) -> tuple[float, float]:
    """What a user following the paper writes: one ``solve_ivp`` (RK45, rtol 1e-8,
    atol 1e-10) per sample of ``M U'' + R U' + K U = F + extra(i, t)``.

    Returns the loop's time scaled to ``n`` samples and the largest difference to
    ``ours_U`` over the samples it ran.
    """
    M, R, K = matrices(p)
    F = force(p)
    Minv = np.linalg.inv(M)
    t0 = time.perf_counter()
    worst = 0.0
    for i in range(n_loop):
        def rhs(tt, x, i=i):
            load = F[i] + extra(i, tt)
            return np.concatenate([x[7:], Minv[i] @ (load - R[i] @ x[7:] - K[i] @ x[:7])])
        sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(14), t_eval=t, method="RK45",
                        rtol=1e-8, atol=1e-10)
        worst = max(worst, float(np.abs(sol.y[:7].T - ours_U[i]).max()))
    return (time.perf_counter() - t0) * n / n_loop, worst


def _scaled(name: str, n: int, n_loop: int) -> str:
    return name + (f" (scaled from {n_loop})" if n_loop < n else "")


def bench_transient(n: int, n_loop: int, repeat: int) -> list[tuple[str, float, str]]:
    p = paper_samples(n, release=True)
    t = np.linspace(0.0, 5.0, 5001)
    ours_s, res = median_time(lambda: transient(p, t), repeat)
    floor_s, _ = median_time(lambda: np.full((n, t.size, 7), 1.0), repeat)
    loop_s, worst = ivp_loop(p, t, lambda i, tt: 0.0, res.U, n, n_loop)
    return [
        (f"transient, ours ({n} samples x 5001 steps x 7 DOF)", ours_s, ""),
        (_scaled("transient, solve_ivp RK45 loop", n, n_loop), loop_s,
         f"speed-up {loop_s / ours_s:.0f}x; max |diff| {worst:.2e} m"),
        ("transient, memory floor (np.full of the output)", floor_s,
         f"ours / floor = {ours_s / floor_s:.2f}"),
    ]


def bench_road(n: int, n_loop: int, repeat: int) -> list[tuple[str, float, str]]:
    """A road profile under the right front tire (3 Hz, 2 cm), sampled on t."""
    p = paper_samples(n)
    t = np.linspace(0.0, 5.0, 5001)
    z0 = np.zeros((t.size, 4))
    z0[:, 0] = 0.02 * np.sin(2 * np.pi * 3.0 * t)
    dz0 = np.gradient(z0, t, axis=0)
    ours_s, res = median_time(lambda: transient(p, t, z0=z0, dz0=dz0), repeat)
    Kn, Rn = np.broadcast_to(p.Kn_dd, (n,)), np.broadcast_to(p.Rn_dd, (n,))

    def road(i, tt):  # the profile interpolated in the right-hand side
        out = np.zeros(7)
        out[0] = Kn[i] * np.interp(tt, t, z0[:, 0]) + Rn[i] * np.interp(tt, t, dz0[:, 0])
        return out

    loop_s, worst = ivp_loop(p, t, road, res.U, n, n_loop)
    return [
        (f"road input, ours ({n} samples x 5001 steps, z0 sampled on t)", ours_s, ""),
        (_scaled("road input, solve_ivp RK45 loop", n, n_loop), loop_s,
         f"speed-up {loop_s / ours_s:.0f}x; max |diff| {worst:.2e} m"),
    ]


def bench_frf(n: int, n_loop: int, repeat: int) -> list[tuple[str, float, str]]:
    p = paper_samples(n)
    f_hz = np.linspace(0.1, 30.0, 1000)
    ours_s, res = median_time(lambda: frf(p, f_hz, load=PAPER_LOAD), repeat)
    M, R, K = matrices(p)
    f = np.zeros(7)
    f[[0, 2]] = 1.0
    w = 2 * np.pi * f_hz
    t0 = time.perf_counter()
    worst = 0.0
    for i in range(n_loop):
        H = np.empty((w.size, 7), dtype=complex)
        for k, wk in enumerate(w):
            H[k] = np.linalg.solve(K[i] - wk**2 * M[i] + 1j * wk * R[i], f)
        worst = max(worst, float(np.abs(H - res.H[i]).max() / np.abs(H).max()))
    loop_s = (time.perf_counter() - t0) * n / n_loop
    return [
        (f"FRF, ours ({n} samples x {w.size} freqs x 7 DOF)", ours_s, ""),
        (_scaled("FRF, numpy.linalg.solve loop", n, n_loop),
         loop_s, f"speed-up {loop_s / ours_s:.0f}x; max rel diff {worst:.2e}"),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--loop-samples", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    rows = bench_transient(a.samples, min(a.loop_samples, a.samples), a.repeat)
    rows += bench_road(a.samples, min(a.loop_samples, a.samples), a.repeat)
    rows += bench_frf(a.samples, min(a.loop_samples, a.samples), a.repeat)
    width = max(len(r[0]) for r in rows)
    print(f"{'case':<{width}}  {'seconds':>9}  notes")
    for name, sec, note in rows:
        print(f"{name:<{width}}  {sec:9.3f}  {note}")


if __name__ == "__main__":
    main()
