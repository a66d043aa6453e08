"""The compiled multi-point contact search against the rigid contact geometry, and its Hertz table."""

import math

import numpy as np
import pytest

from contact import TrackSetup, hertz_from_curvatures
from contact.geometry import ContactGeometry
from contact.search import (HERTZ_TABLE, MAX_PATCHES, P_ANGLE, P_GAP, P_PEN, P_RADIUS, P_S, P_U, P_X, P_Y, P_Z,
                            PATCH_FIELDS, SearchTables, hertz_unit, wheel_patches)


@pytest.fixture(scope="module")
def reference():
    setup = TrackSetup()
    return ContactGeometry(setup), {side: SearchTables.of(setup, side) for side in ("left", "right")}


def _patches(tables, shift, vertical, roll, yaw):
    out = np.zeros((MAX_PATCHES, len(PATCH_FIELDS)))
    t = tables
    n = wheel_patches(t.wheel, t.s0, t.ds, t.taping_y, t.rail, t.y0, t.dy, shift, vertical, roll, yaw, 20, 1e-7,
                      1e-2, out)
    return out[:n]


@pytest.mark.parametrize("yaw", [-0.02, -0.0135, 0.0, 0.01])
def test_search_finds_the_rigid_contact_points(reference, yaw):
    """At the rigid-contact pose of ContactGeometry (S1002 on 50E3, 1:40) the search's deepest patch on each
    wheel is that module's carrying point: S and u within 1 um, gap 0 within 0.1 um, lead within 20 um and radius
    within 1 um (the search interpolates the wheel's slope and radius linearly between its 0.05 mm samples)."""
    geo, tables = reference
    for shift in np.linspace(-0.009, 0.009, 37):
        wc = geo.solve(float(shift), yaw)
        for side in ("left", "right"):
            local = geo._local(side, float(shift), wc.roll, yaw)
            found = _patches(tables[side], local[0], wc.vertical, local[1], local[2])
            p = min(wc.candidates[side], key=lambda q: q.gap)
            best = found[np.argmin(found[:, P_GAP])]
            assert best[P_S] == pytest.approx(p.wheel_lateral, abs=1e-6)
            assert best[P_U] == pytest.approx(p.rail_lateral, abs=1e-6)
            assert best[P_GAP] == pytest.approx(0.0, abs=1e-7)
            assert best[P_X] == pytest.approx(p.longitudinal, abs=2e-5)
            # the angle interpolates the rail table (every 10 um of y): up to 4e-5 rad on the 70 deg gauge corner
            assert best[P_ANGLE] == pytest.approx(p.contact_angle, abs=1e-4)
            # the radius interpolates the 0.05 mm samples linearly: h^2 F'' / 8 < 1 um on the flange's 12 mm arc
            assert best[P_RADIUS] == pytest.approx(p.rolling_radius, abs=1e-6)


def test_every_patch_lies_on_both_profiles_across_the_flange_jump(reference):
    """Between 6.2 mm (flange root, 29 deg) and 6.3 mm (flange, 70 deg) the carrying point jumps; the search
    returns only points on both profiles: each patch's wheel point (S) and rail point (u) are one point of the
    track cross-section apart by exactly the patch's gap, and its angle is the rail's slope angle at u."""
    geo, tables = reference
    setup = geo.setup
    beta = math.atan(setup.inclination)
    sg = geo.sides["right"]
    angles = []
    for shift in np.linspace(0.0060, 0.0066, 61):
        wc = geo.solve(float(shift))
        found = _patches(tables["right"], float(shift), wc.vertical, wc.roll, 0.0)
        for p in found:
            # the rail point at u, placed in the track as the geometry places it
            z_u = float(setup.rail.height(np.array([p[P_U]]))[0])
            y_r = math.cos(beta) * p[P_U] - math.sin(beta) * z_u + sg.rail_offset_y
            z_r = math.sin(beta) * p[P_U] + math.cos(beta) * z_u + sg.rail_offset_z
            assert y_r == pytest.approx(p[P_Y], abs=2e-6)
            # (y within 2 um on slopes up to 2.7: the vertical gap within 1 um)
            assert p[P_Z] - z_r == pytest.approx(p[P_GAP], abs=1e-6)
            slope = float(setup.rail.slope(np.array([p[P_U]]))[0])
            assert p[P_ANGLE] == pytest.approx(math.atan(slope) + beta, abs=1e-4)
            if p[P_GAP] < 1e-7:
                angles.append(p[P_ANGLE])
    angles = np.array(angles)
    # the carrying point climbs the flange root (0.42 -> 0.68 rad) and then jumps onto the flange (above 1.1 rad):
    # no carrying point lies between, where the shift-table interpolation put the leading wheelset (1.03 rad)
    assert not np.any((angles > 0.75) & (angles < 1.1)) and np.any(angles > 1.1) and np.any(angles < 0.55)


