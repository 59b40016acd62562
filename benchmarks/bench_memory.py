"""Peak memory of the road-input transient against its output (issue 17).

Each case runs in a fresh process and reports the growth of its peak resident set
(``ru_maxrss``) over the transient call, next to the bytes of the output it returns
(U, and dU, ddU with derivatives): the floor is 1.0.

    python benchmarks/bench_memory.py [--samples 1000]
"""

from __future__ import annotations

import argparse
import subprocess
import sys

CASE = r"""
import resource, sys, time
import numpy as np
from suspension import ProbabilisticModel, transient
n, deriv = int(sys.argv[1]), sys.argv[2] == "1"
p = ProbabilisticModel.paper(0.05).sample(n, seed=1)
t = np.linspace(0.0, 5.0, 5001)
z0 = np.zeros((t.size, 4))
z0[:, 0] = 0.02 * np.sin(2 * np.pi * 3.0 * t)
transient(p.replace(**{k: v[:2] for k, v in p.to_dict().items() if np.ndim(v)}), t[:3], z0=z0[:3])
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
t0 = time.perf_counter()
r = transient(p, t, z0=z0, derivatives=deriv)
elapsed = time.perf_counter() - t0
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
out = r.U.nbytes + (r.dU.nbytes + r.ddU.nbytes if deriv else 0)
print(out, peak - base, elapsed)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=1000)
    a = ap.parse_args()
    print(f"road-input transient, {a.samples} samples x 5001 steps (z0 under one tire)")
    print(f"{'case':28s} {'output MB':>10s} {'peak MB':>9s} {'peak/output':>12s} {'time s':>7s}")
    for deriv in ("0", "1"):
        out = subprocess.run([sys.executable, "-c", CASE, str(a.samples), deriv],
                             capture_output=True, text=True, check=True)
        nbytes, grown, elapsed = (float(x) for x in out.stdout.split())
        label = "U, dU, ddU" if deriv == "1" else "U"
        print(f"{label:28s} {nbytes / 1e6:10.0f} {grown / 1e6:9.0f} {grown / nbytes:12.2f} "
              f"{elapsed:7.2f}")


if __name__ == "__main__":
    main()
