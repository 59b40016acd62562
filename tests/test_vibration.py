"""ISO 2631-1 in the time domain: the measures against closed forms, the chain filter +
measures against the weighting's gain, a long random drive against the spectral
RideAnalysis and against the realisation's own superposition, and the multi-axis
totals."""

from __future__ import annotations

import numpy as np
import pytest

from suspension import InputError, Parameters, RideAnalysis, transient
from suspension.solvers.frf import road_frf
from suspension.ride.road import TRACK, iso8608_profile, iso8608_psd, wheel_inputs
from suspension.ride.seat import seat_accelerations
from suspension.ride.vibration import (FACTORS, evaluate, evaluate_axes, measures, running_rms)
from suspension.ride.weighting import response, weighting_filter

CORNERS = ("dd", "di", "td", "ti")


# -- the measures of a weighted record: closed forms ---------------------------------

@pytest.mark.parametrize("fs, f, T", [(200.0, 5.0, 10.0), (1000.0, 3.0, 7.0), (512.0, 16.0, 2.5)])
def test_sine_rms_vdv_crest(fs, f, T):
    """A sine of amplitude A over a whole number of half periods: a_w = A / sqrt(2),
    VDV = A (3 T / 8)^(1/4), crest factor sqrt(2) when a sample hits the crest; the
    sums over the samples give these exactly (sin^4 sums to 3N/8 over N > 2 samples
    of whole periods)."""
    A = 1.7
    t = np.arange(0, T, 1 / fs)
    m = measures(A * np.sin(2 * np.pi * f * t), fs)
    assert float(m.a_w) == pytest.approx(A / np.sqrt(2), rel=1e-12)
    assert float(m.vdv) == pytest.approx(A * (3 * T / 8) ** 0.25, rel=1e-12)
    crest = np.max(np.abs(np.sin(2 * np.pi * f * t))) * np.sqrt(2)
    assert float(m.crest_factor) == pytest.approx(crest, rel=1e-12)
    assert float(m.mtvv) == pytest.approx(A / np.sqrt(2), rel=1e-9)  # every 1 s window
    assert float(m.vdv_ratio) == pytest.approx((3 / 8) ** 0.25 * np.sqrt(2), rel=1e-12)
    assert bool(m.basic_method_sufficient) and m.reasons() == ()


@pytest.mark.parametrize("D", [0.05, 0.2, 0.8])
def test_half_sine_shock(D):
    """A half-sine shock A sin(pi t / D), 0 <= t <= D, in silence: VDV = A (3 D / 8)^(1/4)
    (the integral of sin^4 over a half period is 3 D / 8), MTVV = A sqrt(D / (2 tau)),
    peak A; a short shock in a long record is what the basic method misses."""
    fs, A, T = 1000.0, 9.0, 30.0
    t = np.arange(0, T, 1 / fs)
    a = np.where((t >= 10) & (t < 10 + D), A * np.sin(np.pi * (t - 10) / D), 0.0)
    m = measures(a, fs)
    assert float(m.vdv) == pytest.approx(A * (3 * D / 8) ** 0.25, rel=1e-9)
    assert float(m.mtvv) == pytest.approx(A * np.sqrt(D / 2), rel=1e-9)
    assert float(m.peak) == pytest.approx(A, rel=1e-6)
    a_w = A * np.sqrt(D / 2 / T)
    assert float(m.a_w) == pytest.approx(a_w, rel=1e-9)
    assert float(m.crest_factor) == pytest.approx(A / a_w, rel=1e-6)
    assert not m.basic_method_sufficient
    # crest factor sqrt(2 T / D) and MTVV / a_w = sqrt(T / tau), by the closed forms
    assert any(r.startswith("crest factor") for r in m.reasons()) == (2 * T / D > 81)
    assert any(r.startswith("MTVV / a_w") for r in m.reasons())


