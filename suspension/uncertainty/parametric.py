"""Maximum-entropy probabilistic model of the uncertain parameters (the paper's Sec. 3).

Each uncertain parameter ``V`` is a positive random variable with known mean
(the nominal value) and finite second-order moment of its inverse; the Maximum
Entropy Principle then gives the Gamma law of Eq. (10),

    shape k = 1 / delta^2,    scale theta = mean * delta^2,

(the Matlab call ``gamrnd(1/delta^2, mean*delta^2)`` of the paper), with
coefficient of variation ``delta``. Variables are independent (no information
on their dependence is available).

Admissible dispersion
---------------------
``delta`` must lie in ``[0, 1/sqrt(3)]`` (and be 0 or at least :data:`DELTA_MIN`,
1e-12). The paper attributes the bound to V
being second order, but a Gamma variable is second order for every delta
(its variance is ``(delta mean)^2``). The bound is Soize's (2000, 2001): for his
maximum-entropy ensemble of positive-definite n x n matrices the dispersion
must satisfy ``delta < sqrt((n + 1) / (n + 5))`` so that the *inverse* (here
``1/K``, i.e. the response) is second order; for a scalar, n = 1, this is
``1/sqrt(3)``. For the scalar Gamma law, ``E[V^-2] = 1 / (theta^2 (k-1)(k-2))``
is finite as soon as ``k > 2`` (``delta < 1/sqrt(2)``), so the closed bound
``delta = 1/sqrt(3)`` (``k = 3``), which the paper itself uses in Figs. 7-8, is
safely inside. ``delta = 0`` makes the parameter deterministic.

Samplers
--------
``"mc"``: plain Monte Carlo with ``numpy.random.Generator.standard_gamma``;
``"lhs"``: Latin hypercube; ``"sobol"``: scrambled Sobol' points; the two
designs (``scipy.stats.qmc``) are mapped through the Gamma quantile function.
Every stream comes from ``numpy.random.SeedSequence(seed)``. Monte Carlo draws
are made in fixed blocks of :data:`BLOCK` samples, block ``b`` from the child
sequence with spawn key ``(b,)``, so sample ``i`` is the same whatever the batch
size or the number of workers that evaluate it.
"""

from __future__ import annotations

import math
import numbers
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from suspension._generated import SEAT_PARAMETER_NAMES
from suspension.errors import DispersionError, InputError, ParameterError
from suspension.model.parameters import Parameters, real_array, show

#: The paper's 16 random variables V1..V16, in its order.
PAPER_VARIABLES: tuple[str, ...] = (
    "K_dd", "K_di", "K_td", "K_ti",
    "Kn_dd", "Kn_di", "Kn_td", "Kn_ti",
    "Rn_dd", "Rn_di", "Rn_td", "Rn_ti",
    "R_dd", "R_di", "R_td", "R_ti",
)

#: Largest admissible dispersion (Soize's bound for a scalar, see module doc).
DELTA_MAX = 1.0 / math.sqrt(3.0)

#: Smallest non-zero dispersion: a spread of 1e-12 of the mean is still 4,000 float
#: spacings wide, while 1/delta^2 stays far from overflow.
DELTA_MIN = 1e-12

#: Samples per random-stream block (fixed: results must not depend on batching).
BLOCK = 250

SAMPLERS = ("mc", "lhs", "sobol")

#: Parameters that may not be made uncertain (g is a constant of nature).
_FIXED = ("g",)


