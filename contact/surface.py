"""Three-dimensional wheel and rail surfaces and their undeformed distance on a contact grid.

Used by the re-evaluation of recorded contacts with Kalker's method: the rail is no longer a constant
cross-section (as inside the time integration) but a surface z(x, y) that varies along the rail with the
vertical irregularity and the accumulated wear, and the wheel is its profile revolved about the axle at the
pose (position, yaw, roll) the dynamics gave.

Frame (rail-local): x along the rail in the rolling direction (m), y lateral in the rail profile coordinate
(positive towards the field side, as in :mod:`contact.profiles`), z upwards. The wheel frame has its origin on
the axle in the plane of the taping line, its lateral axis along the wheel profile coordinate S (positive
towards the field side), so an unrotated wheel touches the rail at y = centre_y + S.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .errors import ContactGridError, InputError
from .profiles import Profile


class RailSurface:
    """Rail running surface z(x, y) = profile(y) + irregularity(x) - wear(x, y) (m).

    ``x`` (n,) sample positions along the rail with ``irregularity`` (n,) (m, positive up); ``wear`` an optional
    (n, m) array of wear depth (m, positive = material removed) on the mesh ``x`` x ``wear_y``. Between samples
    the irregularity is interpolated with cubic Hermite splines (smooth slopes for the contact geometry) and
    the wear bilinearly. Outside the sampled range the irregularity and wear are zero.
    """

    def __init__(self, profile: Profile, x=None, irregularity=None, wear=None, wear_y=None):
        if profile.kind != "rail":
            raise InputError(f"rail surface needs a rail profile, got a {profile.kind} profile")
        self.profile = profile
        self._spline = None          # the vertical irregularity's spline along x (irregularity_spline)
        self.x = self.irregularity = None
        if x is not None:
            x = np.asarray(x, dtype=float)
            z = np.asarray(irregularity, dtype=float)
            if x.ndim != 1 or z.shape != x.shape or x.size < 2:
                raise InputError("rail irregularity needs 1-D arrays x and irregularity of equal length >= 2")
            if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
                raise InputError("rail irregularity contains NaN or infinite values")
            if np.any(np.diff(x) <= 0):
                raise InputError("rail irregularity positions x must increase")
            from scipy.interpolate import CubicSpline

            self.x, self.irregularity = x, z
            self._spline = CubicSpline(x, z, bc_type="natural")
        self.wear = self.wear_y = None
        if wear is not None:
            wear = np.asarray(wear, dtype=float)
            wear_y = np.asarray(wear_y, dtype=float)
            if self.x is None or wear.shape != (self.x.size, wear_y.size):
                raise InputError("wear must have shape (len(x), len(wear_y))")
            if not np.all(np.isfinite(wear)):
                raise InputError("wear contains NaN or infinite values")
            if self.x.size < 2 or wear_y.size < 2 or np.any(np.diff(wear_y) <= 0):
                raise InputError("wear mesh needs at least two increasing lateral coordinates wear_y")
            self.wear, self.wear_y = wear, wear_y

    @property
    def irregularity_spline(self):
        """The natural cubic spline (scipy) of the vertical irregularity along x (m -> m), or None without one:
        :meth:`vertical_irregularity` evaluates it compiled, bit for bit."""
        return self._spline

    def vertical_irregularity(self, x):
        """Irregularity (m) at positions x (m) along the rail; 0 outside the sampled range."""
        x = np.asarray(x, dtype=float)
        if self._spline is None:
            return np.zeros_like(x)
        out = np.empty(x.size)
        # the spline's own piecewise cubics, evaluated compiled as scipy does (its call costs ~80 us per grid)
        _piecewise_cubic(self._spline.x, self._spline.c, np.ascontiguousarray(x).ravel(), out)
        return out.reshape(x.shape)

    def wear_depth(self, x, y):
        """Accumulated wear depth (m) at (x, y), bilinear on the wear mesh; 0 outside it."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        if self.wear is None:
            return np.zeros(x.shape)
        if getattr(self, "_wear_interpolator", None) is None:
            from scipy.interpolate import RegularGridInterpolator

            self._wear_interpolator = RegularGridInterpolator((self.x, self.wear_y), self.wear, bounds_error=False,
                                                              fill_value=0.0)
        return self._wear_interpolator(np.stack([x.ravel(), y.ravel()], axis=-1)).reshape(x.shape)

    def height(self, x, y):
        """Surface height z (m) at rail positions x and lateral coordinates y (m), broadcast together."""
        x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        return self.profile.height_slope(y)[0] + self.vertical_irregularity(x) - self.wear_depth(x, y)

    def height_on_grid(self, x, y):
        """Surface height z (m, (len(x), len(y))) on the tensor grid of rail positions x (m) and lateral
        coordinates y (m): :meth:`height` with each term evaluated once per row or column (the profile on y,
        the irregularity on x, the wear's bilinear weights on each), for the re-evaluation's grids."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        z = self.profile.height_slope(y)[0][None, :] + self.vertical_irregularity(x)[:, None]
        if self.wear is None:
            return z
        return z - _bilinear_on_grid(self.x, self.wear_y, self.wear, x, y)


@njit(cache=True)
def _piecewise_cubic(breaks, coefficients, x, out):
    """Piecewise cubic (scipy's PPoly layout: ``coefficients`` (4, n - 1), highest power first, on ``breaks``
    (n,), increasing) at ``x`` (m) into ``out``; 0 outside [breaks[0], breaks[-1]]."""
    last = breaks.size - 2
    for k in range(x.size):
        if not (breaks[0] <= x[k] <= breaks[-1]):
            out[k] = 0.0
            continue
        i = min(max(np.searchsorted(breaks, x[k], side="right") - 1, 0), last)
        d = x[k] - breaks[i]
        # scipy's order of operations (lowest power first, powers by repeated products): the same bits
        power, value = 1.0, 0.0
        for m in range(3, -1, -1):
            value += coefficients[m, i] * power
            power *= d
        out[k] = value


@njit(cache=True)
def _bilinear_on_grid(nodes_x, nodes_y, values, x, y):
    """Bilinear interpolation of ``values`` (on nodes_x x nodes_y, increasing) at the tensor grid x x y, 0
    outside the nodes' range (as scipy's RegularGridInterpolator with fill_value 0)."""
    ix = np.searchsorted(nodes_x, x, side="right") - 1
    iy = np.searchsorted(nodes_y, y, side="right") - 1
    out = np.zeros((x.size, y.size))
    for a in range(x.size):
        if not (nodes_x[0] <= x[a] <= nodes_x[-1]):
            continue
        i = min(max(ix[a], 0), nodes_x.size - 2)
        tx = (x[a] - nodes_x[i]) / (nodes_x[i + 1] - nodes_x[i])
        for b in range(y.size):
            if not (nodes_y[0] <= y[b] <= nodes_y[-1]):
                continue
            j = min(max(iy[b], 0), nodes_y.size - 2)
            ty = (y[b] - nodes_y[j]) / (nodes_y[j + 1] - nodes_y[j])
            out[a, b] = ((1 - tx) * ((1 - ty) * values[i, j] + ty * values[i, j + 1])
                         + tx * ((1 - ty) * values[i + 1, j] + ty * values[i + 1, j + 1]))
    return out


@dataclass(frozen=True)
class WheelPose:
    """Wheel position relative to the rail (rail-local frame, m and rad).

    ``centre`` (x, y, z): the axle point in the taping-line plane; ``yaw`` about z (right-handed: positive
    turns the wheel's +S axis towards -x), ``roll`` about x (positive lifts the +S side).
    """

    centre: tuple
    yaw: float = 0.0
    roll: float = 0.0


def rotation_matrix(yaw: float, roll: float) -> np.ndarray:
    cz, sz = math.cos(yaw), math.sin(yaw)
    cx, sx = math.cos(roll), math.sin(roll)
    rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    return rz @ rx


# Newton's stopping test of the compiled wheel height: the update of the profile coordinate S (m) and of r theta
# (m) below this. Newton converges quadratically, so the last update is far below the test (about 1e-20 m)
HEIGHT_TOLERANCE = 1e-12
HEIGHT_MAX_ITERATIONS = 8


@njit(cache=True)
def _turn(st, ct, d):
    """(sin, cos) of theta + d from those of theta: by the angle-sum formulas, with the series of sin d and cos d
    to d^7 (error below 1e-20 for |d| < 0.01) and the library's otherwise."""
    if abs(d) < 0.01:
        d2 = d * d
        sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)))
        cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0))
    else:
        sd, cd = math.sin(d), math.cos(d)
    return st * cd + ct * sd, ct * cd - st * sd


