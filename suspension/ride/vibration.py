"""ISO 2631-1 evaluation of acceleration records in the time domain.

A record sampled at ``fs_hz`` is weighted by the IIR filter of its axis
(:func:`suspension.ride.weighting.weighting_filter`), then (ISO 2631-1:1997, clause 6):

* the weighted RMS ``a_w = [1/T int a_w(t)^2 dt]^(1/2)`` (Eq. 1);
* the running RMS with linear integration over ``tau = 1 s``,
  ``a_w(t0) = [1/tau int_{t0 - tau}^{t0} a_w(t)^2 dt]^(1/2)`` (Eq. 6), and its
  maximum, the maximum transient vibration value MTVV (Eq. 7);
* the fourth-power vibration dose value ``VDV = [int a_w(t)^4 dt]^(1/4)`` (Eq. 8);
* the crest factor, peak ``|a_w|`` over ``a_w`` (6.2.1);
* the standard's rule for when the basic (RMS) method is not enough: a crest
  factor above 9 (6.2.1), or ``MTVV / a_w > 1.5`` or ``VDV / (a_w T^(1/4)) > 1.75``
  (6.3.3), any one of them;
* for several axes, the total values with the multiplying factors ``k`` of the
  evaluation and the location (:data:`FACTORS`, :data:`AXIS_WEIGHTINGS`):
  ``a_v = (sum (k a_w)^2)^(1/2)`` (Eq. 10) and ``VDV_total = (sum (k VDV)^4)^(1/4)``.

The integrals are sums over the samples (``dt = 1 / fs_hz``). The filter starts as
if the record had held its first value before it began, so a constant offset
(gravity in a tilted accelerometer) causes no start-up transient; ``skip_s``
leaves a start-up out of the measures all the same (it is filtered, not counted).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from suspension.errors import InputError
from suspension.model.parameters import real_array, show
from suspension.ride.weighting import WEIGHTINGS, check_weighting, response, weighting_filter

#: Integration time of the running RMS, s (ISO 2631-1's recommendation).
TAU_S = 1.0
#: Crest factor above which the basic method may underestimate (6.2.1).
CREST_LIMIT = 9.0
#: MTVV / a_w above which the additional methods matter (6.3.3, Eq. 9).
MTVV_RATIO_LIMIT = 1.5
#: VDV / (a_w T^(1/4)) above which the additional methods matter (6.3.3, Eq. 9).
VDV_RATIO_LIMIT = 1.75

#: Axes of a record: translations along ISO 8855 x (forward), y (left), z (up), in
#: m/s^2, and rotations about them, in rad/s^2.
AXES = ("x", "y", "z", "rx", "ry", "rz")
ROTATIONS = ("rx", "ry", "rz")

#: The weighting of each axis at each location (ISO 2631-1, 7.2 and 8.2; Table 1).
AXIS_WEIGHTINGS: dict[str, dict[str, str]] = {
    "seat": {"x": "Wd", "y": "Wd", "z": "Wk", "rx": "We", "ry": "We", "rz": "We"},
    "backrest": {"x": "Wc", "y": "Wd", "z": "Wd"},
    "feet": {"x": "Wk", "y": "Wk", "z": "Wk"},
    "standing": {"x": "Wd", "y": "Wd", "z": "Wk"},
}

#: Multiplying factors k of the total value by evaluation and location (ISO 2631-1:
#: health, seated, 7.2.3: k_x = k_y = 1.4, k_z = 1; comfort, 8.2.2-8.2.3: 1 at the seat
#: surface and standing, seat rotations 0.63, 0.4, 0.2 m/rad, backrest 0.8, 0.5, 0.4,
#: feet 0.25, 0.25, 0.4). Rotational factors are in m/rad, so k a_w is in m/s^2.
FACTORS: dict[str, dict[str, dict[str, float]]] = {
    "health": {"seat": {"x": 1.4, "y": 1.4, "z": 1.0}},
    "comfort": {"seat": {"x": 1.0, "y": 1.0, "z": 1.0, "rx": 0.63, "ry": 0.4, "rz": 0.2},
                "backrest": {"x": 0.8, "y": 0.5, "z": 0.4},
                "feet": {"x": 0.25, "y": 0.25, "z": 0.4},
                "standing": {"x": 1.0, "y": 1.0, "z": 1.0}},
}


@dataclass(frozen=True)
class VibrationResult:
    """ISO 2631-1 measures of one weighted axis, for one record or a batch.

    Values are in the record's unit, ``unit``: m/s^2 for translations (VDV in
    m/s^1.75), rad/s^2 for rotations (VDV in rad/s^1.75). Shapes are the record's
    without its time axis: ``()`` for one record, ``(n_samples,)`` for a batch.

    Attributes
    ----------
    weighting : str
    fs_hz : float
    duration_s : float
        ``T``, the evaluated duration (after ``skip_s``), s.
    a_w : ndarray
        Weighted RMS acceleration (Eq. 1).
    mtvv : ndarray
        Maximum transient vibration value, the largest running RMS (Eq. 7).
    vdv : ndarray
        Fourth-power vibration dose value (Eq. 8).
    peak : ndarray
        Largest ``|a_w(t)|``.
    crest_factor : ndarray
        ``peak / a_w``.
    running_t_s : ndarray (n_windows,)
        End time of each running-RMS window, s from the record's start.
    running_rms : ndarray (..., n_windows)
        The running RMS (Eq. 6, linear integration over ``tau_s``).
    tau_s : float
    unit : str
        ``"m/s^2"`` or ``"rad/s^2"``.
    """

    weighting: str
    fs_hz: float
    duration_s: float
    a_w: np.ndarray
    mtvv: np.ndarray
    vdv: np.ndarray
    peak: np.ndarray
    crest_factor: np.ndarray
    running_t_s: np.ndarray
    running_rms: np.ndarray
    tau_s: float = TAU_S
    unit: str = "m/s^2"

    @property
    def mtvv_ratio(self) -> np.ndarray:
        """``MTVV / a_w`` (ISO 2631-1 Eq. 9, first ratio)."""
        return _ratio(self.mtvv, self.a_w)

    @property
    def vdv_ratio(self) -> np.ndarray:
        """``VDV / (a_w T^(1/4))`` (ISO 2631-1 Eq. 9, second ratio)."""
        return _ratio(self.vdv, self.a_w * self.duration_s**0.25)

    @property
    def basic_method_sufficient(self) -> np.ndarray:
        """Whether the weighted RMS alone suffices: crest factor <= 9, MTVV / a_w <=
        1.5 and VDV / (a_w T^(1/4)) <= 1.75 (ISO 2631-1 6.2.1, 6.3.3)."""
        return ((self.crest_factor <= CREST_LIMIT) & (self.mtvv_ratio <= MTVV_RATIO_LIMIT)
                & (self.vdv_ratio <= VDV_RATIO_LIMIT))

    def reasons(self, index: Any = ()) -> tuple[str, ...]:
        """Why the basic method is not enough for the record ``index`` (empty when it
        is), in the standard's words."""
        crest, m, v = (np.asarray(x)[index] for x in (self.crest_factor, self.mtvv_ratio,
                                                      self.vdv_ratio))
        out = []
        if crest > CREST_LIMIT:
            out.append(f"crest factor {float(crest):.3g} > {CREST_LIMIT:g}")
        if m > MTVV_RATIO_LIMIT:
            out.append(f"MTVV / a_w = {float(m):.3g} > {MTVV_RATIO_LIMIT:g}")
        if v > VDV_RATIO_LIMIT:
            out.append(f"VDV / (a_w T^1/4) = {float(v):.3g} > {VDV_RATIO_LIMIT:g}")
        return tuple(out)


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """``num / den``, 0 where both vanish (a record of zeros is not shocking)."""
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.where(num > 0, np.inf, 0.0))
    return r


