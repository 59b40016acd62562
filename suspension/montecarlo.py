"""The Monte Carlo engine: sample -> evaluate in batches -> accumulate -> report.

Samples are organised in fixed blocks of :data:`suspension.stochastic.BLOCK`
samples. Each block's random stream, its evaluation and its partial statistics
depend only on the block index, and partial statistics are merged in block
order; hence the result is the same, to the last bit, whatever the batch size
(batches are whole blocks) and whichever process evaluated each block.

Memory stays bounded as ``n_samples`` grows: only the partial statistics,
one Eq. (12) integral and the parameter values per sample are kept, unless
``keep_responses=True`` asks for the full responses (which also makes the
percentiles exact rather than histogram estimates; see
:mod:`suspension.statistics`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import functools
import hashlib
import json
import math
import os
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import suspension
from suspension.analyses import Analysis, FrequencyAnalysis, ModalAnalysis, TransientAnalysis
from suspension.errors import CheckpointError, InputError, ResourceError
from suspension.model import BACKENDS, _check_backend
from suspension.netcdf import write_netcdf
from suspension.outputs import (
    available_memory_bytes,
    check_free_space,
    check_output_file,
    output_lock,
    remove_stale_temporaries,
    size_text,
)
from suspension.statistics import StreamingStats, _histogram, histogram_edges
from suspension.stochastic import (
    BLOCK,
    ProbabilisticModel,
    check_sampler,
    check_seed,
)

DEFAULT_PERCENTILES = (1.0, 2.5, 5.0, 25.0, 50.0, 75.0, 95.0, 97.5, 99.0)


@dataclass
class BlockResult:
    """What one block of samples contributes (all that crosses a network)."""

    index: int
    stats: StreamingStats
    energies: np.ndarray
    values: np.ndarray
    responses: np.ndarray | None = None
    raw: np.ndarray | None = None


@dataclass(frozen=True)
class MonteCarloResult:
    """Statistics of a Monte Carlo study.

    Shapes: ``P`` points (times, frequencies, or one quantity), ``C`` components
    (DOFs or modes), ``N`` samples used, ``d`` uncertain variables.

    Attributes
    ----------
    kind : {"transient", "frf", "modal"}
    point_dim, component_dim : str
        Names of the point and component axes (``time``/``frequency``/``quantity``,
        ``dof``/``mode``).
    points : ndarray (P,)
    components : tuple of str (C)
    variables : tuple of str (d)
        The uncertain parameters, in the paper's order V1..V16 first.
    samples : ndarray (N, d)
        The sampled parameter values.
    mean, std, min, max : ndarray (P, C)
        Sample mean, unbiased standard deviation and envelope of the response
        (``|H|`` for FRF studies).
    percentile_levels : ndarray (Q,)
    percentiles : ndarray (Q, P, C)
    percentile_method : str
        ``"exact"`` (responses kept) or ``"histogram, bins=..."``.
    confidence : float
    band_low, band_high : ndarray (P, C)
        The central ``confidence`` band: percentiles ``(1 -+ confidence)/2``.
    conv : ndarray (N,)
        Eq. (12): ``conv(k) = sqrt(1/k sum_{j<=k} int ||U_j||^2)`` for k = 1..N.
    energies : ndarray (N,)
        The per-sample integrals inside Eq. (12).
    nominal : ndarray (P, C)
        The response of the mean model.
    responses : ndarray (N, P, C) or None
        The responses, when kept; ``raw`` holds complex ``H`` for FRF studies.
        A run with an ``output`` keeps them on disk, block by block, so that
        their size is bounded by disk, not memory: ``responses`` is then a
        read-only ``numpy.memmap`` of the output file and ``raw`` is None (the
        file holds ``H_real`` and ``H_imag``; :meth:`from_netcdf` reads them).
    attrs : dict of str
        Seed, sampler, dispersions, package version, commit, timing, ...
    """

    kind: str
    point_dim: str
    points: np.ndarray
    component_dim: str
    components: tuple[str, ...]
    variables: tuple[str, ...]
    samples: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    min: np.ndarray
    max: np.ndarray
    percentile_levels: np.ndarray
    percentiles: np.ndarray
    percentile_method: str
    confidence: float
    band_low: np.ndarray
    band_high: np.ndarray
    conv: np.ndarray
    energies: np.ndarray
    nominal: np.ndarray
    responses: np.ndarray | None = None
    raw: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        return int(self.conv.size)

    def to_xarray(self, responses: bool = True):
        """The result as an ``xarray.Dataset`` (coordinates ``sample``, the point
        axis, the component axis, ``parameter``, ``percentile``, ``N``); the kept
        responses are included unless ``responses=False``."""
        import xarray as xr

        P, C = self.point_dim, self.component_dim
        data = {
            "mean": ((P, C), self.mean),
            "std": ((P, C), self.std),
            "min": ((P, C), self.min),
            "max": ((P, C), self.max),
            "band_low": ((P, C), self.band_low),
            "band_high": ((P, C), self.band_high),
            "nominal": ((P, C), self.nominal),
            "percentiles": (("percentile", P, C), self.percentiles),
            "conv": (("N",), self.conv, {"long_name": "Eq. (12) convergence function"}),
            "energy": (("sample",), self.energies),
            "samples": (("sample", "parameter"), self.samples),
        }
        if responses and self.responses is not None:
            data["response"] = (("sample", P, C), self.responses)
        if responses and self.raw is not None:
            data["H_real"] = (("sample", P, C), self.raw.real)
            data["H_imag"] = (("sample", P, C), self.raw.imag)
        coords = {
            P: self.points,
            C: list(self.components),
            "parameter": list(self.variables),
            "percentile": self.percentile_levels,
            "N": np.arange(1, self.conv.size + 1),
            "sample": np.arange(self.conv.size),
        }
        attrs = {**self.attrs, "kind": self.kind, "percentile_method": self.percentile_method,
                 "confidence": self.confidence}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_netcdf(self, path: str | os.PathLike, responses: bool = True) -> Path:
        """Write NetCDF (h5netcdf) atomically: a temporary file moved into place."""
        return write_netcdf(self.to_xarray(responses=responses), Path(path))

    @classmethod
    def from_netcdf(cls, path: str | os.PathLike) -> MonteCarloResult:
        """Read a result written by :meth:`to_netcdf`; arrays come back identical."""
        import xarray as xr

        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
        attrs = dict(ds.attrs)
        kind = attrs.pop("kind")
        method = attrs.pop("percentile_method")
        confidence = float(attrs.pop("confidence"))
        P, C = ds["mean"].dims
        raw = None
        if "H_real" in ds:
            raw = _complex(ds["H_real"].values, ds["H_imag"].values)
        return cls(
            kind=kind, point_dim=P, points=ds[P].values, component_dim=C,
            components=tuple(str(c) for c in ds[C].values),
            variables=tuple(str(v) for v in ds["parameter"].values),
            samples=ds["samples"].values, mean=ds["mean"].values, std=ds["std"].values,
            min=ds["min"].values, max=ds["max"].values,
            percentile_levels=ds["percentile"].values, percentiles=ds["percentiles"].values,
            percentile_method=method, confidence=confidence,
            band_low=ds["band_low"].values, band_high=ds["band_high"].values,
            conv=ds["conv"].values, energies=ds["energy"].values, nominal=ds["nominal"].values,
            responses=ds["response"].values if "response" in ds else None, raw=raw, attrs=attrs,
        )


@functools.cache
def commit_id() -> str:
    """The git commit of the package's source tree, or "unknown" (looked up once)."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5)
        return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def conv_curve(energies: np.ndarray) -> np.ndarray:
    """Eq. (12) for N = 1..len(energies) from the per-sample integrals."""
    return np.sqrt(np.cumsum(energies) / np.arange(1, energies.size + 1))


