"""Where results go: output paths that never destroy what the package did not write.

Every file the package writes goes through here (NetCDF results, figures,
reports, checkpoints), under four rules:

* **Checked before computing.** :func:`check_output_file` and
  :class:`OutputDirectory` refuse, before any work starts, a path that is empty,
  is a directory, a device, a pipe or a symbolic link, sits under a file, cannot
  be written, or holds a file that this package did not write (unless
  ``overwrite=True``, which still never replaces anything but a regular file).
* **Atomic.** A file is written under a temporary name beside its target and
  moved into place only when complete (:func:`atomic_write`); the temporary file
  is removed on every exit path, and stale ones left by a killed run are removed
  by the next run that holds the lock (:func:`remove_stale_temporaries`).
* **Exclusive.** :func:`output_lock` keeps two runs off one output (POSIX
  ``fcntl`` locks, released by the kernel when a process dies).
* **Recoverable.** When the final write of a finished computation fails (disk
  full, permissions changed meanwhile), :func:`write_or_recover` saves it to a
  recovery path in the temporary directory and says where.

Files are recognised as the package's own by the global attributes
``created_by = "suspension"`` and ``suspension_file = <its name>`` (NetCDF), or,
inside a study directory, by the directory's manifest, which lists every file the
package wrote there with its SHA-256 (recorded before the file is moved into
place): a listed file that was edited since is no longer the package's to replace.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import re
import stat
import tempfile
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

from suspension.errors import OutputError, ResourceError

#: Global attributes that mark a NetCDF file as written by this package, at its path.
OWNER_ATTR = "created_by"
OWNER = "suspension"
FILE_ATTR = "suspension_file"
#: What a Monte Carlo run's checkpoint beside its output is called (a reserved name).
CHECKPOINT_SUFFIX = ".partial.nc"
#: The manifest of a study directory.
MANIFEST = ".suspension-manifest.json"
MANIFEST_FORMAT = 2
_TMP = re.compile(r"^\.(?P<name>.+)\.[0-9a-f]{32}\.tmp$")


def _describe(exc: OSError) -> str:
    return exc.strerror or str(exc)


def as_path(path: Any, what: str = "output") -> Path:
    """``path`` as a :class:`~pathlib.Path`, refusing empty or non-path values."""
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise OutputError(f"{what} is {path!r}; it must be a file path (str or os.PathLike)")
    text = os.fspath(path)
    if not isinstance(text, str) or not text.strip():
        raise OutputError(f"{what} is {text!r}; it must be a non-empty file path")
    if "\x00" in text:
        raise OutputError(f"{what} {text!r} contains a NUL byte")
    return Path(text)


def _existing_ancestor(path: Path) -> Path:
    p = path.absolute().parent
    while not os.path.lexists(p):
        p = p.parent
    return p


def _check_parent(path: Path, what: str) -> None:
    """The parent directory exists or can be created, and can be written."""
    anc = _existing_ancestor(path)
    if not anc.is_dir():
        raise OutputError(f"cannot write {what} {path}: {anc} is not a directory")
    try:
        fd, probe = tempfile.mkstemp(dir=anc, prefix=".suspension-probe-")
    except OSError as exc:
        raise OutputError(f"cannot write {what} {path}: {anc}: {_describe(exc)}") from None
    os.close(fd)
    os.unlink(probe)


def markdown_mark(name: str) -> str:
    """The last line of a markdown report the package writes (see :func:`is_own_result`)."""
    return f"<!-- created_by: {OWNER}; suspension_file: {name} -->\n"


def toml_mark(name: str) -> str:
    """The last line of a scenario file the package writes (see :func:`is_own_result`)."""
    return f"# created_by: {OWNER}; suspension_file: {name}\n"


def is_own_result(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a NetCDF file this package wrote *at this path*: its
    ``created_by`` attribute says suspension and its ``suspension_file`` attribute
    names the file (a dataset derived from a result and saved elsewhere keeps the
    attributes but not the name, and is the user's); or a markdown report ending in
    :func:`markdown_mark` of its own name, or a TOML scenario in :func:`toml_mark`."""
    if Path(path).suffix in (".md", ".toml"):
        mark = (markdown_mark if Path(path).suffix == ".md" else toml_mark)(Path(path).name)
        try:
            with open(path, "rb") as f:
                f.seek(0, os.SEEK_END)
                f.seek(max(0, f.tell() - 200))
                tail = f.read().decode("utf-8", "replace")
        except OSError:
            return False
        return tail.endswith(mark)
    try:
        import h5py

        with h5py.File(path, "r") as f:
            owner, name = f.attrs.get(OWNER_ATTR), f.attrs.get(FILE_ATTR)
    except Exception:  # not HDF5, unreadable, truncated: not ours
        return False
    owner = owner.decode() if isinstance(owner, bytes) else owner
    name = name.decode() if isinstance(name, bytes) else name
    return owner == OWNER and name == Path(path).name


