"""Parametric against nonparametric (Soize's SE+) bands on the paper's FRFs, with the
stiffness dispersion delta_K calibrated so that both give the same band at the
platform's heave peak."""

from __future__ import annotations

import numpy as np

from suspension.analyses.contract import FrequencyAnalysis
from suspension.engine.montecarlo import MonteCarloResult, monte_carlo
from suspension.figures import plots
from suspension.model.parameters import Parameters
from suspension.solvers.frf import PAPER_LOAD
from suspension.study.common import BAND_HZ, FREQS_HZ, Section, Study
from suspension.study.saving import figure, netcdf


def section(ctx: Study) -> list[str]:
    """delta_K calibrated on the first FRF study's heave peak, the nonparametric FRF
    study, and where the two bands part."""
    from suspension.uncertainty.nonparametric import NonparametricModel

    n = ctx.n
    r5 = ctx.results["r5"]
    k = r5.components.index("u_ss")
    i_peak = int(np.argmax(r5.nominal[:, k]))
    f_peak = float(r5.points[i_peak])
    p = Parameters.paper()
    delta_K = _calibrate(ctx, p, r5, k, i_peak)
    ctx.log(f"nonparametric FRF study, delta_K = {delta_K:.4f}, {n} samples")
    rn = monte_carlo(NonparametricModel(p, delta_K=delta_K), FrequencyAnalysis(
        FREQS_HZ, load=dict(PAPER_LOAD)), n, ctx.seed, progress=ctx.progress)
    netcdf(ctx.target, rn.to_xarray(), "frf_nonparametric.nc")
    both = {"parametric (Gamma, delta = 0.05 on V1-V16)": r5,
            f"nonparametric (SE+, delta_K = {delta_K:.3f})": rn}
    figure(ctx.target, "nonparametric_frf", plots.band_overlay, both, ["u_dd", "u_ss"],
           "Parametric against nonparametric uncertainty, the same band at the heave "
           f"peak ({f_peak:.2f} Hz)")
    ctx.results["delta_K"] = delta_K
    return _text(n, len(p.dof_names), delta_K, _width(r5, i_peak, k), _rows(r5, rn))


def _width(r: MonteCarloResult, i: int, k: int) -> float:
    """The 95 % band of component ``k`` at point ``i``, relative to its mean."""
    return float((r.band_high[i, k] - r.band_low[i, k]) / r.mean[i, k])


def _calibrate(ctx: Study, p: Parameters, r5: MonteCarloResult, k: int, i_peak: int) -> float:
    """delta_K whose band of component ``k`` at point ``i_peak`` is as wide as ``r5``'s
    (bisection, common random numbers: the width grows with delta_K)."""
    from suspension.uncertainty.nonparametric import NonparametricModel, delta_bound

    goal = _width(r5, i_peak, k)
    near = FrequencyAnalysis(FREQS_HZ[max(i_peak - 1, 0):i_peak + 2], load=dict(PAPER_LOAD))
    j = list(near.points).index(FREQS_HZ[i_peak])
    lo, hi = 1e-3, 0.999 * delta_bound(len(p.dof_names))
    for _ in range(20):
        mid = 0.5 * (lo + hi)
        r = monte_carlo(NonparametricModel(p, delta_K=mid), near, ctx.n, ctx.seed,
                        progress=False)
        lo, hi = (mid, hi) if _width(r, j, k) < goal else (lo, mid)
        if hi - lo < 1e-4:
            break
    return 0.5 * (lo + hi)


def _rows(r5: MonteCarloResult, rn: MonteCarloResult) -> list[tuple[str, float, float]]:
    """(where, parametric width, nonparametric width) at the peaks and over the band."""
    k, kd = r5.components.index("u_ss"), r5.components.index("u_dd")
    i_peak = int(np.argmax(r5.nominal[:, k]))
    i_hop = int(np.argmax(np.where((r5.points > 7.0) & (r5.points < 15.0), r5.nominal[:, kd],
                                   0.0)))
    band = (r5.points >= BAND_HZ[0]) & (r5.points <= BAND_HZ[1])

    def band_width(r, kk):
        return float(np.mean((r.band_high[band, kk] - r.band_low[band, kk]) / r.mean[band, kk]))

    return [(f"plate heave at its peak ({r5.points[i_peak]:.2f} Hz)", _width(r5, i_peak, k),
             _width(rn, i_peak, k)),
            (f"front wheel at its hop peak ({r5.points[i_hop]:.2f} Hz)", _width(r5, i_hop, kd),
             _width(rn, i_hop, kd)),
            (f"front wheel, mean over {BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz", band_width(r5, kd),
             band_width(rn, kd)),
            (f"plate heave, mean over {BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz", band_width(r5, k),
             band_width(rn, k))]


def _text(n: int, n_dof: int, delta_K: float, goal: float,
          rows: list[tuple[str, float, float]]) -> list[str]:
    from suspension.uncertainty.nonparametric import delta_bound

    lines = ["## Parametric against nonparametric uncertainty (beyond the paper)", "",
             "The paper's Gamma laws make the *parameters* uncertain in a model taken as exact; "
             "Soize's nonparametric approach (the paper's own references) makes the *matrices* "
             "random, from the maximum-entropy ensemble SE+ of positive-definite matrices, so "
             "that errors of the model itself are represented too "
             "(`suspension.uncertainty.nonparametric`, the dispersion bound sqrt((n+1)/(n+5)) = "
             f"{delta_bound(n_dof):.3f} for n = {n_dof}). Here only K is "
             f"random, with delta_K = {delta_K:.4f}, calibrated (bisection, {n} samples, "
             "common random numbers) so that the 95 % band of the plate's heave at its peak "
             f"is as wide as the parametric study's ({100 * goal:.1f} % of the mean). The "
             "relative width (band over mean) where they differ:", "",
             "| where | parametric | nonparametric |", "|---|---|---|"]
    for name, a, b in rows:
        lines.append(f"| {name} | {100 * a:.1f} % | {100 * b:.1f} % |")
    return lines + [
        "", f"They agree at the calibration point and part elsewhere: a dispersion of "
        f"{100 * delta_K:.1f} % of K as a whole gives the heave peak the scatter that 5 % "
        "on each of the 16 springs and dampers gives it, but away from the resonances "
        "the parametric band is wider, because there the scatter of the dampers (R is "
        "not random in this nonparametric model) governs the response. A model error "
        "of the stiffness alone would show as the nonparametric band.", "",
        "![parametric against nonparametric](figures/nonparametric_frf.png)", ""]


SECTION = Section(section, "nonparametric (calibration and Monte Carlo)",
                  figures=("nonparametric_frf",), results=("frf_nonparametric.nc",))
