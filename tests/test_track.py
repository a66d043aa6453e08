"""Track layout: curvature and cant ramps, clothoid position from Fresnel integrals, heading."""

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from contact import InputError
from corrsim.study.track import TrackLayout


def test_reference_curve_defaults():
    t = TrackLayout()
    assert t.curvature(50.0) == 0.0 and t.cant_at(50.0) == 0.0
    assert t.curvature(125.0) == pytest.approx(0.5 / 120.0)
    assert t.cant_at(125.0) == pytest.approx(0.045)
    assert t.curvature(190.0) == pytest.approx(1 / 120.0) and t.cant_at(190.0) == pytest.approx(0.090)
    assert t.heading(150.0) == pytest.approx(50.0 / (2 * 120.0))


def test_position_integrates_the_heading():
    t = TrackLayout()
    s = np.linspace(0.0, 250.0, 250001)
    th = t.heading(s)
    x = cumulative_trapezoid(np.cos(th), s, initial=0.0)
    y = cumulative_trapezoid(np.sin(th), s, initial=0.0)
    px, py = t.position(s)
    assert np.max(np.abs(px - x)) < 1e-6 and np.max(np.abs(py - y)) < 1e-6
    # on the circle the points keep the radius from its centre
    cx, cy = px[-1] - 120.0 * math.sin(th[-1]), py[-1] + 120.0 * math.cos(th[-1])
    on = s > 160
    np.testing.assert_allclose(np.hypot(px[on] - cx, py[on] - cy), 120.0, rtol=1e-9)


def test_right_hand_curve_mirrors():
    left, right = TrackLayout(), TrackLayout(left=False)
    s = np.array([120.0, 200.0])
    np.testing.assert_allclose(right.position(s)[1], -left.position(s)[1])
    np.testing.assert_allclose(right.curvature(s), -left.curvature(s))


def test_cant_deficiency_at_30_kmh():
    t = TrackLayout()
    v = 30 / 3.6
    # 30 km/h on R = 120 m with 90 mm cant: v^2/R = 0.579 m/s^2, g sin = 0.589 m/s^2: about balanced
    assert t.lateral_acceleration_deficiency(190.0, v) == pytest.approx(v**2 / 120 - 9.81 * 0.09 / 1.5, abs=1e-3)


@pytest.mark.parametrize("kwargs", [dict(radius=-1.0), dict(cant=0.5), dict(transition_length=0.0)])
def test_bad_layouts(kwargs):
    with pytest.raises(InputError):
        TrackLayout(**kwargs)
