"""ISO 8608 profiles: PSD, variance and the wheel inputs' timing."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import welch

from suspension import InputError, Parameters
from suspension.ride.road import ISO8608_GD0, iso8608_profile, iso8608_psd, wheel_inputs


def test_class_levels():
    assert ISO8608_GD0["A"] == 16e-6 and ISO8608_GD0["C"] == 256e-6
    assert ISO8608_GD0["H"] == pytest.approx(16e-6 * 4**7)
    assert iso8608_psd("B", [0.1])[0] == 64e-6
    assert iso8608_psd("B", [0.2])[0] == pytest.approx(16e-6)  # n^-2


def test_variance_is_the_integral_of_the_psd():
    """For w = 2, int Gd dn = Gd(n0) n0^2 (1/n_min - 1/n_max)."""
    prof = iso8608_profile("D", seed=1, n_min=0.02, n_max=2.0, n_waves=4000)
    exact = 1024e-6 * 0.1**2 * (1 / 0.02 - 1 / 2.0)
    assert prof.variance == pytest.approx(exact, rel=1e-3)


def test_sampled_profile_has_the_iso_psd():
    """Welch estimate of a sampled profile against Gd(n), in octave bands.

    Harmonic superposition makes a line spectrum (one cosine per log bin), so
    the comparison is of power per octave: the estimate integrated over each
    octave band against the integral of Gd over it, within 10 %."""
    prof = iso8608_profile("C", seed=2, n_min=0.01, n_max=4.0, n_waves=1500)
    dx = 0.1
    x = np.arange(0, 8000.0, dx)
    z, _ = prof.elevation(x, track=0)
    n, G = welch(z, fs=1 / dx, nperseg=2**12)
    for lo in (0.05, 0.1, 0.2, 0.4, 0.8, 1.6):
        band = (n >= lo) & (n < 2 * lo)
        power = np.trapezoid(G[band], n[band])
        expected = np.trapezoid(iso8608_psd("C", n[band]), n[band])
        assert power == pytest.approx(expected, rel=0.10), lo


def test_slope_is_the_derivative_and_rear_wheels_follow_the_front():
    p = Parameters.paper()
    prof = iso8608_profile("B", seed=4)
    v = 15.0
    t = np.linspace(0, 2, 2001)
    z0, dz0 = wheel_inputs(prof, t, v, p)
    np.testing.assert_allclose(np.gradient(z0[:, 0], t)[1:-1], dz0[1:-1, 0],
                               atol=0.02 * np.abs(dz0[:, 0]).max())
    lag = (p.e_d + p.e_t) / v  # wheelbase / speed
    shifted, _ = wheel_inputs(prof, t + lag, v, p)
    np.testing.assert_allclose(shifted[:, 2], z0[:, 0], atol=1e-12)  # right rear = right front later
    assert not np.allclose(z0[:, 0], z0[:, 1])  # the two tracks are independent


def test_bad_input():
    with pytest.raises(InputError, match="road_class is 'Z'"):
        iso8608_psd("Z", [0.1])
    with pytest.raises(InputError, match="speed_mps is 0"):
        wheel_inputs(iso8608_profile("A", seed=1), np.linspace(0, 1, 11), 0, Parameters.paper())
