"""Kalker's variational method for non-Hertzian, non-steady rolling contact (boundary elements, numba).

Model (Kalker 1990, *Three-dimensional elastic bodies in rolling contact*, ch. 2 and 5; CONTACT user guide):

* half-space bodies of quasi-identical material (shear modulus G, Poisson ratio nu), so the normal and the
  tangential problems decouple;
* a rectangular potential contact area of nx x ny elements of size dx x dy (m), x the rolling direction, with
  piecewise constant pressure p and tangential traction q = (qx, qy) on each element (traction on the upper
  body, Pa);
* influence coefficients of uniform loads on rectangles from the Boussinesq-Cerruti solutions in closed form
  (Love 1929 for the normal part; Johnson 1985, eq. 3.86 for the tangential part), for the two bodies together:

      u_n  = (1 - nu) / (pi G)  * I[1/r] p
      u_x  = 1 / (pi G) * ((1 - nu) I[1/r] + nu I[s^2/r^3]) qx + nu / (pi G) * I[s t/r^3] qy

  with I[.] the integral over the loaded rectangle, s, t the offsets of the field point in x and y;
* normal problem: complementarity p >= 0, e = h + u_n - delta >= 0, p e = 0 on the potential contact area,
  with either the approach delta or the total force sum(p) dx dy prescribed, solved by the conjugate-gradient
  method of Polonsky & Keer (Wear 231, 1999) with force control;
* tangential problem per time step of travelled distance dq (one element, dq = dx): the shift (slip distance)
  of element I is S_I = W_I + u_I - u'_I, where W = dq (xi - phi y, eta + phi x) is the rigid shift from the
  creepages and u' the displacement of the same material particles one step earlier, i.e. the previous
  traction field seen from x + dq (Kalker 1990, ch. 5). Coulomb friction: |q| <= mu p; where |q| < mu p the
  element adheres (S = 0), where S != 0 the traction lies on the bound and opposes S. Steady rolling is the
  limit of equal steps (u' from the current traction); a shift problem (Cattaneo) has u' = 0 and no rolling;
* tangential solvers: for shift and transient problems block Gauss-Seidel over the elements in contact, marching
  from the leading edge, with the exact local 2 x 2 Coulomb problem per element (the scheme of Kalker's TANG /
  CONTACT's ConvexGS family); for steady rolling, whose operator A - A(x + dx) is not symmetric and defeats
  Gauss-Seidel, a semismooth Newton method on the projection form of Coulomb's law (:func:`_steady_newton`).

Sign conventions follow Kalker: the linear theory limit is Fx = -G a b C11 xi. All quantities are SI.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from numba import njit

from .convolution import GridConvolution, normal_solve_fft
from .tangential_krylov import coulomb_newton_cg, coulomb_newton_krylov
from .errors import ContactGridError, ConvergenceError, InputError
from .hertz import check_material

EXTERIOR, ADHESION, SLIP = 0, 1, 2
# the largest contact solved (elements in contact): large contacts take their products by FFT, with memory
# O(grid) (KalkerSolver.tangential_memory: about 0.5 kB per grid element and 1 kB per contact element, within
# 10 % of a measured peak), checked against the limit MEMORY_LIMIT; with the grid cap below, the default limit
# binds only where a caller lowers it
MAX_CONTACT_ELEMENTS = 100_000
MEMORY_LIMIT = 2 * 1024**3          # bytes
MAX_GRID_ELEMENTS = 200_000
# the spin term's lateral offset as a fraction of the rolling step (CONTACT's FACPHI; see docs/kalker.md for the
# grid convergence of both choices that fixes this default)
SPIN_OFFSET = 0.0
STEADY_NEWTON_ITERATIONS = 60       # semismooth Newton iterations of a steady solve (8-12 on the metro case)
# grids of at least this many elements take their influence products by FFT (contact.convolution); below it the
# dense products over the loaded elements are faster (measured crossover, docs/kalker.md)
FFT_GRID_ELEMENTS = 1000
# contacts of more elements solve their tangential problem matrix-free (contact.tangential_krylov) instead of
# with the dense coupling (32 (2m)^2 bytes); measured crossovers on the metro case (docs/kalker.md)
DENSE_STEADY_ELEMENTS = 400
DENSE_TRANSIENT_ELEMENTS = 700
# the normal problem on its candidate elements (KalkerSolver._normal_on_candidates): with a prescribed force, the
# warm start's guess of the approach is raised by this fraction of its depth below the lowest h (a retry's by the
# second); the candidates are used while they are at most this fraction of the grid and at most this many (their
# dense matrix, 8 m^2 bytes)
CANDIDATE_MARGIN = 1.25
CANDIDATE_RETRY_MARGIN = 0.1
CANDIDATE_FRACTION = 0.5
CANDIDATE_DENSE_ELEMENTS = 2000
# sweeps combined by the transient Gauss-Seidel's Anderson mixing (_tangential_gs): 3 and 5 measured on the metro
# case at 0.5 mm, 100 steps from rest: 2078 and 1869 sweeps against 3045 without (docs/kalker.md)
GS_ANDERSON_MEMORY = 5


# ------------------------------------------------------------------------------------------------ grid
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


# ------------------------------------------------------------------------------------ influence numbers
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
def _influence_tables(dx, dy, nx, ny, shear_modulus, nu):
    """Toeplitz tables over offsets di in [-nx, nx], dj in [-(ny - 1), ny - 1]: normal, xx, xy, yy."""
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
        self.normal, self.xx, self.xy, self.yy = _influence_tables(grid.dx, grid.dy, grid.nx, grid.ny,
                                                                   self.shear_modulus, self.poisson_ratio)

    @property
    def nbytes(self) -> int:
        return self.normal.nbytes * 4


# ------------------------------------------------------------------------------------------- normal
@njit(cache=True, fastmath=True)
def _normal_apply(an, nx, ny, src, val, nsrc, out):
    """out[I] = sum_J an[I - J] val[J] over the listed sources J (flat index i * ny + j)."""
    for k in range(nx * ny):
        out[k] = 0.0
    for s in range(nsrc):
        jj = src[s]
        v = val[jj]
        if v == 0.0:
            continue
        i0, j0 = jj // ny, jj % ny
        for i in range(nx):
            row = an[i - i0 + nx]
            base = i * ny
            off = ny - 1 - j0
            for j in range(ny):
                out[base + j] += row[j + off] * v


@njit(cache=True)
def _normal_submatrix(idx, an, nx, ny):
    """Normal influence matrix (m, m) between the grid elements ``idx`` (flat indices, row-major (nx, ny)) from
    the Toeplitz table ``an``: A[k, l] = an[i_k - i_l + nx, j_k - j_l + ny - 1]."""
    m = idx.size
    ii = idx // ny
    jj = idx % ny
    out = np.empty((m, m))
    for a in range(m):
        di = ii[a] + nx
        dj = jj[a] + ny - 1
        for b in range(m):
            out[a, b] = an[di - ii[b], dj - jj[b]]
    return out


@njit(cache=True)
def _add_symmetric_product(dense, v, out):
    """out += dense v for a symmetric matrix: the sum of the rows (contiguous) of v's nonzero entries, so a
    contact on half the grid reads half the matrix (a full matrix-vector product reads all of it)."""
    n = out.size
    for k in range(v.size):
        val = v[k]
        if val != 0.0:
            row = dense[k]
            for e in range(n):
                out[e] += row[e] * val


@njit(cache=True)
def _normal_solve(h, an, nx, ny, area, force, approach, force_control, p, tol, maxit, dense):
    """Polonsky-Keer conjugate gradients. Returns (p, approach, iterations, converged).

    The products u = A p use the dense (n, n) influence matrix ``dense`` (symmetric; its rows of the loaded
    elements, :func:`_add_symmetric_product`; grids below FFT_GRID_ELEMENTS); ``an`` gives the element's own
    compliance.

    force_control: total force prescribed (approach is an output); otherwise the approach is prescribed and
    h - approach is the gap to close. ``h``, ``p`` and ``dense`` may be those of a subset of the grid's
    elements (the candidates of :meth:`KalkerSolver.normal`); ``an``, nx and ny stay the whole grid's.
    """
    n = h.size
    src = np.empty(n, dtype=np.int64)
    u = np.empty(n)
    r = np.empty(n)
    t = np.zeros(n)
    g = np.empty(n)
    hh = h.copy()
    if not force_control:
        for k in range(n):
            hh[k] = h[k] - approach
    # starting point: the given p if it carries load, else uniform pressure where h is smallest
    total = 0.0
    for k in range(n):
        total += p[k]
    if total <= 0.0:
        hmin = hh.min()
        span = max(hh.max() - hmin, 1e-30)
        cnt = 0
        for k in range(n):
            if hh[k] <= hmin + 0.2 * span:
                cnt += 1
        for k in range(n):
            p[k] = (1.0 if hh[k] <= hmin + 0.2 * span else 0.0)
        scale0 = (force / (area * cnt)) if force_control else 1e6
        for k in range(n):
            p[k] *= scale0
    elif force_control:
        # a warm start carries the previous step's force: scaled to this one before the first direction, as the
        # later rescalings (exact while the directions sum to zero) would otherwise put an error outside the
        # conjugate directions. Unscaled, a re-evaluation step whose warm start was 7e-5 off in force stalled at
        # a gap error of 3e-6 ... 3e-5 of the deformation for 5000 iterations.
        scale0 = force / (area * total)
        for k in range(n):
            p[k] *= scale0
    g_old = 1.0
    delta_flag = 0
    converged = False
    it = 0
    gbar = 0.0
    for it in range(1, maxit + 1):
        nsrc = 0
        for k in range(n):
            if p[k] > 0.0:
                src[nsrc] = k
                nsrc += 1
        u[:] = 0.0
        _add_symmetric_product(dense, p, u)
        gbar = 0.0
        for s in range(nsrc):
            k = src[s]
            gbar += u[k] + hh[k]
        if nsrc > 0:
            gbar /= nsrc
        for k in range(n):
            g[k] = u[k] + hh[k] - (gbar if force_control else 0.0)
        G = 0.0
        for s in range(nsrc):
            G += g[src[s]] ** 2
        ratio = G / g_old if (delta_flag and g_old > 0.0) else 0.0
        for k in range(n):
            if p[k] > 0.0:
                t[k] = g[k] + ratio * t[k]
            else:
                t[k] = 0.0
        g_old = G
        r[:] = 0.0
        _add_symmetric_product(dense, t, r)
        rbar = 0.0
        if force_control:
            for s in range(nsrc):
                rbar += r[src[s]]
            if nsrc > 0:
                rbar /= nsrc
        num = 0.0
        den = 0.0
        for s in range(nsrc):
            k = src[s]
            num += g[k] * t[k]
            den += (r[k] - rbar) * t[k]
        tau = num / den if den != 0.0 else 0.0
        # the overlap step -tau g needs a step length; where the contact set gives none (a single loaded
        # element has g = 0 after the force constraint), use the element's own compliance
        tau_new = tau if tau > 0.0 else 1.0 / an[nx, ny - 1]
        ptot = 0.0
        delta_flag = 1
        for k in range(n):
            pold = p[k]
            if pold > 0.0:
                pk = pold - tau * t[k]
                if pk < 0.0:
                    pk = 0.0
            else:
                pk = 0.0
                if g[k] < 0.0:
                    pk = -tau_new * g[k]
                    delta_flag = 0
            p[k] = pk
        if force_control:
            for k in range(n):
                ptot += p[k]
            if ptot <= 0.0:
                break
            scale = force / (area * ptot)
            for k in range(n):
                p[k] *= scale
        # converged when the gap on the contact set is zero to within tol times the deformation scale and
        # the contact set did not grow in this iteration
        res = 0.0
        hscale = 0.0
        for s in range(nsrc):
            k = src[s]
            res = max(res, abs(g[k]))
            hscale = max(hscale, abs(u[k]))
        if it > 1 and delta_flag and res <= tol * max(hscale, 1e-30):
            converged = True
            break
    # approach: at convergence the gap h + u - approach vanishes on the contact set, so the approach is the
    # mean of h + u there, gbar of the last iteration (its change in that iteration is within tol)
    if force_control:
        approach = gbar
    return p, approach, it, converged


# --------------------------------------------------------------------------------------- tangential
@njit(cache=True)
def _gather(idx, w, uprev, q, p, mu):
    """Compact vectors on the contact set: r0 = w - u' and q stacked [x..., y...], bound mu p."""
    m = idx.size
    ny = w.shape[2]
    r0 = np.empty(2 * m)
    q0 = np.empty(2 * m)
    bound = np.empty(m)
    for a in range(m):
        k = idx[a]
        i, j = k // ny, k % ny
        r0[a] = w[0, i, j] - uprev[0, i, j]
        r0[m + a] = w[1, i, j] - uprev[1, i, j]
        q0[a] = q[0, i, j]
        q0[m + a] = q[1, i, j]
        bound[a] = mu * p[k]
    return r0, q0, bound


