"""Wheel-rail force element in Exudyn: a free wheelset with conical wheels follows Klingel's kinematic
oscillation, and the wheel loads balance the axle load."""

import math

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")
import exudyn.itemInterface as eii  # noqa: E402

from contact import InputError, Profile, TrackSetup  # noqa: E402
from contact.geometry import ContactGeometry  # noqa: E402
from models.runner import solve_explicit  # noqa: E402
from models.wheel_rail import CONTACT_FIELDS, WheelRailElement  # noqa: E402
from models.wheelset import add_rigid_wheelset  # noqa: E402
from models.wheelset_fe import WheelsetGeometry  # noqa: E402

R0, CONE, HEAD = 0.45, 0.05, 0.010


@pytest.fixture(scope="module")
def cone_track():
    s = np.linspace(-0.06, 0.06, 241)
    u = np.linspace(-0.95, 0.95, 401) * HEAD
    setup = TrackSetup(wheel=Profile(s, -CONE * s, "wheel", "cone"),
                       rail=Profile(u, np.sqrt(HEAD**2 - u**2) - HEAD, "rail", "round"),
                       inclination=0.0, gauge_depth=0.005, nominal_radius=R0)
    geo = ContactGeometry(setup)
    return geo, geo.setup


def run_free_wheelset(geo, table, speed, y0, t_end, load=50e3, step=2e-4, surface=None):
    centred = geo.solve(0.0)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_rigid_wheelset(mbs, 800.0, (400.0, 50.0, 400.0), WheelsetGeometry(), [0.0, y0, centred.vertical],
                            velocity=(speed, 0.0, 0.0), angular_velocity=(0.0, speed / R0, 0.0))
    element = WheelRailElement(mbs, [ws], table, speed, 0.3)
    if surface is not None:
        element.set_rail_surface(*surface)
    centre = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=ws.node))
    mbs.AddLoad(eii.LoadForceVector(markerNumber=centre, loadVector=[0.0, 0.0, -2 * load]))
    sensor = mbs.AddSensor(eii.SensorNode(nodeNumber=ws.node, outputVariableType=exu.OutputVariableType.Position,
                                          storeInternal=True, writeToFile=False))
    mbs.Assemble()
    solve_explicit(mbs, t_end, step, sensor_period=step)
    return mbs.GetSensorStoredData(sensor), element


def test_klingel_kinematic_oscillation(cone_track):
    geo, table = cone_track
    centred = geo.solve(0.0)
    half_distance = centred.right[0].track_lateral
    depth = centred.vertical - centred.right[0].track_vertical
    conicity = CONE / (1.0 - CONE * depth / half_distance)   # roll effect, see test_geometry
    radius = centred.right[0].rolling_radius
    wavelength = 2 * math.pi * math.sqrt(radius * half_distance / conicity)   # Klingel
    data, element = run_free_wheelset(geo, table, 10.0, 0.002, 1.8)
    x, y = data[:, 1], data[:, 2]
    crossings = x[np.flatnonzero(np.diff(np.sign(y)) != 0)]
    assert crossings[0] == pytest.approx(wavelength / 4, rel=0.03)
    assert crossings[1] - crossings[0] == pytest.approx(wavelength / 2, rel=0.03)
    # nearly neutral over one wavelength at this low speed
    assert 0.0015 < np.max(np.abs(y[x > crossings[0]])) < 0.0025
    # the wheel loads carry the axle load
    normal = element.contact[:, :, 0].sum()
    assert normal == pytest.approx(100e3, rel=0.05)


def test_derailment_is_reported(cone_track):
    geo, table = cone_track
    with pytest.raises(Exception, match="derailed at t ="):
        run_free_wheelset(geo, table, 10.0, 0.045, 0.01)


def test_lost_contact_is_reported(cone_track):
    """A wheelset pulled off the rails (upward load twice its weight) is stopped with the cause and time."""
    geo, table = cone_track
    with pytest.raises(Exception, match="lost rail contact for more than 0.05 s"):
        run_free_wheelset(geo, table, 10.0, 0.0, 0.3, load=-50e3)


def test_non_finite_state_is_reported(cone_track):
    geo, table = cone_track
    centred = geo.solve(0.0)
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_rigid_wheelset(mbs, 800.0, (400.0, 50.0, 400.0), WheelsetGeometry(), [0.0, 0.0, centred.vertical])
    element = WheelRailElement(mbs, [ws], table, 10.0, 0.3)
    mbs.Assemble()
    q = np.asarray(mbs.systemData.GetODE2Coordinates())
    q[1] = np.nan
    mbs.systemData.SetODE2Coordinates(list(q))
    from models.errors import DynamicsError

    # the dynamics' failure, not the user's input (exit 1, not 2)
    with pytest.raises(DynamicsError, match="non-finite state"):
        element.evaluate(0.0)
    assert "wheel 0 (wheelset 1)" in element.failure


