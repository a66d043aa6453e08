"""Moving track model: receptance physics and calibration against a receptance of known parameters."""

import math
from dataclasses import replace

import numpy as np
import pytest

from contact import InputError
from models.track_model import (CALIBRATED, TrackParameters, calibrate, damped_modes, natural_frequencies,
                                read_receptance_csv, receptance)


def test_static_receptance_is_the_static_compliance():
    """At very low frequency the receptance is the springs' compliance (K^-1 of the whole coupled track),
    between the load and response points where a wheel acts."""
    from models.track_model import point_vector, track_matrices

    p = TrackParameters()
    _, _, K = track_matrices(p)
    for direction, offset in (("vertical", 0.0), ("vertical", 0.02), ("lateral", 0.0)):
        h0 = receptance(p, [1e-3], direction, offset=offset)[0]
        assert abs(h0.imag) / abs(h0) < 1e-4
        v = point_vector(p, direction, 0, offset)
        assert h0.real == pytest.approx(v @ np.linalg.solve(K, v), rel=1e-6)


def _held_sleeper(**changes):
    """The reference track with its sleeper held (ballast 1e6 times stiffer) and the given changes."""
    base = TrackParameters()
    return replace(base, ballast_stiffness_vertical=base.ballast_stiffness_vertical * 1e6,
                   ballast_stiffness_lateral=base.ballast_stiffness_lateral * 1e6, **changes)


def test_static_lateral_compliance_at_the_head_is_the_sum_of_its_parts():
    """Hand calculation: with the sleeper held and no rail-to-ground lateral spring, a lateral load F on the
    head shears the pad by F / k_y at the seat and rolls the rail about the seat by F h / k_theta (k_theta the
    pad's roll stiffness k_z w^2 / 12 and the rail-to-ground roll spring), so the head moves
    F (1 / k_y + h^2 / k_theta), the roll the larger part. Letting the sleeper slide on its lateral ballast adds
    F / k_ballast."""
    p = _held_sleeper(rail_ground_stiffness_lateral=1e-6)
    k_theta = p.pad_stiffness_vertical * p.rail_seat_width**2 / 12 + p.rail_ground_stiffness_roll
    assert p.pad_stiffness_roll == pytest.approx(p.pad_stiffness_vertical * p.rail_seat_width**2 / 12)
    parts = 1 / p.pad_stiffness_lateral + p.rail_height**2 / k_theta
    h0 = receptance(p, [1e-3], "lateral")[0].real
    assert h0 == pytest.approx(parts, rel=1e-4)
    # the roll is the largest part (2.5 times the pad's shear on the calibrated track; 6 times with the roll
    # restraint of the rail's torsion alone)
    assert p.rail_height**2 / k_theta > 2 / p.pad_stiffness_lateral
    sliding = replace(p, ballast_stiffness_lateral=TrackParameters().ballast_stiffness_lateral)
    h1 = receptance(sliding, [1e-3], "lateral")[0].real
    assert h1 == pytest.approx(parts + 1 / sliding.ballast_stiffness_lateral, rel=1e-3)


def test_a_vertical_load_off_the_axis_rolls_the_rail_by_f_u_over_k_theta():
    """A vertical load F at u from the rail's axis is a force on the axis and a moment F u. With the sleeper
    held, the rail rolls by F u / k_theta, k_theta = k_pad_roll + k_ground_roll + the lateral springs' share
    (the centroid c above the seat moves -c roll: k_y k_g c^2 / (k_y + k_g), pad shear and ground in series),
    and the roll reverses with u; on the right rail, +u (its field side) lies at -y."""
    from models.track_model import RAIL_COORDINATES, point_vector, track_matrices

    p = _held_sleeper()
    _, _, K = track_matrices(p)
    ky, kg, c = p.pad_stiffness_lateral, p.rail_ground_stiffness_lateral, p.rail_centroid_height
    k_theta = p.pad_stiffness_roll + p.rail_ground_stiffness_roll + ky * kg * c**2 / (ky + kg)
    force, u = 50e3, 0.005
    for side, sign in ((0, 1.0), (1, -1.0)):
        roll = np.linalg.solve(K, force * point_vector(p, "vertical", side, u))[RAIL_COORDINATES[side][2]]
        assert roll == pytest.approx(sign * force * u / k_theta, rel=2e-4)
        # the other way round (the vertical force alone rolls the held sleeper a little: 1e-7 of it)
        back = np.linalg.solve(K, force * point_vector(p, "vertical", side, -u))[RAIL_COORDINATES[side][2]]
        assert back == pytest.approx(-roll, rel=1e-5)


def test_cross_receptance_is_reciprocal():
    """The vertical displacement at u under a lateral load on the head equals the lateral displacement of the
    head under a vertical load at u (Maxwell-Betti), at every frequency and on both rails."""
    p = TrackParameters()
    f = np.geomspace(10, 600, 25)
    for side in (0, 1):
        for u in (0.0, 0.005, -0.03):
            zy = receptance(p, f, "lateral", "vertical", offset=u, side=side)
            yz = receptance(p, f, "vertical", "lateral", offset=u, side=side)
            np.testing.assert_allclose(zy, yz, rtol=1e-9)
            assert np.abs(zy).max() > 1e-10


