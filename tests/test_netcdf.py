"""NetCDF writing: the in-memory and on-disk routes give the same file contents; the
marks; groups; recovery."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import suspension.io.netcdf as nc
from suspension.errors import OutputError
from suspension.io.outputs import FILE_ATTR, OWNER_ATTR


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


def test_every_file_carries_cf_attributes_and_provenance(tmp_path):
    from importlib.metadata import version

    from suspension.io import cf
    from suspension.io import provenance

    provenance.set_command(["frf", "--config", "my car.toml"])
    try:
        path = nc.write_netcdf(_ds(4), tmp_path / "a.nc")
    finally:
        provenance.set_command(None)
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.attrs["Conventions"] == "CF-1.10" and ds.attrs["title"]
        # the command line as a shell reads it, quoting kept
        assert ds.attrs["history"].endswith(": suspension frf --config 'my car.toml'")
        assert f"numpy={version('numpy')}" in ds.attrs["versions"].split("; ")
        assert f"scipy={version('scipy')}" in ds.attrs["versions"].split("; ")
        assert ds.attrs["commit"] == provenance.commit_id()
        assert ds.attrs["seed"] == 3  # the data's own attributes are kept
        assert "_FillValue" not in ds["i"].encoding  # CF 2.5.1: none on a coordinate
        back = ds.load()
    # written again (a result read back and saved): the history grows, a line per write
    again = nc.write_netcdf(back, tmp_path / "b.nc")
    with xr.open_dataset(again, engine="h5netcdf") as ds:
        lines = ds.attrs["history"].splitlines()
        assert len(lines) == 2 and lines[1].endswith("'my car.toml'")
        assert ds.attrs["Conventions"] == cf.CONVENTIONS


def test_mixed_units_are_never_given_one_units_attribute(tmp_path):
    ds = xr.Dataset({"U": (("time", "dof"), np.zeros((2, 3)))},
                    coords={"time": [0.0, 1.0], "dof": ["u_zz", "phi_xx", "u_dd"],
                            "component_units": ("dof", ["m", "rad", "m"])})
    path = nc.write_netcdf(ds, tmp_path / "u.nc")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        assert "units" not in back["U"].attrs and "component_units" in back["U"].attrs["comment"]
        assert back["time"].attrs["units"] == "s"
    same = ds.assign_coords(component_units=("dof", ["m", "m", "m"]))
    path = nc.write_netcdf(same, tmp_path / "m.nc")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        assert back["U"].attrs["units"] == "m"


# Found by the attack review of the CF metadata: none of these may stop a write.
def _small():
    return xr.Dataset({"x": ("time", np.arange(3.0))}, coords={"time": [0.0, 1.0, 2.0]})


def test_a_history_of_several_lines_as_an_array_is_kept(tmp_path):
    path = nc.write_netcdf(_small().assign_attrs(history=np.array(["a", "b"])),
                           tmp_path / "h.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert ds.attrs["history"].splitlines()[1:] == ["a", "b"]


def test_a_timedelta_time_coordinate_keeps_xarrays_own_units(tmp_path):
    ds = xr.Dataset({"x": ("time", np.arange(3.0))},
                    coords={"time": np.array([1, 2, 3], dtype="timedelta64[s]")})
    path = nc.write_netcdf(ds, tmp_path / "td.nc")
    with xr.open_dataset(path, engine="h5netcdf") as back:
        assert back["time"].dtype.kind == "m"


def test_a_scalar_component_units_is_no_unit_table(tmp_path):
    ds = xr.Dataset({"x": ("dof", [1.0, 2.0])},
                    coords={"dof": ["a", "b"], "component_units": "m"})
    nc.write_netcdf(ds, tmp_path / "cu.nc")


def test_a_command_line_that_is_not_utf8_is_recorded_escaped(tmp_path, monkeypatch):
    """A file name with Latin-1 bytes (legal on Linux) reaches sys.argv as surrogates;
    h5py cannot store those: the history gets backslash escapes instead."""
    import sys

    from suspension.io import provenance

    monkeypatch.setattr(sys, "argv", ["suspension", "mc", "--out", "d\udce9/r.nc"])
    path = nc.write_netcdf(_small(), tmp_path / "u.nc")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        assert "d\\xe9/r.nc" in ds.attrs["history"]  # the byte, escaped
    assert provenance.command_line().isprintable()
