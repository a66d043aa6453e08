"""Assemble a vehicle on the track in Exudyn: wheelsets, moving track, wheel-rail contact, vehicle.

``build_system`` places the vehicle described by a vehicle module (see :mod:`models.vehicle`) on a track
layout (duck-typed like ``corrsim.track.TrackLayout``: position, heading, cant_angle) at arc length ``s0``,
creates rigid or flexible wheelsets, their moving tracks and the wheel-rail element, and returns the pieces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contact.geometry import ContactGeometry, TrackSetup

from .vehicle import GRAVITY, VehicleBuilder, assemble_vehicle
from .wheel_rail import WheelRailElement
from .wheelset import add_flexible_wheelset, add_rigid_wheelset, flexible_wheelset_model
from .wheelset_fe import WheelsetGeometry


@dataclass
class SimulationSystem:
    system_container: object
    mbs: object
    vehicle: object
    element: WheelRailElement
    table: object


def track_frame(layout, s: float):
    """Origin (3,) and rotation (3, 3) (columns forward, left, up) of the canted track at arc length s."""
    x, y = layout.position(s)
    th = float(layout.heading(s))
    cant = float(layout.cant_angle(s)) * (-1.0 if layout.left else 1.0)
    rz = np.array([[math.cos(th), -math.sin(th), 0.0], [math.sin(th), math.cos(th), 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(cant), -math.sin(cant)], [0.0, math.sin(cant), math.cos(cant)]])
    return np.array([float(x), float(y), 0.0]), rz @ rx


def build_system(vehicle_module, layout, speed: float, s0: float, friction: float, parameters=None,
                 track_parameters=None, setup: TrackSetup | None = None, n_modes: int = 7, maxh: float = 0.05,
                 flexible=None) -> SimulationSystem:
    """Vehicle of ``vehicle_module`` on ``layout`` at ``s0`` (m, vehicle centre) moving at ``speed`` (m/s)."""
    import exudyn as exu

    params = dict(vehicle_module.PARAMETERS, **(parameters or {}))
    if flexible is not None:
        params["flexible_leading_bogie"] = bool(flexible)
    builder = VehicleBuilder()
    vehicle_module.build(builder, params)
    setup = setup or TrackSetup()
    geo = ContactGeometry(setup)
    table = geo.table(np.round(np.arange(-150, 151) * 1e-4, 10))
    z_axle = geo.solve(0.0).vertical
    r0 = setup.nominal_radius
    geometry = WheelsetGeometry()
    modes = None
    if any(w[2] for w in builder.wheelsets):
        modes, geometry = flexible_wheelset_model(n_modes, maxh, geometry)
    mass = modes.mass if modes is not None else 790.0
    inertia = modes.inertia if modes is not None else (390.0, 50.0, 390.0)

    def placement(x):
        origin, rot = track_frame(layout, s0 + x)
        return origin, rot

    def turning(x):
        """Angular velocity of a body following the track at x: speed times curvature about the vertical."""
        return np.array([0.0, 0.0, speed * float(layout.curvature(s0 + x))])

    def rigid(mbs, x):
        origin, rot = placement(x)
        return add_rigid_wheelset(mbs, mass, inertia, geometry, origin + rot[:, 2] * z_axle,
                                  velocity=tuple(speed * rot[:, 0]),
                                  angular_velocity=tuple(rot[:, 1] * speed / r0 + turning(x)),
                                  rotation=rot, gravity=(0.0, 0.0, -GRAVITY))

    def flex(mbs, x):
        origin, rot = placement(x)
        return add_flexible_wheelset(mbs, modes, geometry, origin + rot[:, 2] * z_axle,
                                     velocity=tuple(speed * rot[:, 0]),
                                     angular_velocity=tuple(rot[:, 1] * speed / r0 + turning(x)),
                                     rotation=rot, gravity=(0.0, 0.0, -GRAVITY))

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    vehicle = assemble_vehicle(mbs, builder, placement, speed, mass, inertia, rigid, flex, turning)
    element = WheelRailElement(mbs, vehicle.wheelsets, table, speed, friction, track_parameters=track_parameters,
                               layout=layout)
    element.arc[:] = [s0 + w[1] for w in builder.wheelsets]
    element._arc_ready = True
    return SimulationSystem(sc, mbs, vehicle, element, table)


def solve_explicit(mbs, end_time: float, step: float, sensor_period: float | None = None,
                   start_time: float = 0.0) -> None:
    """Integrate an assembled system with RK44 (the wheel-rail loads need an explicit method) from
    ``start_time`` to ``end_time`` (s) in steps of ``step``."""
    import exudyn as exu

    # Exudyn's solver starts from the initial configuration: make it the current state, so a second call on
    # the same system continues where the first ended instead of restarting from t = 0's state
    data = mbs.systemData
    data.SetSystemState(data.GetSystemState(configuration=exu.ConfigurationType.Current),
                        configuration=exu.ConfigurationType.Initial)
    sim = exu.SimulationSettings()
    sim.timeIntegration.numberOfSteps = int(round((end_time - start_time) / step))
    sim.timeIntegration.startTime = start_time
    sim.timeIntegration.endTime = end_time
    sim.timeIntegration.verboseMode = 0
    sim.solution.file.write = False
    if sensor_period is not None:
        sim.solution.sensors.writePeriod = sensor_period
    # Exudyn prints a note on memory allocations by Python user functions to stdout; keep stdout for results
    previous = exu.config.printToConsole
    exu.config.printToConsole = False
    try:
        exu.SolveDynamic(mbs, sim, solverType=exu.DynamicSolverType.RK44)
    finally:
        exu.config.printToConsole = previous


STATE_VERSION = 1


def save_state(system: SimulationSystem, time: float, path) -> None:
    """Write the system state at ``time`` (s) for a continuation run: Exudyn's coordinates and velocities, the
    wheelsets' arc lengths on the track and a fingerprint of the model, atomically (temporary file + rename)."""
    import os
    import tempfile
    from pathlib import Path

    state = system.mbs.systemData.GetSystemState()
    arrays = {f"state_{k}": np.asarray(v, dtype=float) for k, v in enumerate(state)}
    sizes = np.array([len(v) for v in state])
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp.npz", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, version=STATE_VERSION, time=float(time), arc=system.element.arc, sizes=sizes,
                     n_wheels=len(system.element.markers), **arrays)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def load_state(system: SimulationSystem, path) -> float:
    """Restore a state written by :func:`save_state` into an assembled ``system``; returns its time (s).
    Refuses a state of a different model (coordinate counts or wheel count differ)."""
    from contact.errors import InputError

    try:
        with np.load(path) as z:
            if int(z["version"]) != STATE_VERSION:
                raise InputError(f"{path}: state file version {int(z['version'])}, expected {STATE_VERSION}")
            sizes = z["sizes"]
            state = [z[f"state_{k}"] for k in range(sizes.size)]
            time, arc, n_wheels = float(z["time"]), z["arc"], int(z["n_wheels"])
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(f"cannot read state file {path}: {exc}") from None
    current = system.mbs.systemData.GetSystemState()
    if [len(v) for v in current] != list(sizes) or n_wheels != len(system.element.markers):
        raise InputError(f"{path}: the state belongs to a different model (coordinate counts differ)")
    import exudyn as exu

    # the solver starts from the initial configuration
    system.mbs.systemData.SetSystemState([list(v) for v in state], configuration=exu.ConfigurationType.Initial)
    system.mbs.systemData.SetSystemState([list(v) for v in state], configuration=exu.ConfigurationType.Current)
    system.element.arc[:] = arc
    system.element._arc_ready = True
    system.element._key = None
    return time
