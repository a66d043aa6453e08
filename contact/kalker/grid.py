"""The rectangular potential contact area of Kalker's method (element centres and sizes, SI) and the Hertzian
undeformed distance on it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import InputError

# the largest grid accepted (elements): its influence tables and FFT spectra grow with it
MAX_GRID_ELEMENTS = 200_000


@dataclass(frozen=True)
class Grid:
    """Rectangular potential contact area: element centres ``x`` (nx,), ``y`` (ny,), sizes dx, dy (m).

    Fields on the grid are arrays of shape (nx, ny), index [i, j] for x[i], y[j]; x[nx - 1] is the leading
    edge (rolling direction +x).
    """

    x0: float
    y0: float
    dx: float
    dy: float
    nx: int
    ny: int

    def __post_init__(self):
        if not (math.isfinite(self.dx) and math.isfinite(self.dy) and self.dx > 0 and self.dy > 0):
            raise InputError(f"element sizes must be positive, got dx={self.dx}, dy={self.dy} m")
        if self.nx < 3 or self.ny < 3:
            raise InputError(f"grid needs at least 3 x 3 elements to hold a contact inside its edges, "
                             f"got {self.nx} x {self.ny}")
        if self.nx * self.ny > MAX_GRID_ELEMENTS:
            raise InputError(f"a grid of {self.nx} x {self.ny} = {self.nx * self.ny} elements is more than the limit "
                             f"of {MAX_GRID_ELEMENTS}; use larger elements or a smaller potential area")

    @classmethod
    def covering(cls, x_min, x_max, y_min, y_max, dx, dy=None) -> "Grid":
        """Grid of elements dx x dy (m) covering [x_min, x_max] x [y_min, y_max], centred on that box."""
        dy = dx if dy is None else dy
        for name, v in (("dx", dx), ("dy", dy)):
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"element size {name} must be positive, got {v}")
        if not (x_max > x_min and y_max > y_min):
            raise InputError("potential contact area must have positive extent")
        nx = max(1, int(math.ceil((x_max - x_min) / dx - 1e-9)))
        ny = max(1, int(math.ceil((y_max - y_min) / dy - 1e-9)))
        xc, yc = 0.5 * (x_min + x_max), 0.5 * (y_min + y_max)
        return cls(xc - 0.5 * (nx - 1) * dx, yc - 0.5 * (ny - 1) * dy, float(dx), float(dy), nx, ny)

    # element centres, computed once per grid (a re-evaluation asks for them at every step) and read-only
    @cached_property
    def x(self) -> np.ndarray:
        return _read_only(self.x0 + self.dx * np.arange(self.nx))

    @cached_property
    def y(self) -> np.ndarray:
        return _read_only(self.y0 + self.dy * np.arange(self.ny))

    @property
    def area(self) -> float:
        """Element area (m^2)."""
        return self.dx * self.dy

    def mesh(self):
        """Element centre coordinates (X, Y), arrays (nx, ny) (read-only)."""
        return self._mesh

    @cached_property
    def _mesh(self):
        return tuple(_read_only(np.ascontiguousarray(a)) for a in np.meshgrid(self.x, self.y, indexing="ij"))


def _read_only(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def hertz_undeformed_distance(grid: Grid, curvature_a: float, curvature_b: float) -> np.ndarray:
    """h = A x^2 + B y^2 (m) at the element centres of ``grid``."""
    X, Y = grid.mesh()
    return curvature_a * X**2 + curvature_b * Y**2
