"""How the study writes its files: each figure's recipe drawn in a second process
(:class:`FigureSaver`) while the computation goes on, and the NetCDF results; every
file atomically, through the study's :class:`~suspension.io.outputs.OutputDirectory`."""

from __future__ import annotations

import dataclasses
import functools
import pickle
from pathlib import Path

from suspension.engine.montecarlo import MonteCarloResult
from suspension.figures import plots
from suspension.io.netcdf import netcdf_writer
from suspension.io.outputs import OutputDirectory

#: How every figure is saved.
FIGURE_OPTIONS = {"dpi": 150, "bbox_inches": "tight"}
#: The figure savers of the studies running in this process, by id of their directory.
_SAVERS: dict[int, FigureSaver] = {}


def figure(target: OutputDirectory, stem: str, plot, *args, **kwargs) -> None:
    """Save ``plot(*args, **kwargs)`` as ``stem``.png and .pdf in the study directory,
    atomically: built and drawn by the study's figure process (:class:`FigureSaver`)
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


def netcdf(target: OutputDirectory, ds, name: str) -> None:
    """Write the dataset ``ds`` as ``results/<name>`` of the study directory."""
    # marked with its own name and place (target=), not the temporary's it is written at
    target.write(f"results/{name}", netcdf_writer(ds, target=target.file(f"results/{name}")))


class FigureSaver:
    """Builds and draws the study's figures in a second process
    (:class:`suspension.figures.process.FigureProcess`: figures are a fifth of the
    study's time and need nothing computed after them) and writes each one's files,
    atomically, from this process as soon as they are drawn. A figure whose recipe
    cannot be pickled, or that the worker cannot draw, is drawn here; on an
    interruption the figures not drawn yet are abandoned with the run.

    While it is open, :func:`figure` sends the figures of ``target`` to it."""

    def __init__(self, target: OutputDirectory) -> None:
        from suspension.figures.process import FigureProcess

        self.target = target
        self.process = FigureProcess()
        _SAVERS[id(target)] = self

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
        """Write the figures still being drawn (with ``wait``; else drop them) and stop
        the second process."""
        try:
            if wait:
                self.drain(wait=True)
        finally:
            try:
                self.process.close()
            finally:
                if _SAVERS.get(id(self.target)) is self:
                    del _SAVERS[id(self.target)]
