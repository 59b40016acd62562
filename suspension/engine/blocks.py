"""Evaluation of sample blocks: what the local engine and every Dask worker run.

Samples are organised in fixed blocks of :data:`suspension.uncertainty.parametric.BLOCK`
samples. Each block's random stream, its evaluation and its partial statistics
depend only on the block index, so merging them in block order gives the same
result, to the last bit, whatever the batching and whichever process evaluated
each block. This module sits below both the engine (:mod:`suspension.engine.montecarlo`)
and the Dask backend (:mod:`suspension.engine.distributed`) and imports neither, nor
the package root.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from suspension.engine import stats_kernel
from suspension._parallel import for_chunks, import_numba
from suspension.analyses.contract import Analysis, has_raw, response_of
from suspension.engine.statistics import StreamingStats
from suspension.uncertainty.parametric import BLOCK, ProbabilisticModel


@dataclass
class BlockResult:
    """What one block of samples contributes (all that crosses a network)."""

    index: int
    stats: StreamingStats
    energies: np.ndarray
    values: np.ndarray | None  # None when the run does not keep its samples
    responses: np.ndarray | None = None
    raw: np.ndarray | None = None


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
    #: Whether the run keeps the sampled values (a statistics-only run need not:
    #: they are regenerated exactly by ``model.sample_values``).
    keep_samples: bool = True
    #: Whether kept responses of an FRF study come with their complex ``H`` (``raw``,
    #: twice the memory of the magnitudes); only read when ``keep`` is True.
    keep_complex: bool = True

    @property
    def keeps_raw(self) -> bool:
        """Whether the run keeps complex FRFs (``raw``) beside its responses."""
        return self.keep and self.keep_complex and has_raw(self.analysis)


def evaluate(spec: RunSpec, first: int, last: int):
    start, stop = first * BLOCK, min(last * BLOCK, spec.n_total)
    values = spec.model.sample_values(start, stop, spec.seed, spec.sampler, spec.n_total)
    samples = spec.model.realise(values, start, stop, spec.seed)
    response, raw = response_of(spec.analysis, samples, spec.backend)
    if not spec.keeps_raw:
        raw = None  # the complex FRFs (twice the responses) are not needed: free them now
    return start, values, response, raw, spec.analysis.energy(response)


def split(spec: RunSpec, first: int, last: int, evaluated) -> list[BlockResult]:
    """Per-block partial statistics, histogram counts included: whatever the batch,
    the state after block k holds exactly the samples of blocks 0..k (so that a
    checkpoint or an early stop between the blocks of a batch is consistent)."""
    start, values, response, raw, energies = evaluated
    out = []
    counting = spec.bins and not spec.keep and spec.lo is not None
    rows = [(b * BLOCK - start, min((b + 1) * BLOCK, spec.n_total) - start)
            for b in range(first, last)]
    stats = [None] * len(rows)

    def part(sl: slice) -> None:  # the blocks' statistics are independent: in threads
        for k in range(sl.start, sl.stop):
            lo_k, hi_k = rows[k]
            stats[k] = _block_stats(response[lo_k:hi_k], spec.lo, spec.hi,
                                    spec.bins if counting else 0)
            stats[k].lo, stats[k].hi = spec.lo, spec.hi

    for_chunks(part, len(rows))
    for b, (lo_i, hi_i), stats_b in zip(range(first, last), rows, stats):
        x = response[lo_i:hi_i]
        out.append(BlockResult(
            index=b, stats=stats_b, energies=energies[lo_i:hi_i].copy(),
            values=values[lo_i:hi_i].copy() if spec.keep_samples else None,
            # Views, not copies: the engine copies them into its state before it
            # evaluates the next batch, a spool writes them, and a Dask worker's
            # pickle holds only the view's rows.
            responses=x if spec.keep else None,
            raw=raw[lo_i:hi_i] if (spec.keep and raw is not None) else None,
        ))
    return out


def _block_stats(x: np.ndarray, lo, hi, bins: int) -> StreamingStats:
    """One block's statistics: by the compiled kernel when Numba is loaded already
    (:func:`suspension.engine.stats_kernel.use`), else NumPy; the same bits either way."""
    if stats_kernel.use() and stats_kernel.supported(x):
        return stats_kernel.from_block(x, lo, hi, bins)
    return StreamingStats.from_block(x, lo, hi, bins)


def evaluate_blocks(spec: RunSpec, first: int, last: int) -> list[BlockResult]:
    """Evaluate blocks ``first..last-1`` in one batched solver call; partial
    statistics per block (so that merging does not depend on the batching)."""
    return split(spec, first, last, evaluate(spec, first, last))


#: Analyses whose evaluation runs a compiled kernel when Numba imports.
KERNEL_KINDS = ("frf", "ride", "quantities")


def runs_a_kernel(analysis) -> bool:
    """Whether the analysis's evaluation takes a compiled route when Numba imports: the
    kinds above, and transient runs of the nonlinear model (suspension.nonlinear_kernel;
    a linear transient run has no kernel)."""
    return analysis.kind in KERNEL_KINDS or (
        analysis.kind == "transient" and getattr(analysis, "model", "linear") == "nonlinear")


def kernel_route(analysis) -> str | None:
    """The route this process evaluates ``analysis`` by: ``"numba"`` (the compiled
    kernels: Numba imports and its JIT is on), ``"numpy"``, or None for an analysis
    without a kernel. The two agree to round-off, not to the bit, so a run never
    mixes them (checkpoints record it; Dask workers report theirs)."""
    if not runs_a_kernel(analysis):
        return None
    return "numpy" if import_numba() is None else "numba"


def local_blocks(spec: RunSpec, batches: Iterable[tuple[int, int]]) -> Iterator[BlockResult]:
    for first, last in batches:
        yield from evaluate_blocks(spec, first, last)


__all__ = ["KERNEL_KINDS", "BlockResult", "RunSpec", "evaluate", "evaluate_blocks",
           "kernel_route", "local_blocks", "runs_a_kernel", "split"]
