"""The study's ``report.md``: its head (version, settings, the table of timings) and the
sections' parts joined in the report's order."""

from __future__ import annotations

from suspension.io.provenance import package_version
from suspension.study.common import Study


def render_report(ctx: Study, lines: list[str], timings: dict[str, float],
                  elapsed: float) -> str:
    """The report's text: the head, then ``lines`` (the sections' parts, joined).

    Parameters
    ----------
    ctx : Study
        The study that ran (its settings; the commit of its first FRF study).
    lines : list of str
        The sections' Markdown lines, in the report's order.
    timings : dict
        Seconds by step, as the rows of the table of timings.
    elapsed : float
        The study's run time, s.
    """
    head = ["# The paper's study, reproduced", "",
            f"suspension {package_version()}, commit {ctx.results['r5'].attrs['commit']}; "
            f"{ctx.n} Monte Carlo samples per study, seed {ctx.seed}, sampler mc; "
            f"run time {elapsed:.1f} s.", "",
            "| step | seconds |", "|---|---|",
            *[f"| {k} | {v:.2f} |" for k, v in timings.items()], "",
            "Files: `figures/` (PNG and PDF), `results/` (NetCDF, statistics per frequency "
            "or time and DOF, sampled parameters, conv(N)).", ""]
    return "\n".join(head + lines) + "\n"
