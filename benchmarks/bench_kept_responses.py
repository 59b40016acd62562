"""Peak memory of a Monte Carlo run that keeps its responses, with and without an output
file (with one, the responses go to disk block by block).

    python benchmarks/bench_kept_responses.py N [OUT.nc]

Runs one FRF study (the paper's load case, 800 frequencies, delta = 0.05, N samples,
keep_responses=True) in this process and prints the elapsed time, the peak resident
memory (ru_maxrss) and the size of the responses. Run it once per configuration, in a
fresh process each time (the peak is the process's).
"""

from __future__ import annotations

import resource
import sys
import time

import numpy as np

import suspension as s


def main() -> None:
    if len(sys.argv) < 2:
        raise SystemExit(__doc__)
    n = int(sys.argv[1])
    out = sys.argv[2] if len(sys.argv) > 2 else None
    t0 = time.perf_counter()
    r = s.monte_carlo(s.ProbabilisticModel.paper(0.05),
                      s.FrequencyAnalysis(np.geomspace(0.1, 30, 800)), n, seed=1,
                      keep_responses=True, output=out, batch_size=1000, overwrite=True)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    print(f"n={n} output={out} elapsed {time.perf_counter() - t0:.1f} s, peak RSS "
          f"{peak_mb:.0f} MB, responses {r.responses.nbytes / 1e6:.0f} MB "
          f"({type(r.responses).__name__})")


if __name__ == "__main__":
    main()