def _check_record(a: Any, fs_hz: Any, skip_s: Any, tau_s: Any) -> tuple[np.ndarray, float, int,
                                                                        float]:
    """Validate a record ``(..., n_times)``, its rate and the skipped start."""
    a = real_array("a", a, InputError, "an array of accelerations (..., n_times)")
    if a.ndim == 0 or a.shape[-1] < 2:
        raise InputError(f"a has shape {a.shape}; its last axis must hold the record's times "
                         "(at least 2)")
    if not np.all(np.isfinite(a)):
        raise InputError("a holds a non-finite value; every acceleration must be finite "
                         "(a logger's gaps must be cut out or resampled first)")
    fs = real_array("fs_hz", fs_hz, InputError, "a sampling rate in Hz")
    if fs.ndim != 0 or not math.isfinite(float(fs)) or not float(fs) > 0:
        raise InputError(f"fs_hz is {show(fs_hz)}; it must be a sampling rate in Hz, > 0")
    fs = float(fs)
    tau = real_array("tau_s", tau_s, InputError, "an integration time in s")
    if tau.ndim != 0 or not math.isfinite(float(tau)) or not float(tau) > 0:
        raise InputError(f"tau_s is {show(tau_s)}; it must be an integration time in s, > 0")
    skip = real_array("skip_s", skip_s, InputError, "a duration in s")
    if skip.ndim != 0 or not math.isfinite(float(skip)) or float(skip) < 0:
        raise InputError(f"skip_s is {show(skip_s)}; it must be a duration in s, >= 0")
    n = a.shape[-1]
    k0 = int(round(float(skip) * fs))
    T = (n - k0) / fs
    if T < float(tau):
        raise InputError(
            f"the record lasts {n / fs:g} s" + (f" ({T:g} s after skip_s = {float(skip):g} s)"
                                               if k0 else "")
            + f"; the running RMS integrates over tau = {float(tau):g} s, so the record "
            "must last at least that long")
    return a, fs, k0, float(tau)


