"""The package's argument checks, one rule per concept (integers, real numbers,
choices, seeds), shared by every entry point.

Each check returns the clean value or raises the given error type (by default
:class:`~suspension.errors.InputError`) with a message that names the argument,
shows its value and says what is allowed. Booleans are not integers, strings
are not numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from suspension.errors import InputError

#: Largest seed: seeds are stored as NetCDF int64 attributes.
SEED_MAX = 2**63 - 1


def integer(name: str, value: Any, minimum: int | None = None, maximum: int | None = None,
            error: type[Exception] = InputError) -> int:
    """An integer (not a bool, a float or a string) in ``[minimum, maximum]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise error(f"{name} is {value!r}; it must be an integer{_range(minimum, maximum)}")
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise error(f"{name} is {value!r}; it must be an integer{_range(minimum, maximum)}")
    return int(value)


def real(name: str, value: Any, allowed: str, ok: Callable[[float], bool] = lambda v: True,
         error: type[Exception] = InputError) -> float:
    """A finite real number (not a bool, not a string) for which ``ok`` holds;
    ``allowed`` says what is allowed, for the message."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)):
        raise error(f"{name} is {value!r}; it must be a number {allowed}")
    v = float(value)
    if not math.isfinite(v) or not ok(v):
        raise error(f"{name} is {value!r}; it must be {allowed}")
    return v


def choice(name: str, value: Any, options: Sequence[str],
           error: type[Exception] = InputError) -> str:
    """One of ``options`` (strings)."""
    if not isinstance(value, str) or value not in options:
        raise error(f"{name} is {value!r}; it must be one of {', '.join(map(repr, options))}")
    return value


def _range(minimum: int | None, maximum: int | None) -> str:
    if minimum is not None and maximum is not None:
        return f" in [{minimum}, {maximum}]"
    if minimum is not None:
        return f" >= {minimum}"
    if maximum is not None:
        return f" <= {maximum}"
    return ""


__all__ = ["SEED_MAX", "choice", "integer", "real"]
