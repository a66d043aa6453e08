"""Profiles: analytic S1002 and 50E3, readers, spline quality, bad files."""

import math

import numpy as np
import pytest

from contact import ProfileError, Profile, rail_50e3, read_profile, wheel_s1002
from contact.profiles import HEAD_50E3, HEAD_60E1, rail_head_arcs, rail_head_points, s1002_height_mm


def test_s1002_matches_manchester_table_within_0p01_mm(profiles_dir):
    table = read_profile(profiles_dir / "MBench_S1002_v3.prw")
    wheel = wheel_s1002()
    assert table.kind == "wheel"
    inside = (table.points_lateral >= wheel.lateral_min) & (table.points_lateral <= wheel.lateral_max)
    assert inside.sum() >= 395
    diff = wheel.height(table.points_lateral[inside]) - table.points_height[inside]
    assert np.max(np.abs(diff)) < 1e-5  # 0.01 mm


def test_s1002_landmarks():
    # EN 13715: F(0) = 0 on the taping line, flange tip F(-55) = 28 mm, sections join continuously
    assert s1002_height_mm(np.array([0.0]))[0] == pytest.approx(0.0, abs=1e-12)
    assert s1002_height_mm(np.array([-55.0]))[0] == pytest.approx(28.0, abs=1e-6)
    joins = np.array([32.15796, -26.0, -35.0, -38.426669071, -39.764473993, -49.662510381, -62.764705882])
    eps = 1e-9
    jump = s1002_height_mm(joins + eps) - s1002_height_mm(joins - eps)
    assert np.max(np.abs(jump)) < 2e-4  # mm, as stated in s1002.md


def test_readers_read_shipped_files_and_agree(profiles_dir):
    prr = read_profile(profiles_dir / "MBench_UIC60_v3.prr")
    ban = read_profile(profiles_dir / "MBench_UIC60_v3.ban")
    assert prr.kind == "rail" and ban.kind == "rail"
    assert prr.points_lateral.size == 495 and ban.points_lateral.size == 495
    np.testing.assert_allclose(ban.points_lateral, prr.points_lateral, atol=1e-9)
    np.testing.assert_allclose(ban.points_height, prr.points_height, atol=1e-9)
    # canted UIC60: top of rail at the file origin, the gauge side (-y) steeper than the field side
    assert prr.height(np.array([0.0]))[0] == pytest.approx(0.0, abs=5e-6)
    assert abs(prr.slope(np.array([-0.0432]))[0]) > abs(prr.slope(np.array([0.0295]))[0])


def test_prw_read_as_rail_is_refused(profiles_dir):
    with pytest.raises(ProfileError, match="wheel profile"):
        read_profile(profiles_dir / "MBench_S1002_v3.prw", kind="rail")


def test_50e3_head_geometry():
    rail = rail_50e3()
    # crown, second arc and corner radii
    for u, radius in ((0.0, 0.300), (0.005, 0.300), (0.015, 0.080), (-0.020, 0.080), (0.030, 0.013)):
        assert rail.curvature(np.array([u]))[0] == pytest.approx(1.0 / radius, rel=1e-4)
    # the 1:20 side begins about 14.2 mm below the crown at half-width about 35.0 mm (rail_50E3.md)
    u, v = rail_head_points(HEAD_50E3)
    side = (u > 0) & (np.abs(np.gradient(v, u) + 20.0) < 1e-6)
    assert u[side][0] == pytest.approx(0.0350, abs=2e-4)
    assert -v[side][0] == pytest.approx(0.0142, abs=2e-4)


@pytest.mark.parametrize("head", [HEAD_50E3, HEAD_60E1])
def test_rail_head_arcs_join_tangentially(head):
    arcs, side_start = rail_head_arcs(head)
    ends = [c + r * np.array([math.cos(a1), math.sin(a1)]) for c, r, a0, a1 in arcs]
    starts = [c + r * np.array([math.cos(a0), math.sin(a0)]) for c, r, a0, a1 in arcs]
    for k in range(2):
        # the joint lies on both arcs and both centres lie on its normal: equal tangents
        np.testing.assert_allclose(ends[k], starts[k + 1], atol=1e-12)
        n1 = (ends[k] - arcs[k][0]) / arcs[k][1]
        n2 = (starts[k + 1] - arcs[k + 1][0]) / arcs[k + 1][1]
        np.testing.assert_allclose(n1, n2, atol=1e-12)
    # the published joint positions: crown to second arc at crown_half_width, second to corner arc at
    # second_half_width; the side starts with slope 1:20 where the corner arc ends
    assert ends[0][0] == pytest.approx(head.crown_half_width, abs=1e-12)
    assert ends[1][0] == pytest.approx(head.second_half_width, abs=1e-12)
    c3, r3, _, a3 = arcs[2]
    tangent = np.array([math.sin(a3), -math.cos(a3)])  # clockwise tangent, going down the side
    assert tangent[0] / -tangent[1] == pytest.approx(head.side_slope, rel=1e-12)
    np.testing.assert_allclose(side_start, ends[2], atol=1e-12)