def running_rms(a_w: np.ndarray, fs_hz: float, tau_s: float = TAU_S) -> tuple[np.ndarray,
                                                                               np.ndarray]:
    """Running RMS of a weighted record ``(..., n_times)`` by linear integration over
    ``tau_s`` (ISO 2631-1 Eq. 6): the windows end at ``t0 = tau, tau + dt, ...``;
    returns their end times (s from the start) and the values.

    Examples
    --------
    A 2 s burst of a 5 Hz sine of amplitude 1 in silence: MTVV = 1/sqrt(2).

    >>> fs = 100.0
    >>> t = np.arange(0, 6, 1 / fs)
    >>> a = np.where((t >= 2) & (t < 4), np.sin(2 * np.pi * 5 * t), 0.0)
    >>> t0, r = running_rms(a, fs)
    >>> round(float(r.max()), 6), round(float(t0[0]), 2)
    (0.707107, 1.0)
    """
    a = np.asarray(a_w, dtype=float)
    n = a.shape[-1]
    # S(t) = int_0^t a^2 with a held over each sample (the rectangle rule of a_w and VDV)
    S = np.concatenate([np.zeros(a.shape[:-1] + (1,)), np.cumsum(a**2, axis=-1) / fs_hz],
                       axis=-1)
    m = tau_s * fs_hz                          # window length in samples (may be fractional)
    ends = np.arange(int(math.ceil(m - 1e-9)), n + 1)
    starts = ends - m
    i0 = np.floor(starts + 1e-9).astype(int)
    frac = np.clip(starts - i0, 0.0, 1.0)
    S_start = S[..., i0] + frac * (S[..., np.minimum(i0 + 1, n)] - S[..., i0])
    mean_square = np.maximum(S[..., ends] - S_start, 0.0) / tau_s
    return ends / fs_hz, np.sqrt(mean_square)


def measures(a_w: Any, fs_hz: float, tau_s: float = TAU_S, weighting: str = "",
             unit: str = "m/s^2") -> VibrationResult:
    """The ISO 2631-1 measures of an already weighted record ``(..., n_times)``.

    Examples
    --------
    A 10 s sine of amplitude 2: a_w = sqrt(2), VDV = 2 (3 T / 8)^(1/4), crest factor
    sqrt(2).

    >>> fs = 200.0
    >>> a = 2 * np.sin(2 * np.pi * 5 * np.arange(0, 10, 1 / fs))
    >>> m = measures(a, fs)
    >>> round(float(m.a_w), 6), round(float(m.vdv), 6), round(float(m.crest_factor), 4)
    (1.414214, 2.783158, 1.4142)
    >>> bool(m.basic_method_sufficient)
    True
    """
    a, fs, _, tau = _check_record(a_w, fs_hz, 0.0, tau_s)
    n = a.shape[-1]
    rms = np.sqrt(np.mean(a**2, axis=-1))
    vdv = (np.sum(a**4, axis=-1) / fs) ** 0.25
    peak = np.max(np.abs(a), axis=-1)
    t0, run = running_rms(a, fs, tau)
    return VibrationResult(weighting=weighting, fs_hz=fs, duration_s=n / fs, a_w=rms,
                           mtvv=run.max(axis=-1), vdv=vdv, peak=peak,
                           crest_factor=_ratio(peak, rms), running_t_s=t0, running_rms=run,
                           tau_s=tau, unit=unit)


