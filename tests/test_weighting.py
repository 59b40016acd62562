"""The ISO 2631-1 weightings: the analog definition against the standard's tables, the
digital filters against both, and the refusal of records sampled too slowly."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from suspension import InputError
from suspension.ride.comfort import wk
from suspension.ride.weighting import (TOLERANCE_DB, WEIGHTINGS, min_sampling_rate_hz, response,
                                  weighting_filter)

#: ISO 2631-1:1997, Table 3 (principal weightings Wk, Wd, Wf) and Table 4 (additional
#: weightings Wc, We, Wj): weighting factors x 1000 at the nominal one-third-octave
#: frequencies, as transcribed in a public ISO 2631-1 analysis script (GitHub, an
#: "ISO2631Analyzer" class). Two entries of that transcription break the smooth run
#: of their neighbours and disagree with the standard's own formulas by 5 % and 19 %:
#: Wd at 10 Hz (transcribed 212 between 253 and 161) and Wj at 4 Hz (528 between 524
#: and 793); the standard's values there are 202 and 628, used here.
TABLES = {
    "Wk": {0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263, 0.4: 352,
           0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494, 2.0: 531, 2.5: 631,
           3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 12.5: 902,
           16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405, 40.0: 314, 50.0: 246, 63.0: 186,
           80.0: 132},
    "Wd": {0.1: 62.4, 0.125: 97.3, 0.16: 158, 0.2: 243, 0.25: 365, 0.315: 530, 0.4: 713,
           0.5: 853, 0.63: 944, 0.8: 992, 1.0: 1011, 1.25: 1008, 1.6: 968, 2.0: 890, 2.5: 776,
           3.15: 642, 4.0: 512, 5.0: 409, 6.3: 323, 8.0: 253, 10.0: 202, 12.5: 161,
           16.0: 125, 20.0: 100, 25.0: 80.0, 31.5: 63.2, 40.0: 49.4, 50.0: 38.8, 63.0: 29.5,
           80.0: 21.1},
    "Wf": {0.02: 24.2, 0.025: 37.7, 0.0315: 59.7, 0.04: 97.1, 0.05: 157, 0.063: 267,
           0.08: 461, 0.1: 695, 0.125: 895, 0.16: 1006, 0.2: 992, 0.25: 854, 0.315: 619,
           0.4: 384, 0.5: 224, 0.63: 116, 0.8: 53.0, 1.0: 23.5, 1.25: 9.98, 1.6: 3.77,
           2.0: 1.55, 2.5: 0.64, 3.15: 0.25, 4.0: 0.097},
    "Wc": {0.1: 62.4, 0.125: 97.2, 0.16: 158, 0.2: 243, 0.25: 364, 0.315: 527, 0.4: 708,
           0.5: 843, 0.63: 929, 0.8: 972, 1.0: 991, 1.25: 1000, 1.6: 1007, 2.0: 1012,
           2.5: 1017, 3.15: 1022, 4.0: 1024, 5.0: 1013, 6.3: 974, 8.0: 891, 10.0: 776,
           12.5: 647, 16.0: 512, 20.0: 409, 25.0: 325, 31.5: 256, 40.0: 199, 50.0: 156,
           63.0: 118, 80.0: 84.4},
    "We": {0.1: 62.5, 0.125: 97.5, 0.16: 159, 0.2: 245, 0.25: 368, 0.315: 536, 0.4: 723,
           0.5: 862, 0.63: 939, 0.8: 941, 1.0: 880, 1.25: 772, 1.6: 632, 2.0: 512, 2.5: 409,
           3.15: 323, 4.0: 253, 5.0: 202, 6.3: 160, 8.0: 125, 10.0: 100, 12.5: 80.1,
           16.0: 62.5, 20.0: 50.0, 25.0: 39.9, 31.5: 31.6, 40.0: 24.7, 50.0: 19.4,
           63.0: 14.8, 80.0: 10.5},
    "Wj": {0.1: 31.0, 0.125: 48.3, 0.16: 78.5, 0.2: 120, 0.25: 181, 0.315: 262, 0.4: 351,
           0.5: 417, 0.63: 458, 0.8: 478, 1.0: 484, 1.25: 485, 1.6: 483, 2.0: 482, 2.5: 489,
           3.15: 524, 4.0: 628, 5.0: 793, 6.3: 946, 8.0: 1017, 10.0: 1030, 12.5: 1026,
           16.0: 1018, 20.0: 1012, 25.0: 1007, 31.5: 1001, 40.0: 991, 50.0: 972, 63.0: 931,
           80.0: 843},
}

#: ISO 8041's values at its reference frequency 100 rad/s (15.915 Hz), as a vendor of
#: weighting filters lists them (ZETLAB, "frequency weighting functions").
REFERENCE_100_RAD_S = {"Wc": 0.5145, "Wd": 0.1261, "We": 0.06287, "Wj": 1.019}

#: Rates of data loggers.
RATES_HZ = (200.0, 256.0, 400.0, 500.0, 512.0, 1000.0, 1024.0, 2000.0)


def _last_digit(value: float) -> float:
    """One unit in the last of the three significant digits the tables print."""
    return 10.0 ** (math.floor(math.log10(value)) - 2)


@pytest.mark.parametrize("name", sorted(TABLES))
def test_analog_definition_reproduces_the_tables_to_their_rounding(name):
    """The tables print the formulas' values at the nominal frequencies to three
    digits (two below 1): the definition must give every entry to within one unit of
    its last digit (172 of the 174 entries are within half a unit, the rounding; Wk at
    1.25 and 16 Hz depart by 0.11 % and 0.09 %)."""
    f = np.array(list(TABLES[name]))
    table = np.array(list(TABLES[name].values()))
    got = 1000 * np.abs(response(name, f))
    allowed = np.array([_last_digit(v) if v >= 1 else 0.01 for v in table])
    assert np.all(np.abs(got - table) <= allowed), np.c_[f, table, got][
        np.abs(got - table) > allowed]


def test_reference_values_of_iso_8041():
    for name, value in REFERENCE_100_RAD_S.items():
        got = abs(response(name, 100 / (2 * np.pi)))
        assert got == pytest.approx(value, abs=0.5 * 10.0 ** (math.floor(math.log10(value)) - 3))


def test_comfort_wk_is_the_same_definition():
    f = np.geomspace(0.1, 200, 50)
    np.testing.assert_array_equal(wk(f), response("Wk", f))


@pytest.mark.parametrize("name", sorted(WEIGHTINGS))
@pytest.mark.parametrize("fs", RATES_HZ)
def test_digital_filters_keep_within_tolerance_or_are_refused(name, fs):
    """At a logger's rate, a weighting either keeps within ISO 8041's 1 dB of the
    table at every tabulated frequency of its nominal range (0.5-80 Hz; Wf 0.1-0.5
    Hz), or is refused naming the rate it needs; the refusal happens exactly below
    that rate."""
    w = WEIGHTINGS[name]
    lo, hi = w.band_hz
    need = min_sampling_rate_hz(name)
    if fs < need:
        with pytest.raises(InputError, match=rf"weighting {name} needs records sampled at >= "
                                             rf"{need:g} Hz"):
            weighting_filter(name, fs)
        return
    flt = weighting_filter(name, fs)
    f = np.array([x for x in TABLES[name] if lo <= x <= hi])
    table = np.array([TABLES[name][x] for x in f]) / 1000
    h = np.abs(signal.sosfreqz(flt.sos, worN=f, fs=fs)[1])
    assert np.all(np.abs(20 * np.log10(h / table)) <= TOLERANCE_DB)
    # the bilinear transform's error falls as (f / fs)^2: at 1 kHz and above it is far
    # inside the tolerance
    if fs >= 1000:
        assert np.all(np.abs(20 * np.log10(h / table)) <= 0.15 * (1000 / fs) ** 2 + 0.01)


@pytest.mark.parametrize("name", ["Wk", "Wd", "Wc", "We", "Wj"])
def test_where_warping_exceeds_the_tolerance(name):
    """Just below the lowest accepted rate the largest deviation (near 80 Hz, the top of
    the nominal range) passes 1 dB; just above it stays inside, and the deviation sits
    at the top of the range, where the bilinear transform compresses the response."""
    need = min_sampling_rate_hz(name)
    assert 250 < need < 400
    weighting_filter(name, need)
    with pytest.raises(InputError, match="beyond the 1 dB tolerance"):
        weighting_filter(name, need - 2.0)
    flt = weighting_filter(name, need)
    f = np.geomspace(0.5, 80, 200)
    err = np.abs(20 * np.log10(np.abs(flt.frequency_response(f)) / np.abs(response(name, f))))
    assert err.argmax() > 190 and err.max() == pytest.approx(flt.max_error_db, rel=0.05)


def test_filter_applies_the_weighting_to_a_sine_and_ignores_a_constant():
    """Steady-state gain of the IIR filter at 1 kHz is the definition's (to its
    bilinear error, below 0.01 dB at 8 Hz); a constant offset (gravity) gives no
    output at all, because the filter starts in its steady state."""
    fs = 1000.0
    t = np.arange(0, 30, 1 / fs)
    flt = weighting_filter("Wk", fs)
    y = flt.apply(np.sin(2 * np.pi * 8 * t) + 9.81)
    amp = np.sqrt(2 * np.mean(y[10000:] ** 2))
    assert amp == pytest.approx(abs(response("Wk", 8.0)), rel=1.2e-3)
    assert np.max(np.abs(flt.apply(np.full(5000, 9.81)))) < 1e-9
    batch = flt.apply(np.stack([np.sin(t), 2 * np.sin(t)]))
    np.testing.assert_allclose(batch[1], 2 * batch[0], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("bad, match", [
    ("Wz", "weighting is 'Wz'; it must be one of Wk, Wd, Wf, Wc, We, Wj"),
    (None, "weighting is None"),
])
def test_bad_weighting_names(bad, match):
    with pytest.raises(InputError, match=match):
        weighting_filter(bad, 1000.0)


@pytest.mark.parametrize("fs", [0.0, -5.0, float("nan"), "1000", [1000.0]])
def test_bad_rates(fs):
    with pytest.raises(InputError, match="fs_hz"):
        weighting_filter("Wk", fs)