@njit(cache=True)
def wheel_height_kernel(x, y, c, rot, y0, step, table_h, table_sl, r0, max_iterations, tolerance, out):
    """Per point Newton on (S, theta) as in :func:`wheel_surface_height`, the profile from its dense table, until
    both updates (S and r theta) are below ``tolerance`` (m), at most ``max_iterations``. Each point starts from the
    previous point's solution moved by the rotated offset between them (the neighbour on a grid row: converged in
    one or two iterations instead of four from the unrotated wheel), the first point and one after a point beyond
    the profile from the unrotated wheel; sin and cos of theta follow its small updates (:func:`_turn`). A point
    beyond the profile, or one that did not converge, gets NaN. Returns the largest number of iterations a point
    took."""
    n_tab = table_h.size
    have = False
    S_prev = theta_prev = st_prev = ct_prev = 0.0
    x_prev = y_prev = 0.0
    worst = 0
    for k in range(x.size):
        rx, ry = x[k] - c[0], y[k] - c[1]
        if have:
            # the offset from the previous point in wheel axes: dS its axle component, d theta its forward one / r
            dx, dy = x[k] - x_prev, y[k] - y_prev
            S = S_prev + rot[0, 1] * dx + rot[1, 1] * dy
            d = (rot[0, 0] * dx + rot[1, 0] * dy) / r0
            theta = theta_prev + d
            st, ct = _turn(st_prev, ct_prev, d)
        else:
            # starting guess from the unrotated wheel: local = R^T (rx, ry, 0)
            S = rot[0, 1] * rx + rot[1, 1] * ry
            theta = st = ct = 0.0
        fresh = not have                 # theta from the table's radius below
        ok = False
        f = 0.0
        for it in range(max_iterations + 1):
            fpos = (S - y0) / step
            if not (fpos >= 0.0 and fpos <= n_tab - 1):
                ok = False                # beyond the profile's end
                break
            i = min(int(fpos), n_tab - 2)
            w = fpos - i
            f = table_h[i] + w * (table_h[i + 1] - table_h[i])
            df = table_sl[i] + w * (table_sl[i + 1] - table_sl[i])
            r = r0 + f
            if fresh:
                lx = rot[0, 0] * rx + rot[1, 0] * ry
                theta = math.asin(max(-0.99, min(0.99, lx / r)))
                st, ct = math.sin(theta), math.cos(theta)
                fresh = False
            if ok or it == max_iterations:
                break
            p0, p1, p2 = r * st, S, -r * ct
            px = rot[0, 0] * p0 + rot[0, 1] * p1 + rot[0, 2] * p2
            py = rot[1, 0] * p0 + rot[1, 1] * p1 + rot[1, 2] * p2
            ex, ey = px + c[0] - x[k], py + c[1] - y[k]
            s0, s1, s2 = df * st, 1.0, -df * ct
            dsx = rot[0, 0] * s0 + rot[0, 1] * s1 + rot[0, 2] * s2
            dsy = rot[1, 0] * s0 + rot[1, 1] * s1 + rot[1, 2] * s2
            t0, t2 = r * ct, r * st
            dtx = rot[0, 0] * t0 + rot[0, 2] * t2
            dty = rot[1, 0] * t0 + rot[1, 2] * t2
            det = dsx * dty - dsy * dtx
            d_s = (ex * dty - ey * dtx) / det
            d_t = (dsx * ey - dsy * ex) / det
            S -= d_s
            theta -= d_t
            st, ct = _turn(st, ct, -d_t)
            worst = max(worst, it + 1)
            ok = abs(d_s) < tolerance and abs(d_t) * r < tolerance
        if not ok:
            out[k] = np.nan
            have = False
            continue
        r = r0 + f
        out[k] = rot[2, 0] * r * st + rot[2, 1] * S - rot[2, 2] * r * ct + c[2]
        have, S_prev, theta_prev, st_prev, ct_prev, x_prev, y_prev = True, S, theta, st, ct, x[k], y[k]
    return worst


