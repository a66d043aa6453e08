"""Track layout of a curve: tangent, Euler clothoid transition, circular curve; curvature, cant, position.

Coordinates: s (m) distance along the track centre line from its start; the ground frame has x along the
initial tangent, y to the left, z up. A positive curvature turns left (the left rail is then the low, inner
rail). In the transition (Euler clothoid) both the curvature and the cant grow linearly with s (the thesis'
reference curve, section 3.1); the cant is the height of the outer rail above the inner one (m), and the cant
angle is asin(cant / rail_distance) with the distance between the rails' running circles (about gauge + 65 mm).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import fresnel

from contact.errors import InputError


@dataclass(frozen=True)
class TrackLayout:
    """A curve: tangent of ``tangent_length``, clothoid of ``transition_length`` and a circle of ``radius``
    (m), ``cant`` (m) reached at the end of the transition, curve to the ``left`` (True) or right. The
    defaults are the reference curve of the seed thesis (Stockholm metro): 100 m tangent, 50 m clothoid,
    R = 120 m, cant 90 mm. ``rail_distance`` (m) is the lateral distance between the two rails' running
    circles, over which the cant is measured. Gauge, flange back and rail inclination belong to the
    wheel-rail geometry (:class:`contact.geometry.TrackSetup`)."""

    tangent_length: float = 100.0
    transition_length: float = 50.0
    radius: float = 120.0
    cant: float = 0.090
    rail_distance: float = 1.500
    left: bool = True

    def __post_init__(self):
        for name in ("tangent_length", "transition_length", "radius", "rail_distance"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"track {name} must be positive, got {v}")
        if not (math.isfinite(self.cant) and 0 <= self.cant < 0.2):
            raise InputError(f"track cant must be between 0 and 0.2 m, got {self.cant}")
        if self.radius < 10.0:
            raise InputError(f"curve radius {self.radius} m is below 10 m")

    @property
    def curve_start(self) -> float:
        """s (m) where the circular curve begins."""
        return self.tangent_length + self.transition_length

    @property
    def end(self) -> float:
        """s (m) where the layout ends: after one full circle (beyond it the track would run over itself)."""
        return self.curve_start + 2 * math.pi * self.radius

    def _fraction(self, s):
        """0 on the tangent, rising linearly to 1 over the transition, 1 in the circle."""
        return np.clip((np.asarray(s, dtype=float) - self.tangent_length) / self.transition_length, 0.0, 1.0)

    def curvature(self, s):
        """Signed curvature (1/m) at s (m): positive for a left-hand curve."""
        sign = 1.0 if self.left else -1.0
        return sign * self._fraction(s) / self.radius

    def cant_at(self, s):
        """Cant (m) at s: height of the outer rail above the inner one."""
        return self.cant * self._fraction(s)

    def cant_angle(self, s):
        """Cant angle (rad) at s, positive raising the outer rail."""
        return np.arcsin(self.cant_at(s) / self.rail_distance)

    def heading(self, s):
        """Heading angle (rad) of the centre line at s (m), 0 along the initial tangent, + to the left."""
        s = np.asarray(s, dtype=float)
        sign = 1.0 if self.left else -1.0
        u = np.clip(s - self.tangent_length, 0.0, self.transition_length)
        theta = u**2 / (2.0 * self.radius * self.transition_length)
        theta = theta + np.clip(s - self.curve_start, 0.0, None) / self.radius
        return sign * theta

    def position(self, s):
        """Ground position (x, y) (m) of the centre line at s: exact Fresnel integrals for the clothoid."""
        s = np.asarray(s, dtype=float)
        sign = 1.0 if self.left else -1.0
        t0, L, R = self.tangent_length, self.transition_length, self.radius
        x = np.minimum(s, t0).astype(float)
        y = np.zeros_like(x)
        # clothoid with parameter A^2 = R L: x = A sqrt(pi) C(u / (A sqrt(pi))), y = A sqrt(pi) S(...)
        scale = math.sqrt(math.pi * R * L)
        u = np.clip(s - t0, 0.0, L)
        fs, fc = fresnel(u / scale)
        x = x + scale * fc
        y = y + scale * fs
        # circle from the end of the transition
        fs1, fc1 = fresnel(L / scale)
        x1, y1 = t0 + scale * fc1, scale * fs1
        th1 = L / (2.0 * R)
        v = np.clip(s - self.curve_start, 0.0, None)
        on_circle = v > 0
        xc = x1 + R * (np.sin(th1 + v / R) - math.sin(th1))
        yc = y1 - R * (np.cos(th1 + v / R) - math.cos(th1))
        x = np.where(on_circle, xc, x)
        y = np.where(on_circle, yc, y)
        return x, sign * y

    def lateral_acceleration_deficiency(self, s, speed: float, g: float = 9.81):
        """Uncompensated lateral acceleration (m/s^2) at speed (m/s): v^2 kappa - g sin(cant angle)."""
        return speed**2 * np.abs(self.curvature(s)) - g * np.sin(self.cant_angle(s))


def constant_curvature(layout, lo: float, hi: float) -> bool:
    """Whether the track's curvature is the same everywhere from ``lo`` to ``hi`` (m of arc length): a circle or
    a tangent, where steady curving is a relative equilibrium (checked every 0.1 m and at both ends)."""
    s = np.append(np.arange(lo, hi, 0.1), hi)
    kappa = np.asarray(layout.curvature(s), dtype=float)
    return bool(np.ptp(kappa) <= 1e-9 * max(1.0, float(np.max(np.abs(kappa)))))
