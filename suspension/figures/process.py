"""Drawing figures in a second process, while the first one computes.

Building a figure (its layout measures every text) and drawing it (``savefig`` as
PNG and PDF) is pure-Python work under the GIL: a fifth of the paper study's time.
:class:`FigureProcess` hands each figure, pickled, to a worker process (``python -m suspension.figures.process``,
started once; no ``multiprocessing``, so a user's script needs no ``__main__``
guard) and gets the files' bytes back; the caller writes them where and how it
writes any file. Requests and replies are pickles on the worker's stdin and
stdout, read back by a thread so that neither side can block the other.

A request is either a finished figure or a *recipe*: a picklable callable that
builds one (``functools.partial(plots.frf_band, result, ...)``), so that the worker
builds it too and the caller never spends time on matplotlib.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import matplotlib.pyplot as plt
>>> fig, ax = plt.subplots()
>>> _ = ax.plot([0, 1], [1, 0])
>>> with FigureProcess() as fp:
...     fp.submit("line", fig, {"dpi": 50})
...     (stem, files), = fp.results(wait=True)
>>> stem, sorted(files), files["png"][:4]
('line', ['pdf', 'png'], b'\\x89PNG')
>>> import functools
>>> import numpy as np
>>> from suspension.figures import plots
>>> recipe = functools.partial(plots.convergence, {"run": np.array([1.0, 0.9, 0.95])},
...                            {"run": "conv(N) (m)"})
>>> with FigureProcess() as fp:
...     fp.submit("conv", recipe, {"dpi": 50})
...     (stem, files), = fp.results(wait=True)
>>> stem, files["pdf"][:4]
('conv', b'%PDF')
"""

from __future__ import annotations

import io
import pickle
import queue
import subprocess
import sys
import threading
from typing import Any

FORMATS = ("png", "pdf")
#: Longest wait for the worker's next figure before it is taken for stuck (killed,
#: and the figures left are drawn by the caller).
REPLY_TIMEOUT_S = 120.0


class FigureProcess:
    """A worker process drawing pickled figures into PNG and PDF bytes."""

    def __init__(self) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "suspension.figures.process"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.replies: queue.Queue = queue.Queue()
        self.requests: queue.Queue = queue.Queue()
        self.outstanding = 0
        self.alive = True
        self.sent: dict[str, tuple[bytes, dict]] = {}  # kept until drawn
        self.reader = threading.Thread(target=self._read, daemon=True,
                                       name="suspension-figure-replies")
        self.reader.start()
        # requests go through a thread too: a worker that stops reading (stopped,
        # swapped out) fills the pipe, and must not stop the computation with it
        self.writer = threading.Thread(target=self._write, daemon=True,
                                       name="suspension-figure-requests")
        self.writer.start()

    def _write(self) -> None:
        while True:
            request = self.requests.get()
            if request is None:
                break
            try:
                pickle.dump(request, self.proc.stdin)
                self.proc.stdin.flush()
            except (OSError, ValueError):  # the worker is gone: its reader says so
                break
        try:
            self.proc.stdin.close()
        except (OSError, ValueError):
            pass

    def _read(self) -> None:
        try:
            while True:
                self.replies.put(pickle.load(self.proc.stdout))
        except Exception as exc:  # EOF, a broken pipe or a garbled reply: the worker is gone
            self.replies.put((None, None, repr(exc)))

    def submit(self, stem: str, fig, options: dict[str, Any]) -> None:
        """Queue ``fig``, a figure or a recipe building one (pickled now: later
        changes to it are not drawn)."""
        data = pickle.dumps(fig)
        self.sent[stem] = (data, options)
        self.outstanding += 1
        if self.alive:
            self.requests.put((stem, data, options))

    def results(self, wait: bool) -> list[tuple[str, dict[str, bytes]]]:
        """The figures drawn so far (all the submitted ones with ``wait``), as
        ``(stem, {format: bytes})``. One the worker could not draw, or all those
        it left when it died, are drawn here instead."""
        out = []
        while self.outstanding and self.alive:
            try:
                stem, files, error = self.replies.get(block=wait, timeout=REPLY_TIMEOUT_S
                                                      if wait else None)
            except queue.Empty:
                if wait:  # no figure drawn for that long: the worker is stuck
                    self._stop_worker()
                    self.alive = False
                break
            if stem is None:  # the worker is gone: the rest is drawn here
                self.alive = False
                break
            if files is None:  # the worker could not draw it (error): try here
                files = draw(*self.sent[stem])
            del self.sent[stem]
            self.outstanding -= 1
            out.append((stem, files))
        if not self.alive:
            for stem in list(self.sent):
                out.append((stem, draw(*self.sent.pop(stem))))
            self.outstanding = 0
        return out

    def _stop_worker(self) -> None:
        self.proc.kill()
        self.proc.wait()

    def close(self) -> None:
        """Stop the worker (figures not collected yet are dropped)."""
        self.requests.put(None)  # the writer closes the pipe: the worker's EOF
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._stop_worker()

    def __enter__(self) -> FigureProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def draw(data: bytes, options: dict[str, Any]) -> dict[str, bytes]:
    """A pickled figure (or recipe) drawn in every format: ``{format: bytes}``."""
    import matplotlib.pyplot as plt

    fig = pickle.loads(data)
    if callable(fig):  # a recipe: build the figure here
        fig = fig()
    files = {}
    try:
        for ext in FORMATS:
            buf = io.BytesIO()
            fig.savefig(buf, format=ext, **options)
            files[ext] = buf.getvalue()
    finally:
        plt.close(fig)
    return files


def _warm_up() -> None:
    """What every first figure pays (pyplot, the package's plots, the font and its
    text layout), paid before the first request: the worker starts with the study,
    long before the study has a figure to send."""
    import matplotlib.pyplot as plt

    import suspension.figures.plots  # noqa: F401  (recipes call its functions)

    fig = plt.figure(figsize=(1, 1))
    fig.text(0.5, 0.5, "warm-up 10⁻³")
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)


def _serve() -> None:
    """The worker: draw each request until stdin closes (the parent exiting, however
    it ends, closes it)."""
    import matplotlib

    from suspension._side_process import send, worker_streams

    stdin, stdout = worker_streams()
    matplotlib.use("Agg")
    _warm_up()
    while True:
        try:
            stem, data, options = pickle.load(stdin)
        except (EOFError, pickle.UnpicklingError, OSError):  # the caller ended, however
            return
        try:
            reply = (stem, draw(data, options), None)
        except Exception as exc:  # reported to the caller, who draws it itself
            reply = (stem, None, f"{type(exc).__name__}: {exc}")
        if not send(stdout, pickle.dumps(reply)):  # the caller is gone (killed)
            return


if __name__ == "__main__":
    import os

    _serve()
    os._exit(0)  # no flush at exit into a pipe whose reader may be gone
