"""An independent multibody model of the platform in Exudyn (the analogue of the paper's Fig. 2).

The paper checks its equations against Working Model 3D; we check ours against
Exudyn (``pip install "suspension[multibody]"``), which knows nothing of
Eqs. (2)-(7). The platform is built from its parts:

* the plate: a rigid body (Euler parameters, finite rotations) of mass ``M_s``
  and inertia ``diag(I_xx, I_yy, I_xx + I_yy)`` about its CG, held against
  surge, sway and yaw by a generic joint to the ground;
* each corner: a point mass held at ``(x_c, y_c)`` by two coordinate
  constraints, so that it moves vertically;
* each suspension strut and each tire: an Exudyn spring-damper acting along the
  line between its two end points, with gravity as applied forces;
* each anti-roll bar (only where ``K_arb_d`` or ``K_arb_t`` is nonzero; with
  both zero the model has no item of it): an Exudyn torsion spring
  (``ObjectConnectorTorsionalSpringDamper``, stiffness ``K_arb``, no damping)
  between two massless rigid bodies that turn about N.x only. One is the
  axle, whose roll linear coordinate constraints tie to its corners:
  ``theta = (u_left - u_right) / track`` exactly, so that the reactions on the
  corner masses are the vertical pair ``+-T / track``. The other is the
  plate's rolled frame ``A = Rx(phi_xx)`` (one for both bars), held at the CG
  and locked to the plate's rotation about x by a generic joint, so that it
  rolls by ``phi_xx`` exactly. The spring's twist is then
  ``phi_xx - (u_left - u_right) / track`` and its moment ``T`` reaches the
  plate as ``-T`` about N.x at any pitch: the generalised forces are exactly
  those of the derivation's energy ``1/2 K_arb (phi_xx - (u_left - u_right) /
  track)^2``, not only their linearisation. (A torsion spring straight from the
  axle to the plate would measure the twist about the pitched plate's x axis
  and act, in effect, with ``K_arb cos(phi_yy)``: 4.5 % weak at 0.3 rad of
  pitch. A beam axle pinned to the corners would roll by ``asin`` of that
  ratio and load them with ``T / (track cos(theta))``.)

To keep every spring's length positive the corners sit ``offset_m`` below the
plate's plane and the tires' ground points another ``offset_m`` below the
corners, with the spring free lengths lengthened by the same amounts; this
shifts no force, so Exudyn's coordinates equal the model's ``U`` (absolute
heights, ``U = 0`` the paper's reference configuration). The model is
nonlinear (finite rotations, springs along their actual lines of action), so
the comparison tests the small-angle linearisation as well as the equations.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from suspension._generated import DOF_NAMES
from suspension.errors import InputError
from suspension.model.equations import _check_params, as_vector
from suspension._generated import LOAD_NAMES
from suspension.model.parameters import Parameters
from suspension.solvers.transient import TransientResult, check_time_grid

CORNERS = ("dd", "di", "td", "ti")
#: Anti-roll bar of each axle: (right corner, left corner).
ANTI_ROLL_BARS = {"d": ("dd", "di"), "t": ("td", "ti")}


@dataclass(frozen=True)
class LinearisedModel:
    """Exudyn's linearisation mapped onto the 7 DOFs of Eq. (1).

    Attributes
    ----------
    M, K, D : ndarray, (7, 7)
        ``T^T X T`` for Exudyn's ODE2 mass, stiffness and damping matrices X,
        with T the tangent map from ``U`` to Exudyn's coordinates at ``U = 0``.
    M_exudyn, K_exudyn, D_exudyn : ndarray, (n, n)
        Exudyn's own matrices: plate position and Euler parameters, then the
        corners' x, y, z (n = 19); with anti-roll bars, then the roll frame's
        position and Euler parameters and each axle's position and Tait-Bryan
        angles (n = 38 with both bars).
    """

    M: np.ndarray
    K: np.ndarray
    D: np.ndarray
    M_exudyn: np.ndarray
    K_exudyn: np.ndarray
    D_exudyn: np.ndarray


def _require_exudyn():
    try:
        import exudyn
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "the multibody check needs Exudyn: pip install 'suspension[multibody]'"
        ) from exc
    return exudyn


def build(params: Parameters, loads=None, offset_m: float = 1.0, U0=None, dU0=None):
    """Build the Exudyn system; returns ``(SystemContainer, mbs, handles)``.

    ``U0``, ``dU0`` (7 DOFs each, default zero) are the initial state in the
    model's coordinates; the anti-roll bars' axles start consistent with it.
    ``handles`` holds the plate's node, the corners' nodes and, per anti-roll
    bar, its axle's node and torsion spring, for sensors.
    """
    exu = _require_exudyn()
    from exudyn.itemInterface import MarkerBodyPosition, MarkerNodeCoordinate
    from exudyn.utilities import RigidBodyInertia

    p = _check_params(params)
    if p.n_samples is not None:
        raise InputError("the multibody model takes one parameter set, not samples")
    if p.variant != "platform":
        raise InputError(f"the multibody model is the 7-DOF platform; these parameters are "
                         f"the variant {p.variant!r}")
    L = as_vector("loads", loads, LOAD_NAMES, None)
    U = as_vector("U0", U0, DOF_NAMES, None)
    dU = as_vector("dU0", dU0, DOF_NAMES, None)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.CreateGround()
    inertia = RigidBodyInertia(
        mass=p.M_s, inertiaTensor=np.diag([p.I_xx, p.I_yy, p.I_xx + p.I_yy])
    )
    plate = mbs.CreateRigidBody(
        referencePosition=[0.0, 0.0, 0.0],
        inertia=inertia,
        gravity=[0.0, 0.0, -p.g],
        nodeType=exu.NodeType.RotationEulerParameters,
        returnDict=True,
    )
    plate_body, plate_node = plate["bodyNumber"], plate["nodeNumber"]
    if np.any(U[4:]) or np.any(dU[4:]):
        # R = Rx(phi_xx) Ry(phi_yy); angular velocity phi_xx' N.x + phi_yy' A.y.
        rotation = _rx(U[5]) @ _ry(U[6])
        omega = dU[5] * np.array([1.0, 0.0, 0.0]) + dU[6] * _rx(U[5])[:, 1]
        _set_rigid_state(mbs, plate_node, [0.0, 0.0, U[4]], rotation, [0.0, 0.0, dU[4]], omega)
    # Guides: the plate keeps x, y and yaw; roll and pitch and heave are free.
    mbs.CreateGenericJoint(
        itemNumbers=[ground, plate_body], position=[0.0, 0.0, 0.0],
        constrainedAxes=[1, 1, 0, 0, 0, 1],
    )
    ground_node = mbs.AddNode(exu.itemInterface.NodePointGround(referenceCoordinates=[0.0, 0.0, 0.0]))
    m_ground_node = [mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=ground_node, coordinate=i))
                     for i in range(3)]
    corner_nodes = []
    for k, c in enumerate(CORNERS):
        x, y = p.corner_xy(c)
        mass = getattr(p, f"M_{c}")
        point = mbs.CreateMassPoint(referencePosition=[x, y, -offset_m], mass=mass,
                                    initialDisplacement=[0.0, 0.0, U[k]],
                                    initialVelocity=[0.0, 0.0, dU[k]],
                                    gravity=[0.0, 0.0, -p.g], returnDict=True)
        body, node = point["bodyNumber"], point["nodeNumber"]
        corner_nodes.append(node)
        m_corner = mbs.AddMarker(MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
        # Vertical guide: the corner's x and y coordinates stay at their reference.
        for i in (0, 1):
            m_coord = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=node, coordinate=i))
            mbs.AddObject(exu.itemInterface.CoordinateConstraint(
                markerNumbers=[m_ground_node[i], m_coord]))
        if L[k] != 0.0:
            mbs.CreateForce(itemNumber=body, loadVector=[0.0, 0.0, L[k]])
        # Tire: ground point offset_m below the corner's reference.
        m_ground = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground,
                                                    localPosition=[x, y, -2 * offset_m]))
        mbs.AddObject(exu.itemInterface.ObjectConnectorSpringDamper(
            markerNumbers=[m_ground, m_corner],
            referenceLength=getattr(p, f"Ln_{c}") + offset_m,
            stiffness=getattr(p, f"Kn_{c}"), damping=getattr(p, f"Rn_{c}")))
        # Suspension strut: corner to the plate point above it.
        m_plate = mbs.AddMarker(MarkerBodyPosition(bodyNumber=plate_body, localPosition=[x, y, 0.0]))
        mbs.AddObject(exu.itemInterface.ObjectConnectorSpringDamper(
            markerNumbers=[m_corner, m_plate],
            referenceLength=getattr(p, f"L_{c}") + offset_m,
            stiffness=getattr(p, f"K_{c}"), damping=getattr(p, f"R_{c}")))
    bars, roll_frame = [], None
    for axle, (right, left) in ANTI_ROLL_BARS.items():
        stiffness = float(getattr(p, f"K_arb_{axle}"))
        if stiffness == 0.0:
            continue  # no bar: the model is the paper's platform, item for item
        if roll_frame is None:
            roll_frame = _add_roll_frame(mbs, ground, plate_body, U[5], dU[5])
        bars.append(_add_anti_roll_bar(
            mbs, roll_frame["body"], stiffness, offset_m,
            [(corner_nodes[CORNERS.index(c)], CORNERS.index(c), *p.corner_xy(c))
             for c in (right, left)], U, dU))
    if L[4] != 0.0:
        mbs.CreateForce(itemNumber=plate_body, loadVector=[0.0, 0.0, L[4]])
    if L[5] != 0.0 or L[6] != 0.0:
        # Moments whose generalised forces are M_xx (about x) and M_yy (about the
        # rolled y axis): apply them about the inertial x and a body-fixed y.
        if L[5] != 0.0:
            mbs.CreateTorque(itemNumber=plate_body, loadVector=[L[5], 0.0, 0.0])
        if L[6] != 0.0:
            mbs.CreateTorque(itemNumber=plate_body, loadVector=[0.0, L[6], 0.0], bodyFixed=True)
    mbs.Assemble()
    return SC, mbs, {"plate_node": plate_node, "corner_nodes": corner_nodes, "bars": bars,
                     "roll_frame_node": None if roll_frame is None else roll_frame["node"]}


def _rx(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _set_rigid_state(mbs, node, displacement, rotation, velocity, omega) -> None:
    """Initial state of a rigid-body node (Euler parameters, identity reference).

    ``CreateRigidBody`` maps an initial angular velocity through the reference
    orientation, so it is set here through the initial one."""
    from exudyn.rigidBodyUtilities import (AngularVelocity2EulerParameters_t,
                                           RotationMatrix2EulerParameters)

    ep = np.asarray(RotationMatrix2EulerParameters(rotation))
    reference = np.asarray(mbs.GetNodeParameter(node, "referenceCoordinates"))
    mbs.SetNodeParameter(node, "initialCoordinates",
                         [*map(float, displacement), *(ep - reference[3:])])
    mbs.SetNodeParameter(node, "initialVelocities",
                         [*map(float, velocity),
                          *np.asarray(AngularVelocity2EulerParameters_t(omega, ep))])


def _massless_body(mbs, position):
    import exudyn as exu
    from exudyn.utilities import RigidBodyInertia

    body = mbs.CreateRigidBody(
        referencePosition=list(position),
        inertia=RigidBodyInertia(mass=0.0, inertiaTensor=np.zeros((3, 3))),
        nodeType=exu.NodeType.RotationEulerParameters, returnDict=True, show=False,
    )
    return body["bodyNumber"], body["nodeNumber"]


def _add_roll_frame(mbs, ground, plate_body, roll, roll_rate) -> dict:
    """The plate's rolled frame A = Rx(phi_xx) as a massless body.

    Held at the plate's CG with rotation about N.x only (a generic joint to the
    ground), and rolled with the plate by a generic joint that locks only their
    relative rotation about x: with ``R_plate = Rx(phi_xx) Ry(phi_yy)`` the
    locked component is ``sin(phi_xx - roll) cos(phi_yy)``, so the frame rolls
    by ``phi_xx`` exactly and a torque about N.x on it reaches the plate with
    the generalised forces (roll, pitch) = (torque, 0) at any pitch.
    """
    body, node = _massless_body(mbs, [0.0, 0.0, 0.0])
    if roll != 0.0 or roll_rate != 0.0:
        _set_rigid_state(mbs, node, [0.0, 0.0, 0.0], _rx(roll), [0.0, 0.0, 0.0],
                         [roll_rate, 0.0, 0.0])
    mbs.CreateGenericJoint(itemNumbers=[ground, body], position=[0.0, 0.0, 0.0],
                           constrainedAxes=[1, 1, 1, 0, 1, 1], show=False)
    mbs.CreateGenericJoint(itemNumbers=[body, plate_body], position=[0.0, 0.0, 0.0],
                           constrainedAxes=[0, 0, 0, 1, 0, 0], show=False)
    return {"body": body, "node": node}


def _add_anti_roll_bar(mbs, roll_frame, stiffness, offset_m, ends, U, dU) -> dict:
    """One axle's anti-roll bar: a massless axle and a torsion spring to the roll frame.

    ``ends`` is ``[(node, dof, x, y)]`` for the axle's right and left corner.
    The axle is a rigid body with Tait-Bryan coordinates ``(x, y, z, theta_x,
    theta_y, theta_z)``, ``R = Rx Ry Rz``, at ``(x, 0)`` and the corners'
    height. Linear coordinate constraints hold ``x = y = theta_y = theta_z = 0``,
    ``z = u_right`` and ``z + track theta_x = u_left``: the axle rolls about N.x
    by exactly ``theta_x = (u_left - u_right) / track``, and the reactions on
    the corner masses are the vertical pair ``+-T / track``.
    """
    import exudyn as exu
    from exudyn.itemInterface import (CoordinateConstraint, MarkerBodyRigid,
                                      MarkerNodeCoordinate, MarkerNodeCoordinates,
                                      NodeRigidBodyRxyz, ObjectConnectorCoordinateVector,
                                      ObjectConnectorTorsionalSpringDamper, ObjectRigidBody,
                                      VCoordinateConstraint, VNodeRigidBodyRxyz,
                                      VObjectConnectorTorsionalSpringDamper, VObjectRigidBody)

    (right_node, right, x, y_right), (left_node, left, _, y_left) = ends
    track = y_left - y_right
    theta, dtheta = (U[left] - U[right]) / track, (dU[left] - dU[right]) / track
    axle_node = mbs.AddNode(NodeRigidBodyRxyz(
        referenceCoordinates=[x, 0.0, -offset_m, 0.0, 0.0, 0.0],
        initialCoordinates=[0.0, 0.0, U[right], theta, 0.0, 0.0],
        initialVelocities=[0.0, 0.0, dU[right], dtheta, 0.0, 0.0],
        visualization=VNodeRigidBodyRxyz(show=False)))
    axle_body = mbs.AddObject(ObjectRigidBody(
        mass=0.0, inertia=[0.0] * 6, nodeNumber=axle_node,
        visualization=VObjectRigidBody(show=False)))
    # z = u_right (both measured from the corners' reference height).
    m_axle_z = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=axle_node, coordinate=2))
    m_right_z = mbs.AddMarker(MarkerNodeCoordinate(nodeNumber=right_node, coordinate=2))
    mbs.AddObject(CoordinateConstraint(markerNumbers=[m_right_z, m_axle_z],
                                       visualization=VCoordinateConstraint(show=False)))
    # x = y = theta_y = theta_z = 0 and u_left - (z + track theta_x) = 0 (Exudyn
    # constrains scalingMarker1 q1 - scalingMarker0 q0 - offset).
    rows0 = np.zeros((5, 6))
    rows1 = np.zeros((5, 3))
    for row, coordinate in enumerate((0, 1, 4, 5)):
        rows0[row, coordinate] = 1.0
    rows0[4, 2], rows0[4, 3], rows1[4, 2] = 1.0, track, 1.0
    mbs.AddObject(ObjectConnectorCoordinateVector(
        markerNumbers=[mbs.AddMarker(MarkerNodeCoordinates(nodeNumber=axle_node)),
                       mbs.AddMarker(MarkerNodeCoordinates(nodeNumber=left_node))],
        scalingMarker0=rows0.tolist(), scalingMarker1=rows1.tolist(), offset=[0.0] * 5))
    # The spring acts about its markers' z axes: put them along the bodies' x
    # axes (columns of the rotation: the marker's x, y, z in body axes).
    frame = exu.HT(rotation=[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                   translation=[0.0, 0.0, 0.0])
    m_axle = mbs.AddMarker(MarkerBodyRigid(bodyNumber=axle_body, localHT=frame))
    m_frame = mbs.AddMarker(MarkerBodyRigid(bodyNumber=roll_frame, localHT=frame))
    spring = mbs.AddObject(ObjectConnectorTorsionalSpringDamper(
        markerNumbers=[m_axle, m_frame], stiffness=stiffness, damping=0.0,
        visualization=VObjectConnectorTorsionalSpringDamper(show=False)))
    return {"node": axle_node, "spring": spring, "right": right, "left": left, "track": track}


def _angles(rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Roll (about x) then pitch (about the rolled y) from R = Rx(roll) Ry(pitch)."""
    pitch = np.arcsin(np.clip(rotation[..., 0, 2], -1.0, 1.0))
    roll = np.arctan2(rotation[..., 2, 1], rotation[..., 1, 1])
    return roll, pitch


