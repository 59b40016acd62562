"""The Monte Carlo engine: sample blocks, the run and its checkpoints, mergeable
statistics, the result type, the Dask backend, interrupts."""
