"""Wheelset-track contact geometry: analytic cone checks, the reference case, the Manchester benchmark."""

import math

import numpy as np
import pytest

from contact import ContactGeometryError, InputError, Profile, TrackSetup, read_profile
from contact.geometry import ContactGeometry, ContactTable, equivalent_conicity
from contact.profiles import rail_50e3


def _cone_setup(conicity=0.05, head_radius=0.010, inclination=0.0):
    """A conical wheel (F = -conicity * S) on a rail whose head is a circular arc of radius head_radius."""
    s = np.linspace(-0.060, 0.060, 241)
    wheel = Profile(s, -conicity * s, "wheel", "cone")
    u = np.linspace(-0.95, 0.95, 401) * head_radius
    rail = Profile(u, np.sqrt(head_radius**2 - u**2) - head_radius, "rail", "round")
    return TrackSetup(wheel=wheel, rail=rail, inclination=inclination, gauge_depth=0.005)


@pytest.fixture(scope="module")
def reference():
    return ContactGeometry(TrackSetup())


@pytest.fixture(scope="module")
def reference_table(reference):
    return reference.table(np.round(np.arange(-100, 101) * 1e-4, 10))


def test_cone_on_round_rail_is_exact():
    conicity, radius = 0.05, 0.010
    geo = ContactGeometry(_cone_setup(conicity, radius))
    centred = geo.solve(0.0)
    half_distance = centred.right[0].track_lateral          # l0
    depth = centred.vertical - centred.right[0].track_vertical  # r0, axle centre above the contact
    # Contacts stay where the rail slope equals the cone's. Rolling the wheelset by phi about its centre moves
    # both contacts sideways by r0 * phi, and phi = dr / (2 l0), so dr = 2 lambda y / (1 - lambda r0 / l0).
    effective = conicity / (1.0 - conicity * depth / half_distance)
    for y in (0.0, 0.001, 0.003, -0.002):
        wc = geo.solve(y)
        assert wc.rolling_radius_difference == pytest.approx(2 * effective * y, rel=2e-3, abs=1e-9)
        assert wc.roll == pytest.approx(wc.rolling_radius_difference / (2 * half_distance), rel=1e-2, abs=1e-12)
        for p in wc.left + wc.right:
            assert p.contact_angle == pytest.approx(math.atan(conicity), abs=1e-3)
            # A = cos(delta_w) / (2 r), B = (0 + 1/R) / 2 for a straight cone and a round head
            assert p.curvatures[0] == pytest.approx(math.cos(math.atan(conicity)) / (2 * p.rolling_radius), rel=1e-6)
            assert p.curvatures[1] == pytest.approx(0.5 / radius, rel=2e-3)
    cone = equivalent_conicity(geo, 0.003)
    assert cone["harmonic"] == pytest.approx(effective, rel=2e-3)
    assert cone["secant"] == pytest.approx(effective, rel=2e-3)


def test_gauge_point_placement():
    geo = ContactGeometry(TrackSetup())
    side = geo.sides["right"]
    # the rail's gauge point (14 mm below its top, innermost) lies at Y = gauge / 2
    target = -0.014
    k = np.flatnonzero(side.rail_z >= target)[0]
    assert side.rail_y[k] == pytest.approx(1.435 / 2, abs=1e-5)
    assert np.max(side.rail_z) == pytest.approx(0.0, abs=1e-12)


def test_reference_case_symmetry(reference_table):
    dr = reference_table.rolling_radius_difference
    assert dr[100] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(dr, -dr[::-1], atol=1e-8)
    np.testing.assert_allclose(reference_table.roll, -reference_table.roll[::-1], atol=1e-9)


def test_reference_case_flange_contact_jump(reference_table):
    shift = reference_table.lateral_shift
    dr = reference_table.rolling_radius_difference
    angle = reference_table.primary("contact_angle")
    # approaching (right) wheel for positive shifts: a jump of dr by > 5 mm within 0.1 mm of shift, onto the flange
    jumps = np.flatnonzero((np.diff(dr) > 5e-3) & (shift[1:] > 0))
    assert jumps.size == 1
    j = jumps[0]
    assert 0.005 < shift[j] < 0.008
    assert angle[j + 1, 1] > math.radians(60) and angle[j, 1] < math.radians(30)
    # the other wheel stays on its tread
    assert np.all(angle[shift > 0, 0] < math.radians(5))
    # mirror image for negative shifts on the left wheel
    assert angle[np.searchsorted(shift, -shift[j + 1] - 1e-9), 0] > math.radians(60)


