"""Cost of a full Sobol' study of the FRF, and the estimator against SALib's per point.

    python benchmarks/bench_sensitivity.py [--n-base 1024] [--freqs 400] [--salib-freqs 40]

1. The whole study: Saltelli design (16 variables, base N, N x 18 runs), the batched
   FRF of every run, and S1/ST with 200 bootstrap resamples for the curves |H_dd(f)|
   and |H_ss(f)| and four scalar quantities.
2. The estimation step alone for one curve, against what a SALib user would write:
   ``SALib.analyze.sobol.analyze`` once per frequency (100 resamples each), timed on
   ``--salib-freqs`` frequencies and scaled; the point estimates must agree.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from suspension import ProbabilisticModel
from suspension.sensitivity.quantities import Quantities
from suspension.sensitivity.sobol import estimate, saltelli_uniforms, sobol_indices, split_design


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n-base", type=int, default=1024)
    ap.add_argument("--freqs", type=int, default=400)
    ap.add_argument("--salib-freqs", type=int, default=40)
    a = ap.parse_args()
    from SALib.analyze import sobol as salib

    model = ProbabilisticModel.paper(0.05)
    f = np.geomspace(0.1, 30.0, a.freqs)
    q = Quantities(["frf:u_dd", "frf:u_ss", "peak:u_dd", "rms:u_dd", "peak:u_ss", "frequency:1"],
                   freqs_hz=f)
    t0 = time.perf_counter()
    r = sobol_indices(model, q, n_base=a.n_base, seed=1, bootstrap=200)
    study = time.perf_counter() - t0
    runs = a.n_base * (len(r.variables) + 2)

    # estimation alone, one curve, ours vs SALib per frequency
    names = model.variables
    params = model.parameters(model.quantile(saltelli_uniforms(len(names), a.n_base, seed=1)))
    Y = Quantities(["frf:u_dd"], freqs_hz=f).values(params)["frf:u_dd"]
    t0 = time.perf_counter()
    ours = estimate(*split_design(Y, len(names)), bootstrap=100)
    ours_s = time.perf_counter() - t0
    problem = {"num_vars": len(names), "names": list(names), "bounds": [[0, 1]] * len(names)}
    picks = np.linspace(0, a.freqs - 1, a.salib_freqs).astype(int)
    t0 = time.perf_counter()
    worst = 0.0
    for k in picks:
        ref = salib.analyze(problem, Y[:, k], calc_second_order=False, num_resamples=100, seed=1)
        worst = max(worst, float(np.abs(ref["ST"] - ours.ST[:, k]).max()),
                    float(np.abs(ref["S1"] - ours.S1[:, k]).max()))
    salib_s = (time.perf_counter() - t0) * a.freqs / a.salib_freqs
    print(f"full Sobol' study: {len(r.variables)} variables, N = {a.n_base}, {runs} FRF runs x "
          f"{a.freqs} frequencies, 2 curves + 4 scalars, 200 bootstrap resamples: {study:.1f} s")
    print(f"estimation of one curve ({a.freqs} frequencies, 100 resamples): ours {ours_s:.3f} s, "
          f"SALib per frequency {salib_s:.1f} s (scaled from {a.salib_freqs}): "
          f"{salib_s / ours_s:.0f}x; max |difference| of S1, ST {worst:.1e}")


if __name__ == "__main__":
    main()