def test_two_patches_where_the_gap_has_two_minima(reference):
    """At 5 mm shift the gap of S1002 on 50E3 (1:40) has two minima, on the gauge corner and at the flange root;
    pressed 0.1 mm into the rail, the wheel loads both, each with its own penetration and contact angle (tread
    side first): one table point per wheel could not."""
    geo, tables = reference
    wc = geo.solve(0.005)
    found = _patches(tables["right"], 0.005, wc.vertical - 1e-4, wc.roll, 0.0)
    loaded = found[found[:, P_GAP] < 0]
    assert len(loaded) == 2
    assert np.all(np.diff(loaded[:, P_S]) < -2e-3)            # ordered from the tread to the flange, 10 mm apart
    assert loaded[0, P_ANGLE] == pytest.approx(0.133, abs=0.01) and loaded[1, P_ANGLE] == pytest.approx(0.30, abs=0.01)
    assert loaded[1, P_GAP] == pytest.approx(-1e-4, abs=1e-6)   # the carrying point: penetration = the pressing


@pytest.mark.parametrize("A, B", [(0.8464, 2.406), (5.0, 0.6), (1.2, 1.2), (0.5, 300.0), (0.5, 2000.0)])
def test_hertz_table_matches_hertz(A, B):
    hz = hertz_from_curvatures(A, B, 1.0, 8.2e10, 0.28)
    a, b, delta = hertz_unit(A, B, hz.combined_modulus, HERTZ_TABLE)
    assert a == pytest.approx(hz.a, rel=1e-7) and b == pytest.approx(hz.b, rel=1e-7)
    assert delta == pytest.approx(hz.approach, rel=1e-7)


def _wheel_force(tables, geo, shift, press=8e-5):
    """Sum over a wheel's patches of (normal penetration)^1.5 (proportional to the Hertz force) at the rigid pose
    of ``shift`` pressed ``press`` (m) into the rails."""
    wc = geo.solve(float(shift))
    found = _patches(tables, float(shift), wc.vertical - press, wc.roll, 0.0)
    normal = np.maximum(found[:, P_PEN], 0.0) * np.cos(found[:, P_ANGLE])
    return float(np.sum(normal ** 1.5)), found


def test_a_pressed_flange_contact_is_never_lost(reference):
    """Over the flange range (6.0-7.5 mm, every 0.01 mm) a wheel pressed 80 um into its rail always has a
    loaded patch: a flange minimum near the end of the rail table is a minimum, not an edge artefact."""
    geo, tables = reference
    for shift in np.arange(0.0060, 0.0075, 1e-5):
        force, found = _wheel_force(tables["right"], geo, shift)
        assert force > 0 and np.any(found[:, P_PEN] > 7e-5), shift


