"""Kalker's creep coefficients and the linear theory of rolling contact.

Linear theory (Kalker 1967; Kalker 1990, *Three-dimensional elastic bodies in rolling contact*, app. E), for an
elliptic contact with semi-axes a (rolling direction x) and b (lateral y), shear modulus G, creepages
xi (longitudinal), eta (lateral) and spin phi (1/m):

    Fx = -G a b C11 xi
    Fy = -G a b C22 eta - G (ab)^1.5 C23 phi
    Mz =  G (ab)^1.5 C23 eta - G (ab)^2 C33 phi

The coefficients C11, C22, C23 are Kalker's table E.3 (``../shared/reference/kalker_coefficients.csv``, also
coded in the open CONTACT program, ``src/m_hertz.f90``, routine ``linrol``). Each table row is interpolated
parabolically in 1/C through nu = 0, 0.25, 0.5 (CONTACT's choice for nu), then linearly in g = min(a/b, b/a);
CONTACT takes the two steps in the other order, which differs by less than 0.05 %. For g < 0.1 Kalker's
asymptotic expressions are used (as given in ``linrol``).

C33 is Kalker's table E.3 too, transcribed from a secondary reproduction of the table and NOT verified: the
variational solver (contact.kalker, 50-64 elements per axis) gives a spin moment 4 % above it for a = b and
10 % above it for a = 2b, more than its discretisation error explains for the other coefficients (1-2 %).
Treat Mz of the linear theory as approximate. For a > b and g < 0.1 no asymptote is used and C33 is held at
its g = 0.1 value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import InputError

_G = np.round(np.arange(1, 11) * 0.1, 10)

# rows: g = 0.1 ... 1.0; columns: nu = 0, 0.25, 0.5. "LT": a/b = g (a < b); "GT": a/b = 1/g (a > b).
_C11_LT = np.array([[2.51, 3.31, 4.85], [2.59, 3.37, 4.81], [2.68, 3.44, 4.80], [2.78, 3.53, 4.82],
                    [2.88, 3.62, 4.83], [2.98, 3.72, 4.91], [3.09, 3.81, 4.97], [3.19, 3.91, 5.05],
                    [3.29, 4.01, 5.12], [3.40, 4.12, 5.20]])
_C22_LT = np.array([[2.51, 2.52, 2.53], [2.59, 2.63, 2.66], [2.68, 2.75, 2.81], [2.78, 2.88, 2.98],
                    [2.88, 3.01, 3.14], [2.98, 3.14, 3.31], [3.09, 3.28, 3.48], [3.19, 3.41, 3.65],
                    [3.29, 3.54, 3.82], [3.40, 3.67, 3.98]])
_C23_LT = np.array([[0.334, 0.473, 0.731], [0.483, 0.603, 0.809], [0.607, 0.715, 0.889],
                    [0.720, 0.823, 0.977], [0.827, 0.929, 1.07], [0.930, 1.03, 1.18], [1.03, 1.14, 1.29],
                    [1.13, 1.25, 1.40], [1.23, 1.36, 1.51], [1.33, 1.47, 1.63]])
_C33_LT = np.array([[6.42, 8.28, 11.7], [3.46, 4.27, 5.66], [2.49, 2.96, 3.72], [2.02, 2.32, 2.77],
                    [1.74, 1.93, 2.22], [1.56, 1.68, 1.86], [1.43, 1.50, 1.60], [1.34, 1.37, 1.42],
                    [1.27, 1.27, 1.27], [1.21, 1.19, 1.16]])
_C11_GT = np.array([[10.7, 11.7, 12.9], [6.96, 7.78, 8.82], [5.57, 6.34, 7.34], [4.84, 5.57, 6.57],
                    [4.37, 5.10, 6.11], [4.06, 4.78, 5.80], [3.82, 4.54, 5.58], [3.65, 4.36, 5.42],
                    [3.51, 4.22, 5.30], [3.40, 4.12, 5.20]])
_C22_GT = np.array([[10.7, 12.8, 16.0], [6.96, 8.14, 9.79], [5.57, 6.40, 7.51], [4.84, 5.48, 6.31],
                    [4.37, 4.90, 5.56], [4.06, 4.50, 5.04], [3.82, 4.21, 4.67], [3.65, 3.99, 4.39],
                    [3.51, 3.81, 4.16], [3.40, 3.67, 3.98]])
_C23_GT = np.array([[12.2, 14.6, 18.0], [5.72, 6.63, 7.89], [3.79, 4.32, 5.01], [2.88, 3.24, 3.70],
                    [2.35, 2.62, 2.96], [2.01, 2.23, 2.50], [1.76, 1.95, 2.18], [1.58, 1.75, 1.94],
                    [1.44, 1.59, 1.77], [1.33, 1.47, 1.63]])
_C33_GT = np.array([[0.795, 0.526, 0.228], [0.828, 0.601, 0.341], [0.868, 0.674, 0.446],
                    [0.912, 0.747, 0.549], [0.958, 0.819, 0.650], [1.01, 0.892, 0.751], [1.05, 0.965, 0.852],
                    [1.10, 1.04, 0.954], [1.16, 1.11, 1.06], [1.21, 1.19, 1.16]])

# stacked [case (0: a<b, 1: a>b), coefficient (C11, C22, C23, C33), g index, nu index]
_TABLE = np.ascontiguousarray(np.stack([np.stack([_C11_LT, _C22_LT, _C23_LT, _C33_LT]),
                                        np.stack([_C11_GT, _C22_GT, _C23_GT, _C33_GT])]))
# the same table for compiled callers of :func:`kalker_cij` in other packages (the force element)
COEFFICIENT_TABLE = _TABLE


@njit(cache=True)
def _parabola_in_inverse(c0, c1, c2, nu):
    """Interpolate C(nu) through nu = 0, 0.25, 0.5 by a parabola in 1/C (as CONTACT's linrol)."""
    y0, y1, y2 = 1.0 / c0, 1.0 / c1, 1.0 / c2
    # Lagrange basis on nodes 0, 0.25, 0.5
    l0 = (nu - 0.25) * (nu - 0.5) / 0.125
    l1 = nu * (nu - 0.5) / -0.0625
    l2 = nu * (nu - 0.25) / 0.125
    return 1.0 / (l0 * y0 + l1 * y1 + l2 * y2)


@njit(cache=True)
def _asymptotes(case, g, nu):
    """Kalker's small-g asymptotes (CONTACT linrol); returns (C11, C22, C23, C33 or NaN)."""
    if case == 0:  # a << b
        c11 = math.pi**2 / (4.0 * (1.0 - nu))
        c22 = math.pi**2 / 4.0
        c23 = math.pi * math.sqrt(g) / (3.0 * (1.0 - nu)) * (1.0 + nu * (math.log(16.0 / g) - 5.0))
        c33 = math.pi**2 / (16.0 * (1.0 - nu) * g)
    else:  # a >> b
        lam = math.log(16.0 / g**2)
        c11 = 2.0 * math.pi / ((lam - 2.0 * nu) * g) * (1.0 + (3.0 - math.log(4.0)) / (lam - 2.0 * nu))
        d = (1.0 - nu) * lam + 2.0 * nu
        c22 = 2.0 * math.pi / g * (1.0 + (1.0 - nu) * (3.0 - math.log(4.0)) / d) / d
        c23 = 2.0 * math.pi / (3.0 * g**1.5 * ((1.0 - nu) * lam - 2.0 + 4.0 * nu))
        c33 = math.nan
    return c11, c22, c23, c33


@njit(cache=True)
def kalker_cij(a_over_b, nu, table):
    """(C11, C22, C23, C33) for the axis ratio a/b and Poisson ratio nu; numba kernel (pass
    ``COEFFICIENT_TABLE``)."""
    if a_over_b <= 1.0:
        case, g = 0, a_over_b
    else:
        case, g = 1, 1.0 / a_over_b
    out = np.empty(4)
    if g >= 0.1:
        pos = (g - 0.1) / 0.1
        i = min(int(pos), 8)
        w = pos - i
        for k in range(4):
            lo = _parabola_in_inverse(table[case, k, i, 0], table[case, k, i, 1], table[case, k, i, 2], nu)
            hi = _parabola_in_inverse(table[case, k, i + 1, 0], table[case, k, i + 1, 1],
                                      table[case, k, i + 1, 2], nu)
            out[k] = (1.0 - w) * lo + w * hi
    else:
        c11, c22, c23, c33 = _asymptotes(case, g, nu)
        out[0], out[1], out[2] = c11, c22, c23
        if case == 0:
            out[3] = c33
        else:
            out[3] = _parabola_in_inverse(table[1, 3, 0, 0], table[1, 3, 0, 1], table[1, 3, 0, 2], nu)
    return out


@dataclass(frozen=True)
class KalkerCoefficients:
    """Kalker's creep coefficients (dimensionless) for one axis ratio and Poisson ratio."""

    a_over_b: float
    poisson_ratio: float
    c11: float
    c22: float
    c23: float
    c33: float


def kalker_coefficients(a_over_b: float, poisson_ratio: float) -> KalkerCoefficients:
    """Kalker's C11, C22, C23, C33 for the semi-axis ratio a/b (a along rolling) and Poisson ratio nu."""
    if not (math.isfinite(a_over_b) and a_over_b > 0):
        raise InputError(f"semi-axis ratio a/b must be positive, got {a_over_b}")
    if not (0.0 <= poisson_ratio < 0.5):
        raise InputError(f"poisson_ratio must satisfy 0 <= nu < 0.5, got {poisson_ratio}")
    c = kalker_cij(float(a_over_b), float(poisson_ratio), _TABLE)
    return KalkerCoefficients(float(a_over_b), float(poisson_ratio), *map(float, c))


@dataclass(frozen=True)
class LinearCreepForces:
    """Forces of Kalker's linear theory: fx, fy (N), mz (N m)."""

    fx: float
    fy: float
    mz: float
    coefficients: KalkerCoefficients


def linear_creep_forces(a: float, b: float, creepages, shear_modulus: float,
                        poisson_ratio: float) -> LinearCreepForces:
    """Kalker's linear theory for semi-axes a, b (m), creepages (xi, eta, phi [1/m]) and G (Pa)."""
    xi, eta, phi = (float(c) for c in creepages)
    if not (a > 0 and b > 0):
        raise InputError(f"semi_axes must be positive, got a={a}, b={b} m")
    if not (math.isfinite(shear_modulus) and shear_modulus > 0):
        raise InputError(f"shear_modulus must be positive, got {shear_modulus}")
    c = kalker_coefficients(a / b, poisson_ratio)
    ab = a * b
    g = shear_modulus
    fx = -g * ab * c.c11 * xi
    fy = -g * ab * c.c22 * eta - g * ab**1.5 * c.c23 * phi
    mz = g * ab**1.5 * c.c23 * eta - g * ab**2 * c.c33 * phi
    return LinearCreepForces(fx, fy, mz, c)
