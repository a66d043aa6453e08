"""FASTSIM: Kalker's algorithm for the simplified theory of rolling contact (numba).

Source: J.J. Kalker, "A fast algorithm for the simplified theory of rolling contact", Vehicle System Dynamics
11 (1982) 1-13. The surface displacement is u = L p with one flexibility per direction; the flexibilities follow
from equal creep stiffness with the linear theory (``../shared/reference/hertz_and_fastsim.md``):

    L1 = 8 a / (3 C11 G),  L2 = 8 a / (3 C22 G),  L3 = pi a sqrt(a/b) / (4 C23 G).

The ellipse is cut into ``ny`` strips along the rolling direction x; each strip holds ``nx`` elements between its
leading edge x_l = a sqrt(1 - (y/b)^2) and trailing edge -x_l. Material enters at the leading edge traction-free;
marching from element centre to element centre, the adhesive traction grows by the exact integral of the rigid
slip (xi - phi y)/L1 and (eta + phi x)/L2,L3 over the step, and is cut back to the traction bound mu p where it
exceeds it (slip). The pressure p is Kalker's parabolic distribution 2N/(pi a b) (1 - x^2/a^2 - y^2/b^2) or the
Hertzian (elliptic) one 3N/(2 pi a b) sqrt(...); the discrete pressure is scaled to sum exactly to N, so that
full sliding gives |F| = mu N on any grid.

Sign convention: forces act on the body whose creepage is given (Kalker): Fx = -G a b C11 xi in the linear limit.
Slip (dimensionless, relative slip velocity / rolling speed) is s = w - du/dx, with w the rigid slip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .creep import COEFFICIENT_TABLE, kalker_cij
from .errors import InputError
from .friction import friction_problem
from .hertz import check_material

TRACTION_BOUNDS = ("parabolic", "elliptic")


@njit(cache=True)
def _fastsim_kernel(a, b, xi, eta, phi, l1, l2, l3, mu, normal_force, nx, ny, elliptic, store,
                    out_p, out_px, out_py, out_sx, out_sy):
    """Core march. Returns (fx, fy, mz, n_slip). Fields are written only when ``store`` is True."""
    dy = 2.0 * b / ny
    # first pass: discrete pressure sum for normalisation
    total = 0.0
    for j in range(ny):
        y = -b + (j + 0.5) * dy
        xl = a * math.sqrt(max(1.0 - (y / b) ** 2, 0.0))
        dx = 2.0 * xl / nx
        for k in range(nx):
            x = xl - (k + 0.5) * dx
            r = 1.0 - (x / a) ** 2 - (y / b) ** 2
            if r > 0.0:
                total += (math.sqrt(r) if elliptic else r) * dx * dy
    if total <= 0.0:
        return 0.0, 0.0, 0.0, 0
    scale = normal_force / total
    fx = 0.0
    fy = 0.0
    mz = 0.0
    n_slip = 0
    for j in range(ny):
        y = -b + (j + 0.5) * dy
        xl = a * math.sqrt(max(1.0 - (y / b) ** 2, 0.0))
        dx = 2.0 * xl / nx
        px = 0.0
        py = 0.0
        x_prev = xl
        for k in range(nx):
            x = xl - (k + 0.5) * dx
            step = x_prev - x
            r = 1.0 - (x / a) ** 2 - (y / b) ** 2
            p = scale * ((math.sqrt(r) if elliptic else r) if r > 0.0 else 0.0)
            hx = px - (xi / l1 - phi * y / l3) * step
            hy = py - (eta / l2) * step - (phi / l3) * 0.5 * (x_prev * x_prev - x * x)
            bound = mu * p
            mag = math.sqrt(hx * hx + hy * hy)
            slipping = mag > bound
            if slipping:
                f = bound / mag
                nx_ = hx * f
                ny_ = hy * f
                n_slip += 1
            else:
                nx_ = hx
                ny_ = hy
            if store:
                out_p[j, k] = p
                out_px[j, k] = nx_
                out_py[j, k] = ny_
                if slipping:
                    # s = w - du/dx with u = L p, du/dx ~ L (p_k - p_prev) / (x_k - x_prev); spin acts
                    # through L3 (Kalker 1982), so its rigid slip is weighted by L1/L3 and L2/L3. This equals
                    # L (p_k - p_H) / step: opposite to the traction only where L1 = L2 (a FASTSIM property).
                    out_sx[j, k] = xi - phi * y * l1 / l3 + l1 * (nx_ - px) / step
                    out_sy[j, k] = eta + phi * 0.5 * (x_prev + x) * l2 / l3 + l2 * (ny_ - py) / step
                else:
                    out_sx[j, k] = 0.0
                    out_sy[j, k] = 0.0
            area = dx * dy
            fx += nx_ * area
            fy += ny_ * area
            mz += (x * ny_ - y * nx_) * area
            px = nx_
            py = ny_
            x_prev = x
    return fx, fy, mz, n_slip


# public name of the compiled march for compiled callers in other packages (the force element): arguments as
# :func:`_fastsim_kernel`
fastsim_kernel = _fastsim_kernel


def fastsim_flexibilities(a: float, b: float, shear_modulus: float, poisson_ratio: float):
    """FASTSIM flexibilities (L1, L2, L3) in m/Pa from Kalker's coefficients (equal creep stiffness)."""
    c = kalker_cij(a / b, poisson_ratio, COEFFICIENT_TABLE)
    return (8.0 * a / (3.0 * c[0] * shear_modulus), 8.0 * a / (3.0 * c[1] * shear_modulus),
            math.pi * a * math.sqrt(a / b) / (4.0 * c[2] * shear_modulus))


