"""The paper study's sensitivity and ride steps, old code against new, side by side.

    python benchmarks/bench_study_steps.py [--old /tmp/oldq] [--repeat 3] [--samples 1000]
                                           [--steps sensitivity,ride] [--save DIR]

Each step's workload is the one of the study's section (``suspension/study/sensitivity.py``,
``suspension/study/ride.py``) without its files and figures:

* ``sensitivity``: ``sobol_indices`` of the six scalar quantities and the two FRF
  curves (N = 1024, 18432 runs, 200 bootstrap resamples) and the AD elasticities
  (``local_sensitivity``) at the nominal platform;
* ``ride``: the ride Monte Carlo (``--samples`` per design, responses kept) for the
  paper's dampers and the nine damper scales, and the ride measures' Sobol' indices
  (N = 256, 100 resamples).

Every (step, code) pair runs in its own subprocess (the old code through
``PYTHONPATH``, e.g. a ``git archive`` of an earlier commit with ``_generated``
linked in), once to warm up (Numba's compilation and disk cache), then ``--repeat``
times; the medians and the ratio old / new are printed. ``--save DIR`` also writes
each code's results (``DIR/<step>_<old|new>.npz``) and reports whether they are
bit-identical, else the largest relative difference. The CPU time (all threads of
the process) is printed too: on a shared machine it moves less than the wall time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

SEED = 1  # the study's default


def _sensitivity() -> dict[str, np.ndarray]:
    from suspension import Parameters, ProbabilisticModel
    from suspension.sensitivity.local import local_sensitivity
    from suspension.sensitivity.quantities import Quantities
    from suspension.sensitivity.sobol import sobol_indices
    try:
        from suspension.study.common import BAND_HZ
        from suspension.study.sensitivity import SENSITIVITY_QUANTITIES
    except ImportError:  # a tree before the study became a package (issue 25)
        from suspension.study.run import BAND_HZ, SENSITIVITY_QUANTITIES

    model = ProbabilisticModel.paper(0.05)
    q = Quantities([*SENSITIVITY_QUANTITIES, "frf:u_dd", "frf:u_ss"],
                   freqs_hz=np.geomspace(0.1, 30.0, 400), band_hz=BAND_HZ)
    r = sobol_indices(model, q, n_base=1024, seed=SEED, bootstrap=200, progress=False)
    loc = local_sensitivity(Parameters.paper(), ["peak:u_dd", "peak:u_ss", "frequency:1",
                                                 "peak_frequency:u_ss"])
    out = {f"{name}/{k}": getattr(ix, k) for name, ix in r.indices.items()
           for k in ("S1", "S1_conf", "ST", "ST_conf")}
    out["local/values"] = np.asarray(loc.values)
    return out


def _ride(n: int) -> dict[str, np.ndarray]:
    from suspension import Parameters, ProbabilisticModel, monte_carlo
    from suspension.ride.measures import RideAnalysis
    from suspension.sensitivity.sobol import sobol_indices
    try:
        from suspension.study.common import CORNERS, RIDE_ROAD, RIDE_SPEED_MPS
        from suspension.study.ride import DAMPER_SCALES
    except ImportError:  # a tree before the study became a package (issue 25)
        from suspension.study.run import CORNERS, DAMPER_SCALES, RIDE_ROAD, RIDE_SPEED_MPS

    ride = RideAnalysis(RIDE_ROAD, RIDE_SPEED_MPS, freqs_hz=np.geomspace(0.3, 80.0, 400),
                        rattle_space_m=0.08)
    base = ProbabilisticModel.paper(0.05)
    out = {}
    r = monte_carlo(base, ride, n, SEED, keep_responses=True, progress=False)
    out["mc/responses"] = np.asarray(r.responses)
    out["mc/nominal"] = np.asarray(r.nominal)
    sob = sobol_indices(base, ride, n_base=256, seed=SEED, bootstrap=100)
    for name, ix in sob.indices.items():
        for k in ("S1", "S1_conf", "ST", "ST_conf"):
            out[f"sobol/{name}/{k}"] = getattr(ix, k)
    mean_p = Parameters.paper()
    for scale in DAMPER_SCALES:
        m = ProbabilisticModel(mean_p.replace(**{f"R_{c}": scale * getattr(mean_p, f"R_{c}")
                                                 for c in CORNERS}), base.dispersions)
        rs = monte_carlo(m, ride, n, SEED, keep_responses=True, progress=False)
        out[f"sweep{scale}/mean"] = np.asarray(rs.mean)
        out[f"sweep{scale}/band"] = np.asarray([rs.band_low, rs.band_high])
        out[f"sweep{scale}/responses"] = np.asarray(rs.responses)
    return out


def _worker(step: str, repeat: int, samples: int, save: str | None) -> None:
    run = _sensitivity if step == "sensitivity" else (lambda: _ride(samples))
    result = run()  # warm-up: compilation, caches
    times, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        run()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    if save:
        np.savez(save, **result)
    print(json.dumps({"times": times, "cpu": cpu}))


def _compare(a_path: Path, b_path: Path) -> str:
    a, b = np.load(a_path), np.load(b_path)
    if sorted(a.files) != sorted(b.files):
        return "different keys"
    worst, name = 0.0, None
    for k in a.files:
        x, y = a[k], b[k]
        if x.shape != y.shape:
            return f"{k}: shapes {x.shape} vs {y.shape}"
        if np.array_equal(x, y, equal_nan=True):
            continue
        scale = np.maximum(np.abs(x), np.abs(y))
        rel = np.where(scale > 0, np.abs(x - y) / np.where(scale > 0, scale, 1.0), 0.0)
        if np.nanmax(rel) > worst:
            worst, name = float(np.nanmax(rel)), k
    return "bit-identical" if name is None else f"max relative difference {worst:.3g} ({name})"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--old", default="/tmp/oldq", help="PYTHONPATH of the old code")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--samples", type=int, default=1000)
    ap.add_argument("--steps", default="sensitivity,ride")
    ap.add_argument("--save", default=None, help="directory for the results (.npz)")
    ap.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--new-only", action="store_true", help="skip the old code")
    a = ap.parse_args()
    if a.worker:
        _worker(a.worker, a.repeat, a.samples, a.save)
        return
    if a.save:
        os.makedirs(a.save, exist_ok=True)
    codes = [("new", None)] if a.new_only else [("old", a.old), ("new", None)]
    for step in a.steps.split(","):
        med, cpu = {}, {}
        for label, path in codes:
            env = dict(os.environ)
            if path:
                env["PYTHONPATH"] = path + os.pathsep + env.get("PYTHONPATH", "")
            cmd = [sys.executable, __file__, "--worker", step, "--repeat", str(a.repeat),
                   "--samples", str(a.samples)]
            if a.save:
                cmd += ["--save", str(Path(a.save) / f"{step}_{label}.npz")]
            res = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False,
                                 cwd="/")
            if res.returncode:
                sys.exit(f"{step} ({label}) failed:\n{res.stderr}")
            got = json.loads(res.stdout.strip().splitlines()[-1])
            med[label] = statistics.median(got["times"])
            cpu[label] = statistics.median(got["cpu"])
            print(f"{step:12s} {label}: median {med[label]:.2f} s of "
                  f"{', '.join(f'{t:.2f}' for t in got['times'])} (CPU, all threads: median "
                  f"{cpu[label]:.2f} s)", flush=True)
        if "old" in med:
            print(f"{step:12s} old / new = {med['old'] / med['new']:.2f}x "
                  f"(CPU {cpu['old'] / cpu['new']:.2f}x)", flush=True)
            if a.save:
                print(f"{step:12s} results: "
                      f"{_compare(Path(a.save) / f'{step}_old.npz', Path(a.save) / f'{step}_new.npz')}",
                      flush=True)


if __name__ == "__main__":
    main()
