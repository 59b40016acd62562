"""CF-1.10 metadata for the package's NetCDF files.

Every file the package writes goes through :func:`finish` (called by
:func:`suspension.io.netcdf.netcdf_writer`), which adds what a reader of CF files
expects: the global attributes ``Conventions``, ``title``, ``history`` (the
time and the command line, prepended to any history the data carried),
``source``, ``references`` and the provenance of
:func:`suspension.io.provenance.provenance_attrs` (package version, commit with its
dirty flag, library versions); and on every variable a ``long_name`` and, for
numbers with a physical dimension, ``units`` (UDUNITS spelling). Names the
package uses everywhere (``time``, ``frequency``, ``sample``, ...) are described
here once; the datasets' builders describe their own variables.

Components of different units (the DOFs of one response: metres and radians)
cannot share a CF ``units`` attribute: such variables carry the auxiliary
coordinate ``component_units`` (one unit per component) and say so in their
``comment``; a variable whose components share one unit gets it as ``units``.

>>> import numpy as np, xarray as xr
>>> ds = xr.Dataset({"mean": (("time", "dof"), np.zeros((2, 2)))},
...                 coords={"time": [0.0, 0.1], "dof": ["u_zz", "phi_xx"],
...                         "component_units": ("dof", ["m", "rad"])})
>>> out = finish(ds, "release.nc")
>>> out.attrs["Conventions"], out["time"].attrs["units"], "units" in out["mean"].attrs
('CF-1.10', 's', False)
>>> out["mean"].attrs["comment"]
'components have different units: see component_units'
"""

from __future__ import annotations

import datetime as _dt

import numpy as np

from suspension.io.provenance import command_line, provenance_attrs

CONVENTIONS = "CF-1.10"

REFERENCES = ("Dynamic analysis of models for suspension systems of ground vehicles with "
              "uncertain parameters (the paper this package reproduces); Soize, Probabilistic "
              "Engineering Mechanics 15 (2000) 277-294 for the random matrices")

#: long_name and units (None: not a number with a unit) of names used across files.
VOCABULARY: dict[str, tuple[str, str | None]] = {
    "time": ("time since the start of the simulation", "s"),
    "frequency": ("frequency", "Hz"),
    "percentile": ("percentile level", "percent"),
    "N": ("number of samples", "1"),
    "sample": ("sample index", "1"),
    "mode": ("mode number, by increasing natural frequency", "1"),
    "dof": ("degree of freedom", None),
    "measure": ("ride measure", None),
    "quantity": ("quantity of interest", None),
    "case": ("road case", None),
    "corner": ("corner of the platform", None),
    "parameter": ("uncertain parameter", None),
    "variable": ("uncertain parameter", None),
    "component_units": ("units of each component", None),
    "parameter_units": ("units of each parameter", None),
    "output": ("output", None),
    "input": ("input", None),
    "index": ("Sobol' index: first order (S1) or total (ST)", None),
}

MIXED = "components have different units: see component_units"


def finish(ds, filename: str, title: str | None = None):
    """``ds`` with the CF global attributes and the shared vocabulary added (a new
    Dataset; ``ds`` is not changed). Attributes the dataset already has win,
    except ``history``, which gets this write's line on top."""
    now = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    out = ds.copy(deep=False)
    attrs = dict(ds.attrs)
    history = f"{now}: {command_line()}"
    earlier = _text(attrs.get("history"))
    if earlier:
        history += "\n" + earlier
    prov = provenance_attrs()
    out.attrs = {
        "Conventions": CONVENTIONS,
        "title": title or attrs.pop("title", None) or _title_of(filename),
        "source": f"suspension {prov['suspension_version']}",
        "references": REFERENCES,
        **prov,
        **{k: v for k, v in attrs.items() if k not in ("Conventions", "history")},
        "history": history,
    }
    units_of = _component_units(ds)
    for name, var in out.variables.items():
        new = dict(var.attrs)
        long_name, units = VOCABULARY.get(name, (None, None))
        if long_name and "long_name" not in new:
            new["long_name"] = long_name
        # numbers only (a timedelta or datetime coordinate gets its units from xarray)
        numeric = var.dtype.kind in "iuf" and "units" not in var.encoding
        if units and "units" not in new and numeric:
            new["units"] = units
        if ("units" not in new and units_of and units_of[0] in var.dims
                and numeric and name not in ds.coords):
            if len(set(units_of[1])) == 1:
                new["units"] = units_of[1][0]
            else:
                new.setdefault("comment", MIXED)
        var.attrs = new
        if name in out.coords:
            var.encoding["_FillValue"] = None  # CF 2.5.1: coordinates have no fill value
    return out


def _component_units(ds) -> tuple[str, list[str]] | None:
    if "component_units" not in ds.coords:
        return None
    cu = ds.coords["component_units"]
    if cu.ndim != 1:  # not one unit per component: nothing to go by
        return None
    return cu.dims[0], [str(u) for u in cu.values]


def _text(value) -> str:
    """An attribute as text (a history of several lines may come as an array)."""
    if value is None:
        return ""
    if isinstance(value, bytes):
        return value.decode("utf-8", "backslashreplace")
    if isinstance(value, np.ndarray):
        return "\n".join(_text(v) for v in value.ravel())
    return str(value)


def _title_of(filename: str) -> str:
    stem = filename.rsplit(".", 1)[0]
    return f"suspension results: {stem.replace('_', ' ')}"


__all__ = ["CONVENTIONS", "MIXED", "VOCABULARY", "finish"]