@dataclass(frozen=True)
class FastsimResult:
    """FASTSIM solution: total forces (N, N m), element counts and, if requested, element fields.

    Fields have shape (ny, nx): strip j (lateral y), element k from the leading edge; ``x``, ``y`` (m) element
    centres, ``pressure`` and ``traction_x``, ``traction_y`` (Pa), ``slip_x``, ``slip_y`` (-), ``slipping``.
    """

    fx: float
    fy: float
    mz: float
    normal_force: float
    friction: float
    semi_axes: tuple
    flexibilities: tuple
    n_contact: int
    n_adhesion: int
    n_slip: int
    traction_bound: str
    fields: dict | None = None

    @property
    def traction_ratio(self) -> float:
        """|F_t| / (mu N) (-)."""
        return math.hypot(self.fx, self.fy) / (self.friction * self.normal_force)

    def to_pandas(self):
        """Element fields as a DataFrame (one row per element); needs ``fields=True`` when solving."""
        import pandas as pd

        if self.fields is None:
            raise ValueError("solve with fields=True to get element fields")
        return pd.DataFrame({k: np.asarray(v).ravel() for k, v in self.fields.items()})


def _check_common(a, b, normal_force, friction, shear_modulus, poisson_ratio, grid, traction_bound):
    check_material(shear_modulus, poisson_ratio)
    if not (math.isfinite(a) and math.isfinite(b) and a > 0 and b > 0):
        raise InputError(f"semi_axes must be positive, got a={a}, b={b} m")
    if not (math.isfinite(normal_force) and normal_force > 0):
        raise InputError(f"normal_force must be positive, got {normal_force}")
    problem = friction_problem(friction)             # 0: no traction
    if problem:
        raise InputError(problem)
    nx, ny = (int(n) for n in grid)
    if not (1 <= nx <= 2000 and 1 <= ny <= 2000):
        raise InputError(f"grid must have 1 to 2000 elements each way, got {grid}")
    if traction_bound not in TRACTION_BOUNDS:
        raise InputError(f"traction_bound must be one of {TRACTION_BOUNDS}, got {traction_bound!r}")
    return nx, ny


