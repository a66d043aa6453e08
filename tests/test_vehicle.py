"""The default C20-like car assembled on the track: the builder interface, static wheel loads."""

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")

from contact import InputError  # noqa: E402
from corrsim.study.track import TrackLayout  # noqa: E402
from models import c20  # noqa: E402
from models.runner import build_system, solve_explicit  # noqa: E402
from models.vehicle import VehicleBuilder  # noqa: E402


def test_c20_car_stands_on_its_eight_wheels():
    system = build_system(c20, TrackLayout(tangent_length=1000.0), 8.0, 20.0, 0.6, flexible=False)
    mbs, element = system.mbs, system.element
    history = []
    mbs.SetPreStepUserFunction(lambda m, t: history.append(element.contact[:, :, 0].sum(axis=1).copy()) or True)
    mbs.Assemble()
    solve_explicit(mbs, 0.2, 0.2 / 1000)
    loads = np.mean(history[-200:], axis=0)
    # the springs start preloaded, so the car stands in equilibrium: every wheel carries an eighth of the weight
    np.testing.assert_allclose(loads, system.vehicle.mass * 9.81 / 8, rtol=0.01)
    # rigid wheelsets have the FE wheelset's mass (the same design as the flexible ones: 790.1 kg, thesis 790)
    from models.wheelset import flexible_wheelset_model

    wheelset = flexible_wheelset_model()[0].mass
    assert wheelset == pytest.approx(790.0, rel=1e-3)
    assert system.vehicle.mass == pytest.approx(c20.PARAMETERS["car_mass"] + 2 * c20.PARAMETERS["bogie_mass"]
                                                + 4 * wheelset, rel=1e-12)
    assert len(system.vehicle.wheelsets) == 4 and len(system.vehicle.springs) == 12


def test_rigid_wheelsets_take_the_mass_the_model_gives():
    params = dict(c20.PARAMETERS, wheelset_mass=900.0, wheelset_inertia=(420.0, 60.0, 420.0))
    system = build_system(c20, TrackLayout(tangent_length=1000.0), 8.0, 20.0, 0.6, parameters=params,
                          flexible=False)
    assert system.vehicle.mass == pytest.approx(c20.PARAMETERS["car_mass"] + 2 * c20.PARAMETERS["bogie_mass"]
                                                + 4 * 900.0, rel=1e-12)
    assert all(ws.mass == 900.0 and ws.inertia == (420.0, 60.0, 420.0) for ws in system.vehicle.wheelsets)


def test_axle_boxes_add_their_point_masses_to_a_rigid_wheelset_the_model_gives():
    # the FE model lumps each box on the journal's end ring (y = +/- 1.14 m, radius 0.06 m); a rigid wheelset of
    # given mass and inertia gets the same ring masses: 2 m more mass, x and z inertia 2 m (y^2 + r^2 / 2),
    # spin inertia 2 m r^2
    box, yj, rj = 50.0, 1.14, 0.06
    params = dict(c20.PARAMETERS, wheelset_mass=900.0, wheelset_inertia=(420.0, 60.0, 420.0), axle_box_mass=box)
    system = build_system(c20, TrackLayout(tangent_length=1000.0), 8.0, 20.0, 0.6, parameters=params,
                          flexible=False)
    across = 420.0 + 2 * box * (yj**2 + rj**2 / 2)
    for ws in system.vehicle.wheelsets:
        assert ws.mass == pytest.approx(1000.0, rel=1e-12)
        assert ws.inertia == pytest.approx((across, 60.0 + 2 * box * rj**2, across), rel=1e-12)
    assert system.vehicle.mass == pytest.approx(c20.PARAMETERS["car_mass"] + 2 * c20.PARAMETERS["bogie_mass"]
                                                + 4 * 1000.0, rel=1e-12)