def test_rigid_wheels_states_equal_exudyns_wheel_markers(cone_track):
    """A rigid wheelset's wheel states computed from its Lie-group node (the compiled path of the modal wheels
    with no modes) equal Exudyn's marker outputs at a turned, shifted, spinning state; no marker is read."""
    geo, table = cone_track
    ovt = exu.OutputVariableType
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_rigid_wheelset(mbs, 800.0, (400.0, 50.0, 400.0), WheelsetGeometry(), [0.3, 0.002, 0.45],
                            velocity=(8.0, 0.1, 0.0), angular_velocity=(0.3, 8.0 / R0, -0.2),
                            rotation=[[math.cos(0.2), -math.sin(0.2), 0.0], [math.sin(0.2), math.cos(0.2), 0.0],
                                      [0.0, 0.0, 1.0]])
    element = WheelRailElement(mbs, [ws], table, 8.0, 0.3)
    mbs.Assemble()
    assert element._marker_rows == [] and element._rigid["rows"].tolist() == [0, 1]
    data = mbs.systemData
    rng = np.random.default_rng(4)
    q = np.asarray(data.GetODE2Coordinates()) + rng.normal(0.0, 1e-2, len(data.GetODE2Coordinates()))
    q_t = np.asarray(data.GetODE2Coordinates_t()) + rng.normal(0.0, 1.0, q.size)
    data.SetODE2Coordinates(q)
    data.SetODE2Coordinates_t(q_t)
    pos, vel, om, axle = element._states(q, q_t)
    for k, marker in enumerate(ws.wheel_markers):
        np.testing.assert_allclose(pos[k], mbs.GetMarkerOutput(marker, ovt.Position), rtol=0, atol=1e-12)
        np.testing.assert_allclose(vel[k], mbs.GetMarkerOutput(marker, ovt.Velocity), rtol=0, atol=1e-12)
        np.testing.assert_allclose(om[k], mbs.GetMarkerOutput(marker, ovt.AngularVelocity), rtol=0, atol=1e-12)
        rot = np.asarray(mbs.GetMarkerOutput(marker, ovt.RotationMatrix)).reshape(3, 3)
        np.testing.assert_allclose(axle[k], rot[:, 1], rtol=0, atol=1e-12)


def test_bad_element_input(cone_track):
    geo, table = cone_track
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    with pytest.raises(InputError):
        WheelRailElement(mbs, [], table, -1.0, 0.3)


