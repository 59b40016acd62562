"""Ride: comfort, road holding and suspension travel on an ISO 8608 road under the
paper's dispersions, their Sobol' indices, and the comfort / road-holding trade-off
over a sweep of the damper rates."""

from __future__ import annotations

import numpy as np

from suspension.engine.montecarlo import monte_carlo
from suspension.figures import plots
from suspension.model.parameters import Parameters
from suspension.study.common import (CORNERS, RIDE_ROAD, RIDE_SPEED_MPS, Section, Study,
                                     wait_for_warming)
from suspension.study.saving import figure, netcdf
from suspension.uncertainty.parametric import ProbabilisticModel

#: The damper sweep of the trade-off figure: scale factors on the paper's dampers.
DAMPER_SCALES = (0.25, 0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8, 4.0)
#: The ride measures of the Sobol' table and of the trade-off.
TRADED = ("a_w", "tire_load_td", "travel_dd")


def ride_analysis(freqs_hz: np.ndarray):
    """The ride section's drive (road, speed, rattle space) on the grid ``freqs_hz``."""
    from suspension.ride.measures import RideAnalysis

    return RideAnalysis(RIDE_ROAD, RIDE_SPEED_MPS, freqs_hz=freqs_hz, rattle_space_m=0.08)


def section(ctx: Study) -> list[str]:
    """The three ride measures under the paper's dispersions, their Sobol' indices,
    and the comfort / road-holding trade-off over a sweep of the damper rates."""
    wait_for_warming(ctx, "ride")
    ctx.log(f"ride: comfort, road holding and travel on an ISO 8608 road, {ctx.n} samples "
            "per design")
    ride = ride_analysis(np.geomspace(0.3, 80.0, 400))
    base = ProbabilisticModel.paper(0.05)
    lines = _measures(ctx, ride, base)
    lines += _sobol(ctx, ride, base)
    sweep, stats, units = _sweep(ctx, ride, base)
    netcdf(ctx.target, _tradeoff_dataset(ctx, sweep, stats, units), "ride_tradeoff.nc")
    figure(ctx.target, "ride_tradeoff", plots.ride_tradeoff, sweep, stats)
    return lines + _tradeoff_text(ctx.n, sweep, stats)


def _measures(ctx: Study, ride, base: ProbabilisticModel) -> list[str]:
    """The Monte Carlo study of the paper's platform: its file, figure and table."""
    from suspension.ride.comfort import reaction

    n = ctx.n
    r = monte_carlo(base, ride, n, ctx.seed, keep_responses=True, progress=ctx.progress)
    netcdf(ctx.target, r.to_xarray(), "ride_delta_0.05.nc")
    nominal = dict(zip(r.components, r.nominal[0]))
    figure(ctx.target, "ride_measures", plots.ride_measures, ride, nominal, r)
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
    return lines + [
        "", f"The nominal a_w is {nominal['a_w']:.3f} m/s^2 ({reaction(nominal['a_w'])}); "
        f"{100 * np.mean(a_w >= 0.315):.1f} % of the sampled platforms exceed 0.315 m/s^2.",
        "", "![ride measures](figures/ride_measures.png)", ""]


def _sobol(ctx: Study, ride, base: ProbabilisticModel) -> list[str]:
    """Sobol' indices of the ride measures (base N = 256): their file and table."""
    from suspension.sensitivity.sobol import sobol_indices

    sob = sobol_indices(base, ride, n_base=256, seed=ctx.seed, bootstrap=100)
    ds = sob.to_xarray().assign_attrs(
        title=f"Sobol' indices of the ride measures, N = {sob.n_base}",
        road_class=RIDE_ROAD, speed_mps=RIDE_SPEED_MPS)
    netcdf(ctx.target, ds, "ride_sobol.nc")
    lines = ["Sobol' indices of the ride measures (base N = 256, 4608 runs), three largest "
             "total indices:", "", "| measure | largest ST |", "|---|---|"]
    for name in TRADED:
        rows = sob.ranking(name)[:3]
        lines.append(f"| {name} | " + ", ".join(f"{v} {st:.2f}" for v, _, _, st, _ in rows)
                     + " |")
    return lines