def _name_max(directory: Path) -> int:
    try:
        return os.pathconf(directory, "PC_NAME_MAX")
    except (OSError, ValueError):
        return 255


def check_output_file(path: Any, overwrite: bool = False, what: str = "output") -> Path:
    """Check that a result may be written at ``path``; nothing is created.

    Parameters
    ----------
    path : str or os.PathLike
        The file to be written.
    overwrite : bool
        Allow replacing a regular file that this package did not write.
    what : str
        How to name the path in messages.

    Returns
    -------
    Path

    Raises
    ------
    OutputError
        The path is empty, a directory, not a regular file, a symbolic link,
        a checkpoint's name, too long, under a file or unwritable, or holds a
        foreign file and ``overwrite`` is false.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> (d / "thesis.nc").write_text("my data")
    7
    >>> check_output_file(d / "thesis.nc")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    suspension.errors.OutputError: ...thesis.nc holds a file that suspension did not write...
    """
    raw = path
    path = as_path(path, what)
    if path.name in ("", ".", "..") or os.fspath(raw).endswith(os.sep):
        raise OutputError(f"{what} {path} names a directory; give a file name such as result.nc")
    if what == "output" and path.name.endswith(CHECKPOINT_SUFFIX):
        raise OutputError(f"{what} {path} has the name of a run's checkpoint "
                          f"(*{CHECKPOINT_SUFFIX}); choose another name")
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"cannot use {what} {path}: {_describe(exc)}") from None
    if st is not None:
        if stat.S_ISLNK(st.st_mode):
            raise OutputError(f"{what} {path} is a symbolic link; give the path of a regular "
                              "file (the package does not write through links)")
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{what} {path} is a directory; give a file name inside it")
        if not stat.S_ISREG(st.st_mode):
            raise OutputError(f"{what} {path} is not a regular file (a device, pipe or socket); "
                              "the package writes only regular files")
        if not overwrite and not is_own_result(path):
            raise OutputError(f"{what} {path} holds a file that suspension did not write; "
                              "choose another path, or pass overwrite=True (--overwrite) to "
                              "replace it")
    _check_parent(path, what)
    longest = max(len(temporary_name(path).name.encode()),
                  len(f".{path.name}.lock".encode()))
    if longest > _name_max(_existing_ancestor(path)):
        raise OutputError(f"{what} {path}: the name is too long ({len(path.name.encode())} "
                          "bytes) for the temporary and lock files beside it; shorten it by "
                          f"{longest - _name_max(_existing_ancestor(path))} bytes")
    return path


def free_bytes(path: str | os.PathLike) -> int:
    """Bytes available to this user on the file system that would hold ``path``."""
    st = os.statvfs(_existing_ancestor(Path(path)) if not Path(path).is_dir() else path)
    return st.f_bavail * st.f_frsize


def check_free_space(path: str | os.PathLike, need_bytes: int, what: str = "output") -> None:
    """Refuse (``ResourceError``) when ``need_bytes`` will not fit beside ``path``."""
    have = free_bytes(path)
    if need_bytes > have:
        raise ResourceError(f"{what} {path} needs about {size_text(need_bytes)} but its file "
                            f"system has {size_text(have)} free; free some space or write "
                            "elsewhere")


def require_memory(need_bytes: int, needs: str, detail: str, advice: str,
                   limit_bytes: int | None = None) -> int:
    """Refuse (:class:`ResourceError`) work whose estimated memory exceeds the limit
    (default: the memory available now), before anything is allocated. ``needs`` is
    the subject and verb ("this run needs"), ``detail`` what the estimate is made of."""
    limit = available_memory_bytes() if limit_bytes is None else int(limit_bytes)
    if need_bytes > limit:
        raise ResourceError(f"{needs} about {size_text(need_bytes)} of memory ({detail}), more than "
                            f"the {size_text(limit)} available; {advice}")
    return need_bytes


