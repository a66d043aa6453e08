"""FASTSIM: linear-theory limit, full sliding, grid convergence, CONTACT's published FASTSIM case."""

import math

import numpy as np
import pytest

from contact import InputError, fastsim, fastsim_batch, linear_creep_forces

G, NU = 8.2e10, 0.28


@pytest.mark.parametrize("a, b", [(0.005, 0.004), (0.003, 0.009), (0.008, 0.004)])
@pytest.mark.parametrize("bound", ["parabolic", "elliptic"])
def test_linear_limit_matches_kalker_linear_theory(a, b, bound):
    # FASTSIM's flexibilities are chosen so its small-creepage forces equal the linear theory (within 2 %)
    phi = 1e-6 / math.sqrt(a * b)
    for creep in ((1e-6, 0.0, 0.0), (0.0, 1e-6, 0.0), (0.0, 0.0, phi)):
        res = fastsim(a, b, 5e4, creep, 0.5, G, NU, (40, 40), bound)
        lin = linear_creep_forces(a, b, creep, G, NU)
        if creep[0]:
            assert res.fx == pytest.approx(lin.fx, rel=0.02)
        else:
            assert res.fy == pytest.approx(lin.fy, rel=0.02)
        assert res.n_slip == 0


@pytest.mark.parametrize("bound", ["parabolic", "elliptic"])
@pytest.mark.parametrize("creep", [(0.1, 0.0, 0.0), (0.0, -0.1, 0.0), (0.05, 0.05, 1.0)])
def test_full_sliding(bound, creep):
    res = fastsim(0.005, 0.004, 5e4, creep, 0.6, G, NU, (20, 20), bound)
    assert res.traction_ratio >= 0.98
    assert res.traction_ratio <= 1.0 + 1e-9


def test_forces_converge_with_grid():
    # first-order convergence (the slip bound cuts elements): the change halves with each grid doubling
    forces = [fastsim(0.008, 0.004, 82e3, (0.0, -6.25e-4, 0.625), 0.3, G, NU, (n, n)).fy
              for n in (20, 40, 80, 160, 320)]
    diffs = np.abs(np.diff(forces))
    ratios = diffs[:-1] / diffs[1:]
    assert np.all((ratios > 1.4) & (ratios < 3.0))
    assert diffs[-1] / abs(forces[-1]) < 1e-3


def test_contact_fastsim_reference_case():
    # CONTACT (eve70a/CONTACT examples/fastsim.ref_out), a = 8, b = 4 mm, N = 82 kN, mu = 0.3,
    # eta = -6.25e-4, phi = 0.625 1/m: FASTSIM with elliptic traction bound on a 220 x 220 grid gives
    # Fy = -1.465e4 N, Mz = -45.30 N m.
    res = fastsim(0.008, 0.004, 82e3, (0.0, -6.25e-4, 0.625), 0.3, G, NU, (220, 220), "elliptic")
    assert res.fy == pytest.approx(-1.465e4, rel=0.01)
    assert res.mz == pytest.approx(-45.30, rel=0.02)


def test_symmetries():
    base = fastsim(0.005, 0.004, 5e4, (0.001, 0.002, 0.0), 0.6, G, NU, (20, 20))
    flipped = fastsim(0.005, 0.004, 5e4, (-0.001, -0.002, 0.0), 0.6, G, NU, (20, 20))
    assert flipped.fx == pytest.approx(-base.fx) and flipped.fy == pytest.approx(-base.fy)


def test_fields_consistent_with_totals():
    res = fastsim(0.005, 0.004, 5e4, (-0.002, 0.005, 0.5), 0.6, G, NU, (20, 16), fields=True)
    f = res.fields
    assert int(f["slipping"].sum()) == res.n_slip
    assert res.n_adhesion + res.n_slip == res.n_contact == 320
    slip = f["slipping"]
    mag = np.hypot(f["traction_x"], f["traction_y"])
    # Coulomb: traction at the bound in slip, below it in adhesion
    assert np.allclose(mag[slip], 0.6 * f["pressure"][slip], rtol=1e-9)
    assert np.all(mag[~slip] <= 0.6 * f["pressure"][~slip] * (1 + 1e-12))
    # slip opposes the traction (exactly only where L1 = L2, a FASTSIM property)
    dot = f["traction_x"] * f["slip_x"] + f["traction_y"] * f["slip_y"]
    assert np.all(dot[slip] < 0)
    dx = f["x"][:, :1] - f["x"][:, 1:2]  # element length of each strip
    area = dx * (2 * 0.004 / 16)
    assert np.sum(f["traction_x"] * area) == pytest.approx(res.fx, rel=1e-9)
    assert np.sum(f["pressure"] * area) == pytest.approx(5e4, rel=1e-9)
    assert len(res.to_pandas()) == 320


def test_batch_equals_single():
    a = np.array([0.005, 0.003, 0.008, 0.0])
    b = np.array([0.004, 0.006, 0.004, 0.004])
    n = np.array([5e4, 3e4, 8e4, 5e4])
    xi, eta, phi, mu = -0.002, np.array([0.005, -0.001, 0.0, 0.001]), 0.5, 0.4
    fx, fy, mz = fastsim_batch(a, b, n, xi, eta, phi, mu, G, NU, (12, 10))
    for i in range(3):
        single = fastsim(a[i], b[i], n[i], (xi, eta[i], phi), mu, G, NU, (12, 10))
        assert (fx[i], fy[i], mz[i]) == pytest.approx((single.fx, single.fy, single.mz), rel=1e-12)
    assert fx[3] == fy[3] == mz[3] == 0.0  # no contact


@pytest.mark.parametrize("kwargs", [dict(friction=-0.1), dict(normal_force=-1.0), dict(grid=(0, 10)),
                                    dict(traction_bound="square"), dict(poisson_ratio=0.5)])
def test_bad_input(kwargs):
    args = dict(a=0.005, b=0.004, normal_force=5e4, creepages=(0, 0, 0), friction=0.3, shear_modulus=G,
                poisson_ratio=NU)
    args.update(kwargs)
    with pytest.raises(InputError):
        fastsim(**args)
