"""Drawing the paper study's figures: this tree against another, in one run.

    python benchmarks/bench_figures.py [--samples 50] [--repeat 3] [--reference TREE]

A small study (``--samples`` per Monte Carlo study; the figures' cost hardly depends on
it) is run once to capture its figure recipes (what :func:`suspension.study.saving.figure`
sends to the figure process). Each repeat then draws all of them (PNG and PDF, the
study's options) in a fresh process with this tree's ``suspension`` and, with
``--reference``, with another tree's (e.g. ``git archive <commit> suspension | tar -x -C
TREE`` plus ``generated/`` linked as ``TREE/suspension/_generated``; it must know recipes,
i.e. be at or after the commit that introduced them), alternating; medians and the
ratio are printed. The plot functions are looked up by name in the drawing tree, so
the reference draws the same data with its own plotting code.
"""

from __future__ import annotations

import argparse
import os
import pickle
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]


def _capture(samples: int, path: Path) -> int:
    from suspension.figures import process as figure_process
    from suspension.study import run_paper_study

    captured = []
    real = figure_process.FigureProcess.submit

    def submit(self, stem, recipe, options):
        captured.append((stem, pickle.dumps(recipe), options))
        return real(self, stem, recipe, options)

    figure_process.FigureProcess.submit = submit
    with tempfile.TemporaryDirectory() as tmp:
        run_paper_study(Path(tmp) / "study", n_samples=samples, progress=False,
                        log=lambda *a: None)
    path.write_bytes(pickle.dumps(captured))
    return len(captured)


def _draw(path: Path) -> float:
    import time

    import matplotlib

    matplotlib.use("Agg")
    from suspension.figures.process import draw

    recipes = pickle.loads(path.read_bytes())
    draw(*recipes[0][1:])  # fonts and caches warm
    t0 = time.perf_counter()
    for _, data, options in recipes:
        draw(data, options)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--samples", type=int, default=50)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--reference", type=Path)
    ap.add_argument("--task", help=argparse.SUPPRESS)
    ap.add_argument("--recipes", type=Path, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.task == "draw":
        print(_draw(a.recipes))
        return
    trees = {"this tree": HERE}
    if a.reference is not None:
        trees["reference"] = a.reference.resolve()
    with tempfile.TemporaryDirectory() as tmp:
        recipes = Path(tmp) / "recipes.pkl"
        n = _capture(a.samples, recipes)
        print(f"{n} figures of a {a.samples}-sample study, PNG and PDF, {a.repeat} repeats")
        times = {name: [] for name in trees}
        for _ in range(a.repeat):
            for name, tree in trees.items():
                env = dict(os.environ, PYTHONPATH=str(tree))
                out = subprocess.run([sys.executable, "-P", str(Path(__file__).resolve()),
                                      "--task", "draw", "--recipes", str(recipes)],
                                     env=env, cwd=tmp, capture_output=True, text=True,
                                     check=True)
                times[name].append(float(out.stdout.strip().splitlines()[-1]))
    for name, got in times.items():
        print(f"  {name:10s} median {statistics.median(got):.2f} s "
              f"(runs: {', '.join(f'{t:.2f}' for t in got)})")
    if a.reference is not None:
        ratio = statistics.median(times["reference"]) / statistics.median(times["this tree"])
        print(f"  reference / this tree: {ratio:.2f}")


if __name__ == "__main__":
    main()
