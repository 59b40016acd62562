"""
The paper's study, step by step
===============================

The paper's computational study (Sec. 4) as a script: the platform's parameters, its
static equilibrium, its modes, one frequency response, a Monte Carlo study with the
maximum-entropy Gamma laws of Eq. (10) and the confidence band of the loaded wheel's
response (Figs. 3-6), and the high-damping-uncertainty case of Figs. 7-8.
``suspension paper`` runs all of it with N_MS = 1000 and writes a report; here the
sample counts are smaller.
"""

# %%
# The platform
# ------------
# :meth:`Parameters.paper() <suspension.model.parameters.Parameters.paper>` holds the Sec. 4
# values, in SI units (``suspension.UNITS`` says which). Fields may be scalars (one
# platform) or arrays of samples.
import numpy as np

import suspension as s
from suspension.figures import plots

p = s.Parameters.paper()
for name in ("M_s", "I_xx", "I_yy", "K_dd", "R_dd", "Kn_dd", "Rn_dd", "e_d", "e_t"):
    print(f"{name:6s} = {getattr(p, name):10.6g} {s.UNITS[name]}")
print(p.dof_names)

# %%
# Static equilibrium
# ------------------
# ``K U_S = F_S``: the absolute heights of the corner masses and the plate's CG (m) and
# the plate's roll and pitch (rad) at rest, and how far each tire and spring is
# compressed. The paper's platform rests pitched, because its CG is not midway between
# the axles.
eq = s.equilibrium(p)
for name, u in zip(p.dof_names, eq.U):
    print(f"{name:7s} {u: .5f}")
print("tire compression (m):  ", np.round(eq.tire_compression_m, 5))
print("spring compression (m):", np.round(eq.strut_compression_m, 5))

# %%
# Modes
# -----
# Undamped natural frequencies (Hz), ascending, with what each mode is; the shapes are
# mass-normalised (``phi^T M phi = I``).
m = s.modes(p)
for f, label in zip(m.freqs_hz, m.labels):
    print(f"{f:7.3f} Hz  {label}")
fig = plots.mode_shapes(m)

# %%
# One frequency response
# ----------------------
# The paper's load case: unit forces on the right front and right rear corner masses
# (``PAPER_LOAD``). ``H`` is complex, ``(n_freqs, 7)``: m/N for the translations,
# rad/N for the angles.
freqs_hz = np.geomspace(0.1, 30.0, 400)
r = s.frf(p, freqs_hz, load=s.PAPER_LOAD)
print(r.H.shape, r.output)
k = int(np.argmax(np.abs(r.H[:, p.dof_names.index("u_ss")])))
print(f"plate heave peaks at {r.freqs_hz[k]:.3f} Hz")
fig = plots.frf_curves(r)

# %%
# The probabilistic model
# -----------------------
# Each of the 16 uncertain variables V1..V16 (the springs, the tires, the tire damping
# and the dampers) is Gamma with shape ``1/delta^2`` and scale ``mean delta^2``
# (Eq. 10), independent of the others; here ``delta = 0.05`` on all 16, as in the
# paper's first study.
model = s.ProbabilisticModel.paper(delta=0.05)
print(len(model.variables), model.variables[:4], "...")
print(f"K_dd: shape {model.shape('K_dd'):.0f}, scale {model.scale('K_dd'):.4g} N/m")

# %%
# A Monte Carlo study of the FRF
# ------------------------------
# Every sample's ``|H|`` over the grid; the engine keeps only mergeable statistics
# (mean, variance, envelope, histogram percentiles) and Eq. (12)'s conv(N).
# 400 samples here (the paper uses 1000).
analysis = s.FrequencyAnalysis(freqs_hz)
mc = s.monte_carlo(model, analysis, n_samples=400, seed=1)
print(mc.n_samples, mc.mean.shape, mc.band_low.shape, mc.percentile_method)
print(f"conv(N) at N = {mc.n_samples}: {mc.conv[-1]:.6g}")

# %%
# The sampled parameters against their Gamma densities (Fig. 4):
fig = plots.parameter_histograms(mc.samples, mc.variables, model,
                                 ["K_dd", "Kn_dd", "R_dd", "Rn_dd"])

# %%
# Convergence (Fig. 3): conv(N) settles as N grows.
fig = plots.convergence({"FRF, delta = 0.05": mc.conv}, {"FRF, delta = 0.05": "conv(N)"})

# %%
# The band plot (Figs. 5-6)
# -------------------------
# Mean, nominal and 95 % band of the loaded right front wheel and of the plate.
fig = plots.frf_band(mc, ["u_dd", "u_ss"], "delta = 0.05 on V1..V16, 400 samples")
# sphinx_gallery_thumbnail_number = 5

band = (mc.band_high - mc.band_low) / mc.mean
inside = (freqs_hz >= 4.0) & (freqs_hz <= 20.0)
k_dd = mc.components.index("u_dd")
print(f"95 % band of u_dd, 4-20 Hz: {100 * band[inside, k_dd].mean():.1f} % of the mean")

# %%
# High uncertainty on the damping (Figs. 7-8)
# -------------------------------------------
# The paper puts the largest dispersion, ``1/sqrt(3)``, on "the damping coefficients
# of the lower part of the suspension subsystems" but numbers them V13-V16, the
# suspension dampers; the tire damping is V9-V12. :func:`suspension.study.frf.damping_readings`
# gives both readings. Only the tire-damping reading does what the paper describes:
# the wheel's band between 4 and 20 Hz widens several times while the plate's band at
# its heave peak stays as it was; with the suspension dampers the plate's band widens
# too.
from suspension.study.frf import damping_readings

results = {"delta = 0.05": mc}
for label, m_high in damping_readings(0.05).items():
    results[label.split(" (")[0]] = s.monte_carlo(m_high, analysis, n_samples=400, seed=1)
k_ss = mc.components.index("u_ss")
peak = int(np.argmax(mc.nominal[:, k_ss]))        # the plate's heave peak, 0.83 Hz
for label, res in results.items():
    b = (res.band_high - res.band_low) / res.mean
    print(f"{label:14s} band of u_dd in 4-20 Hz {100 * b[inside, k_dd].mean():5.1f} %, "
          f"of u_ss at its peak {100 * b[peak, k_ss]:5.1f} %")
fig = plots.band_overlay(results, ["u_dd", "u_ss"], "Two readings of Figs. 7-8")
