"""Whether Numba's on-disk cache already holds a compiled kernel.

The study starts a second process to compile each of its kernels (a first run) so
that the compiling overlaps its Monte Carlo studies. Once a kernel is in Numba's
cache (``cache=True``: index files ``*.nbi`` beside the module, or under
``NUMBA_CACHE_DIR``) that process would only start Python, import Numba and load
the kernel: about a second of a core for nothing. :func:`holds` reads the cache
index the way Numba does when it looks up an overload, without compiling or
loading anything.
"""

from __future__ import annotations

import contextlib
import functools
import os
from typing import Any


def holds(dispatcher: Any) -> bool:
    """Whether Numba's cache index holds ``dispatcher`` compiled for this source and
    this machine (any signature).

    Parameters
    ----------
    dispatcher : numba.core.registry.CPUDispatcher
        A function compiled with ``numba.njit(cache=True)``.

    Returns
    -------
    bool
        True when the index lists an overload with the function's current bytecode
        (and closure), for this CPU and target (Numba's "magic tuple"), from a
        source file with the stamp it has now. False when it does not, and on
        anything unexpected (no cache, Numba's internals changed): the caller then
        compiles, which is only slower.

    Notes
    -----
    This uses Numba's cache internals (``Cache._index_key`` and
    ``IndexDataCacheFile._load_index``, the calls that ``Cache.load_overload``
    makes); any exception from them means "not known to be cached".
    """
    try:
        cache = dispatcher._cache
        index = cache._cache_file._load_index()
        if not index:
            return False
        _, magic, hashes = cache._index_key(None, dispatcher.targetctx.codegen())
        return any(key[1] == magic and key[2] == hashes for key in index)
    except Exception:
        return False


def _is_overload_of(cres: Any, py_func: Any, sig: Any) -> bool:
    """Whether a compile result loaded from the cache is ``py_func``'s, for ``sig``: the
    index and data files are looked up by name, so a data file copied over another
    (valid pickles, another kernel) loads another function."""
    fndesc = getattr(cres, "fndesc", None)
    if py_func is None or fndesc is None:
        return False
    if (fndesc.qualname, fndesc.modname) != (py_func.__qualname__, py_func.__module__):
        return False
    want = getattr(sig, "args", sig)
    return not isinstance(want, tuple) or tuple(cres.signature.args) == tuple(want)


def guarded(dispatcher: Any) -> Any:
    """``dispatcher``, its on-disk cache made to treat a file it cannot read as a miss.

    Numba raises when a cache index or data file is there but cannot be unpickled
    (truncated by a full disk or a power cut, overwritten: ``EOFError``,
    ``UnpicklingError``; numba/numba#10434), on every call, in every later process,
    until someone deletes it; and a data file that holds another function (valid
    pickles, copied over this one's) is loaded and called as this one. Guarded, such
    a load is a miss: the index is removed (so that saving does not read it again)
    and the function compiles and writes its cache anew, as it does when there is
    none.

    Parameters
    ----------
    dispatcher : numba.core.registry.CPUDispatcher
        A function compiled with ``numba.njit(cache=True)``; anything else (no
        on-disk cache, ``NUMBA_DISABLE_JIT=1``'s plain function) is returned as it is.
    """
    try:
        cache = dispatcher._cache
        load = cache.load_overload
        index = cache._cache_file._index_path
    except Exception:
        return dispatcher

    py_func = getattr(dispatcher, "py_func", None)

    @functools.wraps(load)
    def load_overload(sig: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            cres = load(sig, *args, **kwargs)
            if cres is not None and not _is_overload_of(cres, py_func, sig):
                raise LookupError("the cache holds another function")  # swapped files
            return cres
        except Exception:  # unreadable or not this function's: a miss; compiled again,
            with contextlib.suppress(OSError):  # and its files rewritten
                os.unlink(index)
            return None

    cache.load_overload = load_overload
    return dispatcher
