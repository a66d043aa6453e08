"""Hertz: published check values (../shared/reference/hertz_and_fastsim.md) and round trips."""

import math

import numpy as np
import pytest

from contact import InputError, hertz_from_curvatures, hertz_from_semi_axes
from contact.hertz import combined_modulus

REL = 5e-3  # 0.5 % as required


def test_ellipse_check_values():
    # A = 1, B = 3 1/m, N = 50 kN, G = 82 GPa, nu = 0.28 -> a 6.4634 mm, b 3.1194 mm, p0 1184.05 MPa, 0.07097 mm
    h = hertz_from_curvatures(1.0, 3.0, 50e3, 82e9, 0.28)
    assert h.a == pytest.approx(6.4634e-3, rel=REL)
    assert h.b == pytest.approx(3.1194e-3, rel=REL)
    assert h.max_pressure == pytest.approx(1184.05e6, rel=REL)
    assert h.approach == pytest.approx(0.07097e-3, rel=REL)


def test_sphere_check_values():
    # R = 50 mm on a flat, G = 200 MPa, nu = 0.42, N = 9.1954 N -> a 1.000 mm, delta 0.0200 mm, p0 4.39 MPa
    radius = 0.05
    h = hertz_from_curvatures(1 / (2 * radius), 1 / (2 * radius), 9.1954, 200e6, 0.42)
    assert h.a == pytest.approx(1.000e-3, rel=REL)
    assert h.b == pytest.approx(1.000e-3, rel=REL)
    assert h.approach == pytest.approx(0.0200e-3, rel=REL)
    assert h.max_pressure == pytest.approx(4.39e6, rel=REL)
    # closed form of the sphere: a = (3 N R / 4 E*)^(1/3), delta = a^2 / R
    estar = combined_modulus(200e6, 0.42)
    assert h.a == pytest.approx((3 * 9.1954 * radius / (4 * estar)) ** (1 / 3), rel=1e-9)
    assert h.approach == pytest.approx(h.a**2 / radius, rel=1e-9)


def test_near_circle_is_continuous():
    base = hertz_from_curvatures(10.0, 10.0, 1e3, 82e9, 0.28)
    for eps in (1e-8, 1e-6, 1e-5, 1e-4):
        h = hertz_from_curvatures(10.0, 10.0 * (1 + eps), 1e3, 82e9, 0.28)
        assert h.a == pytest.approx(base.a, rel=eps + 1e-9)
        assert h.approach == pytest.approx(base.approach, rel=eps + 1e-9)


@pytest.mark.parametrize("A, B", [(1.0, 3.0), (0.8464, 2.406), (3.0, 1.0), (1.2, 60.0), (5.0, 5.5)])
def test_round_trip_semi_axes_and_curvatures(A, B):
    h = hertz_from_curvatures(A, B, 82e3, 82e9, 0.28)
    back = hertz_from_semi_axes(h.a, h.b, 82e3, 82e9, 0.28)
    assert back.curvatures[0] == pytest.approx(A, rel=REL)
    assert back.curvatures[1] == pytest.approx(B, rel=REL)
    assert back.approach == pytest.approx(h.approach, rel=REL)
    again = hertz_from_curvatures(*back.curvatures, 82e3, 82e9, 0.28)
    assert again.a == pytest.approx(h.a, rel=REL) and again.b == pytest.approx(h.b, rel=REL)
    # the long semi-axis lies along the smaller curvature
    assert (h.a >= h.b) == (A <= B)


def test_pressure_integrates_to_normal_force():
    h = hertz_from_semi_axes(0.008, 0.004, 82e3, 82e9, 0.28)
    x, y = np.meshgrid(np.linspace(-h.a, h.a, 801), np.linspace(-h.b, h.b, 801))
    force = np.trapezoid(np.trapezoid(h.pressure(x, y), x[0], axis=1), y[:, 0])
    assert force == pytest.approx(82e3, rel=REL)


@pytest.mark.parametrize("args", [(-1.0, 3.0, 5e4, 82e9, 0.28), (1.0, 3.0, -5e4, 82e9, 0.28),
                                  (1.0, 3.0, 5e4, 82e9, 0.5), (1.0, 3.0, 5e4, 0.0, 0.28),
                                  (1.0, math.nan, 5e4, 82e9, 0.28)])
def test_bad_input(args):
    with pytest.raises(InputError):
        hertz_from_curvatures(*args)
