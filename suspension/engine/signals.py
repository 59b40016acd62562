"""Interruptions (Ctrl-C, SIGTERM) that are never lost.

Python raises ``KeyboardInterrupt`` wherever the main thread happens to be; when
that is inside a finaliser or a weak-reference callback, the exception is printed
as "ignored" and the program runs on. :func:`handling` installs handlers that
record the request as well as raising, and long loops call :func:`check` between
units of work, so a request is honoured at the next block at the latest.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator

_requested = False


def requested() -> bool:
    """Whether an interruption was requested since :func:`handling` began."""
    return _requested


def check() -> None:
    """Raise ``KeyboardInterrupt`` if an interruption was requested and lost."""
    if _requested:
        raise KeyboardInterrupt


def _handler(signum, frame):
    global _requested
    _requested = True
    raise KeyboardInterrupt


@contextlib.contextmanager
def handling() -> Iterator[None]:
    """SIGINT and SIGTERM both stop the program as Ctrl-C does, and are recorded
    (main thread only; elsewhere the handlers stay as they are). Nested use (a
    library function that needs the record, called by a program that already
    handles) keeps the outer handling and its record."""
    global _requested
    if signal.getsignal(signal.SIGINT) is _handler:
        yield
        return
    _requested = False
    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(ValueError):  # not the main thread
            previous[sig] = signal.signal(sig, _handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
        _requested = False
