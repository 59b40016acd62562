"""The batched nonlinear integrator against a per-sample ``solve_ivp`` loop on the same
generated right-hand side, with tire lift-off (and bump stops) active.

    python benchmarks/bench_nonlinear.py [--samples 1000] [--loop 20] [--t-end 5]

The case: the paper's platform with the paper's dispersions (delta = 0.05 on V1-V16),
every sample dropped from 8 cm above its static state with a 0.05 rad roll, so that
the tires leave the road and land again; tire lift-off, bump stops 5 cm from static
(2e5 N/m, 5e7 N/m^3) and asymmetric dampers on; 5 s at 1 ms output.

Rows:
1. ``transient(..., model="nonlinear")`` over all samples in one batch;
2. ``scipy.integrate.solve_ivp`` (RK45, the same tolerances) sample by sample on the
   same right-hand side, timed on ``--loop`` samples and scaled to all of them (the
   per-sample cost does not depend on the others);
3. the accuracy of both on the loop's samples, against DOP853 at rtol 1e-11: the
   largest error of any DOF over time, relative to that DOF's motion.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.integrate import solve_ivp

import suspension as s
from suspension.nonlinear import NonlinearElements, _Inputs, _Model, static_state

RTOL, ATOL = 1e-6, 1e-9


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--loop", type=int, default=20)
    ap.add_argument("--t-end", type=float, default=5.0)
    args = ap.parse_args()
    model = s.ProbabilisticModel.paper(0.05)
    p = model.sample(args.samples, seed=1)
    el = NonlinearElements(tire_lift_off=True, bump_clearance_m=0.05,
                           stop_stiffness_N_per_m=2e5, stop_cubic_N_per_m3=5e7,
                           compression_damping=0.7, rebound_damping=1.4)
    t = np.linspace(0.0, args.t_end, int(round(args.t_end / 1e-3)) + 1)
    static = static_state(p, el)
    U0 = static + np.array([0.08] * 5 + [0.05, 0.0])
    t0 = time.perf_counter()
    r = s.transient(p, t, U0=U0, model="nonlinear", elements=el, rtol=RTOL)
    batched = time.perf_counter() - t0
    off = r.history.airborne_s
    print(f"batched: {args.samples} samples x {args.t_end:g} s in {batched:.2f} s "
          f"({r.history.n_steps} steps); tires off the road {off.mean():.3f} s on average, "
          f"{np.mean(off.max(axis=1) > 0) * 100:.0f} % of the samples lift a tire")

    def one(i: int, method: str, rtol: float, atol: float):
        pi = p.sample(i)
        m, inputs = _Model(pi, el), _Inputs(pi, t, None, None, None)
        m.static_strut = np.stack([np.broadcast_to(v, (1,)) for v in m.terms(
            static[i:i + 1], np.zeros((1, 7)), inputs.at(0.0))[3][:4]], 1)

        def f(time_, x):
            return np.concatenate([x[7:], m.accelerations(x[None, :7], x[None, 7:],
                                                           inputs.at(time_))[0]])

        x0 = np.concatenate([U0[i], np.zeros(7)])
        return solve_ivp(f, (t[0], t[-1]), x0, method=method, t_eval=t, rtol=rtol,
                         atol=atol).y.T[:, :7]

    k = min(args.loop, args.samples)
    t0 = time.perf_counter()
    loop = [one(i, "RK45", RTOL, ATOL) for i in range(k)]
    per_sample = (time.perf_counter() - t0) / k
    print(f"solve_ivp loop (RK45, rtol {RTOL:g}): {per_sample:.3f} s per sample, "
          f"{per_sample * args.samples:.1f} s for {args.samples} (timed on {k})")
    print(f"ratio: the batched integrator is {per_sample * args.samples / batched:.0f}x faster")
    errs_b, errs_l = [], []
    for i in range(k):
        ref = one(i, "DOP853", 1e-11, 1e-12)
        motion = np.abs(ref - ref[0]).max(axis=0)
        errs_b.append((np.abs(r.U[i] - ref).max(axis=0) / motion).max())
        errs_l.append((np.abs(loop[i] - ref).max(axis=0) / motion).max())
    print(f"accuracy against DOP853 (rtol 1e-11), worst DOF relative to its motion: "
          f"batched median {np.median(errs_b):.2e} max {np.max(errs_b):.2e}; "
          f"loop median {np.median(errs_l):.2e} max {np.max(errs_l):.2e}")


if __name__ == "__main__":
    main()
