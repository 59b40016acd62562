"""Seat accelerations of the platform (ISO 8855 axes, gravity in a tilted seat) against
finite rotations differentiated numerically, and the seat-vibration analysis: a bump's
VDV with a band from the Monte Carlo engine."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from suspension import (PAPER_VARIABLES, InputError, Parameters, ProbabilisticModel, monte_carlo,
                        transient)
from suspension.ride.seat import SeatVibrationAnalysis, seat_accelerations
from suspension.solvers.transient import TransientResult


def _motion(t, eps):
    """Small prescribed motion: heave, roll and pitch with their derivatives."""
    w1, w2, w3 = 2 * np.pi * 1.3, 2 * np.pi * 2.1, 2 * np.pi * 0.7
    U = np.zeros((t.size, 7))
    dU, ddU = np.zeros_like(U), np.zeros_like(U)
    for k, (amp, w, phase) in {4: (0.02, w3, 0.3), 5: (eps, w1, 0.0), 6: (eps, w2, 1.0)}.items():
        U[:, k] = amp * np.sin(w * t + phase)
        dU[:, k] = amp * w * np.cos(w * t + phase)
        ddU[:, k] = -amp * w**2 * np.sin(w * t + phase)
    return U, dU, ddU


def test_seat_accelerations_against_finite_rotations():
    """The plate's rotation is roll phi_xx about the road's x, then pitch phi_yy about
    the rolled y (derive/platform.py): R = R_x(phi) R_y(theta). The seat point's position
    u_ss e_z + R (x, y, h), differentiated twice by central differences, is the
    kinematic acceleration; R^T (a + g e_z) - g e_z is what a seat accelerometer reads.
    The small-angle formulas must agree to second order in the angles (eps = 1e-3 rad:
    differences of order eps^2 (g + h w^2), a thousandth of the signals)."""
    p = Parameters.paper()
    dt, eps, x, y, h = 1e-4, 1e-3, 0.9, -0.4, 0.75
    t = np.arange(0.0, 2.0, dt)
    U, dU, ddU = _motion(t, eps)
    res = TransientResult(t=t, U=U, dU=dU, ddU=ddU, U_static=np.zeros(7), part="full")
    R = Rotation.from_euler("x", U[:, 5, None]) * Rotation.from_euler("y", U[:, 6, None])
    pos = R.apply(np.array([x, y, h])) + np.c_[np.zeros((t.size, 2)), U[:, 4]]
    acc = (pos[2:] - 2 * pos[1:-1] + pos[:-2]) / dt**2                   # road frame
    g = p.g
    spec = R[1:-1].inv().apply(acc + [0.0, 0.0, g]) - [0.0, 0.0, g]      # seat frame
    kin = seat_accelerations(res, p, (x, y), h_seat_m=h, gravity=False)
    meas = seat_accelerations(res, p, (x, y), h_seat_m=h, gravity=True)
    scale = eps * (g + h * (2 * np.pi * 2.1) ** 2)
    for k, name in enumerate(("x_mps2", "y_mps2", "z_mps2")):
        ours_kin = getattr(kin, name)[1:-1]
        ours_meas = getattr(meas, name)[1:-1]
        assert np.max(np.abs(ours_kin - acc[:, k])) < 5 * eps * scale, name
        assert np.max(np.abs(ours_meas - spec[:, k])) < 5 * eps * scale, name
        assert np.max(np.abs(spec[:, k])) > 0.3 * scale or k == 2
    # gravity is what makes the lateral record: g phi_xx against -h phi_xx''
    assert np.max(np.abs(meas.y_mps2 - kin.y_mps2)) == pytest.approx(g * eps, rel=1e-3)
    np.testing.assert_array_equal(kin.rx_radps2, ddU[:, 5])


def test_seat_variant_takes_the_occupant_vertically():
    p = Parameters.paper().with_seat()
    t = np.arange(0.0, 1.0, 0.002)
    r = transient(p, t, U0="static", loads={"F_ss": 1e4}, derivatives=True)
    acc = seat_accelerations(r, p, h_seat_m=0.5)
    np.testing.assert_array_equal(acc.z_mps2, r.ddU[:, 7])
    assert acc.point_m[:2] == (p.x_seat, p.y_seat)
    with pytest.raises(InputError, match="sits at \\(x_seat, y_seat\\)"):
        seat_accelerations(r, p, (0.0, 0.0))
    with pytest.raises(InputError, match="derivatives=True"):
        seat_accelerations(transient(p, t), p)


def _bump(t, height=0.03, start=0.5, length_s=0.1, delay_s=0.1):
    """A half-cosine bump under the front wheels, then the rear ones; the left wheels
    meet half of it (so the platform rolls too)."""
    z0 = np.zeros((t.size, 4))
    for k, lag, share in ((0, 0.0, 1.0), (1, 0.0, 0.5), (2, delay_s, 1.0), (3, delay_s, 0.5)):
        s = (t - start - lag) / length_s
        inside = (s >= 0) & (s <= 1)
        z0[inside, k] = share * height * 0.5 * (1 - np.cos(2 * np.pi * s[inside]))
    return z0


def test_a_bump_scales_linearly_and_nonlinear_agrees_for_small_bumps():
    """The linear model's seat records are linear in the road, gravity term included
    (the static tilt is a constant the weighting removes): twice the bump, twice every
    a_w, VDV and MTVV, the same crest factors. The nonlinear model with linear
    elements differs by its kinematics only: for a 1 cm bump by well under 1 %."""
    p = Parameters.paper()
    t = np.arange(0.0, 4.0, 0.002)
    kw = dict(seat_xy_m=(0.6, 0.4), h_seat_m=0.8, axes=("x", "y", "z", "rx", "ry"))
    one = SeatVibrationAnalysis(t, z0=_bump(t, 0.01), **kw).evaluate(p)[0][0, 0]
    two = SeatVibrationAnalysis(t, z0=_bump(t, 0.02), **kw).evaluate(p)[0][0, 0]
    comps = SeatVibrationAnalysis(t, z0=_bump(t), **kw).components
    crest = np.array([c.startswith("crest") for c in comps])
    np.testing.assert_allclose(two[~crest], 2 * one[~crest], rtol=1e-7)
    np.testing.assert_allclose(two[crest], one[crest], rtol=1e-7)
    nl = SeatVibrationAnalysis(t, z0=_bump(t, 0.01), model="nonlinear", **kw).evaluate(p)[0]
    np.testing.assert_allclose(nl[0, 0], one, rtol=5e-3)


def test_monte_carlo_gives_a_bump_vdv_with_a_band():
    """40 samples of the paper's dispersions (delta = 0.05 on V1-V16): the engine's
    responses are the analysis's own for each sample, the band holds the nominal VDV,
    and the band has a width (the parameters scatter)."""
    p = Parameters.paper()
    t = np.arange(0.0, 3.0, 0.002)
    analysis = SeatVibrationAnalysis(t, z0=_bump(t), seat_xy_m=(0.5, 0.3), h_seat_m=0.8)
    model = ProbabilisticModel(p, dict.fromkeys(PAPER_VARIABLES, 0.05))
    r = monte_carlo(model, analysis, 40, seed=2, keep_responses=True, progress=False)
    k = analysis.components.index("vdv_z")
    assert r.kind == "seat_vibration" and r.units[k] == "m/s^1.75"
    assert r.band_low[0, k] < r.nominal[0, k] < r.band_high[0, k]
    assert r.band_high[0, k] - r.band_low[0, k] > 0.02 * r.nominal[0, k]
    again = analysis.evaluate(model.sample(3, seed=2))[0]
    np.testing.assert_allclose(np.asarray(r.responses[:3]), again, rtol=1e-10)


@pytest.mark.parametrize("kwargs, match", [
    (dict(axes=("q",)), "axes holds 'q'"),
    (dict(axes=()), "axes is \\(\\)"),
    (dict(evaluation="health", axes=("rx",)), "health evaluation at the seat weights x, y, z"),
    (dict(gravity="yes"), "gravity is 'yes'"),
    (dict(h_seat_m=float("nan")), "h_seat_m is nan"),
    (dict(seat_xy_m=(1.0,)), "seat_xy_m is \\(1.0,\\)"),
    (dict(skip_s=2.5), "the running RMS needs at least 1 s"),
])
def test_bad_settings(kwargs, match):
    t = np.arange(0.0, 3.0, 0.002)
    with pytest.raises(InputError, match=match):
        SeatVibrationAnalysis(t, **kwargs)


def test_a_grid_too_coarse_for_the_weighting_is_refused():
    t = np.arange(0.0, 3.0, 0.005)  # 200 Hz
    with pytest.raises(InputError, match="weighting Wd needs records sampled at >= 370 Hz"):
        SeatVibrationAnalysis(t)
