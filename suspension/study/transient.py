"""The transient release study (Monte Carlo) and Figs. 3-4: the convergence of the
Monte Carlo method (Eq. 12) for it and the first FRF study, and the sampled parameters
against their laws."""

from __future__ import annotations

from suspension.analyses.contract import TransientAnalysis
from suspension.engine.montecarlo import monte_carlo
from suspension.figures import plots
from suspension.study.common import Section, Study
from suspension.study.saving import figure, netcdf
from suspension.uncertainty.parametric import ProbabilisticModel


def study(ctx: Study) -> list[str]:
    """The transient release study of Fig. 3 (results only)."""
    target, n, seed, progress, log = ctx.target, ctx.n, ctx.seed, ctx.progress, ctx.log
    base = ctx.results["base"]
    rp, t = ctx.results["release"]
    release_model = ProbabilisticModel(
        rp, {v: 0.05 for v in base.variables if not v.startswith("Rn")})
    log(f"transient release study, delta = 0.05, {n} samples")
    rt = monte_carlo(release_model, TransientAnalysis(t), n, seed, progress=progress)
    netcdf(target, rt.to_xarray(), "transient_release_delta_0.05.nc")
    ctx.results["rt"] = rt
    return []


def section(ctx: Study) -> list[str]:
    """Figs. 3-4: conv(N) of Eq. (12) and the sampled parameters."""
    target, n = ctx.target, ctx.n
    r5, rt, base = (ctx.results[k] for k in ("r5", "rt", "base"))
    lines: list[str] = []
    figure(target, "fig3_convergence", plots.convergence,
           {"transient release, delta = 0.05": rt.conv, "FRF, delta = 0.05": r5.conv},
           {"transient release, delta = 0.05": "conv(N) (m s^0.5)",
            "FRF, delta = 0.05": "conv(N) (m Hz^0.5 / N)"})
    figure(target, "fig4_histograms", plots.parameter_histograms, r5.samples, r5.variables,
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


MONTE_CARLO = Section(study, "transient study (Monte Carlo)",
                      results=("transient_release_delta_0.05.nc",))
SECTION = Section(section, figures=("fig3_convergence", "fig4_histograms"))
