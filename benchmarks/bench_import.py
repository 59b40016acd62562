"""How long ``import suspension`` takes, against the imports it cannot avoid.

    python benchmarks/bench_import.py [--repeat 9]

Each repeat starts fresh interpreters, alternating: one imports ``numpy`` and
``scipy.linalg`` (what the package needs before it can do anything: the baseline a user
pays for any NumPy/SciPy code), one imports ``suspension``. Prints the medians and their
ratio. The machine is shared: read the ratio. The test suite checks what the import
loads (``tests/test_import.py``: no SymPy, CasADi, matplotlib, xarray, Dask or Numba),
not how long it takes.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

TIMER = ("import time; t = time.perf_counter(); {stmt}; "
         "print(time.perf_counter() - t)")


def once(stmt: str) -> float:
    out = subprocess.run([sys.executable, "-c", TIMER.format(stmt=stmt)], check=True,
                         capture_output=True, text=True, cwd="/")
    return float(out.stdout)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=9)
    args = ap.parse_args()
    base, ours = [], []
    for _ in range(args.repeat):
        base.append(once("import numpy, scipy.linalg"))
        ours.append(once("import suspension"))
    b, o = statistics.median(base), statistics.median(ours)
    print(f"import numpy, scipy.linalg: {b:.3f} s (median of {args.repeat})")
    print(f"import suspension:          {o:.3f} s (median of {args.repeat})")
    print(f"ratio: {o / b:.2f}x the unavoidable imports")


if __name__ == "__main__":
    main()
