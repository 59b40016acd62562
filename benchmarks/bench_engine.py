"""The Monte Carlo engine against the bare evaluation of the same batches, and its peak
memory as the number of samples grows (issue 17).

    python benchmarks/bench_engine.py [--samples 10000] [--freqs 200] [--repeat 7]
        [--memory 100000,1000000] [--batch-size N] [--output] [--reference DIR]

Timing (FRF Monte Carlo, statistics only: ``keep_responses=False``, histogram
percentiles): the engine is ``suspension.monte_carlo(ProbabilisticModel.paper(0.05),
FrequencyAnalysis(geomspace(0.1, 30, freqs)), samples, seed=1)``; the bare evaluation
is :func:`suspension.engine.blocks.evaluate` (sample values, realise, response, energy)
called on the same batches the engine evaluates (the first block alone, then
``batch_size`` samples at a time; default: the engine's), without any statistics. The two alternate, so
that the machine's load falls on both alike; the overhead is the median over the
repeats of engine / bare - 1.

Memory: one fresh process per sample count runs the same Monte Carlo (no warm-up)
and reports its peak resident set (``ru_maxrss``) and its time; the growth per
sample is the difference of the two peaks over the difference of the counts.
The rows "without samples" run with ``keep_samples=False`` (this tree only): the
statistics alone, the sampled values regenerable from the seed.
``--output`` adds the same runs with an output file (checkpoints every 30 s and the
final NetCDF write).

The statistics of a block are computed by NumPy unless Numba is loaded in the
process already (then by the compiled kernel, :mod:`suspension.engine.stats_kernel`, the
same bits): the rows "Numba loaded" import Numba first, to show that route's time
and the memory that loading Numba costs.

``--reference DIR`` runs everything for the checkout at ``DIR`` as well (e.g.
``git worktree add /tmp/before <commit>``, or ``git archive <commit> | tar -x -C
DIR``), in subprocesses that alternate with this tree's, so that both are measured
in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def _batch(batch_size: int | None) -> int:
    import inspect

    import suspension as s

    default = inspect.signature(s.monte_carlo).parameters["batch_size"].default
    return default if batch_size is None else batch_size


def _timing(samples: int, freqs: int, batch_size: int | None,
            pairs: int) -> list[tuple[float, float]]:
    """``pairs`` times (bare, engine) in seconds, after one warm-up of each."""
    import time

    import numpy as np

    import suspension as s
    from suspension.engine.blocks import RunSpec, evaluate
    from suspension.uncertainty.parametric import BLOCK

    batch_size = _batch(batch_size)

    model = s.ProbabilisticModel.paper(0.05)
    analysis = s.FrequencyAnalysis(np.geomspace(0.1, 30.0, freqs))
    spec = RunSpec(model, analysis, 1, "mc", samples, "numpy", 256, False)
    n_blocks = -(-samples // BLOCK)
    per_batch = max(1, batch_size // BLOCK)

    def bare() -> None:  # the engine's batches: block 0 alone (it sets the edges), then
        evaluate(spec, 0, 1)
        for b in range(1, n_blocks, per_batch):
            evaluate(spec, b, min(b + per_batch, n_blocks))

    def engine() -> None:
        s.monte_carlo(model, analysis, samples, seed=1, batch_size=batch_size)

    bare()
    engine()
    out = []
    for _ in range(pairs):
        t0 = time.perf_counter()
        bare()
        t1 = time.perf_counter()
        engine()
        t2 = time.perf_counter()
        out.append((t1 - t0, t2 - t1))
    return out


def _memory(samples: int, freqs: int, batch_size: int | None, output: bool,
            keep_samples: bool = True) -> dict:
    import resource
    import time

    import numpy as np

    import suspension as s

    batch_size = _batch(batch_size)

    model = s.ProbabilisticModel.paper(0.05)
    analysis = s.FrequencyAnalysis(np.geomspace(0.1, 30.0, freqs))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        r = s.monte_carlo(model, analysis, samples, seed=1, batch_size=batch_size,
                          output=Path(tmp) / "run.nc" if output else None,
                          **({} if keep_samples else {"keep_samples": False}))
        elapsed = time.perf_counter() - t0
    assert r.n_samples == samples and r.responses is None
    return {"peak_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
            "seconds": elapsed, "batch_size": batch_size}


def _run(tree: Path, task: str, numba: bool = False, **kwargs) -> object:
    """``task`` in a fresh interpreter that imports the package from ``tree`` (and
    Numba first, if ``numba``)."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--task", task,
           "--task-args", json.dumps(kwargs)] + (["--numba"] if numba else [])
    done = subprocess.run(cmd, env=env, cwd=tree, capture_output=True, text=True, check=False)
    if done.returncode:
        raise SystemExit(f"{task} failed in {tree}:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def _mb(n_bytes: float) -> str:
    return f"{n_bytes / 1e6:.0f} MB"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=10_000)
    ap.add_argument("--freqs", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--batch-size", type=int, help="samples per solver call (default: the "
                    "engine's)")
    ap.add_argument("--memory", default="100000,1000000",
                    help="two sample counts for the peak memory ('' skips it)")
    ap.add_argument("--output", action="store_true", help="also measure runs with an output")
    ap.add_argument("--reference", type=Path, help="another checkout to measure alongside")
    ap.add_argument("--no-numba-rows", action="store_true",
                    help="leave out the rows with Numba loaded first")
    ap.add_argument("--task", help=argparse.SUPPRESS)
    ap.add_argument("--numba", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--task-args", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.task:  # a subprocess's one measurement
        if a.numba:
            import numba  # noqa: F401
        kwargs = json.loads(a.task_args)
        if a.task == "timing":
            print(json.dumps({"pairs": _timing(**kwargs),
                              "batch_size": _batch(kwargs["batch_size"])}))
        else:
            print(json.dumps(_memory(**kwargs)))
        return

    trees = {"this tree": (HERE, False)}
    if not a.no_numba_rows:
        trees["this tree, Numba loaded"] = (HERE, True)
    if a.reference is not None:
        trees["reference"] = (a.reference.resolve(), False)
    print(f"FRF Monte Carlo, statistics only: {a.samples} samples x {a.freqs} frequencies x 7 "
          f"DOFs, {a.repeat} repeats (medians)")
    pairs = {name: [] for name in trees}
    batch = {}
    for _ in range(a.repeat):  # alternate the trees, one fresh process each
        for name, (tree, numba) in trees.items():
            got = _run(tree, "timing", numba, samples=a.samples, freqs=a.freqs,
                       batch_size=a.batch_size, pairs=1)
            pairs[name] += got["pairs"]
            batch[name] = got["batch_size"]
    for name, got in pairs.items():
        bare = statistics.median(p[0] for p in got)
        engine = statistics.median(p[1] for p in got)
        ratio = statistics.median(e / b for b, e in got)
        spread = sorted(e / b for b, e in got)
        print(f"  {name:23s} batches of {batch[name]}: bare evaluation {bare:.3f} s, engine "
              f"{engine:.3f} s, overhead "
              f"{100 * (ratio - 1):.1f} % (ratio {ratio:.3f}; range {spread[0]:.3f}-"
              f"{spread[-1]:.3f})")

    counts = [int(c) for c in a.memory.split(",") if c.strip()]
    if len(counts) != 2:
        return
    rows_of = dict(trees)
    for name, (tree, numba) in trees.items():
        if tree == HERE:
            rows_of[f"{name}, without samples"] = (tree, numba)
    for output in (False, True) if a.output else (False,):
        what = "with an output file" if output else "no output file"
        print(f"Peak memory (fresh process, ru_maxrss), {what}:")
        for name, (tree, numba) in rows_of.items():
            extra = {"keep_samples": False} if name.endswith("without samples") else {}
            got = [_run(tree, "memory", numba, samples=n, freqs=a.freqs,
                        batch_size=a.batch_size, output=output, **extra) for n in counts]
            growth = (got[1]["peak_bytes"] - got[0]["peak_bytes"]) / (counts[1] - counts[0])
            rows = ", ".join(f"{n} samples {_mb(g['peak_bytes'])} in {g['seconds']:.1f} s"
                             for n, g in zip(counts, got))
            print(f"  {name:40s} batches of {got[0]['batch_size']}: {rows}; growth "
                  f"{growth:.0f} bytes/sample")


if __name__ == "__main__":
    main()
