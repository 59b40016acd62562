"""The result of a Monte Carlo study and its NetCDF form."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from suspension.io.netcdf import write_netcdf
from suspension.model.parameters import UNITS


@dataclass(frozen=True)
class MonteCarloResult:
    """Statistics of a Monte Carlo study.

    Shapes: ``P`` points (times, frequencies, or one quantity), ``C`` components
    (DOFs or modes), ``N`` samples used, ``d`` uncertain variables.

    Attributes
    ----------
    kind : {"transient", "frf", "modal"}
    point_dim, component_dim : str
        Names of the point and component axes (``time``/``frequency``/``quantity``,
        ``dof``/``mode``).
    points : ndarray (P,)
    components : tuple of str (C)
    units : tuple of str (C)
        The unit of each component (of its response; FRFs: per unit input).
    variables : tuple of str (d)
        The uncertain parameters, in the paper's order V1..V16 first.
    samples : ndarray (N, d) or None
        The sampled parameter values; None for a run with ``keep_samples=False``
        (``ProbabilisticModel.sample_values(0, N, seed, sampler, N)`` regenerates
        them bit for bit, from the seed and sampler in ``attrs``).
    mean, std, min, max : ndarray (P, C)
        Sample mean, unbiased standard deviation and envelope of the response
        (``|H|`` for FRF studies).
    percentile_levels : ndarray (Q,)
    percentiles : ndarray (Q, P, C)
    percentile_method : str
        ``"exact"`` (responses kept) or ``"histogram, bins=..."``.
    confidence : float
    band_low, band_high : ndarray (P, C)
        The central ``confidence`` band: percentiles ``(1 -+ confidence)/2``.
    conv : ndarray (N,)
        Eq. (12): ``conv(k) = sqrt(1/k sum_{j<=k} int ||U_j||^2)`` for k = 1..N.
    energies : ndarray (N,)
        The per-sample integrals inside Eq. (12).
    nominal : ndarray (P, C)
        The response of the mean model.
    responses : ndarray (N, P, C) or None
        The responses, when kept; ``raw`` holds complex ``H`` for FRF studies.
        A run with an ``output`` keeps them on disk, block by block, so that
        their size is bounded by disk, not memory: ``responses`` is then a
        read-only ``numpy.memmap`` of the output file and ``raw`` is None (the
        file holds ``H_real`` and ``H_imag``; :meth:`from_netcdf` reads them).
    attrs : dict of str
        Seed, sampler, dispersions, package version, commit, timing, ...
    """

    kind: str
    point_dim: str
    points: np.ndarray
    component_dim: str
    components: tuple[str, ...]
    variables: tuple[str, ...]
    samples: np.ndarray | None
    mean: np.ndarray
    std: np.ndarray
    min: np.ndarray
    max: np.ndarray
    percentile_levels: np.ndarray
    percentiles: np.ndarray
    percentile_method: str
    confidence: float
    band_low: np.ndarray
    band_high: np.ndarray
    conv: np.ndarray
    energies: np.ndarray
    nominal: np.ndarray
    responses: np.ndarray | None = None
    raw: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)
    units: tuple[str, ...] = ()

    @property
    def n_samples(self) -> int:
        return int(self.conv.size)

    def to_xarray(self, responses: bool = True):
        """The result as an ``xarray.Dataset`` (coordinates ``sample``, the point
        axis, the component axis, ``parameter``, ``percentile``, ``N``); the kept
        responses are included unless ``responses=False``."""
        import xarray as xr

        P, C = self.point_dim, self.component_dim
        meta = self.variable_attrs()
        data = {
            "mean": ((P, C), self.mean, meta["mean"]),
            "std": ((P, C), self.std, meta["std"]),
            "min": ((P, C), self.min, meta["min"]),
            "max": ((P, C), self.max, meta["max"]),
            "band_low": ((P, C), self.band_low, meta["band_low"]),
            "band_high": ((P, C), self.band_high, meta["band_high"]),
            "nominal": ((P, C), self.nominal, meta["nominal"]),
            "percentiles": (("percentile", P, C), self.percentiles, meta["percentiles"]),
            "conv": (("N",), self.conv, meta["conv"]),
            "energy": (("sample",), self.energies, meta["energy"]),
        }
        if self.samples is not None:
            data["samples"] = (("sample", "parameter"), self.samples, meta["samples"])
        if responses and self.responses is not None:
            data["response"] = (("sample", P, C), self.responses, meta["response"])
        if responses and self.raw is not None:
            data["H_real"] = (("sample", P, C), self.raw.real, meta["H_real"])
            data["H_imag"] = (("sample", P, C), self.raw.imag, meta["H_imag"])
        coords = {
            P: self.points,
            C: list(self.components),
            **({"component_units": ((C,), list(self.units))} if self.units else {}),
            "parameter": np.array(self.variables, dtype=str),  # str even when empty
            "parameter_units": (("parameter",),
                                np.array([UNITS.get(v, "") for v in self.variables], dtype=str),
                                {"long_name": "unit of each uncertain parameter"}),
            "percentile": self.percentile_levels,
            "N": np.arange(1, self.conv.size + 1),
            "sample": np.arange(self.conv.size),
        }
        attrs = {"title": f"Monte Carlo {self.kind} study: statistics of {self.n_samples} "
                          "samples",
                 **self.attrs, "kind": self.kind, "percentile_method": self.percentile_method,
                 "confidence": self.confidence}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def variable_attrs(self) -> dict[str, dict[str, str]]:
        """CF ``long_name`` (and ``units`` or a ``comment``) of each variable the result
        writes; the components' units are filled in by :func:`suspension.io.cf.finish`
        from ``component_units``."""
        what = _WHAT.get(self.kind, f"{self.kind} response")
        pct = f"{100 * self.confidence:g} %"
        norm = ("a norm over the components, each in its unit (component_units), integrated "
                f"over the {self.point_dim} axis")
        return {
            "mean": {"long_name": f"sample mean of the {what}"},
            "std": {"long_name": f"sample standard deviation of the {what}"},
            "min": {"long_name": f"sample minimum of the {what}"},
            "max": {"long_name": f"sample maximum of the {what}"},
            "band_low": {"long_name": f"lower bound of the central {pct} band of the {what}"},
            "band_high": {"long_name": f"upper bound of the central {pct} band of the {what}"},
            "nominal": {"long_name": f"{what} of the mean model"},
            "percentiles": {"long_name": f"sample percentiles of the {what} "
                                         f"({self.percentile_method})"},
            "response": {"long_name": f"{what} of each sample"},
            "H_real": {"long_name": f"real part of the complex frequency response of each "
                                    "sample"},
            "H_imag": {"long_name": f"imaginary part of the complex frequency response of "
                                    "each sample"},
            "conv": {"long_name": "Eq. (12) convergence function conv(N)",
                     "comment": "sqrt of the running mean of energy; " + norm},
            "energy": {"long_name": "per-sample integral of ||U||^2 inside Eq. (12)",
                       "comment": norm},
            "samples": {"long_name": "sampled values of the uncertain parameters",
                        "comment": "unit: parameter_units"},
        }

    def to_netcdf(self, path: str | os.PathLike, responses: bool = True) -> Path:
        """Write NetCDF (h5netcdf) atomically: a temporary file moved into place."""
        return write_netcdf(self.to_xarray(responses=responses), Path(path))

    @classmethod
    def from_netcdf(cls, path: str | os.PathLike) -> MonteCarloResult:
        """Read a result written by :meth:`to_netcdf`; arrays come back identical."""
        import xarray as xr

        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
        attrs = {k: v for k, v in ds.attrs.items() if k not in _WRITTEN}
        kind = attrs.pop("kind")
        method = attrs.pop("percentile_method")
        confidence = float(attrs.pop("confidence"))
        P, C = ds["mean"].dims
        raw = None
        if "H_real" in ds:
            raw = complex_from_parts(ds["H_real"].values, ds["H_imag"].values)
        return cls(
            kind=kind, point_dim=P, points=ds[P].values, component_dim=C,
            components=tuple(str(c) for c in ds[C].values),
            units=tuple(str(u) for u in ds["component_units"].values) if "component_units" in ds.coords else (),
            variables=tuple(str(v) for v in ds["parameter"].values),
            samples=ds["samples"].values if "samples" in ds else None, mean=ds["mean"].values, std=ds["std"].values,
            min=ds["min"].values, max=ds["max"].values,
            percentile_levels=ds["percentile"].values, percentiles=ds["percentiles"].values,
            percentile_method=method, confidence=confidence,
            band_low=ds["band_low"].values, band_high=ds["band_high"].values,
            conv=ds["conv"].values, energies=ds["energy"].values, nominal=ds["nominal"].values,
            responses=ds["response"].values if "response" in ds else None, raw=raw, attrs=attrs,
        )


#: Attributes the writer adds to every file (:func:`suspension.io.cf.finish`), not the
#: result's own: not read back.
_WRITTEN = ("Conventions", "source", "references", "created_by", "suspension_file",
            "suspension_mark")

#: What the statistics of each kind of study are of.
_WHAT = {"frf": "frequency response magnitude |H|", "transient": "transient response",
         "modal": "natural frequencies", "ride": "ride measures",
         "quantities": "quantities of interest"}


def complex_from_parts(real: np.ndarray, imag: np.ndarray) -> np.ndarray:
    """Rebuild a complex array bit for bit (``real + 1j*imag`` would turn -0.0 to 0.0)."""
    out = np.empty(real.shape, dtype=np.result_type(real.dtype, np.complex64))
    out.real, out.imag = real, imag
    return out


__all__ = ["MonteCarloResult", "complex_from_parts"]
