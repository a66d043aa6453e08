"""Compiled multi-point contact search of a wheel on its rail at any lateral shift, height, roll and yaw.

Inside the time integration every wheel needs, at every evaluation, all of its contact patches: tread, gauge
corner or flange root, flange. A table over lateral shift (:class:`contact.geometry.ContactTable`) cannot give
them where the geometry jumps (a new local minimum of the gap takes over): interpolating across the jump places
a point on neither profile. This module searches the gap function itself, at the wheel's actual pose, the way
:class:`contact.geometry.ContactGeometry` does for a rigid wheelset (same frames, the same equivalent-profile
treatment of yaw, the same sampled rail and parabolic refinement), so that at a rigid-contact pose it returns
that module's contact points, and between such poses the true local minima, each with its own gap, position,
contact angle, rolling radius and curvatures.

Frames (one wheel, "right-like" local frame of :class:`contact.geometry.SideGeometry`): Y lateral from the
track centre towards this wheel's field side, Z up, top of rail at Z = 0; the wheelset's pose is its lateral
shift (m, towards this wheel), the height of its axle centre above the top-of-rail plane (m), its roll (rad, +
raises this wheel) and its yaw (rad, + moves this wheel forward... as ``ContactGeometry._local``).

Method: the gap (vertical distance wheel - rail) is evaluated on the wheel's profile samples every
``stride`` samples (a coarse pass); every local minimum of the coarse pass is refined on the fine samples
around it (walking downhill until bracketed) and by a parabola through the three samples at the fine minimum.
A minimum less than ``prominence`` below the hump to a deeper one is noise. Up to ``MAX_PATCHES`` minima with
a gap below ``max_gap`` are returned, ordered from the tread to the flange (S decreasing), each with its
saddle (the gap at the hump to the nearest deeper minimum) and the vertical penetration it carries. Where the
hump itself penetrates, the two minima are one connected contact region: the part of the penetration above
the hump is counted once and shared in proportion to the minima's depths below it beyond ``prominence`` (the
depth a minimum needs to be kept), so that a patch born or dying at a merging minimum and hump carries no force,
also in a conformal band where its partner is itself barely below the hump, and two equally deep minima share
alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit


MAX_PATCHES = 4
RAIL_SPACING = 1.0e-5      # m, of the rail tables
# fields of one found patch, per patch row of :func:`wheel_patches`' output
PATCH_FIELDS = ("gap", "wheel_lateral", "track_lateral", "track_vertical", "longitudinal", "contact_angle",
                "rolling_radius", "curvature_a", "curvature_b", "rail_lateral", "saddle", "penetration")
(P_GAP, P_S, P_Y, P_Z, P_X, P_ANGLE, P_RADIUS, P_A, P_B, P_U, P_SADDLE, P_PEN) = range(len(PATCH_FIELDS))
_BIG_GAP = 1.0
_WINDOW = 8                # fine samples searched on each side of the coarse parabola's minimum


@dataclass(frozen=True)
class SearchTables:
    """Sampled wheel and rail of one wheel-rail pair for :func:`wheel_patches` (SI units).

    ``wheel`` (n, 3): radius r0 + F, slope dF/dS, signed curvature of the wheel profile at S = s0 + k ds.
    ``rail`` (m, 4): height (track Z), contact angle (rad, the inclined rail's slope angle), signed
    curvature and rail profile coordinate u, at track Y = y0 + k dy, of the inclined, placed rail (every
    10 um: linear interpolation errs by dy^2 kappa / 8, below 1 nm on a 13 mm gauge corner).
    ``taping_y``: track Y of the taping line for a centred wheelset."""

    wheel: np.ndarray
    s0: float
    ds: float
    rail: np.ndarray
    y0: float
    dy: float
    taping_y: float

    @classmethod
    def of(cls, setup, side: str = "right") -> "SearchTables":
        """Tables of ``setup``'s wheel on its ``side`` rail, placed as :class:`contact.geometry.ContactGeometry`
        places them (gauge point at gauge / 2, inclination, flange back)."""
        from .geometry import SideGeometry

        sg = SideGeometry(setup, side)
        wheel = np.column_stack([sg.radius, sg.df, setup.wheel.evaluate(sg.s)[2]])
        y_rot, z_rot = sg.rail_rot.sample(RAIL_SPACING)
        y, z = y_rot + sg.rail_offset_y, z_rot + sg.rail_offset_z
        u = math.cos(sg.beta) * y_rot + math.sin(sg.beta) * z_rot
        _, dv, kappa = sg.rail.evaluate(np.clip(u, sg.rail.lateral_min, sg.rail.lateral_max))
        rail = np.column_stack([z, np.arctan(dv) + sg.beta, kappa, u])
        return cls(np.ascontiguousarray(wheel), float(sg.s[0]), float(sg.s[1] - sg.s[0]), np.ascontiguousarray(rail),
                   float(y[0]), float(y[1] - y[0]), float(sg.taping_y))


@njit(cache=True, inline="always")
def _interp(table, f, column):
    """``table[:, column]`` interpolated linearly at the fractional row ``f`` (clamped to the table's rows)."""
    n = table.shape[0]
    if f <= 0.0:
        return table[0, column]
    if f >= n - 1:
        return table[n - 1, column]
    i = int(f)
    return table[i, column] + (f - i) * (table[i + 1, column] - table[i, column])


@njit(cache=True)
def _point(wheel, s0, ds, taping_y, fi, shift, vertical, c_roll, s_roll, c_yaw, s_yaw, out):
    """Wheel surface point at the fractional sample index ``fi`` (linear between samples): fills out[0..2]
    with track Y, Z and X of the point and returns the radius and wheel slope there."""
    r = _interp(wheel, fi, 0)
    df = _interp(wheel, fi, 1)
    axial = taping_y + s0 + fi * ds
    t = -df * s_yaw                      # tan(theta) of the contact point's angle on the wheel circle
    inv = 1.0 / math.sqrt(1.0 + t * t)
    sin_t, cos_t = t * inv, inv
    y_eff = r * sin_t * s_yaw + axial * c_yaw
    z_eff = -r * cos_t
    x_eff = r * sin_t * c_yaw - axial * s_yaw
    out[0] = c_roll * y_eff - s_roll * z_eff + shift
    out[1] = s_roll * y_eff + c_roll * z_eff + vertical
    out[2] = x_eff
    return r, df


@njit(cache=True)
def _rail_at(rail, y0, dy, y, column):
    f = (y - y0) / dy
    if not (f >= 0.0 and f <= rail.shape[0] - 1):
        return np.nan
    return _interp(rail, f, column)


@njit(cache=True, inline="always")
def _gap(wheel, s0, ds, taping_y, rail, y0, dy, k, shift, vertical, c_roll, s_roll, c_yaw, s_yaw, tmp):
    """Gap (m) at wheel sample k: the sample's values directly (no interpolation), cos/sin of theta from a
    series in t^2 = tan^2(theta) <= (0.1 slope... 3 x 0.03)^2 (error below 1e-9 relative)."""
    r = wheel[k, 0]
    axial = taping_y + s0 + k * ds
    t = -wheel[k, 1] * s_yaw
    x = t * t
    cos_t = 1.0 - x * (0.5 - x * (0.375 - 0.3125 * x))
    y_eff = r * t * cos_t * s_yaw + axial * c_yaw
    z_eff = -r * cos_t
    y = c_roll * y_eff - s_roll * z_eff + shift
    f = (y - y0) / dy
    if not (f >= 0.0 and f < rail.shape[0] - 1):
        return _BIG_GAP
    i = int(f)
    zr = rail[i, 0] + (f - i) * (rail[i + 1, 0] - rail[i, 0])
    return s_roll * y_eff + c_roll * z_eff + vertical - zr


@njit(cache=True)
def wheel_patches(wheel, s0, ds, taping_y, rail, y0, dy, shift, vertical, roll, yaw, stride, prominence,
                  max_gap, out):
    """Contact patches of one wheel at a wheelset pose (local frame, module docstring): fills ``out``
    (MAX_PATCHES, len(PATCH_FIELDS)) from the first row and returns their number (ordered tread -> flange).
    ``stride`` (samples) of the coarse pass; ``prominence`` (m): a minimum must lie this far below the hump
    that separates it from a deeper one (shallower ones are noise, as in ContactGeometry); ``max_gap`` (m):
    larger gaps are not patches. Each patch's ``saddle`` is the gap at the lowest hump between it and a
    deeper minimum (``inf`` for the deepest): a contact force must count only the penetration below it."""
    n = wheel.shape[0]
    c_roll, s_roll = math.cos(roll), math.sin(roll)
    c_yaw, s_yaw = math.cos(yaw), math.sin(yaw)
    tmp = np.empty(3)
    n_coarse = (n - 1) // stride + 1
    coarse = np.empty(n_coarse)
    for c in range(n_coarse):
        coarse[c] = _gap(wheel, s0, ds, taping_y, rail, y0, dy, c * stride, shift, vertical, c_roll, s_roll,
                         c_yaw, s_yaw, tmp)
    found_t = np.empty(n_coarse)
    found_g = np.empty(n_coarse)
    found_c = np.empty(n_coarse, dtype=np.int64)
    n_found = 0
    for c in range(n_coarse):
        g = coarse[c]
        if not (g < max_gap):
            continue
        left = coarse[c - 1] if c > 0 else np.inf
        right = coarse[c + 1] if c < n_coarse - 1 else np.inf
        if not (g <= left and g < right):
            continue
        # the fine minimum near this coarse one (first guessed by a parabola through the coarse neighbours
        # where both lie on the rail), then a parabola through the fine samples around it
        guess = c * stride
        if 0 < c < n_coarse - 1 and left < 0.5 * _BIG_GAP and right < 0.5 * _BIG_GAP:
            den = left - 2.0 * g + right
            if den > 0.0:
                guess = int(round((c + 0.5 * (left - right) / den) * stride))
        lo = max(0, max((c - 1) * stride, guess - _WINDOW))
        hi = min(n - 1, min((c + 1) * stride, guess + _WINDOW))
        best_k, best_g = lo, np.inf
        for k in range(lo, hi + 1):
            gk = _gap(wheel, s0, ds, taping_y, rail, y0, dy, k, shift, vertical, c_roll, s_roll, c_yaw, s_yaw, tmp)
            if gk < best_g:
                best_k, best_g = k, gk
        # walk downhill from the window's minimum until it is bracketed (a window edge need not be a minimum)
        gm = gp = np.inf
        bracketed = False
        for _ in range(2 * stride):
            gm = _gap(wheel, s0, ds, taping_y, rail, y0, dy, best_k - 1, shift, vertical, c_roll, s_roll, c_yaw,
                      s_yaw, tmp) if best_k > 0 else np.inf
            gp = _gap(wheel, s0, ds, taping_y, rail, y0, dy, best_k + 1, shift, vertical, c_roll, s_roll, c_yaw,
                      s_yaw, tmp) if best_k < n - 1 else np.inf
            if gm < best_g and gm <= gp:
                best_k, best_g = best_k - 1, gm
            elif gp < best_g:
                best_k, best_g = best_k + 1, gp
            else:
                bracketed = True
                break
        if not bracketed or not (gm < 0.5 * _BIG_GAP and gp < 0.5 * _BIG_GAP):
            continue        # on the last sample of the rail or the wheel: not a minimum of the surfaces' gap
        t, g_min = float(best_k), best_g
        den = gm - 2.0 * best_g + gp
        if den > 0.0:
            tt = 0.5 * (gm - gp) / den       # within +/- 1/2 for a bracketed minimum
            if abs(tt) <= 1.0:
                t = best_k + tt
                g_min = best_g - 0.25 * (gm - gp) * tt
        found_t[n_found] = t
        found_g[n_found] = g_min
        found_c[n_found] = c
        n_found += 1
    # the hump to the nearest deeper minimum on either side (the coarse samples between them); the saddle is
    # the lower of the two (a minimum with no deeper one has none)
    saddle = np.full(n_found, np.inf)
    partner = np.full(n_found, -1, dtype=np.int64)
    for j in range(n_found):
        for direction in (-1, 1):
            hump = -np.inf
            q = j + direction
            while 0 <= q < n_found:
                lo_c, hi_c = (found_c[q], found_c[j]) if direction < 0 else (found_c[j], found_c[q])
                for c in range(lo_c + 1, hi_c):
                    hump = max(hump, coarse[c])
                if found_g[q] < found_g[j]:
                    if hump < saddle[j]:
                        saddle[j], partner[j] = hump, q
                    break
                q += direction
    # the vertical penetration each minimum carries: its depth, except where the hump to its deeper partner
    # penetrates too (one connected contact region): then the part above the hump (-hump) is counted once and
    # shared in proportion to the two minima's depths below the hump, so that a patch born or dying (depth below
    # the hump -> 0) carries nothing and two equally deep minima share alike (continuous at an exchange)
    pen = np.empty(n_found)
    for j in range(n_found):
        pen[j] = -found_g[j]
    for j in range(n_found):
        q = partner[j]
        h = saddle[j]
        if q < 0 or not (h < 0.0):
            continue
        # depths below the hump beyond the prominence a minimum needs to be kept: a patch is born (and dropped)
        # at zero share even where its partner is itself barely below the hump (a conformal band)
        p_j = max(h - found_g[j] - prominence, 0.0)
        p_q = max(h - found_g[q] - prominence, 0.0)
        if p_j + p_q <= 0.0:
            continue
        w_j = p_j / (p_j + p_q)
        pen[j] -= -h * (1.0 - w_j)
        pen[q] -= -h * w_j
    # keep the prominent minima, deepest first
    order = np.argsort(found_g[:n_found])
    keep = np.empty(MAX_PATCHES, dtype=np.int64)
    n_keep = 0
    for j in order:
        if saddle[j] - found_g[j] < prominence:
            continue
        keep[n_keep] = j
        n_keep += 1
        if n_keep == MAX_PATCHES:
            break
    # tread first: S decreasing
    kept_t = np.empty(n_keep)
    for row in range(n_keep):
        kept_t[row] = found_t[keep[row]]
    idx = np.argsort(-kept_t)
    for row in range(n_keep):
        j = keep[idx[row]]
        t = found_t[j]
        r, df = _point(wheel, s0, ds, taping_y, t, shift, vertical, c_roll, s_roll, c_yaw, s_yaw, tmp)
        kappa_w = _interp(wheel, t, 2)
        o = out[row]
        o[P_GAP] = max(found_g[j], -1.0)
        o[P_S] = s0 + t * ds
        o[P_Y] = tmp[0]
        o[P_Z] = tmp[1]
        o[P_X] = tmp[2]
        o[P_ANGLE] = _rail_at(rail, y0, dy, tmp[0], 1)
        o[P_RADIUS] = r
        o[P_A] = math.cos(math.atan(-df)) / (2.0 * r)
        o[P_B] = 0.5 * (kappa_w + _rail_at(rail, y0, dy, tmp[0], 2))
        o[P_U] = _rail_at(rail, y0, dy, tmp[0], 3)
        o[P_SADDLE] = saddle[j]
        o[P_PEN] = pen[j]
    return n_keep


# ----------------------------------------------------------------------------------------------- Hertz
# dimensionless Hertz functions over the curvature ratio rho = B_big / B_small >= 1 (ln rho sampled uniformly):
# long semi-axis = g_long (3 N / (2 pi E* A_small))^(1/3), short = long * g_ratio, approach = 3 N K / (2 pi E*
# long) -> stored as g_k = K(m). Checked against :func:`contact.hertz.hertz_from_curvatures` (tests).
_HERTZ_LN_MAX = math.log(5.0e3)
_HERTZ_N = 20001


def _hertz_tables():
    """The functions on a dense grid of the eccentricity m = 1 - (short / long)^2 (vectorised), resampled onto
    ln rho: rho(m) = (E / (1 - m) - K) / (K - E) (Johnson 1985, section 4.2; as :mod:`contact.hertz`)."""
    from scipy.special import ellipe, ellipk

    m = np.concatenate(([0.0], 1.0 - np.exp(-np.linspace(np.log(1.0 / (1.0 - 1e-7)), 14.0, 200000))))
    K, E = ellipk(m), ellipe(m)
    with np.errstate(divide="ignore", invalid="ignore"):
        rho = np.where(m > 0, (E / (1.0 - m) - K) / (K - E), 1.0)
        k_minus_e_over_m = np.where(m > 0, (K - E) / m, math.pi / 4.0)
    ln_rho = np.linspace(0.0, _HERTZ_LN_MAX, _HERTZ_N)
    x = np.log(rho)
    keep = np.concatenate(([True], np.diff(x) > 0))          # strictly increasing for the interpolation
    x, m, K, km = x[keep], m[keep], K[keep], k_minus_e_over_m[keep]
    table = np.column_stack([np.interp(ln_rho, x, np.cbrt(km)), np.interp(ln_rho, x, np.sqrt(1.0 - m)),
                             np.interp(ln_rho, x, K)])
    return np.ascontiguousarray(table)


HERTZ_TABLE = _hertz_tables()


@njit(cache=True)
def hertz_unit(A, B, estar, table):
    """Hertz semi-axes (a along x, b along y) and approach at N = 1 N for curvatures A, B (1/m) and the
    combined modulus E* (Pa), from :data:`HERTZ_TABLE` (semi-axes scale as N^(1/3), the approach as N^(2/3))."""
    small, big = (A, B) if A <= B else (B, A)
    lr = math.log(big / small)
    f = lr / _HERTZ_LN_MAX * (table.shape[0] - 1)
    g_long, g_ratio, g_k = _interp(table, f, 0), _interp(table, f, 1), _interp(table, f, 2)
    long_axis = g_long * (3.0 / (2.0 * math.pi * estar * small)) ** (1.0 / 3.0)
    short_axis = long_axis * g_ratio
    approach = 3.0 * g_k / (2.0 * math.pi * estar * long_axis)
    if A <= B:
        return long_axis, short_axis, approach      # the long axis lies along the smaller curvature
    return short_axis, long_axis, approach
