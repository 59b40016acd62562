"""Which parameters are "risky", the paper's open question (its Sec. 5): Sobol' indices
of the 16 variables and the AD elasticities of all 38 parameters."""

from __future__ import annotations

import numpy as np

from suspension.figures import plots
from suspension.model.parameters import Parameters
from suspension.study.common import BAND_HZ, Section, Study
from suspension.study.saving import figure, netcdf
from suspension.uncertainty.parametric import ProbabilisticModel

#: Quantities of the sensitivity section.
SENSITIVITY_QUANTITIES = ("peak:u_dd", "rms:u_dd", "peak:u_ss", "rms:u_ss", "frequency:1",
                          "peak_frequency:u_ss")


def section(ctx: Study, n_base: int = 1024) -> list[str]:
    """Sobol' indices (base ``n_base``, 200 bootstrap resamples) and the local
    elasticities at the nominal platform, with the plain-language answer."""
    from suspension.sensitivity.local import local_sensitivity
    from suspension.sensitivity.quantities import Quantities
    from suspension.sensitivity.sobol import sobol_indices

    target = ctx.target
    ctx.log(f"sensitivity: Sobol' indices (N = {n_base}) and AD elasticities")
    model = ProbabilisticModel.paper(0.05)
    q = Quantities([*SENSITIVITY_QUANTITIES, "frf:u_dd", "frf:u_ss"],
                   freqs_hz=np.geomspace(0.1, 30.0, 400), band_hz=BAND_HZ)
    r = sobol_indices(model, q, n_base=n_base, seed=ctx.seed, bootstrap=200,
                      progress=ctx.progress)
    netcdf(target, r.to_xarray(), "sobol_indices.nc")
    figure(target, "sensitivity_bars", plots.sobol_bars, r, SENSITIVITY_QUANTITIES)
    figure(target, "sensitivity_vs_frequency", plots.sobol_vs_frequency, r,
           ["frf:u_dd", "frf:u_ss"])
    loc = local_sensitivity(Parameters.paper(), ["peak:u_dd", "peak:u_ss", "frequency:1",
                                                 "peak_frequency:u_ss"])
    return _indices_text(r, n_base) + _elasticities_text(loc) + _answer(r)


def _indices_text(r, n_base: int) -> list[str]:
    lines = ["## Which parameters are risky? Sensitivity analysis (beyond the paper)", "",
             "The paper ends by asking which physical parameters are risky for the platform's "
             f"dynamics. Sobol' indices of the 16 variables at delta = 0.05 (base N = {n_base}, "
             f"{n_base * 18} model runs, Saltelli design with the Gamma laws; +- the 95 % "
             "bootstrap interval); S1 is the share of the variance a variable explains alone, "
             "ST with all its interactions.", ""]
    for name in SENSITIVITY_QUANTITIES:
        rows = r.ranking(name)[:4]
        band = f" ({BAND_HZ[0]:g}-{BAND_HZ[1]:g} Hz)" if name.startswith("rms") else ""
        lines += [f"**{name}**" + band, "", "| rank | variable | S1 | ST |", "|---|---|---|---|"]
        lines += [f"| {k + 1} | {v} ({plots.parameter_words(v)}) | {s1:.3f} +- {c1:.3f} | "
                  f"{st:.3f} +- {ct:.3f} |" for k, (v, s1, c1, st, ct) in enumerate(rows)]
        lines.append("")
    return lines + ["![sensitivity](figures/sensitivity_bars.png)", "",
                    "![sensitivity against frequency](figures/sensitivity_vs_frequency.png)", ""]


def _elasticities_text(loc) -> list[str]:
    lines = ["Local elasticities (p/y) dy/dp at the nominal platform, by CasADi's automatic "
             "differentiation (all 38 parameters, masses and geometry included), three largest:",
             "", "| quantity | value | largest elasticities |", "|---|---|---|"]
    for k, name in enumerate(loc.quantities):
        top = ", ".join(f"{p} {e:+.3f}" for p, e in loc.ranking(name)[:3])
        lines.append(f"| {name} | {loc.values[k]:.4g} | {top} |")
    return lines


def _answer(r) -> list[str]:
    """The plain-language answer, from the indices."""
    def leader(name):
        v, s1, _, st, _ = r.ranking(name)[0]
        return v, st

    def share(name, pick):
        ix = r.indices[name]
        return float(sum(ix.ST[j] for j, v in enumerate(r.variables) if pick(v)) / ix.ST.sum())

    v1, st1 = leader("peak:u_dd")
    v2, st2 = leader("rms:u_dd")
    v3, st3 = leader("peak:u_ss")
    v4, st4 = leader("rms:u_ss")
    left = lambda v: v.endswith(("_di", "_ti"))  # noqa: E731
    damping = lambda v: v.startswith(("R_", "Rn_"))  # noqa: E731
    return ["", "**Answer.** With the same 5 % dispersion on every spring and damper, the "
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


SECTION = Section(section, "sensitivity (Sobol', 18432 runs; AD)",
                  figures=("sensitivity_bars", "sensitivity_vs_frequency"),
                  results=("sobol_indices.nc",))
