"""The steady-curving start: the relaxation damping (models.steady_start) and where the run-in starts."""

import math
from dataclasses import replace

import numpy as np
import pytest

from corrsim.study.config import load_config
from corrsim.errors import ConfigError
from corrsim.run.iterate import run_in_options, run_positions
from corrsim.study.study import build_study
from corrsim.study.track import TrackLayout, constant_curvature
from models.steady_start import relaxation_forces

SPEED = 30 / 3.6


def _table(layout, lo=0.0, hi=400.0, step=0.02):
    s = lo + step * np.arange(int(round((hi - lo) / step)) + 1)
    x, y = layout.position(s)
    return lo, step, np.asarray(x, float), np.asarray(y, float), np.asarray(layout.heading(s), float), \
        np.asarray(layout.curvature(s), float)


def _steady_body(layout, s, offset, spin=0.0):
    """A body at arc length s (m) and lateral offset (m, + left) moving with the track-following frame of the
    circle: (reference (6,), q (6,), q_t (6,)), its frame the track's (yaw = heading), spinning about its y axis
    at ``spin`` rad/s besides."""
    x, y = (float(v) for v in layout.position(s))
    th = float(layout.heading(s))
    kappa = float(layout.curvature(s))
    n = np.array([-math.sin(th), math.cos(th)])
    p = np.array([x, y]) + offset * n
    reference = np.array([p[0], p[1], 0.5, 0.0, 0.0, th])
    along = SPEED * (1.0 - kappa * offset)
    q_t = np.array([along * math.cos(th), along * math.sin(th), 0.0, 0.0, spin, SPEED * kappa])
    return reference, np.zeros(6), q_t


def _forces(layout, reference, q, q_t, mass=1000.0, inertia=(100.0, 200.0, 300.0), spin_free=0, arc0=None,
            time=0.0, rate=4.0):
    out = np.zeros(6)
    arc = np.array([arc0 if arc0 is not None else 0.0])
    relaxation_forces(q, q_t, reference[None, :], np.array([mass]), np.array([inertia], float),
                      np.array([spin_free], dtype=np.int64), arc, time, SPEED, rate, *_table(layout), out)
    return out


@pytest.mark.parametrize("offset", [0.0, 0.8, -1.1])
def test_the_relaxation_leaves_the_steady_motion_alone(offset):
    """A body moving with the circle's track-following frame (any lateral offset: the inner side slower) feels
    nothing; a wheelset spinning about its axle neither (rounding: 1e-9 of the forces a 1 m/s error gives)."""
    layout = TrackLayout()
    s = 180.0
    ref, q, q_t = _steady_body(layout, s, offset)
    f = _forces(layout, ref, q, q_t, arc0=s)
    assert np.all(np.abs(f[:3]) < 1000.0 * 4.0 * 1e-9) and np.all(np.abs(f[3:]) < 300.0 * 4.0 * 1e-9)
    ref, q, q_t = _steady_body(layout, s, offset, spin=SPEED / 0.4)
    f = _forces(layout, ref, q, q_t, spin_free=1, arc0=s)
    assert np.all(np.abs(f) < 4e-6)


def test_the_relaxation_damps_the_motion_relative_to_the_track():
    """A lateral velocity error dv gives -r m dv, a yaw-rate error -r J_z; a car body's pitch rate is damped, a
    wheelset's spin (its y axis) is not; the projection onto the centre line starts from the held schedule, so
    the result does not depend on where t puts the schedule within a few cm."""
    layout = TrackLayout()
    s = 180.0
    ref, q, q_t = _steady_body(layout, s, 0.3)
    th = float(layout.heading(s))
    dv = 0.01 * np.array([-math.sin(th), math.cos(th), 0.0])
    bumped = q_t.copy()
    bumped[:3] += dv
    bumped[5] += 0.002
    bumped[4] += 0.5
    f = _forces(layout, ref, q, bumped, arc0=s)
    np.testing.assert_allclose(f[:3], -4.0 * 1000.0 * dv, atol=1e-9)
    assert f[5] == pytest.approx(-4.0 * 300.0 * 0.002, rel=1e-9)
    assert f[4] == pytest.approx(-4.0 * 200.0 * 0.5, rel=1e-9)
    wheel = _forces(layout, ref, q, bumped, spin_free=1, arc0=s)
    assert wheel[4] == 0.0 and wheel[5] == pytest.approx(f[5])
    later = _forces(layout, ref, q, bumped, arc0=s - SPEED * 0.004, time=0.004)   # the same state, t later
    np.testing.assert_allclose(later, f, atol=1e-9)
    assert np.all(_forces(layout, ref, q, bumped, arc0=s, rate=0.0) == 0.0)