def evaluate(a: Any, fs_hz: float, weighting: str, skip_s: float = 0.0,
             tau_s: float = TAU_S, unit: str | None = None) -> VibrationResult:
    """ISO 2631-1 evaluation of an unweighted acceleration record ``(..., n_times)``
    sampled at ``fs_hz``: the weighting's IIR filter, then :func:`measures` of the
    record after its first ``skip_s`` seconds.

    Parameters
    ----------
    a : array_like (..., n_times)
        Accelerations, m/s^2 (rad/s^2 for the rotational weighting We).
    fs_hz : float
        Sampling rate, Hz; it must suit the weighting
        (:func:`suspension.ride.weighting.min_sampling_rate_hz`).
    weighting : {"Wk", "Wd", "Wc", "We", "Wf", "Wj"}
    skip_s : float
        Start left out of the measures (filtered, not counted), s.
    tau_s : float
        Integration time of the running RMS, s (the standard's 1 s by default).
    unit : str, optional
        The record's unit (default: rad/s^2 for We, else m/s^2), for the result.

    Returns
    -------
    VibrationResult

    Examples
    --------
    >>> fs = 1000.0
    >>> t = np.arange(0, 30, 1 / fs)
    >>> r = evaluate(np.sin(2 * np.pi * 5 * t), fs, "Wk", skip_s=5)
    >>> round(float(r.a_w / (abs(response("Wk", 5.0)) / np.sqrt(2))), 4)
    1.0
    """
    w = check_weighting(weighting)
    a, fs, k0, tau = _check_record(a, fs_hz, skip_s, tau_s)
    weighted = weighting_filter(w.name, fs).apply(a)
    unit = unit if unit is not None else ("rad/s^2" if w.name == "We" else "m/s^2")
    return measures(weighted[..., k0:], fs, tau, weighting=w.name, unit=unit)


