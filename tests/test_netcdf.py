"""NetCDF writing: the in-memory and on-disk routes give the same file contents; the
marks; groups; recovery."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import suspension.netcdf as nc
from suspension.errors import OutputError
from suspension.outputs import FILE_ATTR, OWNER_ATTR


def _ds(n=1000):
    rng = np.random.default_rng(1)
    return xr.Dataset({"x": (("i", "j"), rng.standard_normal((n, 7))),
                       "label": (("j",), list("abcdefg"))},
                      coords={"i": np.arange(n)}, attrs={"seed": 3, "note": "é"})


def test_in_memory_and_direct_writes_hold_the_same_data(tmp_path, monkeypatch):
    group = xr.Dataset({"y": (("k",), np.arange(4.0))}, attrs={"fingerprint": "{}"})
    a = nc.write_netcdf(_ds(), tmp_path / "a.nc", groups={"g": group})
    monkeypatch.setattr(nc, "IN_MEMORY_BYTES", 0)  # force the direct HDF5 route
    b = nc.write_netcdf(_ds(), tmp_path / "b.nc", groups={"g": group})
    for path in (a, b):
        back = xr.open_dataset(path, engine="h5netcdf").load()
        xr.testing.assert_identical(back.drop_attrs(), _ds().drop_attrs())
        assert back.attrs[OWNER_ATTR] == "suspension" and back.attrs[FILE_ATTR] == path.name
        assert back.attrs["seed"] == 3 and back.attrs["note"] == "é"
        g = xr.open_dataset(path, engine="h5netcdf", group="g").load()
        np.testing.assert_array_equal(g["y"].values, np.arange(4.0))


def test_recover_writes_elsewhere_when_the_path_cannot_be_used(tmp_path, monkeypatch):
    import tempfile

    (tmp_path / "out").mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp_path / "rec"))
    (tmp_path / "rec").mkdir()
    monkeypatch.setattr(tempfile, "tempdir", None)
    with pytest.raises(OutputError, match="is a directory.*the finished result was saved to") as e:
        nc.write_netcdf(_ds(), tmp_path / "out", recover=True)
    back = xr.open_dataset(e.value.recovery_path, engine="h5netcdf").load()
    np.testing.assert_array_equal(back["x"].values, _ds()["x"].values)