@njit(cache=True)
def _scatter(idx, qv, sv, slip, nx, ny):
    """Fields (nx, ny) from the compact solution: traction, shift, state."""
    m = idx.size
    qx = np.zeros((nx, ny))
    qy = np.zeros((nx, ny))
    sx = np.zeros((nx, ny))
    sy = np.zeros((nx, ny))
    state = np.zeros((nx, ny), dtype=np.int8)
    for a in range(m):
        k = idx[a]
        i, j = k // ny, k % ny
        qx[i, j], qy[i, j] = qv[a], qv[m + a]
        sx[i, j], sy[i, j] = sv[a], sv[m + a]
        state[i, j] = SLIP if slip[a] else ADHESION
    return qx, qy, sx, sy, state


@njit(cache=True)
def _contact_list(p, nx, ny):
    """Flat indices of the elements with p > 0, ordered from the leading edge (largest i) backwards."""
    out = np.empty(nx * ny, dtype=np.int64)
    m = 0
    for i in range(nx - 1, -1, -1):
        for j in range(ny):
            k = i * ny + j
            if p[k] > 0.0:
                out[m] = k
                m += 1
    return out[:m]


@njit(cache=True, fastmath=True)
def _shifted_displacement(qx, qy, axx, axy, ayy, nx, ny, shift_i, targets, ux, uy):
    """Tangential displacement at the target elements seen from x + shift_i * dx, due to traction (qx, qy)."""
    for t in range(targets.size):
        ux[targets[t]] = 0.0
        uy[targets[t]] = 0.0
    for src in range(nx * ny):
        vx, vy = qx[src], qy[src]
        if vx == 0.0 and vy == 0.0:
            continue
        i0, j0 = src // ny, src % ny
        for t in range(targets.size):
            k = targets[t]
            a = k // ny - i0 + shift_i + nx
            b = k % ny - j0 + ny - 1
            ux[k] += axx[a, b] * vx + axy[a, b] * vy
            uy[k] += axy[a, b] * vx + ayy[a, b] * vy


@njit(cache=True)
def _local_slip_direction(rx, ry, g, cxx, cyy):
    """Angle of the slip direction for the local Coulomb problem S = r + C q, q = -g e(theta), S || e."""
    th = math.atan2(ry, rx)
    d = g * (cyy - cxx)
    for _ in range(6):
        s, c = math.sin(th), math.cos(th)
        f = rx * s - ry * c + d * s * c
        fp = rx * c + ry * s + d * (c * c - s * s)
        if fp == 0.0:
            break
        step = f / fp
        th -= step
        if abs(step) < 1e-14:
            break
    return th


@njit(cache=True, fastmath=True)
def _gs_sweep(K, S, g, q, slip):
    """One block Gauss-Seidel sweep over the m contact elements with the exact local Coulomb problem: q and
    S = r0 + K q updated in place, slip mask set. Returns the largest traction change (Pa)."""
    m = g.size
    maxdq = 0.0
    for a_ in range(m):
        cxx, cyy = K[a_, a_], K[m + a_, m + a_]
        ga = g[a_]
        rx = S[a_] - cxx * q[a_]
        ry = S[m + a_] - cyy * q[m + a_]
        tx = -rx / cxx
        ty = -ry / cyy
        if tx * tx + ty * ty <= ga * ga:
            nqx, nqy = tx, ty
            slip[a_] = False
        else:
            th = _local_slip_direction(rx, ry, ga, cxx, cyy)
            nqx, nqy = -ga * math.cos(th), -ga * math.sin(th)
            slip[a_] = True
        dqx, dqy = nqx - q[a_], nqy - q[m + a_]
        if dqx != 0.0 or dqy != 0.0:
            maxdq = max(maxdq, abs(dqx), abs(dqy))
            rowx = K[a_]
            rowy = K[m + a_]
            for b_ in range(2 * m):
                S[b_] += rowx[b_] * dqx + rowy[b_] * dqy
            q[a_], q[m + a_] = nqx, nqy
    return maxdq