@dataclass(frozen=True)
class MultiAxisResult:
    """ISO 2631-1 evaluation of several axes at one location, with the total values.

    Attributes
    ----------
    evaluation : {"comfort", "health"}
    location : {"seat", "backrest", "feet", "standing"}
    axes : dict of str to VibrationResult
        Each axis's measures (``"x"``, ``"y"``, ``"z"``, ``"rx"``, ...).
    factors : dict of str to float
        The multiplying factor ``k`` of each axis (m/rad for rotations).
    a_v_mps2 : ndarray
        Vibration total value ``(sum (k a_w)^2)^(1/2)``, m/s^2 (Eq. 10).
    vdv_total_mps175 : ndarray
        ``(sum (k VDV)^4)^(1/4)``, m/s^1.75.
    """

    evaluation: str
    location: str
    axes: dict[str, VibrationResult]
    factors: dict[str, float]
    a_v_mps2: np.ndarray
    vdv_total_mps175: np.ndarray
    weightings: dict[str, str] = field(default_factory=dict)

    @property
    def basic_method_sufficient(self) -> np.ndarray:
        """True where every axis's weighted RMS suffices (ISO 2631-1 6.2.1, 6.3.3)."""
        return np.logical_and.reduce([r.basic_method_sufficient for r in self.axes.values()])

    def to_xarray(self, attrs: Mapping[str, Any] | None = None):
        """An ``xarray.Dataset`` with the measures of each axis (coordinate ``axis``),
        the running RMS over ``window_end`` and the total values, CF-described."""
        import xarray as xr

        names = list(self.axes)
        first = self.axes[names[0]]
        rot = [a in ROTATIONS for a in names]
        lead = ("sample",) if np.ndim(first.a_w) else ()

        def col(field_name: str) -> np.ndarray:
            return np.stack([np.asarray(getattr(self.axes[a], field_name), dtype=float)
                             for a in names], axis=-1)

        def meta(long_name: str, tr: str, ro: str) -> dict[str, str]:
            if not any(rot):
                return {"long_name": long_name, "units": tr}
            if all(rot):
                return {"long_name": long_name, "units": ro}
            return {"long_name": long_name,
                    "comment": f"unit: {tr} for the translations x, y, z, {ro} for the "
                               "rotations rx, ry, rz (see axis_units)"}

        dims = (*lead, "axis")
        data = {
            "a_w": (dims, col("a_w"), meta("frequency-weighted RMS acceleration (ISO 2631-1 "
                                           "Eq. 1)", "m s-2", "rad s-2")),
            "vdv": (dims, col("vdv"), meta("fourth-power vibration dose value (ISO 2631-1 "
                                           "Eq. 8)", "m s-1.75", "rad s-1.75")),
            "mtvv": (dims, col("mtvv"), meta("maximum transient vibration value, the largest "
                                             "running RMS over 1 s (ISO 2631-1 Eq. 7)",
                                             "m s-2", "rad s-2")),
            "peak": (dims, col("peak"), meta("largest absolute weighted acceleration",
                                             "m s-2", "rad s-2")),
            "crest_factor": (dims, col("crest_factor"), {"long_name": "crest factor, peak over "
                                                         "a_w", "units": "1"}),
            "basic_method_sufficient": (dims, np.stack(
                [np.asarray(self.axes[a].basic_method_sufficient) for a in names],
                axis=-1).astype("i1"), {"long_name": "1 where the weighted RMS alone suffices "
                                        "(crest factor <= 9, MTVV / a_w <= 1.5, VDV / (a_w "
                                        "T^(1/4)) <= 1.75)", "units": "1"}),
            "running_rms": ((*dims, "window_end"), np.moveaxis(col_running(self, names), 0, -2),
                            meta("running RMS of the weighted acceleration, linear "
                                 f"integration over {first.tau_s:g} s (ISO 2631-1 Eq. 6)",
                                 "m s-2", "rad s-2")),
            "multiplying_factor": (("axis",), np.array([self.factors[a] for a in names]),
                                   {"long_name": "multiplying factor k of the total value",
                                    "comment": "unit: 1 for translations, m/rad for rotations"}),
            "a_v": (lead, np.asarray(self.a_v_mps2, dtype=float),
                    {"long_name": "vibration total value (sum (k a_w)^2)^(1/2) (ISO 2631-1 "
                                  "Eq. 10)", "units": "m s-2"}),
            "vdv_total": (lead, np.asarray(self.vdv_total_mps175, dtype=float),
                          {"long_name": "total vibration dose value (sum (k VDV)^4)^(1/4)",
                           "units": "m s-1.75"}),
        }
        coords = {"axis": ("axis", names, {"long_name": "ISO 2631-1 axis (ISO 8855: x forward, "
                                                       "y left, z up; rx, ry, rz about them)"}),
                  "weighting": ("axis", [self.weightings.get(a, "") for a in names],
                                {"long_name": "ISO 2631-1 frequency weighting of the axis"}),
                  "axis_units": ("axis", [self.axes[a].unit for a in names],
                                 {"long_name": "unit of each axis's accelerations"}),
                  "window_end": ("window_end", first.running_t_s,
                                 {"long_name": "end of each running-RMS window, from the start "
                                               "of the evaluated record", "units": "s"})}
        meta_attrs = {"evaluation": self.evaluation, "location": self.location,
                      "sampling_rate_hz": first.fs_hz, "duration_s": first.duration_s,
                      "standard": "ISO 2631-1:1997, time-domain evaluation",
                      **dict(attrs or {})}
        return xr.Dataset(data, coords=coords, attrs=meta_attrs)


def col_running(result: MultiAxisResult, names: list[str]) -> np.ndarray:
    """The axes' running RMS stacked first: ``(n_axes, ..., n_windows)``."""
    return np.stack([np.asarray(result.axes[a].running_rms, dtype=float) for a in names])


def check_axes(names: Any, location: str, evaluation: str) -> None:
    """Refuse axes that the evaluation at the location does not weight."""
    table = FACTORS[evaluation][location]
    bad = [a for a in names if a not in table]
    if bad:
        raise InputError(f"axis {bad[0]!r} has no multiplying factor for the {evaluation} "
                         f"evaluation at the {location} (ISO 2631-1); its axes are "
                         f"{', '.join(table)}")


