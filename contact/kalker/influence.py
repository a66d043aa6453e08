"""Influence coefficients of Kalker's method: the displacements of uniform loads on rectangles, as Toeplitz
tables over the element offsets of one grid.

The Boussinesq-Cerruti solutions in closed form (Love 1929 for the normal part; Johnson 1985, eq. 3.86 for the
tangential part), for two quasi-identical half-spaces together (shear modulus G, Poisson ratio nu):

    u_n  = (1 - nu) / (pi G)  * I[1/r] p
    u_x  = 1 / (pi G) * ((1 - nu) I[1/r] + nu I[s^2/r^3]) qx + nu / (pi G) * I[s t/r^3] qy

with I[.] the integral over the loaded rectangle, s, t the offsets of the field point in x and y (m/Pa).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..hertz import check_material
from .grid import Grid


@njit(cache=True)
def _xlog(s, t, rho):
    """s * ln(t + rho), stable for t < 0 (t + rho = s^2 / (rho - t)) and 0 for s = 0."""
    if s == 0.0:
        return 0.0
    if t >= 0.0:
        return s * math.log(t + rho)
    return s * (2.0 * math.log(abs(s)) - math.log(rho - t))


@njit(cache=True)
def _rect_integrals(s1, s2, t1, t2):
    """Integrals over [s1, s2] x [t1, t2] of 1/r, s^2/r^3, t^2/r^3, s t/r^3 (r = sqrt(s^2 + t^2))."""
    out = np.zeros(4)
    for s, t, sign in ((s2, t2, 1.0), (s1, t2, -1.0), (s2, t1, -1.0), (s1, t1, 1.0)):
        rho = math.sqrt(s * s + t * t)
        a = _xlog(s, t, rho)   # s ln(t + r): antiderivative of t^2 / r^3
        b = _xlog(t, s, rho)   # t ln(s + r): antiderivative of s^2 / r^3
        out[0] += sign * (a + b)
        out[1] += sign * b
        out[2] += sign * a
        out[3] += sign * (-rho)
    return out


@njit(cache=True)
def influence_tables(dx, dy, nx, ny, shear_modulus, nu):
    """Toeplitz tables over offsets di in [-nx, nx], dj in [-(ny - 1), ny - 1]: normal, xx, xy, yy (m/Pa).

    Index [di + nx, dj + ny - 1] holds the displacement of an element di, dj elements away from a loaded one per
    unit pressure (traction) on it; the extra offsets +-nx allow products seen one element further on (the
    transient's u')."""
    mi, mj = 2 * nx + 1, 2 * ny - 1
    an = np.empty((mi, mj))
    axx = np.empty((mi, mj))
    axy = np.empty((mi, mj))
    ayy = np.empty((mi, mj))
    c = 1.0 / (math.pi * shear_modulus)
    for a in range(mi):
        sx = (a - nx) * dx
        for b in range(mj):
            ty = (b - (ny - 1)) * dy
            r = _rect_integrals(sx - 0.5 * dx, sx + 0.5 * dx, ty - 0.5 * dy, ty + 0.5 * dy)
            an[a, b] = c * (1.0 - nu) * r[0]
            axx[a, b] = c * ((1.0 - nu) * r[0] + nu * r[1])
            ayy[a, b] = c * ((1.0 - nu) * r[0] + nu * r[2])
            axy[a, b] = c * nu * r[3]
    return an, axx, axy, ayy


class Influence:
    """Influence coefficients of one grid (computed once, reused for every step on that grid)."""

    def __init__(self, grid: Grid, shear_modulus: float, poisson_ratio: float):
        check_material(shear_modulus, poisson_ratio)
        self.grid = grid
        self.shear_modulus = float(shear_modulus)
        self.poisson_ratio = float(poisson_ratio)
        self.normal, self.xx, self.xy, self.yy = influence_tables(grid.dx, grid.dy, grid.nx, grid.ny,
                                                                  self.shear_modulus, self.poisson_ratio)

    @property
    def nbytes(self) -> int:
        return self.normal.nbytes * 4