@pytest.mark.parametrize("D", [0.4, 1.0, 2.5])
def test_running_rms_of_a_burst(D):
    """A burst of a 10 Hz sine of amplitude A lasting D (whole periods) in silence: the
    running RMS over tau = 1 s rises linearly in mean square while the window fills,
    and its maximum is A / sqrt(2) sqrt(min(D, tau) / tau)."""
    fs, A, t_b = 1000.0, 2.0, 3.0
    t = np.arange(0, 10, 1 / fs)
    a = np.where((t >= t_b) & (t < t_b + D), A * np.sin(2 * np.pi * 10 * (t - t_b)), 0.0)
    t0, r = running_rms(a, fs)
    assert t0[0] == pytest.approx(1.0) and t0[-1] == pytest.approx(10.0)
    assert r.max() == pytest.approx(A / np.sqrt(2) * np.sqrt(min(D, 1.0)), rel=1e-9)
    # windows ending at whole periods inside the burst hold its whole-period mean square
    k = np.flatnonzero(np.isclose(t0, t_b + 0.3 + min(D, 1.0) - 0.3))
    overlap = min(D, 1.0)
    assert r[k][0] ** 2 == pytest.approx(A**2 / 2 * overlap, rel=1e-6)
    assert np.all(r[t0 < t_b] == 0.0) and np.all(r[t0 > t_b + D + 1.0 + 1e-9] < 1e-12)


def test_running_rms_with_a_fractional_window():
    """tau * fs not an integer: the window's start is interpolated, so a constant record
    still has a running RMS equal to its value."""
    t0, r = running_rms(np.full(1000, 3.0), 333.3)
    np.testing.assert_allclose(r, 3.0, rtol=1e-12)


# -- the chain: weighting filter, then the measures ----------------------------------

@pytest.mark.parametrize("name, f", [("Wk", 5.0), ("Wk", 1.0), ("Wd", 2.0), ("Wc", 8.0),
                                     ("We", 1.0), ("Wj", 10.0), ("Wf", 0.16)])
def test_weighted_sine_vdv_and_rms(name, f):
    """A sine of amplitude A through the weighting: a_w = A |W(f)| / sqrt(2) and VDV =
    (3 T / 8)^(1/4) A |W(f)|, |W| the analog definition. The start-up transient is
    skipped (its slowest part decays as exp(-0.707 2 pi f1 t), f1 = 0.4 Hz: below 1e-7
    after 10 s; Wf's f1 = 0.08 Hz needs 60 s); what remains is the bilinear transform's
    deviation from the definition at f, below 0.01 dB (0.12 %) at 1 kHz for these f."""
    fs, A = 1000.0, 0.8
    skip = 60.0 if name == "Wf" else 10.0
    T = 25.0 / f if name == "Wf" else 20.0
    t = np.arange(0, skip + T, 1 / fs)
    r = evaluate(A * np.sin(2 * np.pi * f * t), fs, name, skip_s=skip)
    gain = abs(response(name, f))
    assert r.duration_s == pytest.approx(T)
    assert float(r.a_w) == pytest.approx(A * gain / np.sqrt(2), rel=1.2e-3)
    assert float(r.vdv) == pytest.approx((3 * T / 8) ** 0.25 * A * gain, rel=1.2e-3)
    assert r.weighting == name and r.unit == ("rad/s^2" if name == "We" else "m/s^2")


def test_batches_are_evaluated_sample_by_sample():
    fs = 500.0
    rng = np.random.default_rng(5)
    a = rng.standard_normal((3, 4000))
    whole = evaluate(a, fs, "Wd")
    for i in range(3):
        one = evaluate(a[i], fs, "Wd")
        for name in ("a_w", "vdv", "mtvv", "crest_factor"):
            assert getattr(whole, name)[i] == pytest.approx(float(getattr(one, name)), rel=1e-12)


# -- a long random drive: time domain against the spectral result --------------------

