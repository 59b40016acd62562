"""The platform's own acceleration records at a seat, and their ISO 2631-1 evaluation
as an analysis for the Monte Carlo engine.

Kinematics (ISO 8855 axes: x forward, y left, z up; roll ``phi_xx`` about x, pitch
``phi_yy`` about y, right-handed, so that a positive pitch lowers the nose). The
seat point ``P`` sits at ``(x, y)`` on the plate and ``h = h_seat_m`` above it,
``r_P = (x, y, h)`` in the plate's frame. For small angles its displacement is
``theta x r_P`` with ``theta = (phi_xx, phi_yy, 0)`` plus the heave, so its
accelerations in the road's frame are::

    a_x = h phi_yy''
    a_y = -h phi_xx''
    a_z = u_ss'' + y phi_xx'' - x phi_yy''

An accelerometer fixed to the seat measures the specific force ``a - g_vec``
(``g_vec = (0, 0, -g)``) along the seat's own, tilted axes. To first order in the
angles (``R^T v = v - theta x v``) gravity adds ``-g phi_yy`` to x and ``+g phi_xx``
to y (a nose-down pitch points the x sensor downhill; a roll to the right, left
side up, points the y sensor uphill), and nothing to z beyond the constant 1 g,
which is left out (a level seat at rest reads zero)::

    f_x = h phi_yy'' - g phi_yy
    f_y = -h phi_xx'' + g phi_xx
    f_z = a_z

``gravity=True`` (the default) gives ``f``, what a seat accelerometer of a test drive
records, so simulated and measured records compare like with like; ``gravity=False``
gives the kinematic ``a``. The rotations ``rx = phi_xx''``, ``ry = phi_yy''``
(rad/s^2) are the seat's rotational axes (weighted by We). The same small-angle
formulas serve the nonlinear model, whose finite angles (a few degrees on rough
roads) change them at second order only. With a seated occupant (variant
``"platform+seat"``) the vertical axis is the occupant's ``u_seat''`` and the seat
point is the seat's mount ``(x_seat, y_seat)``; the occupant moves vertically, so
its horizontal accelerations are those of the mount at ``h_seat_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from suspension.analyses.contract import TransientAnalysis, check_same_variant, describe_value
from suspension.errors import InputError
from suspension.model.parameters import Parameters, real_array, show
from suspension.solvers.transient import TransientResult, transient
from suspension.ride.vibration import AXIS_WEIGHTINGS, FACTORS, ROTATIONS, evaluate_axes
from suspension.ride.weighting import weighting_filter

_DOF = {"u_ss": 4, "phi_xx": 5, "phi_yy": 6, "u_seat": 7}


@dataclass(frozen=True)
class SeatAccelerations:
    """Accelerations at a seat of the platform, ``(n_times,)`` or
    ``(n_samples, n_times)`` each.

    Attributes
    ----------
    t_s : ndarray (n_times,)
    x_mps2, y_mps2, z_mps2 : ndarray
        Longitudinal, lateral and vertical acceleration, m/s^2: the specific force
        along the seat's axes without the 1 g of a level seat (``gravity=True``), or
        the kinematic acceleration in the road's frame.
    rx_radps2, ry_radps2 : ndarray
        Roll and pitch accelerations, rad/s^2.
    point_m : (float, float, float)
        The seat point ``(x, y, h)``, m.
    gravity : bool
    """

    t_s: np.ndarray
    x_mps2: np.ndarray
    y_mps2: np.ndarray
    z_mps2: np.ndarray
    rx_radps2: np.ndarray
    ry_radps2: np.ndarray
    point_m: tuple[float, float, float]
    gravity: bool

    def axes(self) -> dict[str, np.ndarray]:
        """The records by ISO 2631-1 axis name (``x, y, z, rx, ry``)."""
        return {"x": self.x_mps2, "y": self.y_mps2, "z": self.z_mps2,
                "rx": self.rx_radps2, "ry": self.ry_radps2}


def _seat_point(params: Parameters, seat_xy_m: Any, h_seat_m: Any) -> tuple[float, float, float]:
    h = real_array("h_seat_m", h_seat_m, InputError, "a height in m")
    if h.ndim != 0 or not math.isfinite(float(h)):
        raise InputError(f"h_seat_m is {show(h_seat_m)}; it must be a finite height in m above "
                         "the plate")
    if params.has_seat:
        if seat_xy_m is not None:
            raise InputError("seat_xy_m is given, but the platform carries a seated occupant, "
                             "who sits at (x_seat, y_seat): leave seat_xy_m out")
        x, y = (float(np.mean(getattr(params, k))) for k in ("x_seat", "y_seat"))
        return x, y, float(h)
    xy = real_array("seat_xy_m", (0.0, 0.0) if seat_xy_m is None else seat_xy_m, InputError,
                    "a seat position (x, y) in m")
    if xy.shape != (2,) or not np.all(np.isfinite(xy)):
        raise InputError(f"seat_xy_m is {show(seat_xy_m)}; it must be two finite numbers (x, y) "
                         "in m")
    return float(xy[0]), float(xy[1]), float(h)


def seat_accelerations(result: TransientResult, params: Parameters, seat_xy_m: Any = None,
                       h_seat_m: float = 0.0, gravity: bool = True) -> SeatAccelerations:
    """Longitudinal, lateral, vertical and rotational accelerations at a seat, from a
    transient computed with ``derivatives=True`` (linear or nonlinear model).

    Parameters
    ----------
    result : TransientResult
    params : Parameters
        The parameters of ``result`` (for ``g`` and a seated occupant's position).
    seat_xy_m : (float, float), optional
        Seat position on the plate from the CG, m (default the CG; not with a seated
        occupant, who sits at ``(x_seat, y_seat)``).
    h_seat_m : float
        Height of the seat point above the plate, m.
    gravity : bool
        The specific force an accelerometer on the seat records (default), or the
        kinematic acceleration.

    Examples
    --------
    >>> import suspension as s
    >>> p = s.Parameters.paper()
    >>> t = np.arange(0.0, 2.0, 0.002)
    >>> r = s.transient(p, t, U0="static", loads={"M_xx": 2e3}, derivatives=True)
    >>> acc = seat_accelerations(r, p, (0.5, 0.3), h_seat_m=0.8)
    >>> acc.y_mps2.shape, acc.point_m
    ((1000,), (0.5, 0.3, 0.8))
    """
    if not isinstance(result, TransientResult) or result.ddU is None:
        raise InputError("result must be a TransientResult computed with derivatives=True "
                         "(seat accelerations need ddU)")
    if not isinstance(gravity, (bool, np.bool_)):
        raise InputError(f"gravity is {show(gravity)}; it must be True or False")
    x, y, h = _seat_point(params, seat_xy_m, h_seat_m)
    U, ddU = result.U, result.ddU
    if U.shape[-1] != len(params.dof_names):
        raise InputError(f"result has {U.shape[-1]} DOFs but params describe "
                         f"{len(params.dof_names)} ({params.variant}); give the parameters of "
                         "the result")
    roll, pitch = ddU[..., _DOF["phi_xx"]], ddU[..., _DOF["phi_yy"]]
    a_x, a_y = h * pitch, -h * roll
    if params.has_seat:
        a_z = ddU[..., _DOF["u_seat"]]
    else:
        a_z = ddU[..., _DOF["u_ss"]] + y * roll - x * pitch
    if gravity:
        g = np.asarray(params.g, dtype=float)
        g = g[:, None] if g.ndim == 1 and U.ndim == 3 else g
        a_x = a_x - g * U[..., _DOF["phi_yy"]]
        a_y = a_y + g * U[..., _DOF["phi_xx"]]
    return SeatAccelerations(t_s=result.t, x_mps2=a_x, y_mps2=a_y, z_mps2=a_z,
                             rx_radps2=roll, ry_radps2=pitch, point_m=(x, y, h),
                             gravity=bool(gravity))


#: The measures of each axis, with their units (translation, rotation).
_MEASURES = (("a_w", "m/s^2", "rad/s^2"), ("vdv", "m/s^1.75", "rad/s^1.75"),
             ("mtvv", "m/s^2", "rad/s^2"), ("crest", "1", "1"))


@dataclass(frozen=True)
class SeatVibrationAnalysis:
    """ISO 2631-1 evaluation of the seat's accelerations over a transient: for each
    axis the weighted RMS, VDV, MTVV and crest factor, and the total values, per
    sample; so :func:`suspension.monte_carlo` gives a bump's VDV with its band.

    Parameters
    ----------
    t : array_like (n_times,)
        Uniform time grid, s; its rate must suit the weightings (Wk: >= 367 Hz).
    z0, dz0 : array_like (n_times, 4), optional
        Road elevation (m) and rate (m/s) under each tire (dd, di, td, ti), e.g. a
        bump built by hand; as :func:`suspension.transient`.
    seat_xy_m : (float, float), optional
        Seat on the plate from the CG, m (not with a seated occupant).
    h_seat_m : float
        Height of the seat point above the plate, m.
    axes : tuple of str
        Axes evaluated, among ``x, y, z, rx, ry`` (default the seat surface's three).
    evaluation : {"comfort", "health"}
        Which multiplying factors the totals use (ISO 2631-1 8.2 or 7.2, seated).
    gravity : bool
        Records as a seat accelerometer measures them (see
        :func:`seat_accelerations`).
    skip_s : float
        Start left out of the measures, s.
    U0 : "static" or array_like
        Initial state (default the static equilibrium).
    model : {"linear", "nonlinear"}
    elements : NonlinearElements, optional
    variant : {"platform", "platform+seat"}

    Examples
    --------
    >>> import suspension as s
    >>> t = np.arange(0.0, 3.0, 0.002)
    >>> z0 = np.zeros((t.size, 4))
    >>> z0[(t > 0.5) & (t < 0.6)] = 0.02
    >>> a = SeatVibrationAnalysis(t, z0=z0, seat_xy_m=(0.5, 0.3), h_seat_m=0.8)
    >>> y, _ = a.evaluate(s.Parameters.paper())
    >>> y.shape, a.components[:4], a.components[-2:]
    ((1, 1, 14), ('a_w_x', 'vdv_x', 'mtvv_x', 'crest_x'), ('a_v', 'vdv_total'))
    """

    t: Any
    z0: Any = None
    dz0: Any = None
    seat_xy_m: Any = None
    h_seat_m: float = 0.0
    axes: tuple[str, ...] = ("x", "y", "z")
    evaluation: str = "comfort"
    gravity: bool = True
    skip_s: float = 0.0
    U0: Any = "static"
    model: str = "linear"
    elements: Any = None
    variant: str = "platform"
    kind: str = field(default="seat_vibration", init=False)

    point_dim = "case"
    component_dim = "measure"

    def __post_init__(self) -> None:
        inner = TransientAnalysis(self.t, U0=self.U0, z0=self.z0, dz0=self.dz0,
                                  variant=self.variant, model=self.model,
                                  elements=self.elements)
        object.__setattr__(self, "_transient", inner)
        object.__setattr__(self, "t", inner.t)
        object.__setattr__(self, "elements", inner.elements)
        if not isinstance(self.axes, (tuple, list)) or not self.axes or len(set(self.axes)) != len(
                self.axes):
            raise InputError(f"axes is {show(self.axes)}; it must be distinct axis names among "
                             "x, y, z, rx, ry")
        object.__setattr__(self, "axes", tuple(self.axes))
        if not isinstance(self.evaluation, str) or self.evaluation not in FACTORS:
            raise InputError(f"evaluation is {show(self.evaluation)}; it must be 'comfort' or "
                             "'health'")
        table = FACTORS[self.evaluation]["seat"]
        for ax in self.axes:
            if ax not in table or ax == "rz":
                allowed = [a for a in table if a != "rz"]
                raise InputError(f"axes holds {show(ax)}; the {self.evaluation} evaluation at "
                                 f"the seat weights {', '.join(allowed)}")
        if not isinstance(self.gravity, (bool, np.bool_)):
            raise InputError(f"gravity is {show(self.gravity)}; it must be True or False")
        h = real_array("h_seat_m", self.h_seat_m, InputError, "a height in m")
        if h.ndim != 0 or not math.isfinite(float(h)):
            raise InputError(f"h_seat_m is {show(self.h_seat_m)}; it must be a finite height "
                             "in m")
        object.__setattr__(self, "h_seat_m", float(h))
        if self.seat_xy_m is not None:
            xy = real_array("seat_xy_m", self.seat_xy_m, InputError, "a seat position (x, y)")
            if xy.shape != (2,) or not np.all(np.isfinite(xy)):
                raise InputError(f"seat_xy_m is {show(self.seat_xy_m)}; it must be two finite "
                                 "numbers (x, y) in m")
            object.__setattr__(self, "seat_xy_m", (float(xy[0]), float(xy[1])))
        fs = (self.t.size - 1) / (self.t[-1] - self.t[0])
        object.__setattr__(self, "_fs", float(fs))
        for ax in self.axes:  # a grid too coarse for a weighting is refused now
            weighting_filter(AXIS_WEIGHTINGS["seat"][ax], fs)
        skip = real_array("skip_s", self.skip_s, InputError, "a duration in s")
        if skip.ndim != 0 or not math.isfinite(float(skip)) or float(skip) < 0:
            raise InputError(f"skip_s is {show(self.skip_s)}; it must be a duration in s, >= 0")
        object.__setattr__(self, "skip_s", float(skip))
        length = self.t[-1] - self.t[0] - self.skip_s
        if length < 1.0:
            raise InputError(f"t covers {self.t[-1] - self.t[0]:g} s ({length:g} s after skip_s); "
                             "the running RMS needs at least 1 s")

    @property
    def points(self) -> np.ndarray:
        return np.array(["record"])

    @property
    def components(self) -> tuple[str, ...]:
        return tuple(f"{m}_{ax}" for ax in self.axes for m, _, _ in _MEASURES) + ("a_v",
                                                                                 "vdv_total")

    @property
    def units(self) -> tuple[str, ...]:
        return tuple(rot if ax in ROTATIONS else tr for ax in self.axes
                     for _, tr, rot in _MEASURES) + ("m/s^2", "m/s^1.75")

    def measures(self, params: Parameters, backend: str = "numpy"):
        """The :class:`~suspension.ride.vibration.MultiAxisResult` of a batch."""
        inner = self._transient
        r = transient(params, inner.t, U0=inner.U0, z0=inner.z0, dz0=inner.dz0,
                      derivatives=True, backend=backend, model=inner.model,
                      elements=inner.elements if inner.model == "nonlinear" else None)
        acc = seat_accelerations(r, params, self.seat_xy_m, self.h_seat_m, self.gravity).axes()
        return evaluate_axes({ax: acc[ax] for ax in self.axes}, self._fs, self.evaluation,
                             "seat", skip_s=self.skip_s)

    def evaluate(self, params: Parameters, backend: str = "numpy"):
        check_same_variant(self, params)
        res = self.measures(params, backend)
        cols = []
        for ax in self.axes:
            v = res.axes[ax]
            cols += [v.a_w, v.vdv, v.mtvv, v.crest_factor]
        cols += [res.a_v_mps2, res.vdv_total_mps175]
        y = np.stack([np.atleast_1d(c) for c in cols], axis=-1)
        return y[:, None, :], None

    def energy(self, response: np.ndarray) -> np.ndarray:
        """``a_v^2``: conv(N) follows the total value."""
        return response[:, 0, -2] ** 2

    def describe(self) -> dict[str, str]:
        d = {"analysis": "seat_vibration",
             "t": f"{self.t[0]:.12g}:{self.t[-1]:.12g}:{self.t.size}",
             "z0": describe_value(self.z0), "dz0": describe_value(self.dz0),
             "U0": describe_value(self.U0), "seat_xy_m": repr(self.seat_xy_m),
             "h_seat_m": repr(self.h_seat_m), "axes": ",".join(self.axes),
             "evaluation": self.evaluation, "gravity": repr(bool(self.gravity)),
             "skip_s": repr(self.skip_s), "model": self.model, "variant": self.variant}
        if self.model == "nonlinear":
            d.update({f"nonlinear_{k}": v for k, v in self.elements.describe().items()})
        return d


__all__ = ["SeatAccelerations", "SeatVibrationAnalysis", "seat_accelerations"]
