"""Hertz theory of elastic contact between two quasi-identical bodies.

The undeformed distance near the first point of contact is h = A x^2 + B y^2 (A, B > 0, 1/m; x rolling
direction, y lateral). The contact area is an ellipse with semi-axes a (along x) and b (along y).

Formulas (Johnson, *Contact Mechanics*, 1985, section 3.4 and ch. 4; Kalker 1990, app. E), for A <= B so that
a >= b, eccentricity e^2 = 1 - (b/a)^2 and complete elliptic integrals K(e), E(e):

    B/A = ((a/b)^2 E - K) / (K - E)
    a^3 = 3 N (K - E) / (2 pi E* A e^2)
    b = a sqrt(1 - e^2)
    p0 = 3 N / (2 pi a b)
    delta = p0 b K / E*            (approach of distant points)

with the combined modulus E* = G / (1 - nu) for two bodies of the same steel (1/E* = sum (1 - nu_i^2) / E_i).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from .errors import InputError

# Wheel and rail steel (the seed thesis' material, section 3.3): the defaults wherever a material is not given.
STEEL_SHEAR_MODULUS = 8.2e10     # Pa
STEEL_POISSON_RATIO = 0.28

# Below this eccentricity^2 the series limit 1 + 3m/4 of B/A is used instead of K and E.
_M_CIRCLE = 1.0e-10
_M_MAX = 1.0 - 1.0e-14


def combined_modulus(shear_modulus: float, poisson_ratio: float) -> float:
    """Combined plane-strain modulus E* (Pa) of two bodies with the same G (Pa) and nu: E* = G / (1 - nu)."""
    check_material(shear_modulus, poisson_ratio)
    return shear_modulus / (1.0 - poisson_ratio)


def check_material(shear_modulus: float, poisson_ratio: float) -> None:
    """Raise :class:`InputError` unless G > 0 and 0 <= nu < 0.5."""
    if not (math.isfinite(shear_modulus) and shear_modulus > 0):
        raise InputError(f"shear_modulus must be positive, got {shear_modulus}")
    if not (math.isfinite(poisson_ratio) and 0.0 <= poisson_ratio < 0.5):
        raise InputError(f"poisson_ratio must satisfy 0 <= nu < 0.5, got {poisson_ratio}")


@dataclass(frozen=True)
class HertzContact:
    """Solution of a Hertz problem (SI units)."""

    normal_force: float       # N
    semi_axes: tuple          # (a along x, b along y), m
    curvatures: tuple         # (A, B) of h = A x^2 + B y^2, 1/m
    max_pressure: float       # p0, Pa
    approach: float           # delta, m
    combined_modulus: float   # E*, Pa

    @property
    def a(self) -> float:
        return self.semi_axes[0]

    @property
    def b(self) -> float:
        return self.semi_axes[1]

    def pressure(self, x, y):
        """Hertz pressure p0 sqrt(1 - (x/a)^2 - (y/b)^2) (Pa) at points (m); 0 outside the ellipse."""
        r2 = (np.asarray(x) / self.a) ** 2 + (np.asarray(y) / self.b) ** 2
        return self.max_pressure * np.sqrt(np.clip(1.0 - r2, 0.0, None))

    def to_dict(self) -> dict:
        d = asdict(self)
        d["semi_axes"] = list(self.semi_axes)
        d["curvatures"] = list(self.curvatures)
        return d


def _curvature_ratio(m: float) -> float:
    """B/A as a function of m = e^2 for a >= b (Johnson eq. 4.26 rearranged)."""
    k, e = ellipk(m), ellipe(m)
    return (e / (1.0 - m) - k) / (k - e)


def _k_minus_e_over_m(m: float) -> float:
    """(K - E)/m, with its series pi/4 (1 + 3m/8) for small m."""
    if m < 1e-6:
        return math.pi / 4.0 * (1.0 + 0.375 * m)
    return (ellipk(m) - ellipe(m)) / m


def _check_force(normal_force: float) -> None:
    if not (math.isfinite(normal_force) and normal_force > 0):
        raise InputError(f"normal_force must be positive, got {normal_force}")


def hertz_from_curvatures(A: float, B: float, normal_force: float, shear_modulus: float,
                          poisson_ratio: float) -> HertzContact:
    """Hertz ellipse from the relative curvatures A, B (1/m) of h = A x^2 + B y^2 and the normal force (N)."""
    _check_force(normal_force)
    estar = combined_modulus(shear_modulus, poisson_ratio)
    if not (math.isfinite(A) and math.isfinite(B) and A > 0 and B > 0):
        raise InputError(f"curvatures must be positive (non-conformal contact), got A={A}, B={B} 1/m")
    swap = A > B
    a_small, a_big = (B, A) if swap else (A, B)  # a_small <= a_big; the long semi-axis lies along a_small
    ratio = a_big / a_small
    if ratio - 1.0 < 1e-5:
        # near-circular: B/A - 1 = 3m/4 + O(m^2) (series of K, E); avoids cancellation in _curvature_ratio
        m = 4.0 / 3.0 * (ratio - 1.0)
    else:
        hi = _M_MAX
        if ratio > _curvature_ratio(hi):
            raise InputError(f"curvature ratio B/A = {ratio:.3g} too extreme for Hertz")
        m = brentq(lambda mm: _curvature_ratio(mm) - ratio, 1e-6, hi, xtol=1e-16, rtol=1e-15)
    long_axis = (3.0 * normal_force * _k_minus_e_over_m(m) / (2.0 * math.pi * estar * a_small)) ** (1.0 / 3.0)
    short_axis = long_axis * math.sqrt(1.0 - m)
    p0 = 3.0 * normal_force / (2.0 * math.pi * long_axis * short_axis)
    approach = p0 * short_axis * ellipk(m) / estar
    semi = (short_axis, long_axis) if swap else (long_axis, short_axis)
    return HertzContact(normal_force, semi, (float(A), float(B)), p0, float(approach), estar)


def hertz_from_semi_axes(a: float, b: float, normal_force: float, shear_modulus: float,
                         poisson_ratio: float) -> HertzContact:
    """Hertz solution for given semi-axes a (x), b (y) (m) and normal force (N): the curvatures A, B that
    produce this ellipse under this force, the maximum pressure and the approach."""
    _check_force(normal_force)
    estar = combined_modulus(shear_modulus, poisson_ratio)
    if not (math.isfinite(a) and math.isfinite(b) and a > 0 and b > 0):
        raise InputError(f"semi_axes must be positive, got a={a}, b={b} m")
    long_axis, short_axis = max(a, b), min(a, b)
    if long_axis / short_axis > 1e4:
        raise InputError(f"semi-axis ratio {long_axis / short_axis:.3g} too extreme for Hertz")
    m = 1.0 - (short_axis / long_axis) ** 2
    with np.errstate(over="ignore"):      # an absurd modulus gives inf here; callers refuse non-finite results
        a_small = 3.0 * normal_force * _k_minus_e_over_m(m) / (2.0 * math.pi * estar * long_axis**3)
    a_big = a_small * (_curvature_ratio(m) if m > _M_CIRCLE else 1.0)
    curv = (a_small, a_big) if a >= b else (a_big, a_small)
    p0 = 3.0 * normal_force / (2.0 * math.pi * a * b)
    approach = p0 * short_axis * ellipk(m) / estar
    return HertzContact(normal_force, (float(a), float(b)), curv, p0, float(approach), estar)