def available_memory_bytes() -> int:
    """Memory available to a new allocation (``MemAvailable``), in bytes."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def size_text(n: float) -> str:
    """Bytes in words (decimal units), for messages."""
    for unit in ("B", "kB", "MB", "GB", "TB", "PB", "EB"):
        if abs(n) < 1000 or unit == "EB":
            return f"{n:.3g} {unit}"
        n /= 1000
    return f"{n:.3g} EB"  # pragma: no cover


def temporary_name(path: Path) -> Path:
    """The temporary file beside ``path`` that :func:`atomic_write` uses."""
    return path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")


def atomic_write(path: Path, writer: Callable[[Path], Any]) -> Path:
    """Call ``writer(tmp)`` on a temporary file beside ``path``, then move it into
    place; the temporary file is removed if anything fails. OS errors become
    :class:`OutputError` naming ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the directory of {path}: {_describe(exc)}") from None
    tmp = temporary_name(path)
    try:
        writer(tmp)
        os.replace(tmp, path)
    except (OSError, RuntimeError) as exc:  # h5py reports some write failures as RuntimeError
        if isinstance(exc, OutputError):
            raise
        detail = _describe(exc) if isinstance(exc, OSError) else str(exc)
        raise OutputError(f"cannot write {path}: {detail}") from exc
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
    return path


def remove_stale_temporaries(directory: Path, names: Sequence[str] | None = None) -> list[Path]:
    """Remove temporary files that :func:`atomic_write` left in ``directory`` when a
    run was killed (only for target ``names``, if given). Call with the lock held."""
    removed = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for entry in entries:
        m = _TMP.match(entry.name)
        if m and (names is None or m.group("name") in names) and entry.is_file(follow_symlinks=False):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
    return removed


def _check_lock_file(lock: Path) -> None:
    """A file at the lock's path must be a lock this package wrote: a regular file
    holding nothing or a process number."""
    try:
        st = os.lstat(lock)
    except FileNotFoundError:
        return
    except OSError as exc:
        raise OutputError(f"cannot use the lock {lock}: {_describe(exc)}") from None
    ours = stat.S_ISREG(st.st_mode) and st.st_size <= 20
    if ours and st.st_size:
        try:
            with open(lock, "rb") as f:
                ours = f.read(21).strip().isdigit()
        except OSError:
            ours = False
    if not ours:
        raise OutputError(f"{lock} is in the way of the package's lock file and was not "
                          "written by it; move it")


@contextlib.contextmanager
def output_lock(path: Path, what: str = "output") -> Iterator[Path]:
    """Hold an exclusive lock on ``path`` (the lock file ``.NAME.lock`` beside it).

    A second run on the same output gets :class:`OutputError` at once, naming the
    process that holds it. The kernel releases the lock of a killed process; the
    lock file is removed on release (after checking that it is still the file
    that was locked, so that a waiting run never locks an unlinked file).
    """
    import fcntl

    path = Path(path)
    lock = path.with_name(f".{path.name}.lock")
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"cannot create the directory of {path}: {_describe(exc)}") from None
    for _ in range(100):
        _check_lock_file(lock)
        try:  # never through a link: a link there is not the package's lock
            fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        except OSError as exc:
            raise OutputError(f"cannot lock {what} {path}: {lock}: {_describe(exc)}") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            holder = ""
            with contextlib.suppress(OSError, ValueError):
                holder = os.pread(fd, 64, 0).decode().strip()
            os.close(fd)
            if exc.errno in (errno.EAGAIN, errno.EACCES):
                raise OutputError(f"another run is writing {what} {path} (lock {lock} held"
                                  f"{' by process ' + holder if holder else ''}); wait for it "
                                  "or choose another output") from None
            raise OutputError(f"cannot lock {what} {path}: {_describe(exc)}") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed the file meanwhile: lock the new one
    else:  # pragma: no cover
        raise OutputError(f"cannot lock {what} {path}: the lock file keeps changing")
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield lock
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock)
        os.close(fd)


def write_or_recover(path: Path, writer: Callable[[Path], Any], what: str = "result",
                     first_error: Exception | None = None) -> Path:
    """:func:`atomic_write`, and when that fails (or ``first_error`` says the path
    cannot be used), the same writer into a recovery file in the temporary
    directory; the :class:`OutputError` then names it (and carries it as
    ``recovery_path``). Use for results that took time to compute."""
    first = first_error
    if first is None:
        try:
            return atomic_write(path, writer)
        except (OutputError, ResourceError) as exc:
            first = exc
    recovery = Path(tempfile.gettempdir()) / (
        f"suspension-recovered-{time.strftime('%Y%m%d-%H%M%S')}-{uuid.uuid4().hex[:6]}-"
        f"{Path(path).name[-100:]}")
    try:
        atomic_write(recovery, writer)
    except (OutputError, ResourceError) as exc:
        raise OutputError(f"{first}; the finished {what} could not be saved elsewhere "
                          f"either ({exc})") from None
    err = OutputError(f"{first}; the finished {what} was saved to {recovery}")
    err.recovery_path = recovery
    raise err from None


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