@njit(cache=True, fastmath=True)
def _tangential_gs(K, r0, g, q, tol, maxit):
    """Block Gauss-Seidel with the exact local Coulomb problem, on the m elements in contact, accelerated by
    Anderson mixing of the last sweeps.

    K (2m, 2m) symmetric coupling [[xx, xy], [yx, yy]] of the contact set (transient and shift problems),
    r0 (2m,) the shift without the unknown traction (w - u'), g (m,) the traction bound mu p, q (2m,) the
    traction, updated in place (warm start on entry). Shift S = r0 + K q. Returns (S, slip mask, sweeps,
    converged).

    Converged when one plain sweep changes no traction by more than tol * max g: the fixed point of the sweep
    is Coulomb's law. Between sweeps, the traction is replaced by the combination of the last
    GS_ANDERSON_MEMORY + 1 sweep outputs (GS_ANDERSON_MEMORY differences) whose sweep changes (residuals)
    combine to the least norm (Anderson 1965, J. ACM 12; as a quasi-Newton method: Walker & Ni 2011, SIAM J.
    Numer. Anal. 49). S is linear in q, so the combined traction's shift is the same combination of the stored
    shifts (no product with K); the returned shift is computed afresh. On the metro case at 0.5 mm, 100 steps
    from rest took 3045 sweeps without mixing and 1869 with it (docs/kalker.md). A residual that grows over a
    sweep clears the history (the contact state changed). GS_ANDERSON_MEMORY is compiled into the cached
    kernel: changing it at run time has no effect.
    """
    m = g.size
    n2 = 2 * m
    S = r0.copy()
    _add_symmetric_product(K, q, S)
    gmax = 0.0
    for a_ in range(m):
        gmax = max(gmax, g[a_])
    slip = np.zeros(m, dtype=np.bool_)
    depth = GS_ANDERSON_MEMORY
    ring = depth + 1
    q_hist = np.empty((ring, n2))
    s_hist = np.empty((ring, n2))
    f_hist = np.empty((ring, n2))
    dF = np.empty((depth, n2))
    gram = np.empty((depth, depth))
    rhs = np.empty(depth)
    q_in = np.empty(n2)
    stored = 0
    head = 0
    previous = np.inf
    mixed = False
    converged = False
    sweep = 0
    for sweep in range(1, maxit + 1):
        q_in[:] = q
        maxdq = _gs_sweep(K, S, g, q, slip)
        if maxdq <= tol * max(gmax, 1e-300):
            converged = True
            break
        slot = head % ring
        norm2 = 0.0
        for e in range(n2):
            f = q[e] - q_in[e]
            f_hist[slot, e] = f
            q_hist[slot, e] = q[e]
            s_hist[slot, e] = S[e]
            norm2 += f * f
        if norm2 > 4.0 * previous:
            stored = 0
        previous = norm2
        head += 1
        stored = min(stored + 1, ring)
        k = stored - 1
        if k == 0:
            continue
        for c in range(k):
            new, old = (head - 1 - c) % ring, (head - 2 - c) % ring
            for e in range(n2):
                dF[c, e] = f_hist[new, e] - f_hist[old, e]
        trace = 0.0
        for c in range(k):
            acc = 0.0
            for e in range(n2):
                acc += dF[c, e] * f_hist[slot, e]
            rhs[c] = acc
            for d in range(c, k):
                acc = 0.0
                for e in range(n2):
                    acc += dF[c, e] * dF[d, e]
                gram[c, d] = acc
                gram[d, c] = acc
            trace += gram[c, c]
        if not trace > 0.0:                    # no change between the stored sweeps: nothing to combine
            continue
        for c in range(k):
            gram[c, c] += 1e-10 * trace / k    # Tikhonov: nearly dependent differences stay solvable
        gamma = np.linalg.solve(gram[:k, :k], rhs[:k])
        mixed = True
        for c in range(k):
            new, old = (head - 1 - c) % ring, (head - 2 - c) % ring
            gc = gamma[c]
            for e in range(n2):
                q[e] -= gc * (q_hist[new, e] - q_hist[old, e])
                S[e] -= gc * (s_hist[new, e] - s_hist[old, e])
    if mixed:
        # the mixed shifts carry the combination's round-off: the returned shift is computed afresh
        S[:] = r0
        _add_symmetric_product(K, q, S)
    for a_ in range(m):
        if not slip[a_]:
            S[a_] = 0.0
            S[m + a_] = 0.0
    return S, slip, sweep, converged


@njit(cache=True)
def _strip_theory_start(p, w, mu, dx, shear_modulus, out):
    """A start for the steady tangential problem from strip theory: each grid row (fixed y) is marched from
    the leading edge (high x index, where material enters) with a local compliance L per element, adhesion
    while |q| <= mu p (q_i = q_(i+1) - w_i / L) and the trial traction scaled to the bound where it exceeds it
    (FASTSIM's rule on the actual pressure). L = 8 a / (3 C G) is Kalker's simplified-theory flexibility with
    a the row's half-length in contact and C = 3.8, the mean of C11 and C22 for a circle (Kalker 1990, table
    E.3; 4.1 and 3.5 at nu 0.28). Only a start: Newton's result does not depend on it, but on the metro case
    it cuts Newton's iterations at 0.5 mm from 10 to 6 (at 1 mm from 7 to 4; C = 2 or 6 still give 7-8)."""
    nx, ny = p.shape
    for j in range(ny):
        first, last, count = -1, -1, 0
        for i in range(nx):
            if p[i, j] > 0.0:
                count += 1
                last = i
                if first < 0:
                    first = i
        if count == 0:
            continue
        flexibility = 8.0 * 0.5 * count * dx / (3.0 * 3.8 * shear_modulus)
        qx, qy = 0.0, 0.0
        for i in range(last, first - 1, -1):
            if p[i, j] <= 0.0:
                qx, qy = 0.0, 0.0
                continue
            qx -= w[0, i, j] / flexibility
            qy -= w[1, i, j] / flexibility
            bound = mu * p[i, j]
            mag = math.sqrt(qx * qx + qy * qy)
            if mag > bound:
                qx *= bound / mag
                qy *= bound / mag
            out[0, i, j] = qx
            out[1, i, j] = qy


@njit(cache=True, fastmath=True)
def _coupling_blocks(idx, axx, axy, ayy, nx, ny, steady):
    """Dense coupling of the listed elements: K[t, s] = influence of source s on target t, as one
    (2m, 2m) matrix [[xx, xy], [yx, yy]] (steady: A - A(x + dx))."""
    m = idx.size
    out = np.empty((2 * m, 2 * m))
    ci = ny - 1
    for b_ in range(m):
        src = idx[b_]
        i0, j0 = src // ny, src % ny
        for a_ in range(m):
            k = idx[a_]
            di = k // ny - i0 + nx
            dj = k % ny - j0 + ci
            vxx, vxy, vyy = axx[di, dj], axy[di, dj], ayy[di, dj]
            if steady:
                vxx -= axx[di + 1, dj]
                vxy -= axy[di + 1, dj]
                vyy -= ayy[di + 1, dj]
            out[a_, b_] = vxx
            out[a_, m + b_] = vxy
            out[m + a_, b_] = vxy
            out[m + a_, m + b_] = vyy
    return out


def _check_coulomb(q, S, slip, g, tol=1e-6):
    """Raise ConvergenceError unless (q, S) obeys Coulomb's law: |q| <= g everywhere and, in slip, |q| = g with q
    opposite to S (adhesion elements have S = 0 by construction)."""
    m = g.size
    qx, qy, sx, sy = q[:m], q[m:], S[:m], S[m:]
    mag = np.hypot(qx, qy)
    smag = np.hypot(sx, sy)
    scale = max(g.max(initial=0.0), 1e-300)
    if np.any(mag > g + tol * scale):
        raise ConvergenceError("tangential solution exceeds the traction bound")
    moving = slip & (smag > 0) & (g > 0)
    cos = (qx[moving] * sx[moving] + qy[moving] * sy[moving]) / (mag[moving] * smag[moving] + 1e-300)
    if np.any(cos > -1 + 1e-3) or np.any(np.abs(mag[moving] - g[moving]) > tol * scale):
        raise ConvergenceError("tangential solution breaks Coulomb's law in the slip area")


@njit(cache=True, fastmath=True)
def _coulomb_residual(K, w, g, rho, q, S, z, F):
    """S = w + K q; z = q - rho S; F = q - P(z) with P the projection onto the discs |q_a| <= g_a.
    Returns (max |F|, |F|) (Pa)."""
    m = g.size
    n2 = 2 * m
    for a_ in range(n2):
        acc = w[a_]
        row = K[a_]
        for b_ in range(n2):
            acc += row[b_] * q[b_]
        S[a_] = acc
    worst = 0.0
    norm2 = 0.0
    for a_ in range(m):
        zx = q[a_] - rho[a_] * S[a_]
        zy = q[m + a_] - rho[a_] * S[m + a_]
        z[a_], z[m + a_] = zx, zy
        mag = math.sqrt(zx * zx + zy * zy)
        if mag > g[a_]:
            sc = g[a_] / mag
            zx *= sc
            zy *= sc
        fx, fy = q[a_] - zx, q[m + a_] - zy
        F[a_], F[m + a_] = fx, fy
        worst = max(worst, abs(fx), abs(fy))
        norm2 += fx * fx + fy * fy
    return worst, math.sqrt(norm2)