# ---------------------------------------------------------------------------
# Evaluation of blocks (pure functions: also what a Dask worker runs)
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class RunSpec:
    """Everything a worker needs to evaluate blocks; small and picklable."""

    model: ProbabilisticModel
    analysis: Analysis
    seed: int
    sampler: str
    n_total: int
    backend: str
    bins: int
    keep: bool
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None


def _evaluate(spec: RunSpec, first: int, last: int):
    start, stop = first * BLOCK, min(last * BLOCK, spec.n_total)
    values = spec.model.sample_values(start, stop, spec.seed, spec.sampler, spec.n_total)
    response, raw = spec.analysis.evaluate(spec.model.parameters(values), backend=spec.backend)
    return start, values, response, raw, spec.analysis.energy(response)


def _split(spec: RunSpec, first: int, last: int, evaluated) -> list[BlockResult]:
    """Per-block partial statistics, histogram counts included: whatever the batch,
    the state after block k holds exactly the samples of blocks 0..k (so that a
    checkpoint or an early stop between the blocks of a batch is consistent)."""
    start, values, response, raw, energies = evaluated
    out = []
    counting = spec.bins and not spec.keep and spec.lo is not None
    for b in range(first, last):
        lo_i, hi_i = b * BLOCK - start, min((b + 1) * BLOCK, spec.n_total) - start
        x = response[lo_i:hi_i]
        stats = StreamingStats.from_block(x)
        stats.hist = _histogram(x, spec.lo, spec.hi, spec.bins) if counting else None
        stats.lo, stats.hi = spec.lo, spec.hi
        out.append(BlockResult(
            index=b, stats=stats, energies=energies[lo_i:hi_i].copy(),
            values=values[lo_i:hi_i].copy(),
            responses=x.copy() if spec.keep else None,
            raw=(raw[lo_i:hi_i].copy() if (spec.keep and raw is not None) else None),
        ))
    return out


def evaluate_blocks(spec: RunSpec, first: int, last: int) -> list[BlockResult]:
    """Evaluate blocks ``first..last-1`` in one batched solver call; partial
    statistics per block (so that merging does not depend on the batching)."""
    return _split(spec, first, last, _evaluate(spec, first, last))


def _local_blocks(spec: RunSpec, batches: Iterable[tuple[int, int]]) -> Iterator[BlockResult]:
    for first, last in batches:
        yield from evaluate_blocks(spec, first, last)


# ---------------------------------------------------------------------------
# The engine
# ---------------------------------------------------------------------------

#: Version of the checkpoint / engine-state format; a file of another version is refused.
CHECKPOINT_FORMAT = 2
#: The group of a finished result that holds the engine's state (for extension).
STATE_GROUP = "engine_state"


class RunInterrupted(KeyboardInterrupt):
    """A run was interrupted (Ctrl-C); what it finished is in its checkpoint.

    Attributes: ``n_done``, ``n_total`` and ``checkpoint`` (path or None).
    """

    def __init__(self, n_done: int, n_total: int, checkpoint: Path | None) -> None:
        where = f"; checkpoint {checkpoint}" if checkpoint is not None and n_done else ""
        super().__init__(f"interrupted after {n_done} of {n_total} samples{where}")
        self.n_done, self.n_total, self.checkpoint = n_done, n_total, checkpoint


def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name} is {value!r}; it must be an integer >= {minimum}")
    return int(value)