class OutputDirectory:
    """A directory of results (the paper's study) that the package may write into.

    Construct to check (no side effects); :meth:`open` takes the lock and records
    the run as running; :meth:`write` writes one planned file atomically, its
    SHA-256 recorded in the manifest *before* it is moved into place, so that every
    file the package wrote is recognised and nothing else is; :meth:`close`
    records the run as complete and removes the previous run's files that this
    run did not write again. The previous study's files are replaced one by one
    as the new ones are ready, never deleted up front: an interrupted run keeps
    everything, old and new, listed in the manifest as the package's.

    Parameters
    ----------
    path : path
        The directory: new, empty, or holding only a previous run's files.
    planned : sequence of str
        The relative paths the run may write (checked for collisions up front).
    settings : dict
        The run's settings, recorded in the manifest.
    overwrite : bool
        Write beside files the package did not write (they are never touched;
        one at a planned path is still refused).
    """

    def __init__(self, path: Any, planned: Sequence[str], settings: dict,
                 overwrite: bool = False) -> None:
        self.path = as_path(path, "output directory")
        self.planned = tuple(planned)
        self.settings = settings
        self.written: dict[str, str] = {}
        self._lock = None
        if os.path.lexists(self.path) and not self.path.is_dir():
            raise OutputError(f"output directory {self.path} exists and is not a directory; "
                              "choose a directory name")
        _check_parent(self.path / MANIFEST, "output directory")
        for d in self._dirs():
            sub = self.path / d
            if d != "." and os.path.lexists(sub):
                if os.path.islink(sub) or not sub.is_dir():
                    raise OutputError(
                        f"{sub} is {'a symbolic link' if os.path.islink(sub) else 'not a directory'}"
                        "; the study writes its files there and never through links or over "
                        "files: move it or choose another directory")
                _check_parent(sub / MANIFEST, "output directory")
        own, foreign = self._inventory()
        clash = sorted(set(self.planned) & foreign)
        if clash:
            raise OutputError(
                f"{self.path} holds {', '.join(clash[:5])}{' ...' if len(clash) > 5 else ''}, "
                "which suspension did not write (or which was edited since); the study would "
                "replace it, and does not even with --overwrite: move it or choose another "
                "directory")
        if foreign and not overwrite:
            shown = ", ".join(sorted(foreign)[:5]) + (" ..." if len(foreign) > 5 else "")
            raise OutputError(
                f"{self.path} holds {len(foreign)} file(s) that suspension did not write "
                f"({shown}); choose a new or empty directory, or pass --overwrite "
                "(overwrite=True) to write beside them: only the package's own files are "
                "ever replaced")

    # -- inventory ------------------------------------------------------------
    def _manifest_files(self) -> dict[str, list[str]]:
        """The manifest's files with their accepted hashes (nothing if unreadable)."""
        try:
            data = json.loads((self.path / MANIFEST).read_text())
        except (OSError, ValueError):
            return {}
        if not isinstance(data, dict) or data.get("created_by") != OWNER:
            return {}
        files = data.get("files")
        if not isinstance(files, dict):
            return {}
        out = {}
        for rel, digests in files.items():
            digests = [digests] if isinstance(digests, str) else digests
            if isinstance(rel, str) and isinstance(digests, list):
                ok = [d for d in digests if isinstance(d, str) and len(d) == 64]
                if ok:  # an entry without a hash vouches for nothing
                    out[rel] = ok
        return out

    def _inventory(self) -> tuple[dict[str, str], set[str]]:
        """(own files with their current hash, foreign entries), relative paths."""
        if not self.path.is_dir():
            return {}, set()
        listed = self._manifest_files()
        planned_dirs = set(self._dirs())
        own, foreign = {}, set()

        def cannot_list(exc: OSError) -> None:
            raise OutputError(f"cannot list {exc.filename}: {_describe(exc)}; the study "
                              "writes only where it can see what is there") from None

        for root, dirs, files in os.walk(self.path, onerror=cannot_list):
            rel_root = os.path.normpath(os.path.relpath(root, self.path))
            for d in list(dirs):
                rel = os.path.normpath(os.path.join(rel_root, d))
                if os.path.islink(os.path.join(root, d)) or rel not in planned_dirs:
                    foreign.add(rel + "/")
                    dirs.remove(d)  # a foreign directory is not looked into, nor touched
            for f in files:
                rel = os.path.normpath(os.path.join(rel_root, f))
                full = os.path.join(root, f)
                if rel_root == "." and f in (MANIFEST, f".{MANIFEST}.lock"):
                    continue
                m = _TMP.match(f)
                if m and os.path.normpath(os.path.join(rel_root, m.group("name"))) in (
                        *self.planned, MANIFEST):
                    continue  # our stale temporaries: removed under the lock
                if rel in listed and os.path.isfile(full) and not os.path.islink(full):
                    digest = sha256_file(Path(full))
                    if digest in listed[rel]:
                        own[rel] = digest
                        continue
                foreign.add(rel)
        return own, foreign

    # -- life cycle -------------------------------------------------------------
    def open(self) -> OutputDirectory:
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create {self.path}: {_describe(exc)}") from None
        self._lock = output_lock(self.path / MANIFEST, "output directory")
        self._lock.__enter__()
        try:
            self._previous, _ = self._inventory()  # again, now that we hold the lock
            for d in self._dirs():
                names = [os.path.basename(p) for p in (*self.planned, MANIFEST)
                         if (os.path.dirname(p) or ".") == d]
                remove_stale_temporaries(self.path / d, names)
            self._files = {rel: [h] for rel, h in self._previous.items()}
            self._save_manifest("running")
        except BaseException:
            self._release()
            raise
        return self

    def _dirs(self) -> list[str]:
        return sorted({"."} | {os.path.dirname(p) or "." for p in self.planned})

    def _save_manifest(self, status: str) -> None:
        from importlib.metadata import PackageNotFoundError, version

        try:
            ver = version("suspension")
        except PackageNotFoundError:  # pragma: no cover
            ver = "unknown"
        data = {"created_by": OWNER, "format": MANIFEST_FORMAT, "version": ver,
                "status": status, "settings": self.settings,
                "dirs": [d for d in self._dirs() if d != "."],
                "files": self._files, "updated": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        text = json.dumps(data, indent=1, sort_keys=True) + "\n"
        atomic_write(self.path / MANIFEST, lambda tmp: Path(tmp).write_text(text))

    def file(self, rel: str) -> Path:
        """The target path of planned file ``rel`` (its directory created)."""
        if rel not in self.planned:
            raise ValueError(f"{rel} is not among the planned files")  # a bug, not input
        target = self.path / rel
        try:
            target.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"cannot create {target.parent}: {_describe(exc)}") from None
        return target

    def write(self, rel: str, writer: Callable[[Path], Any]) -> Path:
        """Write planned file ``rel`` with ``writer(tmp_path)``: the temporary file's
        hash goes into the manifest first, then the file is moved into place."""
        target = self.file(rel)

        def record_then_move(tmp: Path) -> None:
            writer(tmp)
            digest = sha256_file(Path(tmp))
            self._files[rel] = [*self._files.get(rel, [])[-1:], digest]
            self._save_manifest("running")
            self.written[rel] = digest

        return atomic_write(target, record_then_move)

    def close(self) -> None:
        """Record the run as complete; remove the previous run's files that this run
        did not write again (they would describe another run)."""
        try:
            for rel in sorted(set(self._previous) - set(self.written)):
                with contextlib.suppress(FileNotFoundError):
                    if sha256_file(self.path / rel) == self._previous[rel]:
                        os.unlink(self.path / rel)
            self._files = {rel: [h] for rel, h in self.written.items()}
            self._save_manifest("complete")
        finally:
            self._release()

    def abort(self) -> None:
        """Record an interrupted run: everything stays, listed as the package's.
        Never raises (the error that stopped the run is the one to report)."""
        try:
            self._save_manifest("interrupted")
        except Exception:
            pass
        finally:
            self._release()

    def _release(self) -> None:
        if self._lock is not None:
            lock, self._lock = self._lock, None
            with contextlib.suppress(Exception):
                lock.__exit__(None, None, None)


__all__ = ["MANIFEST", "OWNER", "OWNER_ATTR", "OutputDirectory", "atomic_write",
           "available_memory_bytes", "check_free_space", "check_output_file", "free_bytes",
           "is_own_result", "output_lock", "remove_stale_temporaries", "require_memory",
           "size_text",
           "write_or_recover"]
