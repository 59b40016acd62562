"""The nonlinear platform: finite rotations and nonlinear force elements, integrated in
batches over parameter samples.

The derivation's nonlinear equations (before linearisation) are generated as
``M(q) ddq = h(q, dq, u) + G(q) f`` (``generated/numpy_nonlinear_model.py``): ``M(q)`` is
diagonal (the plate's roll inertia is ``I_xx cos^2 phi_yy + I_zz sin^2 phi_yy``), ``h``
holds gravity, the applied loads and the gyroscopic terms, and ``G`` maps the force of
each element (four struts, four tires, two anti-roll bars, the seat) into the
equations, whose kinematics (compression and its rate, or a bar's twist) are generated
alongside. The elements' laws are applied here, so that they can leave the linear
regime (:class:`NonlinearElements`, each off by default: the default nonlinear model
differs from the linear one only by the kinematics):

* **tire lift-off**: a tire carries no tension; it pushes with ``max(0, Kn d + Rn d')``
  while compressed (``d > 0``) and nothing once it has left the road;
* **bump and rebound stops**: beyond a clearance from the static compression (or
  extension), a progressive force ``k e + k3 e^3`` on the penetration ``e``;
* **asymmetric dampers**: the strut damper's ``R`` times ``compression_damping`` while
  the strut compresses and ``rebound_damping`` while it extends.

Which form each solver uses: the NumPy integrator (:func:`integrate`) applies these
laws exactly, kinks and all (the adaptive step shrinks at a kink); the CasADi
right-hand side (:func:`casadi_rhs`), meant for algorithmic differentiation, uses
smooth forms of the same laws (``max(0, x)`` becomes ``w log(1 + exp(x / w))``, a switch
becomes a logistic ramp), with widths given in :class:`NonlinearElements`.

**Random matrices** (Soize's SE+, :mod:`suspension.uncertainty.nonparametric`): given a
:class:`~suspension.model.system.System` of random matrices (what a
:class:`~suspension.uncertainty.nonparametric.NonparametricModel` hands the solvers), the random
``M~, R~, K~`` replace the linear part of the motion about the static state while the
nonlinear model keeps its deviation from it. With ``M, R, K`` the mean (Eq. 1) matrices
of the sample's parameters, ``q_s`` their nonlinear static state and ``M(q) ddq =
phi(q, dq, u)`` the nonlinear model::

    (M(q) + M~ - M) ddq = phi(q, dq, u) - (K~ - K) (q - q_s) - (R~ - R) dq

so that the static state stays the parameters' (as for Eq. 1, where the random K acts
about ``U_S``), zero dispersions give the nonlinear model back exactly, and at small
amplitude the motion is that of the linear model with the random matrices, to the
order of the linearisation (checked in ``tests/test_composition.py``). The finite
rotations, gyroscopic terms and the force elements (lift-off, stops, asymmetric
dampers) act as in the mean model. These samples take the NumPy loop (the compiled
route does not carry the matrices).

The integrator is the Dormand-Prince 5(4) pair with its continuous extension (the
coefficients of SciPy's ``RK45``, checked against it in the tests) over the whole batch
at once, each sample with its own time and step size, accepted or rejected on its own
error: no sample is integrated less accurately than asked, and a tire landing in one
sample does not shorten the steps of the others.
"""

from __future__ import annotations

import importlib
import math
import warnings
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from suspension._generated import VARIANTS
from suspension.errors import InputError, ParameterError
from suspension.model.inputs import check_time_grid
from suspension.model.parameters import Parameters, corner_values, real_array, show

CORNERS = ("dd", "di", "td", "ti")

# -- Dormand & Prince (1980), with the dense output of SciPy's RK45 (Shampine 1986) --
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = [np.array([]), np.array([1 / 5]), np.array([3 / 40, 9 / 40]),
      np.array([44 / 45, -56 / 15, 32 / 9]),
      np.array([19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]),
      np.array([9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656])]
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1.0, -2.8535800653862835, 3.0717434641059005, -1.1270175653862835],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 4.023133379230305, -6.249321565289, 2.675424484351598],
    [0.0, -3.7324019615885042, 10.068970589843675, -5.685526961588504],
    [0.0, 2.5548038301849423, -6.399112377351017, 3.5219323679207912],
    [0.0, -1.3744241142186024, 3.272657752246729, -1.7672812570757455],
    [0.0, 1.3824689317781436, -3.764937863556287, 2.382468931778144],
])

# the same coefficients as rows, for the stage sums (see integrate)
_A_ROWS = [a.reshape(1, -1) for a in _A]
_B_ROW, _E_ROW, _PT = _B.reshape(1, -1), _E.reshape(1, -1), _P.T


