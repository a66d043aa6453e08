"""3D wheel and rail surfaces: the undeformed distance and the patch shift on a corrugated rail."""

import math

import numpy as np
import pytest

from contact import InputError, Profile, rail_50e3, wheel_s1002
from contact.kalker import Grid, KalkerSolver
from contact.surface import RailSurface, WheelPose, undeformed_distance, wheel_surface_height

R0 = 0.4125


def test_wheel_surface_is_a_revolved_profile():
    wheel = wheel_s1002()
    s = np.array([-0.01, 0.0, 0.02])
    x = np.array([0.0, 0.005, -0.01])
    z = wheel_surface_height(wheel, R0, WheelPose((0.0, 0.0, R0)), x, s)
    r = R0 + wheel.height(s)
    np.testing.assert_allclose(z, R0 - np.sqrt(r**2 - x**2), atol=1e-12)


def test_roll_and_yaw_of_a_cone_are_exact():
    # cone F = -lam S: under roll phi the bottom line (theta = 0) is y = S cos + r sin, z = S sin - r cos
    lam, phi = 0.05, 2e-3
    s = np.linspace(-0.05, 0.05, 201)
    cone = Profile(s, -lam * s, "wheel", "cone")
    y = np.array([-0.02, 0.0, 0.015])
    z = wheel_surface_height(cone, R0, WheelPose((0.0, 0.0, R0), roll=phi), np.zeros(3), y)
    c, sn = math.cos(phi), math.sin(phi)
    S = (y - R0 * sn) / (c - lam * sn)
    np.testing.assert_allclose(z, R0 + S * sn - (R0 - lam * S) * c, atol=1e-12)
    # a yawed cone: along a line of constant y the lowest point moves forwards or backwards by the contact
    # point lead and sinks by r (1 - cos theta), tan(theta) = lam sin(yaw) (equivalent-profile result)
    x = np.linspace(-0.01, 0.01, 2001)
    zy = wheel_surface_height(cone, R0, WheelPose((0.0, 0.0, R0), yaw=0.01), x, np.full_like(x, 0.01))
    z0 = wheel_surface_height(cone, R0, WheelPose((0.0, 0.0, R0)), x, np.full_like(x, 0.01))
    # (minus the rise from reading the cone at S = y / cos(yaw) instead of S = y)
    theta = math.atan(lam * math.sin(0.01))
    drop = (R0 - lam * 0.01) * (1 - math.cos(theta)) - lam * 0.01 * (1 / math.cos(0.01) - 1)
    assert zy.min() == pytest.approx(z0.min() - drop, abs=2e-9)
    # position of that lowest point: the circle's centre moves to x = -S sin(yaw), the contact point leads it
    # by r sin(theta) cos(yaw) (contact.geometry uses the same equivalent-profile relations)
    lead = (R0 - lam * 0.01) * math.sin(theta) * math.cos(0.01) - 0.01 * math.sin(0.01)
    assert x[np.argmin(zy)] == pytest.approx(lead, abs=2e-5)


def test_the_compiled_height_is_the_spline_newton_whatever_the_order_of_the_points():
    """The compiled wheel height (the re-evaluation's) starts each point's Newton from its neighbour's solution
    and stops at 1e-12 m: on a yawed, rolled S1002 over a 24 x 36 mm grid reaching the flange root, it equals the
    spline version (8 iterations from the unrotated wheel) to the dense table's 0.05 um, the same points in
    reverse order give the same heights to 1e-12 m, and each point converged in at most 4 iterations."""
    from contact.kalker import Grid
    from contact.surface import HEIGHT_MAX_ITERATIONS, HEIGHT_TOLERANCE, rotation_matrix, wheel_height_kernel

    wheel = wheel_s1002()
    X, S = Grid.covering(-0.012, 0.012, -0.018, 0.018, 0.001).mesh()
    pose = WheelPose((0.001, -0.004, R0 + 0.001), yaw=0.012, roll=-0.03)
    x, y = X + 0.003, S - 0.02
    fast = wheel_surface_height(wheel, R0, pose, x, y, fast=True)
    spline = wheel_surface_height(wheel, R0, pose, x, y, iterations=8)
    assert np.all(np.isfinite(fast))
    np.testing.assert_allclose(fast, spline, rtol=0, atol=5e-8)
    y0, step, table_h, table_sl = wheel.height_table()
    out = np.empty(x.size)
    worst = wheel_height_kernel(x.ravel()[::-1].copy(), y.ravel()[::-1].copy(), np.asarray(pose.centre, float),
                                rotation_matrix(pose.yaw, pose.roll), y0, step, table_h, table_sl, R0,
                                HEIGHT_MAX_ITERATIONS, HEIGHT_TOLERANCE, out)
    np.testing.assert_allclose(out[::-1], fast.ravel(), rtol=0, atol=1e-12)
    assert 1 <= worst <= 4


