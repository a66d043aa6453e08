"""Moving track model: receptance physics and calibration against a receptance of known parameters."""

import math
from dataclasses import replace

import numpy as np
import pytest

from contact import InputError
from models.track_model import (CALIBRATED, TrackParameters, calibrate, damped_modes, natural_frequencies,
                                read_receptance_csv, receptance)


def test_static_receptance_is_the_static_compliance():
    p = TrackParameters()
    from models.track_model import COORDINATES, track_matrices

    # at very low frequency the receptance is the springs' compliance (K^-1, the whole coupled track's)
    _, _, K = track_matrices(p)
    for direction, coordinate in (("vertical", "z_rail_left"), ("lateral", "y_rail_left")):
        h0 = receptance(p, [1e-3], direction)[0]
        assert abs(h0.imag) / abs(h0) < 1e-4
        k = COORDINATES.index(coordinate)
        assert h0.real == pytest.approx(np.linalg.inv(K)[k, k], rel=1e-6)


def test_receptance_resonances_and_energy():
    p = TrackParameters()
    f = np.linspace(10, 600, 2000)
    for direction in ("vertical", "lateral"):
        h = receptance(p, f, direction)
        # a passive system dissipates: the phase of a direct receptance lies in (-180, 0] degrees
        assert np.all(h.imag <= 1e-18)
        nat = natural_frequencies(p, direction)
        assert nat.size == (4 if direction == "vertical" else 3) and np.all(nat > 10)


def test_calibration_recovers_known_parameters():
    true = TrackParameters()
    f = np.geomspace(50, 600, 60)
    vert, lat = receptance(true, f, "vertical"), receptance(true, f, "lateral")
    start = replace(true, **{n: getattr(true, n) * (1.4 if k % 2 else 0.7) for k, n in enumerate(CALIBRATED)})
    fitted, res = calibrate(f, vert, lat, start)
    for n in CALIBRATED:
        assert getattr(fitted, n) == pytest.approx(getattr(true, n), rel=1e-3), n


def test_read_receptance_csv(tmp_path):
    p = TrackParameters()
    f = np.array([50.0, 100.0, 200.0])
    h = receptance(p, f)
    path = tmp_path / "rec.csv"
    path.write_text("frequency,vertical_magnitude,vertical_phase\n" +
                    "\n".join(f"{a},{abs(b)},{math.degrees(np.angle(b))}" for a, b in zip(f, h)))
    ff, v, l = read_receptance_csv(path)
    np.testing.assert_allclose(v, h, rtol=1e-9)
    assert l is None
    path.write_text("frequency,vertical_magnitude\n50,1e-9\n")
    with pytest.raises(InputError, match="both"):
        read_receptance_csv(path)


def test_bad_parameters():
    with pytest.raises(InputError):
        TrackParameters(rail_mass=-1.0)
    with pytest.raises(InputError):
        receptance(TrackParameters(), [0.0])
    # absurd sizes overflow the solve: one clear error instead of NaN in a report
    from corrsim.receptance import receptance_report

    with pytest.raises(InputError, match="singular"):
        receptance_report(params=TrackParameters(pad_stiffness_lateral=1e300))


def test_reference_track_has_the_poorly_damped_lateral_peak_near_185_hz():
    """The defaults reproduce the reference curve's lateral receptance feature (thesis fig. 3.3b, 4.3.2): the
    rails' lateral mode on their pads near 185 Hz, lightly damped, and the receptance peaking there."""
    p = TrackParameters()
    f, zeta = damped_modes(p, "lateral")
    k = int(np.argmin(np.abs(f - 185.0)))
    assert f[k] == pytest.approx(185.0, abs=3.0) and zeta[k] < 0.1
    freq = np.linspace(100, 300, 2001)
    h = np.abs(receptance(p, freq, "lateral"))
    assert freq[np.argmax(h)] == pytest.approx(185.0, abs=5.0)
    assert h.max() > 3 * h[freq <= 120].max()          # a resonance peak, not a falling receptance