def test_flexible_wheelset_on_s1002_50e3_carries_its_load():
    pytest.importorskip("ngsolve")
    from models.wheelset import add_flexible_wheelset, flexible_wheelset_model

    geo = ContactGeometry(TrackSetup())
    table = geo.setup
    modes, geom = flexible_wheelset_model(n_modes=7, maxh=0.07)
    speed = 30 / 3.6
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_flexible_wheelset(mbs, modes, geom, [0.0, 0.0, geo.solve(0.0).vertical], velocity=(speed, 0, 0),
                               angular_velocity=(0.0, speed / 0.4125, 0.0))
    element = WheelRailElement(mbs, [ws], table, speed, 0.6)
    for marker in ws.axlebox_markers:
        mbs.AddLoad(eii.LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, -50e3]))
    history = []

    def record(mbs, t):
        history.append(element.contact[:, :, 0].sum(axis=1).copy())
        return True

    mbs.SetPreStepUserFunction(record)
    mbs.Assemble()
    solve_explicit(mbs, 0.05, 0.05 / 500)
    # the wheelset still rings after being set down on the rails: compare the mean wheel load
    normal = np.mean(history[len(history) // 5:], axis=0)
    np.testing.assert_allclose(normal, 50e3, rtol=0.05)


def _flexible_wheelset_on_rails(modal_wheels, rotation=None):
    from models.wheelset import add_flexible_wheelset, flexible_wheelset_model

    geo = ContactGeometry(TrackSetup())
    modes, geom = flexible_wheelset_model(n_modes=7, maxh=0.07)
    speed = 30 / 3.6
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_flexible_wheelset(mbs, modes, geom, [0.0, 0.0, geo.solve(0.0).vertical], velocity=(speed, 0, 0),
                               angular_velocity=(0.0, speed / 0.4125, 0.0), rotation=rotation)
    element = WheelRailElement(mbs, [ws], geo.setup, speed, 0.6, modal_wheels=modal_wheels)
    for marker in ws.axlebox_markers:
        mbs.AddLoad(eii.LoadForceVector(markerNumber=marker, loadVector=[1e3, 2e3, -50e3]))
    mbs.Assemble()
    return sc, mbs, ws, element


def test_modal_wheels_equal_exudyns_wheel_markers_and_loads():
    """The flexible wheels' states computed from the body's coordinates (models.modal_wheels) equal Exudyn's
    marker outputs at a deformed, moving state, and a wheelset set down on the rails moves as with Exudyn's
    marker loads (the same generalized forces)."""
    pytest.importorskip("ngsolve")
    ovt = exu.OutputVariableType
    sc, mbs, ws, element = _flexible_wheelset_on_rails(True)
    assert mbs.systemData.NumberOfLoads() == 2                  # the axle boxes' only: the wheels act via the body
    data = mbs.systemData
    rng = np.random.default_rng(1)
    q = np.asarray(data.GetODE2Coordinates()) + rng.normal(0.0, 1e-5, data.GetODE2Coordinates().__len__())
    q_t = np.asarray(data.GetODE2Coordinates_t()) + rng.normal(0.0, 1e-2, q.size)
    data.SetODE2Coordinates(q)
    data.SetODE2Coordinates_t(q_t)
    pos, vel, om, axle = element._states(q, q_t)
    spin = 30 / 3.6 / 0.4125                                    # rad/s, the wheels' rolling
    for k, marker in enumerate(ws.wheel_markers):
        np.testing.assert_allclose(pos[k], mbs.GetMarkerOutput(marker, ovt.Position), rtol=0, atol=1e-12)
        np.testing.assert_allclose(vel[k], mbs.GetMarkerOutput(marker, ovt.Velocity), rtol=0, atol=1e-12)
        rot = np.asarray(mbs.GetMarkerOutput(marker, ovt.RotationMatrix)).reshape(3, 3)
        np.testing.assert_allclose(axle[k], rot[:, 1], rtol=0, atol=1e-12)
        # Exudyn turns the frame's angular velocity with the marker's own small rotation (~1e-5 rad here)
        np.testing.assert_allclose(om[k], mbs.GetMarkerOutput(marker, ovt.AngularVelocity), rtol=0,
                                   atol=1e-4 * spin)
    histories = []
    for modal in (True, False):
        sc, mbs, ws, element = _flexible_wheelset_on_rails(modal)
        history = []
        mbs.SetPreStepUserFunction(lambda mbs, t: history.append(element.contact[:, :, 0].sum(axis=1).copy()) or True)
        solve_explicit(mbs, 0.03, 1e-4)
        histories.append(np.array(history[1:]))
    np.testing.assert_allclose(histories[0], histories[1], rtol=0, atol=1e-4 * 50e3)


def test_modal_wheels_apply_the_generalized_forces_of_exudyns_marker_loads():
    """At a deformed, shifted, turned and creeping state of a wheelset with a turned reference frame, the system's
    right-hand side (all generalized forces) with the contact loads applied through the body's force user function
    equals the one with Exudyn's force and torque loads on the wheel markers."""
    pytest.importorskip("ngsolve")
    turn = 1.0                                                   # rad about the axle: the reference frame
    rotation = np.array([[math.cos(turn), 0.0, math.sin(turn)], [0.0, 1.0, 0.0],
                         [-math.sin(turn), 0.0, math.cos(turn)]])
    rhs = {}
    for modal in (True, False):
        sc, mbs, ws, element = _flexible_wheelset_on_rails(modal, rotation)
        data = mbs.systemData
        q = np.asarray(data.GetODE2Coordinates())
        q_t = np.asarray(data.GetODE2Coordinates_t())
        rng = np.random.default_rng(5)
        # 4 mm to the left, 2 mrad roll, 4 mrad yaw, deformed; moving sideways, spinning too fast (creep)
        q = q + np.concatenate([[0.0, 0.004, -1e-4, 0.002, 0.3, 0.004], rng.normal(0.0, 3e-5, q.size - 6)])
        q_t = q_t + np.concatenate([[0.1, 0.05, 0.0, 0.02, 0.2, 0.05], rng.normal(0.0, 1e-3, q.size - 6)])
        sim = exu.SimulationSettings()
        sim.timeIntegration.solverType = exu.DynamicSolverType.RK44
        sim.solution.file.write = False                          # no solution/ folder in the working directory
        solver = exu.MainSolverExplicit()
        solver.InitializeSolver(mbs, sim)
        data.SetODE2Coordinates(q)
        data.SetODE2Coordinates_t(q_t)
        element.invalidate()
        solver.ComputeODE2RHS(mbs)
        rhs[modal] = np.asarray(solver.GetSystemResidual()).copy()
        assert np.abs(element.force).max() > 1e4 and np.abs(element.torque).max() > 1e3
    scale = np.abs(rhs[False]).max()
    np.testing.assert_allclose(rhs[True], rhs[False], rtol=0, atol=1e-6 * scale)


def test_wheelset_on_the_moving_track_deflects_it_statically():
    """The element's loads on the rails (forces and the roll moment of the vertical load off the rail's axis)
    and the rails' displacements it reads back are the track model's statics, K u = F, in every rail
    coordinate: vertical, lateral and roll."""
    from models.track_exudyn import RAIL_DOFS, track_matrices
    from models.track_model import COORDINATES, TrackParameters

    geo = ContactGeometry(TrackSetup())
    table = geo.setup
    params = TrackParameters()
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_rigid_wheelset(mbs, 800.0, (400.0, 50.0, 400.0), WheelsetGeometry(), [0.0, 0.0, geo.solve(0.0).vertical],
                            velocity=(8.0, 0.0, 0.0), angular_velocity=(0.0, 8.0 / 0.4125, 0.0))
    element = WheelRailElement(mbs, [ws], table, 8.0, 0.6, track_parameters=params)
    centre = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=ws.node))
    mbs.AddLoad(eii.LoadForceVector(markerNumber=centre, loadVector=[0.0, 0.0, -100e3]))
    history = []
    mbs.SetPreStepUserFunction(lambda mbs, t: history.append(
        (element.force_track.copy(), element.rail_moment.copy(), element.rail.copy())) or True)
    mbs.Assemble()
    # 5e-5 s: the rail head's creep-damped lateral motion bounds RK44's step (corrsim.study.schema.StudyConfig)
    solve_explicit(mbs, 0.3, 5e-5)
    force, moment, rail = (np.mean([h[i] for h in history[-1000:]], axis=0) for i in range(3))
    np.testing.assert_allclose(force[:, 2].sum(), 100e3, rtol=0.03)
    # a conical wheel's load leans inwards and sits off the rail's axis: both roll the rail
    assert np.all(np.abs(moment) > 50.0)
    _, _, K = track_matrices(params)
    f = np.zeros(len(COORDINATES))
    for side in range(2):
        z, y, roll = RAIL_DOFS[side]
        f[z], f[y], f[roll] = -force[side, 2], -force[side, 1], moment[side]
    u = np.linalg.solve(K, f)
    for side in range(2):
        z, y, roll = RAIL_DOFS[side]
        np.testing.assert_allclose(rail[side][1:], [u[z], u[roll]], rtol=0.03)
        assert rail[side][0] == pytest.approx(u[y], rel=0.03, abs=2e-8)


