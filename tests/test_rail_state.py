"""Rail surface state: ramp-in of the irregularity, transition to the worn profile, lateral shift, files."""

import numpy as np
import pytest

from corrsim.errors import ConfigError
from corrsim.study.rail_state import LEFT, RIGHT, RailState


def test_ramp_transition_and_lateral_shift(tmp_path):
    rail = RailState(start=195.0, length=1.0, dx=1e-3, u_min=-0.01, du=1e-3, nu=21, ramp_length=0.3,
                     transition_length=0.5)
    z = 1e-5 * np.sin(2 * np.pi * np.arange(rail.nx) * rail.dx / 0.05)
    shift = np.full(rail.nx, 1e-3)
    rail.set_irregularity(LEFT, z, lateral=shift)
    # linear ramp over the first 30 cm, full irregularity after it
    np.testing.assert_allclose(rail.irregularity[LEFT][:301], z[:301] * np.arange(301) / 300, atol=1e-20)
    np.testing.assert_array_equal(rail.irregularity[LEFT][301:], z[301:])
    rail.wear[LEFT] = 2e-6
    slope = np.linspace(-0.05, 0.05, rail.nu)
    x0, dx, u0, du, dz = rail.surface_grid(slope)
    assert x0 == pytest.approx(194.5) and dx == 1e-3 and u0 == -0.01 and du == 1e-3 and dz.shape == (2, 2001, 21)
    # before the section its first worn profile comes in linearly from the design one, after it its last goes out
    # the same way: no step at either end (the wear is 2 um; at the start the irregularity and the lateral shift
    # are ramped in from zero, at the end they stand at their last values)
    first, last = -2e-6 + 0.0 * slope, z[-1] - 2e-6 - 1e-3 * slope
    np.testing.assert_allclose(dz[LEFT, 0], 0.0)
    np.testing.assert_allclose(dz[LEFT, 250], 0.5 * first, rtol=1e-12)
    np.testing.assert_allclose(dz[LEFT, 500], first, rtol=1e-12)
    np.testing.assert_allclose(dz[LEFT, 1500], last, rtol=1e-12)
    np.testing.assert_allclose(dz[LEFT, 1501], last * 499 / 500, rtol=1e-12)
    np.testing.assert_allclose(dz[LEFT, 1750], last * 250 / 500, rtol=1e-12)
    np.testing.assert_allclose(dz[LEFT, -1], 0.0)
    assert np.abs(np.diff(dz[LEFT], axis=0)).max() < 2 * np.abs(np.diff(z)).max() + 1e-12
    inside = dz[LEFT, 500 + 400]
    np.testing.assert_allclose(inside, z[400] - 2e-6 - 1e-3 * slope, rtol=1e-12)
    np.testing.assert_array_equal(dz[RIGHT], 0.0)
    path = rail.save(tmp_path / "rail.npz")
    back = RailState.load(path)
    np.testing.assert_array_equal(back.wear, rail.wear)
    np.testing.assert_array_equal(back.lateral, rail.lateral)
    assert back.nx == rail.nx and back.start == rail.start
    with pytest.raises(ConfigError, match="samples"):
        rail.set_irregularity(LEFT, z[:10])
    (tmp_path / "bad.npz").write_bytes(b"not a file")
    with pytest.raises(ConfigError, match="cannot read rail state"):
        RailState.load(tmp_path / "bad.npz")


def test_rolled_wear_has_no_step_at_the_section_ends():
    """The end nodes of the section, which only part of a contact patch passes, wear less than their neighbours
    (the reference study after 20 iterations: 30 against 85 um at the first node, 5 against 85 um at the last).
    The wheels roll on the mean worn profile plus the wear's departure from it ramped in and out over
    ramp_length, so the surface has no step there; the accumulated wear itself is kept whole, and spectra are
    taken between the ramps."""
    rail = RailState(start=195.0, length=2.0, dx=1e-3, u_min=-0.01, du=1e-3, nu=21, ramp_length=0.3,
                     transition_length=0.5)
    x = rail.x - rail.start
    wear = 85e-6 + 10e-6 * np.sin(2 * np.pi * x / 0.05)
    wear[0] = 30e-6                                   # the first node: a third of a patch passed it
    wear[-12:] *= np.linspace(1.0, 0.06, 12)          # the last 12 mm: the patch's trailing part missing
    rail.wear[LEFT] = wear[:, None] * np.ones(rail.nu)[None, :]
    stored = rail.wear.copy()
    rolled = rail.rolled_wear(LEFT)
    inside = rail.interior()
    assert inside.sum() == rail.nx - 600 and not inside[:300].any() and not inside[-300:].any()
    np.testing.assert_array_equal(rolled[inside], stored[LEFT][inside])
    mean = stored[LEFT][inside].mean(axis=0)
    np.testing.assert_allclose(rolled[0], mean, rtol=1e-12)
    np.testing.assert_allclose(rolled[-1], mean, rtol=1e-12)
    np.testing.assert_array_equal(rail.wear, stored)                 # the accumulated wear is untouched
    # the stored wear has a 55 um step at the first node and a 80 um drop over the last 12 mm; the rolled
    # surface changes per 1 mm node by no more than the sine's own slope (1.26 um) plus the ramp's share
    assert np.abs(np.diff(stored[LEFT][:, 0])).max() > 50e-6
    _, _, _, _, dz = rail.surface_grid()
    assert np.abs(np.diff(dz[LEFT, :, 0])).max() < 1.6e-6
    assert np.abs(np.diff(rolled[:, 0])).max() < 1.6e-6
    from corrsim.analysis.spectra import kept
    np.testing.assert_array_equal(kept(rail), inside)


def test_the_reevaluation_sees_the_surface_the_dynamics_rolled_on_beyond_the_ends():
    """Outside the mesh the re-evaluation's surface was the design profile: a step of the whole worn depth at
    each end of the section (after 6 iterations the reference study's leading wheelset left the last two nodes
    unworn). Extended by the dynamics' ramps it equals the dynamics' surface node for node."""
    rail = RailState(start=195.0, length=1.0, dx=1e-3, u_min=-0.01, du=1e-3, nu=21, ramp_length=0.3,
                     transition_length=0.5)
    rng = np.random.default_rng(1)
    rail.set_irregularity(LEFT, 1e-5 * rng.standard_normal(rail.nx))
    rail.wear[LEFT] = 30e-6 + 2e-6 * rng.standard_normal((rail.nx, rail.nu))
    nodes = 36
    x = rail.extended_x(nodes)
    surface = rail.extended(rail.irregularity[LEFT], nodes)[:, None] - rail.extended(rail.rolled_wear(LEFT), nodes)
    assert x.size == rail.nx + 2 * nodes and x[nodes] == rail.start
    x0, dx, _, _, dz = rail.surface_grid()
    first = int(round((x[0] - x0) / dx))
    np.testing.assert_allclose(surface, dz[LEFT, first:first + x.size], rtol=0, atol=1e-15)
    # no step at either end: across the joins and outside, the surface changes per node by less than inside
    steps = np.abs(np.diff(surface, axis=0))
    inside = steps[nodes + 1:nodes + rail.nx - 2].max()
    assert steps[:nodes + 1].max() < inside and steps[nodes + rail.nx - 2:].max() < inside
    # without a transition the outside is the design profile
    bare = RailState(start=195.0, length=1.0, dx=1e-3, nu=21, u_min=-0.01, transition_length=0.0)
    bare.wear[LEFT] = 1e-5
    np.testing.assert_array_equal(bare.extended(bare.wear[LEFT], 3)[:3], 0.0)
