"""Figures drawn in a second process: the same files as drawn here; a figure the
worker cannot draw, or a dead worker, falls back to drawing here."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from suspension.figures.process import FigureProcess, draw  # noqa: E402


def _fig(k: int):
    fig, ax = plt.subplots()
    ax.plot(np.arange(10), np.arange(10) ** k)
    ax.set_title(f"power {k}")
    return fig


def test_worker_draws_what_we_would_draw():
    import io
    import pickle

    figs = {f"f{k}": _fig(k) for k in range(3)}
    with FigureProcess() as fp:
        for stem, fig in figs.items():
            fp.submit(stem, fig, {"dpi": 40})
        got = dict(fp.results(wait=True))
    assert set(got) == set(figs)
    for stem, fig in figs.items():
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=40)
        # PNG from the same pickle here and there: identical bytes
        assert got[stem]["png"] == draw(pickle.dumps(fig), {"dpi": 40})["png"]
        assert got[stem]["pdf"].startswith(b"%PDF")
        plt.close(fig)


def test_a_recipe_is_built_by_the_worker_into_the_same_files(monkeypatch):
    import functools
    import io

    import suspension.figures.process as fpm
    from suspension.figures import plots

    curves = {"run": np.array([1.0, 0.9, 0.95, 0.97])}
    recipe = functools.partial(plots.convergence, curves, {"run": "conv(N) (m)"})

    def not_here(*args):
        raise AssertionError("drawn by the caller, not by the worker")

    with FigureProcess() as fp:
        monkeypatch.setattr(fpm, "draw", not_here)  # the worker's own draw is untouched
        fp.submit("recipe", recipe, {"dpi": 40})
        ((stem, files),) = fp.results(wait=True)
    monkeypatch.undo()
    here = plots.convergence(curves, {"run": "conv(N) (m)"})
    buf = io.BytesIO()
    here.savefig(buf, format="png", dpi=40)
    plt.close(here)
    assert stem == "recipe"
    assert files["png"] == buf.getvalue()


def test_the_study_sends_recipes_without_the_per_sample_responses(monkeypatch):
    import suspension as s
    from suspension.figures import plots
    from suspension.study import saving

    r = s.monte_carlo(s.ProbabilisticModel.paper(0.05), s.FrequencyAnalysis([1.0, 2.0]), 8,
                      seed=1, keep_responses=True, progress=False)
    assert r.responses is not None
    sent = []

    class Saver:
        def submit(self, recipe, stem):
            sent.append((stem, recipe))
            return True

    monkeypatch.setitem(saving._SAVERS, id("target"), Saver())
    saving.figure("target", "band", plots.frf_band, r, ["u_dd"], "title",
                  reference={"a": [r]})
    ((stem, recipe),) = sent
    assert stem == "band" and recipe.func is plots.frf_band
    light, = recipe.args[:1]
    assert light.responses is None and light.raw is None
    assert np.array_equal(light.band_high, r.band_high)
    assert recipe.keywords["reference"]["a"][0].responses is None
    assert r.responses is not None  # the caller's result is untouched


def test_a_dead_worker_leaves_nothing_undrawn():
    fp = FigureProcess()
    fp.proc.kill()
    fp.proc.wait()
    fig = _fig(1)
    fp.submit("after", fig, {"dpi": 30})  # the pipe is broken: drawn here
    out = dict(fp.results(wait=True))
    fp.close()
    plt.close(fig)
    assert out["after"]["png"].startswith(b"\x89PNG")


def test_a_figure_the_worker_cannot_draw_is_drawn_here(monkeypatch):
    fig = _fig(2)
    with FigureProcess() as fp:
        fp.submit("bad", fig, {"dpi": 30, "format_that_does_not_exist": 1})
        # the worker fails on the unknown option; so does the fallback, which says so
        try:
            fp.results(wait=True)
        except TypeError as exc:
            assert "format_that_does_not_exist" in str(exc)
        else:
            raise AssertionError("an undrawable figure was reported as drawn")
    plt.close(fig)


# Found by the attack review: a worker that stops, or a caller that ends mid-request.
def test_a_truncated_request_ends_the_worker_quietly():
    import pickle
    import subprocess
    import sys

    w = subprocess.Popen([sys.executable, "-m", "suspension.figures.process"],
                         stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    data = pickle.dumps(("x", b"0" * 100_000, {}))
    w.stdin.write(data[: len(data) // 2])  # the caller was interrupted mid-write
    w.stdin.close()
    err = w.stderr.read().decode()
    assert w.wait(timeout=60) == 0 and "Traceback" not in err, err


def test_a_stopped_worker_neither_blocks_the_caller_nor_loses_a_figure(monkeypatch):
    import os
    import signal

    import suspension.figures.process as fpm

    monkeypatch.setattr(fpm, "REPLY_TIMEOUT_S", 2.0)
    fp = FigureProcess()
    os.kill(fp.proc.pid, signal.SIGSTOP)
    try:
        fig, ax = plt.subplots()
        ax.plot(np.random.default_rng(0).normal(size=200_000))  # more than a pipe holds
        fp.submit("big", fig, {"dpi": 30})
        fp.submit("big2", fig, {"dpi": 30})  # returns: the writer thread waits, not us
        assert fp.results(wait=False) == []
        got = dict(fp.results(wait=True))  # the worker is taken for stuck: drawn here
        assert set(got) == {"big", "big2"} and got["big"]["png"].startswith(b"\x89PNG")
    finally:
        fp.close()
        plt.close("all")
    assert fp.proc.poll() is not None  # no worker left behind