def wheel_surface_height(wheel: Profile, nominal_radius: float, pose: WheelPose, x, y, iterations: int = 4,
                         fast: bool = False):
    """Height z (m) of the lower wheel surface above rail-local points (x, y) (m), arrays of equal shape.

    A wheel surface point at profile coordinate S and angle theta (0 at the bottom, positive forwards) is
    c + R (r sin(theta), S, -r cos(theta)) with r = r0 + F(S) and R the yaw-roll rotation; (S, theta) for
    each (x, y) follow from Newton iterations on the two horizontal coordinates.
    """
    if wheel.kind != "wheel":
        raise InputError(f"wheel surface needs a wheel profile, got a {wheel.kind} profile")
    x, y = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    c = np.asarray(pose.centre, dtype=float)
    rot = rotation_matrix(pose.yaw, pose.roll)
    if fast:
        # compiled, with the profile's dense table everywhere (also on the flange, where the table is within
        # 0.05 um of the spline): 50 times faster, for the re-evaluation's many steps
        y0, step, table_h, table_sl = wheel.height_table()
        out = np.empty(x.size)
        wheel_height_kernel(np.ascontiguousarray(x, dtype=float).ravel(), np.ascontiguousarray(y, dtype=float).ravel(),
                            c, rot, y0, step, table_h, table_sl, float(nominal_radius), HEIGHT_MAX_ITERATIONS,
                            HEIGHT_TOLERANCE, out)
        return out.reshape(x.shape)
    inv = rot.T
    # starting guess from the unrotated wheel
    rel = np.stack([x - c[0], y - c[1], np.zeros_like(x)])
    local = np.tensordot(inv, rel, axes=1)
    S = local[1].copy()
    f, df = wheel.height_slope(S)
    r = nominal_radius + f
    theta = np.arcsin(np.clip(local[0] / r, -0.99, 0.99))
    for _ in range(iterations):
        f, df = wheel.height_slope(S)
        r = nominal_radius + f
        st, ct = np.sin(theta), np.cos(theta)
        p_loc = np.stack([r * st, S, -r * ct])
        p = np.tensordot(rot, p_loc, axes=1)
        ex, ey = p[0] + c[0] - x, p[1] + c[1] - y
        # derivatives of the local point with respect to S and theta, rotated
        dS = np.tensordot(rot, np.stack([df * st, np.ones_like(S), -df * ct]), axes=1)
        dT = np.tensordot(rot, np.stack([r * ct, np.zeros_like(S), r * st]), axes=1)
        det = dS[0] * dT[1] - dS[1] * dT[0]
        d_s = (ex * dT[1] - ey * dT[0]) / det
        d_t = (dS[0] * ey - dS[1] * ex) / det
        S = S - d_s
        theta = theta - d_t
    f, _ = wheel.height_slope(S)
    r = nominal_radius + f
    p = np.tensordot(rot, np.stack([r * np.sin(theta), S, -r * np.cos(theta)]), axes=1)
    return p[2] + c[2]  # NaN where the point lies beyond the wheel profile