def test_reference_case_two_point_contact_at_the_jump(reference):
    # S1002 on 50E3: the approaching wheel's contact jumps from the tread (S > -20 mm) to the flange root
    # (S < -25 mm) between 4.5 and 5.0 mm of shift; at the jump both points touch (two-point contact).
    on_tread = lambda y: min(reference.solve(y).candidates["right"], key=lambda p: p.gap).wheel_lateral > -0.022
    lo, hi = 0.0045, 0.0050
    assert on_tread(lo) and not on_tread(hi)
    for _ in range(45):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if on_tread(mid) else (lo, mid)
    wc = reference.solve(hi)
    assert len(wc.right) == 2  # both in contact within the tolerance
    tread, flange = wc.right
    assert tread.wheel_lateral > -0.022 > -0.025 > flange.wheel_lateral
    assert flange.contact_angle > tread.contact_angle + math.radians(5)


def test_reference_conicity(reference):
    cone = equivalent_conicity(reference, 0.003)
    # S1002 / 50E3 / 1:40 / 1435 mm: a moderate conicity, harmonic above the secant value (the dr curve is
    # concave at 3 mm)
    assert 0.1 < cone["harmonic"] < 0.3
    assert cone["harmonic"] > cone["secant"]


def test_yaw_moves_contact_longitudinally():
    geo = ContactGeometry(_cone_setup(0.05, 0.010))
    yaw = 0.01
    wc = geo.solve(0.0, yaw)
    right, left = wc.right[0], wc.left[0]
    # positive yaw moves the right wheel forward: x = axial * yaw, plus the lead r * tan(delta) * yaw which
    # points backwards on the right wheel and forwards on the left
    axial = 0.68 + 0.07 + right.wheel_lateral
    lead = right.rolling_radius * 0.05 * yaw
    assert right.longitudinal == pytest.approx(axial * yaw - lead, rel=2e-3)
    assert left.longitudinal == pytest.approx(-right.longitudinal, rel=1e-6)
    # first order: the rolling radius difference is unchanged by a small yaw
    assert geo.solve(0.002, yaw).rolling_radius_difference == pytest.approx(
        geo.solve(0.002).rolling_radius_difference, rel=1e-3)


def test_normal_gap_of_second_candidate(reference):
    wc = reference.solve(0.0045)  # tread contact with the gauge-corner candidate close by
    second = max(wc.candidates["right"], key=lambda p: p.gap)
    assert second.gap > 1e-6
    assert second.normal_gap == pytest.approx(second.gap * math.cos(second.contact_angle), rel=1e-12)
    assert second.to_dict()["normal_gap"] == second.normal_gap


def test_table_sorts_shifts(reference):
    tab = reference.table([0.002, 0.0, 0.001, 0.001])
    np.testing.assert_array_equal(tab.lateral_shift, [0.0, 0.001, 0.002])


def test_table_interpolation(reference):
    tab = reference.table(np.arange(0, 31) * 1e-4)
    mid = tab.at(0.00125)
    exact = reference.solve(0.00125)
    assert mid["rolling_radius"][1, 0] == pytest.approx(exact.right[0].rolling_radius, abs=2e-7)
    assert mid["roll"] == pytest.approx(exact.roll, rel=2e-2)
    np.testing.assert_allclose(tab.at(tab.lateral_shift)["gap"], tab.data["gap"], atol=0, equal_nan=True)
    with pytest.raises(InputError, match="outside the table"):
        tab.at(0.01)


def test_table_round_trip(tmp_path, reference):
    tab = reference.table([0.0, 0.004, 0.007])
    path = tmp_path / "table.npz"
    tab.save(path)
    back = ContactTable.load(path)
    np.testing.assert_array_equal(back.data["rolling_radius"], tab.data["rolling_radius"])
    df = tab.to_pandas()
    assert {"lateral_shift", "side", "slot", "gap", "rolling_radius", "contact_angle"} <= set(df.columns)
    assert (df.gap >= 0).all()


def test_no_contact_is_a_clear_error(reference):
    with pytest.raises(ContactGeometryError, match="lateral shift"):
        reference.solve(0.080)  # flange over the rail head: derailed
    with pytest.raises(InputError):
        reference.solve(0.0, yaw=0.5)


