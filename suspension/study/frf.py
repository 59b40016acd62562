"""The FRF studies: their three Monte Carlo runs (delta = 0.05, and the two readings of
the paper's high damping uncertainty), and later in the report Figs. 5-8, their bands,
peaks and the reading that matches the paper's description."""

from __future__ import annotations

import numpy as np

from suspension.analyses.contract import FrequencyAnalysis
from suspension.engine.montecarlo import MonteCarloResult, monte_carlo
from suspension.figures import plots
from suspension.solvers.frf import PAPER_LOAD
from suspension.study.common import BAND_HZ, CORNERS, FREQS_HZ, Section, Study
from suspension.study.saving import figure, netcdf
from suspension.uncertainty.parametric import DELTA_MAX, ProbabilisticModel

#: The neighbourhood of the platform's peak, Hz.
PEAK_HZ = (0.6, 1.4)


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


def studies(ctx: Study) -> list[str]:
    """The three FRF Monte Carlo studies of Figs. 5-8 (results only: their section
    comes after Figs. 3-4, which read the first one too)."""
    target, n, seed, progress, log = ctx.target, ctx.n, ctx.seed, ctx.progress, ctx.log
    freq = FrequencyAnalysis(FREQS_HZ, load=dict(PAPER_LOAD))
    base = ProbabilisticModel.paper(0.05)
    log(f"FRF study, delta = 0.05, {n} samples")
    # The magnitudes are kept for the exact bands; no figure or file uses the complex H.
    r5 = monte_carlo(base, freq, n, seed, keep_responses=True, keep_complex=False,
                     progress=progress)
    netcdf(target, r5.to_xarray(responses=False), "frf_delta_0.05.nc")
    readings = damping_readings(0.05)
    high = {}
    for k, (label, model) in enumerate(readings.items()):
        log(f"FRF study, {label}, {n} samples")
        high[label] = monte_carlo(model, freq, n, seed, keep_responses=True,
                                  keep_complex=False, progress=progress)
        netcdf(target, high[label].to_xarray(responses=False),
               f"frf_high_damping_uncertainty_{'ab'[k]}.nc")
    ctx.results.update(r5=r5, high=high, base=base)
    return []


def section(ctx: Study) -> list[str]:
    """Figs. 5-8: the FRF bands and the two readings of Figs. 7-8."""
    r5, high = ctx.results["r5"], ctx.results["high"]
    _figures(ctx, r5, high)
    lines = _bands_text(ctx.n, r5)
    verdict, readings = _readings_text(r5, high)
    lines += readings
    for k, label in enumerate(high):
        tag = "ab"[k]
        lines += [f"![Fig. 7{tag}](figures/fig7{tag}_frf_front.png)", "",
                  f"![Fig. 8{tag}](figures/fig8{tag}_frf_plate.png)", ""]
    for k, r in enumerate(high.values()):
        lines += [f"Peaks, reading {'ab'[k]}:", "", *_PEAK_HEAD,
                  _peak_row(r, "u_dd"), _peak_row(r, "u_ss"), ""]
    ctx.results["verdict"] = verdict
    return lines


def _figures(ctx: Study, r5: MonteCarloResult, high: dict[str, MonteCarloResult]) -> None:
    target = ctx.target
    # one scale for Figs. 5-8, so that 7-8 read against 5-6, whose band they show too
    ylim = plots.frf_limits([r5, *high.values()])
    figure(target, "fig5_frf_front", plots.frf_band, r5, ["u_dd", "u_di"],
           "Fig. 5: front wheels, delta = 0.05, unit forces on the right front and right "
           "rear masses", ylim=ylim)
    figure(target, "fig6_frf_plate", plots.frf_band, r5, ["u_ss"],
           "Fig. 6: plate heave, delta = 0.05", ylim=ylim)
    same = dict(reference=r5, reference_label="delta = 0.05 (Figs. 5-6)", ylim=ylim)
    for k, (label, r) in enumerate(high.items()):
        tag = "ab"[k]
        figure(target, f"fig7{tag}_frf_front", plots.frf_band, r, ["u_dd"],
               f"Fig. 7{tag}: right front wheel, delta = 1/sqrt(3) on {label}", **same)
        figure(target, f"fig8{tag}_frf_plate", plots.frf_band, r, ["u_ss"],
               f"Fig. 8{tag}: plate heave, delta = 1/sqrt(3) on {label}", **same)


#: The head of a table of peaks (:func:`_peak_row`).
_PEAK_HEAD = ["| DOF | nominal peak (Hz) | nominal peak \\|H\\| (m/N) | mean peak (Hz) | mean "
              "peak \\|H\\| (m/N) | 95 % band at the mean peak |", "|---|---|---|---|---|---|"]


def _peak_row(r: MonteCarloResult, name: str) -> str:
    k = r.components.index(name)
    i = int(np.argmax(r.nominal[:, k]))
    j = int(np.argmax(r.mean[:, k]))
    return (f"| {plots.DOF_WORDS[name]} | {r.points[i]:.3f} | {r.nominal[i, k]:.4e} | "
            f"{r.points[j]:.3f} | {r.mean[j, k]:.4e} | [{r.band_low[j, k]:.4e}, "
            f"{r.band_high[j, k]:.4e}] |")


def _rel_band(r: MonteCarloResult, k: int, lo: float, hi: float) -> float:
    f = r.points
    sel = (f >= lo) & (f <= hi)
    return float(np.mean((r.band_high[sel, k] - r.band_low[sel, k]) / r.mean[sel, k]))


def _bands_text(n: int, r5: MonteCarloResult) -> list[str]:
    """Figs. 5-6 (their peaks), and the head of Figs. 7-8."""
    return ["## Figs. 5-6: FRFs, delta = 0.05 on all 16 variables", "",
            "Unit forces on the right front and right rear masses (the paper's load case); "
            f"{n} samples; the band is the central 95 % of the samples (exact percentiles).", "",
            *_PEAK_HEAD, *[_peak_row(r5, name) for name in ("u_dd", "u_di", "u_ss")],
            "", "![Fig. 5](figures/fig5_frf_front.png)", "",
            "![Fig. 6](figures/fig6_frf_plate.png)", "",
            "## Figs. 7-8: delta = 1/sqrt(3) on the damping, two readings", "",
            "The paper's text asks for the maximum uncertainty on the damping of the *lower "
            "part* of the suspension subsystems (the tires, V9-V12) but numbers the variables "
            "i = 13..16 (the suspension dampers). Both were run with the other variables at "
            "delta = 0.05. Relative band width = (97.5th - 2.5th percentile) / mean, averaged "
            "over the frequencies of each range:", "",
            "| study | u_dd, 4-20 Hz | u_ss, 4-20 Hz | u_ss near its peak (0.6-1.4 Hz) |",
            "|---|---|---|---|"]


def _readings_text(r5: MonteCarloResult,
                   high: dict[str, MonteCarloResult]) -> tuple[str, list[str]]:
    """The band widths of the three studies and, from them, the reading that matches
    the paper's description (one of them, "both" or "neither"): (verdict, lines)."""
    lines = []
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
    return verdict, lines


MONTE_CARLO = Section(studies, "FRF studies (3 x Monte Carlo)", results=(
    "frf_delta_0.05.nc", "frf_high_damping_uncertainty_a.nc",
    "frf_high_damping_uncertainty_b.nc"))
SECTION = Section(section, figures=("fig5_frf_front", "fig6_frf_plate", "fig7a_frf_front",
                                    "fig8a_frf_plate", "fig7b_frf_front", "fig8b_frf_plate"))