def _sweep(ctx: Study, ride, base: ProbabilisticModel):
    """The trade-off: every suspension damper scaled together, same dispersions; the
    designs (``sweep``), the statistics of each traded measure over them (``stats``)
    and the measures' units."""
    mean_p = Parameters.paper()
    sweep = {"scale": [], "R_Ns_per_m": []}
    stats = {name: {"mean": [], "low": [], "high": [], "nominal": []} for name in TRADED}
    for scale in DAMPER_SCALES:
        m = ProbabilisticModel(mean_p.replace(**{f"R_{c}": scale * getattr(mean_p, f"R_{c}")
                                                 for c in CORNERS}), base.dispersions)
        rs = monte_carlo(m, ride, ctx.n, ctx.seed, keep_responses=True, progress=ctx.progress)
        sweep["scale"].append(scale)
        sweep["R_Ns_per_m"].append(scale * mean_p.R_dd)
        for name in TRADED:
            k = rs.components.index(name)
            for key, arr in (("mean", rs.mean), ("low", rs.band_low), ("high", rs.band_high),
                             ("nominal", rs.nominal)):
                stats[name][key].append(float(arr[0, k]))
    units = [rs.units[rs.components.index(name)] for name in TRADED]
    return sweep, stats, units


def _tradeoff_dataset(ctx: Study, sweep: dict, stats: dict, units: list[str]):
    import xarray as xr

    words = {"mean": "sample mean", "low": "lower bound of the central 95 % band",
             "high": "upper bound of the central 95 % band", "nominal": "value of the mean model"}
    data = {key: (("measure", "design"), np.array([stats[name][key] for name in TRADED]),
                  {"long_name": f"{words[key]} of the ride measure"})
            for key in ("mean", "low", "high", "nominal")}
    return xr.Dataset(
        {**data, "R_Ns_per_m": (("design",), np.array(sweep["R_Ns_per_m"]),
                                {"long_name": "damping coefficient of every suspension damper",
                                 "units": "N s/m"})},
        coords={"design": ("design", np.array(sweep["scale"]),
                           {"long_name": "damper scale factor on the paper's dampers",
                            "units": "1"}),
                "measure": list(TRADED), "component_units": ("measure", units)},
        attrs={"title": "ride comfort against road holding: a damper sweep",
               "road_class": RIDE_ROAD, "speed_mps": RIDE_SPEED_MPS,
               "samples_per_design": ctx.n, "seed": ctx.seed})


def _tradeoff_text(n: int, sweep: dict, stats: dict) -> list[str]:
    mean_p = Parameters.paper()
    aw, tl, tr = stats["a_w"], stats["tire_load_td"], stats["travel_dd"]
    best_comfort = int(np.argmin(aw["high"]))
    best_holding = int(np.argmin(tl["high"]))
    lines = ["", "**The classic trade-off, with its uncertainty.** All four suspension dampers "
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
        lines.append(f"| {scale:g} | {sweep['R_Ns_per_m'][j]:.0f} | {aw['mean'][j]:.3f} "
                     f"[{aw['low'][j]:.3f}, {aw['high'][j]:.3f}] | {tl['mean'][j]:.3f} "
                     f"[{tl['low'][j]:.3f}, {tl['high'][j]:.3f}] | {1000 * tr['mean'][j]:.1f} |")
    return lines + ["", "![comfort against road holding](figures/ride_tradeoff.png)", ""]


SECTION = Section(section, f"ride (Monte Carlo x {1 + len(DAMPER_SCALES)}, Sobol')",
                  figures=("ride_measures", "ride_tradeoff"),
                  results=("ride_delta_0.05.nc", "ride_tradeoff.nc", "ride_sobol.nc"))