def test_the_lateral_lever_couples_the_sets_as_a_rigid_cross_section():
    """The coupling is the geometry of a cross-section rolling about the sleeper's axis: with the ground
    connections (ballast, rail-to-ground springs) all but removed, a rigid roll of sleeper and clamped rails
    (rail heads rail_height + sleeper_seat_height above the axis moving -lever * roll laterally, the rails
    +/- rail_half_distance * roll vertically, the left one at +y) strains nothing, and the two translations
    neither."""
    from models.track_model import COORDINATES, track_matrices

    soft = {n: 1e-9 for n in ("ballast_stiffness_vertical", "ballast_stiffness_lateral",
                              "rail_ground_stiffness_vertical", "rail_ground_stiffness_lateral",
                              "ballast_damping_vertical", "ballast_damping_lateral")}
    p = TrackParameters(**soft)
    _, C, K = track_matrices(p)
    lever, half = p.rail_height + p.sleeper_seat_height, p.rail_half_distance
    roll = dict(z_rail_left=half, z_rail_right=-half, z_sleeper=0.0, roll_sleeper=1.0, y_rail_left=-lever,
                y_rail_right=-lever, y_sleeper=0.0)
    shapes = [np.array([roll[c] for c in COORDINATES]),
              np.array([1.0 if c.startswith("z_") else 0.0 for c in COORDINATES]),
              np.array([1.0 if c.startswith("y_") else 0.0 for c in COORDINATES])]
    # the pads' damping sees the same deflections as their springs
    for A, scale in ((K, p.pad_stiffness_vertical), (C, p.pad_damping_vertical)):
        for v in shapes:
            assert np.abs(A @ v).max() < 1e-6 * scale
        # the wrong sign of the lever strains the lateral pads
        wrong = shapes[0].copy()
        wrong[4:6] = lever
        assert np.abs(A @ wrong).max() > 0.05 * scale * lever


def test_lateral_loads_move_the_rail_vertically_through_the_sleeper_roll():
    """Cross receptance: zero without a lever, and at 185-230 Hz, where the reference curve's lateral peak lies,
    the rail's vertical displacement under a lateral load is 20-40 % of that under the same vertical load
    (TrackParameters: up to 38 % at 220 Hz); the poorly damped 185 Hz lateral mode (the rails in antiphase,
    the sleeper at rest) is not moved by the lever."""
    p = TrackParameters()
    f = np.array([50.0, 120.0, 185.0, 210.0, 230.0])
    zy, yz = receptance(p, f, "lateral", "vertical"), receptance(p, f, "vertical", "lateral")
    np.testing.assert_allclose(zy, yz, rtol=1e-9)
    ratio = np.abs(zy) / np.abs(receptance(p, f, "vertical"))
    assert np.all((ratio > 0.05) & (ratio < 0.4))
    assert np.all((ratio[2:] > 0.2))
    # a static lateral load towards +y at the left rail's head (the left rail is at +y: towards its field side)
    # overturns the sleeper towards +y and presses that rail down
    assert receptance(p, [1e-3], "lateral", "vertical")[0].real < 0
    flat = replace(p, rail_height=0.0, sleeper_seat_height=0.0)
    assert np.abs(receptance(flat, f, "lateral", "vertical")).max() == 0.0
    pad_mode = [m for m in damped_modes(p, "lateral")[0] if abs(m - 185) < 5]
    assert len(pad_mode) == 1
    assert pad_mode == pytest.approx([m for m in damped_modes(flat, "lateral")[0] if abs(m - 185) < 5], rel=1e-9)


def test_modes_are_sorted_into_the_sets_they_move():
    """Without the lever the classified modes are those of each set alone: the vertical set of
    vertical_matrices and a lateral set written out here (rails on their pads and ground springs, sleeper on
    the lateral ballast); with the lever the same counts, each mode nearest its uncoupled one."""
    from models.track_model import vertical_matrices

    p = replace(TrackParameters(), rail_height=0.0, sleeper_seat_height=0.0)
    Mv, Cv, Kv = vertical_matrices(p)
    kp, kg, kb = p.pad_stiffness_lateral, p.rail_ground_stiffness_lateral, p.ballast_stiffness_lateral
    Kl = np.array([[kp + kg, 0, -kp], [0, kp + kg, -kp], [-kp, -kp, 2 * kp + kb]])
    Ml = np.diag([p.rail_mass, p.rail_mass, p.sleeper_mass])
    for direction, M, K in (("vertical", Mv, Kv), ("lateral", Ml, Kl)):
        alone = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * math.pi)
        np.testing.assert_allclose(natural_frequencies(p, direction), alone, rtol=1e-9)
        coupled = natural_frequencies(TrackParameters(), direction)
        assert coupled.size == alone.size
        np.testing.assert_allclose(coupled, alone, rtol=0.05)
        f, zeta = damped_modes(p, direction)
        assert f.size == alone.size and np.all((zeta > 0) & (zeta < 1))


def test_lever_lengths_may_be_zero_but_not_negative():
    assert TrackParameters(rail_height=0.0, sleeper_seat_height=0.0).rail_height == 0.0
    with pytest.raises(InputError, match="at least 0"):
        TrackParameters(sleeper_seat_height=-0.1)
    with pytest.raises(InputError, match="positive"):
        TrackParameters(pad_stiffness_lateral=0.0)