@dataclass(frozen=True)
class ProbabilisticModel:
    """Mean model plus independent Gamma laws for the uncertain parameters.

    Parameters
    ----------
    mean : Parameters
        The mean (nominal) model; its values are the means of the variables.
        Must hold scalars.
    dispersions : mapping of str to float
        ``delta`` per parameter, in ``[0, 1/sqrt(3)]``. Any parameter except
        ``g`` may be declared; a parameter not named (or with delta 0) stays
        deterministic.

    Examples
    --------
    >>> m = ProbabilisticModel.paper(delta=0.05)
    >>> m.variables[:2], round(m.shape("K_dd"), 9)
    (('K_dd', 'K_di'), 400.0)
    """

    mean: Parameters
    dispersions: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.mean, Parameters):
            raise TypeError(f"mean is a {type(self.mean).__name__}; it must be a Parameters")
        if self.mean.n_samples is not None:
            raise ParameterError("the mean model must hold one value per parameter, not samples")
        if not isinstance(self.dispersions, Mapping):
            raise DispersionError(
                f"dispersions is {show(self.dispersions)}; it must be a mapping of parameter "
                "names to deltas, such as {'K_dd': 0.05}"
            )
        clean: dict[str, float] = {}
        for name, delta in dict(self.dispersions).items():
            if not isinstance(name, str) or name not in self.mean.names:
                seat = ("; the seat's parameters need a mean model with a seat "
                        "(Parameters.with_seat)" if name in SEAT_PARAMETER_NAMES else "")
                raise DispersionError(
                    f"unknown variable {show(name)}; uncertain variables must be parameters: "
                    f"{', '.join(self.mean.names)}{seat}"
                )
            if name in _FIXED:
                raise DispersionError(f"{name} cannot be uncertain")
            if not (isinstance(delta, numbers.Real) or (
                    isinstance(delta, np.ndarray) and delta.ndim == 0
                    and delta.dtype.kind in "iuf")) or isinstance(delta, (bool, np.bool_)):
                raise DispersionError(
                    f"delta for {name} is {show(delta)}; it must be a number in [0, 1/sqrt(3)]"
                )
            try:
                d = float(delta)
            except (TypeError, ValueError, OverflowError):
                raise DispersionError(f"delta for {name} is {show(delta)}; it must be a number "
                                      "in [0, 1/sqrt(3)]") from None
            if not (0.0 <= d <= DELTA_MAX + 1e-15) or not math.isfinite(d):
                raise DispersionError(
                    f"delta for {name} is {d:g}; it must lie in [0, 1/sqrt(3)] = [0, {DELTA_MAX:.6f}]"
                )
            if 0.0 < d < DELTA_MIN:
                raise DispersionError(
                    f"delta for {name} is {d:g}; it must be 0 (deterministic) or at least "
                    f"{DELTA_MIN:g}: below, the spread is lost in the round-off of the mean "
                    "and the Gamma shape 1/delta^2 overflows"
                )
            if d > 0 and getattr(self.mean, name) <= 0:
                raise DispersionError(
                    f"{name} has mean {getattr(self.mean, name):g}; a Gamma variable needs a "
                    "positive mean (use delta = 0 for it)"
                )
            clean[name] = min(d, DELTA_MAX)
        object.__setattr__(self, "dispersions", clean)

    @classmethod
    def paper(cls, delta: float | Mapping[str, float] = 0.05,
              mean: Parameters | None = None) -> ProbabilisticModel:
        """The paper's model: the 16 variables V1..V16 around the Sec. 4 values.

        ``delta`` is one value for all 16, or a mapping by name (others 0).
        """
        mean = Parameters.paper() if mean is None else mean
        if isinstance(delta, Mapping):
            return cls(mean, dict(delta))
        return cls(mean, {name: delta for name in PAPER_VARIABLES})

    def with_dispersions(self, **changes: float) -> ProbabilisticModel:
        """A copy with some dispersions changed."""
        return ProbabilisticModel(self.mean, {**self.dispersions, **changes})

    # -- the variables ------------------------------------------------------
    @property
    def variables(self) -> tuple[str, ...]:
        """Uncertain parameters (delta > 0): the paper's V1..V16 first, then others."""
        paper = [v for v in PAPER_VARIABLES if self.dispersions.get(v, 0.0) > 0]
        other = [v for v in self.mean.names
                 if v not in PAPER_VARIABLES and self.dispersions.get(v, 0.0) > 0]
        return tuple(paper + other)

    def delta(self, name: str) -> float:
        """The dispersion of a parameter (0 for a deterministic one)."""
        if not isinstance(name, str) or name not in self.mean.names:
            raise DispersionError(f"unknown variable {show(name)}; variables are parameters: "
                                  f"{', '.join(self.mean.names)}")
        return self.dispersions.get(name, 0.0)

    def _uncertain(self, name: str) -> float:
        d = self.delta(name)
        if d == 0:
            raise DispersionError(f"{name} is deterministic (delta = 0); it has no Gamma law")
        return d

    def shape(self, name: str) -> float:
        """Gamma shape ``1/delta^2``."""
        return 1.0 / self._uncertain(name) ** 2

    def scale(self, name: str) -> float:
        """Gamma scale ``mean * delta^2``."""
        return getattr(self.mean, name) * self._uncertain(name) ** 2

    def distribution(self, name: str):
        """The frozen ``scipy.stats.gamma`` law of one variable."""
        from scipy import stats

        return stats.gamma(a=self.shape(name), scale=self.scale(name))

    def pdf(self, name: str, v: Any) -> np.ndarray:
        """Eq. (10) as printed, evaluated directly (for checks and figures)."""
        from scipy.special import gammaln

        d2 = self._uncertain(name) ** 2
        m = getattr(self.mean, name)
        v = real_array("v", v, InputError, "values of the variable (real numbers)")
        k = 1.0 / d2
        with np.errstate(divide="ignore"):
            log = (-math.log(m) + k * math.log(k) - gammaln(k)
                   + (k - 1.0) * np.log(np.where(v > 0, v / m, 1.0)) - v / (d2 * m))
        return np.where(v > 0, np.exp(log), 0.0)

    # -- sampling -----------------------------------------------------------
    def uniforms(self, start: int, stop: int, seed: int, sampler: str = "mc",
                 n_total: int | None = None) -> np.ndarray:
        """Uniform variates ``(stop - start, n_variables)`` for samples ``start..stop-1``.

        Only for ``"lhs"`` and ``"sobol"`` (designs); ``n_total`` is the design size.
        """
        check_sampler(sampler)
        seed = check_seed(seed)
        start, stop = _check_range(start, stop)
        d = len(self.variables)
        if sampler == "sobol":
            from scipy.stats import qmc

            engine = qmc.Sobol(d, scramble=True, seed=_design_rng(seed))
            if start:
                engine.fast_forward(start)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)  # non power-of-2 counts
                return engine.random(stop - start)
        if sampler == "lhs":
            if n_total is None:
                raise InputError("a Latin hypercube needs n_total, the size of the design")
            if (isinstance(n_total, (bool, np.bool_)) or not isinstance(n_total, (int, np.integer))
                    or n_total < stop):
                raise InputError(f"n_total is {show(n_total)}; it must be an integer >= {stop}, "
                                 "the size of the design the samples come from")
            return _lhs_design(d, int(n_total), seed)[start:stop]
        raise InputError(f"sampler is {sampler!r}; designs are 'lhs' or 'sobol'")

    def sample_values(self, start: int, stop: int, seed: int, sampler: str = "mc",
                      n_total: int | None = None) -> np.ndarray:
        """Values ``(stop - start, n_variables)`` of the uncertain variables.

        Sample ``i`` depends only on ``(seed, sampler, i)`` (and, for a Latin
        hypercube, on the design size ``n_total``).
        """
        check_sampler(sampler)
        seed = check_seed(seed)
        start, stop = _check_range(start, stop)
        names = self.variables
        if not names:
            return np.empty((stop - start, 0))
        if sampler == "mc":
            parts = []
            for b in range(start // BLOCK, -(-stop // BLOCK)):
                block = _mc_block(self._gamma_key(), seed, b)
                lo, hi = max(start, b * BLOCK) - b * BLOCK, min(stop, (b + 1) * BLOCK) - b * BLOCK
                parts.append(block[lo:hi])
            return np.concatenate(parts, axis=0) if parts else np.empty((0, len(names)))
        return self.quantile(self.uniforms(start, stop, seed, sampler, n_total))

    def quantile(self, u: np.ndarray) -> np.ndarray:
        """Map uniforms ``(n, n_variables)`` in (0, 1) through each variable's Gamma
        quantile function: the values of a design on the unit cube."""
        from scipy.special import gammaincinv

        u = real_array("u", u, InputError, "an array (n, n_variables) of uniforms in (0, 1)")
        if u.ndim != 2 or u.shape[-1:] != (len(self.variables),):
            raise InputError(f"u has shape {u.shape}; its last axis must have one column per "
                             f"uncertain variable ({len(self.variables)})")
        if not np.all((u > 0) & (u < 1)):  # NaN fails too
            raise InputError("u must lie strictly inside (0, 1); a design touched the edge")
        shapes = np.array([self.shape(n) for n in self.variables])
        scales = np.array([self.scale(n) for n in self.variables])
        return gammaincinv(shapes, u) * scales

    def parameters(self, values: np.ndarray) -> Parameters:
        """The mean model with the uncertain variables set to ``values`` (n, n_variables).

        With no uncertain variable, ``n`` copies of the mean model.
        """
        values = real_array("values", values, InputError,
                            "an array (n, n_variables) of values of the uncertain variables")
        if values.ndim != 2 or values.shape[1] != len(self.variables):
            raise InputError(f"values has shape {values.shape}; it must be (n, "
                             f"{len(self.variables)}), one column per uncertain variable")
        if not self.variables:
            return self.mean.replace(M_s=np.full(values.shape[0], self.mean.M_s))
        return self.mean.replace(**{name: values[:, j] for j, name in enumerate(self.variables)})

    def realise(self, values: np.ndarray, start: int, stop: int, seed: int) -> Parameters:
        """The samples ``start..stop-1`` of the model from their ``values``, as the
        solvers take them: here the parameters (:meth:`parameters`); a model with more
        to its samples (random matrices) gives their assembled system instead."""
        return self.parameters(values)

    def sample(self, n: int, seed: int, sampler: str = "mc", start: int = 0,
               n_total: int | None = None) -> Parameters:
        """``n`` samples (from index ``start``) as a batched :class:`Parameters`."""
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"n_samples is {show(n)}; it must be an integer >= 1")
        start, _ = _check_range(start, start)
        return self.parameters(self.sample_values(start, start + n, seed, sampler,
                                                  n_total if n_total is not None else start + n))

    def _gamma_key(self) -> tuple[tuple[float, float], ...]:
        return tuple((self.shape(n), self.scale(n)) for n in self.variables)

    def attrs(self) -> dict[str, str]:
        """Description for result metadata."""
        return {
            "variables": " ".join(self.variables),
            "dispersions": " ".join(f"{n}={self.delta(n):.12g}" for n in self.variables),
        }