@dataclass(frozen=True)
class NonlinearElements:
    """The nonlinear force elements and settings of the nonlinear model.

    Parameters
    ----------
    tire_lift_off : bool
        Tires carry no tension and leave the road (default False: linear tires).
    bump_clearance_m, rebound_clearance_m : float, optional
        Strut travel from the static compression to the bump stop (compression) and
        to the rebound stop (extension), m, > 0; None: no stop.
    stop_stiffness_N_per_m : float
        Linear rate of the stops beyond contact, N/m (needed with a clearance).
    stop_cubic_N_per_m3 : float
        Cubic (progressive) rate of the stops, N/m^3, >= 0.
    compression_damping, rebound_damping : float
        Factors on each strut's ``R`` while it compresses and while it extends,
        >= 0 (default 1: the linear damper).
    I_zz_kg_m2 : float, optional
        Polar inertia of the plate (gyroscopic terms); default ``I_xx + I_yy``, a
        flat plate (as the Exudyn model).
    smooth_force_N, smooth_length_m, smooth_rate_mps : float
        Widths of the smooth forms used by the CasADi right-hand side only.

    Examples
    --------
    >>> NonlinearElements(tire_lift_off=True, rebound_damping=1.5).describe()["tire_lift_off"]
    'True'
    """

    tire_lift_off: bool = False
    bump_clearance_m: float | None = None
    rebound_clearance_m: float | None = None
    stop_stiffness_N_per_m: float = 0.0
    stop_cubic_N_per_m3: float = 0.0
    compression_damping: float = 1.0
    rebound_damping: float = 1.0
    I_zz_kg_m2: float | None = None
    smooth_force_N: float = 1.0
    smooth_length_m: float = 1e-4
    smooth_rate_mps: float = 1e-3

    def __post_init__(self) -> None:
        if not isinstance(self.tire_lift_off, (bool, np.bool_)):
            raise InputError(f"tire_lift_off is {show(self.tire_lift_off)}; it must be True "
                             "or False")
        for name in ("bump_clearance_m", "rebound_clearance_m", "I_zz_kg_m2"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, _number(name, v, lambda x: x > 0, "> 0 or None"))
        for name in ("stop_stiffness_N_per_m", "stop_cubic_N_per_m3", "compression_damping",
                     "rebound_damping"):
            object.__setattr__(self, name, _number(name, getattr(self, name),
                                                   lambda x: x >= 0, ">= 0"))
        for name in ("smooth_force_N", "smooth_length_m", "smooth_rate_mps"):
            object.__setattr__(self, name, _number(name, getattr(self, name),
                                                   lambda x: x > 0, "> 0"))
        stops = self.bump_clearance_m is not None or self.rebound_clearance_m is not None
        if stops and self.stop_stiffness_N_per_m == 0 and self.stop_cubic_N_per_m3 == 0:
            raise InputError("a bump or rebound clearance needs stop_stiffness_N_per_m or "
                             "stop_cubic_N_per_m3 > 0 (the stops' rates)")
        if not stops and (self.stop_stiffness_N_per_m or self.stop_cubic_N_per_m3):
            raise InputError("stop_stiffness_N_per_m and stop_cubic_N_per_m3 are the stops' "
                             "rates, and there is no stop: give bump_clearance_m or "
                             "rebound_clearance_m (a rate without a stop would act on nothing)")

    def describe(self) -> dict[str, str]:
        """The settings as text (for checkpoints and results)."""
        return {f.name: repr(getattr(self, f.name)) for f in fields(self)}

    def i_zz(self, params: Parameters):
        return self.I_zz_kg_m2 if self.I_zz_kg_m2 is not None else params.I_xx + params.I_yy


def _number(name: str, value: Any, ok, what: str) -> float:
    v = real_array(name, value, InputError, f"a finite number {what}")
    if v.ndim != 0 or not math.isfinite(float(v)) or not ok(float(v)):
        raise InputError(f"{name} is {show(value)}; it must be a finite number {what}")
    return float(v)


def _module(params: Parameters):
    return importlib.import_module(
        f"suspension._generated.{VARIANTS[params.variant].numpy_nonlinear_module}")


def _column(v, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(v, dtype=float), (n,))


def _columns(values: list, n: int) -> np.ndarray:
    """``(n, len(values))`` from scalars and ``(n,)`` arrays (the generated code's
    outputs), assigned column by column: no broadcast views to build per call."""
    out = np.empty((n, len(values)))
    for k, v in enumerate(values):
        out[:, k] = v
    return out


def _random_parts(params) -> tuple[Parameters, tuple | None]:
    """The parameters of a batch (Parameters, or an assembled System) and, for a system
    of random matrices, the deviations ``(M~ - M, R~ - R, K~ - K)`` of its matrices from
    their parameters' (each ``(n, d, d)``, or None where the matrix is not random)."""
    from suspension.model.equations import matrices
    from suspension.model.system import System, solver_input

    params = solver_input(params)
    if not isinstance(params, System):
        return params, None
    if not params.random_matrices:
        return params.params, None
    base = params.params  # one platform under n random matrices is n samples of it
    mean = matrices(base)
    dev = tuple(None if A is A0 or np.array_equal(A, np.broadcast_to(A0, A.shape))
                else A - A0 for A, A0 in zip((params.M, params.R, params.K), mean))
    return base, dev


