"""The study's scheduler: runs the sections of
:data:`~suspension.study.sections.SECTIONS` in their order and times them, defers
Fig. 2's until Exudyn's release is back, starts the second processes (the figures,
Exudyn's release, the compiled kernels' warm-up) and stops them, and writes the report.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from suspension.io.outputs import OutputDirectory
from suspension.model.parameters import Parameters
from suspension.solvers.transient import transient
from suspension.study.common import Section, Study, release_parameters, release_times
from suspension.study.multibody import EXUDYN_STEP_S
from suspension.study.nonlinear import bump_elements
from suspension.study.report import render_report
from suspension.study.ride import ride_analysis
from suspension.study.saving import FigureSaver
from suspension.study.sections import SECTIONS

#: The compiled kernels the study warms up from its start, in the order it needs them.
WARMED = ("ride", "nonlinear")


def run(target: OutputDirectory, n: int, seed: int, progress, log, t_start: float,
        sections: tuple[Section, ...] = SECTIONS) -> str:
    """Run ``sections`` into the open ``target`` and write its report; the reading of
    Figs. 7-8 that matches the paper's description (``results["verdict"]``).

    Each section computes, saves its figures and results, and returns its part of the
    report; the report is rendered last, in the sections' order.
    """
    ctx = Study(target, n, seed, progress, log)
    # Second processes (figures, Exudyn, the kernel's warm-up) use a second core: none
    # when the package is told to use one thread (SUSPENSION_THREADS=1).
    saver = None if _one_core() else FigureSaver(target)
    tail = {}  # the figures still being drawn when the steps are done
    try:
        ctx.results["release"] = (release_parameters(), release_times())
        ctx.results["exudyn"] = start_exudyn(*ctx.results["release"])
        ctx.results["warm"] = start_warming()
        parts, seconds = _run_sections(ctx, sections)
        if saver is not None:
            t0 = time.perf_counter()
            saver.close(wait=True)
            tail["figures not drawn yet at the end"] = time.perf_counter() - t0
    except BaseException:
        if saver is not None:
            saver.close(wait=False)
        for side in [ctx.results.get("exudyn"), *ctx.results.get("warm", {}).values()]:
            if side is not None:
                side.cancel()
        raise
    lines = [line for k in range(len(sections)) for line in parts[k]]
    timings = {s.timing: seconds[k] for k, s in enumerate(sections) if s.timing is not None}
    timings.update(tail)
    text = render_report(ctx, lines, timings, time.perf_counter() - t_start)
    target.write("report.md", lambda tmp: Path(tmp).write_text(text))
    return ctx.results["verdict"]


def _run_sections(ctx: Study, sections: tuple[Section, ...]):
    """Run every section, in order except those that wait for a second process
    (:attr:`Section.waits_for`): each of those runs after the first other section at
    whose end the reply is back (its figure then joins the others early, rather than at
    the end), or last. Each one's lines and seconds, by index."""
    parts: dict[int, list[str]] = {}
    seconds: dict[int, float] = {}

    def run_one(k: int) -> None:
        t0 = time.perf_counter()
        parts[k] = sections[k].run(ctx)
        seconds[k] = time.perf_counter() - t0

    deferred = {k for k, s in enumerate(sections) if s.waits_for is not None}
    for k in range(len(sections)):
        if k not in deferred:
            run_one(k)
            for j in sorted(deferred - parts.keys()):
                if _back(ctx, sections[j].waits_for):
                    run_one(j)
    for j in sorted(deferred - parts.keys()):
        run_one(j)
    return parts, seconds


def _back(ctx: Study, key: str) -> bool:
    """Whether the second process ``ctx.results[key]`` has replied (False when there is
    none: the section waiting for it then comes last, and computes it)."""
    call = ctx.results.get(key)
    return call is not None and call.done()


def _one_core() -> bool:
    """Whether the package is told to use one thread (``SUSPENSION_THREADS=1``)."""
    from suspension._parallel import configured_threads

    return configured_threads() == 1


def start_exudyn(rp: Parameters, t: np.ndarray):
    """Exudyn's release of Fig. 2 started in a second process
    (:class:`suspension._side_process.SideCall`), or None without Exudyn (or with one
    thread: it is then computed in this process, when Fig. 2's step comes)."""
    import importlib.util

    if _one_core() or importlib.util.find_spec("exudyn") is None:
        return None
    from suspension._side_process import SideCall
    from suspension.solvers.multibody import exudyn_transient

    return SideCall(exudyn_transient, rp, t, step_s=EXUDYN_STEP_S)


def start_warming() -> dict:
    """:func:`warm_kernels` of each kernel started in a second process (``{kind:
    SideCall}``); none without Numba, or with one thread, and none for a kernel that
    Numba's cache already holds (:func:`kernel_cached`: every run after the first)."""
    import importlib.util

    if _one_core() or importlib.util.find_spec("numba") is None:
        return {}
    from suspension._side_process import SideCall

    return {kind: SideCall(warm_kernels, kind) for kind in WARMED if not kernel_cached(kind)}


def kernel_cached(kind: str) -> bool:
    """Whether Numba's cache holds the kernel that :func:`warm_kernels` compiles for
    ``kind`` (then a second process would only load it, for nothing)."""
    from suspension._numba_cache import holds

    if kind == "ride":
        from suspension.ride.kernel import _kernel
    else:
        from suspension.nonlinear.kernel import _kernel
    return _kernel is not None and holds(_kernel)


def warm_kernels(kind: str) -> None:
    """Compile a kernel the study's later steps run, for the calls they make, or load
    it from Numba's cache: ``"ride"`` (:mod:`suspension.ride.kernel`) or
    ``"nonlinear"`` (:mod:`suspension.nonlinear.kernel`). The study runs this in second
    processes from its start: a first run (nothing cached yet) compiles them there,
    beside the Monte Carlo studies, and the step, after waiting for it
    (:func:`suspension.study.common.wait_for_warming`), loads its kernel from the cache."""
    p = Parameters.paper()
    ps = p.replace(M_s=np.full(2, p.M_s))
    if kind == "ride":
        ride_analysis(np.geomspace(0.3, 80.0, 8)).evaluate(ps)
        return
    t = np.linspace(0.0, 0.02, 11)
    static = transient(ps, t[:2], U0="static", model="nonlinear").U_static
    transient(ps, t, U0=static + 1e-3, model="nonlinear", rtol=1e-9)
    transient(ps, t, U0="static", z0=np.zeros((2, t.size, 4)), model="nonlinear",
              elements=bump_elements(), rtol=1e-8)