@njit(cache=True, fastmath=True)
def _newton_step(K, g, rho, z, F, col, tx, ty, alpha):
    """The Newton step dq of :func:`_steady_newton`: J dq = -F with J = I - D (I - rho K), solved in reduced
    form. At a slip element (|z| > g; n = z/|z|, t its normal, f = g/|z|) D kills n, so J's n-row reads
    n . dq = -n . F (known), and its t-row (1 - f) t . dq + f rho t . (K dq) = -t . F; at an adhesion element
    D = I and J's rows are rho (K dq) = -F. Unknowns: dq at adhesion elements (2 each) and t . dq at slip
    elements (1 each): a dense system of 2 n_adhesion + n_slip instead of 2 m equations."""
    m = g.size
    n2 = 2 * m
    nr = 0
    for a_ in range(m):
        zx, zy = z[a_], z[m + a_]
        mag = math.sqrt(zx * zx + zy * zy)
        if mag > g[a_]:
            col[a_] = -1 - nr                     # slip: one unknown (t . dq)
            tx[a_], ty[a_] = -zy / mag, zx / mag
            fn = -(F[a_] * zx + F[m + a_] * zy) / mag
            alpha[a_], alpha[m + a_] = fn * zx / mag, fn * zy / mag      # the known part (n . dq) n
            nr += 1
        else:
            col[a_] = nr                          # adhesion: two unknowns (dq_x, dq_y)
            alpha[a_], alpha[m + a_] = 0.0, 0.0
            nr += 2
    R = np.zeros((nr, nr))
    rhs = np.empty(nr)
    Ka = np.empty(n2)                             # K alpha: the known part's shift
    for i_ in range(n2):
        acc = 0.0
        row = K[i_]
        for b_ in range(n2):
            acc += row[b_] * alpha[b_]
        Ka[i_] = acc
    for a_ in range(m):
        rowx = K[a_]
        rowy = K[m + a_]
        c = col[a_]
        if c >= 0:                                # adhesion rows: (K dq)_a = -F_a / rho_a
            r = c
            rhs[r] = -F[a_] / rho[a_] - Ka[a_]
            rhs[r + 1] = -F[m + a_] / rho[a_] - Ka[m + a_]
            for b_ in range(m):
                cb = col[b_]
                if cb >= 0:
                    R[r, cb] = rowx[b_]
                    R[r, cb + 1] = rowx[m + b_]
                    R[r + 1, cb] = rowy[b_]
                    R[r + 1, cb + 1] = rowy[m + b_]
                else:
                    k = -1 - cb
                    R[r, k] = rowx[b_] * tx[b_] + rowx[m + b_] * ty[b_]
                    R[r + 1, k] = rowy[b_] * tx[b_] + rowy[m + b_] * ty[b_]
        else:                                     # slip row: (1 - f) t.dq + f rho t.(K dq) = -t.F
            r = -1 - c
            zx, zy = z[a_], z[m + a_]
            f = g[a_] / math.sqrt(zx * zx + zy * zy)
            ta, tb = tx[a_], ty[a_]
            fr = f * rho[a_]
            rhs[r] = -(F[a_] * ta + F[m + a_] * tb) - fr * (ta * Ka[a_] + tb * Ka[m + a_])
            for b_ in range(m):
                cb = col[b_]
                kx_x = ta * rowx[b_] + tb * rowy[b_]           # t . K[:, b_x]
                kx_y = ta * rowx[m + b_] + tb * rowy[m + b_]   # t . K[:, b_y]
                if cb >= 0:
                    R[r, cb] = fr * kx_x
                    R[r, cb + 1] = fr * kx_y
                else:
                    k = -1 - cb
                    R[r, k] = fr * (kx_x * tx[b_] + kx_y * ty[b_])
            R[r, r] += 1.0 - f
    sol = np.linalg.solve(R, rhs)
    step = np.empty(n2)
    for a_ in range(m):
        c = col[a_]
        if c >= 0:
            step[a_], step[m + a_] = sol[c], sol[c + 1]
        else:
            beta = sol[-1 - c]
            step[a_] = alpha[a_] + beta * tx[a_]
            step[m + a_] = alpha[m + a_] + beta * ty[a_]
    return step


@njit(cache=True, fastmath=True)
def _steady_newton(K, w, g, q, tol, maxit):
    """Steady rolling's tangential problem S = w + K q with Coulomb friction by a semismooth Newton method.

    K (2m, 2m) is the non-symmetric steady coupling A - A(x + dx) of the contact set, w (2m,) the rigid shift,
    g (m,) the traction bound mu p, q (2m,) the traction (start on entry, solution on exit). Coulomb's law
    (|q| <= g; S = 0 where |q| < g; q = -g S/|S| where S != 0) is the fixed point q = P(q - rho S) of the
    projection P onto the discs, for any positive scalar rho per element (one rho for both directions: with
    different rho in x and y the fixed point no longer has q opposite to S); here rho_a = 1/C_aa with C_aa the
    element's own steady compliance (2 / (C_xx + C_yy) of its diagonal block). Newton's method on
    F(q) = q - P(q - rho S(q)) with the generalised Jacobian J = I - D (I - rho K), D = dP/dz (identity inside
    the disc, g/|z| (I - n n^T) outside), and a backtracking line search on |F| (on max |F| the metro case took
    12 iterations at 0.5 mm, on |F| 10, as counted in ``iterations``; the convergence test stays
    max |F| <= tol max g) (Alart & Curnier 1991, Comput. Methods Appl. Mech. Engrg 92, for the formulation;
    Vollebregt 2014, JOTA 162, on why a Gauss-Seidel sweep fails for the steady operator: its strong upwind
    coupling equals the diagonal). Returns (S, slip mask, iterations, converged).
    """
    m = g.size
    n2 = 2 * m
    rho = np.empty(m)
    gmax = 0.0
    for a_ in range(m):
        rho[a_] = 2.0 / (K[a_, a_] + K[m + a_, m + a_])
        gmax = max(gmax, g[a_])
    limit = tol * max(gmax, 1e-300)
    S = np.empty(n2)
    z = np.empty(n2)
    F = np.empty(n2)
    St = np.empty(n2)
    zt = np.empty(n2)
    Ft = np.empty(n2)
    qt = np.empty(n2)
    col = np.empty(m, dtype=np.int64)
    tx = np.empty(m)
    ty = np.empty(m)
    alpha = np.empty(2 * m)
    worst, norm = _coulomb_residual(K, w, g, rho, q, S, z, F)
    converged = False
    it = 0
    for it in range(1, maxit + 1):
        if worst <= limit:
            converged = True
            break
        step = _newton_step(K, g, rho, z, F, col, tx, ty, alpha)
        lam = 1.0
        while True:
            for b_ in range(n2):
                qt[b_] = q[b_] + lam * step[b_]
            trial, trial_norm = _coulomb_residual(K, w, g, rho, qt, St, zt, Ft)
            if trial_norm < (1.0 - 1e-4 * lam) * norm or lam < 1e-3:
                break
            lam *= 0.5
        for b_ in range(n2):
            q[b_], S[b_], z[b_], F[b_] = qt[b_], St[b_], zt[b_], Ft[b_]
        worst, norm = trial, trial_norm
    if not converged and worst <= limit:      # the last step reached the tolerance
        converged = True
    # the final state: the traction projected onto the discs (|q| <= g exactly; it moves by F, within the
    # tolerance), slip where it is on the bound, adhesion elements' shift exactly zero
    for b_ in range(n2):
        q[b_] -= F[b_]
    _coulomb_residual(K, w, g, rho, q, S, z, F)
    slip = np.zeros(m, dtype=np.bool_)
    for a_ in range(m):
        zx, zy = z[a_], z[m + a_]
        if zx * zx + zy * zy > g[a_] * g[a_] or g[a_] <= 0.0:
            slip[a_] = True
        else:
            S[a_] = 0.0
            S[m + a_] = 0.0
    return S, slip, it, converged


# ---------------------------------------------------------------------------------------- results
MODES = ("normal", "shift", "steady", "transient")