def _loaded_wheelset_on_moving_track(integrator, step, axle_load, speed, t_end=0.3):
    """A rigid wheelset carrying ``axle_load`` (N) rolling at ``speed`` (m/s) on the straight moving track,
    integrated with ``integrator`` in steps of ``step`` (s): the largest lateral creepage (-), the mean rail
    displacements (m, (2, 3)) and the mean vertical wheel forces (N) over the last 0.1 s."""
    from models.track_model import TrackParameters

    geo = ContactGeometry(TrackSetup())
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_rigid_wheelset(mbs, 800.0, (400.0, 50.0, 400.0), WheelsetGeometry(), [0.0, 0.0, geo.solve(0.0).vertical],
                            velocity=(speed, 0.0, 0.0), angular_velocity=(0.0, speed / 0.4125, 0.0))
    element = WheelRailElement(mbs, [ws], geo.setup, speed, 0.6, track_parameters=TrackParameters())
    centre = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=ws.node))
    mbs.AddLoad(eii.LoadForceVector(markerNumber=centre, loadVector=[0.0, 0.0, -axle_load]))
    eta = CONTACT_FIELDS.index("eta")
    history = []
    mbs.SetPreStepUserFunction(lambda mbs, t: history.append(
        (np.abs(element.contact[:, :, eta]).max(), element.rail.copy(), element.force_track[:, 2].copy())) or True)
    mbs.Assemble()
    solve_explicit(mbs, t_end, step, integrator=integrator)
    last = history[-int(round(0.1 / step)):]
    return (max(h[0] for h in last), np.mean([h[1] for h in last], axis=0), np.mean([h[2] for h in last], axis=0))