def fastsim(a: float, b: float, normal_force: float, creepages, friction: float, shear_modulus: float,
            poisson_ratio: float, grid=(40, 40), traction_bound: str = "parabolic",
            fields: bool = False) -> FastsimResult:
    """Solve one steady rolling contact with FASTSIM.

    a, b: semi-axes (m) along x (rolling) and y; normal_force (N); creepages (xi, eta, phi [1/m]); friction
    coefficient; G (Pa), nu; grid (nx, ny) elements per strip and strips; traction bound "parabolic"
    (Kalker 1982) or "elliptic" (Hertz pressure).
    """
    nx, ny = _check_common(a, b, normal_force, friction, shear_modulus, poisson_ratio, grid, traction_bound)
    xi, eta, phi = (float(c) for c in creepages)
    if not all(math.isfinite(c) for c in (xi, eta, phi)):
        raise InputError(f"creepages must be finite, got {creepages}")
    l1, l2, l3 = fastsim_flexibilities(a, b, shear_modulus, poisson_ratio)
    shape = (ny, nx) if fields else (1, 1)
    arrays = [np.zeros(shape) for _ in range(5)]
    fx, fy, mz, n_slip = _fastsim_kernel(a, b, xi, eta, phi, l1, l2, l3, friction, normal_force, nx, ny,
                                         traction_bound == "elliptic", fields, *arrays)
    field_dict = None
    if fields:
        dy = 2.0 * b / ny
        y = -b + (np.arange(ny) + 0.5) * dy
        xl = a * np.sqrt(np.clip(1.0 - (y / b) ** 2, 0.0, None))
        x = xl[:, None] - (np.arange(nx)[None, :] + 0.5) * (2.0 * xl[:, None] / nx)
        p, px, py, sx, sy = arrays
        field_dict = {"x": x, "y": np.broadcast_to(y[:, None], x.shape).copy(), "pressure": p,
                      "traction_x": px, "traction_y": py, "slip_x": sx, "slip_y": sy,
                      "slipping": (sx != 0.0) | (sy != 0.0)}
    n = nx * ny
    return FastsimResult(float(fx), float(fy), float(mz), float(normal_force), float(friction), (a, b),
                         (l1, l2, l3), n, n - int(n_slip), int(n_slip), traction_bound, field_dict)


@njit(cache=True)
def _fastsim_batch_kernel(a, b, normal_force, xi, eta, phi, mu, shear_modulus, nu, nx, ny, elliptic, table):
    n = a.size
    fx = np.empty(n)
    fy = np.empty(n)
    mz = np.empty(n)
    dummy = np.zeros((1, 1))
    for i in range(n):
        if not (a[i] > 0.0 and b[i] > 0.0 and normal_force[i] > 0.0):
            fx[i] = 0.0
            fy[i] = 0.0
            mz[i] = 0.0
            continue
        c = kalker_cij(a[i] / b[i], nu, table)
        l1 = 8.0 * a[i] / (3.0 * c[0] * shear_modulus)
        l2 = 8.0 * a[i] / (3.0 * c[1] * shear_modulus)
        l3 = math.pi * a[i] * math.sqrt(a[i] / b[i]) / (4.0 * c[2] * shear_modulus)
        r = _fastsim_kernel(a[i], b[i], xi[i], eta[i], phi[i], l1, l2, l3, mu[i], normal_force[i], nx, ny,
                            elliptic, False, dummy, dummy, dummy, dummy, dummy)
        fx[i], fy[i], mz[i] = r[0], r[1], r[2]
    return fx, fy, mz


def fastsim_batch(a, b, normal_force, xi, eta, phi, friction, shear_modulus: float, poisson_ratio: float,
                  grid=(10, 10), traction_bound: str = "parabolic"):
    """FASTSIM for many contacts in one compiled call (arrays of equal length; SI units).

    Contacts with a, b or normal force <= 0 (no contact) give zero forces. Returns (fx, fy, mz) arrays.
    This is the call the time integration makes once per step for all wheel-rail contacts.
    """
    check_material(shear_modulus, poisson_ratio)
    arrs = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, normal_force, xi, eta, phi, friction)))
    arrs = [np.ascontiguousarray(v).ravel() for v in arrs]
    nx, ny = (int(n) for n in grid)
    if not (1 <= nx <= 2000 and 1 <= ny <= 2000):
        raise InputError(f"grid must have 1 to 2000 elements each way, got {grid}")
    if traction_bound not in TRACTION_BOUNDS:
        raise InputError(f"traction_bound must be one of {TRACTION_BOUNDS}, got {traction_bound!r}")
    if not all(np.all(np.isfinite(v)) for v in arrs[3:]):
        raise InputError("creepages and friction must be finite")
    problem = next((p for p in map(friction_problem, np.unique(arrs[6])) if p), None)
    if problem:
        raise InputError(problem)
    return _fastsim_batch_kernel(*arrs, float(shear_modulus), float(poisson_ratio), nx, ny,
                                 traction_bound == "elliptic", COEFFICIENT_TABLE)
