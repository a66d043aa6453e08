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
