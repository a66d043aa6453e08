"""Wear: Archard depth, volume-preserving mapping onto the rail mesh, and a synthetic wear loop."""

import numpy as np
import pytest

from wear import WearMesh, archard_depth, slip_distance


def test_archard_depth_per_element():
    # thesis values k = 1e-4, H = 3.4e9 Pa: 1 GPa sliding 10 um wears 2.94 nm
    assert archard_depth(1e9, 1e-5) == pytest.approx(1e-4 * 1e9 * 1e-5 / 3.4e9, rel=1e-15)
    assert archard_depth(1e9, -1e-5) == archard_depth(1e9, 1e-5)          # slip direction does not matter
    assert archard_depth(-1.0, 1e-5) == 0.0                              # no pressure, no wear
    assert slip_distance(3e-6, -4e-6) == pytest.approx(5e-6)
    from contact.errors import InputError

    with pytest.raises(InputError, match="hardness > 0"):        # the project's input error: one line, exit 2
        archard_depth(1.0, 1.0, hardness=0.0)


def test_mapping_conserves_volume():
    rng = np.random.default_rng(4)
    mesh = WearMesh(195.0, 2e-3, 501, -0.03, 1.5e-3, 41)
    total = 0.0
    for _ in range(200):
        depth = rng.uniform(0, 1e-9, (12, 9))
        xc = rng.uniform(195.05, 195.9) + 1e-3 * np.arange(12)
        yc = rng.uniform(-0.02, 0.0) + 1e-3 * np.arange(9)
        assert mesh.add(depth, xc, yc, 1e-6) == 0.0
        total += depth.sum() * 1e-6
    assert mesh.volume() == pytest.approx(total, rel=1e-12)
    # elements outside the mesh are reported, not mapped
    lost = mesh.add(np.full((2, 2), 1e-9), [10.0, 10.001], [0.0, 0.001], 1e-6)
    assert lost == pytest.approx(4e-15) and mesh.volume() == pytest.approx(total, rel=1e-12)


@pytest.mark.parametrize("cell", [(1e-3, 1e-3), (2e-3, 2e-3), (3e-3, 1e-3)])
def test_smooth_contact_wear_gives_smooth_rail_wear(cell):
    """A Gaussian wear spot on 1 mm contact elements, mapped onto rail cells of whole multiples of the element
    size at an arbitrary offset, keeps its volume and its shape: the node depths equal the Gaussian smoothed by
    the bilinear spreading (a triangle of the cell's half-width, variance cell^2 / 6 per direction) to 0.5 % of
    the peak, with no element-scale ripple. (Cells of non-integer size ratio, e.g. 1.5 mm, collect 1 or 2
    elements in turn: a +-11 % ripple at the mesh scale.)"""
    xc = 100.0 + 0.3e-3 + 1e-3 * np.arange(-30, 31)
    yc = 0.1e-3 + 1e-3 * np.arange(-20, 21)
    X, Y = np.meshgrid(xc - 100.0, yc, indexing="ij")
    width = 5e-3
    depth = 1e-9 * np.exp(-(X ** 2 + Y ** 2) / (2 * width ** 2))
    dX, dY = cell
    mesh = WearMesh(99.95 + 0.17e-3, dX, int(0.1 / dX), -0.04 + 0.41e-3, dY, int(0.08 / dY))
    mesh.add(depth, xc, yc, 1e-6)
    assert mesh.volume() == pytest.approx(depth.sum() * 1e-6, rel=1e-12)
    RX, RY = np.meshgrid(mesh.x - 100.0, mesh.y, indexing="ij")
    sx2, sy2 = width ** 2 + dX ** 2 / 6, width ** 2 + dY ** 2 / 6
    expected = 1e-9 * width ** 2 / np.sqrt(sx2 * sy2) * np.exp(-RX ** 2 / (2 * sx2) - RY ** 2 / (2 * sy2))
    assert np.max(np.abs(mesh.depth - expected)) < 0.005 * 1e-9


def test_constant_contact_gives_the_analytic_archard_depth_after_n_iterations():
    """Synthetic loop: a 10 x 8 mm patch of constant pressure and constant slip per step rolls one element per
    step over the rail; each passage wears every rail point it fully crosses by n_x k p s / H, multiplied by
    the passages per iteration; after N iterations the depth is N P n_x k p s / H."""
    p, s, dx = 1.0e9, 2.0e-6, 1e-3
    nx_c, ny_c = 10, 8
    per_step = archard_depth(np.full((nx_c, ny_c), p), np.full((nx_c, ny_c), s))
    mesh = WearMesh(0.0, 1e-3, 301, -0.02, 1e-3, 41)
    passes, iterations = 2000, 3
    for _ in range(iterations):
        passage = WearMesh(mesh.x0, mesh.dx, mesh.nx, mesh.y0, mesh.dy, mesh.ny)
        for step in range(320):
            centre = -0.01 + step * dx
            passage.add(per_step, centre + dx * (np.arange(nx_c) - (nx_c - 1) / 2),
                        -0.004 + dx * (np.arange(ny_c) + 0.5), dx * dx)
        mesh.depth += passes * passage.depth
    analytic = iterations * passes * nx_c * 1e-4 * p * s / 3.4e9
    middle = mesh.depth[50:250, 20:24]                       # fully crossed rail nodes under the patch
    np.testing.assert_allclose(middle, analytic, rtol=1e-12)
