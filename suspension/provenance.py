"""Where a result came from: the package version and the source commit."""

from __future__ import annotations

import functools
import subprocess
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


__all__ = ["commit_id", "package_version"]
