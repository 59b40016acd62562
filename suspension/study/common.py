"""What the study's sections share: the context they run in, the row a section is in
the table of contents, and the paper's cases and grids that more than one section uses."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from suspension.io.outputs import OutputDirectory
from suspension.model.parameters import Parameters

CORNERS = ("dd", "di", "td", "ti")
#: The frequency grid of the FRF studies (log-spaced, Hz).
FREQS_HZ = np.geomspace(0.1, 30.0, 800)
#: The band the paper discusses.
BAND_HZ = (4.0, 20.0)
#: The end and the output step of Fig. 2's release, s.
T_END_S, DT_S = 5.0, 1e-3
#: The road of the ride section (ISO 8608 class) and the speed, m/s, driven over it.
RIDE_ROAD, RIDE_SPEED_MPS = "C", 20.0


@dataclass
class Study:
    """What the study's sections share: where they write, the settings, and the results
    a later section (or the report) needs, by name in ``results``."""

    target: OutputDirectory  # open
    n: int
    seed: int
    progress: bool | None
    log: Callable[..., Any]
    results: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Section:
    """One step of the study: a row of its table of contents
    (:data:`suspension.study.sections.SECTIONS`).

    Parameters
    ----------
    run : callable
        ``run(study: Study) -> list[str]``: computes, writes its figures and results,
        and returns its part of the report (Markdown lines; none for a step that only
        computes what later sections show).
    timing : str, optional
        Its row in the report's table of timings (None: no row).
    figures : tuple of str
        The figures it may write (``figures/<stem>.png`` and ``.pdf``).
    results : tuple of str
        The NetCDF files it may write (``results/<name>``).
    waits_for : str, optional
        The second process whose reply the step needs (the key of its call in
        ``Study.results``): the step runs once that reply is back, right after the
        first other step at whose end it is, or last.
    """

    run: Callable[[Study], list[str]]
    timing: str | None = None
    figures: tuple[str, ...] = ()
    results: tuple[str, ...] = ()
    waits_for: str | None = None


def release_parameters() -> Parameters:
    """The paper's Fig. 2 case: Sec. 4 values with the tire damping set to zero."""
    return Parameters.paper().replace(**{f"Rn_{c}": 0.0 for c in CORNERS})


def release_times() -> np.ndarray:
    """The output times of Fig. 2's release, s."""
    return np.linspace(0.0, T_END_S, int(round(T_END_S / DT_S)) + 1)


def wait_for_warming(ctx: Study, kind: str) -> None:
    """Wait for the second process warming up the kernel ``kind`` (started by the
    runner, :func:`suspension.study.runner.warm_kernels`); whatever became of it (lost,
    failed, a cache that cannot be written), the section's own calls compile what they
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