def test_50e3_profile_slope_continuous_across_joints():
    rail = rail_50e3()
    for uj in (HEAD_50E3.crown_half_width, HEAD_50E3.second_half_width, 0.0350026):
        for sign in (1.0, -1.0):
            left, right = rail.slope(sign * np.array([uj - 1e-6, uj + 1e-6]))
            # a tangent joint changes the slope only by curvature x 2 um (< 2e-4 for R13)
            assert abs(left - right) < 2e-4 * (1 + abs(left)) ** 3


def test_csv_round_trip(tmp_path):
    wheel = wheel_s1002()
    s = np.linspace(-0.06, 0.05, 600)
    path = tmp_path / "wheel.csv"
    path.write_text("lateral_mm,height_mm\n" + "\n".join(f"{a * 1e3:.6f},{b * 1e3:.6f}"
                                                       for a, b in zip(s, wheel.height(s))))
    back = read_profile(path, kind="wheel")
    probe = np.linspace(-0.055, 0.045, 97)
    np.testing.assert_allclose(back.height(probe), wheel.height(probe), atol=2e-6)


def test_mirror_and_rotation():
    rail = rail_50e3()
    mirrored = rail.transformed(mirror=True)
    y = np.linspace(-0.03, 0.03, 31)
    np.testing.assert_allclose(mirrored.height(y), rail.height(-y), atol=1e-9)
    rotated = rail.transformed(angle=math.atan(1 / 40))
    # a rotation leaves the curvature at the crown top unchanged
    top = rotated.points_lateral[np.argmax(rotated.points_height)]
    assert rotated.curvature(np.array([top]))[0] == pytest.approx(1 / 0.3, rel=1e-3)


def test_outside_profile_gives_nan():
    rail = rail_50e3()
    assert np.isnan(rail.height(np.array([0.05]))[0])


@pytest.mark.parametrize("text, match", [
    ("0,0\n1,0.1\n0.5,0.2\n2,0.3\n3,0.4\n", "not strictly monotone"),
    ("0,0\n1,1\n", "at least 4 points"),
    ("lateral,height\n", "no numeric rows"),
    ("0,0\n1,0\nabc\n2,0\n3,0\n", "not two numbers"),
])
def test_bad_csv_files(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ProfileError, match=match):
        read_profile(path, kind="rail")


def test_missing_and_unknown_files(tmp_path):
    with pytest.raises(ProfileError, match="not found"):
        read_profile(tmp_path / "nope.prr")
    other = tmp_path / "p.xyz"
    other.write_text("1 2\n")
    with pytest.raises(ProfileError, match="unknown profile format"):
        read_profile(other)
    empty = tmp_path / "e.prr"
    empty.write_text("header.begin\n type = 0\nheader.end\n")
    with pytest.raises(ProfileError, match="no point.begin"):
        read_profile(empty)


def test_profile_rejects_nan():
    with pytest.raises(ProfileError, match="NaN"):
        Profile([0, 1, 2, np.nan], [0, 0, 0, 0], "rail")


def test_dense_table_matches_the_spline():
    from contact import rail_50e3, wheel_s1002

    rng = np.random.default_rng(0)
    for prof in (wheel_s1002(), rail_50e3()):
        y = rng.uniform(prof.lateral_min, prof.lateral_max, 20000)
        h, sl = prof.height_slope(y)
        h_ref, sl_ref, _ = prof.evaluate(y)
        assert np.max(np.abs(h - h_ref)) < 2e-9
        assert np.max(np.abs(sl - sl_ref)) < 1e-4
        assert np.isnan(prof.height_slope(np.array([prof.lateral_max + 1e-3]))[0]).all()


def _table_height_slope(profile, y):
    """The dense table's interpolation written with numpy (the compiled loop's specification)."""
    y0, step, h, sl = profile.height_table()
    f = (y - y0) / step
    inside = (f >= 0.0) & (f <= h.size - 1)
    i = np.clip(f.astype(np.int64), 0, h.size - 2)
    w = np.clip(f - i, 0.0, 1.0)
    height = np.where(inside, h[i] + w * (h[i + 1] - h[i]), np.nan)
    slope = np.where(inside, sl[i] + w * (sl[i + 1] - sl[i]), np.nan)
    steep = np.abs(slope) > 0.5
    exact_h, exact_sl, _ = profile.evaluate(y[steep])
    height[steep], slope[steep] = exact_h, exact_sl
    return height, slope


@pytest.mark.parametrize("make", [rail_50e3, wheel_s1002])
def test_height_slope_table_is_the_numpy_interpolation_bit_for_bit(make):
    profile = make()
    rng = np.random.default_rng(5)
    y = np.concatenate([rng.uniform(profile.lateral_min - 0.005, profile.lateral_max + 0.005, 20000),
                        [profile.lateral_min, profile.lateral_max]])
    height, slope = profile.height_slope(y)
    expected = _table_height_slope(profile, y)
    assert np.isnan(height).sum() > 100 and np.count_nonzero(np.abs(slope) > 0.5) > 10
    np.testing.assert_array_equal(height, expected[0])
    np.testing.assert_array_equal(slope, expected[1])
    h0, s0 = profile.height_slope(0.0)
    assert np.shape(h0) == () and h0 == profile.height_slope(np.zeros(1))[0][0]
