"""The paper's whole computational study (Sec. 4, Figs. 2-8) as one function.

:func:`run_paper_study` writes figures (PNG and PDF), NetCDF results and
``report.md`` into a directory: a new or empty one, or one that holds only a
previous study's files (listed in its manifest, see
:class:`suspension.io.outputs.OutputDirectory`). The directory is checked before
anything is computed; each file is written atomically, so an interrupted run
keeps the files it finished, listed in the manifest as the package's.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import pickle
import time
from dataclasses import dataclass, field
from typing import Any
from pathlib import Path

import numpy as np

from suspension.figures import plots
from suspension._generated import DOF_NAMES
from suspension.analyses.contract import FrequencyAnalysis, TransientAnalysis
from suspension.solvers.frf import PAPER_LOAD
from suspension.solvers.modal import modes
from suspension.engine.montecarlo import MonteCarloResult, check_memory, monte_carlo
from suspension.io.netcdf import netcdf_writer
from suspension.io.outputs import OutputDirectory, check_free_space
from suspension.model.parameters import UNIT_OF, Parameters
from suspension.io.provenance import package_version
from suspension.uncertainty.parametric import DELTA_MAX, ProbabilisticModel, check_seed
from suspension.validate import integer
from suspension.solvers.transient import transient

CORNERS = ("dd", "di", "td", "ti")
#: The frequency grid of the FRF studies (log-spaced, Hz).
FREQS_HZ = np.geomspace(0.1, 30.0, 800)
#: The band the paper discusses, and the neighbourhood of the platform's peak.
BAND_HZ = (4.0, 20.0)
PEAK_HZ = (0.6, 1.4)
T_END_S, DT_S = 5.0, 1e-3

_FIGURES = ("fig2_multibody", "fig3_convergence", "fig4_histograms", "fig5_frf_front",
            "fig6_frf_plate", "fig7a_frf_front", "fig8a_frf_plate", "fig7b_frf_front",
            "fig8b_frf_plate", "sensitivity_bars", "sensitivity_vs_frequency",
            "ride_measures", "ride_tradeoff", "antiroll_roll_frf", "nonlinear_threshold",
            "nonparametric_frf")
_RESULTS = ("fig2_release.nc", "frf_delta_0.05.nc", "frf_high_damping_uncertainty_a.nc",
            "frf_high_damping_uncertainty_b.nc", "transient_release_delta_0.05.nc",
            "sobol_indices.nc", "ride_delta_0.05.nc", "ride_tradeoff.nc", "ride_sobol.nc",
            "antiroll_roll_frf.nc", "antiroll_modes.nc", "occupant_ride.nc",
            "nonlinear_sweep.nc", "frf_nonparametric.nc")
#: The road of the ride section, and the damper sweep of its trade-off figure.
RIDE_ROAD, RIDE_SPEED_MPS = "C", 20.0
DAMPER_SCALES = (0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0)


def front_bar_stiffness(p: Parameters) -> float:
    """The study's front anti-roll bar, N m/rad: as stiff in roll as the front springs
    themselves (``K_dd b_dd^2 + K_di b_di^2``), so that it doubles the front
    suspension's roll stiffness, a usual share for road vehicles, whose front bars
    commonly supply about half of the front roll stiffness or more."""
    return float(p.K_dd * p.b_dd**2 + p.K_di * p.b_di**2)
#: Every file the study may write, relative to its directory.
STUDY_FILES = ("report.md", *(f"figures/{f}.{ext}" for f in _FIGURES for ext in ("png", "pdf")),
               *(f"results/{r}" for r in _RESULTS))


@dataclass(frozen=True)
class StudySummary:
    """What the study found, for the command line's one-line summary."""

    out: Path
    elapsed_s: float
    matching_reading: str
    files: tuple[Path, ...]


def release_parameters() -> Parameters:
    """The paper's Fig. 2 case: Sec. 4 values with the tire damping set to zero."""
    return Parameters.paper().replace(**{f"Rn_{c}": 0.0 for c in CORNERS})


def damping_readings(delta: float = 0.05) -> dict[str, ProbabilisticModel]:
    """The two readings of the paper's Figs. 7-8 (high uncertainty on the damping).

    The text says "damping coefficients of the lower part of the suspension
    subsystems" (the tires, V9-V12) but names i = 13..16 (the suspension
    dampers). Both are run.
    """
    base = ProbabilisticModel.paper(delta)
    return {
        "V13-V16 (suspension dampers R, as the paper numbers them)":
            base.with_dispersions(**{f"R_{c}": DELTA_MAX for c in CORNERS}),
        "V9-V12 (tire damping Rn, the 'lower part' of the text)":
            base.with_dispersions(**{f"Rn_{c}": DELTA_MAX for c in CORNERS}),
    }


def _rel_band(r: MonteCarloResult, k: int, lo: float, hi: float) -> float:
    f = r.points
    sel = (f >= lo) & (f <= hi)
    return float(np.mean((r.band_high[sel, k] - r.band_low[sel, k]) / r.mean[sel, k]))


def _peak_row(r: MonteCarloResult, name: str) -> str:
    k = r.components.index(name)
    i = int(np.argmax(r.nominal[:, k]))
    j = int(np.argmax(r.mean[:, k]))
    return (f"| {plots.DOF_WORDS[name]} | {r.points[i]:.3f} | {r.nominal[i, k]:.4e} | "
            f"{r.points[j]:.3f} | {r.mean[j, k]:.4e} | [{r.band_low[j, k]:.4e}, "
            f"{r.band_high[j, k]:.4e}] |")


def run_paper_study(out: str | os.PathLike = "paper-study", n_samples: int = 1000,
                    seed: int = 1, progress: bool | None = None,
                    log=print, overwrite: bool = False) -> StudySummary:
    """Reproduce the paper's study into ``out``.

    Parameters
    ----------
    out : path
        Output directory: new, empty, or holding only a previous study's files
        (which are replaced). Checked before anything is computed.
    n_samples : int
        ``N_MS`` of every Monte Carlo study (the paper: 1000).
    seed : int
        Seed of every study (common random numbers across the studies).
    progress : bool, optional
        Progress bars (default: when stderr is a terminal).
    log : callable
        Where to report the steps (``print`` by default).
    overwrite : bool
        Write into a directory that also holds files the package did not write;
        those are never touched (one at a path the study writes is refused).

    Raises
    ------
    OutputError
        ``out`` is a file, cannot be written, or holds files the package did
        not write (without ``overwrite``).
    """
    n_samples = integer("samples", n_samples, 2)
    seed = check_seed(seed)
    # The largest study keeps every FRF response in memory: refuse it now if it cannot.
    check_memory(ProbabilisticModel.paper(0.05), FrequencyAnalysis(FREQS_HZ), n_samples,
                 keep_responses=True, keep_complex=False)
    t_start = time.perf_counter()
    target = OutputDirectory(out, STUDY_FILES, {"n_samples": n_samples, "seed": seed},
                             overwrite=overwrite)
    # Figures and reports are small; the NetCDF results hold the samples.
    check_free_space(target.path, 60_000_000 + 6 * n_samples * 18 * 8, "output directory")
    target.open()
    try:
        summary = _study(target, n_samples, seed, progress, log, t_start)
    except BaseException:
        target.abort()
        raise
    target.close()
    files = tuple(sorted(target.path / rel for rel in target.written))
    return StudySummary(out=target.path, elapsed_s=time.perf_counter() - t_start,
                        matching_reading=summary, files=files)


def _figure(target: OutputDirectory, stem: str, plot, *args, **kwargs) -> None:
    """Save ``plot(*args, **kwargs)`` as ``stem``.png and .pdf in the study directory,
    atomically: built and drawn by the study's figure process (:class:`_FigureSaver`)
    while the computation goes on, or here when there is none (or the arguments
    cannot be pickled)."""
    saver = _SAVERS.get(id(target))
    if saver is not None and saver.submit(
            functools.partial(plot, *_for_plot(args), **_for_plot(kwargs)), stem):
        return
    fig = plot(*args, **kwargs)
    try:
        for ext in ("png", "pdf"):
            target.write(f"figures/{stem}.{ext}", lambda tmp, ext=ext: fig.savefig(
                tmp, format=ext, **FIGURE_OPTIONS))
    finally:
        plots._pyplot().close(fig)