def _superposition(p, prof, v, seat_xy, fs, window_s):
    """The realisation's weighted vertical seat acceleration as the sum of its
    cosines (FRFs of the platform at each wave, the rear wheels delayed, the digital
    weighting's response), and its mean square over ``window_s`` in closed form; also
    each cosine's complex amplitude and angular frequency."""
    f = prof.n * v
    w = 2 * np.pi * f
    L = np.zeros((1, 1, 7))
    L[0, 0, 4], L[0, 0, 5], L[0, 0, 6] = 1.0, seat_xy[1], -seat_xy[0]
    Y = road_frf(p, f, outputs=L)[0, :, :, 0] * (-(w**2))[:, None]           # (n_waves, 4)
    W = weighting_filter("Wk", fs).frequency_response(f)
    comps = []
    for track in (0, 1):
        H = sum(Y[:, k] * np.exp(1j * w * float(p.corner_xy(c)[0]) / v)
                for k, c in enumerate(CORNERS) if TRACK[c] == track)
        comps.append(prof.amplitude * np.exp(1j * prof.phase[track]) * H * W)
    C, om = np.concatenate(comps), np.concatenate([w, w])
    ta, tb = window_s

    def mean(x):  # (1/T) int_ta^tb exp(i x t) dt
        out = np.ones(x.shape, dtype=complex)
        nz = np.abs(x) > 1e-12
        out[nz] = (np.exp(1j * x[nz] * tb) - np.exp(1j * x[nz] * ta)) / (1j * x[nz] * (tb - ta))
        return out

    ms = 0.5 * np.real(np.sum(np.outer(C, C.conj()) * mean(om[:, None] - om[None, :]))
                       + np.sum(np.outer(C, C) * mean(om[:, None] + om[None, :])))
    return ms, C, om


def test_long_random_drive_time_domain_against_spectral():
    """A 60 s drive at 20 m/s over an ISO 8608 class C realisation of road.py (400
    cosines per track over 0.3-50 Hz), the linear transient at 500 Hz, the seat's
    vertical acceleration at (1, 0.5) m through the Wk IIR filter.

    1. Against the realisation itself: its weighted acceleration is a sum of cosines,
       whose mean square over the record is a closed form (pair sums). The transient
       holds the road inputs piecewise linear, which lowers a cosine's power by about
       (w dt)^2 / 6: the two must agree within that bound (0.2 % of the power here).
    2. Against RideAnalysis's spectral a_w (the ensemble value): the realisation's
       mean square scatters over its random phases with the variance of the pair sums
       (cross terms sinc^2((w_i - w_j) T / 2) / 2); the two tracks use the same
       frequencies, so the left-right terms of equal frequency do not shrink with T
       (an error of 1 / sqrt(number of waves) whatever the length). The time-domain
       a_w must lie within 3 such standard errors, plus the filter's and the input
       hold's small biases."""
    p = Parameters.paper()
    v, f_lo, f_hi, skip, T, dt = 20.0, 0.3, 50.0, 10.0, 60.0, 0.002
    seat = (1.0, 0.5)
    t = np.arange(0.0, skip + T + 1e-9, dt)
    prof = iso8608_profile("C", seed=11, n_min=f_lo / v, n_max=f_hi / v, n_waves=400)
    z0, dz0 = wheel_inputs(prof, t, v, p)
    r = transient(p, t, U0="static", z0=z0, dz0=dz0, derivatives=True)
    acc = seat_accelerations(r, p, seat, h_seat_m=0.7)
    res = evaluate(acc.z_mps2, 1 / dt, "Wk", skip_s=skip)
    a_time = float(res.a_w)

    # 1. the realisation's own value
    n_kept = t.size - int(round(skip / dt))
    ms, C, om = _superposition(p, prof, v, seat, 1 / dt, (skip, skip + n_kept * dt))
    hold = np.sum(np.abs(C) ** 2 * (om * dt) ** 2 / 6) / np.sum(np.abs(C) ** 2)
    assert abs(a_time**2 / ms - 1) <= hold + 1e-4, (a_time**2 / ms - 1, hold)

    # 2. the ensemble value, spectrally
    f = np.geomspace(f_lo, f_hi, 4000)
    a_spec = float(RideAnalysis("C", v, seat_xy_m=seat, freqs_hz=f).measures(p)["a_w"][0])
    A2 = np.abs(C) ** 2                                       # each cosine's A^2
    K = np.sinc((om[:, None] - om[None, :]) * T / (2 * np.pi)) ** 2
    n = prof.n.size
    same_track = np.zeros_like(K, dtype=bool)
    same_track[:n, :n] = same_track[n:, n:] = True
    M = np.outer(A2, A2) * K
    var_ms = 0.25 * (M[same_track].sum() - np.trace(M)) + 0.5 * M[~same_track].sum() / 2
    mean_ms = A2.sum() / 2
    sigma = 0.5 * np.sqrt(var_ms) / mean_ms                   # of a_w, relative
    W = weighting_filter("Wk", 1 / dt)
    bias_filter = np.max(np.abs(np.abs(W.frequency_response(f)) / np.abs(response("Wk", f)) - 1))
    assert 0.005 < sigma < 0.05
    assert abs(a_time / a_spec - 1) < 3 * sigma + bias_filter + hold, (a_time / a_spec, sigma)
    # the ensemble mean of the realisation's construction is the spectral integral
    assert np.sqrt(mean_ms) == pytest.approx(a_spec, rel=2e-3)


