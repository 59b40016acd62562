"""Fig. 2: the release from U(0) = 0 against an independent multibody model (Exudyn),
whose run the runner starts first, in a second process."""

from __future__ import annotations

import numpy as np

from suspension._generated import DOF_NAMES
from suspension.figures import plots
from suspension.model.parameters import UNIT_OF, Parameters
from suspension.solvers.transient import transient
from suspension.study.common import Section, Study
from suspension.study.saving import figure, netcdf

#: Exudyn's step for Fig. 2, s (its implicit trapezoidal solver; divides the output step).
EXUDYN_STEP_S = 2e-4


def exudyn_release(ctx: Study, rp: Parameters, t: np.ndarray):
    """Exudyn's ``U`` of Fig. 2 (from the second process; computed here if that
    process was lost, or never started), or None without Exudyn."""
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


def section(ctx: Study) -> list[str]:
    """Fig. 2: the release against the Exudyn multibody model."""
    rp, t = ctx.results["release"]
    ours = transient(rp, t)
    theirs = exudyn_release(ctx, rp, t)
    lines = ["## Fig. 2: release from U(0) = 0 against an independent multibody model", ""]
    if theirs is None:
        return lines + ["Exudyn is not installed (`pip install 'suspension[multibody]'`); "
                        "Fig. 2 was skipped.", ""]
    figure(ctx.target, "fig2_multibody", plots.transient_comparison, t, ours.U, theirs)
    lines += _difference_rows(ours.U, theirs)
    netcdf(ctx.target, _release_dataset(t, ours.U, theirs), "fig2_release.nc")
    return lines


def _difference_rows(ours: np.ndarray, theirs: np.ndarray) -> list[str]:
    peak = np.abs(ours).max(axis=0)
    diff = np.abs(ours - theirs).max(axis=0)
    lines = ["Tire damping zero, 5 s, output every 1 ms. The multibody model (Exudyn: "
             "rigid plate with finite rotations, springs along their lines of action) "
             "knows nothing of Eqs. 2-7.", "",
             "| DOF | peak of this model | max difference | % of peak |", "|---|---|---|---|"]
    for k, name in enumerate(DOF_NAMES):
        pct = f"{100 * diff[k] / peak[k]:.3f}" if peak[k] > 1e-9 else "(does not move)"
        lines.append(f"| {plots.DOF_WORDS[name]} | {peak[k]:.4e} {plots.DOF_UNITS[name]} | "
                     f"{diff[k]:.3e} | {pct} |")
    return lines + ["", "![Fig. 2](figures/fig2_multibody.png)", ""]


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


SECTION = Section(section, "Fig. 2 (release, two engines; Exudyn in a second process, "
                  "waited for)", figures=("fig2_multibody",), results=("fig2_release.nc",),
                  waits_for="exudyn")