def test_wrong_kind_refused():
    with pytest.raises(InputError, match="rail profile"):
        TrackSetup(wheel=rail_50e3())


# Manchester contact benchmark (S1002 on UIC60 canted 1:40, r0 = 460 mm), case as run by CONTACT
# (eve70a/CONTACT examples/mbench_a22_*.ref_out: 10 kN per wheel, yaw 2.4 mrad per mm of shift; the positions
# are those of the elastic contact reference point) and CONTACT's rigid initial contact at 6 mm without yaw
# (doc/fig/plot_initcp.m). Columns: shift mm, right Y_tr mm, right angle deg, left Y_tr mm, dr mm.
MBENCH_A22 = [
    (2.0, 740.91, 4.62, -756.51, 0.797),
    (3.0, 739.97, 5.29, -757.24, 0.989),
    (4.0, 738.74, 6.18, -757.66, 1.230),
    (4.5, 737.89, 6.79, -757.80, 1.390),
    (5.0, 727.09, 16.64, -757.90, 3.521),
    (6.0, 725.14, 23.93, -758.02, 4.608),
    (7.0, 719.04, 60.93, -758.61, 18.693),
    (8.0, 719.83, 54.44, -758.22, 20.721),
    (10.0, 721.09, 45.79, -757.10, 23.137),
]


@pytest.fixture(scope="module")
def mbench(profiles_dir):
    setup = TrackSetup(wheel=read_profile(profiles_dir / "MBench_S1002_v3.prw"),
                       rail=read_profile(profiles_dir / "MBench_UIC60_v3.prr"), inclination=0.0,
                       nominal_radius=0.46)
    return ContactGeometry(setup)


def test_mbench_rail_placement(mbench):
    # CONTACT places the canted UIC60 origin (top of rail) 760.53 mm from the track centre
    assert mbench.sides["right"].rail_offset_y == pytest.approx(0.76053, abs=1e-5)


def test_mbench_rigid_contact_at_6mm(mbench):
    wc = mbench.solve(0.006)
    right = min(wc.candidates["right"], key=lambda p: p.gap)
    left = min(wc.candidates["left"], key=lambda p: p.gap)
    assert right.track_lateral == pytest.approx(0.7249, abs=3e-4)
    assert math.degrees(right.contact_angle) == pytest.approx(25.1, abs=1.5)
    assert left.track_lateral == pytest.approx(-0.7581, abs=1e-4)
    assert math.degrees(left.contact_angle) == pytest.approx(0.5, abs=0.1)


@pytest.mark.parametrize("shift, y_right, angle_right, y_left, dr", MBENCH_A22)
def test_mbench_a22_contact_positions(mbench, shift, y_right, angle_right, y_left, dr):
    wc = mbench.solve(shift * 1e-3, 2.4e-3 * shift)
    right = min(wc.candidates["right"], key=lambda p: p.gap)
    left = min(wc.candidates["left"], key=lambda p: p.gap)
    # rigid vs elastic (10 kN) contact: positions within 0.6 mm, angles within 1 deg, dr within 5 %
    assert right.track_lateral * 1e3 == pytest.approx(y_right, abs=0.6)
    assert math.degrees(right.contact_angle) == pytest.approx(angle_right, abs=1.0)
    assert left.track_lateral * 1e3 == pytest.approx(y_left, abs=0.6)
    assert wc.rolling_radius_difference * 1e3 == pytest.approx(dr, rel=0.05)


def test_table_slots_follow_each_contact(reference_table):
    # interpolation between neighbouring rows must never mix a tread point with a flange point
    s = reference_table.data["wheel_lateral"]
    for side in range(2):
        for slot in range(2):
            col = s[:, side, slot]
            both = np.isfinite(col[1:]) & np.isfinite(col[:-1])
            tread_to_flange = (np.maximum(col[1:], col[:-1]) > -0.020) & (np.minimum(col[1:], col[:-1]) < -0.035)
            assert not np.any(both & tread_to_flange)
    # where tread and flange candidates coexist, the tread one sits in slot 0
    two = np.isfinite(s[:, :, 1]) & np.isfinite(s[:, :, 0])
    assert np.all(s[:, :, 0][two] > s[:, :, 1][two])
