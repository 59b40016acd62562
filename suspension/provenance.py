"""Where a result came from: the package version, the source commit, the libraries
that computed it and the command that asked for it."""

from __future__ import annotations

import functools
import platform
import shlex
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path


def package_version() -> str:
    """The installed version of suspension (``importlib.metadata``), or "0+unknown"."""
    try:
        return version("suspension")
    except PackageNotFoundError:  # pragma: no cover - a bare source tree
        return "0+unknown"


@functools.cache
def commit_id() -> str:
    """The git commit of the package's source tree, with ``-dirty`` when tracked files
    were modified since; "unknown" when the package does not run from a checkout
    (looked up once per process).

    The checkout must be the one that holds this very package: an installed copy
    inside some other repository (a virtual environment in a project) is "unknown".
    """
    here = Path(__file__).resolve().parent

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", "-C", str(here), *args], capture_output=True,
                                 text=True, timeout=5)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip() if out.returncode == 0 else None

    top = git("rev-parse", "--show-toplevel")
    if not top or (Path(top) / "suspension" / "__init__.py").resolve() != here / "__init__.py":
        return "unknown"
    sha = git("rev-parse", "HEAD")
    if not sha:
        return "unknown"
    status = git("status", "--porcelain", "--untracked-files=no")
    return sha + ("-dirty" if status else "")


#: The libraries whose versions decide a result's numbers (or whether it could be
#: computed at all), recorded in every file; an absent one is recorded as such.
LIBRARIES = ("numpy", "scipy", "casadi", "xarray", "h5netcdf", "h5py", "numba", "dask",
             "exudyn", "SALib", "matplotlib")

#: The command line recorded in ``history``; the CLI sets it (``set_command``),
#: library use falls back to the interpreter's ``sys.argv``.
_COMMAND: list[str] | None = None


def set_command(argv: list[str] | None) -> None:
    """Record the command line that is running (``suspension <argv>``)."""
    global _COMMAND
    _COMMAND = None if argv is None else ["suspension", *argv]


def command_line() -> str:
    """The command that is running, as a shell would read it."""
    argv = _COMMAND if _COMMAND is not None else [Path(sys.argv[0]).name or "python",
                                                      *sys.argv[1:]]
    # arguments that are not UTF-8 (legal file names on Linux) come back as surrogates:
    # written as backslash escapes, so that the line can always be stored
    return shlex.join(argv).encode("utf-8", "surrogateescape").decode("utf-8",
                                                                      "backslashreplace")


@functools.cache
def library_versions() -> dict[str, str]:
    """Installed version of each of :data:`LIBRARIES` ("not installed" if absent), and
    Python's; read from the distributions' metadata, nothing is imported."""
    out = {"python": platform.python_version()}
    for name in LIBRARIES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def provenance_attrs() -> dict[str, str]:
    """The attributes every result file carries: ``suspension_version``, ``commit``
    (``-dirty`` when the source tree was modified), ``versions`` (one
    ``name=version`` per library, ``;``-separated) and ``platform``."""
    return {"suspension_version": package_version(), "commit": commit_id(),
            "versions": "; ".join(f"{k}={v}" for k, v in library_versions().items()),
            "platform": f"{platform.system()} {platform.machine()}"}


__all__ = ["LIBRARIES", "command_line", "commit_id", "library_versions", "package_version",
           "provenance_attrs", "set_command"]
