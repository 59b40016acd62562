"""The evaluation contract every consumer takes (Monte Carlo, Sobol', Dask, the CLI, the
study) and its transient, frequency-response and modal implementations."""
