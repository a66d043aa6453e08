"""Assemble a vehicle on the track in Exudyn: wheelsets, moving track, wheel-rail contact, vehicle.

``build_system`` places the vehicle described by a vehicle module (see :mod:`models.vehicle`) on a track
layout (duck-typed like ``corrsim.study.track.TrackLayout``: position, heading, cant_angle) at arc length ``s0``,
creates rigid or flexible wheelsets, their moving tracks and the wheel-rail element, and returns the pieces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from contact.errors import InputError
from contact.geometry import ContactGeometry, TrackSetup

from .vehicle import GRAVITY, VehicleBuilder, assemble_vehicle
from .wheel_rail import WheelRailElement
from .wheelset import add_flexible_wheelset, add_rigid_wheelset, flexible_wheelset_model
from .wheelset_fe import WheelsetGeometry, axle_box_rings
from .errors import DynamicsError


@dataclass
class SimulationSystem:
    system_container: object
    mbs: object
    vehicle: object
    element: WheelRailElement
    setups: list         # the wheel-rail geometry of each wheelset
    hold: object = None  # models.speed_hold.SpeedHold: the car body held at the speed along the track
    start: float = 0.0   # m, where the vehicle centre was built (the nodes' reference positions)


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
                 flexible=None, setups=None, material=None, flexible_wheelsets=None,
                 modal_wheels: bool = True, fold_hold: bool = True) -> SimulationSystem:
    """Vehicle of ``vehicle_module`` on ``layout`` at ``s0`` (m, vehicle centre) moving at ``speed`` (m/s), its
    car body held at that speed along the track (:mod:`models.speed_hold`: arc length s0 + x + speed t).

    ``parameters``: the vehicle's parameters (default its PARAMETERS; a dict here replaces individual keys).
    Wheel-rail geometry: ``setups`` one :class:`contact.geometry.TrackSetup` per wheelset, or ``setup`` (default
    :class:`contact.geometry.TrackSetup`) for all. ``material``: (shear modulus Pa, Poisson's
    ratio) of the contact. ``flexible_wheelsets``: per wheelset True (FFRF body) / False (rigid), default the
    model's choice; ``flexible=False`` makes all rigid (``True``/None keep the model's choice). Rigid wheelsets
    take the mass and inertia of the FE wheelset (the same design), unless the parameters give
    ``wheelset_mass`` (kg) and ``wheelset_inertia`` (Ixx, Iyy, Izz kg m^2). ``modal_wheels``: see
    :class:`models.wheel_rail.WheelRailElement`."""
    import exudyn as exu

    params = dict(vehicle_module.PARAMETERS, **(parameters or {}))
    if flexible is not None and "flexible_leading_bogie" in params:
        params["flexible_leading_bogie"] = bool(flexible) and bool(params["flexible_leading_bogie"])
    builder = VehicleBuilder()
    if setups is not None:
        builder.wheel_radius = float(setups[0].nominal_radius)
    elif setup is not None:
        builder.wheel_radius = float(setup.nominal_radius)
    vehicle_module.build(builder, params)
    n_wheelsets = len(builder.wheelsets)
    if flexible_wheelsets is not None:
        if len(flexible_wheelsets) != n_wheelsets:
            raise InputError(f"flexible_wheelsets has {len(flexible_wheelsets)} entries for {n_wheelsets} wheelsets")
        builder.wheelsets = [(name, x, bool(f)) for (name, x, _), f in zip(builder.wheelsets, flexible_wheelsets)]
    if flexible is False:
        builder.wheelsets = [(name, x, False) for name, x, _ in builder.wheelsets]
    if setups is None:
        setups = [setup or TrackSetup()] * n_wheelsets
    if len(setups) != n_wheelsets:
        raise InputError(f"{len(setups)} wheel-rail setups for {n_wheelsets} wheelsets")
    r0 = setups[0].nominal_radius
    geometry = WheelsetGeometry(axle_box_mass=float(params.get("axle_box_mass", 0.0)))
    modes = None
    explicit = "wheelset_mass" in params and "wheelset_inertia" in params
    if any(w[2] for w in builder.wheelsets) or not explicit:
        modes, geometry = flexible_wheelset_model(n_modes, maxh, geometry)
    if explicit:
        mass, inertia = float(params["wheelset_mass"]), tuple(map(float, params["wheelset_inertia"]))
        for y, r, m in axle_box_rings(geometry):     # the FE model's lumped rings, about the centre
            mass += m
            inertia = (inertia[0] + m * (y ** 2 + r ** 2 / 2), inertia[1] + m * r ** 2,
                       inertia[2] + m * (y ** 2 + r ** 2 / 2))
    else:
        mass, inertia = modes.mass, modes.inertia

    def placement(x):
        origin, rot = track_frame(layout, s0 + x)
        return origin, rot

    def turning(x):
        """Angular velocity of a body following the track at x: speed times curvature about the vertical."""
        return np.array([0.0, 0.0, speed * float(layout.curvature(s0 + x))])

    # axle height of each wheelset's rigid contact at zero shift (its own wheel on the rails)
    solved = {}
    for st in setups:
        if id(st) not in solved:
            solved[id(st)] = float(ContactGeometry(st).solve(0.0).vertical)
    heights = [solved[id(st)] for st in setups]
    index = {name: k for k, (name, _, _) in enumerate(builder.wheelsets)}

    def centre(x, name):
        origin, rot = placement(x)
        return origin + rot[:, 2] * heights[index[name]], rot

    def rigid(mbs, x, name):
        position, rot = centre(x, name)
        return add_rigid_wheelset(mbs, mass, inertia, geometry, position,
                                  velocity=tuple(speed * rot[:, 0]),
                                  angular_velocity=tuple(rot[:, 1] * speed / r0 + turning(x)),
                                  rotation=rot, gravity=(0.0, 0.0, -GRAVITY))

    def flex(mbs, x, name):
        position, rot = centre(x, name)
        return add_flexible_wheelset(mbs, modes, geometry, position,
                                     velocity=tuple(speed * rot[:, 0]),
                                     angular_velocity=tuple(rot[:, 1] * speed / r0 + turning(x)),
                                     rotation=rot, gravity=(0.0, 0.0, -GRAVITY))

    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    vehicle = assemble_vehicle(mbs, builder, placement, speed, mass, inertia, rigid, flex, turning,
                               compiled_springs=modal_wheels)
    element_kwargs = {}
    if material is not None:
        element_kwargs = {"shear_modulus": float(material[0]), "poisson_ratio": float(material[1])}
    hold = None
    held = builder.held() if layout is not None else None
    if held is not None:
        from .speed_hold import SpeedHold

        # its force goes with the contact forces through the element's one load object (fold_hold False: through
        # an object of its own, the same motion at one Python call more per stage)
        hold = SpeedHold(mbs, vehicle.bodies[held.name][0], held.mass, layout, speed, s0 + held.position[0],
                         body_offset=held.position[0], own_object=not fold_hold)
    element = WheelRailElement(mbs, vehicle.wheelsets, setups, speed, friction, track_parameters=track_parameters,
                               layout=layout, modal_wheels=modal_wheels, hold=hold if fold_hold else None,
                               **element_kwargs)
    element.start_on_track([s0 + w[1] for w in builder.wheelsets])
    return SimulationSystem(sc, mbs, vehicle, element, setups, hold, float(s0))


def dynamics_failure(mbs, element, exc: BaseException, centre_offset: float = 0.0) -> DynamicsError:
    """The :class:`DynamicsError` for an integration that raised ``exc``: the wheel-rail element's own account
    (a derailment, a wheel off its rail, a non-finite state: wheelset, time and position) where it has one, else
    the exception's first line with the time reached and the car's position (its wheelsets' mean arc less
    ``centre_offset``, m)."""
    cause = getattr(element, "failure", None)
    if cause is None:
        first = str(exc).splitlines()[0] if str(exc) else repr(exc)
        cause = f"{first} (near t = {mbs.systemData.GetTime():.4f} s, car at " \
                f"{float(np.mean(element.arc)) - centre_offset:.3f} m)"
    return DynamicsError(f"the dynamics failed: {cause}")


# Exudyn's name of each explicit integrator a study may use (corrsim.study.schema.DynamicsConfig)
EXUDYN_INTEGRATORS = {"verlet": "VelocityVerlet", "rk44": "RK44"}


def solve_explicit(mbs, end_time: float, step: float, sensor_period: float | None = None,
                   start_time: float = 0.0, integrator: str = "rk44") -> None:
    """Integrate an assembled system with an explicit method (the wheel-rail loads are user functions of the
    state, which an implicit method would differentiate numerically) from ``start_time`` to ``end_time`` (s) in
    steps of ``step``: ``integrator`` "rk44" (classical Runge-Kutta) or "verlet" (Exudyn's velocity Verlet)."""
    import exudyn as exu

    if integrator not in EXUDYN_INTEGRATORS:
        raise ValueError(f"unknown integrator {integrator!r}")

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
    # Exudyn's default evaluates the right-hand side once more after each step only to report end-of-step
    # accelerations (5 evaluations per RK44 step instead of 4; after a Verlet step Exudyn's part of one again,
    # 18 % of the step); nothing here reads accelerations, and positions and velocities are bit for bit the same
    # without it (for both: Verlet carries its own accelerations from step to step)
    sim.timeIntegration.explicit.computeEndOfStepAccelerations = False
    sim.solution.file.write = False
    if sensor_period is not None:
        sim.solution.sensors.writePeriod = sensor_period
    # Exudyn prints a note on memory allocations by Python user functions to stdout; keep stdout for results
    previous = exu.config.printToConsole
    exu.config.printToConsole = False
    try:
        exu.SolveDynamic(mbs, sim, solverType=getattr(exu.DynamicSolverType, EXUDYN_INTEGRATORS[integrator]))
    finally:
        exu.config.printToConsole = previous


# 3: the car body held at the study speed (a version-2 state is that of a coasting car, behind its schedule);
# 4: each rail of the moving track rolls on its pad (nine track coordinates per wheelset, not seven)
STATE_VERSION = 4


def coordinate_layout(system: SimulationSystem) -> list:
    """The system's coordinate layout: per node, its type and number of reference coordinates, in order."""
    mbs = system.mbs
    out = []
    for i in range(mbs.systemData.NumberOfNodes()):
        node = mbs.GetNode(i)
        out.append(f"{node['nodeType']}:{len(node.get('referenceCoordinates', []))}")
    return out


def save_state(system: SimulationSystem, time: float, path, fingerprint: dict | None = None) -> None:
    """Write the system state at ``time`` (s) for a continuation run: Exudyn's coordinates and velocities, the
    wheelsets' arc lengths on the track and a fingerprint (the caller's: model identity and a hash of its
    parameters; and the coordinate layout), atomically (temporary file + rename)."""
    import json

    from contact.files import atomic_write_npz

    state = system.mbs.systemData.GetSystemState()
    arrays = {f"state_{k}": np.asarray(v, dtype=float) for k, v in enumerate(state)}
    sizes = np.array([len(v) for v in state])
    stamp = dict(fingerprint or {}, layout=coordinate_layout(system))
    hold = system.hold
    # the held schedule (origin m, speed m/s): a continuation must hold the car on the same one
    schedule = np.array([np.nan, np.nan] if hold is None else [hold.origin, hold.speed])
    atomic_write_npz(path, version=STATE_VERSION, time=float(time), arc=system.element.arc, sizes=sizes,
                     n_wheels=len(system.element.markers), fingerprint=np.array(json.dumps(stamp, sort_keys=True)),
                     hold=schedule, start=float(system.start), **arrays)


def load_state(system: SimulationSystem, path, fingerprint: dict | None = None) -> float:
    """Restore a state written by :func:`save_state` into an assembled ``system``; returns its time (s).
    Refuses a damaged file, a state of another coordinate layout, and, given ``fingerprint``, one saved with
    another model or other model parameters."""
    import json

    from contact.errors import InputError
    from contact.files import check_input_file

    check_input_file(path, "restart state", "array")
    try:
        with np.load(path, allow_pickle=False) as z:
            version = int(z["version"])
            if version != STATE_VERSION:
                raise InputError(f"{path}: state file version {version}, expected {STATE_VERSION} (made by "
                                 "another corrsim version: run it again)")
            sizes = z["sizes"]
            state = [np.asarray(z[f"state_{k}"], dtype=float) for k in range(sizes.size)]
            time, arc, n_wheels = float(z["time"]), np.asarray(z["arc"], dtype=float), int(z["n_wheels"])
            stamp = json.loads(str(z["fingerprint"]))
            schedule = np.asarray(z["hold"], dtype=float)
            start = float(z["start"])
        if not (isinstance(stamp, dict) and sizes.ndim == 1 and schedule.shape == (2,)
                and all(v.shape == (int(n),) for v, n in zip(state, sizes))):
            raise ValueError("inconsistent arrays")
    except InputError:
        raise
    except Exception as exc:         # truncated zip, missing or object arrays, bad JSON: all the same to the user
        raise InputError(f"cannot read state file {path}: {type(exc).__name__}: {exc}") from None
    current = system.mbs.systemData.GetSystemState()
    if [len(v) for v in current] != list(sizes) or n_wheels != len(system.element.markers) \
            or arc.shape != np.shape(system.element.arc) or stamp.get("layout") != coordinate_layout(system):
        raise InputError(f"{path}: the state belongs to a different model (its coordinate layout differs)")
    for key in sorted(fingerprint or {}):
        if stamp.get(key) != fingerprint[key]:
            raise InputError(f"{path}: the state was saved with another {key.replace('_', ' ')} "
                             f"({stamp.get(key)!r:.60}, this run: {fingerprint[key]!r:.60})")
    if not (np.isfinite(time) and all(np.all(np.isfinite(v)) for v in state) and np.all(np.isfinite(arc))):
        raise InputError(f"{path}: the state holds non-finite values")
    if abs(start - system.start) > 1e-9:
        # the coordinates are displacements from the build's reference positions: another build start would
        # put every body that far along the track
        raise InputError(f"{path}: the state belongs to a run built at {start:g} m, this one starts at "
                         f"{system.start:g} m: give the same start (--from {start:g})")
    hold = system.hold
    if (hold is None) != bool(np.all(np.isnan(schedule))) or (hold is not None and not np.all(np.isfinite(schedule))):
        raise InputError(f"{path}: the state was saved " + ("without" if hold is not None else "with")
                         + " the car held at its speed along a track")
    if hold is not None and abs(schedule[1] - hold.speed) > 1e-9 * hold.speed:
        raise InputError(f"{path}: the state was saved at {schedule[1] * 3.6:g} km/h, this run holds "
                         f"{hold.speed * 3.6:g} km/h")
    # the schedule follows from the build (its start and the held body's place): the same start gives the same
    # schedule, unless the file was edited
    if hold is not None and abs(schedule[0] - hold.origin) > 1e-9:
        raise InputError(f"{path}: the state's held schedule begins at {schedule[0]:g} m, this run's at "
                         f"{hold.origin:g} m: the state is damaged")
    import exudyn as exu

    # the solver starts from the initial configuration
    system.mbs.systemData.SetSystemState([list(v) for v in state], configuration=exu.ConfigurationType.Initial)
    system.mbs.systemData.SetSystemState([list(v) for v in state], configuration=exu.ConfigurationType.Current)
    system.element.start_on_track(arc)
    return time