class _Model:
    """The nonlinear right-hand side of one batch of ``n`` samples (with random
    matrices, see the module's docstring: ``random`` holds their deviations and
    ``q_ref`` the static state they act about, set with ``static_strut``)."""

    def __init__(self, params: Parameters, elements: NonlinearElements,
                 random: tuple | None = None) -> None:
        self.random, self.q_ref = random, None
        self.params, self.elements = params, elements
        self.n = params.n_samples or 1
        self.d = len(params.dof_names)
        self.mod = _module(params)
        self.p = [_column(v, self.n) for v in params.args()]
        self.I_zz = _column(elements.i_zz(params), self.n)
        self.K, self.R, self.Kn, self.Rn = (corner_values(params, stem)
                                            for stem in ("K", "R", "Kn", "Rn"))
        self.K_arb = np.stack([_column(params.K_arb_d, self.n), _column(params.K_arb_t, self.n)], 1)
        if params.has_seat:
            self.seat = (_column(params.K_seat, self.n), _column(params.R_seat, self.n))
        self.static_strut = None  # set once the static state is known (for the stops)
        self.n_e = len(self.mod.ELEMENTS)
        self._entries = None

    def terms(self, q: np.ndarray, dq: np.ndarray, u: list):
        return self.mod.terms(list(q.T), list(dq.T), self.p, self.I_zz, u)

    def forces(self, defl: list, rate: list) -> tuple[np.ndarray, np.ndarray]:
        """Element forces ``(n, e)`` from the deflections and rates, and the stops'
        forces ``(n, 4)``."""
        el = self.elements
        n = self.n
        D, V = _columns(defl, n), _columns(rate, n)
        f = np.empty((n, self.n_e))
        s_d, s_v = D[:, :4], V[:, :4]
        if el.compression_damping == el.rebound_damping == 1.0:
            damper = self.R * s_v
        else:
            damper = self.R * s_v * np.where(s_v > 0, el.compression_damping, el.rebound_damping)
        stop = np.zeros((n, 4))
        if el.bump_clearance_m is not None or el.rebound_clearance_m is not None:
            travel = s_d - self.static_strut
            pen = np.zeros((n, 4))
            if el.bump_clearance_m is not None:
                pen = pen + np.maximum(travel - el.bump_clearance_m, 0.0)
            if el.rebound_clearance_m is not None:
                pen = pen - np.maximum(-travel - el.rebound_clearance_m, 0.0)
            stop = el.stop_stiffness_N_per_m * pen + el.stop_cubic_N_per_m3 * pen**3
        f[:, :4] = self.K * s_d + damper + stop
        t_d, t_v = D[:, 4:8], V[:, 4:8]
        tire = self.Kn * t_d + self.Rn * t_v
        if el.tire_lift_off:
            tire = np.where(t_d > 0, np.maximum(tire, 0.0), 0.0)
        f[:, 4:8] = tire
        f[:, 8:10] = self.K_arb * D[:, 8:10]
        if self.params.has_seat:
            f[:, 10] = self.seat[0] * D[:, 10] + self.seat[1] * V[:, 10]
        return f, stop

    def plan(self, G: list) -> list:
        """Per equation, its element map's entries other than the structural zeros (the
        generator prints them as int 0): ``(j, entry)`` with ``entry`` +1 or -1 for
        the constant unit entries (added or subtracted: the same bits as multiplying
        by them) and None for the others. Found once: which entries are constants
        does not depend on the state."""
        if self._entries is None:
            e = self.n_e
            rows = []
            for i in range(self.d):
                row = []
                for j in range(e):
                    g = G[i * e + j]
                    if type(g) is int and g == 0:
                        continue
                    unit = isinstance(g, (int, float)) and abs(g) == 1
                    row.append((j, int(g) if unit else None))
                rows.append(row)
            self._entries = rows
        return self._entries

    def accelerations(self, q, dq, u, with_details: bool = False):
        mass, bias, G, defl, rate = self.terms(q, dq, u)
        f, stop = self.forces(defl, rate)
        e = self.n_e
        fT = f.T
        acc = np.empty((self.d, self.n))  # returned transposed: rows are the equations
        total = np.empty(self.n)
        prod = np.empty(self.n)
        for i, row in enumerate(self.plan(G)):
            total[:] = bias[i]
            for j, unit in row:
                if unit is None:
                    np.multiply(G[i * e + j], fT[j], out=prod)
                    total += prod
                elif unit > 0:
                    total += fT[j]
                else:
                    total -= fT[j]
            if self.random is None:
                np.divide(total, mass[i], out=acc[i])
            else:
                acc[i] = total  # the forces: divided by the random mass below
        out = acc.T if self.random is None else self._random_accelerations(acc.T, mass, q, dq)
        if with_details:
            return out, _columns(defl, self.n), stop
        return out

    def _random_accelerations(self, phi: np.ndarray, mass: list, q: np.ndarray,
                              dq: np.ndarray) -> np.ndarray:
        """``(M(q) + M~ - M)^-1 (phi - (K~ - K)(q - q_s) - (R~ - R) dq)``, ``(n, d)``."""
        dM, dR, dK = self.random
        rhs = phi.copy()
        if dK is not None:
            rhs -= np.einsum("nij,nj->ni", dK, q - self.q_ref)
        if dR is not None:
            rhs -= np.einsum("nij,nj->ni", dR, dq)
        m = _columns(mass, self.n)
        if dM is None:
            return rhs / m
        A = dM.copy()
        A[:, np.arange(self.d), np.arange(self.d)] += m
        return np.linalg.solve(A, rhs[..., None])[..., 0]


class _Inputs:
    """Loads and road on the integration's time axis (piecewise linear on the grid)."""

    def __init__(self, params: Parameters, t: np.ndarray, loads, z0, dz0) -> None:
        from suspension._generated import ROAD_NAMES, ROAD_RATE_NAMES
        from suspension.model.equations import as_vector
        from suspension.model.inputs import time_input as _time_input

        n = params.n_samples
        self.n = n or 1
        self.t = t
        if callable(loads) or (isinstance(loads, (np.ndarray, list, tuple))
                               and np.ndim(loads) >= 2):
            raise InputError("the nonlinear model takes constant loads (a mapping or one "
                             "number per load); give varying inputs as a road z0, or use the "
                             "linear model for loads that vary in time")
        self.loads = np.broadcast_to(as_vector("loads", loads, params.load_names, n),
                                     (self.n, len(params.load_names)))
        zs, Z = _time_input("z0", z0, ROAD_NAMES, t, n)
        if dz0 is None and zs:
            dzs, dZ = True, np.gradient(Z, t, axis=-2)
        else:
            dzs, dZ = _time_input("dz0", dz0, ROAD_RATE_NAMES, t, n)

        def series(flag, value):
            if flag:
                return np.broadcast_to(value if value.ndim == 3 else value[None],
                                       (self.n, t.size, 4))
            return np.broadcast_to(np.asarray(value)[..., None, :], (self.n, 1, 4))

        self.Z, self.dZ = series(zs, Z), series(dzs, dZ)
        #: The longest step that still sees every feature of the inputs: a road given
        #: on the grid is piecewise linear between its points.
        self.max_step = float(t[1] - t[0]) if (zs or dzs) else math.inf
        self._series = self._rows = None  # gathered at the first per-sample call

    def at(self, time) -> list:
        """The inputs at ``time``: one time for all samples, or one per sample ``(n,)``."""
        time = np.asarray(time, dtype=float)
        if time.ndim == 0:
            return self._at_scalar(time)
        if self._rows is None:  # the road and its rate (those that vary) side by side
            self._load_columns = list(self.loads.T)
            varying = [S for S in (self.Z, self.dZ) if S.shape[1] > 1]
            self._series = np.concatenate(varying, axis=2) if varying else None
            self._rows = np.arange(self.n)
            if self._series is None:
                self._constant = [*self.Z[:, 0].T, *self.dZ[:, 0].T]
        if self._series is None:
            return self._load_columns + self._constant
        # the same operations as _at_scalar's per-sample branch, the two series at once
        k = np.searchsorted(self.t, time, side="right") - 1
        np.maximum(k, 0, out=k)
        np.minimum(k, self.t.size - 2, out=k)
        w = (time - self.t[k]) / (self.t[k + 1] - self.t[k])
        S, rows = self._series, self._rows
        v = S[rows, k] * (1 - w)[:, None] + S[rows, k + 1] * w[:, None]
        if S.shape[2] == 8:
            return self._load_columns + list(v.T)
        z = v.T if self.Z.shape[1] > 1 else self.Z[:, 0].T
        dz = v.T if self.dZ.shape[1] > 1 else self.dZ[:, 0].T
        return self._load_columns + [*z, *dz]

    def _at_scalar(self, time: np.ndarray) -> list:
        def interp(S):
            if S.shape[1] == 1:
                return S[:, 0]
            k = np.clip(np.searchsorted(self.t, time, side="right") - 1, 0, self.t.size - 2)
            w = (time - self.t[k]) / (self.t[k + 1] - self.t[k])
            return S[:, k] * (1 - w) + S[:, k + 1] * w
        z, dz = interp(self.Z), interp(self.dZ)
        return [*self.loads.T, *z.T, *dz.T]