@pytest.mark.parametrize("lo, hi", [(-0.0012, -0.0002), (0.0040, 0.0055)])
def test_patches_appear_and_vanish_without_force_jumps(reference, lo, hi):
    """Where the gap has minima that appear, merge and exchange (the conformal tread near the centre, the gauge
    corner and flange root), the wheel's force changes continuously with the shift: every 2 um by less than
    5 % (one connected region's penetration above the hump is counted once, shared by depth)."""
    geo, tables = reference
    forces = np.array([_wheel_force(tables["right"], geo, s)[0] for s in np.arange(lo, hi, 2e-6)])
    assert np.max(np.abs(np.diff(forces))) < 0.05 * forces.mean()
    assert forces.min() > 0.5 * forces.mean()


def _band_wheel(p1: float, p2: float, hump: float, sigma: float = 1e-3):
    """A wheel over a flat rail whose gap has a flat conformal band pressed ``hump`` (m) into the rail and two
    minima in it, ``p1`` and ``p2`` (m) below the band, 4 mm apart; the gap rises outside |S| > 3 mm."""
    ds, R = 5e-5, 0.45
    s = np.arange(-0.008, 0.008 + ds / 2, ds)
    outside = np.maximum(np.abs(s) - 3e-3, 0.0)
    a = -1e3 * outside ** 2 + p1 * np.exp(-((s + 2e-3) / sigma) ** 2) + p2 * np.exp(-((s - 2e-3) / sigma) ** 2)
    wheel = np.column_stack([R + a, np.gradient(a, ds), np.gradient(np.gradient(a, ds), ds)])
    y = np.arange(-0.02, 0.02, 1e-5)
    rail = np.column_stack([np.zeros_like(y), np.zeros_like(y), np.zeros_like(y), y])
    out = np.zeros((MAX_PATCHES, len(PATCH_FIELDS)))
    n = wheel_patches(np.ascontiguousarray(wheel), float(s[0]), ds, 0.0, np.ascontiguousarray(rail), float(y[0]),
                      1e-5, 0.0, R - hump, 0.0, 0.0, 20, 1e-7, 1e-2, out)
    return out[:n]


def test_a_patch_born_in_a_conformal_band_carries_nothing():
    """In a conformal band (the flange-root arc of S1002 on the gauge corner of 50E3: both R13) the band's
    penetration above the hump is shared by the minima's depths below it, which are tiny. A minimum is kept only
    once it lies ``prominence`` (0.1 um) below the hump, so the shares count the depth beyond that: a second
    minimum born while the first is itself barely below the hump takes no share at birth. Counted from the hump,
    a minimum born at 0.1 um beside one 0.3 um deep took a quarter of the band's 50 um at once, and the
    leading wheelset's high-rail contact at 123.4-125.4 m of the reference curve (mu 0.6) cycled between one
    patch of 44-160 kN and two of 17-84 kN in total every 1.32 ms."""
    hump, p1, prominence = 50e-6, 0.3e-6, 1e-7

    def force(p2):
        found = _band_wheel(p1, p2, hump)
        loaded = found[found[:, P_PEN] > 0]
        return float(np.sum(loaded[:, P_PEN] ** 1.5)), len(loaded)

    # where the second minimum is born (its depth below the sampled hump reaches the prominence): bisection
    lo, hi = 0.5 * prominence, 2.0 * prominence
    assert (force(lo)[1], force(hi)[1]) == (1, 2)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if force(mid)[1] == 1 else (lo, mid)
    assert abs(lo - prominence) < 0.1 * prominence
    (before, _), (after, _) = force(lo), force(hi)
    # at birth the force proxy sum(pen^1.5) moves by a share of 0.1 nm / 0.2 um of the band's 50 um: < 0.1 %
    # (counted from the hump, before the fix, it moved by 20 %)
    assert after == pytest.approx(before, rel=1e-3)
    # and two equally deep minima share alike
    found = _band_wheel(0.5e-6, 0.5e-6, hump)
    assert found[0, P_PEN] == pytest.approx(found[1, P_PEN], rel=1e-3)