def test_constant_curvature_tells_a_circle_from_a_transition():
    layout = TrackLayout()
    assert constant_curvature(layout, 150.0, 300.0)
    assert constant_curvature(layout, 0.0, 99.9)
    assert not constant_curvature(layout, 140.0, 180.0)
    assert not constant_curvature(layout, 95.0, 110.0)


def test_the_reference_study_runs_in_from_a_steady_start():
    """The reference study starts 23 m before its restart position in the circle, with its relaxation; a section
    in the transition runs in from the tangent, and asking for a steady start there is refused in one line; a
    run-in start given just before the section (the short test studies) keeps the full, shorter run-in."""
    study = build_study(load_config(None))
    sec = study.config.section
    pos = run_positions(study)
    assert pos["run_in"] == "steady"
    assert pos["run_in_from"] == pytest.approx(pos["restart"] - sec.relax_length - sec.settle_length)
    assert pos["run_in_from"] + min(pos["wheelset_offsets"]) >= study.layout.curve_start
    assert run_in_options(study, pos) == {"relax_length": 20.0, "relax_rate": 4.0}
    transition = build_study(load_config(None, {"section": {"start": 135.0}}))
    pos = run_positions(transition)
    assert pos["run_in"] == "full" and pos["run_in_from"] == transition.config.section.run_in_start
    assert run_in_options(transition, pos) == {}
    forced = build_study(load_config(None, {"section": {"start": 135.0, "run_in": "steady"}}))
    with pytest.raises(ConfigError, match="steady-curving start needs the same curvature"):
        run_positions(forced)
    short = build_study(load_config(None, {"section": {"start": 190.0, "length": 0.3, "run_in_start": 182.0,
                                                       "margin": 0.2},
                                           "mesh": {"ramp_length": 0.05, "transition_length": 0.5}}))
    assert run_positions(short)["run_in"] == "full"
    full = build_study(replace(load_config(None), section=replace(load_config(None).section, run_in="full")))
    assert run_positions(full)["run_in_from"] == 90.0


@pytest.mark.parametrize("section, message", [({"run_in": "quick"}, "section.run_in must be"),
                                              ({"relax_length": 0.0}, "relax_length"),
                                              ({"relax_rate": -1.0}, "relax_rate"),
                                              ({"settle_length": -2.0}, "settle_length")])
def test_bad_run_in_settings_are_refused(section, message):
    with pytest.raises(ConfigError, match=message):
        load_config(None, {"section": section})


def test_the_relaxation_takes_the_energy_out_of_the_start_transient():
    """The rigid reference car started in the circle at its nominal pose: its leading wheelset's jump to the
    flange sets the car moving relative to the steady track-following motion, above all the car body's sway
    outwards (0.26 m/s after 3 m without relaxation). After 3 m under the relaxation damping (4 1/s) the kinetic
    energy of that relative motion is less than half of what it is without it (measured 0.38; the damper's own
    measure, the same bodies, the same time); without it, the energy grows after the first 0.5 m."""
    from models.runner import solve_explicit
    from models.steady_start import RelaxationDamper

    study = build_study(load_config(None, {"study": {"flexible": False}}))
    t_end = 3.0 / SPEED
    energies = []
    for rate in (4.0, 0.0):
        system = study.build_system(SPEED, 170.0)
        damper = RelaxationDamper(system, study.layout, SPEED, rate)
        system.mbs.Assemble()
        solve_explicit(system.mbs, 0.5 / SPEED, 6e-5)
        early = damper.relative_energy(0.5 / SPEED)
        solve_explicit(system.mbs, t_end, 6e-5, start_time=0.5 / SPEED)
        energies.append((early, damper.relative_energy(t_end)))
    (early_relaxed, relaxed), (early_free, free) = energies
    assert early_free > 0 and free > early_free
    assert relaxed < 0.5 * free