def test_builder_refuses_bad_parts():
    b = VehicleBuilder()
    b.body("car", 1000.0, (1.0, 1.0, 1.0), (0.0, 0.0, 1.0))
    with pytest.raises(InputError, match="used twice"):
        b.body("car", 1000.0, (1.0, 1.0, 1.0), (0.0, 0.0, 1.0))
    with pytest.raises(InputError, match="positive"):
        b.body("frame", -1.0, (1.0, 1.0, 1.0), (0.0, 0.0, 1.0))
    with pytest.raises(InputError, match="preload"):
        b.spring("s", "car", (0, 0, 0), "frame", (0, 0, 0), (0.0,) * 6, (0.0,) * 6, preload=(0, 0, 1.0, 0, 0, 0))


def test_contact_recorder_samples_per_millimetre(tmp_path):
    import pandas as pd

    from models.recorder import ContactRecorder

    speed, step = 8.0, 1.25e-4
    system = build_system(c20, TrackLayout(tangent_length=1000.0), speed, 20.0, 0.6, flexible=False)
    with pytest.raises(InputError, match="sampling by travel"):   # a step that travels more than a sample
        ContactRecorder(system.mbs, system.element, speed, sample_distance=1e-3, step=2e-4)
    recorder = ContactRecorder(system.mbs, system.element, speed, sample_distance=1e-3, step=step,
                               schedule=system.hold.vehicle_centre)
    system.mbs.Assemble()
    solve_explicit(system.mbs, 0.02, step)
    df = recorder.to_pandas()
    # one sample per 1 mm of travel (0.125 ms at 8 m/s: every step here) of the accepted states t = 0, 0.125 ms,
    # ...; the wheels are placed just touching the rails (no load at t = 0, so no rows then), from the next
    # sample on all 8 wheels are in contact
    assert set(df.columns) >= {"t", "s", "wheelset", "side", "slot", "normal_force", "xi", "eta", "phi", "fx", "fy"}
    assert df.t.min() == pytest.approx(step, abs=1e-12)
    per_time = df[df.t > 0].groupby("t")
    assert per_time.size().min() == 8 and len(per_time) >= 150
    assert np.allclose(np.diff(sorted(df.t.unique())), step, rtol=1e-6)
    # what the wheelsets travelled between samples, read from their arc lengths: 1 mm each
    for _, g in df.groupby("wheelset"):
        np.testing.assert_allclose(np.diff(g.drop_duplicates("t").s), 1e-3, rtol=1e-3)
    last = df[df.t == df.t.max()]
    assert last.normal_force.sum() == pytest.approx(system.vehicle.mass * 9.81, rel=0.02)
    path = recorder.to_parquet(tmp_path / "contacts.parquet")
    assert len(pd.read_parquet(path)) == len(df)
    # a tail of the record: from the first row of wheelset 3 at or beyond a contact position on, the same rows
    ws3 = df[df.wheelset == 3]
    at = float(ws3.contact_x.iloc[len(ws3) // 2])
    first = recorder.first_row(3, at)
    assert df.wheelset.iloc[first] == 3 and df.contact_x.iloc[first] >= at
    assert (ws3.loc[:first - 1].contact_x < at).all() if first > 0 else True
    tail = recorder.to_pandas(first)
    pd.testing.assert_frame_equal(tail.reset_index(drop=True), df.iloc[first:].reset_index(drop=True))
    assert recorder.first_row(3, 1e9) == len(df)


def test_a_record_that_starts_behind_the_run_keeps_its_grid():
    # five steps per sample and a record start 4999.6 samples behind the run's start: the first sample is the
    # grid's first point ahead (0.4 mm on), and every sample after it is one sample distance further
    from models.recorder import ContactRecorder

    speed = 8.0
    step = 1e-3 / speed / 5
    system = build_system(c20, TrackLayout(tangent_length=1000.0), speed, 20.0, 0.6, flexible=False)
    recorder = ContactRecorder(system.mbs, system.element, speed, sample_distance=1e-3, step=step,
                               start_position=20.0 - 4.9996, schedule=system.hold.vehicle_centre)
    system.mbs.Assemble()
    solve_explicit(system.mbs, 0.01, step)
    times = np.sort(recorder.to_pandas().t.unique())
    positions = system.hold.vehicle_centre(times)
    np.testing.assert_allclose(np.diff(positions), 1e-3, rtol=1e-9)
    np.testing.assert_allclose((positions - 20.0004) / 1e-3, np.round((positions - 20.0004) / 1e-3), atol=1e-6)


def test_the_car_holds_its_speed_on_the_curve():
    # thesis: the car runs at 30 km/h with no driving torque on its wheelsets. Held as a multibody package holds
    # it (the car body's motion along the track prescribed, models.speed_hold), the curving resistance cannot
    # slow it down: without the hold the reference car coasted from 30.0 to 27.3 km/h by the section. Over 20 m
    # of the reference circle, the leading wheelset (free: rolling on its creep forces) keeps 30 km/h within
    # 0.2 % in every 0.1 m of travel once it has settled from its placed start (3 m), and on average
    from corrsim.run.simulate import travel_statistics
    from models.recorder import ContactRecorder

    speed = 30 / 3.6
    system = build_system(c20, TrackLayout(), speed, 155.0, 0.6, flexible=False)
    step = 1e-3 / speed
    recorder = ContactRecorder(system.mbs, system.element, speed, 1e-2, step=step,
                               schedule=system.hold.vehicle_centre)
    system.mbs.Assemble()
    solve_explicit(system.mbs, 20.0 / speed, step)
    df = recorder.to_pandas()
    start = float(df[df.wheelset == 1].s.min())
    whole = travel_statistics(df)["1"]
    settled = travel_statistics(df, start + 3.0)["1"]
    # samples from the first loaded one (0.01 m) to the last before the end: 19.98 m less the wheelset's lag
    assert whole["to"] - whole["from"] == pytest.approx(19.98, abs=5e-3)
    assert whole["speed"]["mean"] == pytest.approx(speed, rel=2e-3)
    assert settled["speed"]["min"] == pytest.approx(speed, rel=2e-3)
    assert settled["speed"]["max"] == pytest.approx(speed, rel=2e-3)
    # the car body is on its schedule to the suspensions' deflection under the curving resistance (mm)
    assert system.hold.arc == pytest.approx(system.hold.target(20.0 / speed), abs=2e-3)


def test_continuation_equals_one_run(tmp_path):
    from models.runner import load_state, save_state

    layout = TrackLayout()
    speed, step = 30 / 3.6, 2e-4

    def fresh():
        system = build_system(c20, layout, speed, 175.0, 0.6, flexible=False)
        system.mbs.Assemble()
        return system

    one = fresh()
    solve_explicit(one.mbs, 0.04, step)
    one.element.evaluate(0.04)
    reference = one.element.contact.copy()

    first = fresh()
    solve_explicit(first.mbs, 0.02, step)
    save_state(first, 0.02, tmp_path / "state.npz")
    second = fresh()
    t0 = load_state(second, tmp_path / "state.npz")
    solve_explicit(second.mbs, 0.04, step, start_time=t0)
    second.element.evaluate(0.04)
    np.testing.assert_allclose(second.element.contact, reference, rtol=1e-6, atol=1e-6)

    other = build_system(c20, layout, speed, 175.0, 0.6, flexible=False, parameters={})
    other_builder_state = tmp_path / "bad.npz"
    from models.runner import STATE_VERSION

    np.savez(other_builder_state, version=STATE_VERSION, time=0.0, arc=np.zeros(4), sizes=np.array([1, 1, 1, 1]), n_wheels=8,
             state_0=[0.0], state_1=[0.0], state_2=[0.0], state_3=[0.0], fingerprint=np.array('{"layout": []}'),
             hold=np.array([175.0, speed]), start=175.0)
    other.mbs.Assemble()
    with pytest.raises(InputError, match="different model"):
        load_state(other, other_builder_state)
    # the fingerprint: another model or other parameters with the same coordinate layout are refused
    save_state(first, 0.02, tmp_path / "stamped.npz", {"vehicle_model": "c20", "vehicle_parameters": "abc"})
    assert load_state(fresh(), tmp_path / "stamped.npz", {"vehicle_model": "c20", "vehicle_parameters": "abc"}) \
        == pytest.approx(0.02)
    with pytest.raises(InputError, match="another vehicle model"):
        load_state(fresh(), tmp_path / "stamped.npz", {"vehicle_model": "stiff", "vehicle_parameters": "abc"})
    with pytest.raises(InputError, match="another vehicle parameters"):
        load_state(fresh(), tmp_path / "stamped.npz", {"vehicle_model": "c20", "vehicle_parameters": "xyz"})
    # damaged files: truncated, not a zip, an object array
    data = (tmp_path / "stamped.npz").read_bytes()
    for k, content in enumerate((data[: len(data) // 2], b"not a zip")):
        (tmp_path / f"bad{k}.npz").write_bytes(content)
        with pytest.raises(InputError, match="cannot read state file"):
            load_state(fresh(), tmp_path / f"bad{k}.npz")
    np.savez(tmp_path / "obj.npz", version=STATE_VERSION, time=np.array([object()], dtype=object))
    with pytest.raises(InputError, match="cannot read state file"):
        load_state(fresh(), tmp_path / "obj.npz")
    # a coasting car's state (version 2) and a state held at another speed are refused
    np.savez(tmp_path / "old.npz", version=2)
    with pytest.raises(InputError, match="version 2"):
        load_state(fresh(), tmp_path / "old.npz")
    slower = build_system(c20, layout, 25 / 3.6, 175.0, 0.6, flexible=False)
    slower.mbs.Assemble()
    with pytest.raises(InputError, match="saved at 30 km/h"):
        load_state(slower, tmp_path / "state.npz")
    # the coordinates are displacements from the build's positions: a state of a run built elsewhere is refused
    elsewhere = build_system(c20, layout, speed, 180.0, 0.6, flexible=False)
    elsewhere.mbs.Assemble()
    with pytest.raises(InputError, match="built at 175 m, this one starts at 180 m"):
        load_state(elsewhere, tmp_path / "state.npz")


def test_solve_explicit_follows_exudyns_default_rk44_exactly():
    """solve_explicit leaves out Exudyn's extra end-of-step evaluation (accelerations only); the motion of the
    car with its flexible leading bogie must be bit for bit that of Exudyn's default RK44 settings."""
    layout = TrackLayout()
    speed, step, n = 30 / 3.6, 1.2e-4, 40

    def fresh():
        system = build_system(c20, layout, speed, 185.0, 0.6)
        system.mbs.Assemble()
        return system

    ours = fresh()
    assert any(ws.kind == "flexible" for ws in ours.vehicle.wheelsets)
    solve_explicit(ours.mbs, n * step, step)
    default = fresh()
    sim = exu.SimulationSettings()
    sim.timeIntegration.numberOfSteps = n
    sim.timeIntegration.endTime = n * step
    sim.timeIntegration.verboseMode = 0
    sim.solution.file.write = False
    assert sim.timeIntegration.explicit.computeEndOfStepAccelerations
    exu.SolveDynamic(default.mbs, sim, solverType=exu.DynamicSolverType.RK44)
    for part in (0, 1):                   # coordinates, velocities
        a = np.asarray(ours.mbs.systemData.GetODE2Coordinates() if part == 0
                       else ours.mbs.systemData.GetODE2Coordinates_t())
        b = np.asarray(default.mbs.systemData.GetODE2Coordinates() if part == 0
                       else default.mbs.systemData.GetODE2Coordinates_t())
        assert np.abs(b).max() > 0
        np.testing.assert_array_equal(a, b)


def test_one_load_object_moves_the_car_as_exudyns_marker_loads():
    """The element's single force user function over the wheelsets' and tracks' nodes (generalized forces
    computed here) moves the rigid car on the moving track as Exudyn's force and torque loads on every wheel
    marker do (its own jacobians): to round-off. (The flexible wheelsets' compiled path differs from the
    markers' by Exudyn's exponential-map refinements: test_wheel_rail.)"""
    from models.track_model import TrackParameters

    layout = TrackLayout()
    speed, step, n = 30 / 3.6, 6e-5, 400          # the study's step (StudyConfig.time_step)
    runs = []
    for compiled in (True, False):
        system = build_system(c20, layout, speed, 185.0, 0.6, modal_wheels=compiled, flexible=False,
                              track_parameters=TrackParameters())
        system.mbs.Assemble()
        assert (system.mbs.systemData.NumberOfLoads() > 16) is not compiled      # 2 loads per wheel marker
        solve_explicit(system.mbs, n * step, step)
        data = system.mbs.systemData
        system.element.evaluate(n * step)
        runs.append((np.asarray(data.GetODE2Coordinates()), np.asarray(data.GetODE2Coordinates_t()),
                     system.element.contact[:, :, 0].sum(axis=1), system.element.rail.copy()))
    (q1, v1, n1, r1), (q0, v0, n0, r0) = runs
    assert q1.size == 4 * 6 + 3 * 6 + 4 * 9      # wheelsets, bogies and car, tracks
    assert n1.min() > 10e3 and np.abs(r1[:, 1]).min() > 1e-5      # every wheel carries its load into the rails
    np.testing.assert_allclose(q1, q0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v1, v0, rtol=0, atol=1e-10)
    np.testing.assert_allclose(n1, n0, rtol=1e-9)


def test_compiled_axle_box_springs_equal_exudyns_connectors(monkeypatch):
    """The flexible wheelsets' primary springs in one compiled force function move the car as Exudyn's
    RigidBodySpringDamper connectors on the axle-box super-element markers do: to round-off."""
    import models.springs as springs
    from models.track_model import TrackParameters

    layout = TrackLayout()
    speed, step, n = 30 / 3.6, 6e-5, 400          # the study's step (StudyConfig.time_step)
    exudyns = springs.compilable
    runs = []
    for compiled in (True, False):
        monkeypatch.setattr(springs, "compilable", exudyns if compiled else (lambda *args: False))
        system = build_system(c20, layout, speed, 185.0, 0.6, track_parameters=TrackParameters())
        objects = system.vehicle.springs
        primary = {objects[f"primary{w}_{side}"] for w in (1, 2) for side in ("left", "right")}
        assert (len(primary) == 1) is compiled and len(set(objects.values())) == (9 if compiled else 12)
        system.mbs.Assemble()
        solve_explicit(system.mbs, n * step, step)
        data = system.mbs.systemData
        runs.append((np.asarray(data.GetODE2Coordinates()), np.asarray(data.GetODE2Coordinates_t())))
    (q1, v1), (q0, v0) = runs
    assert np.abs(v1).max() > 1.0
    np.testing.assert_allclose(q1, q0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(v1, v0, rtol=0, atol=1e-9)


def test_the_hold_folded_into_the_contact_load_object_moves_the_car_as_its_own_object():
    """The car body's speed hold handed to Exudyn with the contact forces (one load object) or by an object of
    its own: the same force function of (t, state), so the same motion bit for bit."""
    from models.track_model import TrackParameters

    layout = TrackLayout()
    speed, step, n = 30 / 3.6, 6e-5, 300
    runs = []
    for fold in (True, False):
        system = build_system(c20, layout, speed, 185.0, 0.6, flexible=False, track_parameters=TrackParameters(),
                              fold_hold=fold)
        system.mbs.Assemble()
        assert (system.hold.object is None) is fold
        solve_explicit(system.mbs, n * step, step)
        data = system.mbs.systemData
        runs.append((np.asarray(data.GetODE2Coordinates()), np.asarray(data.GetODE2Coordinates_t()),
                     system.hold.force.copy()))
    (q1, v1, f1), (q0, v0, f0) = runs
    assert np.abs(f1).max() > 10.0                   # the hold is at work (curving resistance, start transient)
    np.testing.assert_array_equal(q1, q0)
    np.testing.assert_array_equal(v1, v0)