def undeformed_distance(rail: RailSurface, wheel: Profile, nominal_radius: float, pose: WheelPose, grid,
                        origin=(0.0, 0.0), contact_angle: float = 0.0, outside: float | None = None,
                        fast: bool = False) -> np.ndarray:
    """Undeformed distance h (m, (nx, ny)) between wheel and rail on a contact grid.

    The grid (:class:`contact.kalker.Grid`) lies in the plane through the rail point ``origin`` (x, y) (m),
    tilted by ``contact_angle`` (rad) about the rolling direction; its element (x, s) sits at rail position
    x = origin_x + x, y = origin_y + s cos(contact_angle). h is the vertical gap there times cos(contact
    angle), a good approximation of the normal gap for the small-to-moderate angles of tread contacts. Only
    differences of h matter to the force-controlled normal problem. Elements beyond a profile's end raise an
    error, or with ``outside`` (m) get that gap above the smallest one.
    """
    if not (math.isfinite(contact_angle) and abs(contact_angle) < 1.2):
        raise ContactGridError(f"contact angle must lie within +/- 1.2 rad, got {contact_angle}")
    X, S = grid.mesh()
    xr = origin[0] + X
    yr = origin[1] + S * math.cos(contact_angle)
    gap = wheel_surface_height(wheel, nominal_radius, pose, xr, yr, fast=fast) - rail.height_on_grid(xr[:, 0], yr[0])
    if np.any(np.isnan(gap)):
        if outside is None:
            raise ContactGridError("contact grid reaches beyond the rail or wheel profile")
        # beyond a profile's end there is no material to touch: a gap of ``outside`` (m) keeps it unloaded
        gap = np.where(np.isnan(gap), np.nanmin(gap) + outside if np.any(np.isfinite(gap)) else outside, gap)
    return gap * math.cos(contact_angle)
