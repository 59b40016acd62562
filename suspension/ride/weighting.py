"""The frequency weightings of ISO 2631-1, as analog transfer functions and as the
IIR filters that apply them to sampled records.

Each weighting is a product of second-order sections in ``s = 2 pi i f``
(ISO 2631-1:1997 Annex A, with the parameters as ISO 8041 tabulates them):

* band limiting, a 2nd-order Butterworth high-pass at ``f1`` and low-pass at ``f2``
  (``Q = 1/sqrt(2)``);
* the acceleration-velocity transition
  ``(1 + s / w3) / (1 + s / (Q4 w4) + s^2 / w4^2)``;
* the upward step
  ``(w5 / w6)^2 (1 + s / (Q5 w5) + s^2 / w5^2) / (1 + s / (Q6 w6) + s^2 / w6^2)``.

:func:`analog_sections` is the one definition of each weighting: the spectral ride
measures (:func:`suspension.ride.comfort.wk`) evaluate it on a frequency grid
(:func:`response`), and :func:`weighting_filter` turns the same sections into a
digital filter for a sampling rate by the bilinear transform, every corner
frequency prewarped (``f -> fs/pi tan(pi f / fs)``) so that it falls where the
standard puts it. The bilinear transform still compresses the response towards
the Nyquist frequency (the low-pass at 100 Hz of Wk, Wd, Wc, We, Wj reaches zero
there instead of at infinity), so a record sampled too slowly cannot be weighted
within tolerance: :func:`weighting_filter` refuses it, naming the lowest rate that
works (:func:`min_sampling_rate_hz`: 367 Hz for Wk, 369-370 Hz for Wd, Wc and We,
274 Hz for Wj, any logger's rate for Wf).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from suspension.errors import InputError
from suspension.model.parameters import real_array, show

INF = math.inf
_Q_BUTTERWORTH = 1 / math.sqrt(2)

#: Largest deviation of a digital weighting from its analog definition over the
#: weighting's nominal frequency range, dB: the +-1 dB that ISO 8041 allows a
#: human-vibration meter's frequency weighting inside that range.
TOLERANCE_DB = 1.0


@dataclass(frozen=True)
class Weighting:
    """The parameters of one ISO 2631-1 frequency weighting (ISO 8041's values).

    Attributes
    ----------
    name : str
    f1_hz, f2_hz : float
        High-pass and low-pass corners of the band limiting, Hz.
    f3_hz, f4_hz, q4 : float
        Acceleration-velocity transition (``inf``: none), Hz.
    f5_hz, q5, f6_hz, q6 : float
        Upward step (``inf``: none), Hz.
    band_hz : (float, float)
        Nominal frequency range of ISO 2631-1 (0.5-80 Hz; 0.1-0.5 Hz for Wf), over
        which a digital realisation must keep within :data:`TOLERANCE_DB`.
    use : str
        What the standard applies it to.
    """

    name: str
    f1_hz: float
    f2_hz: float
    f3_hz: float
    f4_hz: float
    q4: float
    f5_hz: float
    q5: float
    f6_hz: float
    q6: float
    band_hz: tuple[float, float]
    use: str


#: ISO 2631-1's weightings by name (parameters of ISO 8041 / ISO 2631-1 Table A.2).
WEIGHTINGS: dict[str, Weighting] = {w.name: w for w in (
    Weighting("Wk", 0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, (0.5, 80.0),
              "vertical (z) at the seat surface, standing, feet; health and comfort"),
    Weighting("Wd", 0.4, 100.0, 2.0, 2.0, 0.63, INF, 1.0, INF, 1.0, (0.5, 80.0),
              "horizontal (x, y) at the seat surface and standing; y, z at the backrest"),
    Weighting("Wf", 0.08, 0.63, INF, 0.25, 0.86, 0.0625, 0.80, 0.10, 0.80, (0.1, 0.5),
              "vertical (z), motion sickness"),
    Weighting("Wc", 0.4, 100.0, 8.0, 8.0, 0.63, INF, 1.0, INF, 1.0, (0.5, 80.0),
              "fore-and-aft (x) at the backrest"),
    Weighting("We", 0.4, 100.0, 1.0, 1.0, 0.63, INF, 1.0, INF, 1.0, (0.5, 80.0),
              "rotational (roll, pitch, yaw) at the seat"),
    Weighting("Wj", 0.4, 100.0, INF, INF, 1.0, 3.75, 0.91, 5.32, 0.91, (0.5, 80.0),
              "vertical under the head of a recumbent person"),
)}


def check_weighting(name: Any) -> Weighting:
    """The :class:`Weighting` called ``name``, else InputError listing the names."""
    if not isinstance(name, str) or name not in WEIGHTINGS:
        raise InputError(f"weighting is {show(name)}; it must be one of "
                         f"{', '.join(WEIGHTINGS)} (ISO 2631-1)")
    return WEIGHTINGS[name]


def analog_sections(name: str, warp=None) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """The weighting ``name`` as second-order sections ``(b, a)`` in ``s`` (rad/s),
    coefficients highest power first; their product is the weighting.

    ``warp(f_hz) -> rad/s`` maps each corner frequency (default ``2 pi f``); the
    digital filters pass the bilinear transform's prewarping here.

    Examples
    --------
    >>> [(b.tolist(), a.round(3).tolist()) for b, a in analog_sections("Wd")][2]
    ([0.0, 0.07957747154594767, 1.0], [0.006, 0.126, 1.0])
    """
    w = check_weighting(name)
    omega = (lambda f: 2 * math.pi * f) if warp is None else warp
    w1, w2 = omega(w.f1_hz), omega(w.f2_hz)
    q = _Q_BUTTERWORTH
    sections = [(np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / q, w1**2])),
                (np.array([0.0, 0.0, w2**2]), np.array([1.0, w2 / q, w2**2]))]
    if math.isfinite(w.f4_hz):
        w4 = omega(w.f4_hz)
        num = [0.0, 0.0, 1.0] if not math.isfinite(w.f3_hz) else [0.0, 1 / omega(w.f3_hz), 1.0]
        sections.append((np.array(num), np.array([1 / w4**2, 1 / (w.q4 * w4), 1.0])))
    if math.isfinite(w.f5_hz):
        w5, w6 = omega(w.f5_hz), omega(w.f6_hz)
        # (w5/w6)^2 (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2), monic form
        sections.append((np.array([1.0, w5 / w.q5, w5**2]), np.array([1.0, w6 / w.q6, w6**2])))
    return tuple(sections)


def response(name: str, freqs_hz: Any) -> np.ndarray:
    """Complex weighting factor of ``name`` at ``freqs_hz`` (the analog definition).

    Examples
    --------
    >>> round(float(abs(response("Wk", 1.0))), 3), round(float(abs(response("Wd", 1.0))), 3)
    (0.482, 1.011)
    """
    check_weighting(name)
    f = real_array("freqs_hz", freqs_hz, InputError, "frequencies in Hz")
    if not np.all(np.isfinite(f)):
        raise InputError("freqs_hz holds a non-finite value; every frequency must be finite")
    s = 2j * np.pi * f
    H = np.ones(f.shape, dtype=complex)
    for b, a in analog_sections(name):
        H *= np.polyval(b, s) / np.polyval(a, s)
    return H


@dataclass(frozen=True)
class WeightingFilter:
    """A weighting realised as a digital filter at one sampling rate.

    Attributes
    ----------
    name : str
    fs_hz : float
        Sampling rate, Hz.
    sos : ndarray (n_sections, 6)
        Second-order sections (``scipy.signal.sosfilt`` form).
    max_error_db : float
        Largest ``|20 log10(|H_digital| / |H_analog|)|`` over the weighting's nominal
        frequency range, dB (at most :data:`TOLERANCE_DB`).
    """

    name: str
    fs_hz: float
    sos: np.ndarray
    max_error_db: float

    def frequency_response(self, freqs_hz: Any) -> np.ndarray:
        """Complex response of the digital filter at ``freqs_hz`` (below Nyquist)."""
        from scipy.signal import sosfreqz

        f = np.atleast_1d(real_array("freqs_hz", freqs_hz, InputError, "frequencies in Hz"))
        return sosfreqz(self.sos, worN=f, fs=self.fs_hz)[1]

    def apply(self, a: np.ndarray, axis: int = -1) -> np.ndarray:
        """The weighted record: ``a`` filtered along ``axis``, starting as if the
        record had held its first value for ever (no start-up step from a constant
        offset such as gravity)."""
        from scipy.signal import sosfilt, sosfilt_zi

        a = np.moveaxis(np.asarray(a, dtype=float), axis, -1)
        zi = sosfilt_zi(self.sos)                                 # (n_sections, 2)
        zi = zi.reshape((zi.shape[0],) + (1,) * (a.ndim - 1) + (2,)) * a[None, ..., :1]
        out, _ = sosfilt(self.sos, a, axis=-1, zi=zi)
        return np.moveaxis(out, -1, axis)


def _digital_sos(name: str, fs_hz: float) -> np.ndarray:
    """The sections of ``name`` through the bilinear transform at ``fs_hz``, each
    corner frequency prewarped; every corner must lie below Nyquist."""
    from scipy.signal import bilinear

    def warp(f: float) -> float:
        if not math.isfinite(f):
            return f
        return 2.0 * fs_hz * math.tan(math.pi * f / fs_hz)

    sos = []
    for b, a in analog_sections(name, warp):
        bz, az = bilinear(b, a, fs=fs_hz)
        bz = np.concatenate([np.zeros(3 - bz.size), bz])
        az = np.concatenate([np.zeros(3 - az.size), az])
        sos.append(np.concatenate([bz, az]) / az[0])
    return np.array(sos)


def _band_grid(w: Weighting) -> np.ndarray:
    """1/48-octave grid over the nominal range, where the tolerance is checked."""
    lo, hi = w.band_hz
    return np.geomspace(lo, hi, int(math.ceil(48 * math.log2(hi / lo))) + 1)


def _max_error_db(name: str, fs_hz: float) -> float:
    """Largest deviation (dB) of the digital filter from the analog definition over
    the nominal range; inf when a corner or the range reaches Nyquist."""
    from scipy.signal import sosfreqz

    w = WEIGHTINGS[name]
    corners = [f for f in (w.f1_hz, w.f2_hz, w.f3_hz, w.f4_hz, w.f5_hz, w.f6_hz)
               if math.isfinite(f)]
    if max(corners + [w.band_hz[1]]) >= 0.5 * fs_hz:
        return math.inf
    f = _band_grid(w)
    h = sosfreqz(_digital_sos(name, fs_hz), worN=f, fs=fs_hz)[1]
    return float(np.max(np.abs(20 * np.log10(np.abs(h) / np.abs(response(name, f))))))


@cache
def min_sampling_rate_hz(name: str) -> float:
    """Lowest sampling rate (Hz, rounded up to 1 Hz) at which the digital ``name``
    keeps within :data:`TOLERANCE_DB` of its definition over the nominal range.

    Examples
    --------
    >>> min_sampling_rate_hz("Wk")
    367.0
    """
    w = check_weighting(name)
    lo = 2.0 * max(f for f in (w.f1_hz, w.f2_hz, w.f3_hz, w.f4_hz, w.f5_hz, w.f6_hz,
                               w.band_hz[1]) if math.isfinite(f))
    hi = 2.0 * lo
    while _max_error_db(name, hi) > TOLERANCE_DB:  # the error falls as (f / fs)^2
        hi *= 2.0
    while hi - lo > 0.25:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _max_error_db(name, mid) > TOLERANCE_DB else (lo, mid)
    return float(math.ceil(hi))


def weighting_filter(name: str, fs_hz: float) -> WeightingFilter:
    """The weighting ``name`` as a digital filter for records sampled at ``fs_hz``.

    Raises
    ------
    InputError
        If the bilinear transform cannot keep the filter within
        :data:`TOLERANCE_DB` of the weighting over its nominal range at this rate
        (the message names the lowest rate that can).

    Examples
    --------
    >>> flt = weighting_filter("Wk", 1000.0)
    >>> flt.sos.shape, flt.max_error_db < 0.15
    ((4, 6), True)
    >>> weighting_filter("Wk", 200.0)
    Traceback (most recent call last):
    ...
    suspension.errors.InputError: weighting Wk needs records sampled at >= 367 Hz ...
    """
    w = check_weighting(name)
    fs = real_array("fs_hz", fs_hz, InputError, "a sampling rate in Hz")
    if fs.ndim != 0 or not math.isfinite(float(fs)) or not float(fs) > 0:
        raise InputError(f"fs_hz is {show(fs_hz)}; it must be a sampling rate in Hz, a finite "
                         "number > 0")
    fs = float(fs)
    err = _max_error_db(name, fs)
    if err > TOLERANCE_DB:
        lo, hi = w.band_hz
        raise InputError(
            f"weighting {name} needs records sampled at >= {min_sampling_rate_hz(name):g} Hz "
            f"(ISO 2631-1 weights {lo:g}-{hi:g} Hz; at {fs:g} Hz the digital filter would "
            f"depart from the weighting by "
            + ("more than the Nyquist frequency allows" if math.isinf(err) else f"{err:.2f} dB")
            + f", beyond the {TOLERANCE_DB:g} dB tolerance); record faster or resample")
    return WeightingFilter(name=name, fs_hz=fs, sos=_digital_sos(name, fs), max_error_db=err)


__all__ = ["TOLERANCE_DB", "WEIGHTINGS", "Weighting", "WeightingFilter", "analog_sections",
           "min_sampling_rate_hz", "response", "weighting_filter"]