def evaluate_axes(accelerations: Mapping[str, Any], fs_hz: float, evaluation: str = "comfort",
                  location: str = "seat", skip_s: float = 0.0, tau_s: float = TAU_S,
                  factors: Mapping[str, float] | None = None,
                  weightings: Mapping[str, str] | None = None) -> MultiAxisResult:
    """ISO 2631-1 evaluation of several axes measured at one location.

    Parameters
    ----------
    accelerations : mapping of axis to array_like (..., n_times)
        Axes among ``x, y, z`` (m/s^2) and ``rx, ry, rz`` (rad/s^2), ISO 8855 axes;
        all of the same shape.
    fs_hz : float
    evaluation : {"comfort", "health"}
    location : {"seat", "backrest", "feet", "standing"}
        With ``evaluation="health"`` only ``"seat"`` (7.2.3).
    skip_s, tau_s : float
        As in :func:`evaluate`.
    factors, weightings : mapping, optional
        Replace the standard's factor or weighting of an axis.

    Examples
    --------
    The same 1 m/s^2 weighted vibration in x, y and z: a_v = sqrt(1.4^2 + 1.4^2 + 1)
    times it for health.

    >>> fs = 1000.0
    >>> t = np.arange(0, 20, 1 / fs)
    >>> a = {ax: np.sin(2 * np.pi * 6.3 * t) / abs(response(w, 6.3)) * np.sqrt(2)
    ...      for ax, w in (("x", "Wd"), ("y", "Wd"), ("z", "Wk"))}
    >>> r = evaluate_axes(a, fs, "health", skip_s=5)
    >>> round(float(r.a_v_mps2), 3), round(float(np.sqrt(1.4**2 * 2 + 1)), 3)
    (2.218, 2.218)
    """
    if not isinstance(evaluation, str) or evaluation not in FACTORS:
        raise InputError(f"evaluation is {show(evaluation)}; it must be one of "
                         f"{', '.join(map(repr, FACTORS))}")
    if not isinstance(location, str) or location not in FACTORS[evaluation]:
        raise InputError(f"location is {show(location)}; for the {evaluation} evaluation it "
                         f"must be one of {', '.join(map(repr, FACTORS[evaluation]))}")
    if not isinstance(accelerations, Mapping) or not accelerations:
        raise InputError("accelerations must map at least one axis (x, y, z, rx, ry, rz) to "
                         "its record")
    check_axes(list(accelerations), location, evaluation)
    k = dict(FACTORS[evaluation][location])
    w = {ax: AXIS_WEIGHTINGS[location][ax] for ax in k}
    for name, table, what in ((factors, k, "factors"), (weightings, w, "weightings")):
        for ax, value in (name or {}).items():
            if ax not in table:
                raise InputError(f"{what} names axis {ax!r}; the axes are {', '.join(table)}")
            table[ax] = (float(value) if what == "factors" else check_weighting(value).name)
    results, shape = {}, None
    for ax, rec in accelerations.items():
        unit = "rad/s^2" if ax in ROTATIONS else "m/s^2"
        results[ax] = evaluate(rec, fs_hz, w[ax], skip_s=skip_s, tau_s=tau_s, unit=unit)
        if shape is not None and results[ax].a_w.shape != shape:
            raise InputError(f"axis {ax!r} holds records of another shape than the others")
        shape = results[ax].a_w.shape
    a_v = np.sqrt(sum((k[ax] * r.a_w) ** 2 for ax, r in results.items()))
    vdv = sum((k[ax] * r.vdv) ** 4 for ax, r in results.items()) ** 0.25
    return MultiAxisResult(evaluation=evaluation, location=location, axes=results,
                           factors={ax: k[ax] for ax in results}, a_v_mps2=a_v,
                           vdv_total_mps175=vdv, weightings={ax: w[ax] for ax in results})


__all__ = ["AXES", "AXIS_WEIGHTINGS", "FACTORS", "MultiAxisResult", "TAU_S", "VibrationResult",
           "WEIGHTINGS", "evaluate", "evaluate_axes", "measures", "response", "running_rms"]
