"""The assembled platform of a batch: what every solver takes.

*Assemble once, solve many.* :meth:`System.assemble` evaluates the generated equations
of a batch of parameter samples once (the matrices M, R, K of Eq. 1, the static force F,
the road's input maps) and checks their conditioning once; its static state is computed
the first time a solver needs it and kept. The solvers (:func:`~suspension.equilibrium`,
:func:`~suspension.modes`, :func:`~suspension.frf`, :func:`~suspension.transient`, the
ride measures and the analyses built on them) take a :class:`System`, and take
:class:`~suspension.Parameters` at the public edge by assembling them. A second kind of
input is a second constructor of the same object: :meth:`System.from_matrices` holds
Soize's random matrices (:mod:`suspension.uncertainty.nonparametric`) about their
parameters' static state; nothing downstream asks which kind it was given.

Shapes are the package's (samples first): for one platform the matrices are ``(d, d)``
and the vectors ``(d,)``; for ``n`` samples ``(n, d, d)`` and ``(n, d)``, with ``d`` the
variant's DOFs (7, or 8 with a seat).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from suspension.errors import InputError
from suspension.model.conditioning import check_conditioning
from suspension.model.equations import (_check_backend, _check_params, force, matrices,
                                        road_input_matrices)
from suspension.model.parameters import Parameters
from suspension.model.static import EquilibriumResult, static_state


@dataclass(frozen=True, eq=False)
class System:
    """The linear platform of a batch, assembled: the one input of the solvers.

    Build it with :meth:`assemble` (from parameters) or :meth:`from_matrices` (random
    matrices); do not call the constructor directly.

    Attributes
    ----------
    params : Parameters
        The parameters the system was built from, with as many samples as the system
        (one platform under ``n`` random matrices is held as ``n`` samples of it): the
        geometry, the loads' names and the messages come from them.
    M, R, K : ndarray, (d, d) or (n, d, d)
        Mass, damping and stiffness matrices of Eq. (1), checked
        (:func:`~suspension.model.conditioning.check_conditioning`).
    backend : {"numpy", "casadi"}
        Which generated implementation evaluated the equations.
    random_matrices : bool
        Whether M, R, K are random matrices rather than the parameters' own.
    """

    params: Parameters
    M: np.ndarray
    R: np.ndarray
    K: np.ndarray
    backend: str = "numpy"
    random_matrices: bool = False
    #: the force offset ``(K - K_p) U_S`` of random matrices (None for the parameters')
    offset: np.ndarray | None = field(default=None, repr=False)

    # -- construction -------------------------------------------------------------------
    @classmethod
    def assemble(cls, params: Parameters, backend: str = "numpy") -> System:
        """The system of ``params`` (one platform or ``n`` samples): the generated
        equations evaluated once, their conditioning checked once.

        Examples
        --------
        >>> s = System.assemble(Parameters.paper())
        >>> s.M.shape, s.n_samples, s.dof_names[-1]
        ((7, 7), None, 'phi_yy')
        >>> float(s.static.U[4]) == float(np.linalg.solve(s.K, s.F)[4])
        True
        """
        if isinstance(params, System):
            raise TypeError("params is already a System; pass it to the solvers as it is")
        params = _check_params(params)
        _check_backend(backend)
        M, R, K = matrices(params, backend=backend)
        check_conditioning(params, M, K, R)
        return cls(params, M, R, K, backend)

    @classmethod
    def from_matrices(cls, params: Parameters, M: np.ndarray, R: np.ndarray, K: np.ndarray,
                      K_params: np.ndarray | None = None) -> System:
        """Random matrices ``(n, d, d)`` about ``params`` (one platform, or the same
        ``n`` samples): the loads and the road act as on the parameters, and the
        matrices act on the motion about the parameters' own static state ``U_S =
        K_p^-1 F_p``: the force is ``F_p + (K - K_p) U_S``, so that the static state stays
        the parameters' (with the absolute heights of Eq. 7, F holds the springs' ``K L``
        terms; a random K against the parameters' F would move the static state by
        metres) and the random operator governs the dynamics.

        Parameters
        ----------
        params : Parameters
            Scalar parameters, or ``n`` samples (the generalised model).
        M, R, K : ndarray, (n, d, d)
            The sampled matrices.
        K_params : ndarray, optional
            The parameters' own K (computed when not given).
        """
        params = _check_params(params)
        d = len(params.dof_names)
        for name, A in (("M", M), ("R", R), ("K", K)):
            if np.ndim(A) != 3 or np.shape(A)[1:] != (d, d):
                raise InputError(f"{name} has shape {np.shape(A)}; it must be (n, {d}, {d})")
        n = M.shape[0]
        if params.n_samples not in (None, n) or R.shape[0] != n or K.shape[0] != n:
            raise InputError("the sampled matrices and the parameters must hold the same "
                             "number of samples")
        Kp = matrices(params)[2] if K_params is None else K_params
        F_p = force(params)
        U_S = np.linalg.solve(Kp, F_p[..., None])    # (n or 1, d, 1)
        offset = ((K - Kp) @ U_S)[..., 0]             # (n, d)
        road = road_input_matrices(params)            # the parameters' (tires are not random)
        if params.n_samples is None:  # one platform under n random matrices: n samples of it
            params = params.replace(M_s=np.full(n, params.M_s))
        check_conditioning(params, M, K, R)
        system = cls(params, M, R, K, "numpy", True, offset)
        system.__dict__.update(road_input=road, F=F_p + offset)
        return system

    # -- what the solvers read ----------------------------------------------------------
    @property
    def n_samples(self) -> int | None:
        """Number of samples, or None for one platform (its arrays then have no sample
        axis)."""
        return self.params.n_samples

    @property
    def batch(self) -> int:
        """Number of samples, 1 for one platform."""
        return self.params.n_samples or 1

    @property
    def variant(self) -> str:
        return self.params.variant

    @property
    def dof_names(self) -> tuple[str, ...]:
        return self.params.dof_names

    @property
    def load_names(self) -> tuple[str, ...]:
        return self.params.load_names

    @property
    def has_seat(self) -> bool:
        return self.params.has_seat

    @cached_property
    def F(self) -> np.ndarray:
        """The static force, ``(d,)`` or ``(n, d)``: Eq. (7) on a flat road without loads
        (with random matrices the parameters' plus ``(K - K_p) U_S``, so that the static
        state stays theirs)."""
        return force(self.params, backend=self.backend)

    @cached_property
    def road_input(self) -> tuple[np.ndarray, np.ndarray]:
        """``(Kz, Rz)``: how the road enters F, ``F = F_flat + Kz z0 + Rz dz0``, each
        ``(d, 4)`` or ``(n, d, 4)`` (corners dd, di, td, ti); the tire springs and dampers
        connect the road to the corner masses whatever M, R, K are."""
        return road_input_matrices(self.params)

    @cached_property
    def static(self) -> EquilibriumResult:
        """The static state ``U_S = K^-1 F`` and the springs' static compressions (not
        checked for physics: :func:`~suspension.equilibrium` does that)."""
        return static_state(self.params, self.K, self.F)

    def force(self, loads: Any = None, z0: Any = None, dz0: Any = None) -> np.ndarray:
        """F of Eq. (1) at one instant, with constant loads and road (see
        :func:`suspension.force`); :attr:`F` without them."""
        if loads is None and z0 is None and dz0 is None:
            return self.F
        F = force(self.params, loads, z0, dz0, backend=self.backend)
        return F if self.offset is None else F + self.offset

    def subset(self, keep: np.ndarray) -> System:
        """The samples ``keep`` (a boolean mask or indices) of a batch, as a system."""
        if self.n_samples is None:
            raise InputError("a system of one platform has no samples to select")
        keep = np.asarray(keep)
        params = self.params.replace(**{k: v[keep] for k, v in self.params.to_dict().items()
                                        if np.ndim(v)})
        out = System(params, self.M[keep], self.R[keep], self.K[keep], self.backend,
                     self.random_matrices, None if self.offset is None else self.offset[keep])
        if "F" in self.__dict__:
            out.__dict__["F"] = self.F[keep]
        if "road_input" in self.__dict__:
            Kz, Rz = self.road_input
            out.__dict__["road_input"] = (Kz[keep] if Kz.ndim == 3 else Kz,
                                          Rz[keep] if Rz.ndim == 3 else Rz)
        return out

    def __repr__(self) -> str:
        n = "one platform" if self.n_samples is None else f"{self.n_samples} samples"
        kind = "random matrices" if self.random_matrices else "parameters"
        return f"System({self.variant}, {n}, from {kind}, backend {self.backend!r})"


def solver_input(params: Any) -> Parameters | System:
    """``params`` checked to be what the solvers take, a :class:`Parameters` or a
    :class:`System`, before anything is computed (a solver validates its other arguments
    next, then assembles)."""
    return params if isinstance(params, System) else _check_params(params)


def assembled(params: Any, backend: str | None = None) -> System:
    """``params`` as a :class:`System`: a system as it is, parameters assembled (what
    every solver calls at its public edge).

    ``backend`` is the one the equations are evaluated with (default ``"numpy"`` for
    parameters); a system keeps the one it was assembled with, and asking another one of
    it is refused (assemble the parameters again with that backend).
    """
    if isinstance(params, System):
        if backend is not None:
            _check_backend(backend)
            if backend != params.backend:
                raise InputError(f"backend is {backend!r} but the system was assembled with "
                                 f"{params.backend!r}; pass backend={params.backend!r}, or "
                                 f"assemble the parameters with System.assemble(params, "
                                 f"backend={backend!r})")
        return params
    return System.assemble(params, "numpy" if backend is None else backend)


__all__ = ["System", "assembled", "solver_input"]
