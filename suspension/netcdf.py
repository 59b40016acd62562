"""Writing NetCDF results: checked, atomic, marked as the package's, without a Dask lock."""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from suspension.outputs import (
    OWNER,
    OWNER_ATTR,
    atomic_write,
    check_free_space,
    check_output_file,
    write_or_recover,
)


def write_netcdf(ds, path: str | os.PathLike, overwrite: bool = False,
                 groups: dict | None = None, recover: bool = False, after=None) -> Path:
    """Write an ``xarray.Dataset`` to ``path`` (h5netcdf), atomically.

    The path is checked first (:func:`suspension.outputs.check_output_file`: a
    file the package did not write is replaced only with ``overwrite=True``,
    anything but a regular file never), the free space is checked against the
    dataset's size, and the file is written under a temporary name beside
    ``path`` and moved into place only when complete, so a failed write leaves
    no half-written file. The file is marked ``created_by = "suspension"``.

    ``groups`` maps NetCDF group names to further datasets written into the same
    file; ``after(tmp_path)`` may add more (variables streamed from disk). With ``recover=True`` (a result that took long to compute), a failed
    write saves the file to a recovery path that the ``OutputError`` names.
    """
    path = check_output_file(path, overwrite=overwrite)

    return (write_or_recover if recover else atomic_write)(path, netcdf_writer(ds, groups,
                                                                                 after))


def netcdf_writer(ds, groups: dict | None = None, after=None):
    """A function ``write(tmp_path)`` that writes ``ds`` (and ``groups``) there,
    marked as the package's, after checking the free space: what
    :func:`suspension.outputs.atomic_write` and output directories call."""
    ds = ds.assign_attrs({OWNER_ATTR: OWNER})
    groups = dict(groups or {})
    size = ds.nbytes + sum(g.nbytes for g in groups.values())

    def write(tmp: Path) -> None:
        # With a Dask client alive, xarray would take a *distributed* write lock,
        # i.e. ask the scheduler, which may be the thing that just failed; the
        # data are in memory, so write with Dask's synchronous scheduler.
        try:
            import dask

            local = dask.config.set(scheduler="synchronous")
        except ImportError:
            local = contextlib.nullcontext()
        with local:
            # HDF5 may crash on a full disk rather than fail cleanly: do not let it try.
            check_free_space(tmp, int(size * 1.05) + (1 << 16))
            ds.to_netcdf(tmp, engine="h5netcdf")
            for name, group in groups.items():
                group.to_netcdf(tmp, mode="a", group=name, engine="h5netcdf")
            if after is not None:
                after(tmp)

    return write
