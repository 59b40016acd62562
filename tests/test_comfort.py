"""ISO 2631-1 comfort: Wk against the standard's table, and time vs frequency domain."""

from __future__ import annotations

import numpy as np
import pytest

from suspension import InputError, Parameters, transient
from suspension.ride.comfort import reaction, ride_comfort, seat_acceleration, weighted_rms, wk
from suspension.ride.road import iso8608_profile, wheel_inputs


def test_wk_matches_the_iso_2631_table():
    """ISO 2631-1 Table 3 values of Wk (x 1000), computed there from the same filter."""
    f = [0.5, 1.0, 2.0, 4.0, 5.0, 6.3, 8.0, 10.0, 16.0, 20.0, 31.5]
    table = np.array([418, 482, 531, 967, 1039, 1054, 1036, 988, 768, 636, 405]) / 1000
    np.testing.assert_allclose(np.abs(wk(f)), table, rtol=2e-3)


def test_weighted_rms_of_a_sine_is_wk_times_its_rms():
    dt = 1e-3
    t = np.arange(0, 20.0, dt)
    for f0 in (1.0, 5.0, 16.0):
        a = 2.0 * np.sin(2 * np.pi * f0 * t)
        assert weighted_rms(a, dt) == pytest.approx(np.sqrt(2) * abs(wk(f0)), rel=1e-3)


def test_time_domain_and_stationary_frequency_domain_agree():
    """Drives over ISO 8608 class C roads at 20 m/s, simulated in the time domain
    (four 60 s realisations), against the stationary spectral result for the same
    class and band, at the CG and at an off-centre seat.

    A realisation's RMS over T seconds scatters by about 1 / (2 sqrt(B T)), B the
    effective bandwidth (int S)^2 / int S^2 of the weighted acceleration PSD; the
    mean of four must lie within three of its standard errors."""
    p = Parameters.paper()
    v, f_lo, f_hi, skip = 20.0, 0.3, 50.0, 10.0
    t = np.arange(0.0, 60.0 + 1e-9, 0.002)
    seats = [(0.0, 0.0), (1.0, 0.5)]
    ratios = {seat: [] for seat in seats}
    for seed in range(1, 5):
        prof = iso8608_profile("C", seed=seed, n_min=f_lo / v, n_max=f_hi / v, n_waves=500)
        z0, dz0 = wheel_inputs(prof, t, v, p)
        r = transient(p, t, U0="static", z0=z0, dz0=dz0, derivatives=True)
        for seat in seats:
            ratios[seat].append(weighted_rms(seat_acceleration(r.ddU, *seat), 0.002, skip))
    for seat in seats:
        c = ride_comfort(p, "C", v, seat_xy_m=seat, freqs_hz=np.geomspace(f_lo, f_hi, 4000))
        B = np.trapezoid(c.psd_weighted, c.freqs_hz) ** 2 / np.trapezoid(c.psd_weighted**2, c.freqs_hz)
        sigma = 0.5 / np.sqrt(B * (t[-1] - skip))
        mean = np.mean(ratios[seat]) / float(c.a_w)
        assert abs(mean - 1) < 3 * sigma / np.sqrt(4), (seat, mean, sigma)


def test_batched_comfort_and_physics():
    p = Parameters.paper()
    base = ride_comfort(p, "C", 20.0).a_w
    assert ride_comfort(p, "D", 20.0).a_w == pytest.approx(2 * base, rel=1e-9)  # 4x PSD
    soft = ride_comfort(p.replace(**{f"K_{c}": 0.5 * p.K_dd for c in ("dd", "di", "td", "ti")}),
                        "C", 20.0).a_w
    assert soft < base  # softer springs: a smoother ride
    many = ride_comfort(p.replace(K_dd=[1.2e5, p.K_dd, 2.0e5]), "C", 20.0)
    assert many.a_w.shape == (3,) and many.a_w[1] == pytest.approx(float(base), rel=1e-9)
    assert reaction(0.2) == "not uncomfortable" and reaction(1.2) == "uncomfortable"