@dataclass
class KalkerResult:
    """Solution of one contact problem (or one transient step) on a grid; fields are arrays (nx, ny), SI.

    ``shift_x``, ``shift_y`` are the slip distances of the step (m) over the travelled distance
    ``step_length`` (rolling) or the local slip of the shift problem; ``state`` is 0 exterior, 1 adhesion,
    2 slip. Forces act on the upper body (the wheel), Kalker's convention.
    """

    grid: Grid
    mode: str
    pressure: np.ndarray
    traction_x: np.ndarray
    traction_y: np.ndarray
    shift_x: np.ndarray
    shift_y: np.ndarray
    state: np.ndarray
    approach: float
    friction: float
    creepages: tuple = (0.0, 0.0, 0.0)
    rigid_shift: tuple = (0.0, 0.0)
    step_length: float = 0.0
    speed: float | None = None
    iterations: dict = field(default_factory=dict)

    @property
    def normal_force(self) -> float:
        return float(self.pressure.sum() * self.grid.area)

    @property
    def fx(self) -> float:
        return float(self.traction_x.sum() * self.grid.area)

    @property
    def fy(self) -> float:
        return float(self.traction_y.sum() * self.grid.area)

    @property
    def mz(self) -> float:
        X, Y = self.grid.mesh()
        return float(np.sum(X * self.traction_y - Y * self.traction_x) * self.grid.area)

    @property
    def n_contact(self) -> int:
        return int(np.count_nonzero(self.pressure > 0))

    @property
    def n_adhesion(self) -> int:
        return int(np.count_nonzero(self.state == ADHESION))

    @property
    def n_slip(self) -> int:
        return int(np.count_nonzero(self.state == SLIP))

    @property
    def max_pressure(self) -> float:
        return float(self.pressure.max())

    @property
    def frictional_work_per_distance(self) -> float:
        """Energy dissipated by friction per metre rolled (N = J/m); 0 for the shift and normal problems."""
        if self.step_length <= 0:
            return 0.0
        work = -np.sum(self.traction_x * self.shift_x + self.traction_y * self.shift_y) * self.grid.area
        return float(work / self.step_length)

    @property
    def frictional_power(self) -> float | None:
        """Frictional power (W) at the rolling speed, if known."""
        return None if self.speed is None else self.frictional_work_per_distance * self.speed

    def slip_velocity(self):
        """Local slip velocity (m/s) components, arrays (nx, ny); needs the rolling speed."""
        if self.speed is None or self.step_length <= 0:
            raise ValueError("slip velocity needs a rolling speed")
        f = self.speed / self.step_length
        return self.shift_x * f, self.shift_y * f

    def summary(self) -> dict:
        """Totals as a JSON-ready dict (SI units)."""
        return {"mode": self.mode, "normal_force": self.normal_force, "fx": self.fx, "fy": self.fy,
                "mz": self.mz, "approach": self.approach, "max_pressure": self.max_pressure,
                "n_contact": self.n_contact, "n_adhesion": self.n_adhesion, "n_slip": self.n_slip,
                "creepages": list(self.creepages), "shift": list(self.rigid_shift),
                "frictional_power": self.frictional_power,
                "frictional_work_per_distance": self.frictional_work_per_distance,
                "element_size": [self.grid.dx, self.grid.dy], "grid": [self.grid.nx, self.grid.ny],
                "iterations": dict(self.iterations)}

    def fields(self) -> dict:
        """Element fields (arrays (nx, ny)) with the element centre coordinates X, Y (m), for ``np.savez``."""
        X, Y = self.grid.mesh()
        return {"X": X, "Y": Y, "pressure": self.pressure, "traction_x": self.traction_x,
                "traction_y": self.traction_y, "shift_x": self.shift_x, "shift_y": self.shift_y,
                "state": self.state}

    def to_pandas(self):
        """One row per element (SI units)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v).ravel() for k, v in self.fields().items()})


# ----------------------------------------------------------------------------------------- solver
class KalkerSolver:
    """Kalker's variational method on one grid (influence coefficients computed once and reused).

    Parameters: ``grid`` (:class:`Grid`), shear modulus G (Pa), Poisson ratio nu, friction coefficient mu,
    ``tol`` relative tolerance of the iterations.
    """

    def __init__(self, grid: Grid, shear_modulus: float, poisson_ratio: float, friction: float,
                 tol: float = 1e-8, max_iterations: int = 5000, spin_offset: float = SPIN_OFFSET,
                 max_contact_elements: int = MAX_CONTACT_ELEMENTS, memory_limit: int = MEMORY_LIMIT):
        if not (math.isfinite(friction) and friction >= 0):
            raise InputError(f"friction coefficient must be >= 0, got {friction}")
        if not (math.isfinite(spin_offset) and -1.0 <= spin_offset <= 1.0):
            raise InputError(f"spin_offset must lie between -1 and 1 (a fraction of the element), got {spin_offset}")
        self.spin_offset = float(spin_offset)
        # the dense tangential solvers need 32 (2m)^2 bytes for m contact elements: a study may lift the cap
        self.max_contact_elements = int(max_contact_elements)
        self.memory_limit = int(memory_limit)
        self.grid = grid
        self.influence = Influence(grid, shear_modulus, poisson_ratio)
        self.friction = float(friction)
        self.tol = tol
        self.max_iterations = max_iterations
        self._block_cache = None
        self._mesh = grid.mesh()
        # steady solves whose Newton method did not converge and fell back to marching transient steps
        # (counted and reported, never hidden; none on any case so far)
        self.fallbacks = 0

    def _normal_matrix(self):
        """The dense normal influence matrix (n, n) of a grid below FFT_GRID_ELEMENTS (at most 8 MB): its
        products read its contiguous rows, several times faster than the loop over the Toeplitz table."""
        if getattr(self, "_dense_normal", None) is None:
            g = self.grid
            i, j = np.divmod(np.arange(g.nx * g.ny), g.ny)
            self._dense_normal = np.ascontiguousarray(
                self.influence.normal[i[:, None] - i[None, :] + g.nx, j[:, None] - j[None, :] + g.ny - 1])
        return self._dense_normal

    def tangential_memory(self, n_contact: int) -> int:
        """Bytes a tangential solve of ``n_contact`` elements needs beyond the grid's own tables: the dense
        couplings (up to three (2m)^2 matrices cached, and the Newton matrix) for small contacts, else the FFT
        spectra and work arrays of the grid and the GMRES basis (61 vectors of 2m)."""
        m = int(n_contact)
        if m <= max(DENSE_STEADY_ELEMENTS, DENSE_TRANSIENT_ELEMENTS):
            return 4 * 8 * (2 * m) ** 2
        n = self.grid.nx * self.grid.ny
        return 9 * n * (4 * 16 // 2 + 3 * 8) + 70 * 2 * m * 8

    def _convolution(self, shift: int = 0):
        """The FFT convolutions of this grid's influence tables (built on first use)."""
        key = f"_conv{shift}"
        if getattr(self, key, None) is None:
            inf = self.influence
            setattr(self, key, GridConvolution({"normal": inf.normal, "xx": inf.xx, "xy": inf.xy, "yy": inf.yy},
                                               self.grid.nx, self.grid.ny, shift))
        return getattr(self, key)

    def clear_cache(self) -> None:
        """Forget the cached coupling of the last contact set (e.g. to time a solve from scratch)."""
        self._block_cache = None

    # ---------------------------------------------------------------- normal problem
    def _check_h(self, h):
        if np.iscomplexobj(h):
            raise InputError("undeformed distance must be real")
        h = np.asarray(h, dtype=float)
        g = self.grid
        if h.shape != (g.nx, g.ny):
            raise InputError(f"undeformed distance has shape {h.shape}, the grid needs ({g.nx}, {g.ny})")
        if not np.all(np.isfinite(h)):
            raise InputError("undeformed distance contains NaN or infinite values")
        return np.ascontiguousarray(h)

    def normal(self, h, normal_force: float | None = None, approach: float | None = None, warm=None):
        """Pressure (Pa, (nx, ny)), approach (m) and iteration count for the undeformed distance h (m).

        Exactly one of ``normal_force`` (N) and ``approach`` (m) is prescribed; ``warm`` is an optional
        starting pressure (a previous step's).
        """
        h = self._check_h(h)
        if (normal_force is None) == (approach is None):
            raise InputError("prescribe exactly one of normal_force and approach")
        if normal_force is not None and not (math.isfinite(normal_force) and normal_force > 0):
            raise InputError(f"normal_force must be positive, got {normal_force}")
        if approach is not None and not math.isfinite(approach):
            raise InputError(f"approach must be finite, got {approach}")
        g = self.grid
        p = np.zeros(g.nx * g.ny) if warm is None else np.maximum(np.array(warm, dtype=float).ravel(), 0.0)
        if p.size != g.nx * g.ny or not np.all(np.isfinite(p)):
            p = np.zeros(g.nx * g.ny)
        force_control = normal_force is not None
        solved = self._normal_on_candidates(h, normal_force, approach, p)
        if solved is not None:
            p, delta, its, ok = solved
        else:
            # on the whole grid: refuse an oversized contact before the solve (the candidates are few by design);
            # with a prescribed force, a warm start's contact (the previous step's) scaled as a Hertz area with
            # the force, F^(2/3), is the estimate where it has one (the curvature estimate costs 0.1 ms a step)
            warm_contact = np.count_nonzero(p > 0) if force_control else 0
            if warm_contact:
                warm_force = float(p.sum()) * g.area
                estimate = warm_contact * max(1.0, normal_force / warm_force) ** (2.0 / 3.0)
            else:
                estimate = self.estimated_contact_elements(h, normal_force, approach)
            if estimate > 2 * self.max_contact_elements:
                raise ContactGridError(f"the contact would cover about {estimate:.0f} elements, more than twice "
                                       f"the solver's limit of {self.max_contact_elements}; use larger elements")
            force, gap = (normal_force, 0.0) if force_control else (0.0, approach)
            if g.nx * g.ny >= FFT_GRID_ELEMENTS:
                p, delta, its, ok = normal_solve_fft(h, self._convolution(), self.influence.normal[g.nx, g.ny - 1],
                                                     g.area, force, gap, force_control, p.reshape(g.nx, g.ny),
                                                     self.tol, self.max_iterations)
            else:
                p, delta, its, ok = _normal_solve(h.ravel(), self.influence.normal, g.nx, g.ny, g.area, force, gap,
                                                  force_control, p, self.tol, self.max_iterations,
                                                  self._normal_matrix())
        if not ok:
            raise ConvergenceError(f"normal problem did not converge in {its} iterations")
        p = p.reshape(g.nx, g.ny)
        if not force_control and not np.any(p > 0):
            raise InputError("no contact: the approach does not close the undeformed distance")
        self._check_covered(p)
        n_contact = int(np.count_nonzero(p > 0))
        if n_contact < 3:
            raise ContactGridError(f"the contact covers only {n_contact} element(s); use smaller elements")
        if n_contact > self.max_contact_elements:
            raise InputError(f"the contact covers {n_contact} elements, more than the solver's limit of "
                             f"{self.max_contact_elements}; use larger elements")
        need = self.tangential_memory(n_contact)
        if need > self.memory_limit:
            raise InputError(f"the tangential problem of {n_contact} contact elements on a {g.nx} x {g.ny} grid "
                             f"would need about {need / 1e9:.2f} GB, more than the limit of "
                             f"{self.memory_limit / 1e9:.2f} GB; use larger elements or a smaller potential area")
        return p, float(delta), int(its)

    def _normal_on_candidates(self, h, normal_force, approach, p):
        """The normal problem on the elements that can carry pressure, or None to solve on the whole grid.

        An element with h >= approach cannot be in contact: its gap h + u - approach is never negative, as the
        displacements u of compressive pressures are positive. So with a prescribed approach the candidates
        {h < approach} give the whole grid's solution. With a prescribed force the approach is guessed from the
        warm start (at least the largest h of its contact set, where h + u = approach) and the solve repeated
        on more elements until no element outside reaches below the approach found: again the exact solution.
        Worth it where the potential area is much larger than the contact (the re-evaluation's 24 x 36 mm
        grid around a 60-element patch: 2.8 of 3 ms per step were dense products over all 864 elements)."""
        g = self.grid
        hf = h.ravel()
        n = hf.size
        force_control = normal_force is not None
        if force_control:
            loaded = p > 0
            if not loaded.any():
                return None
            # h + u = approach on the contact set, and at its edge u is about half the approach (Hertz): the
            # warm contact's highest h lies about halfway up, so the guess doubles its depth, and a bit more
            guess = float(hf[loaded].max())
            threshold = guess + CANDIDATE_MARGIN * (guess - float(hf.min()))
        else:
            threshold = float(approach)
        for _ in range(4):
            idx = np.flatnonzero(hf < threshold)
            if idx.size == 0 and not force_control:
                return np.zeros(n), float(approach), 0, True      # no element closes: the caller reports it
            if (idx.size > CANDIDATE_FRACTION * n or idx.size > min(CANDIDATE_DENSE_ELEMENTS, self.max_contact_elements)
                    or idx.size < 3):
                return None
            dense = _normal_submatrix(idx, self.influence.normal, g.nx, g.ny)
            sub, delta, its, ok = _normal_solve(hf[idx].copy(), self.influence.normal, g.nx, g.ny, g.area,
                                                normal_force if force_control else 0.0,
                                                0.0 if force_control else approach, force_control, p[idx].copy(),
                                                self.tol, self.max_iterations, dense)
            if not ok:
                return None                  # the whole grid's solve decides (and reports) convergence
            if not force_control or delta < threshold:
                full = np.zeros(n)
                full[idx] = sub
                return full, delta, its, ok
            threshold = delta + CANDIDATE_RETRY_MARGIN * (delta - float(hf.min()))
            p = np.zeros(n)
            p[idx] = sub
        return None

    def estimated_contact_elements(self, h, normal_force=None, approach=None) -> float:
        """A rough count of the contact elements before the solve, so that an oversized problem is refused
        at once: with a prescribed approach, half the elements the rigid surfaces interpenetrate (exact for
        Hertz: the contact area is half the interpenetration area); with a prescribed force, the Hertz ellipse
        of the curvatures of h at its minimum (second differences), in elements. 0 where h has no convex
        minimum inside the grid (no estimate); never more than the grid's elements (a larger patch meets the grid's
        edge, which the solve reports as such)."""
        g = self.grid
        if approach is not None:
            return 0.5 * float(np.count_nonzero(h < approach))    # the solver's interpenetration: h < approach
        i, j = np.unravel_index(int(np.argmin(h)), h.shape)
        if not (0 < i < g.nx - 1 and 0 < j < g.ny - 1):
            return 0.0
        curv_a = (h[i + 1, j] + h[i - 1, j] - 2 * h[i, j]) / (2 * g.dx ** 2)
        curv_b = (h[i, j + 1] + h[i, j - 1] - 2 * h[i, j]) / (2 * g.dy ** 2)
        if not (curv_a > 0 and curv_b > 0):
            return 0.0
        from .hertz import hertz_from_curvatures

        try:
            hz = hertz_from_curvatures(curv_a, curv_b, normal_force, self.influence.shear_modulus,
                                       self.influence.poisson_ratio)
        except InputError:                 # curvatures Hertz cannot take (extreme ratio): no estimate
            return 0.0
        return min(math.pi * hz.a * hz.b / g.area, float(g.nx * g.ny))    # a patch beyond the grid: its edge

    def _check_covered(self, p):
        if p[0].max() > 0 or p[-1].max() > 0 or p[:, 0].max() > 0 or p[:, -1].max() > 0:
            edge = np.zeros_like(p, dtype=bool)
            edge[[0, -1], :] = True
            edge[:, [0, -1]] = True
            i, j = np.argwhere((p > 0) & edge)[0]
            raise ContactGridError(f"the grid does not cover the contact: pressure on the grid edge at "
                             f"x = {self.grid.x[i] * 1e3:.3f} mm, y = {self.grid.y[j] * 1e3:.3f} mm")

    # ---------------------------------------------------------------- tangential problem
    def _blocks(self, idx, steady):
        """Dense coupling of the contact set, cached while the set stays the same (transient runs);
        ``steady="shift"`` gives the coupling seen one element further on, A(x + dx)."""
        key = (steady, idx.tobytes())
        cache = self._block_cache if isinstance(self._block_cache, dict) else {}
        if key in cache:
            return cache[key]
        if steady == "shift":
            K = self._blocks(idx, False) - self._blocks(idx, True)
        else:
            inf = self.influence
            K = _coupling_blocks(idx, inf.xx, inf.xy, inf.yy, self.grid.nx, self.grid.ny, steady)
        cache = {k: v for k, v in cache.items() if k[1] == key[1]}   # keep only this contact set
        cache[key] = K
        self._block_cache = cache
        return K

    def _tangential(self, p, w, uprev, steady, q, allow_marching=True):
        """Tangential problem on the elements with p > 0. Returns (qx, qy, sx, sy, state, iterations)."""
        g = self.grid
        pf = p.ravel()
        idx = _contact_list(pf, g.nx, g.ny)
        start = q
        if steady and not np.any(q):
            start = np.zeros((2, g.nx, g.ny))
            _strip_theory_start(p, np.ascontiguousarray(w), self.friction, g.dx, self.influence.shear_modulus,
                                start)
        r0, q0, bound = _gather(idx, w, uprev, start, pf, self.friction)
        newton = True
        if idx.size > (DENSE_STEADY_ELEMENTS if steady else DENSE_TRANSIENT_ELEMENTS):
            # a large contact: matrix-free semismooth Newton with FFT products (memory as the grid)
            apply_k, own = self._fft_coupling(idx, steady)
            newton_method = coulomb_newton_krylov if steady else coulomb_newton_cg
            qv, sv, slip, its, _, ok = newton_method(apply_k, own, r0, bound, q0, self.tol)
        elif steady:
            qv = q0.copy()
            sv, slip, its, ok = _steady_newton(self._blocks(idx, True), r0, bound, qv, self.tol, STEADY_NEWTON_ITERATIONS)
        else:
            newton = False
            qv = q0.copy()
            sv, slip, its, ok = _tangential_gs(self._blocks(idx, False), r0, bound, qv, self.tol, self.max_iterations)
        if ok and newton:
            try:
                _check_coulomb(qv, sv, slip, bound)
            except ConvergenceError:
                ok = False
        if not ok:
            if steady and allow_marching:
                # not seen on any case so far; the steady state is then found as the limit of transient steps
                # (counted: never silent)
                self.fallbacks += 1
                return self._steady_by_marching(p, w, q)
            raise ConvergenceError(f"tangential problem did not converge in {its} "
                                   f"{'Newton iterations' if newton else 'sweeps'}")
        qx, qy, sx, sy, state = _scatter(idx, qv, sv, slip, g.nx, g.ny)
        return qx, qy, sx, sy, state, int(its)

    def _box_convolution(self, bx: int, by: int):
        """The tangential FFT convolutions of a box of bx x by elements inside the grid (the contact's bounding
        box): the influence tables cut to the box's offsets, cached per box size (a few sizes per run)."""
        cache = getattr(self, "_box_conv", None)
        if cache is None or len(cache) > 8:
            cache = self._box_conv = {}
        if (bx, by) not in cache:
            g, inf = self.grid, self.influence
            rows = slice(g.nx - bx, g.nx + bx + 1)
            cols = slice(g.ny - by, g.ny + by - 1)
            cache[(bx, by)] = GridConvolution({name: np.ascontiguousarray(getattr(inf, name)[rows, cols])
                                               for name in ("xx", "xy", "yy")}, bx, by)
        return cache[(bx, by)]

    def _fft_coupling(self, idx, steady):
        """K v on the contact set ``idx`` by FFT (transient and shift: A; steady: A - A(x + dx)) and K's
        diagonal. The products run on the contact's bounding box, not the whole potential area: the Hertz
        patch of the metro case at 0.25 mm fills a 40 x 32 box of the 49 x 40 grid, and its FFTs are 81 x 64
        instead of 100 x 80."""
        g = self.grid
        m = idx.size
        ii, jj = np.divmod(idx, g.ny)
        i0, j0 = int(ii.min()), int(jj.min())
        bx, by = int(ii.max()) - i0 + 1, int(jj.max()) - j0 + 1
        conv = self._box_convolution(bx, by)
        rows, cols = np.ascontiguousarray(ii - i0), np.ascontiguousarray(jj - j0)
        steady = bool(steady)

        def apply_k(v):
            return conv.tangential_at(np.ascontiguousarray(v, dtype=float), rows, cols, steady)

        inf = self.influence
        cxx, cyy = inf.xx[g.nx, g.ny - 1], inf.yy[g.nx, g.ny - 1]
        if steady:
            cxx, cyy = cxx - inf.xx[g.nx + 1, g.ny - 1], cyy - inf.yy[g.nx + 1, g.ny - 1]
        return apply_k, np.concatenate([np.full(m, cxx), np.full(m, cyy)])

    def _steady_by_marching(self, p, w, q, max_patch_lengths: int = 100, force_tol: float = 1e-5):
        """Steady rolling as the limit of transient steps of one element with constant inputs.

        Stops when the total tangential force changes by less than ``force_tol`` * mu N over one patch
        length (slowly decaying transients of long contacts make a per-element criterion impractical).
        """
        g = self.grid
        q_prev = np.array(q, dtype=float)
        extent = np.flatnonzero(np.any(p > 0, axis=1))
        patch = max(int(extent[-1] - extent[0] + 1), 1)
        limit = force_tol * self.friction * float(p.sum()) * g.area
        history = []
        total = 0
        for step in range(1, max_patch_lengths * patch + 1):
            uprev = self._shifted_displacement(q_prev, p)
            qx, qy, sx, sy, state, its = self._tangential(p, w, uprev, False, q_prev)
            total += its
            q_prev = np.stack([qx, qy])
            history.append((qx.sum() * g.area, qy.sum() * g.area))
            if step > 2 * patch:
                then = history[-1 - patch]
                if math.hypot(history[-1][0] - then[0], history[-1][1] - then[1]) <= limit:
                    return qx, qy, sx, sy, state, total
        raise ConvergenceError(f"steady rolling not reached after {max_patch_lengths} patch lengths of transient steps")

    def _steady_force_marching(self, h, normal_force, approach, creep, target, speed, max_patch_lengths=100):
        """Steady rolling with prescribed tangential force: transient steps that each match the force, until
        the creepages settle (change below 1e-7 of their size over one patch length)."""
        run = TransientRolling(self)
        history = []
        res = None
        guess = creep
        for step in range(1, 10**6):
            res = run.step(h, normal_force, guess, tuple(target), approach, speed)
            guess = res.creepages
            history.append(np.array(guess[:2]))
            if step == 1:
                extent = np.flatnonzero(np.any(res.pressure > 0, axis=1))
                patch = max(int(extent[-1] - extent[0] + 1), 1)
            if step > 2 * patch:
                change = np.max(np.abs(history[-1] - history[-1 - patch]))
                if change <= 1e-7 * max(np.max(np.abs(history[-1])), 1e-12):
                    break
            if step > max_patch_lengths * patch:
                raise ConvergenceError(f"steady rolling not reached after {max_patch_lengths} patch lengths")
        return KalkerResult(self.grid, "steady", res.pressure, res.traction_x, res.traction_y, res.shift_x,
                            res.shift_y, res.state, res.approach, self.friction, res.creepages, (0.0, 0.0),
                            self.grid.dx, speed, {"normal": res.iterations.get("normal", 0),
                                                  "tangential": res.iterations.get("tangential", 0),
                                                  "steps": step, "fallback": 1})

    def _rigid_shift_field(self, creepages, step):
        """The rigid shift W (m) of every element over a rolling step of ``step`` metres:
        W_x = step (xi - phi y), W_y = step (eta + phi (x + spin_offset step)). The spin's lateral term is taken
        at the element centre (``spin_offset`` 0) or a fraction of the step further on, as CONTACT's FACPHI
        (1/6 there by default; Vollebregt, CONTACT user guide, the CHI, DQ, VELOC, FACPHI input)."""
        xi, eta, phi = creepages
        X, Y = self._mesh
        out = np.empty((2,) + X.shape)
        np.multiply(Y, -phi * step, out=out[0])
        out[0] += step * xi
        np.multiply(X, phi * step, out=out[1])
        out[1] += step * (eta + phi * self.spin_offset * step)
        return out

    def _shifted_displacement(self, q_prev, p, p_prev=None):
        """u' at the elements in contact: the previous traction seen one element further on."""
        g = self.grid
        inf = self.influence
        targets = _contact_list(p.ravel(), g.nx, g.ny)
        if g.nx * g.ny >= FFT_GRID_ELEMENTS:          # a large grid: both products at once by FFT
            conv = self._convolution(0)
            shifted = conv.window(conv.tangential_full(q_prev), 1).reshape(2, -1)
            out = np.zeros((2, g.nx * g.ny))
            out[:, targets] = shifted[:, targets]
            return out.reshape(2, g.nx, g.ny)
        if p_prev is not None and np.array_equal(p_prev > 0, p > 0):
            # same contact set as the previous step: one dense product with the cached shifted coupling
            m = targets.size
            qv = np.concatenate([q_prev[0].ravel()[targets], q_prev[1].ravel()[targets]])
            uv = self._blocks(targets, "shift") @ qv
            out = np.zeros((2, g.nx * g.ny))
            out[0, targets], out[1, targets] = uv[:m], uv[m:]
            return out.reshape(2, g.nx, g.ny)
        ux = np.zeros(g.nx * g.ny)
        uy = np.zeros(g.nx * g.ny)
        _shifted_displacement(np.ascontiguousarray(q_prev[0].ravel()), np.ascontiguousarray(q_prev[1].ravel()),
                              inf.xx, inf.xy, inf.yy, g.nx, g.ny, 1, targets, ux, uy)
        return np.stack([ux.reshape(g.nx, g.ny), uy.reshape(g.nx, g.ny)])

    def _check_force(self, tangential_force, normal_force):
        fx, fy = (float(v) for v in tangential_force)
        if not (math.isfinite(fx) and math.isfinite(fy)):
            raise InputError("tangential_force must be finite")
        if math.hypot(fx, fy) >= self.friction * normal_force:
            raise InputError(f"prescribed tangential force {math.hypot(fx, fy):.6g} N is not below mu N = "
                             f"{self.friction * normal_force:.6g} N")
        return np.array([fx, fy])

    def _match_force(self, solve_for, target, x0, jac0, tol_force):
        """Find the 2-vector x (creepages xi, eta or a rigid shift) with solve_for(x) forces == target."""
        x = np.array(x0, dtype=float)
        res = solve_for(x)
        f = np.array([res.fx, res.fy])
        jac = np.array(jac0, dtype=float)
        for _ in range(60):
            err = f - target
            if np.max(np.abs(err)) <= tol_force:
                return res, x
            step = np.linalg.solve(jac, -err)
            lam = 1.0
            for _ in range(30):
                trial = solve_for(x + lam * step)
                ft = np.array([trial.fx, trial.fy])
                if np.linalg.norm(ft - target) < np.linalg.norm(err) or lam < 1e-6:
                    break
                lam *= 0.5
            dx = lam * step
            df = ft - f
            if np.dot(dx, dx) > 0:
                jac = jac + np.outer(df - jac @ dx, dx) / np.dot(dx, dx)  # Broyden update
            x, f, res = x + dx, ft, trial
        raise ConvergenceError("could not match the prescribed tangential force")

    def _linear_stiffness(self, p):
        """Rough dF/d(xi, eta) of the linear theory for a circle of the same contact area (Broyden start)."""
        ab = np.count_nonzero(p > 0) * self.grid.area / math.pi
        k = -self.influence.shear_modulus * ab * 4.0  # C11 = C22 of a circle is about 3.4 ... 4.1
        return np.diag([k, k])

    def solve(self, h, normal_force: float | None = None, mode: str = "steady", creepages=(0.0, 0.0, 0.0),
              tangential_force=None, rigid_shift=None, approach: float | None = None,
              speed: float | None = None) -> KalkerResult:
        """Solve a normal, shift or steady rolling problem on the undeformed distance ``h`` (m, (nx, ny)).

        Rolling ("steady"): ``creepages`` (xi, eta, phi [1/m]) or ``tangential_force`` (fx, fy) (N, the
        longitudinal and lateral creepages are then found, phi kept). Shift ("shift", Cattaneo): a
        ``rigid_shift`` (m, 2-vector) or ``tangential_force``. Transient problems: :meth:`transient`.
        """
        if mode not in ("normal", "shift", "steady"):
            raise InputError(f"mode must be 'normal', 'shift' or 'steady' here (transient: use transient()), "
                             f"got {mode!r}")
        p, delta, its = self.normal(h, normal_force, approach)
        g = self.grid
        zero = np.zeros((2, g.nx, g.ny))
        iterations = {"normal": its}
        force_n = float(p.sum() * g.area)
        if mode == "normal":
            return KalkerResult(g, mode, p, zero[0], zero[1], zero[0], zero[1], np.zeros(p.shape, np.int8),
                                delta, self.friction, iterations=iterations, speed=speed)
        creep = tuple(float(c) for c in creepages)
        if len(creep) != 3 or not all(math.isfinite(c) for c in creep):
            raise InputError(f"creepages must be three finite numbers, got {creepages}")
        steady = mode == "steady"
        step = g.dx if steady else 0.0
        state_q = [zero.copy()]

        def run(w, label_creep, label_shift):
            before = self.fallbacks
            qx, qy, sx, sy, state, sweeps = self._tangential(p, w, zero, steady, state_q[0])
            state_q[0] = np.stack([qx, qy])
            iterations["tangential"] = iterations.get("tangential", 0) + sweeps
            if steady:
                iterations["fallback"] = iterations.get("fallback", 0) + self.fallbacks - before
            return KalkerResult(g, mode, p, qx, qy, sx, sy, state, delta, self.friction, label_creep,
                                label_shift, step, speed, iterations)

        if steady:
            if tangential_force is None:
                c = creep
                return run(self._rigid_shift_field(c, step), c, (0.0, 0.0))
            target = self._check_force(tangential_force, force_n)

            def solve_for(x):
                c = (x[0], x[1], creep[2])
                qx, qy, sx, sy, state, its = self._tangential(p, self._rigid_shift_field(c, step), zero, True,
                                                              state_q[0], allow_marching=False)
                state_q[0] = np.stack([qx, qy])
                iterations["tangential"] = iterations.get("tangential", 0) + its
                return KalkerResult(g, mode, p, qx, qy, sx, sy, state, delta, self.friction, c, (0.0, 0.0),
                                    step, speed, iterations)
            try:
                res, _ = self._match_force(solve_for, target, creep[:2], self._linear_stiffness(p),
                                           1e-9 * self.friction * force_n)
                return res
            except ConvergenceError:
                # partial slip: march transient steps, each matching the force, to the steady creepages
                self.fallbacks += 1
                return self._steady_force_marching(h, normal_force, approach, creep, target, speed)
        # shift problem
        def solve_shift(x):
            w = np.stack([np.full((g.nx, g.ny), x[0]), np.full((g.nx, g.ny), x[1])])
            return run(w, (0.0, 0.0, 0.0), (float(x[0]), float(x[1])))
        if tangential_force is None:
            rs = (0.0, 0.0) if rigid_shift is None else tuple(float(v) for v in rigid_shift)
            return solve_shift(np.array(rs))
        target = self._check_force(tangential_force, force_n)
        # Mindlin's initial stiffness of a circle of the same area: Q = 8 G a / (2 - nu) * shift
        a_eq = math.sqrt(np.count_nonzero(p > 0) * g.area / math.pi)
        k0 = -8.0 * self.influence.shear_modulus * a_eq / (2.0 - self.influence.poisson_ratio)
        res, _ = self._match_force(solve_shift, target, (0.0, 0.0), np.diag([k0, k0]),
                                   1e-9 * self.friction * force_n)
        return res

    def transient(self) -> "TransientRolling":
        """A transient rolling run on this grid starting from rest (no tangential traction)."""
        return TransientRolling(self)