# -- several axes ----------------------------------------------------------------------

def test_total_values_use_the_standards_factors():
    """ISO 2631-1: seated health k_x = k_y = 1.4, k_z = 1 (7.2.3); comfort 1, 1, 1 at
    the seat surface with rotations 0.63, 0.4, 0.2 m/rad (8.2.3); a_v is the root sum
    of squares of k a_w, VDV_total the fourth root of the sum of (k VDV)^4."""
    assert FACTORS["health"]["seat"] == {"x": 1.4, "y": 1.4, "z": 1.0}
    assert FACTORS["comfort"]["seat"] == {"x": 1.0, "y": 1.0, "z": 1.0, "rx": 0.63,
                                          "ry": 0.4, "rz": 0.2}
    fs = 1000.0
    rng = np.random.default_rng(3)
    a = {"x": rng.standard_normal(20000), "y": 0.5 * rng.standard_normal(20000),
         "z": 2 * rng.standard_normal(20000), "rx": 0.1 * rng.standard_normal(20000)}
    comfort = evaluate_axes(a, fs, "comfort", skip_s=2)
    k = {"x": 1.0, "y": 1.0, "z": 1.0, "rx": 0.63}
    assert comfort.weightings == {"x": "Wd", "y": "Wd", "z": "Wk", "rx": "We"}
    expect = np.sqrt(sum((k[ax] * float(evaluate(a[ax], fs, comfort.weightings[ax],
                                                         skip_s=2).a_w)) ** 2 for ax in a))
    assert float(comfort.a_v_mps2) == pytest.approx(expect, rel=1e-12)
    vdv = sum((k[ax] * float(comfort.axes[ax].vdv)) ** 4 for ax in a) ** 0.25
    assert float(comfort.vdv_total_mps175) == pytest.approx(vdv, rel=1e-12)
    health = evaluate_axes({ax: a[ax] for ax in "xyz"}, fs, "health", skip_s=2)
    h = np.sqrt(sum((f * float(health.axes[ax].a_w)) ** 2
                    for ax, f in (("x", 1.4), ("y", 1.4), ("z", 1.0))))
    assert float(health.a_v_mps2) == pytest.approx(h, rel=1e-12)
    with pytest.raises(InputError, match="axis 'rx' has no multiplying factor for the health"):
        evaluate_axes(a, fs, "health")


@pytest.mark.parametrize("call, match", [
    (lambda: evaluate(np.zeros(300), 500.0, "Wk"), r"the record lasts 0.6 s; the running RMS"),
    (lambda: evaluate(np.zeros(3000), 500.0, "Wk", skip_s=5.5), r"after skip_s = 5.5 s"),
    (lambda: evaluate(np.r_[np.zeros(2000), np.nan], 500.0, "Wk"), "non-finite"),
    (lambda: evaluate(np.zeros(3000), 100.0, "Wk"), r"needs records sampled at >= 367 Hz"),
    (lambda: evaluate(np.zeros(3000), 500.0, "W9"), "weighting is 'W9'"),
    (lambda: evaluate(np.zeros(3000), 500.0, "Wk", skip_s=-1), "skip_s is -1"),
    (lambda: evaluate_axes({"q": np.zeros(3000)}, 500.0), "axis 'q' has no multiplying"),
    (lambda: evaluate_axes({"z": np.zeros(3000)}, 500.0, location="roof"), "location is 'roof'"),
    (lambda: evaluate_axes({"z": np.zeros(3000)}, 500.0, evaluation="joy"), "evaluation is"),
    (lambda: evaluate_axes({}, 500.0), "at least one axis"),
])
def test_bad_input(call, match):
    with pytest.raises(InputError, match=match):
        call()


def test_a_silent_record_is_not_shocking():
    m = evaluate(np.zeros(2000), 500.0, "Wk")
    assert float(m.a_w) == 0.0 and float(m.crest_factor) == 0.0 and m.basic_method_sufficient