def check_sampler(sampler: str) -> None:
    if not isinstance(sampler, str) or sampler not in SAMPLERS:
        raise InputError(f"sampler is {show(sampler)}; it must be one of {', '.join(SAMPLERS)}")


#: Largest seed: seeds are stored as NetCDF int64 attributes.
SEED_MAX = 2**63 - 1


def check_seed(seed: Any) -> int:
    """A seed as an int, refusing anything but an integer in ``[0, 2**63 - 1]``."""
    if (isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer))
            or not 0 <= int(seed) <= SEED_MAX):
        raise InputError(f"seed is {show(seed)}; it must be an integer in [0, 2**63 - 1] "
                         "(results store it as a 64-bit integer)")
    return int(seed)


def _check_range(start: Any, stop: Any) -> tuple[int, int]:
    for arg, v in (("start", start), ("stop", stop)):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise InputError(f"{arg} is {show(v)}; sample indices must be integers")
    if start < 0 or stop < start:
        raise InputError(f"sample range [{start}, {stop}) is invalid")
    return int(start), int(stop)


def _design_rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2**31,)))


@lru_cache(maxsize=64)
def _mc_block(gamma_key: tuple[tuple[float, float], ...], seed: int, block: int) -> np.ndarray:
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(block,)))
    out = np.empty((BLOCK, len(gamma_key)))
    for j, (k, theta) in enumerate(gamma_key):
        out[:, j] = rng.standard_gamma(k, BLOCK) * theta
    out.flags.writeable = False
    return out


@lru_cache(maxsize=4)
def _lhs_design(d: int, n: int, seed: int) -> np.ndarray:
    from scipy.stats import qmc

    design = qmc.LatinHypercube(d, seed=_design_rng(seed)).random(n)
    design.flags.writeable = False
    return design


def split_values(values: np.ndarray, names: Sequence[str]) -> dict[str, np.ndarray]:
    """Columns of a ``(n, n_variables)`` array by variable name."""
    return {name: values[:, j] for j, name in enumerate(names)}
