"""
Which parameters matter: Sobol' indices and local elasticities
==============================================================

Two complementary answers to the paper's closing question.

* **Global** (:func:`suspension.sensitivity.sobol.sobol_indices`): Sobol' indices of the
  uncertain variables under their Gamma laws, from Saltelli's design mapped through
  the Gamma quantile functions; first-order ``S1`` (Saltelli 2010) and total ``ST``
  (Jansen 1999) with bootstrap intervals, for scalar quantities and for whole FRF
  curves (indices per frequency). ``N (D + 2)`` model runs for base size ``N``.
* **Local** (:func:`suspension.sensitivity.local.local_sensitivity`): derivatives of
  natural frequencies, FRF magnitudes and peaks with respect to all 40 parameters
  (masses and geometry included) at one platform, by CasADi's automatic
  differentiation of the generated model, and the elasticities ``(p / y) dy/dp``.

The base size here is 256 (4,608 runs); the README's study uses 1024, whose intervals
are half as wide.
"""

# %%
# Quantities of interest
# ----------------------
# Named ``"KIND:ARGUMENT"`` (:mod:`suspension.sensitivity.quantities`): the peak of the loaded
# right front wheel's FRF, its RMS over 4-20 Hz, the plate heave's peak, the first
# natural frequency, and the wheel's whole curve.
import matplotlib.pyplot as plt
import numpy as np

import suspension as s
from suspension.figures import plots
from suspension.sensitivity.local import local_sensitivity
from suspension.sensitivity.quantities import Quantities
from suspension.sensitivity.sobol import sobol_indices

q = Quantities(["peak:u_dd", "rms:u_dd", "peak:u_ss", "frequency:1", "frf:u_dd"],
               band_hz=(4.0, 20.0), freqs_hz=np.geomspace(0.1, 30.0, 200))
model = s.ProbabilisticModel.paper(delta=0.05)

# %%
# Sobol' indices
# --------------
r = sobol_indices(model, q, n_base=256, seed=1, bootstrap=100)
print(f"{r.n_base * (len(r.variables) + 2)} runs, {len(r.variables)} variables")
for quantity in ("peak:u_dd", "rms:u_dd", "frequency:1"):
    print(quantity)
    for name, S1, S1_conf, ST, ST_conf in r.ranking(quantity)[:3]:
        print(f"   {name:6s} S1 = {S1:5.2f} +- {S1_conf:4.2f}   ST = {ST:5.2f} +- {ST_conf:4.2f}")

# %%
# The wheel's peak is its tire stiffness's (``Kn_dd``); between 4 and 20 Hz the tire
# damping and the damper of the same corner take over; the unloaded left side does not
# matter for the loaded corner.
fig = plots.sobol_bars(r, ["peak:u_dd", "rms:u_dd", "peak:u_ss"])

# %%
# Indices of a whole curve, frequency by frequency: where each variable governs the
# wheel's response.
fig = plots.sobol_vs_frequency(r, ["frf:u_dd"])

# %%
# The indices as an ``xarray.Dataset`` (e.g. for ``to_netcdf``):
ds = r.to_xarray()
print(sorted(ds.data_vars)[:6], dict(ds.sizes))

# %%
# Local elasticities
# ------------------
# At the paper's platform: how much the heave frequency, the plate's peak frequency
# and the wheel's peak move per relative change of each parameter, masses and
# geometry included (which the probabilistic model keeps fixed).
p = s.Parameters.paper()
loc = local_sensitivity(p, ["frequency:1", "peak_frequency:u_ss", "peak:u_dd"])
print(loc.elasticity.shape, "(quantities, parameters)")
for quantity, value in zip(loc.quantities, loc.values):
    top = ", ".join(f"{n} {e:+.2f}" for n, e in loc.ranking(quantity)[:4])
    print(f"{quantity:20s} = {value:.4g}: {top}")

# %%
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
for ax, quantity in zip(axes, loc.quantities):
    rows = loc.ranking(quantity)[:8][::-1]
    ax.barh([n for n, _ in rows], [e for _, e in rows], color="C2")
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_title(quantity, fontsize=10)
    ax.set_xlabel("elasticity (p / y) dy/dp")
    ax.grid(alpha=0.3, axis="x")
fig.tight_layout()

# %%
# The gradients themselves, ``dy/dp`` in the quantity's unit per parameter unit:
# e.g. Hz per kg for the heave frequency against the plate's mass.
j = loc.parameters.index("M_s")
print(f"d f1 / d M_s = {loc.gradient[0, j]:.3e} Hz/kg")