@pytest.mark.parametrize("integrator, step, axle_load, speed, steady", [
    ("verlet", 4e-5, 110e3, 8.0, True),       # the default at 30 km/h
    ("verlet", 4e-5, 130e3, 8.0, False),
    ("verlet", 5e-5, 100e3, 8.0, False),
    ("rk44", 6e-5, 100e3, 8.0, True),         # the default before 2026-12-24
    ("rk44", 6e-5, 120e3, 8.0, False),
    ("verlet", 2e-5, 100e3, 4.0, True),       # half the speed: the creep damping doubles, half the step
    ("verlet", 4e-5, 100e3, 4.0, False),
])
def test_each_integrator_is_steady_below_its_step(integrator, step, axle_load, speed, steady):
    """The stable steps of corrsim.study.schema.DynamicsConfig: the rail head's lateral motion under a wheel,
    damped by unsaturated lateral creep (f22 / V), is the stiffest real eigenvalue of the moving track. Below the
    integrator's bound a loaded wheelset on the straight track rolls steadily (lateral creepage below 1e-5: its
    steady value is 4e-7); above it the creepage goes into a limit cycle (1e-3 and more). The bound falls with
    the load and rises with the speed."""
    creepage, _, _ = _loaded_wheelset_on_moving_track(integrator, step, axle_load, speed)
    if steady:
        assert creepage < 1e-5
    else:
        assert creepage > 1e-4


def test_verlet_at_its_step_gives_the_statics_of_rk44_at_a_fine_step():
    """Velocity Verlet at the default step and RK44 at 2.5e-5 s (well below its bound) give the same steady
    rail displacements (to 1e-4 of the largest) and wheel loads (to 1e-4 relative): the first-order error of
    Verlet's velocity-dependent forces vanishes where the motion is steady."""
    _, rail_verlet, load_verlet = _loaded_wheelset_on_moving_track("verlet", 4e-5, 100e3, 8.0)
    _, rail_rk, load_rk = _loaded_wheelset_on_moving_track("rk44", 2.5e-5, 100e3, 8.0)
    np.testing.assert_allclose(rail_verlet, rail_rk, rtol=0, atol=1e-4 * np.abs(rail_rk).max())
    np.testing.assert_allclose(load_verlet, load_rk, rtol=1e-4)


def test_curved_track_frame_is_consistent():
    # the same wheelset state relative to the track gives the same forces, rotated, on a canted curve
    from corrsim.study.track import TrackLayout
    from exudyn.utilities import RigidBodyInertia

    geo = ContactGeometry(TrackSetup())
    table = geo.setup
    layout = TrackLayout()
    speed, r0, shift_left = 8.0, 0.4125, 0.002
    rel_vel = np.array([speed, 0.003, -0.001])
    rel_omega = np.array([0.01, speed / r0 * 1.0001, 0.02])

    def forces(s0):
        x0, y0 = layout.position(s0) if s0 is not None else (0.0, 0.0)
        th = float(layout.heading(s0)) if s0 is not None else 0.0
        cant = -float(layout.cant_angle(s0)) if s0 is not None else 0.0
        rz = np.array([[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]])
        rx = np.array([[1, 0, 0], [0, math.cos(cant), -math.sin(cant)], [0, math.sin(cant), math.cos(cant)]])
        rot = rz @ rx
        centre = np.array([float(x0), float(y0), 0.0]) + rot @ np.array([0.0, shift_left, geo.solve(0.0).vertical - 2e-5])
        sc = exu.SystemContainer()
        mbs = sc.AddSystem()
        res = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=800.0, inertiaTensor=np.diag([400.0, 50.0, 400.0])),
                                  referencePosition=list(centre), referenceRotationMatrix=rot,
                                  nodeType=exu.NodeType.RotationRotationVector, initialVelocity=list(rot @ rel_vel),
                                  initialAngularVelocity=list(rot @ rel_omega), gravity=[0, 0, 0], returnDict=True)
        from models.wheelset import WheelsetHandles

        markers = tuple(mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=res["bodyNumber"], localPosition=[0, s * 0.688, 0]))
                        for s in (1, -1))
        ws = WheelsetHandles("rigid", res["nodeNumber"], res["bodyNumber"], markers, markers, 800.0, (400, 50, 400))
        element = WheelRailElement(mbs, [ws], table, speed, 0.6, layout=layout if s0 is not None else None)
        if s0 is not None:
            element.start_on_track([s0])
        mbs.Assemble()
        element.evaluate(0.0)
        return rot, element.force.copy(), element.torque.copy(), element.contact.copy()

    _, f_tan, m_tan, c_tan = forces(None)
    for s0 in (120.0, 190.0):   # in the transition and in the circle
        rot, f_cur, m_cur, c_cur = forces(s0)
        assert c_tan[:, :, 0].sum() > 1e4
        arc = CONTACT_FIELDS.index("contact_x")       # the contact point's track arc length moves with s0
        same = [k for k in range(len(CONTACT_FIELDS)) if k != arc]
        np.testing.assert_allclose(c_cur[..., same], c_tan[..., same], rtol=1e-5, atol=1e-9)
        loaded = c_cur[..., CONTACT_FIELDS.index("normal_force")] > 0
        np.testing.assert_allclose(c_cur[..., arc][loaded], s0 + c_tan[..., arc][loaded], atol=1e-6)
        np.testing.assert_allclose(f_cur, (rot @ f_tan.T).T, rtol=1e-5, atol=1e-3)
        np.testing.assert_allclose(m_cur, (rot @ m_tan.T).T, rtol=1e-5, atol=1e-3)


