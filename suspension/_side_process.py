"""One function call in a second process, while this one computes.

:class:`SideCall` runs ``fn(*args, **kwargs)`` in a worker process (``python -m
suspension._side_process``: no ``multiprocessing``, so a user's script needs no
``__main__`` guard) and hands back its value, or re-raises its exception. It is for
work that holds the GIL and needs nothing else of the caller: the paper study runs
Exudyn's multibody release (Fig. 2; Exudyn keeps the GIL while it solves) beside its
Monte Carlo studies. The call and its value travel as pickles on the worker's stdin
and stdout, through threads, so that neither side can block the other.

>>> import math
>>> call = SideCall(math.hypot, 3.0, 4.0)
>>> call.result()
5.0
>>> SideCall(math.sqrt, -1.0).result()
Traceback (most recent call last):
    ...
ValueError: math domain error
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
from typing import Any, Callable


class SideCallLost(RuntimeError):
    """The worker ended (killed, crashed, stopped) without a value or an exception."""


class SideCall:
    """``fn(*args, **kwargs)`` computed in a worker process started now.

    ``fn`` and its arguments must be picklable (a module-level function); pickle's
    error (``PicklingError``, ``TypeError`` or ``AttributeError``, as pickle raises
    them) comes here, before any process is started, when they are not.
    """

    def __init__(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        payload = pickle.dumps((fn, args, kwargs))
        # the caller's pid travels: a worker slow to start may be orphaned before it
        # can read its parent's pid itself
        self.proc = subprocess.Popen([sys.executable, "-m", "suspension._side_process",
                                      str(os.getpid())],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self._reply: tuple[str, Any] | None = None
        self._writer = threading.Thread(target=self._write, args=(payload,), daemon=True,
                                        name="suspension-side-call")
        self._reader = threading.Thread(target=self._read, daemon=True,
                                        name="suspension-side-reply")
        self._writer.start()
        self._reader.start()

    def _write(self, payload: bytes) -> None:
        try:
            self.proc.stdin.write(payload)
            self.proc.stdin.close()
        except (OSError, ValueError):  # the worker is gone: the reader says so
            pass

    def _read(self) -> None:
        try:
            self._reply = pickle.load(self.proc.stdout)
        except Exception as exc:  # EOF or a garbled reply: the worker is gone
            self._reply = ("lost", f"{type(exc).__name__}: {exc}")

    def result(self, timeout: float | None = None) -> Any:
        """The call's value (waiting for it at most ``timeout`` seconds); its
        exception re-raised here; :class:`SideCallLost` when the worker gave
        neither (it is killed first if it is still running)."""
        self._reader.join(timeout)
        if self._reader.is_alive():
            self.cancel()
            raise SideCallLost(f"no reply from the worker (pid {self.proc.pid}) in "
                               f"{timeout:g} s; it was stopped")
        self.proc.wait()
        kind, value = self._reply
        if kind == "ok":
            return value
        if kind == "error":
            raise value
        raise SideCallLost(f"the worker (pid {self.proc.pid}) ended with exit status "
                           f"{self.proc.returncode} and no reply ({value})")

    def done(self) -> bool:
        """Whether the worker has replied (or is gone): :meth:`result` returns now."""
        return not self._reader.is_alive()

    def cancel(self) -> None:
        """Stop the worker (its value, if any, is dropped)."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()


def worker_streams():
    """A worker's side of the pipes: Ctrl-C ignored (the caller's to handle), and
    stdin and stdout as binary streams, with ``sys.stdout`` sent to stderr so that a
    stray print cannot corrupt a reply; file descriptor 1 too (the replies go out on
    a duplicate of it), so that neither can a C or Fortran library's, or a
    subprocess's, output. Shared with :mod:`suspension.figures.process`."""
    import os
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.stdout.flush()
    stdin = sys.stdin.buffer
    stdout = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    return stdin, stdout


def send(stdout, data: bytes) -> bool:
    """Write one pickled reply; False when the caller is gone (killed)."""
    try:
        stdout.write(data)
        stdout.flush()
    except OSError:
        return False
    return True


def _exit_with_parent(parent: int | None = None, interval_s: float = 0.5) -> None:
    """End this worker soon after its caller ``parent`` (its pid; default the present
    parent) is gone, however it went (a SIGKILL closes no pipe this worker still
    reads): a thread watches the parent's pid. A caller killed while this worker was
    still starting is seen at once (the worker is already someone else's child)."""
    import os
    import time

    parent = os.getppid() if parent is None else parent

    def watch() -> None:
        while True:
            if os.getppid() != parent:  # re-parented: the caller died
                os._exit(1)
            time.sleep(interval_s)

    threading.Thread(target=watch, daemon=True, name="suspension-parent-watch").start()


def _serve(parent: int | None = None) -> None:
    """The worker: one call from stdin, its value or exception to stdout."""
    _exit_with_parent(parent)
    stdin, stdout = worker_streams()
    try:
        fn, args, kwargs = pickle.load(stdin)
    except EOFError:  # the caller ended before sending the call: nothing to do
        return
    except Exception as exc:  # e.g. a function of the caller's __main__, unknown here
        send(stdout, pickle.dumps(("lost", f"the call cannot be unpickled in the worker "
                                           f"({type(exc).__name__}: {exc}); its function "
                                           "and arguments must be importable there (a "
                                           "module's, not the caller's __main__'s)")))
        return
    try:
        reply = ("ok", fn(*args, **kwargs))
    except Exception as exc:
        reply = ("error", exc)
    try:
        data = pickle.dumps(reply)
    except Exception as exc:  # a value or an exception that cannot be pickled
        data = pickle.dumps(("lost", f"the reply cannot be pickled ({type(exc).__name__}: "
                                     f"{exc}); the call was {reply[0]}"))
    send(stdout, data)


if __name__ == "__main__":
    _serve(int(sys.argv[1]) if len(sys.argv) > 1 else None)
    os._exit(0)  # no flush at exit into a pipe whose reader may be gone


__all__ = ["SideCall", "SideCallLost"]
