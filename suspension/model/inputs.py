"""Loads and road inputs given as constants or as time series on a grid, and the
uniform time grid itself (:func:`check_time_grid`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from suspension.errors import InputError
from suspension.model.equations import as_vector
from suspension.model.parameters import real_array


def time_input(
    arg: str, value: Any, names: tuple[str, ...], t: np.ndarray, n: int | None
) -> tuple[bool, np.ndarray]:
    """Normalise an input to (is_series, array).

    Constants: None, a mapping, or a 1-D array of ``len(names)`` -> ``(k,)`` or
    ``(n, k)``. Series: a callable of t returning ``(k,)`` or ``(n, k)``, a 2-D
    array ``(n_times, k)`` or a 3-D array ``(n, n_times, k)`` -> ``(n_times, k)``
    or ``(n, n_times, k)``.
    """
    k = len(names)
    if callable(value):
        try:
            samples = [real_array(f"{arg}(t)", value(float(tk)), InputError) for tk in t]
            series = np.stack(samples)  # (T, k) or (T, n, k)
        except InputError:
            raise
        except Exception as exc:  # a user callable failing: say which input
            raise InputError(f"{arg}(t) failed or returned inconsistent shapes: {exc}") from exc
        if series.ndim == 3:
            series = np.moveaxis(series, 0, 1)
        check_series(arg, series, k, t.size, n)
        return True, series
    if isinstance(value, np.ndarray | list | tuple):
        arr = real_array(arg, value, InputError, f"{k} real numbers or a time series "
                         f"({t.size}, {k}) of them")
        if arr.ndim >= 2:
            check_series(arg, arr, k, t.size, n)
            return True, arr
        return False, as_vector(arg, arr, names, n)
    return False, as_vector(arg, value, names, n)


def check_series(arg: str, series: np.ndarray, k: int, T: int, n: int | None) -> None:
    allowed = f"({T}, {k})" + (f" or ({n}, {T}, {k})" if n else "")
    ok = (series.ndim == 2 and series.shape == (T, k)) or (
        series.ndim == 3 and n is not None and series.shape == (n, T, k)
    )
    if not ok:
        raise InputError(
            f"{arg} as a time series has shape {series.shape}; it must have shape {allowed}"
        )
    if not np.all(np.isfinite(series)):
        raise InputError(f"{arg} holds a non-finite value; every entry must be finite")


def check_time_grid(t: Any) -> tuple[np.ndarray, float]:
    """Validate a uniform, strictly increasing time grid; return it and its step."""
    t = real_array("t", t, InputError, "a 1-D array of times in s")
    if t.ndim != 1 or t.size < 2:
        raise InputError(f"t has shape {t.shape}; it must be 1-D with at least 2 times")
    if not np.all(np.isfinite(t)):
        raise InputError("t holds a non-finite value; every time must be finite")
    steps = np.diff(t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise InputError(
            f"t is not strictly increasing: t[{k}] = {t[k]:g} s, t[{k + 1}] = {t[k + 1]:g} s"
        )
    dt = (t[-1] - t[0]) / (t.size - 1)
    worst = float(np.max(np.abs(steps - dt)))
    if worst > 1e-6 * dt:
        raise InputError(
            f"t is not uniform: steps vary by up to {worst:.3g} s around dt = {dt:.6g} s; "
            "the exact discretisation needs a uniform grid (relative tolerance 1e-6)"
        )
    return t, dt
