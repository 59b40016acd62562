"""
Monte Carlo on Dask
===================

``monte_carlo(..., scheduler="dask")`` (and ``sobol_indices``) evaluates batches of
sample blocks on a Dask cluster (``pip install "suspension[dask]"``). Only the run's
specification (mean parameters, dispersions, analysis settings, seed) travels to the
workers and only partial statistics come back, merged in block order, so the result is
bit-identical to the local run whatever the number of workers
(:mod:`suspension.engine.distributed`).

Here the cluster is a ``LocalCluster`` of two workers as threads of this process
(``processes=False``), so that the example is quick to build; the engine treats it like
any other scheduler, through its address.
"""

# %%
# A small cluster
# ---------------
import tempfile
import time
from pathlib import Path

import numpy as np
from distributed import LocalCluster

import suspension as s
from suspension.figures import plots

cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                       dashboard_address=None)
print(cluster.scheduler_address, "with", len(cluster.workers), "workers")

# %%
# The same study, locally and on the cluster
# ------------------------------------------
# 2000 samples of the paper's FRF study (delta = 0.05), in batches of 500 samples
# (two blocks of 250 each): four tasks for the two workers.
model = s.ProbabilisticModel.paper(delta=0.05)
analysis = s.FrequencyAnalysis(np.geomspace(0.1, 30.0, 200))

t0 = time.perf_counter()
local = s.monte_carlo(model, analysis, n_samples=2000, seed=3, batch_size=500)
t1 = time.perf_counter()
on_dask = s.monte_carlo(model, analysis, n_samples=2000, seed=3, batch_size=500,
                        scheduler="dask", address=cluster.scheduler_address)
t2 = time.perf_counter()
print(f"local {t1 - t0:.2f} s, Dask {t2 - t1:.2f} s")
print("scheduler recorded:", on_dask.attrs["scheduler"])

# %%
# Bit for bit: every statistic, the samples and conv(N) are equal, not just close.
for field in ("samples", "mean", "std", "min", "max", "band_low", "band_high", "conv"):
    print(f"{field:9s} identical: {np.array_equal(getattr(local, field), getattr(on_dask, field))}")

fig = plots.frf_band(on_dask, ["u_dd", "u_ss"], "2000 samples on two Dask workers")

# %%
# A run to a file, and resuming it
# --------------------------------
# With ``output=`` the engine writes a NetCDF result (atomically) and checkpoints while
# it runs; ``resume=True`` on a finished run of the same settings returns it without
# recomputing, or extends it to more samples, bit-identical to a fresh run of that size.
with tempfile.TemporaryDirectory() as tmp:
    out = Path(tmp) / "frf.nc"
    first = s.monte_carlo(model, analysis, n_samples=1000, seed=3, batch_size=500,
                          scheduler="dask", address=cluster.scheduler_address, output=out)
    more = s.monte_carlo(model, analysis, n_samples=2000, seed=3, batch_size=500,
                         scheduler="dask", address=cluster.scheduler_address, output=out,
                         resume=True, log=print)
    back = s.MonteCarloResult.from_netcdf(out)
    print(first.n_samples, more.n_samples, back.n_samples)
    print("extended run equals the fresh 2000:", np.array_equal(more.mean, local.mean))

# %%
# Sobol' indices on the cluster
# -----------------------------
# ``sobol_indices`` takes the same ``scheduler`` and ``address``; only design rows and
# quantities travel.
from suspension.sensitivity.quantities import Quantities
from suspension.sensitivity.sobol import sobol_indices

q = Quantities(["peak:u_dd", "frequency:1"])
r = sobol_indices(model, q, n_base=64, seed=1, bootstrap=50, batch_size=256,
                  scheduler="dask", address=cluster.scheduler_address)
for name, S1, _, ST, _ in r.ranking("peak:u_dd")[:3]:
    print(f"{name:6s} S1 = {S1:5.2f}  ST = {ST:5.2f}")

# %%
# Closing the cluster
# -------------------
# A cluster you start is yours to close. ``scheduler="dask"`` without an address makes
# the engine start (and close) a ``LocalCluster`` of ``n_workers`` processes itself, as
# ``suspension mc --scheduler dask --workers 2`` does. On several machines, start
# ``dask scheduler`` on one and ``dask worker tcp://HOST:8786`` on each, and pass
# ``address="tcp://HOST:8786"``.
cluster.close()
print("closed:", cluster.status.name)