def _wheelset_height(geo, table, surface=None, t_end=0.12, speed=10.0, step=2e-4):
    return run_free_wheelset(geo, table, speed, 0.0, t_end, load=50e3, step=step, surface=surface)


def test_wheels_ride_on_the_rail_surface(cone_track):
    """A rail raised by 0.1 mm lifts the wheelset by 0.1 mm; a long-wave irregularity (2 m at 10 m/s, 5 Hz,
    far below the 100 Hz wheel-on-contact bounce) is followed quasi-statically, and the load stays the axle
    load."""
    geo, table = cone_track
    smooth, _ = _wheelset_height(geo, table)
    x = np.linspace(-1.0, 3.0, 401)
    y = np.linspace(-0.05, 0.05, 11)
    raised = np.full((2, x.size, y.size), 1e-4)
    lifted, _ = _wheelset_height(geo, table, (x[0], x[1] - x[0], y[0], y[1] - y[0], raised))
    tail = slice(-100, None)
    assert np.mean(lifted[tail, 3] - smooth[tail, 3]) == pytest.approx(1e-4, rel=0.01)
    wave = 5e-5 * np.sin(2 * np.pi * x / 2.0)
    grid = np.broadcast_to(wave[None, :, None], (2, x.size, y.size))
    data, element = _wheelset_height(geo, table, (x[0], x[1] - x[0], y[0], y[1] - y[0], grid), t_end=0.2)
    late = data[:, 0] > 0.1
    expected = 5e-5 * np.sin(2 * np.pi * data[late, 1] / 2.0)
    rise = data[late, 3] - np.mean(smooth[tail, 3])
    assert np.max(np.abs(rise - expected)) < 0.05 * 5e-5
    assert element.contact[:, :, 0].sum() == pytest.approx(100e3, rel=0.05)
    with pytest.raises(InputError, match="shape"):
        element.set_rail_surface(0.0, 1.0, 0.0, 1.0, np.zeros((1, 3, 3)))


def test_side_zero_is_the_left_wheel_at_plus_y_on_the_left_rail():
    """The track's lateral lever rolls the sleeper by where each rail lies (the left one at +y): the element's
    side 0 must be the wheelset's wheel at +y and the track's left-rail coordinates."""
    from models.track_exudyn import RAIL_DOFS
    from models.track_model import COORDINATES

    assert [COORDINATES[i] for i in RAIL_DOFS[0]] == ["z_rail_left", "y_rail_left", "roll_rail_left"]
    assert [COORDINATES[i] for i in RAIL_DOFS[1]] == ["z_rail_right", "y_rail_right", "roll_rail_right"]
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ws = add_rigid_wheelset(mbs, 800.0, (400.0, 50.0, 400.0), WheelsetGeometry(), [0.0, 0.0, 0.0])
    mbs.Assemble()
    y = [mbs.GetMarkerOutput(m, exu.OutputVariableType.Position, configuration=exu.ConfigurationType.Reference)[1]
         for m in ws.wheel_markers]
    assert y[0] > 0.5 and y[1] < -0.5