def exudyn_transient(
    params: Parameters, t, loads=None, step_s: float = 1e-4, offset_m: float = 1.0,
    U0=None, dU0=None,
) -> TransientResult:
    """Release the Exudyn platform (default from ``U(0) = 0`` at rest) and record all 7 DOFs.

    Parameters
    ----------
    params : Parameters
        One parameter set (the paper's release case sets the tire damping to 0).
    t : array_like
        Uniform output times starting at 0, s.
    loads : optional
        Constant applied loads, as in :func:`suspension.force`.
    U0, dU0 : array_like or mapping, optional
        Initial displacements (m, rad) and velocities in the model's
        coordinates, as in :func:`suspension.transient`; default zero.
    step_s : float
        Integration step of Exudyn's implicit trapezoidal (index-2) solver, s;
        must divide the output step.
    offset_m : float
        Vertical offset that keeps the spring lengths positive (see module doc).

    Returns
    -------
    TransientResult
        ``U`` of shape ``(len(t), 7)`` in the model's coordinates.
    """
    exu = _require_exudyn()
    t, dt = check_time_grid(t)
    if t[0] != 0.0:
        raise InputError(f"t starts at {t[0]:g} s; the multibody release starts at 0 s")
    ratio = dt / step_s
    if step_s <= 0 or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise InputError(f"step_s is {step_s:g} s; it must be positive and divide dt = {dt:g} s")
    SC, mbs, h = build(params, loads=loads, offset_m=offset_m, U0=U0, dU0=dU0)
    from exudyn.itemInterface import SensorNode

    sensors = [mbs.AddSensor(SensorNode(nodeNumber=n, storeInternal=True,
                                        outputVariableType=exu.OutputVariableType.Displacement))
               for n in h["corner_nodes"]]
    pos = mbs.AddSensor(SensorNode(nodeNumber=h["plate_node"], storeInternal=True,
                                   outputVariableType=exu.OutputVariableType.Position))
    rot = mbs.AddSensor(SensorNode(nodeNumber=h["plate_node"], storeInternal=True,
                                   outputVariableType=exu.OutputVariableType.RotationMatrix))
    mbs.Assemble()
    settings = exu.SimulationSettings()
    settings.timeIntegration.numberOfSteps = int(round(t[-1] / step_s))
    settings.timeIntegration.endTime = float(t[-1])
    settings.timeIntegration.generalizedAlpha.spectralRadius = 1.0  # trapezoidal rule
    settings.timeIntegration.newton.relativeTolerance = 1e-12
    settings.timeIntegration.newton.absoluteTolerance = 1e-12
    settings.timeIntegration.verboseMode = 0
    settings.solution.file.write = False
    settings.solution.sensors.writePeriod = float(dt)
    settings.show.computationTime = False
    settings.show.statistics = False
    import exudyn.solver

    # The anti-roll bars' coordinate-vector constraint allocates a small matrix
    # per Jacobian, which Exudyn reports as a warning; it costs nothing here.
    threshold = exudyn.solver.solverCheckMemoryAllocationsThreshold
    if h["bars"]:
        exudyn.solver.solverCheckMemoryAllocationsThreshold = float("inf")
    try:
        exu.SolveDynamic(mbs, settings, solverType=exu.DynamicSolverType.TrapezoidalIndex2)
    finally:
        exudyn.solver.solverCheckMemoryAllocationsThreshold = threshold

    def stored(sensor):
        data = np.asarray(mbs.GetSensorStoredData(sensor))
        times = data[:, 0]
        if times.size < t.size:
            raise RuntimeError(f"Exudyn stored {times.size} samples, expected {t.size}")
        # keep the rows nearest to the requested output times
        hi = np.clip(np.searchsorted(times, t), 1, times.size - 1)
        idx = np.where(np.abs(times[hi - 1] - t) <= np.abs(times[hi] - t), hi - 1, hi)
        if np.abs(times[idx] - t).max() > 1e-6 * dt:
            raise RuntimeError("Exudyn's sensor times do not match the output grid")
        return data[idx, 1:]

    U = np.empty((t.size, 7))
    for k, s in enumerate(sensors):
        U[:, k] = stored(s)[:, 2]
    U[:, 4] = stored(pos)[:, 2]
    roll, pitch = _angles(stored(rot).reshape(-1, 3, 3))
    U[:, 5], U[:, 6] = roll, pitch
    return TransientResult(t=t, U=U, dU=None, ddU=None, U_static=np.full(7, np.nan),
                           part="full", dof_names=DOF_NAMES)