@dataclass(frozen=True)
class NonlinearHistory:
    """What only the nonlinear model has, per sample and corner (dd, di, td, ti).

    Attributes
    ----------
    airborne_s : ndarray (n, 4)
        Time each tire spent off the road (compression <= 0), s; without
        ``tire_lift_off`` the time a linear tire was stretched beyond its free length
        (where a real one would have left the road).
    peak_stop_force_N : ndarray (n, 4)
        Largest bump- or rebound-stop force, N (0 without stops).
    max_travel_m : ndarray (n, 4)
        Largest strut travel from the static compression, m.
    n_steps : int
        Accepted integration steps of the sample that needed the most.
    """

    airborne_s: np.ndarray
    peak_stop_force_N: np.ndarray
    max_travel_m: np.ndarray
    n_steps: int


def static_state(params: Parameters | Any, elements: NonlinearElements, loads=None,
                 tol: float = 1e-12, max_iter: int = 50) -> np.ndarray:
    """The nonlinear static equilibrium ``h(q, 0) + G(q) f(q, 0) = 0`` of every sample,
    ``(n, d)``, by Newton's method from the linear one (finite-difference Jacobian)."""
    from suspension.model.equations import force, matrices
    from suspension.model.static import static_state as linear_static
    from suspension.model.system import System

    system = params if isinstance(params, System) and not params.random_matrices else None
    # random matrices act about the parameters' static state, which they leave in place
    params, _ = _random_parts(params)
    if system is not None and loads is None:  # the assembled system's linear static state
        q = np.atleast_2d(system.static.U).copy()
    else:
        M, R, K = matrices(params)
        q = np.atleast_2d(linear_static(params, K, force(params, loads=loads)).U).copy()
    model = _Model(params, NonlinearElements(I_zz_kg_m2=elements.I_zz_kg_m2))
    inputs = _Inputs(params, np.array([0.0, 1.0]), loads, None, None).at(0.0)
    zero = np.zeros_like(q)
    scale = np.maximum(np.abs(q), 1e-3)
    for _ in range(max_iter):
        r = model.accelerations(q, zero, inputs)
        h = 1e-7 * scale
        J = np.empty((model.n, model.d, model.d))
        for j in range(model.d):
            dq_ = np.zeros_like(q)
            dq_[:, j] = h[:, j]
            J[:, :, j] = (model.accelerations(q + dq_, zero, inputs) - r) / h[:, j, None]
        step = np.linalg.solve(J, -r[..., None])[..., 0]
        q += step
        if np.all(np.abs(step) <= tol * scale + 1e-15):
            break
    else:  # pragma: no cover - the static problem is mildly nonlinear
        raise ParameterError("the nonlinear static equilibrium did not converge in "
                             f"{max_iter} Newton steps")
    return q


