"""The report's first section: the deterministic model's modes (the paper's Sec. 4
values)."""

from __future__ import annotations

from suspension.model.parameters import Parameters
from suspension.solvers.modal import modes
from suspension.study.common import Section, Study


def section(ctx: Study) -> list[str]:
    """The undamped and damped modes of the paper's platform, paired by shape."""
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


SECTION = Section(section)