class TransientRolling:
    """Transient rolling with a contact-fixed grid that moves one element (dq = dx) per step.

    Each :meth:`step` solves the normal problem (force- or approach-controlled) and the tangential problem with
    u' the previous step's traction field seen one element further on (Kalker 1990, ch. 5).
    """

    def __init__(self, solver: KalkerSolver):
        self.solver = solver
        g = solver.grid
        self.q_prev = np.zeros((2, g.nx, g.ny))
        self.q_before = None          # the traction of the step before the previous one (warm start's trend)
        self.p_prev = None
        self.p_before = None
        self.n_steps = 0
        self.timings = {"normal": 0.0, "tangential": 0.0}  # seconds spent, for benchmarks

    def step(self, h, normal_force: float | None = None, creepages=(0.0, 0.0, 0.0), tangential_force=None,
             approach: float | None = None, speed: float | None = None) -> KalkerResult:
        """One step of travel dq = dx with the undeformed distance h (m) of this step; forces or approach as in
        :meth:`KalkerSolver.normal`, creepages (xi, eta, phi) or a tangential force (N)."""
        s = self.solver
        g = s.grid
        t0 = time.perf_counter()
        p, delta, its = s.normal(h, normal_force, approach, warm=self.p_prev)
        t1 = time.perf_counter()
        creep = tuple(float(c) for c in creepages)
        if len(creep) != 3 or not all(math.isfinite(c) for c in creep):
            raise InputError(f"creepages must be three finite numbers, got {creepages}")
        uprev = s._shifted_displacement(self.q_prev, p, self.p_prev)
        # warm start: the previous traction field on the contact-fixed grid (exact in steady state), carried on
        # by its change over the last step (the decaying transient; 3045 -> 2660 sweeps over the metro case's
        # first 100 steps at 0.5 mm); any start gives the same solution
        warm = self.q_prev
        if self.q_before is not None:
            # only where the element carried load at both steps (an element that entered or left has no trend)
            both = (self.p_prev > 0) & (self.p_before > 0)
            warm = np.where(both, 2.0 * self.q_prev - self.q_before, self.q_prev)
        iterations = {"normal": its, "tangential": 0}

        def solve_for(x):
            c = (x[0], x[1], creep[2])
            w = s._rigid_shift_field(c, g.dx)
            qx, qy, sx, sy, state, sweeps = s._tangential(p, w, uprev, False, warm)
            iterations["tangential"] += sweeps
            return KalkerResult(g, "transient", p, qx, qy, sx, sy, state, delta, s.friction, c, (0.0, 0.0),
                                g.dx, speed, iterations)

        if tangential_force is None:
            res = solve_for(np.array(creep[:2]))
        else:
            force_n = float(p.sum() * g.area)
            target = s._check_force(tangential_force, force_n)
            res, _ = s._match_force(solve_for, target, creep[:2], s._linear_stiffness(p),
                                    1e-9 * s.friction * force_n)
        self.q_before = self.q_prev if self.n_steps > 0 else None
        self.p_before = self.p_prev
        self.q_prev = np.stack([res.traction_x, res.traction_y])
        self.p_prev = p
        self.n_steps += 1
        self.timings["normal"] += t1 - t0
        self.timings["tangential"] += time.perf_counter() - t1
        return res


def hertz_undeformed_distance(grid: Grid, curvature_a: float, curvature_b: float) -> np.ndarray:
    """h = A x^2 + B y^2 (m) at the element centres of ``grid``."""
    X, Y = grid.mesh()
    return curvature_a * X**2 + curvature_b * Y**2