# Overflow is checked, not warned of: a state that leaves the float range is the
# divergence both routes report by name ("diverged in sample i").
@np.errstate(over="ignore", invalid="ignore")
def integrate(params: Parameters, t: np.ndarray, x0: np.ndarray,
              elements: NonlinearElements = NonlinearElements(), loads=None, z0=None,
              dz0=None, rtol: float = 1e-8, atol: float = 1e-10,
              static: np.ndarray | None = None, derivatives: bool = False,
              max_steps: int = 200_000,
              kernel: bool | None = None) -> tuple[np.ndarray, NonlinearHistory]:
    """Integrate the nonlinear model of every sample over the uniform grid ``t``.

    Every sample keeps its own time and step size (a landing in one sample does not
    shorten the steps of the others); each iteration advances all unfinished samples
    by one Dormand-Prince attempt in one batched evaluation per stage, and accepts or
    rejects each sample's step on its own error.

    Parameters
    ----------
    x0 : ndarray (n, 2d)
        Initial ``[q, dq]`` of every sample.
    rtol, atol : float
        Tolerances of every sample's every state, relative to its motion about the
        static state (the coordinates are absolute heights: relative to them, small
        motions would be integrated coarsely) and absolute (m, rad, m/s, rad/s).
    static : ndarray (n, d), optional
        The static state the stops' clearances count from (default computed).
    max_steps : int
        Refuse (ParameterError) a run whose any sample needs more accepted steps: a
        stiff problem (a stop or tire far stiffer than the rest) that an explicit
        integrator crawls through.
    kernel : bool, optional
        Run the compiled route (:mod:`suspension.nonlinear.kernel`: the same algorithm
        sample by sample in Numba, equal to this loop to round-off) or this NumPy loop;
        default: the compiled route when Numba is installed.

    Returns
    -------
    Y : ndarray (n, T, 2d) or (n, T, 3d)
        ``[q, dq]`` (and ``ddq`` with ``derivatives``) at every time of ``t``.
    NonlinearHistory

    Raises
    ------
    InputError
        ``t`` is not a uniform increasing grid, or ``x0`` (``static``) is not
        ``(n, 2d)`` (``(n, d)``) or one row for every sample.
    ResourceError
        ``Y`` would not fit in memory (:func:`memory_estimate`, checked before it is
        allocated), or its allocation failed.
    """
    from suspension.validate import integer, real

    rtol = real("rtol", rtol, "> 0 (a relative tolerance)", lambda v: v > 0)
    atol = real("atol", atol, "> 0 (an absolute tolerance: m, rad, m/s, rad/s)",
                lambda v: v > 0)
    max_steps = integer("max_steps", max_steps, 1)
    t, _ = check_time_grid(t)
    use_kernel = _use_kernel(kernel, params)
    params, random = _random_parts(params)
    model = _Model(params, elements, random)
    n, d = model.n, model.d
    need = check_memory(n, t.size, d, derivatives, road_series=_varies(z0) or _varies(dz0),
                        road_per_sample=_varies(z0, per_sample=True)
                        or _varies(dz0, per_sample=True))
    inputs = _within_memory(need, lambda: _Inputs(params, t, loads, z0, dz0))
    # the compiled kernel indexes these arrays as given: a wrong shape must stop here
    x0 = _state_rows("x0", x0, n, 2 * d, "[q, dq] of every sample")
    if static is None:
        static = static_state(params, elements, loads)
    else:
        static = _state_rows("static", static, n, d, "the static q of every sample")
    zero = np.zeros((n, d))
    _, _, G0, defl0, _ = model.terms(static, zero, inputs.at(t[0]))
    model.static_strut = _columns(defl0[:4], n)
    model.q_ref = np.broadcast_to(static, (n, d))
    x_ref = np.concatenate([static, zero], axis=1)
    _check_start_outside_stops(model, x0, inputs)
    if use_kernel:
        return _finite(params, *_within_memory(need, lambda: _integrate_compiled(
            model, inputs, t, x0, x_ref, G0, rtol, atol, derivatives, max_steps)))

    def rhs(time, x: np.ndarray, details: bool = False):
        out = model.accelerations(x[:, :d], x[:, d:], inputs.at(time), details)
        acc = out[0] if details else out
        dx = np.concatenate([x[:, d:], acc], axis=1)
        return (dx, out[1], out[2]) if details else dx

    def rhs_into(out: np.ndarray, time, x: np.ndarray) -> None:
        out[:, :d] = x[:, d:]
        out[:, d:] = model.accelerations(x[:, :d], x[:, d:], inputs.at(time))

    rows = 3 * d if derivatives else 2 * d
    Y = _within_memory(need, lambda: np.empty((n, t.size, rows)))
    x = np.array(x0, dtype=float, order="C")  # a copy (x0 may be a broadcast view)
    k1, D, stop = rhs(t[0], x, True)
    Y[:, 0, :2 * d] = x
    airborne = np.zeros((n, 4))
    peak_stop = np.abs(stop)
    travel = np.abs(D[:, :4] - model.static_strut)
    tire_prev = D[:, 4:8]
    t_end = float(t[-1])
    dt_out = (t_end - float(t[0])) / (t.size - 1)
    eps = 1e-12 * max(1.0, abs(t_end))
    h_max = min(inputs.max_step, 0.1 * (t_end - float(t[0])))
    grid_steps = math.isfinite(inputs.max_step)  # a road on the grid: step from point to point
    t_now = np.full(n, float(t[0]))
    h = np.full(n, min(dt_out, 1e-3))
    k_out = np.ones(n, dtype=np.int64)
    steps = np.zeros(n, dtype=np.int64)
    K = np.empty((7,) + x.shape)
    # the stage sums as np.tensordot forms them (the same BLAS calls, so the same bits),
    # into buffers: K flattened to (7, n 2d), one output row
    K2 = K.reshape(7, -1)
    stage = np.empty(x.shape)  # C order, so that the row is a view of it
    stage_row = stage.reshape(1, -1)
    Q = np.empty((4,) + x.shape)
    Q2 = Q.reshape(4, -1)
    rows_n = np.arange(n)
    while True:
        active = t_now < t_end - eps
        if not active.any():
            break
        h = np.minimum(h, h_max)
        reach = t_end - t_now
        if grid_steps:  # never straddle a kink of the piecewise-linear road
            nxt = t[np.minimum(np.searchsorted(t, t_now + eps, side="right"), t.size - 1)]
            reach = np.where(nxt > t_now + eps, nxt - t_now, reach)
        hh = np.where(active, np.minimum(h, reach), 0.0)  # finished: null steps
        K[0] = k1
        hc = hh[:, None]
        for s in range(1, 6):
            np.dot(_A_ROWS[s], K2[:s], out=stage_row)
            rhs_into(K[s], t_now + _C[s] * hh, x + hc * stage)
        np.dot(_B_ROW, K2[:6], out=stage_row)
        x_new = x + hc * stage
        k_new, D, stop = rhs(t_now + hh, x_new, True)
        K[6] = k_new
        np.dot(_E_ROW, K2, out=stage_row)
        err = hc * stage
        scale = atol + rtol * np.maximum(np.abs(x - x_ref), np.abs(x_new - x_ref))
        err_norm = np.sqrt(np.mean((err / scale) ** 2, axis=1))
        if not np.all(np.isfinite(err_norm[active])):
            raise _diverged(params, int(np.argmax(~np.isfinite(err_norm) & active)))
        ok = active & (err_norm <= 1.0)
        bad = active & ~ok
        h = np.where(bad, h * np.maximum(0.2, 0.9 * np.maximum(err_norm, 1e-10) ** -0.2), h)
        if np.any(bad & (h < 1e-12 * max(1.0, t_end))):
            i = int(np.argmax(bad & (h < 1e-12 * max(1.0, t_end))))
            raise _step_too_small(h[i], t_now[i], i)
        if ok.any():
            t_new = t_now + hh
            np.dot(_PT, K2, out=Q2)  # (4, n, 2d)
            # dense output at the grid times inside (t_now, t_new] of the accepted samples
            pending = ok & (k_out < t.size)
            pending[pending] = t[k_out[pending]] <= t_new[pending] + 1e-12 * dt_out
            while pending.any():
                i = rows_n[pending]
                sigma = (t[k_out[i]] - t_now[i]) / hh[i]
                powers = np.stack([sigma ** (j + 1) for j in range(4)])  # (4, m)
                Y[i, k_out[i], :2 * d] = x[i] + hh[i, None] * np.einsum(
                    "jm,jmc->mc", powers, Q[:, i])
                k_out[i] += 1
                pending[i] = (k_out[i] < t.size)
                pending[i[pending[i]]] = (t[k_out[i[pending[i]]]]
                                          <= t_new[i[pending[i]]] + 1e-12 * dt_out)
            # detection: contact lost and regained (the airborne share of a step from
            # the linear interpolation of the tire's compression across it), stops, travel
            tire = D[:, 4:8]
            a, b = tire_prev, tire
            both = (a <= 0) & (b <= 0)
            cross = (a > 0) != (b > 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                frac = np.where(b <= 0, b / (b - a), a / (a - b))
            frac = np.where(cross, np.clip(np.nan_to_num(frac), 0.0, 1.0), 0.0)
            share = np.where(both, 1.0, frac)
            airborne += np.where(ok[:, None], hh[:, None] * share, 0.0)
            tire_prev = np.where(ok[:, None], tire, tire_prev)
            peak_stop = np.where(ok[:, None], np.maximum(peak_stop, np.abs(stop)), peak_stop)
            travel = np.where(ok[:, None], np.maximum(travel, np.abs(D[:, :4] - model.static_strut)),
                              travel)
            x = np.where(ok[:, None], x_new, x)
            k1 = np.where(ok[:, None], k_new, k1)
            t_now = np.where(ok, t_new, t_now)
            steps += ok
            if steps.max() > max_steps:
                i = int(np.argmax(steps))
                raise _too_many_steps(max_steps, i, t_now[i], t_end)
            grow = np.minimum(5.0, np.maximum(0.2, 0.9 * np.maximum(err_norm, 1e-10) ** -0.2))
            h = np.where(ok, h * grow, h)
    left = k_out < t.size  # the last grid time, exactly at the end
    for i in rows_n[left]:
        Y[i, k_out[i]:, :2 * d] = x[i]
    if derivatives:
        for k in range(t.size):
            Y[:, k, 2 * d:] = rhs(t[k], Y[:, k, :2 * d])[:, d:]
    return _finite(params, Y, NonlinearHistory(airborne_s=airborne, peak_stop_force_N=peak_stop,
                                               max_travel_m=travel, n_steps=int(steps.max())))


def _finite(params: Parameters, Y: np.ndarray, history: NonlinearHistory):
    """``Y, history``, or the divergence of the first sample with a non-finite value
    (the accelerations of a state near the float limit may overflow after every step
    was accepted), checked a few samples at a time."""
    for s0 in range(0, Y.shape[0], 16):
        bad = ~np.isfinite(Y[s0:s0 + 16]).all(axis=(1, 2))
        if bad.any():
            raise _diverged(params, s0 + int(np.argmax(bad)))
    return Y, history


def memory_estimate(n: int, T: int, d: int, derivatives: bool, road_series: bool,
                    road_per_sample: bool = False) -> int:
    """Bytes :func:`integrate` holds at its peak for ``n`` samples on ``T`` times: the
    result (``[q, dq]``, with ``ddq``: ``n x T x 3d`` floats) and, with a road that
    varies in time, the road and its rate per sample (the compiled route's copies, or
    the pair the NumPy loop interpolates from: 8 floats per sample and time) and the
    road's copy and rate differentiated on the grid (per sample for a road given per
    sample). Checked against tracemalloc's peak in ``tests/test_hostile_use.py``."""
    rows = 3 * d if derivatives else 2 * d
    shared = 8 if road_series and not road_per_sample else 0
    per_time = rows + (8 if road_series else 0) + (8 if road_per_sample else 0)
    return 8 * (n * T * per_time + (4 + shared) * T) + 32_000_000


def check_memory(n: int, T: int, d: int, derivatives: bool, road_series: bool,
                 road_per_sample: bool = False) -> int:
    """Refuse (:class:`~suspension.errors.ResourceError`) an integration whose
    :func:`memory_estimate` exceeds the memory available, before allocating it."""
    from suspension.io.outputs import require_memory

    return require_memory(
        memory_estimate(n, T, d, derivatives, road_series, road_per_sample),
        "this nonlinear transient needs",
        f"{n} sample{'s' if n != 1 else ''} x {T} times x {3 * d if derivatives else 2 * d} "
        "values" + (", a road varying in time" if road_series else ""),
        "shorten or coarsen the time grid, or give fewer samples at a time (the Monte "
        "Carlo engine's batch_size)")


def _within_memory(need: int, call):
    """``call()``; a MemoryError (the estimate fitted what the system reports
    available, but this process may use less: a ulimit, a container's limit) becomes
    a :class:`~suspension.errors.ResourceError` with the estimate."""
    from suspension.errors import ResourceError
    from suspension.io.outputs import size_text

    try:
        return call()
    except MemoryError as exc:
        if isinstance(exc, ResourceError):
            raise
        raise ResourceError(
            f"this nonlinear transient needs about {size_text(need)} of memory and an "
            "allocation failed: this process may use less than the system reports "
            "available (a ulimit or a container's limit); shorten or coarsen the time "
            "grid, or give fewer samples at a time") from None


def _varies(value: Any, per_sample: bool = False) -> bool:
    """Whether an input is given as a time series (a callable, or 2-D or more), or
    with ``per_sample`` as one series per sample (a callable may return those)."""
    if callable(value):
        return True
    try:
        return np.ndim(value) >= (3 if per_sample else 2)
    except (TypeError, ValueError):  # ragged: _Inputs refuses it by name
        return False


def _state_rows(name: str, value: Any, n: int, width: int, what: str) -> np.ndarray:
    """``value`` as ``(n, width)`` floats: given so, or one row ``(width,)`` or
    ``(1, width)`` for every sample; anything else is an :class:`InputError`."""
    a = real_array(name, value, InputError, f"an array ({n}, {width}) of {what}")
    if a.shape not in ((width,), (1, width), (n, width)):
        raise InputError(f"{name} has shape {a.shape}; it must be ({n}, {width}) ({what}) "
                         f"or ({width},), one row for every sample")
    # (a non-finite state is the integration's to report: "diverged in sample i")
    return a if a.shape == (n, width) else np.broadcast_to(a.reshape(1, width), (n, width))


def _diverged(params: Parameters, i: int) -> ParameterError:
    where = "" if params.n_samples is None else f" in sample {i}"
    return ParameterError(f"the nonlinear integration diverged{where} (a non-finite "
                          "state); look at the initial state, the loads and the elements")


def _step_too_small(h: float, t_now: float, i: int) -> ParameterError:
    return ParameterError(f"the nonlinear integration's step fell below {h:.3g} s "
                          f"at t = {t_now:.6g} s (sample {i})")


def _too_many_steps(max_steps: int, i: int, t_now: float, t_end: float) -> ParameterError:
    return ParameterError(
        f"the nonlinear integration needed more than {max_steps} steps (sample {i} "
        f"at t = {t_now:.4g} s of {t_end:g} s): the problem is stiff (a stop or "
        "tire far stiffer than the rest, or a coarse tolerance fighting a kink); "
        "soften the stiffest element or raise max_steps")


def _use_kernel(kernel: bool | None, params: Parameters) -> bool:
    """Whether :func:`integrate` takes the compiled route (see its ``kernel``)."""
    from suspension.nonlinear import kernel as nonlinear_kernel

    if kernel is not None and not isinstance(kernel, (bool, np.bool_)):
        raise InputError(f"kernel is {show(kernel)}; it must be True, False or None")
    if getattr(params, "random_matrices", False):  # the NumPy loop carries them
        if kernel:
            raise InputError("kernel=True: the compiled route does not take random matrices "
                             "(a System of them); give kernel=None or False")
        return False
    supported = VARIANTS[params.variant].numpy_nonlinear_module in nonlinear_kernel.MODULES
    if kernel and not (nonlinear_kernel.available() and supported):
        raise InputError("kernel=True needs Numba (pip install \"suspension[fast]\") and a "
                         "model variant the compiled route knows; give kernel=None or False")
    return bool(kernel if kernel is not None else nonlinear_kernel.available() and supported)


#: Samples per call of the compiled kernel (the samples of a call are integrated in
#: parallel; between calls a Ctrl-C is seen).
KERNEL_CHUNK = 256


def _integrate_compiled(model: _Model, inputs: _Inputs, t, x0, x_ref, G, rtol, atol,
                        derivatives, max_steps):
    """:func:`integrate` by :mod:`suspension.nonlinear.kernel` (same arguments, same
    results to round-off, the same errors)."""
    from suspension.nonlinear import kernel as nonlinear_kernel

    n, d, el = model.n, model.d, model.elements
    plan = model.plan(G)
    table = np.full((d, max(len(r) for r in plan), 2), -1, dtype=np.int64)
    for i, row in enumerate(plan):
        for m, (j, unit) in enumerate(row):
            table[i, m] = (j, 0 if unit is None else unit)
    law = np.array([
        el.bump_clearance_m or 0.0, el.bump_clearance_m is not None,
        el.rebound_clearance_m or 0.0, el.rebound_clearance_m is not None,
        el.stop_stiffness_N_per_m, el.stop_cubic_N_per_m3, el.compression_damping,
        el.rebound_damping, not (el.compression_damping == el.rebound_damping == 1.0),
        el.tire_lift_off], dtype=float)
    seat = (np.stack(model.seat, axis=1) if model.params.has_seat else np.zeros((n, 2)))
    A = np.zeros((6, 5))
    for s, a in enumerate(_A):
        A[s, :s] = a
    t = np.ascontiguousarray(t, dtype=float)
    t_end = float(t[-1])
    h_max = min(inputs.max_step, 0.1 * (t_end - float(t[0])))
    Y = np.empty((n, t.size, 3 * d if derivatives else 2 * d))
    airborne, peak_stop, travel = (np.empty((n, 4)) for _ in range(3))
    steps = np.zeros(n, dtype=np.int64)
    status = np.full((n, 4), -1.0)

    def c(a):  # C-ordered and writable, copied: one signature for the kernel
        return np.array(a, dtype=float, order="C")

    variant = nonlinear_kernel.MODULES[VARIANTS[model.params.variant].numpy_nonlinear_module]
    tableau = (c(_C), A, c(_B), c(_E), c(_P))
    per_sample = [c(x0), c(x_ref), c(np.stack(model.p, axis=1)), c(model.I_zz),
                  c(inputs.loads), c(inputs.Z), c(inputs.dZ), c(model.K), c(model.R),
                  c(model.Kn), c(model.Rn), c(model.K_arb), c(seat), c(model.static_strut),
                  Y, airborne, peak_stop, travel, steps, status]
    # Samples are independent: the kernel runs on chunks of them (the same bits), so
    # that a Ctrl-C is seen between chunks, not only after the whole batch.
    for s0 in range(0, n, KERNEL_CHUNK):
        (x0_, xr_, P_, I_, L_, Z_, dZ_, K_, R_, Kn_, Rn_, Ka_, seat_, ss_,
         Y_, air_, peak_, trav_, steps_, status_) = (a[s0:s0 + KERNEL_CHUNK] for a in per_sample)
        nonlinear_kernel.run(
            variant, tableau, t, x0_, xr_, d, model.n_e, P_, I_, L_, Z_, dZ_, law, K_, R_, Kn_,
            Rn_, Ka_, seat_, ss_, table, rtol, atol, h_max, math.isfinite(inputs.max_step),
            max_steps, derivatives, Y_, air_, peak_, trav_, steps_, status_)
    failed = np.flatnonzero(status[:, 0] >= 0)
    if failed.size:  # the failure the NumPy loop meets first: earliest attempt, check, sample
        i = int(min(failed, key=lambda k: (status[k, 0], status[k, 1], k)))
        code = int(status[i, 1])
        if code == nonlinear_kernel.DIVERGED:
            raise _diverged(model.params, i)
        if code == nonlinear_kernel.STEP_TOO_SMALL:
            raise _step_too_small(status[i, 2], status[i, 3], i)
        raise _too_many_steps(max_steps, i, status[i, 2], t_end)
    return Y, NonlinearHistory(airborne_s=airborne, peak_stop_force_N=peak_stop,
                               max_travel_m=travel, n_steps=int(steps.max()))


class StartInStopWarning(UserWarning):
    """The nonlinear model starts with a strut past its bump or rebound stop."""


def _check_start_outside_stops(model: _Model, x0: np.ndarray, inputs: _Inputs) -> None:
    """Warn (:class:`StartInStopWarning`) when the initial state puts a strut past its
    bump or rebound stop: a release from there is launched by the stop, which is
    rarely meant (the paper's release from ``U(0) = 0`` starts every strut tens of
    centimetres past static)."""
    el = model.elements
    if el.bump_clearance_m is None and el.rebound_clearance_m is None:
        return
    d = model.d
    _, _, _, defl, _ = model.terms(x0[:, :d], x0[:, d:], inputs.at(inputs.t[0]))
    travel = _columns(defl[:4], model.n) - model.static_strut
    for clearance, sign, word in ((el.bump_clearance_m, 1.0, "bump"),
                                  (el.rebound_clearance_m, -1.0, "rebound")):
        if clearance is None:
            continue
        past = sign * travel - clearance
        if np.any(past > 0):
            i, k = np.unravel_index(int(np.argmax(past)), past.shape)
            warnings.warn(
                f"the initial state puts the {CORNERS[k]} strut {past[i, k]:.3g} m past its "
                f"{word} stop (sample {i}; clearance {clearance:g} m from the static "
                "compression): the stop launches the release; start closer to the static "
                "state (U0='static' plus the release) unless that is meant",
                StartInStopWarning, stacklevel=4)


def casadi_rhs(params: Parameters, elements: NonlinearElements = NonlinearElements()):
    """The nonlinear right-hand side ``xdot = f(x, u, p, s)`` as a ``casadi.Function``,
    with the elements' smooth forms (``x`` = [q, dq], ``u`` loads + road + road rates
    in the variant's order, ``p`` the variant's parameters, ``s`` the four static strut
    compressions the stops count from). For gradients and optimisation; the NumPy
    integrator uses the exact forms."""
    from suspension.model.system import System

    if isinstance(params, System):
        raise InputError("casadi_rhs is a function of the parameters p; a System (and its "
                         "random matrices) is not: give its Parameters (system.params), or "
                         "integrate the random matrices with integrate() or transient()")
    import casadi

    mod = importlib.import_module(
        f"suspension._generated.{VARIANTS[params.variant].casadi_nonlinear_module}")
    terms = mod.terms()
    d = len(params.dof_names)
    n_p, n_u = len(params.names), len(params.load_names) + 8
    x = casadi.SX.sym("x", 2 * d)
    u = casadi.SX.sym("u", n_u)
    p = casadi.SX.sym("p", n_p)
    s = casadi.SX.sym("s", 4)
    names = params.names
    I_zz = (p[names.index("I_xx")] + p[names.index("I_yy")] if elements.I_zz_kg_m2 is None
            else elements.I_zz_kg_m2)
    mass, bias, G, D, V = terms(x[:d], x[d:], p, I_zz, u)
    el = elements
    wf, wl, wv = el.smooth_force_N, el.smooth_length_m, el.smooth_rate_mps

    def softplus(z, w):
        return w * casadi.log1p(casadi.exp(-casadi.fabs(z) / w)) + casadi.fmax(z, 0)

    def ramp(z, w):  # a smooth switch from 0 (z << -w) to 1 (z >> w)
        return 0.5 * (1 + casadi.tanh(z / w))

    def par(stem, c):
        return p[names.index(f"{stem}_{c}")]

    f = []
    for k, c in enumerate(CORNERS):
        rate = V[k]
        factor = el.rebound_damping + (el.compression_damping - el.rebound_damping) * ramp(rate, wv)
        force = par("K", c) * D[k] + par("R", c) * rate * factor
        travel = D[k] - s[k]
        if el.bump_clearance_m is not None:
            e = softplus(travel - el.bump_clearance_m, wl)
            force += el.stop_stiffness_N_per_m * e + el.stop_cubic_N_per_m3 * e**3
        if el.rebound_clearance_m is not None:
            e = softplus(-travel - el.rebound_clearance_m, wl)
            force -= el.stop_stiffness_N_per_m * e + el.stop_cubic_N_per_m3 * e**3
        f.append(force)
    for k, c in enumerate(CORNERS):
        tire = par("Kn", c) * D[4 + k] + par("Rn", c) * V[4 + k]
        if el.tire_lift_off:
            tire = softplus(tire, wf) * ramp(D[4 + k], wl)
        f.append(tire)
    f += [p[names.index("K_arb_d")] * D[8], p[names.index("K_arb_t")] * D[9]]
    if params.has_seat:
        f.append(p[names.index("K_seat")] * D[10] + p[names.index("R_seat")] * V[10])
    acc = (bias + casadi.mtimes(G, casadi.vertcat(*f))) / mass
    return casadi.Function("nonlinear_rhs", [x, u, p, s], [casadi.vertcat(x[d:], acc)],
                           ["x", "u", "p", "s"], ["xdot"])


__all__ = ["NonlinearElements", "NonlinearHistory", "StartInStopWarning", "casadi_rhs",
           "check_memory", "integrate", "memory_estimate", "static_state"]