def test_receptance_resonances_and_energy():
    p = TrackParameters()
    f = np.linspace(10, 600, 2000)
    for direction in ("vertical", "lateral"):
        h = receptance(p, f, direction)
        # a passive system dissipates: the phase of a direct receptance lies in (-180, 0] degrees
        assert np.all(h.imag <= 1e-18)
    nat = [natural_frequencies(p, d) for d in ("vertical", "lateral", "rail_roll")]
    assert sum(n.size for n in nat) == 9 and np.all(np.concatenate(nat) > 10)
    # the rails' roll modes: two, in phase and in antiphase, each mostly rail roll, named in the track's modes
    roll = natural_frequencies(p, "rail_roll")
    assert roll.size == 2 and np.all(roll > 150)
    from models.track_model import track_modes

    named = sorted(m["frequency"] for m in track_modes(p) if m["name"] == "rails roll")
    f_roll, _ = damped_modes(p, "rail_roll")
    np.testing.assert_allclose(named, f_roll, rtol=1e-12)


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
    from corrsim.studies.receptance import receptance_report

    with pytest.raises(InputError, match="singular"):
        receptance_report(params=TrackParameters(pad_stiffness_lateral=1e300))


def test_a_rigid_cross_section_strains_nothing():
    """The coupling is the geometry of a cross-section: with the ground connections (ballast, rail-to-ground
    springs) all but removed, a rigid roll of sleeper and rails about the sleeper's axis (each rail's centroid
    sleeper_seat_height + rail_centroid_height above it moving -that * roll laterally and +/- rail_half_distance *
    roll vertically, each rail rolling with the sleeper), and the two translations, strain no pad; the wrong sign
    of the lever does."""
    from models.track_model import COORDINATES, track_matrices

    soft = {n: 1e-9 for n in ("ballast_stiffness_vertical", "ballast_stiffness_lateral",
                              "rail_ground_stiffness_vertical", "rail_ground_stiffness_lateral",
                              "rail_ground_stiffness_roll", "ballast_damping_vertical", "ballast_damping_lateral")}
    p = TrackParameters(**soft)
    _, C, K = track_matrices(p)
    lever, half = p.sleeper_seat_height + p.rail_centroid_height, p.rail_half_distance
    roll = dict(z_rail_left=half, z_rail_right=-half, z_sleeper=0.0, roll_sleeper=1.0, y_rail_left=-lever,
                y_rail_right=-lever, y_sleeper=0.0, roll_rail_left=1.0, roll_rail_right=1.0)
    shapes = [np.array([roll[c] for c in COORDINATES]),
              np.array([1.0 if c.startswith("z_") else 0.0 for c in COORDINATES]),
              np.array([1.0 if c.startswith("y_") else 0.0 for c in COORDINATES])]
    for A, scale in ((K, p.pad_stiffness_vertical), (C, p.pad_damping_vertical)):
        for v in shapes:
            assert np.abs(A @ v).max() < 1e-6 * scale
        wrong = shapes[0].copy()
        wrong[4:6] = lever
        assert np.abs(A @ wrong).max() > 0.05 * scale * lever


def test_without_levers_the_sets_uncouple():
    """All three lever lengths 0: a lateral load moves nothing vertically, and the lateral set's modes are
    those of its three coordinates alone (rails on their pads and ground springs, sleeper on the ballast)."""
    from models.track_model import track_matrices

    flat = replace(TrackParameters(), rail_height=0.0, rail_centroid_height=0.0, sleeper_seat_height=0.0)
    f = np.array([50.0, 120.0, 185.0])
    assert np.abs(receptance(flat, f, "lateral", "vertical")).max() == 0.0
    M, _, K = track_matrices(flat)
    assert np.abs(K[4:7, [0, 1, 2, 3, 7, 8]]).max() == 0.0
    alone = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M[4:7, 4:7], K[4:7, 4:7])).real)) / (2 * math.pi)
    np.testing.assert_allclose(natural_frequencies(flat, "lateral"), alone, rtol=1e-9)
    assert abs(receptance(TrackParameters(), [185.0], "lateral", "vertical")[0]) > 0


def test_lever_lengths_may_be_zero_but_not_negative():
    assert TrackParameters(rail_height=0.0, rail_centroid_height=0.0, sleeper_seat_height=0.0).rail_height == 0.0
    with pytest.raises(InputError, match="above the head"):
        TrackParameters(rail_height=0.05)
    with pytest.raises(InputError, match="at least 0"):
        TrackParameters(sleeper_seat_height=-0.1)
    with pytest.raises(InputError, match="positive"):
        TrackParameters(pad_stiffness_lateral=0.0)