def exudyn_linearised(params: Parameters, offset_m: float = 1.0) -> LinearisedModel:
    """Exudyn's linearised M, K, D at ``U = 0``, mapped to the 7 DOFs of Eq. (1).

    Exudyn's ODE2 coordinates are the plate's position (3) and Euler parameters
    (4), then each corner's position (3). At the reference configuration a
    small heave ``u_ss``, roll ``phi_xx`` and pitch ``phi_yy`` move them by
    ``(0, 0, u_ss)`` and ``(0, phi_xx/2, phi_yy/2, 0)``, which defines T. With
    anti-roll bars, the roll frame's Euler parameters move by
    ``(0, phi_xx/2, 0, 0)`` and each axle's ``(z, theta_x)`` by
    ``(u_right, (u_left - u_right) / track)``. T is checked against Exudyn's
    constraint Jacobian (the joints must allow every motion it describes).
    """
    exu = _require_exudyn()
    from exudyn.solver import ComputeLinearizedSystem

    SC, mbs, h = build(params, offset_m=offset_m)
    settings = exu.SimulationSettings()
    M, K, D, C = ComputeLinearizedSystem(mbs, settings, returnConstraintJacobian=True)
    M, K, D, C = (np.asarray(a) for a in (M, K, D, C))
    plate = mbs.GetNodeODE2Index(h["plate_node"])
    T = np.zeros((M.shape[0], 7))
    for k, node in enumerate(h["corner_nodes"]):
        T[mbs.GetNodeODE2Index(node) + 2, k] = 1.0
    T[plate + 2, 4] = 1.0
    T[plate + 4, 5] = 0.5
    T[plate + 5, 6] = 0.5
    if h["roll_frame_node"] is not None:
        T[mbs.GetNodeODE2Index(h["roll_frame_node"]) + 4, 5] = 0.5
    for bar in h["bars"]:
        axle = mbs.GetNodeODE2Index(bar["node"])
        T[axle + 2, bar["right"]] = 1.0
        T[axle + 3, bar["left"]] = 1.0 / bar["track"]
        T[axle + 3, bar["right"]] = -1.0 / bar["track"]
    # T must span the motions the joints allow: Exudyn's constraint Jacobian
    # (C holds its transpose, ODE2 rows by constraint columns) annihilates it.
    leak = np.abs(C.T @ T).max(initial=0.0)
    if leak > 1e-9 * max(np.abs(C).max(initial=0.0), 1.0):
        raise RuntimeError(f"the tangent map violates Exudyn's constraints by {leak:.3g}")
    return LinearisedModel(M=T.T @ M @ T, K=T.T @ K @ T, D=T.T @ D @ T,
                           M_exudyn=M, K_exudyn=K, D_exudyn=D)