def _for_plot(value):
    """``value`` with the Monte Carlo results in it (also inside tuples, lists and
    dicts) stripped of their per-sample responses: no figure of the study draws them,
    and they are most of what would be pickled to the figure process."""
    if isinstance(value, MonteCarloResult):
        return dataclasses.replace(value, responses=None, raw=None)
    if isinstance(value, dict):
        return {k: _for_plot(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_for_plot(v) for v in value)
    return value


#: How every figure is saved.
FIGURE_OPTIONS = {"dpi": 150, "bbox_inches": "tight"}
#: The figure savers of the studies running in this process, by id of their directory.
_SAVERS: dict[int, _FigureSaver] = {}


class _FigureSaver:
    """Builds and draws the study's figures in a second process
    (:class:`suspension.figures.process.FigureProcess`: figures are a fifth of the
    study's time and need nothing computed after them) and writes each one's files,
    atomically, from this process as soon as they are drawn. A figure whose recipe
    cannot be pickled, or that the worker cannot draw, is drawn here; on an
    interruption the figures not drawn yet are abandoned with the run."""

    def __init__(self, target: OutputDirectory) -> None:
        from suspension.figures.process import FigureProcess

        self.target = target
        self.process = FigureProcess()

    def submit(self, recipe, stem: str) -> bool:
        try:
            self.process.submit(stem, recipe, FIGURE_OPTIONS)
        except (pickle.PicklingError, TypeError, AttributeError):  # drawn here instead
            return False
        self.drain(wait=False)
        return True

    def drain(self, wait: bool) -> None:
        """Write the figures that are drawn (all of them with ``wait``)."""
        for stem, files in self.process.results(wait):
            for ext, data in files.items():
                self.target.write(f"figures/{stem}.{ext}",
                                  lambda tmp, data=data: Path(tmp).write_bytes(data))

    def close(self, wait: bool = True) -> None:
        try:
            if wait:
                self.drain(wait=True)
        finally:
            self.process.close()


def _netcdf(target: OutputDirectory, ds, name: str) -> None:
    # marked with its own name and place (target=), not the temporary's it is written at
    target.write(f"results/{name}", netcdf_writer(ds, target=target.file(f"results/{name}")))


@dataclass
class _Study:
    """What the study's steps share: where they write, the settings, and the results
    a later step (or the report) needs."""

    target: OutputDirectory
    n: int
    seed: int
    progress: bool | None
    log: Any
    results: dict = field(default_factory=dict)


def _study(target: OutputDirectory, n: int, seed: int, progress, log, t_start: float) -> str:
    """The study as a table of contents: each step computes, saves its figures and
    results, and returns its part of the report; the report is rendered last."""
    ctx = _Study(target, n, seed, progress, log)
    # In the report's order, but Fig. 2's step waits for Exudyn's release (started
    # first, in a second process: it holds the GIL): it runs after the first step that
    # ends with the release back (its figure then joins the others early, rather than
    # at the end), or last.
    steps = [
        (None, _model_section),
        ("Fig. 2 (release, two engines; Exudyn in a second process, waited for)", _fig2_section),
        ("FRF studies (3 x Monte Carlo)", _frf_studies),
        ("transient study (Monte Carlo)", _transient_study),
        (None, _convergence_section),
        (None, _frf_sections),
        ("sensitivity (Sobol', 18432 runs; AD)", _sensitivity_step),
        (f"ride (Monte Carlo x {1 + len(DAMPER_SCALES)}, Sobol')", _ride_step),
        ("anti-roll bar and occupant (Monte Carlo x 5)", _bar_and_seat_section),
        ("nonlinear platform (amplitude sweeps)", _nonlinear_section),
        ("nonparametric (calibration and Monte Carlo)", _nonparametric_section),
    ]
    deferred = {k for k, (_, step) in enumerate(steps) if step is _fig2_section}
    parts: dict[int, list[str]] = {}
    seconds: dict[int, float] = {}
    tail = {}  # the figures still being drawn when the steps are done
    # Second processes (figures, Exudyn, the kernel's warm-up) use a second core: none
    # when the package is told to use one thread (SUSPENSION_THREADS=1).
    saver = None if _one_core() else _FigureSaver(target)
    if saver is not None:
        _SAVERS[id(target)] = saver
    ctx.results["release"] = (release_parameters(), _release_times())
    ctx.results["exudyn"] = _start_exudyn(*ctx.results["release"])
    ctx.results["warm"] = _start_warming()
    try:
        def run(k: int) -> None:
            t0 = time.perf_counter()
            parts[k] = steps[k][1](ctx)
            seconds[k] = time.perf_counter() - t0

        for k in range(len(steps)):
            if k not in deferred:
                run(k)
                for j in sorted(deferred - parts.keys()):
                    if _release_back(ctx):
                        run(j)
        for j in sorted(deferred - parts.keys()):
            run(j)
        if saver is not None:
            t0 = time.perf_counter()
            saver.close(wait=True)
            tail["figures not drawn yet at the end"] = time.perf_counter() - t0
    except BaseException:
        if saver is not None:
            saver.close(wait=False)
        for side in [ctx.results["exudyn"], *ctx.results["warm"].values()]:
            if side is not None:
                side.cancel()
        raise
    finally:
        _SAVERS.pop(id(target), None)
    lines = [line for k in range(len(steps)) for line in parts[k]]
    timings = {label: seconds[k] for k, (label, _) in enumerate(steps) if label is not None}
    timings.update(tail)
    text = _render_report(ctx, lines, timings, time.perf_counter() - t_start)
    target.write("report.md", lambda tmp: Path(tmp).write_text(text))
    return ctx.results["verdict"]


def _render_report(ctx: _Study, lines: list[str], timings: dict[str, float],
                   elapsed: float) -> str:
    head = ["# The paper's study, reproduced", "",
            f"suspension {package_version()}, commit {ctx.results['r5'].attrs['commit']}; "
            f"{ctx.n} Monte Carlo samples per study, seed {ctx.seed}, sampler mc; "
            f"run time {elapsed:.1f} s.", "",
            "| step | seconds |", "|---|---|",
            *[f"| {k} | {v:.2f} |" for k, v in timings.items()], "",
            "Files: `figures/` (PNG and PDF), `results/` (NetCDF, statistics per frequency "
            "or time and DOF, sampled parameters, conv(N)).", ""]
    return "\n".join(head + lines) + "\n"


def _model_section(ctx: _Study) -> list[str]:
    """The deterministic model's modes (paper's Sec. 4 values)."""
    lines: list[str] = []
    p = Parameters.paper()
    m = modes(p)
    lines += ["## The deterministic model (paper's Sec. 4 values)", "",
              "| mode | undamped (Hz) | what moves | damped (Hz) | damping ratio |",
              "|---|---|---|---|---|"]
    for j in range(7):
        lines.append(f"| {j + 1} | {m.freqs_hz[j]:.4f} | {m.labels[j]} | "
                     f"{m.mode_damped_freqs_hz[j]:.4f} | {m.mode_damping_ratios[j]:.3f} |")
    lines += ["", "Damped modes are paired with the undamped ones by shape (modal assurance "
              f"criterion >= {m.mode_mac.min():.3f}).", ""]
    return lines


def _release_back(ctx: _Study) -> bool:
    """Whether Exudyn's release for Fig. 2 is back from its second process (False
    when there is none: Fig. 2's step then comes last, and computes it)."""
    call = ctx.results.get("exudyn")
    return call is not None and call.done()


def _release_times() -> np.ndarray:
    return np.linspace(0.0, T_END_S, int(round(T_END_S / DT_S)) + 1)


#: Exudyn's step for Fig. 2, s (its implicit trapezoidal solver; divides DT_S).
EXUDYN_STEP_S = 2e-4


def _start_exudyn(rp: Parameters, t: np.ndarray):
    """Exudyn's release of Fig. 2 started in a second process
    (:class:`suspension._side_process.SideCall`), or None without Exudyn (or with one
    thread: it is then computed in this process, when Fig. 2's step comes)."""
    import importlib.util

    if _one_core() or importlib.util.find_spec("exudyn") is None:
        return None
    from suspension.solvers.multibody import exudyn_transient
    from suspension._side_process import SideCall

    return SideCall(exudyn_transient, rp, t, step_s=EXUDYN_STEP_S)


def _one_core() -> bool:
    """Whether the package is told to use one thread (``SUSPENSION_THREADS=1``)."""
    from suspension._parallel import configured_threads

    return configured_threads() == 1


def _start_warming() -> dict:
    """:func:`_warm_kernels` of each kernel started in a second process (``{kind:
    SideCall}``); none without Numba, or with one thread, and none for a kernel that
    Numba's cache already holds (:func:`_kernel_cached`: every run after the first)."""
    import importlib.util

    if _one_core() or importlib.util.find_spec("numba") is None:
        return {}
    from suspension._side_process import SideCall

    return {kind: SideCall(_warm_kernels, kind) for kind in WARMED if not _kernel_cached(kind)}


def _kernel_cached(kind: str) -> bool:
    """Whether Numba's cache holds the kernel that :func:`_warm_kernels` compiles for
    ``kind`` (then a second process would only load it, for nothing)."""
    from suspension._numba_cache import holds

    if kind == "ride":
        from suspension.ride.kernel import _kernel
    else:
        from suspension.nonlinear.kernel import _kernel
    return _kernel is not None and holds(_kernel)


#: The compiled kernels the study warms up from its start, in the order it needs them.
WARMED = ("ride", "nonlinear")


def _warm_kernels(kind: str) -> None:
    """Compile a kernel the study's later steps run, for the calls they make, or load
    it from Numba's cache: ``"ride"`` (:mod:`suspension.ride_kernel`) or
    ``"nonlinear"`` (:mod:`suspension.nonlinear_kernel`). The study runs this in second
    processes from its start: a first run (nothing cached yet) compiles them there,
    beside the Monte Carlo studies, and the step, after waiting for it
    (:func:`_wait_for_warming`), loads its kernel from the cache."""
    p = Parameters.paper()
    ps = p.replace(M_s=np.full(2, p.M_s))
    if kind == "ride":
        _ride_analysis(np.geomspace(0.3, 80.0, 8)).evaluate(ps)
        return
    t = np.linspace(0.0, 0.02, 11)
    static = transient(ps, t[:2], U0="static", model="nonlinear").U_static
    transient(ps, t, U0=static + 1e-3, model="nonlinear", rtol=1e-9)
    transient(ps, t, U0="static", z0=np.zeros((2, t.size, 4)), model="nonlinear",
              elements=_bump_elements(), rtol=1e-8)


def _ride_analysis(freqs_hz: np.ndarray):
    """The ride section's drive (road, speed, rattle space) on the grid ``freqs_hz``."""
    from suspension.ride.measures import RideAnalysis

    return RideAnalysis(RIDE_ROAD, RIDE_SPEED_MPS, freqs_hz=freqs_hz, rattle_space_m=0.08)


def _bump_elements():
    """The nonlinear section's road bumps: tire lift-off and bump stops 6 cm from static."""
    from suspension.nonlinear import NonlinearElements

    return NonlinearElements(tire_lift_off=True, bump_clearance_m=0.06,
                             stop_stiffness_N_per_m=2e5, stop_cubic_N_per_m3=5e7)


def _wait_for_warming(ctx: _Study, kind: str) -> None:
    """Wait for :func:`_warm_kernels`' process of ``kind``; whatever became of it (lost,
    failed, a cache that cannot be written), the study's own calls compile what they
    need."""
    call = ctx.results.get("warm", {}).pop(kind, None)
    if call is not None:
        try:
            call.result(timeout=600.0)
        except Exception:  # not needed for the results: only for the time they take
            pass
        except BaseException:  # interrupted while waiting: the process goes too
            call.cancel()
            raise


def _exudyn_release(ctx: _Study, rp: Parameters, t: np.ndarray):
    """Exudyn's ``U`` of Fig. 2 (from the second process; computed here if that
    process was lost), or None without Exudyn."""
    from suspension._side_process import SideCallLost

    call = ctx.results.get("exudyn")
    if call is not None:
        try:
            return call.result(timeout=600.0).U
        except (SideCallLost, ImportError):  # computed here instead (or skipped)
            pass
    try:
        from suspension.solvers.multibody import exudyn_transient

        return exudyn_transient(rp, t, step_s=EXUDYN_STEP_S).U
    except ImportError:
        return None


def _fig2_section(ctx: _Study) -> list[str]:
    """Fig. 2: the release against the Exudyn multibody model."""
    lines: list[str] = []
    target = ctx.target
    rp, t = ctx.results["release"]
    ours = transient(rp, t)
    theirs = _exudyn_release(ctx, rp, t)
    lines += ["## Fig. 2: release from U(0) = 0 against an independent multibody model", ""]
    if theirs is not None:
        _figure(target, "fig2_multibody", plots.transient_comparison, t, ours.U, theirs)
        peak = np.abs(ours.U).max(axis=0)
        diff = np.abs(ours.U - theirs).max(axis=0)
        lines += ["Tire damping zero, 5 s, output every 1 ms. The multibody model (Exudyn: "
                  "rigid plate with finite rotations, springs along their lines of action) "
                  "knows nothing of Eqs. 2-7.", "",
                  "| DOF | peak of this model | max difference | % of peak |", "|---|---|---|---|"]
        for k, name in enumerate(DOF_NAMES):
            pct = f"{100 * diff[k] / peak[k]:.3f}" if peak[k] > 1e-9 else "(does not move)"
            lines.append(f"| {plots.DOF_WORDS[name]} | {peak[k]:.4e} {plots.DOF_UNITS[name]} | "
                         f"{diff[k]:.3e} | {pct} |")
        lines += ["", "![Fig. 2](figures/fig2_multibody.png)", ""]
        _netcdf(target, _release_dataset(t, ours.U, theirs), "fig2_release.nc")
    else:
        lines += ["Exudyn is not installed (`pip install 'suspension[multibody]'`); "
                  "Fig. 2 was skipped.", ""]
    return lines


def _frf_studies(ctx: _Study) -> list[str]:
    """The three FRF Monte Carlo studies of Figs. 5-8 (results only)."""
    target, n, seed, progress, log = ctx.target, ctx.n, ctx.seed, ctx.progress, ctx.log
    freq = FrequencyAnalysis(FREQS_HZ, load=dict(PAPER_LOAD))
    base = ProbabilisticModel.paper(0.05)
    log(f"FRF study, delta = 0.05, {n} samples")
    # The magnitudes are kept for the exact bands; no figure or file uses the complex H.
    r5 = monte_carlo(base, freq, n, seed, keep_responses=True, keep_complex=False,
                     progress=progress)
    _netcdf(target, r5.to_xarray(responses=False), "frf_delta_0.05.nc")
    readings = damping_readings(0.05)
    high = {}
    for k, (label, model) in enumerate(readings.items()):
        log(f"FRF study, {label}, {n} samples")
        high[label] = monte_carlo(model, freq, n, seed, keep_responses=True,
                                  keep_complex=False, progress=progress)
        _netcdf(target, high[label].to_xarray(responses=False),
                f"frf_high_damping_uncertainty_{'ab'[k]}.nc")
    ctx.results.update(r5=r5, high=high, base=base)
    return []


def _transient_study(ctx: _Study) -> list[str]:
    """The transient release study of Fig. 3 (results only)."""
    target, n, seed, progress, log = ctx.target, ctx.n, ctx.seed, ctx.progress, ctx.log
    base = ctx.results["base"]
    rp, t = ctx.results["release"]
    release_model = ProbabilisticModel(
        rp, {v: 0.05 for v in base.variables if not v.startswith("Rn")})
    log(f"transient release study, delta = 0.05, {n} samples")
    rt = monte_carlo(release_model, TransientAnalysis(t), n, seed, progress=progress)
    _netcdf(target, rt.to_xarray(), "transient_release_delta_0.05.nc")
    ctx.results["rt"] = rt
    return []


def _convergence_section(ctx: _Study) -> list[str]:
    """Figs. 3-4: conv(N) of Eq. (12) and the sampled parameters."""
    target, n = ctx.target, ctx.n
    r5, rt, base = (ctx.results[k] for k in ("r5", "rt", "base"))
    lines: list[str] = []
    _figure(target, "fig3_convergence", plots.convergence,
            {"transient release, delta = 0.05": rt.conv, "FRF, delta = 0.05": r5.conv},
            {"transient release, delta = 0.05": "conv(N) (m s^0.5)",
             "FRF, delta = 0.05": "conv(N) (m Hz^0.5 / N)"})
    _figure(target, "fig4_histograms", plots.parameter_histograms, r5.samples, r5.variables,
            base, ["K_dd", "Kn_dd", "Rn_dd", "R_dd"])

    def settle(conv):
        half = conv[conv.size // 2:]
        return 100 * (half.max() - half.min()) / conv[-1]

    lines += ["## Fig. 3: convergence of the Monte Carlo method (Eq. 12)", "",
              "| study | conv(N_MS) | conv(N_MS/2) | spread over the second half |",
              "|---|---|---|---|",
              f"| transient release, [0, 5] s | {rt.conv[-1]:.6e} | {rt.conv[n // 2 - 1]:.6e} | "
              f"{settle(rt.conv):.3f} % |",
              f"| FRF, 0.1-30 Hz | {r5.conv[-1]:.6e} | {r5.conv[n // 2 - 1]:.6e} | "
              f"{settle(r5.conv):.3f} % |", "",
              "![Fig. 3](figures/fig3_convergence.png)", "",
              "## Fig. 4: sampled parameters against the maximum-entropy density (Eq. 10)", "",
              "![Fig. 4](figures/fig4_histograms.png)", ""]
    return lines


def _frf_sections(ctx: _Study) -> list[str]:
    """Figs. 5-8: the FRF bands and the two readings of Figs. 7-8."""
    target, n = ctx.target, ctx.n
    r5, high = ctx.results["r5"], ctx.results["high"]
    lines: list[str] = []
    # one scale for Figs. 5-8, so that 7-8 read against 5-6, whose band they show too
    ylim = plots.frf_limits([r5, *high.values()])
    _figure(target, "fig5_frf_front", plots.frf_band, r5, ["u_dd", "u_di"],
            "Fig. 5: front wheels, delta = 0.05, unit forces on the right front and right "
            "rear masses", ylim=ylim)
    _figure(target, "fig6_frf_plate", plots.frf_band, r5, ["u_ss"],
            "Fig. 6: plate heave, delta = 0.05", ylim=ylim)
    same = dict(reference=r5, reference_label="delta = 0.05 (Figs. 5-6)", ylim=ylim)
    for k, (label, r) in enumerate(high.items()):
        tag = "ab"[k]
        _figure(target, f"fig7{tag}_frf_front", plots.frf_band, r, ["u_dd"],
                f"Fig. 7{tag}: right front wheel, delta = 1/sqrt(3) on {label}", **same)
        _figure(target, f"fig8{tag}_frf_plate", plots.frf_band, r, ["u_ss"],
                f"Fig. 8{tag}: plate heave, delta = 1/sqrt(3) on {label}", **same)

    lines += ["## Figs. 5-6: FRFs, delta = 0.05 on all 16 variables", "",
              "Unit forces on the right front and right rear masses (the paper's load case); "
              f"{n} samples; the band is the central 95 % of the samples (exact percentiles).", "",
              "| DOF | nominal peak (Hz) | nominal peak \\|H\\| (m/N) | mean peak (Hz) | mean peak \\|H\\| "
              "(m/N) | 95 % band at the mean peak |", "|---|---|---|---|---|---|"]
    lines += [_peak_row(r5, name) for name in ("u_dd", "u_di", "u_ss")]
    lines += ["", "![Fig. 5](figures/fig5_frf_front.png)", "",
              "![Fig. 6](figures/fig6_frf_plate.png)", "",
              "## Figs. 7-8: delta = 1/sqrt(3) on the damping, two readings", "",
              "The paper's text asks for the maximum uncertainty on the damping of the *lower "
              "part* of the suspension subsystems (the tires, V9-V12) but numbers the variables "
              "i = 13..16 (the suspension dampers). Both were run with the other variables at "
              "delta = 0.05. Relative band width = (97.5th - 2.5th percentile) / mean, averaged "
              "over the frequencies of each range:", "",
              "| study | u_dd, 4-20 Hz | u_ss, 4-20 Hz | u_ss near its peak (0.6-1.4 Hz) |",
              "|---|---|---|---|"]
    widths = {}
    for label, r in [("delta = 0.05 (Figs. 5-6)", r5), *high.items()]:
        w = (_rel_band(r, 0, *BAND_HZ), _rel_band(r, 4, *BAND_HZ), _rel_band(r, 4, *PEAK_HZ))
        widths[label] = w
        lines.append(f"| {label} | {w[0]:.3f} | {w[1]:.3f} | {w[2]:.3f} |")
    w0 = widths["delta = 0.05 (Figs. 5-6)"]
    verdicts = {}
    for label in high:
        w = widths[label]
        growth_band = min(w[0] / w0[0], w[1] / w0[1])
        growth_peak = w[2] / w0[2]
        # The paper: the band "increases dramatically in [4, 20] Hz", yet "near the peak
        # response of the platform, there is no sensible influence".
        verdicts[label] = (growth_band, growth_peak, growth_band >= 2.0 and growth_peak < 1.25)
    lines += [""]
    for label, (gb, gp, ok) in verdicts.items():
        lines.append(f"- {label}: the 4-20 Hz band widens at least {gb:.1f}x, the band at the "
                     f"platform's peak {gp:.2f}x; {'matches' if ok else 'does not match'} the "
                     "paper's description.")
    matching = [label for label, v in verdicts.items() if v[2]]
    verdict = matching[0] if len(matching) == 1 else ("both" if matching else "neither")
    lines += ["", f"**Reading that matches the paper's description: {verdict}.**", ""]
    for k, label in enumerate(high):
        tag = "ab"[k]
        lines += [f"![Fig. 7{tag}](figures/fig7{tag}_frf_front.png)", "",
                  f"![Fig. 8{tag}](figures/fig8{tag}_frf_plate.png)", ""]
    for k, r in enumerate(high.values()):
        lines += [f"Peaks, reading {'ab'[k]}:", "",
                  "| DOF | nominal peak (Hz) | nominal peak \\|H\\| (m/N) | mean peak (Hz) | mean "
                  "peak \\|H\\| (m/N) | 95 % band at the mean peak |", "|---|---|---|---|---|---|",
                  _peak_row(r, "u_dd"), _peak_row(r, "u_ss"), ""]
    ctx.results["verdict"] = verdict
    return lines


def _sensitivity_step(ctx: _Study) -> list[str]:
    ctx.log("sensitivity: Sobol' indices (N = 1024) and AD elasticities")
    return _sensitivity_section(ctx.target, ctx.seed, progress=ctx.progress)


def _ride_step(ctx: _Study) -> list[str]:
    _wait_for_warming(ctx, "ride")
    ctx.log(f"ride: comfort, road holding and travel on an ISO 8608 road, {ctx.n} samples "
            "per design")
    return _ride_section(ctx.target, ctx.n, ctx.seed, ctx.progress)


#: Quantities of the sensitivity section.
SENSITIVITY_QUANTITIES = ("peak:u_dd", "rms:u_dd", "peak:u_ss", "rms:u_ss", "frequency:1",
                          "peak_frequency:u_ss")


def _sensitivity_section(target: OutputDirectory, seed: int,
                         n_base: int = 1024, progress: bool | None = False) -> list[str]:
    """Which parameters are "risky": the paper's open question (its Sec. 5)."""
    from suspension.sensitivity.local import local_sensitivity
    from suspension.sensitivity.quantities import Quantities
    from suspension.sensitivity.sobol import sobol_indices

    model = ProbabilisticModel.paper(0.05)
    q = Quantities([*SENSITIVITY_QUANTITIES, "frf:u_dd", "frf:u_ss"],
                   freqs_hz=np.geomspace(0.1, 30.0, 400), band_hz=BAND_HZ)
    r = sobol_indices(model, q, n_base=n_base, seed=seed, bootstrap=200, progress=progress)

    _netcdf(target, r.to_xarray(), "sobol_indices.nc")
    _figure(target, "sensitivity_bars", plots.sobol_bars, r, SENSITIVITY_QUANTITIES)
    _figure(target, "sensitivity_vs_frequency", plots.sobol_vs_frequency, r,
            ["frf:u_dd", "frf:u_ss"])
    loc = local_sensitivity(Parameters.paper(), ["peak:u_dd", "peak:u_ss", "frequency:1",
                                                 "peak_frequency:u_ss"])
    lines = ["## Which parameters are risky? Sensitivity analysis (beyond the paper)", "",
             "The paper ends by asking which physical parameters are risky for the platform's "
             f"dynamics. Sobol' indices of the 16 variables at delta = 0.05 (base N = {n_base}, "
             f"{n_base * 18} model runs, Saltelli design with the Gamma laws; +- the 95 % "
             "bootstrap interval); S1 is the share of the variance a variable explains alone, "
             "ST with all its interactions.", ""]
    for name in SENSITIVITY_QUANTITIES:
        rows = r.ranking(name)[:4]
        lines += [f"**{name}**" + (f" ({BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz)" if name.startswith("rms") else ""),
                  "", "| rank | variable | S1 | ST |", "|---|---|---|---|"]
        lines += [f"| {k + 1} | {v} ({plots.parameter_words(v)}) | {s1:.3f} +- {c1:.3f} | "
                  f"{st:.3f} +- {ct:.3f} |" for k, (v, s1, c1, st, ct) in enumerate(rows)]
        lines.append("")
    lines += ["![sensitivity](figures/sensitivity_bars.png)", "",
              "![sensitivity against frequency](figures/sensitivity_vs_frequency.png)", "",
              "Local elasticities (p/y) dy/dp at the nominal platform, by CasADi's automatic "
              "differentiation (all 38 parameters, masses and geometry included), three largest:",
              "", "| quantity | value | largest elasticities |", "|---|---|---|"]
    for k, name in enumerate(loc.quantities):
        top = ", ".join(f"{p} {e:+.3f}" for p, e in loc.ranking(name)[:3])
        lines.append(f"| {name} | {loc.values[k]:.4g} | {top} |")
    # The plain-language answer, from the numbers above.
    def leader(name):
        v, s1, _, st, _ = r.ranking(name)[0]
        return v, st
    v1, st1 = leader("peak:u_dd")
    v2, st2 = leader("rms:u_dd")
    v3, st3 = leader("peak:u_ss")
    v4, st4 = leader("rms:u_ss")
    def share(name, pick):
        ix = r.indices[name]
        return float(sum(ix.ST[j] for j, v in enumerate(r.variables) if pick(v)) / ix.ST.sum())

    left = lambda v: v.endswith(("_di", "_ti"))  # noqa: E731
    damping = lambda v: v.startswith(("R_", "Rn_"))  # noqa: E731
    lines += ["", "**Answer.** With the same 5 % dispersion on every spring and damper, the "
              "risky parameters depend on what one watches. The loaded wheel's peak response is "
              f"governed by the {plots.parameter_words(v1)} ({v1}, ST = {st1:.2f}); in the "
              f"{BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz band by the {plots.parameter_words(v2)} ({v2}, "
              f"ST = {st2:.2f}). The platform's peak is led by {v3} (ST = {st3:.2f}) and its "
              f"{BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz response by {v4} (ST = {st4:.2f}). "
              f"Damping variables carry {100 * share('rms:u_dd', damping):.0f} % (wheel) and "
              f"{100 * share('rms:u_ss', damping):.0f} % (platform) of the total indices in that "
              f"band, but only {100 * share('peak:u_dd', damping):.0f} % and "
              f"{100 * share('peak:u_ss', damping):.0f} % at the peaks: the damping is risky "
              "between the body and wheel-hop resonances, the stiffnesses at the peaks. "
              "The unloaded left side carries "
              f"{100 * share('peak:u_dd', left):.0f} % of the loaded wheel's peak and "
              f"{100 * share('rms:u_dd', left):.0f} % of its band response.", ""]
    return lines


def _ride_section(target: OutputDirectory, n: int, seed: int, progress) -> list[str]:
    """The three ride measures under the paper's dispersions, their Sobol' indices,
    and the comfort / road-holding trade-off over a sweep of the damper rates."""
    import xarray as xr

    from suspension.ride.comfort import reaction
    from suspension.sensitivity.sobol import sobol_indices

    ride = _ride_analysis(np.geomspace(0.3, 80.0, 400))
    base = ProbabilisticModel.paper(0.05)
    r = monte_carlo(base, ride, n, seed, keep_responses=True, progress=progress)
    _netcdf(target, r.to_xarray(), "ride_delta_0.05.nc")
    nominal = dict(zip(r.components, r.nominal[0]))
    _figure(target, "ride_measures", plots.ride_measures, ride, nominal, r)
    lines = ["## Ride: comfort, road holding and suspension travel (beyond the paper)", "",
             f"The platform driving at {RIDE_SPEED_MPS:g} m/s over an ISO 8608 class "
             f"{RIDE_ROAD} road (left and right tracks independent, the rear wheels on the "
             "front wheels' track one wheelbase later), stationary and spectral, with the "
             f"paper's dispersions (delta = 0.05 on V1-V16, {n} samples). a_w is the ISO "
             "2631-1 Wk-weighted RMS acceleration at the plate's CG; the tire load is the RMS "
             "dynamic load over the static one, with the Gaussian probability that the tire "
             "leaves the road; travel is the RMS strut deflection, with the probability of "
             "exceeding 80 mm.", "",
             "| measure | nominal | mean | std | 95 % band | unit |", "|---|---|---|---|---|---|"]
    for k, name in enumerate(r.components):
        lines.append(f"| {name} | {r.nominal[0, k]:.4g} | {r.mean[0, k]:.4g} | "
                     f"{r.std[0, k]:.3g} | [{r.band_low[0, k]:.4g}, {r.band_high[0, k]:.4g}] | "
                     f"{r.units[k]} |")
    a_w = np.asarray(r.responses[:, 0, 0])
    lines += ["", f"The nominal a_w is {nominal['a_w']:.3f} m/s^2 ({reaction(nominal['a_w'])}); "
              f"{100 * np.mean(a_w >= 0.315):.1f} % of the sampled platforms exceed 0.315 m/s^2.",
              "", "![ride measures](figures/ride_measures.png)", ""]
    which = ["a_w", "tire_load_td", "travel_dd"]
    sob = sobol_indices(base, ride, n_base=256, seed=seed, bootstrap=100)
    ds = sob.to_xarray().assign_attrs(
        title=f"Sobol' indices of the ride measures, N = {sob.n_base}",
        road_class=RIDE_ROAD, speed_mps=RIDE_SPEED_MPS)
    _netcdf(target, ds, "ride_sobol.nc")
    lines += ["Sobol' indices of the ride measures (base N = 256, 4608 runs), three largest "
              "total indices:", "", "| measure | largest ST |", "|---|---|"]
    for name in which:
        rows = sob.ranking(name)[:3]
        lines.append(f"| {name} | " + ", ".join(f"{v} {st:.2f}" for v, _, _, st, _ in rows)
                     + " |")
    # The trade-off: every suspension damper scaled together, same dispersions.
    mean_p = Parameters.paper()
    sweep = {"scale": [], "R_Ns_per_m": []}
    stats = {name: {"mean": [], "low": [], "high": [], "nominal": []} for name in which}
    for scale in DAMPER_SCALES:
        m = ProbabilisticModel(mean_p.replace(**{f"R_{c}": scale * getattr(mean_p, f"R_{c}")
                                                 for c in CORNERS}), base.dispersions)
        rs = monte_carlo(m, ride, n, seed, keep_responses=True, progress=progress)
        sweep["scale"].append(scale)
        sweep["R_Ns_per_m"].append(scale * mean_p.R_dd)
        for name in which:
            k = rs.components.index(name)
            for key, arr in (("mean", rs.mean), ("low", rs.band_low), ("high", rs.band_high),
                             ("nominal", rs.nominal)):
                stats[name][key].append(float(arr[0, k]))
    words = {"mean": "sample mean", "low": "lower bound of the central 95 % band",
             "high": "upper bound of the central 95 % band", "nominal": "value of the mean model"}
    data = {key: (("measure", "design"), np.array([stats[name][key] for name in which]),
                  {"long_name": f"{words[key]} of the ride measure"})
            for key in ("mean", "low", "high", "nominal")}
    units = [rs.units[rs.components.index(name)] for name in which]
    _netcdf(target, xr.Dataset(
        {**data, "R_Ns_per_m": (("design",), np.array(sweep["R_Ns_per_m"]),
                                {"long_name": "damping coefficient of every suspension damper",
                                 "units": "N s/m"})},
        coords={"design": ("design", np.array(sweep["scale"]),
                           {"long_name": "damper scale factor on the paper's dampers",
                            "units": "1"}),
                "measure": list(which), "component_units": ("measure", units)},
        attrs={"title": "ride comfort against road holding: a damper sweep",
               "road_class": RIDE_ROAD, "speed_mps": RIDE_SPEED_MPS,
               "samples_per_design": n, "seed": seed}),
            "ride_tradeoff.nc")
    _figure(target, "ride_tradeoff", plots.ride_tradeoff, sweep, stats)
    aw, tl = stats["a_w"], stats["tire_load_td"]
    best_comfort = int(np.argmin(aw["high"]))
    best_holding = int(np.argmin(tl["high"]))
    lines += ["", "**The classic trade-off, with its uncertainty.** All four suspension dampers "
              f"scaled together from {DAMPER_SCALES[0]:g}x to {DAMPER_SCALES[-1]:g}x the "
              f"paper's {mean_p.R_dd:g} N s/m, each design with the paper's dispersions "
              f"({n} samples): at the 97.5th percentile, comfort is best at "
              f"{DAMPER_SCALES[best_comfort]:g}x (a_w {aw['high'][best_comfort]:.3f} m/s^2) and "
              f"the rear road holding at {DAMPER_SCALES[best_holding]:g}x (dynamic/static "
              f"{tl['high'][best_holding]:.3f}); the paper's dampers give "
              f"{aw['high'][DAMPER_SCALES.index(1.0)]:.3f} m/s^2 and "
              f"{tl['high'][DAMPER_SCALES.index(1.0)]:.3f}.", "",
              "| damper scale | R (N s/m) | a_w mean [95 % band] | rear tire load mean "
              "[95 % band] | front travel mean (mm) |", "|---|---|---|---|---|"]
    for j, scale in enumerate(DAMPER_SCALES):
        tr = stats["travel_dd"]
        lines.append(f"| {scale:g} | {sweep['R_Ns_per_m'][j]:.0f} | {aw['mean'][j]:.3f} "
                     f"[{aw['low'][j]:.3f}, {aw['high'][j]:.3f}] | {tl['mean'][j]:.3f} "
                     f"[{tl['low'][j]:.3f}, {tl['high'][j]:.3f}] | {1000 * tr['mean'][j]:.1f} |")
    lines += ["", "![comfort against road holding](figures/ride_tradeoff.png)", ""]
    return lines


def _bar_and_seat_section(ctx: _Study) -> list[str]:
    """A front anti-roll bar (roll frequency and roll response under the paper's
    dispersions, with and without it) and a seated occupant (a_w at the occupant and
    at the CG, the same drive as the ride section)."""
    from suspension.analyses.contract import ModalAnalysis
    from suspension.ride.comfort import reaction
    from suspension.model.parameters import TYPICAL_SEAT
    from suspension.ride.measures import RideAnalysis

    target, n, seed, progress, log = ctx.target, ctx.n, ctx.seed, ctx.progress, ctx.log
    base = ctx.results["base"]
    p0 = Parameters.paper()
    k_bar = front_bar_stiffness(p0)
    designs = {"no bar (the paper's)": p0, f"front bar {k_bar:.3g} N m/rad": p0.replace(K_arb_d=k_bar)}
    freq = FrequencyAnalysis(FREQS_HZ, load=dict(PAPER_LOAD))
    frfs, modal = {}, {}
    for label, p in designs.items():
        model = ProbabilisticModel(p, base.dispersions)
        log(f"anti-roll bar: {label}, {n} samples")
        frfs[label] = monte_carlo(model, freq, n, seed, progress=progress)
        modal[label] = monte_carlo(model, ModalAnalysis(), n, seed, keep_responses=True,
                                   progress=progress)
    _figure(target, "antiroll_roll_frf", plots.band_overlay, frfs, "phi_xx",
            "Plate roll under the paper's load (right side), delta = 0.05: with and "
            "without a front anti-roll bar")
    import xarray as xr

    labels = list(designs)
    k_phi = frfs[labels[0]].components.index("phi_xx")
    meta = frfs[labels[0]].variable_attrs()
    unit = frfs[labels[0]].units[k_phi]
    ds = xr.Dataset({key: (("design", "frequency"),
                           np.array([getattr(frfs[lab], key)[:, k_phi] for lab in labels]),
                           {"long_name": meta[key]["long_name"].replace("|H|", "|H| of the "
                                                                           "plate roll"),
                            "units": unit})
                     for key in ("mean", "band_low", "band_high", "nominal")},
                    coords={"frequency": FREQS_HZ, "design": ("design", labels,
                                                              {"long_name": "platform design"})},
                    attrs={"title": "plate roll FRF with and without a front anti-roll bar",
                           "K_arb_d_Nm_per_rad": k_bar, "dof": "phi_xx", "seed": seed,
                           "n_samples": n})
    _netcdf(target, ds, "antiroll_roll_frf.nc")
    ms = {lab: modes(p) for lab, p in designs.items()}
    roll_mode = {lab: list(m.labels).index("plate roll") for lab, m in ms.items()}
    _netcdf(target, xr.Dataset(
        {"freqs_hz": (("design", "sample", "mode"),
                      np.array([np.asarray(modal[lab].responses[:, 0, :]) for lab in labels]),
                      {"long_name": "undamped natural frequency of each sample", "units": "Hz"})},
        coords={"mode": ("mode", np.arange(1, 8), {"long_name": "mode number, by increasing "
                                                                "natural frequency"}),
                "design": ("design", labels, {"long_name": "platform design"}),
                "sample": np.arange(n)},
        attrs={"title": "natural frequencies with and without a front anti-roll bar",
               "seed": seed, "n_samples": n}), "antiroll_modes.nc")
    lines = ["## Anti-roll bar and seated occupant (beyond the paper)", "",
             f"**A front anti-roll bar.** The paper's platform has none. The bar here has "
             f"K_arb_d = {k_bar:.4g} N m/rad, as stiff in roll as the front springs themselves "
             "(K_dd b_dd^2 + K_di b_di^2), so it doubles the front suspension's roll stiffness: "
             "a usual share for road vehicles, whose front bars commonly supply half of the "
             "front roll stiffness or more. It acts on the plate's roll relative to the front "
             "axle's, (u_di - u_dd) / (b_dd + b_di), and leaves heave and pitch alone. The same "
             f"dispersions as the paper's first study (delta = 0.05 on V1-V16, {n} samples):", "",
             "| design | static roll under 1 kN m (mrad) | roll frequency, nominal (Hz) | "
             "mean [95 % band] (Hz) | peak roll response nominal (rad/N) | at the peak: mean "
             "[95 % band] (rad/N) |", "|---|---|---|---|---|---|"]
    from suspension.solvers.statics import equilibrium

    static_roll = {}
    for lab in labels:
        j = roll_mode[lab]
        rm = modal[lab]
        r = frfs[lab]
        i = int(np.argmax(r.mean[:, k_phi]))
        p = designs[lab]
        static_roll[lab] = float(equilibrium(p, loads={"M_xx": 1e3}).U[5] - equilibrium(p).U[5])
        lines.append(f"| {lab} | {1e3 * static_roll[lab]:.4f} | {ms[lab].freqs_hz[j]:.4f} | "
                     f"{rm.mean[0, j]:.4f} [{rm.band_low[0, j]:.4f}, {rm.band_high[0, j]:.4f}] | "
                     f"{r.nominal[:, k_phi].max():.4e} | {r.mean[i, k_phi]:.4e} "
                     f"[{r.band_low[i, k_phi]:.4e}, {r.band_high[i, k_phi]:.4e}] |")
    f0, f1 = (ms[lab].freqs_hz[roll_mode[lab]] for lab in labels)
    s0, s1 = (static_roll[lab] for lab in labels)
    peak0, peak1 = (frfs[lab].nominal[:, k_phi].max() for lab in labels)
    lines += ["", f"The roll frequency is the third natural frequency (the plate's roll at the "
              f"nominal, {100 * (f1 / f0 - 1):.0f} % higher with the bar). Against a roll moment "
              f"on the body the bar cuts the static roll angle by {100 * (1 - s1 / s0):.0f} %; "
              "but the paper's load pushes the right-hand *wheels*, and a stiffer roll link "
              f"between axle and body passes more of that to the body: the roll peak under it "
              f"is {100 * (peak1 / peak0 - 1):+.0f} % with the bar. Both follow from the same "
              "element; the static roll stiffness checks against the closed form (springs and "
              "bar in parallel, in series with the tires) in `tests/test_variants.py`.", "",
              "![roll with and without a front bar](figures/antiroll_roll_frf.png)", ""]
    # The seated occupant: the ride section's drive, a_w at the occupant and at the CG.
    grid = np.geomspace(0.3, 80.0, 400)
    ride = RideAnalysis(RIDE_ROAD, RIDE_SPEED_MPS, freqs_hz=grid, floor=True)
    seated = ProbabilisticModel(p0.with_seat(), base.dispersions)
    log(f"seated occupant: ride, {n} samples")
    r = monte_carlo(seated, ride, n, seed, progress=progress)
    _netcdf(target, r.to_xarray(), "occupant_ride.nc")
    seat = seated.mean
    ka, kf = r.components.index("a_w"), r.components.index("a_w_floor")
    f_seat = np.sqrt(TYPICAL_SEAT["K_seat"] / TYPICAL_SEAT["M_seat"]) / (2 * np.pi)
    zeta = TYPICAL_SEAT["R_seat"] / (2 * np.sqrt(TYPICAL_SEAT["K_seat"] * TYPICAL_SEAT["M_seat"]))
    lines += [f"**A seated occupant.** The model variant `platform+seat` (an eighth DOF, "
              f"`u_seat`): a typical suspended driver's seat, {seat.M_seat:g} kg on "
              f"{seat.K_seat:.5g} N/m and {seat.R_seat:.4g} N s/m ({f_seat:.2f} Hz, damping ratio "
              f"{zeta:.2f}), mounted at ({seat.x_seat:g}, {seat.y_seat:g}) m from the CG; the "
              f"ride section's drive (class {RIDE_ROAD}, {RIDE_SPEED_MPS:g} m/s) and dispersions, "
              f"{n} samples. ISO 2631-1 judges comfort at the occupant:", "",
              "| where | nominal a_w (m/s^2) | mean [95 % band] | reaction (nominal) |",
              "|---|---|---|---|"]
    for name, k in (("the occupant (u_seat)", ka), ("the plate's CG", kf)):
        lines.append(f"| {name} | {r.nominal[0, k]:.4f} | {r.mean[0, k]:.4f} "
                     f"[{r.band_low[0, k]:.4f}, {r.band_high[0, k]:.4f}] | "
                     f"{reaction(r.nominal[0, k])} |")
    under = RideAnalysis(RIDE_ROAD, RIDE_SPEED_MPS, seat_xy_m=(seat.x_seat, seat.y_seat),
                         freqs_hz=grid, floor=True).measures(seat)
    a_seat, a_cg, a_mount = r.nominal[0, ka], r.nominal[0, kf], float(under["a_w_floor"][0])
    lines.append(f"| the plate under the seat (nominal only) | {a_mount:.4f} | | "
                 f"{reaction(a_mount)} |")
    def more(x: float, y: float) -> str:
        return f"{abs(100 * (x / y - 1)):.0f} % {'more' if x > y else 'less'} than"

    lines += ["", f"The floor under the seat shakes {more(a_mount, a_cg)} the CG (it sits off "
              "the CG, where roll and pitch add to heave), and the seat passes "
              f"{100 * a_seat / a_mount:.0f} % of its mount's weighted acceleration to the "
              f"occupant, who feels {more(a_seat, a_cg)} the CG. The "
              "occupant's a_w checks against a hand-built spectral computation in "
              "`tests/test_variants.py`.", ""]
    return lines


#: The amplitude sweeps of the nonlinear section: release angles (rad) and bump heights (m).
RELEASE_ANGLES = tuple(np.geomspace(0.005, 0.3, 8))
BUMP_HEIGHTS_M = tuple(np.geomspace(0.01, 0.2, 8))
BUMP_LENGTH_M, BUMP_SPEED_MPS = 0.5, 10.0


def _crossing(amplitudes, differences, level: float = 0.01) -> float | None:
    """The amplitude where the difference first reaches ``level`` (log-log
    interpolation), or None when it never does (or does from the smallest one)."""
    a, d = np.log(np.asarray(amplitudes)), np.asarray(differences)
    above = np.flatnonzero(d >= level)
    if above.size == 0 or above[0] == 0:
        return None
    k = above[0]
    w = (np.log(level) - np.log(d[k - 1])) / (np.log(d[k]) - np.log(d[k - 1]))
    return float(np.exp(a[k - 1] + w * (a[k] - a[k - 1])))


def _relative_gap(nl, lin) -> np.ndarray:
    """Per case, the largest difference of the motions about each model's own static
    state, relative to the nonlinear motion's peak, over DOFs: ``(n,)``."""
    d_nl = nl.U - nl.U_static[:, None]
    d_lin = lin.U - lin.U_static[:, None]
    peak = np.abs(d_nl).max(axis=1)  # (n, d)
    # a DOF that hardly moves (the roll of a symmetric case) is measured against the
    # largest motion of its kind (translations, rotations), not against itself
    kinds = [slice(0, 5), slice(5, 7)] + ([slice(7, 8)] if peak.shape[1] > 7 else [])
    floor = np.empty_like(peak)
    for k in kinds:
        floor[:, k] = 1e-3 * peak[:, k].max(axis=1, keepdims=True)
    return (np.abs(d_nl - d_lin).max(axis=1) / np.maximum(peak, floor)).max(axis=1)


def _nonlinear_section(ctx: _Study) -> list[str]:
    """Where the linear model stops being enough: releases of growing roll and pitch,
    and road bumps of growing height (with lift-off and bump stops), each solved by
    the linear and the nonlinear model."""
    import xarray as xr

    target = ctx.target
    _wait_for_warming(ctx, "nonlinear")
    t = np.linspace(0.0, 3.0, 1501)
    angles = np.array(RELEASE_ANGLES)
    direction = np.array([0, 0, 0, 0, 0, 1.0, 0.5])  # roll A, pitch A / 2
    cases = {"the paper's platform (static pitch 0.056 rad)": Parameters.paper(),
             "balanced (e_d = e_t = 1 m, no static angle)": Parameters.paper().replace(
                 e_d=1.0, e_t=1.0)}
    release, thresholds = {}, {}
    for label, p in cases.items():
        ps = p.replace(M_s=np.full(angles.size, p.M_s))
        nl_static = transient(ps, t[:2], U0="static", model="nonlinear").U_static
        lin_static = transient(ps, t[:2], U0="static").U_static
        nl = transient(ps, t, U0=nl_static + angles[:, None] * direction, model="nonlinear",
                       rtol=1e-9)
        lin = transient(ps, t, U0=lin_static + angles[:, None] * direction)
        release[label] = _relative_gap(nl, lin)
        thresholds[label] = _crossing(angles, release[label])
    # a half-cosine bump under the left wheels (the rear one a wheelbase later)
    p = Parameters.paper()
    elements = _bump_elements()

    def bumps(heights: np.ndarray):
        ps = p.replace(M_s=np.full(heights.size, p.M_s))
        z = np.zeros((heights.size, t.size, 4))
        for k, c in enumerate(CORNERS):
            if c[1] == "i":
                x = p.e_d if c[0] == "d" else -p.e_t
                s_ = BUMP_SPEED_MPS * t - (p.e_d - x) - 1.0  # 1 m ahead of the front wheels
                inside = (s_ > 0) & (s_ < BUMP_LENGTH_M)
                z[:, :, k] = heights[:, None] * np.where(
                    inside, 0.5 * (1 - np.cos(2 * np.pi * s_ / BUMP_LENGTH_M)), 0.0)[None]
        nl = transient(ps, t, U0="static", z0=z, model="nonlinear", elements=elements,
                       rtol=1e-8)
        return nl, _relative_gap(nl, transient(ps, t, U0="static", z0=z))

    heights = np.array(BUMP_HEIGHTS_M)
    nl, bump = bumps(heights)
    # the gap jumps where the tires begin to unload: refine between the bracketing heights
    above = np.flatnonzero(bump >= 0.01)
    bump_threshold, bracket = None, None
    if above.size and above[0] > 0:
        fine = np.linspace(heights[above[0] - 1], heights[above[0]], 10)
        _, fine_gap = bumps(fine)
        bump_threshold = _crossing(fine, fine_gap)
        k = int(np.flatnonzero(fine_gap >= 0.01)[0])
        bracket = (fine[k - 1], fine[k])
    labels = list(cases)
    _figure(target, "nonlinear_threshold", plots.linearity_sweep, [
        {"title": "Release from static, roll A and pitch A/2", "xlabel": "A (rad)",
         "curves": {lab: (angles, release[lab]) for lab in labels}, "thresholds": thresholds},
        {"title": f"Half-cosine bump under the left wheels, {BUMP_LENGTH_M:g} m long, "
                  f"{BUMP_SPEED_MPS:g} m/s", "xlabel": "bump height (m)",
         "curves": {"paper's platform, lift-off and bump stops": (heights, bump)},
         "thresholds": {"paper's platform, lift-off and bump stops": bump_threshold}},
    ])
    gap = ("max over time and DOFs of |nonlinear - linear| (motions about each model's "
           "static state) / peak of the nonlinear motion")
    _netcdf(target, xr.Dataset(
        {"release_gap": (("platform", "angle"), np.array([release[lab] for lab in labels[:2]]),
                         {"long_name": "relative gap between the nonlinear and the linear "
                                       "release", "units": "1", "comment": gap}),
         "bump_gap": (("bump_height",), bump,
                      {"long_name": "relative gap between the nonlinear and the linear bump "
                                    "response", "units": "1", "comment": gap}),
         "bump_airborne_s": (("bump_height", "corner"), nl.history.airborne_s,
                             {"long_name": "time with the tire off the road", "units": "s"}),
         "bump_peak_stop_force_N": (("bump_height", "corner"), nl.history.peak_stop_force_N,
                                    {"long_name": "peak bump or rebound stop force",
                                     "units": "N"})},
        coords={"angle": ("angle", angles, {"long_name": "initial roll A (pitch A/2) about "
                                                         "the static state", "units": "rad"}),
                "bump_height": ("bump_height", heights, {"long_name": "bump height",
                                                         "units": "m"}),
                "platform": ("platform", ["paper", "balanced"],
                             {"long_name": "platform released"}),
                "corner": list(CORNERS)},
        attrs={"title": "where the linear model stops being enough: releases and bumps",
               "gap": gap, "bump_elements": repr(elements.describe())}), "nonlinear_sweep.nc")

    def thr(v):
        return "never (the gap is above 1 % from the smallest amplitude)" if v is None else f"{v:.3g}"

    floor = release[labels[0]][0]
    lines = ["## Where the linear model stops being enough (beyond the paper)", "",
             "The nonlinear platform (`transient(..., model=\"nonlinear\")`: the derivation's "
             "equations before linearisation, finite roll and pitch, gyroscopic terms, "
             "I_zz = I_xx + I_yy) against Eq. (1), for growing amplitudes; the gap is the "
             "largest difference of the motions about each model's own static state, "
             "relative to the nonlinear motion's peak, over 3 s and all DOFs.", "",
             "| release amplitude A (rad) | " + " | ".join(labels) + " |",
             "|---|---|---|"]
    for j, a in enumerate(angles):
        lines.append(f"| {a:.3g} | " + " | ".join(f"{100 * release[lab][j]:.2f} %"
                                                  for lab in labels) + " |")
    lines += ["", f"1 % of the peak is reached at A = {thr(thresholds[labels[1]])} rad for the "
              f"balanced platform. The paper's platform is at least {100 * floor:.1f} % off, "
              "even for the smallest release: it rests pitched by 0.056 rad (e_d = 0.8 m, "
              "e_t = 1.2 m, equal springs), and Eq. (1) linearises about zero angles, not "
              "about that state; its gap reaches 2 % at A = "
              f"{_crossing(angles, release[labels[0]], 0.02) or float('nan'):.3g} rad.", "",
              f"Road bumps (tire lift-off, bump stops 6 cm from static with 2e5 N/m and "
              f"5e7 N/m^3):", "",
              "| bump height (m) | gap | longest time off the road (s) | peak stop force (N) |",
              "|---|---|---|---|"]
    for j, hgt in enumerate(heights):
        lines.append(f"| {hgt:.3g} | {100 * bump[j]:.2f} % | "
                     f"{nl.history.airborne_s[j].max():.4f} | "
                     f"{nl.history.peak_stop_force_N[j].max():.4g} |")
    where = ("" if bracket is None else
             f" (between {bracket[0]:.4g} and {bracket[1]:.4g} m on a refined sweep of 10 "
             "heights)")
    lines += ["", f"The floor of {100 * bump[0]:.2f} % for small bumps is, as for the "
              "releases, the paper's static pitch. The gap jumps to 1 % and beyond at a bump of "
              f"{thr(bump_threshold)} m{where}: a tire whose damper would have to pull (it "
              "unloads before it leaves the road) is the first nonlinearity a bump meets, then "
              "lift-off, then the stops.", "",
              "![linear against nonlinear](figures/nonlinear_threshold.png)", ""]
    return lines


def _nonparametric_section(ctx: _Study) -> list[str]:
    """Parametric against nonparametric (Soize's SE+) bands on the paper's FRFs, with
    the stiffness dispersion delta_K calibrated so that both give the same band at the
    platform's heave peak."""
    from suspension.uncertainty.nonparametric import NonparametricModel, delta_bound

    target, n, seed, progress, log = ctx.target, ctx.n, ctx.seed, ctx.progress, ctx.log
    r5 = ctx.results["r5"]
    k = r5.components.index("u_ss")
    i_peak = int(np.argmax(r5.nominal[:, k]))
    f_peak = float(r5.points[i_peak])

    def width(r, i, kk):
        return float((r.band_high[i, kk] - r.band_low[i, kk]) / r.mean[i, kk])

    goal = width(r5, i_peak, k)
    near = FrequencyAnalysis(FREQS_HZ[max(i_peak - 1, 0):i_peak + 2], load=dict(PAPER_LOAD))
    j = list(near.points).index(FREQS_HZ[i_peak])
    p = Parameters.paper()
    lo, hi = 1e-3, 0.999 * delta_bound(len(p.dof_names))
    for _ in range(20):  # bisection, common random numbers: the width grows with delta_K
        mid = 0.5 * (lo + hi)
        r = monte_carlo(NonparametricModel(p, delta_K=mid), near, n, seed, progress=False)
        lo, hi = (mid, hi) if width(r, j, k) < goal else (lo, mid)
        if hi - lo < 1e-4:
            break
    delta_K = 0.5 * (lo + hi)
    log(f"nonparametric FRF study, delta_K = {delta_K:.4f}, {n} samples")
    rn = monte_carlo(NonparametricModel(p, delta_K=delta_K), FrequencyAnalysis(
        FREQS_HZ, load=dict(PAPER_LOAD)), n, seed, progress=progress)
    _netcdf(target, rn.to_xarray(), "frf_nonparametric.nc")
    both = {"parametric (Gamma, delta = 0.05 on V1-V16)": r5,
            f"nonparametric (SE+, delta_K = {delta_K:.3f})": rn}
    _figure(target, "nonparametric_frf", plots.band_overlay, both, ["u_dd", "u_ss"],
            "Parametric against nonparametric uncertainty, the same band at the heave "
            f"peak ({f_peak:.2f} Hz)")
    kd = r5.components.index("u_dd")
    i_hop = int(np.argmax(np.where((r5.points > 7.0) & (r5.points < 15.0), r5.nominal[:, kd],
                                   0.0)))
    band = (r5.points >= BAND_HZ[0]) & (r5.points <= BAND_HZ[1])

    def band_width(r, kk):
        return float(np.mean((r.band_high[band, kk] - r.band_low[band, kk]) / r.mean[band, kk]))

    rows = [(f"plate heave at its peak ({f_peak:.2f} Hz)", width(r5, i_peak, k), width(rn, i_peak, k)),
            (f"front wheel at its hop peak ({r5.points[i_hop]:.2f} Hz)", width(r5, i_hop, kd),
             width(rn, i_hop, kd)),
            (f"front wheel, mean over {BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz", band_width(r5, kd),
             band_width(rn, kd)),
            (f"plate heave, mean over {BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz", band_width(r5, k),
             band_width(rn, k))]
    lines = ["## Parametric against nonparametric uncertainty (beyond the paper)", "",
             "The paper's Gamma laws make the *parameters* uncertain in a model taken as exact; "
             "Soize's nonparametric approach (the paper's own references) makes the *matrices* "
             "random, from the maximum-entropy ensemble SE+ of positive-definite matrices, so "
             "that errors of the model itself are represented too (`suspension.nonparametric`, "
             "the dispersion bound sqrt((n+1)/(n+5)) = "
             f"{delta_bound(len(p.dof_names)):.3f} for n = {len(p.dof_names)}). Here only K is "
             f"random, with delta_K = {delta_K:.4f}, calibrated (bisection, {n} samples, "
             "common random numbers) so that the 95 % band of the plate's heave at its peak "
             f"is as wide as the parametric study's ({100 * goal:.1f} % of the mean). The "
             "relative width (band over mean) where they differ:", "",
             "| where | parametric | nonparametric |", "|---|---|---|"]
    for name, a, b in rows:
        lines.append(f"| {name} | {100 * a:.1f} % | {100 * b:.1f} % |")
    lines += ["", f"They agree at the calibration point and part elsewhere: a dispersion of "
              f"{100 * delta_K:.1f} % of K as a whole gives the heave peak the scatter that 5 % "
              "on each of the 16 springs and dampers gives it, but away from the resonances "
              "the parametric band is wider, because there the scatter of the dampers (R is "
              "not random in this nonparametric model) governs the response. A model error "
              "of the stiffness alone would show as the nonparametric band.", "",
              "![parametric against nonparametric](figures/nonparametric_frf.png)", ""]
    ctx.results["delta_K"] = delta_K
    return lines


def _release_dataset(t: np.ndarray, ours: np.ndarray, theirs: np.ndarray):
    import xarray as xr

    units = [UNIT_OF[d] for d in DOF_NAMES]
    return xr.Dataset(
        {"U_model": (("time", "dof"), ours, {"long_name": "release response of the "
                                              "linear model (displacement or rotation)"}),
         "U_exudyn": (("time", "dof"), theirs, {"long_name": "release response of the Exudyn "
                                                "multibody model (displacement or rotation)"})},
        coords={"time": t, "dof": list(DOF_NAMES), "component_units": ("dof", units)},
        attrs={"title": "Fig. 2: release from U(0) = 0, linear model against Exudyn",
               "case": "release from U(0)=0, tire damping zero"})