def test_bad_input():
    with pytest.raises(InputError, match="speed_mps is -1"):
        ride_comfort(Parameters.paper(), "C", -1)
    with pytest.raises(InputError, match="skip_s is 30"):
        weighted_rms(np.zeros(100), 0.01, skip_s=30)


@pytest.mark.parametrize(
    "a_w, message",
    [
        (float("nan"), r"a_w is nan; it must be finite"),
        (float("inf"), r"a_w is inf; it must be finite"),
        (-0.1, r"a_w is -0.1 m/s\^2; it must be a weighted RMS acceleration in m/s\^2, a finite "
               r"number >= 0"),
        ("0.2", r"a_w is '0.2'; .*not a string"),
        (True, r"a_w is True; .*not a boolean"),
        (None, r"a_w is None; .*not None"),
        ([0.2], r"a_w has shape \(1,\)"),
        (0.2 + 0j, r"not complex numbers"),
    ],
)
def test_reaction_refuses_what_is_not_an_acceleration(a_w, message):
    """Issue 10: reaction(nan) used to answer "extremely uncomfortable"."""
    with pytest.raises(InputError, match=message):
        reaction(a_w)


def test_reaction_takes_numpy_numbers_and_zero():
    assert reaction(np.float64(0.7)) == "fairly uncomfortable"
    assert reaction(np.array(0.1)) == reaction(0) == "not uncomfortable"
    assert reaction(1e9) == "extremely uncomfortable"


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"speed_mps": "20"}, r"speed_mps is '20'; .*not a string"),
        ({"speed_mps": True}, r"speed_mps is True; .*not a boolean"),
        ({"speed_mps": float("nan")}, r"speed_mps is nan; it must be finite"),
        ({"road_class": ["C"]}, r"road_class is \['C'\]; it must be one of A..H"),
        ({"road_class": "Z"}, r"road_class is 'Z'"),
        ({"seat_xy_m": ("0", "0")}, r"seat_xy_m is \('0', '0'\)"),
        ({"seat_xy_m": (0.0, 0.0, 0.0)}, r"seat_xy_m is \(0.0, 0.0, 0.0\); it must be two finite"),
        ({"waviness": "2"}, r"waviness is '2'"),
        ({"waviness": -1.0}, r"waviness is -1; the ISO 8608 exponent w must be > 0"),
        ({"freqs_hz": np.geomspace(80, 0.3, 50)}, r"freqs_hz must be strictly increasing"),
        ({"freqs_hz": ["1", "2"]}, r"freqs_hz is \['1', '2'\]"),
    ],
)
def test_ride_comfort_refuses_numbers_as_text_and_other_bad_input(kwargs, message):
    args = {"road_class": "C", "speed_mps": 20.0, **kwargs}
    with pytest.raises(InputError, match=message):
        ride_comfort(Parameters.paper(), **args)


def test_weighted_rms_and_seat_acceleration_check_their_input():
    with pytest.raises(InputError, match=r"dt is '0.01'"):
        weighted_rms(np.zeros(100), "0.01")
    with pytest.raises(InputError, match=r"a holds a non-finite value"):
        weighted_rms(np.full(100, np.nan), 0.01)
    with pytest.raises(InputError, match=r"a has shape \(\); its last axis must hold at least 2"):
        weighted_rms(1.0, 0.01)
    with pytest.raises(InputError, match=r"skip_s is 'x'"):
        weighted_rms(np.zeros(100), 0.01, skip_s="x")
    with pytest.raises(InputError, match=r"ddU has shape \(10, 6\)"):
        seat_acceleration(np.zeros((10, 6)), 0.0, 0.0)
    with pytest.raises(InputError, match=r"x_m is '1'"):
        seat_acceleration(np.zeros((10, 7)), "1", 0.0)