def test_undeformed_distance_on_smooth_rail_is_hertzian():
    rail = RailSurface(rail_50e3())
    wheel = wheel_s1002()
    grid = Grid.covering(-4.25e-3, 4.25e-3, -4.25e-3, 4.25e-3, 0.5e-3)  # 17 x 17, one element centred
    h = undeformed_distance(rail, wheel, R0, WheelPose((0.0, 0.0, R0)), grid, origin=(0.0, 0.0))
    X, Y = grid.mesh()
    # along the rolling direction: the wheel circle, h = x^2 / (2 r0) + ...
    along = h[:, grid.ny // 2] - h[grid.nx // 2, grid.ny // 2]
    np.testing.assert_allclose(along, X[:, 0] ** 2 / (2 * R0), rtol=1e-3, atol=1e-12)


def test_corrugation_shifts_the_patch_towards_the_peaks():
    # 45 mm wavelength, 0.1 mm amplitude: geometrically the contact moves by up to r0 * 2 pi A / lambda = 5.8 mm
    # (the seed thesis: about 5.5 mm); the normal problem with force control follows it.
    rail_p = rail_50e3().transformed(angle=math.atan(1 / 40))
    x_rail = np.linspace(-0.2, 0.2, 2001)
    rail = RailSurface(rail_p, x_rail, 1e-4 * np.sin(2 * math.pi * x_rail / 0.045))
    wheel = wheel_s1002()
    grid = Grid.covering(-20e-3, 20e-3, -7e-3, 7e-3, 1e-3)
    solver = KalkerSolver(grid, 8.2e10, 0.28, 0.6)
    X, _ = grid.mesh()
    shifts, peaks = [], []
    for pos in np.arange(0.0, 0.045, 0.0015):
        h = undeformed_distance(rail, wheel, R0, WheelPose((pos, 0.0, R0)), grid, origin=(pos, -0.011))
        res = solver.solve(h, 5e4, "normal")
        shifts.append((res.pressure * X).sum() / res.pressure.sum())
        peaks.append(res.max_pressure)
    geometric = R0 * 1e-4 * 2 * math.pi / 0.045
    assert max(np.abs(shifts)) == pytest.approx(geometric, rel=0.1)
    # towards the peaks: the patch moves forwards where the rail rises ahead of the axle
    positions = np.arange(0.0, 0.045, 0.0015)
    slope = np.cos(2 * math.pi * positions / 0.045)
    clear = np.abs(slope) > 0.3
    assert np.all(np.sign(np.array(shifts)[clear]) == np.sign(slope[clear]))
    assert max(peaks) / min(peaks) > 1.3  # the pressure varies strongly along the corrugation


def test_height_on_a_grid_equals_the_pointwise_height():
    """The re-evaluation's tensor-grid evaluation (profile per column, irregularity per row, bilinear wear)
    equals the pointwise one, inside the wear mesh, on its edges and beyond it (no wear there)."""
    rng = np.random.default_rng(3)
    x = np.linspace(0.0, 0.2, 201)
    wear_y = np.linspace(-0.02, 0.02, 41)
    rail = RailSurface(rail_50e3(), x, 1e-5 * rng.normal(size=x.size), 1e-5 * rng.random((x.size, wear_y.size)),
                       wear_y)
    xs = np.concatenate([[-0.01, 0.0, 0.2, 0.21], rng.uniform(0.0, 0.2, 20)])
    ys = np.concatenate([[-0.03, -0.02, 0.02, 0.025], rng.uniform(-0.02, 0.02, 30)])
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    np.testing.assert_allclose(rail.height_on_grid(xs, ys), rail.height(X, Y), rtol=0, atol=1e-15)
    plain = RailSurface(rail_50e3())
    np.testing.assert_allclose(plain.height_on_grid(xs, ys), plain.height(X, Y), rtol=0, atol=1e-15)


def test_bad_surfaces():
    with pytest.raises(InputError, match="rail profile"):
        RailSurface(wheel_s1002())
    with pytest.raises(InputError, match="increase"):
        RailSurface(rail_50e3(), [0.0, 0.0, 1.0], [0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="NaN"):
        RailSurface(rail_50e3(), [0.0, 1.0], [0.0, np.nan])
    rail = RailSurface(rail_50e3())
    grid = Grid.covering(-4e-3, 4e-3, -60e-3, 60e-3, 1e-3)
    with pytest.raises(InputError, match="beyond"):
        undeformed_distance(rail, wheel_s1002(), R0, WheelPose((0.0, 0.0, R0)), grid)


def test_compiled_irregularity_is_scipys_spline_bit_for_bit():
    rng = np.random.default_rng(3)
    x = 195.0 + np.arange(10001) * 1e-3
    rail = RailSurface(rail_50e3(), x, 1e-5 * rng.normal(size=x.size))
    at = np.concatenate([rng.uniform(194.9, 205.1, 20000), x[::7], [x[0], x[-1]]])
    inside = (at >= x[0]) & (at <= x[-1])
    expected = np.where(inside, rail.irregularity_spline(np.clip(at, x[0], x[-1])), 0.0)
    assert np.count_nonzero(~inside) > 100
    np.testing.assert_array_equal(rail.vertical_irregularity(at), expected)
    assert rail.vertical_irregularity(np.float64(200.0)).shape == ()
