"""The platform as a linear time-invariant system for other tools: SciPy's
``StateSpace`` (and python-control's when it is installed)."""

from __future__ import annotations

from typing import Any

import numpy as np

from suspension._generated import ROAD_NAMES, ROAD_RATE_NAMES
from suspension.errors import InputError
from suspension.model.system import System, assembled, solver_input
from suspension.model.parameters import Parameters, show
from suspension.model.statespace import state_matrices

OUTPUTS = ("displacement", "velocity", "acceleration", "state")


def to_statespace(params: Parameters | System, inputs: str = "loads", outputs: str = "displacement",
                  library: str = "scipy") -> Any:
    """``x' = A x + B u``, ``y = C x + D u`` of one platform, ``x = [U, U']``.

    Parameters
    ----------
    params : Parameters
        One parameter set (either variant).
    inputs : {"loads", "road"}
        The applied loads (``params.load_names``), or the road: the elevations and
        their rates under the tires, ``u = [z0 (4), dz0 (4)]`` (the road acts through
        the tire springs and dampers; for a harmonic road give ``dz0 = i w z0``).
    outputs : {"displacement", "velocity", "acceleration", "state"}
        The DOFs' displacements, velocities or accelerations, or the whole state.
    library : {"scipy", "control"}
        ``scipy.signal.StateSpace``, or ``control.StateSpace`` (python-control, with
        the input, output and state names).

    Examples
    --------
    >>> sys = to_statespace(Parameters.paper())
    >>> sys.A.shape, sys.B.shape, sys.C.shape
    ((14, 14), (14, 7), (7, 14))
    """
    params = solver_input(params)
    if params.n_samples is not None:
        raise InputError("to_statespace takes one parameter set, not samples")
    if not isinstance(inputs, str) or inputs not in ("loads", "road"):
        raise InputError(f"inputs is {show(inputs)}; it must be 'loads' or 'road'")
    if not isinstance(outputs, str) or outputs not in OUTPUTS:
        raise InputError(f"outputs is {show(outputs)}; it must be one of {', '.join(OUTPUTS)}")
    if not isinstance(library, str) or library not in ("scipy", "control"):
        raise InputError(f"library is {show(library)}; it must be 'scipy' or 'control'")
    system = assembled(params)
    M, R, K = system.M, system.R, system.K
    A, Bf = state_matrices(M, R, K)          # Bf: per unit force on each DOF
    d = M.shape[-1]
    if inputs == "road":
        Kz, Rz = system.road_input
        B = Bf @ np.hstack([Kz, Rz])
        in_names = ROAD_NAMES + ROAD_RATE_NAMES
    else:
        B = Bf
        in_names = params.load_names
    state_names = tuple(params.dof_names) + tuple(f"d{n}" for n in params.dof_names)
    if outputs == "state":
        C, D, out_names = np.eye(2 * d), np.zeros((2 * d, B.shape[1])), state_names
    elif outputs == "displacement":
        C = np.hstack([np.eye(d), np.zeros((d, d))])
        D, out_names = np.zeros((d, B.shape[1])), params.dof_names
    elif outputs == "velocity":
        C = np.hstack([np.zeros((d, d)), np.eye(d)])
        D, out_names = np.zeros((d, B.shape[1])), tuple(f"d{n}" for n in params.dof_names)
    else:
        C, D = A[d:], B[d:]
        out_names = tuple(f"dd{n}" for n in params.dof_names)
    if library == "control":
        try:
            import control
        except ImportError:
            raise InputError("library='control' needs python-control: pip install control") from None
        return control.ss(A, B, C, D, inputs=list(in_names), outputs=list(out_names),
                          states=list(state_names))
    from scipy import signal

    return signal.StateSpace(A, B, C, D)


__all__ = ["to_statespace"]