def _check_real(name: str, value: Any, allowed: str, ok) -> float:
    """A real number (not a bool, not a string) that satisfies ``ok``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer,
                                                                     np.floating)):
        raise InputError(f"{name} is {value!r}; it must be a number {allowed}")
    v = float(value)
    if not math.isfinite(v) or not ok(v):
        raise InputError(f"{name} is {value!r}; it must be {allowed}")
    return v


def _levels(percentiles: Any, confidence: float) -> np.ndarray:
    """The percentile levels to report: the requested ones and the band's two.

    Rounded to 10 decimals, so that 50 (1 - 0.95) = 2.5000000000000004 is 2.5.
    """
    if isinstance(percentiles, (str, bytes)) or not isinstance(percentiles, Iterable):
        raise InputError(f"percentiles is {percentiles!r}; it must be a sequence of numbers "
                         "in [0, 100]")
    chosen = [_check_real("percentiles", q, "in [0, 100]", lambda v: 0.0 <= v <= 100.0)
              for q in percentiles]
    band = [50.0 * (1 - confidence), 50.0 * (1 + confidence)]
    return np.asarray(sorted({round(q, 10) for q in chosen + band}))


def _band_level(levels: np.ndarray, q: float) -> int:
    return int(np.argmin(np.abs(levels - round(q, 10))))


def monte_carlo(
    model: ProbabilisticModel,
    analysis: Analysis,
    n_samples: int,
    seed: int,
    sampler: str = "mc",
    batch_size: int = 1000,
    backend: str = "numpy",
    keep_responses: bool = False,
    confidence: float = 0.95,
    percentiles: Sequence[float] = DEFAULT_PERCENTILES,
    bins: int = 256,
    stop_rtol: float | None = None,
    output: str | os.PathLike | None = None,
    resume: bool = False,
    checkpoint_s: float = 30.0,
    progress: bool | None = None,
    scheduler: str = "local",
    address: str | None = None,
    n_workers: int | None = None,
    overwrite: bool = False,
    memory_limit_bytes: int | None = None,
    log: Callable[[str], Any] | None = None,
) -> MonteCarloResult:
    """Propagate the parameter uncertainty of ``model`` through ``analysis``.

    Parameters
    ----------
    model : ProbabilisticModel
        Mean model and dispersions (e.g. ``ProbabilisticModel.paper(0.05)``).
    analysis : TransientAnalysis, FrequencyAnalysis or ModalAnalysis
        What to compute for each sample.
    n_samples : int
        ``N_MS``, at least 1.
    seed : int
        Root of every random stream (``numpy.random.SeedSequence(seed)``).
    sampler : {"mc", "lhs", "sobol"}
    batch_size : int
        Samples per solver call, rounded to whole blocks of 250 (memory vs speed;
        the result does not depend on it).
    backend : {"numpy", "casadi"}
        Which generated model evaluates M, R, K and F.
    keep_responses : bool
        Keep every response (and compute exact percentiles).
    confidence : float
        Level of the central band, in (0, 1); default 0.95.
    percentiles : sequence of float
        Percentiles (0..100) to report; the band's two are added.
    bins : int
        Histogram bins per point for the streaming percentile estimate.
    stop_rtol : float, optional
        Stop early once conv(N) has settled: its relative spread over the last
        tenth of the samples (at least one block) is below ``stop_rtol``.
        Checked after every block, so the stopping point and every statistic
        equal those of a plain run of the samples kept, whatever the batch size.
        Only with ``sampler="mc"`` (a truncated design is no longer a design).
    output : path, optional
        Write the result to this NetCDF file (atomically), and checkpoints to
        ``<output>.partial.nc`` while running. The path is checked before any
        computation; a run holds a lock on it.
    resume : bool
        Continue the interrupted run of ``<output>.partial.nc`` to a result
        bit-identical to an uninterrupted run's; or, when ``output`` holds the
        finished run of the same settings, return it (nothing is recomputed), or
        extend it to a larger ``n_samples`` (sampler "mc"), bit-identical to a
        fresh run of that size. Other settings are refused, naming what differs.
    checkpoint_s : float
        Minimum seconds between checkpoints (written only between blocks).
    progress : bool, optional
        Show a progress bar; default: only when stderr is a terminal.
    scheduler : {"local", "dask"}
        Where blocks are evaluated (``"dask"`` needs the ``dask`` extra).
    address, n_workers
        For ``scheduler="dask"`` only: a scheduler address ``tcp://HOST:PORT``,
        or the number of worker processes of a ``LocalCluster`` on this machine.
    overwrite : bool
        Replace a file at ``output`` that this package did not write, or discard
        an interrupted run's checkpoint and start over.
    memory_limit_bytes : int, optional
        Refuse a run whose estimated memory exceeds this (default: the memory
        available now), before anything is allocated.
    log : callable, optional
        Called with one line of text on resuming, extending, early stopping.

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    InputError, BackendError
        A bad argument (nothing is computed or written).
    OutputError
        ``output`` cannot be used (checked first), or the final write failed
        (the result is then saved to a recovery path the message names).
    CheckpointError
        An interrupted run's checkpoint is in the way (``resume`` or
        ``overwrite`` says what to do with it), corrupt, or of other settings.
    ResourceError
        The run would not fit in memory or on disk.
    RunInterrupted
        Ctrl-C; the samples finished so far are checkpointed.

    Examples
    --------
    >>> import numpy as np, suspension as s
    >>> r = s.monte_carlo(s.ProbabilisticModel.paper(0.05),
    ...                   s.FrequencyAnalysis(np.geomspace(0.5, 20, 50)), 300, seed=1)
    >>> r.mean.shape, r.n_samples, r.percentile_levels[[1, -2]].tolist()
    ((50, 7), 300, [2.5, 97.5])
    """
    say = log if log is not None else (lambda text: None)
    spec, levels, confidence, per_batch = _check_run(
        model, analysis, n_samples, seed, sampler, batch_size, backend, keep_responses,
        confidence, percentiles, bins, stop_rtol, resume, output, checkpoint_s, scheduler,
        address, n_workers)
    n_total = spec.n_total
    if memory_limit_bytes is not None:
        _check_int("memory_limit_bytes", memory_limit_bytes, 1)
    check_memory(model, analysis, n_total, batch_size, spec.keep, to_disk=output is not None,
                 memory_limit_bytes=memory_limit_bytes)
    run = dict(stop_rtol=stop_rtol, checkpoint_s=float(checkpoint_s), progress=progress,
               scheduler=scheduler, address=address, n_workers=n_workers,
               per_batch=per_batch, say=say)
    t_start = time.perf_counter()
    if output is None:
        state = _execute(spec, _State.empty(n_total, len(model.variables)), None, "", **run)
        return _finish(spec, state, levels, confidence, t_start, run, resumed_from=0)

    output = check_output_file(output, overwrite=overwrite)
    # Only the kind of path is checked here: an existing checkpoint is never
    # replaced without resume (which verifies it) or overwrite (see _starting_state).
    checkpoint = check_output_file(output.with_name(output.name + ".partial.nc"),
                                   overwrite=True, what="checkpoint")
    fingerprint = _fingerprint(spec)
    with output_lock(output):
        remove_stale_temporaries(output.parent, [output.name, checkpoint.name])
        start = _starting_state(spec, fingerprint, output, checkpoint, resume, overwrite, say)
        if isinstance(start, MonteCarloResult):
            return start
        state = start
        # A checkpoint and the final file may coexist with a checkpoint's
        # temporary copy: refuse a run whose files cannot fit.
        check_free_space(output, 3 * _file_estimate(spec), "output")
        resumed_from = state.n_done
        P, C = len(analysis.points), len(analysis.components)
        spool = None
        if spec.keep:  # responses go to disk block by block, not to memory
            spool = _Spool(output, n_total, P, C, complex_raw=analysis.kind == "frf")
            if state.n_done == 0:
                spool.remove()
                spool = _Spool(output, n_total, P, C, complex_raw=analysis.kind == "frf")
            state.attach_spool(spool, output)
        state = _execute(spec, state, checkpoint, fingerprint, **run)
        result = _finish(spec, state, levels, confidence, t_start, run, resumed_from)
        if spool is not None:  # all merged: a resume from here only writes the file
            state.save(checkpoint, fingerprint)
        dims = ("sample", analysis.point_dim, analysis.component_dim)
        write_netcdf(result.to_xarray(), output, overwrite=True, recover=True,
                     groups={STATE_GROUP: state.to_dataset(fingerprint, samples=False)},
                     after=None if spool is None else
                     (lambda tmp: spool.copy_into(tmp, state.n_done, dims)))
        with contextlib.suppress(FileNotFoundError):
            checkpoint.unlink()
        if spool is not None:
            spool.remove()
            result = dataclasses.replace(
                result, responses=_responses_memmap(output, state.n_done, P, C))
    return result


def _check_run(model, analysis, n_samples, seed, sampler, batch_size, backend, keep_responses,
               confidence, percentiles, bins, stop_rtol, resume, output, checkpoint_s,
               scheduler, address, n_workers):
    """Validate every argument of :func:`monte_carlo`; nothing is computed here."""
    if not isinstance(model, ProbabilisticModel):
        raise TypeError(f"model is a {type(model).__name__}; it must be a ProbabilisticModel")
    if not isinstance(analysis, (TransientAnalysis, FrequencyAnalysis, ModalAnalysis)):
        raise TypeError(f"analysis is a {type(analysis).__name__}; it must be a "
                        "TransientAnalysis, FrequencyAnalysis or ModalAnalysis")
    n_total = _check_int("n_samples", n_samples, 1)
    seed = check_seed(seed)
    check_sampler(sampler)
    batch_size = _check_int("batch_size", batch_size, 1)
    _check_backend(backend)
    bins = _check_int("bins", bins, 1)
    if not isinstance(keep_responses, (bool, np.bool_)):
        raise InputError(f"keep_responses is {keep_responses!r}; it must be True or False")
    confidence = _check_real("confidence", confidence, "in (0, 1)", lambda v: 0.0 < v < 1.0)
    levels = _levels(percentiles, confidence)
    if stop_rtol is not None:
        _check_real("stop_rtol", stop_rtol, "> 0", lambda v: v > 0)
        if sampler != "mc":
            raise InputError(f"stop_rtol needs sampler='mc'; a {sampler!r} design cut short "
                             "is no longer that design")
    _check_real("checkpoint_s", checkpoint_s, ">= 0 (seconds)", lambda v: v >= 0)
    if scheduler not in ("local", "dask"):
        raise InputError(f"scheduler is {scheduler!r}; it must be 'local' or 'dask'")
    if scheduler == "dask" and address is not None:
        from suspension.distributed import check_address

        check_address(address)  # before the first block is computed: no hang, no waste
    if scheduler == "local" and (address is not None or n_workers is not None):
        raise InputError("address and n_workers are for scheduler='dask'; the local "
                         "scheduler uses the threads of this process (SUSPENSION_THREADS)")
    if n_workers is not None:
        _check_int("n_workers", n_workers, 1)
    if resume and output is None:
        raise InputError("resume=True needs output, the file whose checkpoint to resume")
    spec = RunSpec(model, analysis, seed, sampler, n_total, backend, bins, bool(keep_responses))
    return spec, levels, confidence, max(1, batch_size // BLOCK)


def _memory_estimate(spec: RunSpec, per_batch: int, to_disk: bool) -> int:
    """Bytes a run holds at its peak: samples, statistics, one batch in flight
    (responses, complex FRFs and solver temporaries: measured about 3x the
    responses), kept responses with their concatenation and percentile copy
    (unless they go to disk: runs with an output)."""
    a = spec.analysis
    pc = len(a.points) * len(a.components) * 8
    n = spec.n_total
    b = min(per_batch * BLOCK, n)
    total = 2 * n * (len(spec.model.variables) + 1) * 8
    total += pc * (8 + spec.bins + 2)
    total += 5 * b * pc + 32_000_000
    if spec.keep and not to_disk:
        total += 3 * n * pc + (4 * n * pc if a.kind == "frf" else 0)
    return int(total)


def check_memory(model: ProbabilisticModel, analysis: Analysis, n_samples: int,
                 batch_size: int = 1000, keep_responses: bool = False, to_disk: bool = False,
                 memory_limit_bytes: int | None = None) -> int:
    """Refuse (:class:`ResourceError`) a run that would not fit in memory; return
    its estimated peak in bytes. :func:`monte_carlo` calls it before anything is
    allocated; callers that run several studies call it up front."""
    spec = RunSpec(model, analysis, 0, "mc", int(n_samples), "numpy", 256, bool(keep_responses))
    need = _memory_estimate(spec, max(1, int(batch_size) // BLOCK), to_disk)
    limit = available_memory_bytes() if memory_limit_bytes is None else int(memory_limit_bytes)
    if need > limit:
        raise ResourceError(
            f"this run needs about {size_text(need)} of memory ({n_samples} samples x "
            f"{len(analysis.points)} points x {len(analysis.components)} components"
            f"{', responses kept' if keep_responses else ''}), more than the "
            f"{size_text(limit)} available; lower n_samples or batch_size, or do not keep "
            "the responses"
            f"{' (or give an output: kept responses then go to disk)' if keep_responses and not to_disk else ''}")
    return need


def _file_estimate(spec: RunSpec) -> int:
    """Bytes of the final file: samples, statistics, histogram, kept responses."""
    a = spec.analysis
    pc = len(a.points) * len(a.components) * 8
    n = spec.n_total
    total = n * (len(spec.model.variables) + 2) * 8 + pc * (20 + spec.bins + 2) + (1 << 20)
    if spec.keep:
        total += n * pc * (3 if a.kind == "frf" else 1)
    return int(total)


def _starting_state(spec, fingerprint, output, checkpoint, resume, overwrite, say):
    """Where a run with an output starts: fresh, from its checkpoint, from (or as)
    the finished run in ``output``; or a refusal that says why."""
    n_total, d = spec.n_total, len(spec.model.variables)
    if checkpoint.exists():
        if resume:
            state = _State.load(checkpoint, fingerprint)
            say(f"resuming {output} from {state.n_done} of {n_total} samples "
                f"(checkpoint {checkpoint})")
            return state
        if not overwrite:
            raise CheckpointError(
                f"{checkpoint} holds an interrupted run of {output} ({_progress_of(checkpoint)}); "
                "pass resume=True (--resume) to continue it, or overwrite=True (--overwrite) to "
                "discard it and start over")
        say(f"discarding the interrupted run in {checkpoint}; starting over")
    elif resume:
        if output.exists():
            old_fp, state = _State.load_finished(output)
            old, new = json.loads(old_fp), json.loads(fingerprint)
            if old == new:
                say(f"{output} already holds this finished run ({state.n_done} samples); "
                    "nothing to compute")
                return MonteCarloResult.from_netcdf(output)
            differ = sorted(k for k in set(old) | set(new)
                            if k != "n_total" and old.get(k) != new.get(k))
            if differ:
                raise CheckpointError(
                    f"{output} holds a finished run with other settings ({', '.join(differ)} "
                    "differ); resume continues or extends only the same run: choose another "
                    "output, or run without resume to replace it")
            if new["n_total"] < old["n_total"]:
                raise CheckpointError(
                    f"{output} holds a finished run of {old['n_total']} samples; resume can "
                    f"extend it, not shrink it to {n_total}")
            if spec.sampler != "mc":
                raise CheckpointError(
                    f"{output} was sampled with a {spec.sampler!r} design of {old['n_total']} "
                    "points, which cannot be extended; only sampler='mc' runs can")
            say(f"extending {output} from {state.n_done} to {n_total} samples")
            return state.grown(n_total)
        say(f"nothing to resume at {output}; starting a new run")
    return _State.empty(n_total, d)


def _progress_of(checkpoint: Path) -> str:
    try:
        import h5py

        with h5py.File(checkpoint, "r") as f:
            return f"{int(f.attrs['n_done'])} samples done"
    except Exception as exc:  # the message must not fail on a corrupt file
        return f"unreadable: {exc}"


def _execute(spec: RunSpec, state: _State, checkpoint: Path | None, fingerprint: str, *,
             stop_rtol, checkpoint_s, progress, scheduler, address, n_workers, per_batch,
             say) -> _State:
    """Evaluate and merge blocks from ``state`` on; checkpoint between blocks."""
    n_total = spec.n_total
    n_blocks = -(-n_total // BLOCK)
    bar = _progress(progress, n_total, state.n_done)
    try:
        if state.blocks_done == 0:
            # The first block sets the histogram edges for everyone.
            evaluated = _evaluate(spec, 0, 1)
            lo, hi = histogram_edges(evaluated[2])
            spec = dataclasses.replace(spec, lo=lo, hi=hi)
            first = _split(spec, 0, 1, evaluated)[0]
            state.lo, state.hi = lo, hi
            stopped = state.add(first, stop_rtol)
            bar.update(first.energies.size)
        else:
            spec = dataclasses.replace(spec, lo=state.lo, hi=state.hi)
            stopped = state.stopped(stop_rtol)
        last_checkpoint = time.perf_counter()
        batches = [(b, min(b + per_batch, n_blocks))
                   for b in range(state.blocks_done, n_blocks, per_batch)]
        if not stopped and batches:
            source = (_local_blocks(spec, batches) if scheduler == "local"
                      else _dask_blocks(spec, batches, address, n_workers))
            try:
                for block in source:
                    stopped = state.add(block, stop_rtol)
                    bar.update(block.energies.size)
                    if stopped:
                        break
                    if checkpoint is not None and (
                        time.perf_counter() - last_checkpoint >= checkpoint_s
                    ):
                        state.save(checkpoint, fingerprint)
                        last_checkpoint = time.perf_counter()
            finally:
                close = getattr(source, "close", None)
                if close is not None:
                    close()
    except KeyboardInterrupt:
        saved = _save_on_the_way_out(state, checkpoint, fingerprint)
        raise RunInterrupted(state.n_done, n_total, saved) from None
    except BaseException:
        _save_on_the_way_out(state, checkpoint, fingerprint)
        raise
    finally:
        bar.close()
    if state.n_done < n_total:
        say(f"stopped early at {state.n_done} of {n_total} samples: conv(N) settled within "
            f"stop_rtol = {stop_rtol:g}")
    return state


def _save_on_the_way_out(state: _State, checkpoint: Path | None, fingerprint: str):
    """Checkpoint what was merged (every block in it whole); None if nothing was."""
    if checkpoint is None or state.blocks_done == 0:
        return None
    try:
        state.save(checkpoint, fingerprint)
    except Exception:  # the original error matters more; the last checkpoint stays
        return checkpoint if checkpoint.exists() else None
    return checkpoint


def _finish(spec, state, levels, confidence, t_start, run, resumed_from) -> MonteCarloResult:
    model, analysis = spec.model, spec.analysis
    stop_rtol = run["stop_rtol"]
    nominal, _ = analysis.evaluate(model.mean, backend=spec.backend)
    return state.result(spec, levels, confidence, nominal[0], {
        "seed": spec.seed, "sampler": spec.sampler, "n_requested": spec.n_total,
        "block": BLOCK, "backend": spec.backend, "scheduler": run["scheduler"],
        "suspension_version": suspension.__version__, "commit": commit_id(),
        "elapsed_s": round(time.perf_counter() - t_start, 3),
        "stop_rtol": "none" if stop_rtol is None else stop_rtol,
        "stopped_early": "yes" if state.n_done < spec.n_total else "no",
        "resumed_from": int(resumed_from),
        **model.attrs(), **{f"analysis_{k}": v for k, v in analysis.describe().items()},
    })


def _fingerprint(spec: RunSpec) -> str:
    return json.dumps({
        "seed": spec.seed, "sampler": spec.sampler, "n_total": spec.n_total,
        "backend": spec.backend, "bins": spec.bins, "keep": spec.keep, "block": BLOCK,
        "mean": {k: float(v) for k, v in spec.model.mean.to_dict().items()},
        "dispersions": spec.model.dispersions, "analysis": spec.analysis.describe(),
    }, sort_keys=True)


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(progress: bool | None, total: int, initial: int):
    show = sys.stderr.isatty() if progress is None else progress
    if not show:
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="sample", desc="Monte Carlo",
                file=sys.stderr, dynamic_ncols=True)


def _digest(fingerprint: str, meta: dict, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 over the run's settings, the counters and every array's bytes."""
    h = hashlib.sha256()
    h.update(fingerprint.encode())
    h.update(json.dumps(meta, sort_keys=True).encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _complex(real: np.ndarray, imag: np.ndarray) -> np.ndarray:
    """Rebuild a complex array bit for bit (``real + 1j*imag`` would turn -0.0 to 0.0)."""
    out = np.empty(real.shape, dtype=np.result_type(real.dtype, np.complex64))
    out.real, out.imag = real, imag
    return out


@dataclass
class _State:
    """Accumulated state of a run; also what a checkpoint holds."""

    n_total: int
    energies: np.ndarray
    values: np.ndarray
    stats: StreamingStats | None = None
    responses: list = field(default_factory=list)
    raw: list = field(default_factory=list)
    blocks_done: int = 0
    n_done: int = 0
    lo: np.ndarray | None = None
    hi: np.ndarray | None = None
    energy_sum: float = 0.0  # sum of energies[:n_done], kept for the stopping rule
    spool: _Spool | None = None  # kept responses on disk (runs with an output)
    digests: list = field(default_factory=list)  # SHA-256 of each block in the spool

    @classmethod
    def empty(cls, n_total: int, d: int) -> _State:
        return cls(n_total, np.empty(n_total), np.empty((n_total, d)))

    def grown(self, n_total: int) -> _State:
        """The same state in arrays sized for ``n_total`` samples (extension)."""
        bigger = _State.empty(n_total, self.values.shape[1])
        bigger.energies[:self.n_done] = self.energies[:self.n_done]
        bigger.values[:self.n_done] = self.values[:self.n_done]
        for name in ("stats", "responses", "raw", "blocks_done", "n_done", "lo", "hi",
                     "energy_sum", "spool", "digests"):
            setattr(bigger, name, getattr(self, name))
        if bigger.spool is not None:
            bigger.spool.resize(n_total)
        return bigger

    def attach_spool(self, spool: _Spool, where: Path) -> None:
        """Keep responses in ``spool`` from now on; move there those held in memory
        (a finished file being extended) and check those already there (resume)."""
        if self.responses:
            held = np.concatenate(self.responses, axis=0)
            raw = np.concatenate(self.raw, axis=0) if self.raw else None
            found = [spool.write(b0, held[b0:b0 + BLOCK], None if raw is None else
                                 raw[b0:b0 + BLOCK]) for b0 in range(0, self.n_done, BLOCK)]
            bad = next((b for b, (x, y) in enumerate(zip(found, self.digests)) if x != y),
                       None if len(found) == len(self.digests) else len(found))
        else:
            bad = spool.verify(self.digests, self.n_done)
        if bad is not None:
            raise CheckpointError(
                f"the responses kept for {where} fail their checksum at block {bad} "
                f"({spool.paths[0]}); they cannot be resumed: pass overwrite=True "
                "(--overwrite) to start over")
        self.responses, self.raw, self.spool = [], [], spool

    def add(self, block: BlockResult, stop_rtol: float | None) -> bool:
        if block.index != self.blocks_done:
            raise RuntimeError(f"block {block.index} arrived out of order; "
                               f"expected {self.blocks_done}")
        b = block.energies.size
        self.energies[self.n_done:self.n_done + b] = block.energies
        self.energy_sum += float(block.energies.sum())
        self.values[self.n_done:self.n_done + b] = block.values
        self.stats = block.stats if self.stats is None else self.stats.merge(block.stats)
        if self.spool is not None and block.responses is not None:
            self.digests.append(self.spool.write(self.n_done, block.responses, block.raw))
        else:
            if block.responses is not None:
                self.responses.append(block.responses)
            if block.raw is not None:
                self.raw.append(block.raw)
        self.n_done += b
        self.blocks_done += 1
        return self.stopped(stop_rtol)

    def stopped(self, stop_rtol: float | None) -> bool:
        if stop_rtol is None or self.n_done < 2 * BLOCK:
            return False
        # conv(k) over the last tenth only, from the running sum: O(window), not O(N)
        w = max(BLOCK, self.n_done // 10)
        tail = self.energies[self.n_done - w:self.n_done]
        before = self.energy_sum - float(tail.sum())
        k = np.arange(self.n_done - w + 1, self.n_done + 1)
        window = np.sqrt((before + np.cumsum(tail)) / k)
        return bool((window.max() - window.min()) <= stop_rtol * abs(window[-1]))

    def result(self, spec: RunSpec, levels, confidence, nominal, attrs) -> MonteCarloResult:
        n = self.n_done
        s = self.stats
        if spec.keep and self.spool is not None:
            responses = None  # on disk: the caller maps them from the finished file
            pct = self.spool.percentiles(n, levels)
            method = "exact"
        elif spec.keep:
            responses = np.concatenate(self.responses, axis=0)
            pct = np.percentile(responses, levels, axis=0)
            method = "exact"
        else:
            responses = None
            pct = s.percentiles(levels)
            method = f"histogram, bins={spec.bins}"
        low = pct[_band_level(levels, 50.0 * (1 - confidence))]
        high = pct[_band_level(levels, 50.0 * (1 + confidence))]
        raw = np.concatenate(self.raw, axis=0) if self.raw else None
        a = spec.analysis
        return MonteCarloResult(
            kind=a.kind, point_dim=a.point_dim, points=np.asarray(a.points),
            component_dim=a.component_dim, components=tuple(a.components),
            variables=spec.model.variables, samples=self.values[:n].copy(),
            mean=s.mean, std=s.std, min=s.min, max=s.max,
            percentile_levels=levels, percentiles=pct, percentile_method=method,
            confidence=confidence, band_low=low, band_high=high,
            conv=conv_curve(self.energies[:n]), energies=self.energies[:n].copy(),
            nominal=nominal, responses=responses, raw=raw,
            attrs={**attrs, "n_used": n},
        )

    # -- checkpoints ------------------------------------------------------
    def _arrays(self) -> dict[str, np.ndarray]:
        s = self.stats
        arrays = {"energies": self.energies[:self.n_done], "values": self.values[:self.n_done],
                  "mean": s.mean, "m2": s.m2, "min": s.min, "max": s.max,
                  "lo": self.lo, "hi": self.hi}
        if s.hist is not None:
            arrays["hist"] = s.hist
        if self.responses:
            arrays["responses"] = np.concatenate(self.responses, axis=0)
        if self.raw:
            arrays["raw"] = np.concatenate(self.raw, axis=0)
        return arrays

    def _meta(self) -> dict:
        return {"format": CHECKPOINT_FORMAT, "blocks_done": self.blocks_done,
                "n_done": self.n_done, "count": self.stats.n,
                "block_digests": ",".join(self.digests)}

    def to_dataset(self, fingerprint: str, samples: bool = True):
        """The state as a dataset with a checksum; ``samples=False`` leaves out the
        per-sample arrays that a finished result holds anyway (its main group)."""
        import xarray as xr

        arrays = self._arrays()
        meta = self._meta()
        per_sample = {"energies": ("sample",), "values": ("sample", "parameter"),
                      "responses": ("sample", "p", "c")}
        data = {}
        for name, a in arrays.items():
            if name in ("energies", "values", "responses", "raw") and not samples:
                continue
            if name == "raw":
                data["raw_real"] = (("sample", "p", "c"), a.real)
                data["raw_imag"] = (("sample", "p", "c"), a.imag)
            elif name == "hist":
                data[name] = (("p", "c", "bin"), a)
            else:
                data[name] = (per_sample.get(name, ("p", "c")), a)
        return xr.Dataset(data, attrs={**meta, "fingerprint": fingerprint,
                                       "sha256": _digest(fingerprint, meta, arrays)})

    def save(self, path: Path, fingerprint: str) -> None:
        write_netcdf(self.to_dataset(fingerprint), path, overwrite=True)

    @classmethod
    def load(cls, path: Path, fingerprint: str | None) -> _State:
        """Read and verify a checkpoint; refuse one of other settings."""
        state, found = cls._read(path, None)
        if fingerprint is not None and found != fingerprint:
            old, new = json.loads(found), json.loads(fingerprint)
            differ = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise CheckpointError(
                f"checkpoint {path} was written by a run with other settings "
                f"({', '.join(differ)} differ); run with the same settings to resume, or "
                "pass overwrite=True (--overwrite) to discard it and start over")
        return state

    @classmethod
    def load_finished(cls, path: Path) -> tuple[str, _State]:
        """The fingerprint and state of a finished result (its engine-state group)."""
        state, found = cls._read(path, STATE_GROUP)
        return found, state

    @classmethod
    def _read(cls, path: Path, group: str | None) -> tuple[_State, str]:
        import xarray as xr

        def refuse(why: str) -> CheckpointError:
            return CheckpointError(
                f"{'checkpoint ' if group is None else ''}{path} {why}; it cannot be resumed: "
                f"delete it (rm '{path}') or pass overwrite=True (--overwrite) to start over")

        try:
            with xr.open_dataset(path, engine="h5netcdf", group=group) as ds:
                ds = ds.load()
            main = None
            if group is not None:
                with xr.open_dataset(path, engine="h5netcdf") as m:
                    main = m.load()
        except Exception as exc:  # truncated, not HDF5, no such group, ...
            detail = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            if group is not None and "group" in detail.lower():
                raise refuse("holds no engine state (written by to_netcdf or an older "
                             "version)") from None
            raise refuse(f"is corrupt or truncated ({detail})") from None
        try:
            if int(ds.attrs.get("format", 1)) != CHECKPOINT_FORMAT:
                raise refuse(f"has format {ds.attrs.get('format', 1)}, this version reads "
                             f"format {CHECKPOINT_FORMAT}")
            fingerprint = str(ds.attrs["fingerprint"])
            n_done = int(ds.attrs["n_done"])
            meta = {"format": CHECKPOINT_FORMAT, "blocks_done": int(ds.attrs["blocks_done"]),
                    "n_done": n_done, "count": int(ds.attrs["count"]),
                    "block_digests": str(ds.attrs.get("block_digests", ""))}
            digests = [d for d in meta["block_digests"].split(",") if d]
            src = ds if main is None else main
            names = {"energies": "energies", "values": "values", "responses": "responses",
                     "raw_real": "raw_real", "raw_imag": "raw_imag"}
            if main is not None:
                names = {"energies": "energy", "values": "samples", "responses": "response",
                         "raw_real": "H_real", "raw_imag": "H_imag"}
            arrays = {k: ds[k].values for k in ("mean", "m2", "min", "max", "lo", "hi")}
            if "hist" in ds:
                arrays["hist"] = ds["hist"].values
            arrays["energies"] = src[names["energies"]].values
            arrays["values"] = src[names["values"]].values
            held = {}  # responses checked block by block against their digests instead
            if names["responses"] in src:
                held["responses"] = src[names["responses"]].values
            if names["raw_real"] in src:
                held["raw"] = _complex(src[names["raw_real"]].values,
                                       src[names["raw_imag"]].values)
            if not digests:
                arrays.update(held)
            ok = _digest(fingerprint, meta, arrays) == str(ds.attrs["sha256"])
        except CheckpointError:
            raise
        except Exception as exc:
            raise refuse(f"is incomplete ({type(exc).__name__}: {exc})") from None
        if not ok:
            raise refuse("fails its checksum (its bytes changed after it was written)")
        spec = json.loads(fingerprint)
        state = cls.empty(int(spec["n_total"]), arrays["values"].shape[1])
        state.energies[:n_done] = arrays["energies"]
        for b0 in range(0, n_done, BLOCK):  # block by block, as the run summed them
            state.energy_sum += float(state.energies[b0:min(b0 + BLOCK, n_done)].sum())
        state.values[:n_done] = arrays["values"]
        state.stats = StreamingStats(
            meta["count"], arrays["mean"], arrays["m2"], arrays["min"], arrays["max"],
            arrays.get("hist"), arrays["lo"], arrays["hi"])
        if "responses" in held:
            state.responses = [held["responses"]]
        if "raw" in held:
            state.raw = [held["raw"]]
        state.digests = digests
        state.blocks_done = meta["blocks_done"]
        state.n_done = n_done
        state.lo, state.hi = arrays["lo"], arrays["hi"]
        return state, fingerprint


class _Spool:
    """The responses of a run with an output, on disk block by block (sample-major raw
    float64, plus complex128 for FRFs), so that keeping them is bounded by disk.

    Written in place with plain file writes (no memory map, so nothing of it stays
    resident): a block is a fixed byte range, so a run killed mid-write damages
    that block only, and the block's SHA-256 (recorded in the atomic checkpoint)
    tells a whole block from a damaged one on resume.
    """

    #: Memory for one pass of the exact percentiles (a group of points, all samples).
    PERCENTILE_BYTES = 256_000_000

    def __init__(self, base: Path, n_total: int, P: int, C: int, complex_raw: bool) -> None:
        self.paths = [base.with_name(f".{base.name}.responses.bin")]
        if complex_raw:
            self.paths.append(base.with_name(f".{base.name}.H.bin"))
        self.shape = (P, C)
        self.complex_raw = complex_raw
        self.dtypes = [np.dtype("<f8")] + ([np.dtype("<c16")] if complex_raw else [])
        self.resize(n_total)

    def _row(self, dt: np.dtype) -> int:
        return int(np.prod(self.shape)) * dt.itemsize

    def resize(self, n_total: int) -> None:
        """Room for ``n_total`` samples (files grow sparse; what is there stays)."""
        for path, dt in zip(self.paths, self.dtypes):
            with open(path, "ab") as f:
                if f.tell() < n_total * self._row(dt):
                    f.truncate(n_total * self._row(dt))
        self.n_total = n_total

    def write(self, start: int, responses: np.ndarray, raw: np.ndarray | None) -> str:
        for path, dt, x in zip(self.paths, self.dtypes, (responses, raw)):
            data = np.ascontiguousarray(x, dtype=dt).tobytes()
            fd = os.open(path, os.O_WRONLY)
            try:
                written = os.pwrite(fd, data, start * self._row(dt))
            finally:
                os.close(fd)
            if written != len(data):
                raise OSError(errno.ENOSPC, f"short write to {path}")
        return self.digest(start, start + responses.shape[0])

    def read(self, k: int, start: int, stop: int) -> np.ndarray:
        """Samples ``start..stop-1`` of file ``k`` (0: responses, 1: complex FRFs)."""
        dt = self.dtypes[k]
        with open(self.paths[k], "rb") as f:
            f.seek(start * self._row(dt))
            out = np.fromfile(f, dtype=dt, count=(stop - start) * int(np.prod(self.shape)))
        if out.size != (stop - start) * int(np.prod(self.shape)):
            out = np.resize(out, (stop - start) * int(np.prod(self.shape)))  # truncated: bad
        return out.reshape((stop - start, *self.shape))

    def digest(self, start: int, stop: int) -> str:
        h = hashlib.sha256()
        for k in range(len(self.paths)):
            h.update(self.read(k, start, stop).tobytes())
        return h.hexdigest()

    def verify(self, digests: Sequence[str], n_done: int) -> int | None:
        """Index of the first block whose bytes differ from its digest, or None."""
        for b, d in enumerate(digests):
            if self.digest(b * BLOCK, min((b + 1) * BLOCK, n_done)) != d:
                return b
        return None

    def percentiles(self, n: int, levels: np.ndarray) -> np.ndarray:
        """Exact percentiles over the first ``n`` samples, for a group of points at a
        time read block by block (per point, the same numbers as one
        ``np.percentile`` over everything), within :attr:`PERCENTILE_BYTES`."""
        P, C = self.shape
        group = int(max(1, min(P, self.PERCENTILE_BYTES // max(1, 2 * n * C * 8))))
        out = np.empty((levels.size, P, C))
        for p0 in range(0, P, group):
            p1 = min(P, p0 + group)
            cols = np.empty((n, p1 - p0, C))
            for s0 in range(0, n, BLOCK):
                s1 = min(s0 + BLOCK, n)
                cols[s0:s1] = self.read(0, s0, s1)[:, p0:p1]
            out[:, p0:p1] = np.percentile(cols, levels, axis=0)
        return out

    def copy_into(self, path: Path, n: int, dims: tuple[str, str, str]) -> None:
        """Append the responses to the NetCDF file ``path`` as contiguous variables
        (``response``, and ``H_real``, ``H_imag`` for FRFs), block by block."""
        import h5netcdf

        with h5netcdf.File(path, "a") as f:
            names = ["response"] + (["H_real", "H_imag"] if self.complex_raw else [])
            out = {k: f.create_variable(k, dims, "f8", chunks=None) for k in names}
            for s0 in range(0, n, BLOCK):
                s1 = min(s0 + BLOCK, n)
                out["response"][s0:s1] = self.read(0, s0, s1)
                if self.complex_raw:
                    h = self.read(1, s0, s1)
                    out["H_real"][s0:s1] = h.real
                    out["H_imag"][s0:s1] = h.imag

    def remove(self) -> None:
        for p in self.paths:
            with contextlib.suppress(FileNotFoundError):
                p.unlink()


def _responses_memmap(path: Path, n: int, P: int, C: int) -> np.ndarray | None:
    """The ``response`` variable of a finished file as a read-only memory map."""
    import h5py

    with h5py.File(path, "r") as f:
        if "response" not in f:
            return None
        d = f["response"]
        offset = d.id.get_offset()
        if offset is None or d.dtype != np.dtype("<f8") or d.shape != (n, P, C):
            return None
    return np.memmap(path, dtype="<f8", mode="r", offset=offset, shape=(n, P, C))


def _dask_blocks(spec, batches, address, n_workers):
    from suspension.distributed import dask_blocks

    return dask_blocks(spec, batches, address, n_workers)


__all__ = ["BACKENDS", "BlockResult", "MonteCarloResult", "RunInterrupted", "RunSpec",
           "check_memory", "conv_curve", "evaluate_blocks", "monte_carlo"]
