"""Volume-preserving mapping of contact-element wear onto the rail mesh (seed thesis eq. 3.1, fig. 3.8).

The rail mesh is a regular grid of nodes (x along the rail, y across the head) with spacings dX, dY; a node's
wear depth stands for the cell dX x dY around it. A contact element of size dx x dy with wear depth dz at its
centre (x, y) splits its volume dz dx dy over the four surrounding rail nodes with bilinear weights
w1 = (1 - u)(1 - v), w2 = u (1 - v), w3 = (1 - u) v, w4 = u v (u, v the fractional position in the rail cell), so
node i gains dz w_i dx dy / (dX dY). The weights sum to one, so the volume on the mesh, sum(depth) dX dY, grows
by exactly dz dx dy (to rounding); with rail cells not smaller than the contact elements a smooth contact wear
gives a smooth rail wear (thesis section 3.3.1). Elements whose centre lies outside the mesh are not mapped;
their volume is returned so callers can report it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from contact.errors import InputError


@njit(cache=True)
def _map_kernel(depth, x_centres, y_centres, element_area, x0, dx, y0, dy, out):
    nx, ny = out.shape
    scale = element_area / (dx * dy)
    lost = 0.0
    for i in range(depth.shape[0]):
        fx = (x_centres[i] - x0) / dx
        for j in range(depth.shape[1]):
            dz = depth[i, j]
            if dz == 0.0:
                continue
            fy = (y_centres[j] - y0) / dy
            if not (fx >= 0.0 and fx <= nx - 1 and fy >= 0.0 and fy <= ny - 1):
                lost += dz * element_area
                continue
            a = min(int(fx), nx - 2)
            b = min(int(fy), ny - 2)
            u = fx - a
            v = fy - b
            d = dz * scale
            out[a, b] += d * (1.0 - u) * (1.0 - v)
            out[a + 1, b] += d * u * (1.0 - v)
            out[a, b + 1] += d * (1.0 - u) * v
            out[a + 1, b + 1] += d * u * v
    return lost


@dataclass
class WearMesh:
    """Accumulated wear depth (m, + = material removed) on a regular rail mesh.

    Nodes at x = x0 + i dx (i < nx) along the rail and y = y0 + j dy (j < ny) across it (m).
    """

    x0: float
    dx: float
    nx: int
    y0: float
    dy: float
    ny: int
    depth: np.ndarray = field(default=None)
    lost_volume: float = 0.0

    def __post_init__(self):
        if not (self.dx > 0 and self.dy > 0 and self.nx >= 2 and self.ny >= 2):
            raise InputError("wear mesh needs positive spacings and at least 2 x 2 nodes")
        if self.depth is None:
            self.depth = np.zeros((self.nx, self.ny))
        elif self.depth.shape != (self.nx, self.ny):
            raise InputError(f"wear depth shape {self.depth.shape} does not match the mesh ({self.nx}, {self.ny})")

    @property
    def x(self) -> np.ndarray:
        return self.x0 + self.dx * np.arange(self.nx)

    @property
    def y(self) -> np.ndarray:
        return self.y0 + self.dy * np.arange(self.ny)

    def add(self, depth, x_centres, y_centres, element_area: float) -> float:
        """Map contact-element wear ``depth`` (nx_c, ny_c) (m) at element centres ``x_centres`` (nx_c,) and
        ``y_centres`` (ny_c,) (m, rail coordinates) with element area (m^2); returns the volume (m^3) that fell
        outside the mesh."""
        depth = np.ascontiguousarray(depth, dtype=float)
        xc = np.ascontiguousarray(x_centres, dtype=float)
        yc = np.ascontiguousarray(y_centres, dtype=float)
        if depth.shape != (xc.size, yc.size):
            raise InputError(f"depth shape {depth.shape} does not match the centres ({xc.size}, {yc.size})")
        lost = _map_kernel(depth, xc, yc, float(element_area), self.x0, self.dx, self.y0, self.dy, self.depth)
        self.lost_volume += lost
        return lost

    def volume(self) -> float:
        """Worn volume on the mesh (m^3): sum of node depths times the node cell area."""
        return float(self.depth.sum() * self.dx * self.dy)

    def copy(self) -> "WearMesh":
        return WearMesh(self.x0, self.dx, self.nx, self.y0, self.dy, self.ny, self.depth.copy(), self.lost_volume)
