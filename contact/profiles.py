"""Wheel and rail cross-section profiles: analytic S1002 and 50E3, and readers for profile files.

Conventions (SI inside, millimetres only in files):

* rail profile: ``lateral`` u (m) from the rail head centre line, positive towards the field side; ``height``
  (m) upwards, the crown top of an upright rail at 0;
* wheel profile: ``lateral`` S (m) from the taping line, negative towards the flange, positive towards the
  field (outer) side; ``height`` F(S) (m) is the increase of radius over the nominal rolling radius, so the
  rolling radius at S is r0 + F(S) and the height points away from the axle, towards the rail.

With these conventions both profiles point their ``height`` towards the partner body, and the signed
``curvature`` is positive where a profile is convex towards the partner (rail crown, wheel flange tip) and
negative where it is concave (wheel flange root).

A :class:`Profile` is an interpolating (or smoothing) cubic spline in arc length through the points, so steep
parts such as the rail gauge face or the flange flank are represented without overshoot. It is single-valued in
its lateral coordinate: a flank that is vertical or overhangs (a canted rail's gauge face, a measured worn rail
with a lip, a wheel's flange back) keeps only the part the partner body can touch, the profile as seen from the
partner (:func:`_visible_part`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.interpolate import CubicSpline, make_smoothing_spline

from .errors import ProfileError

KINDS = ("wheel", "rail")

# Dense arc-length table spacing used for inverting lateral -> arc length before Newton polishing (m).
_TABLE_SPACING = 2.0e-5


# lateral run (m per m of depth) of the wall that replaces an overhung flank: steep, but single-valued
_WALL_SLOPE = 0.01
# a point must lie this much (m) further out than the last kept one: a flank that is vertical to within the
# file's rounding would otherwise leave a zigzag of sub-micrometre steps that the spline cannot follow
_MIN_LATERAL_STEP = 1.0e-7
# a rail's running surface: the upper 15 mm of its head (crown and gauge corner); the whole of a wheel beside its
# flange tip on the tread side is running surface
_RUNNING_DEPTH = 0.015
# hidden points closer than this below the profile's top (m) mean disordered data, not an overhanging flank
_MIN_OVERHANG_DEPTH = 1.0e-3
# every profile point lies within this distance (m) of the profile's origin, in both coordinates: a rail head is
# about 70 mm wide, a wheel profile about 140 mm, and their origins (head centre line, taping line; a file's own
# origin, e.g. on the track's centre line 0.75 m away) lie well within 1 m of their points; a point farther out is
# a wrong unit factor or a damaged file
MAX_COORDINATE = 1.0
# largest spline smoothing (lam of make_smoothing_spline, m^3): it smooths over about (lam h)^(1/4), h the point
# spacing; at 1e-4 m^3 that is 1-2 cm for points every 0.1-0.3 mm, which erases the gauge corner (R13) and the
# flange root: beyond, the spline is no longer the profile
MAX_SMOOTHING = 1.0e-4


def _visible_part(y, z, label: str, kind: str = "rail"):
    """The profile as the partner body sees it, looking along the height axis (rails from above, wheels from
    the rail): points ordered along the curve, lateral coordinate increasing overall. Walking outwards from the
    top (largest height) on each side, a point whose lateral coordinate does not move further out than the last
    kept point by at least ``_WALL_SLOPE`` times its drop in height lies under an overhang (or on a flank
    steeper than the wall) and cannot be touched: it is dropped. Dropped points must lie at least
    ``_MIN_OVERHANG_DEPTH`` below the top; a zigzag in the running surface is disordered data and refused. Where the dropped points reach
    the profile's end, one point closes the flank: a near-vertical wall from the overhang's lip down to the
    lowest dropped height (its lateral run ``_WALL_SLOPE`` per metre of depth), so the gauge point at 14 mm
    below the top (EN 13848-1: the innermost point) still exists and lies at the lip.

    Returns (y, z, number of dropped points)."""
    top = int(np.argmax(z))
    keep = np.ones(y.size, dtype=bool)
    walls = []
    for direction in (-1, 1):
        idx = range(top + direction, -1 if direction < 0 else y.size, direction)
        extreme = y[top]
        lip = top
        hidden = []
        for k in idx:
            if (y[k] - extreme) * direction > max(_MIN_LATERAL_STEP, _WALL_SLOPE * (z[lip] - z[k])):
                extreme, lip = y[k], k
                continue
            running = (kind == "wheel" and direction > 0) or (kind == "rail" and z[top] - z[k] < _RUNNING_DEPTH)
            if running and z[lip] - z[k] < abs(y[k] - y[lip]):
                # not under a steep flank of the last kept point: a step back on a running surface (a wheel's tread
                # and field side, a rail's upper 15 mm)
                raise ProfileError(
                    f"profile {label}: lateral coordinate is not strictly monotone at point {k + 1} "
                    f"(y = {y[k] * 1e3:.6g} mm): a step back on the running surface, not an overhanging flank; "
                    "are the points in order?")
            keep[k] = False
            hidden.append(k)
        if hidden:
            if z[top] - np.max(z[hidden]) < _MIN_OVERHANG_DEPTH:
                k = min(hidden) if direction > 0 else max(hidden)
                raise ProfileError(
                    f"profile {label}: lateral coordinate is not strictly monotone at point {k + 1} "
                    f"(y = {y[k] * 1e3:.6g} mm), {(z[top] - z[k]) * 1e3:.3g} mm below the top: not an "
                    "overhanging flank; are the points in order?")
            ends_profile = hidden[-1] == (0 if direction < 0 else y.size - 1)
            last_run = [k for k in hidden if (k - lip) * direction > 0]       # after the last kept point
            z_low = float(np.min(z[last_run])) if last_run else float(z[lip])
            if ends_profile and z_low < z[lip]:
                # points along the wall as dense as the profile's, so the arc-length spline does not overshoot
                spacing = float(np.median(np.hypot(np.diff(y), np.diff(z))))
                n = max(2, int(math.ceil((z[lip] - z_low) / max(spacing, 1e-5))) + 1)
                wz = np.linspace(z[lip], z_low, n)[1:]
                walls.append((y[lip] + direction * _WALL_SLOPE * (z[lip] - wz), wz, direction))
    n_hidden = int(np.count_nonzero(~keep))
    if not n_hidden:
        return y, z, 0
    y, z = y[keep], z[keep]
    for wy, wz, direction in walls:
        if direction < 0:
            y, z = np.concatenate((wy[::-1], y)), np.concatenate((wz[::-1], z))
        else:
            y, z = np.concatenate((y, wy)), np.concatenate((z, wz))
    return y, z, n_hidden


class Profile:
    """A smooth profile curve z(y), stored as a parametric cubic spline in arc length.

    Parameters
    ----------
    lateral, height : array_like
        Profile points (m), ordered either way along the lateral coordinate; must be strictly monotone.
    kind : {"wheel", "rail"}
        Sets the meaning of the coordinates (module docstring).
    name : str
        Label used in messages and tables.
    smoothing : float
        0 interpolates the points; > 0 is the ``lam`` of ``scipy.interpolate.make_smoothing_spline`` applied
        to y(s) and z(s) (units m^3; useful for measured profiles, e.g. 1e-9).
    """

    def __init__(self, lateral, height, kind: str, name: str = "", smoothing: float = 0.0):
        if kind not in KINDS:
            raise ProfileError(f"profile kind must be one of {KINDS}, got {kind!r}")
        y = np.asarray(lateral, dtype=float).ravel()
        z = np.asarray(height, dtype=float).ravel()
        label = name or kind
        if y.shape != z.shape:
            raise ProfileError(f"profile {label}: lateral and height have different lengths ({y.size}, {z.size})")
        if y.size < 4:
            raise ProfileError(f"profile {label}: needs at least 4 points, got {y.size}")
        if not (np.all(np.isfinite(y)) and np.all(np.isfinite(z))):
            raise ProfileError(f"profile {label}: contains NaN or infinite coordinates")
        far = np.flatnonzero((np.abs(y) > MAX_COORDINATE) | (np.abs(z) > MAX_COORDINATE))
        if far.size:
            k = int(far[0])
            raise ProfileError(f"profile {label}: point {k + 1} at ({y[k]:.3g} m, {z[k]:.3g} m) lies beyond 1 m from "
                               "the profile's origin; a wheel or rail profile is well below 1 m across (are the "
                               "file's units mm?)")
        if not (math.isfinite(smoothing) and 0.0 <= smoothing <= MAX_SMOOTHING):
            raise ProfileError(f"profile {label}: smoothing must lie between 0 and {MAX_SMOOTHING:g} m^3 (beyond, "
                               f"the spline smooths over centimetres and erases the gauge corner), got {smoothing:g}")
        if y[-1] < y[0]:
            y, z = y[::-1].copy(), z[::-1].copy()
        self.hidden_points = 0
        if np.any(np.diff(y) <= 0.0):      # a vertical or overhanging flank: keep what the partner can touch
            y, z, self.hidden_points = _visible_part(y, z, label, kind)
        step = np.diff(y)
        bad = np.flatnonzero(step <= 0.0)
        if bad.size:
            k = int(bad[0])
            raise ProfileError(
                f"profile {label}: lateral coordinate is not strictly monotone at point {k + 1} "
                f"(y = {y[k] * 1e3:.6g} mm then {y[k + 1] * 1e3:.6g} mm)")
        self.kind = kind
        self.name = label
        self._height_table = None           # made at the first call of height_table()
        # True for a rail profile file that says it is given already inclined (canted) in the track: a study
        # then applies no further inclination to it (set by read_profile from a SIMPACK comment)
        self.canted = False
        self.smoothing = float(smoothing)
        self.points_lateral = y
        self.points_height = z
        arc = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))))
        if smoothing > 0:
            self._ys = make_smoothing_spline(arc, y, lam=smoothing)
            self._zs = make_smoothing_spline(arc, z, lam=smoothing)
        else:
            self._ys = CubicSpline(arc, y)
            self._zs = CubicSpline(arc, z)
        self._dys, self._dzs = self._ys.derivative(1), self._zs.derivative(1)
        self._ddys, self._ddzs = self._ys.derivative(2), self._zs.derivative(2)
        self.arc_length = float(arc[-1])
        if self.arc_length > 1.0:
            raise ProfileError(f"profile {label}: {self.arc_length:.3g} m long; a wheel or rail profile is "
                               "well below 1 m (are the file's units mm?)")
        n_table = max(2001, int(math.ceil(self.arc_length / _TABLE_SPACING)) + 1)
        self._s_table = np.linspace(0.0, self.arc_length, n_table)
        self._y_table = self._ys(self._s_table)
        turn = np.flatnonzero(np.diff(self._y_table) <= 0.0)
        if turn.size:
            yk = self._y_table[turn[0]]
            raise ProfileError(
                f"profile {label}: the spline through the points turns back near y = {yk * 1e3:.4g} mm; "
                "the points are too irregular there (try smoothing)")

    # ------------------------------------------------------------------ queries
    @property
    def lateral_min(self) -> float:
        """Smallest lateral coordinate (m)."""
        return float(self._y_table[0])

    @property
    def lateral_max(self) -> float:
        """Largest lateral coordinate (m)."""
        return float(self._y_table[-1])

    def _arc_of(self, lateral):
        """Arc length s (m) at lateral coordinate y: table look-up, then two Newton steps on y(s) = y."""
        y = np.asarray(lateral, dtype=float)
        s = np.interp(y, self._y_table, self._s_table)
        for _ in range(2):
            s = np.clip(s - (self._ys(s) - y) / self._dys(s), 0.0, self.arc_length)
        return s

    def evaluate(self, lateral):
        """Height (m), slope dz/dy (-) and signed curvature (1/m, convex towards the partner > 0) at ``lateral``.

        Points outside [lateral_min, lateral_max] give NaN.
        """
        y = np.asarray(lateral, dtype=float)
        s = self._arc_of(y)
        dy, dz = self._dys(s), self._dzs(s)
        ddy, ddz = self._ddys(s), self._ddzs(s)
        height = self._zs(s)
        slope = dz / dy
        curvature = -(dy * ddz - dz * ddy) / np.power(dy * dy + dz * dz, 1.5)
        outside = (y < self.lateral_min) | (y > self.lateral_max)
        if np.any(outside):
            height = np.where(outside, np.nan, height)
            slope = np.where(outside, np.nan, slope)
            curvature = np.where(outside, np.nan, curvature)
        return height, slope, curvature

    def height(self, lateral):
        """Height (m) at the lateral coordinate(s) (m); NaN outside the profile."""
        return self.evaluate(lateral)[0]

    def height_table(self) -> tuple:
        """The dense table of :meth:`height_slope`, made at the first call: (first lateral coordinate (m), spacing
        (m, about 10 um), heights (m), slopes (-))."""
        if self._height_table is None:
            n = int(math.ceil((self.lateral_max - self.lateral_min) / 1e-5)) + 1
            grid = np.linspace(self.lateral_min, self.lateral_max, n)
            h, sl, _ = self.evaluate(grid)
            self._height_table = (self.lateral_min, (self.lateral_max - self.lateral_min) / (n - 1), h, sl)
        return self._height_table

    def height_slope(self, lateral):
        """Height (m) and slope (-) from a dense table (every 10 um, linear) where the profile is flatter than
        |slope| 0.5 (the running surfaces: within 2 nm of :meth:`evaluate`, about 50 times faster), from the
        spline elsewhere; NaN outside the profile."""
        y0, step, h, sl = self.height_table()
        y = np.asarray(lateral, dtype=float)
        flat = np.ascontiguousarray(y).ravel()
        height, slope = np.empty(flat.size), np.empty(flat.size)
        steeper = _table_lookup(y0, step, h, sl, flat, height, slope)
        height, slope = height.reshape(y.shape), slope.reshape(y.shape)
        if steeper:
            steep = np.abs(slope) > 0.5
            # flanks and flange: the height changes too fast along y for the table; use the spline there
            exact_h, exact_sl, _ = self.evaluate(y[steep])
            height[steep], slope[steep] = exact_h, exact_sl
        return height, slope

    def slope(self, lateral):
        """Slope dz/dy (-) at the lateral coordinate(s) (m); NaN outside the profile."""
        return self.evaluate(lateral)[1]

    def curvature(self, lateral):
        """Signed curvature (1/m), positive where convex towards the partner body; NaN outside."""
        return self.evaluate(lateral)[2]

    def sample(self, spacing: float = 1.0e-5):
        """Uniformly spaced lateral coordinates (m) and heights (m) over the whole profile, for fast
        ``np.interp`` look-ups (linear interpolation error about spacing^2 * curvature / 8)."""
        n = max(2, int(math.ceil((self.lateral_max - self.lateral_min) / spacing)) + 1)
        lateral = np.linspace(self.lateral_min, self.lateral_max, n)
        return lateral, self.height(lateral)

    def transformed(self, angle: float = 0.0, lateral_shift: float = 0.0, height_shift: float = 0.0,
                    mirror: bool = False, name: str | None = None) -> "Profile":
        """A new profile: points mirrored (y -> -y) if asked, rotated by ``angle`` (rad, counter-clockwise in
        the (y, z) plane, i.e. points at +y rise), then shifted (m)."""
        y, z = self.points_lateral.copy(), self.points_height.copy()
        if mirror:
            y = -y
        c, s = math.cos(angle), math.sin(angle)
        y, z = c * y - s * z + lateral_shift, s * y + c * z + height_shift
        return Profile(y, z, self.kind, name or self.name, self.smoothing)

    def to_pandas(self):
        """The profile points with spline slope and curvature, as a DataFrame (SI units)."""
        import pandas as pd

        h, sl, cu = self.evaluate(self.points_lateral)
        return pd.DataFrame({"lateral": self.points_lateral, "height": h, "slope": sl, "curvature": cu})

    def __repr__(self) -> str:
        return (f"Profile({self.name!r}, kind={self.kind!r}, lateral=[{self.lateral_min * 1e3:.3f}, "
                f"{self.lateral_max * 1e3:.3f}] mm, {self.points_lateral.size} points)")


# ---------------------------------------------------------------------- S1002 (EN 13715)
# Coefficients of the analytic S1002 definition (mm), from EN 13715 as collected in
# ../shared/reference/s1002.md (checked there against the Manchester benchmark table).
_S1002_B = (0.0, 3.358537058e-2, 1.565681624e-3, 2.810427944e-5, 5.844240864e-8, 1.562379023e-8,
            5.309217349e-15, 5.957839843e-12, 2.646656573e-13)
_S1002_C = (4.320221063e3, 1.038384026e3, 1.065501873e2, 6.051367875, 2.054332446e-1, 4.169739389e-3,
            4.687195829e-5, 2.252755540e-7)
_S1002_LIMITS = (60.0, 32.15796, -26.0, -35.0, -38.426669071, -39.764473993, -49.662510381, -62.764705882, -70.0)


@njit(cache=True)
def _table_lookup(y0, step, heights, slopes, y, out_height, out_slope):
    """Linear interpolation of heights (m) and slopes in the dense table (first node y0, spacing step, m) at
    ``y`` (m); NaN outside it; returns how many points are steeper than |slope| 0.5, for the spline."""
    last = heights.size - 1
    steeper = 0
    for k in range(y.size):
        f = (y[k] - y0) / step
        if not (0.0 <= f <= last):
            out_height[k] = out_slope[k] = np.nan
            continue
        i = min(max(int(f), 0), last - 1)
        w = min(max(f - i, 0.0), 1.0)
        out_height[k] = heights[i] + w * (heights[i + 1] - heights[i])
        out_slope[k] = slopes[i] + w * (slopes[i + 1] - slopes[i])
        if abs(out_slope[k]) > 0.5:
            steeper += 1
    return steeper


def s1002_height_mm(S):
    """S1002 radial height F(S) (mm) above the taping line at lateral S (mm, negative towards the flange).

    Source: EN 13715 analytic definition, sections A-H (``../shared/reference/s1002.md``). Valid for
    -70 <= S <= 60; NaN outside.
    """
    S = np.asarray(S, dtype=float)
    out = np.full(S.shape, np.nan)
    b, c = _S1002_B, _S1002_C
    # section A: straight chamfer on the field side
    m = (S >= 32.15796) & (S <= 60.0)
    out[m] = 1.364323640 - 0.066666667 * S[m]
    # section B: tread polynomial, alternating signs as in EN 13715
    m = (S >= -26.0) & (S < 32.15796)
    x = S[m]
    out[m] = (b[0] - b[1] * x + b[2] * x**2 - b[3] * x**3 + b[4] * x**4 - b[5] * x**5 + b[6] * x**6
              - b[7] * x**7 + b[8] * x**8)
    # section C: flange root polynomial
    m = (S >= -35.0) & (S < -26.0)
    x = S[m]
    out[m] = -sum(c[k] * x**k for k in range(8))
    # sections D-H: arcs and a straight flank
    m = (S >= -38.426669071) & (S < -35.0)
    out[m] = 16.446 - np.sqrt(13.0**2 - (S[m] + 26.210665) ** 2)
    m = (S >= -39.764473993) & (S < -38.426669071)
    out[m] = -93.576667419 - 2.747477419 * S[m]
    m = (S >= -49.662510381) & (S < -39.764473993)
    out[m] = 8.834924130 + np.sqrt(20.0**2 - (S[m] + 58.558326413) ** 2)
    m = (S >= -62.764705882) & (S < -49.662510381)
    out[m] = 16.0 + np.sqrt(12.0**2 - (S[m] + 55.0) ** 2)
    m = (S >= -70.0) & (S < -62.764705882)
    out[m] = 9.519259302 + np.sqrt(np.maximum(20.5**2 - (S[m] + 49.5) ** 2, 0.0))
    return out


def wheel_s1002(lateral_min: float = -0.0695, lateral_max: float = 0.060, spacing: float = 5.0e-5) -> Profile:
    """The S1002 wheel profile (EN 13715) as a :class:`Profile` (kind ``"wheel"``).

    The analytic definition is sampled every ``spacing`` metres of S; the flange back face (S < -69.5 mm,
    where the flank turns vertical) is left out because no wheel-rail contact occurs there.
    """
    n = int(round((lateral_max - lateral_min) / spacing)) + 1
    S = np.linspace(lateral_min, lateral_max, n)
    F = s1002_height_mm(S * 1e3) * 1e-3
    return Profile(S, F, "wheel", "S1002")


# ---------------------------------------------------------------------- rails from arcs
@dataclass(frozen=True)
class RailHeadArcs:
    """Symmetric rail head made of a crown arc, a second arc, a gauge-corner arc and a straight side (m).

    ``crown_half_width`` and ``second_half_width`` are the lateral coordinates where the crown and the second
    arc end; ``side_slope`` is the side inclination to the vertical (1:20 -> 0.05); the side runs down to
    ``depth`` below the crown top.
    """

    crown_radius: float
    crown_half_width: float
    second_radius: float
    second_half_width: float
    corner_radius: float
    side_slope: float = 1.0 / 20.0
    depth: float = 0.030


# EN 13674-1 head geometry (../shared/reference/rail_50E3.md)
HEAD_50E3 = RailHeadArcs(0.300, 0.0091165, 0.080, 0.024991, 0.013)
HEAD_60E1 = RailHeadArcs(0.300, 0.010228, 0.080, 0.0260265, 0.013)


def rail_head_arcs(head: RailHeadArcs):
    """The field half of a rail head: three arcs (centre (u, v), radius, start angle, end angle; angles from
    the +u axis, in metres and radians) joined tangentially, and the start point of the straight side."""
    # crown arc centred below the top
    c1 = np.array([0.0, -head.crown_radius])
    a_top = math.pi / 2
    a1 = a_top - math.asin(head.crown_half_width / head.crown_radius)
    p1 = c1 + head.crown_radius * np.array([math.cos(a1), math.sin(a1)])
    # second arc: same normal at p1 (tangent continuity), smaller radius
    c2 = p1 - head.second_radius * (p1 - c1) / head.crown_radius
    a2 = math.acos(np.clip((head.second_half_width - c2[0]) / head.second_radius, -1.0, 1.0))
    p2 = c2 + head.second_radius * np.array([math.cos(a2), math.sin(a2)])
    c3 = p2 - head.corner_radius * (p2 - c2) / head.second_radius
    # the corner arc ends where its outward normal is perpendicular to the side, direction (slope, -1)
    a3 = math.atan2(head.side_slope, 1.0)
    p3 = c3 + head.corner_radius * np.array([math.cos(a3), math.sin(a3)])
    arcs = [(c1, head.crown_radius, a_top, a1), (c2, head.second_radius, a1, a2),
            (c3, head.corner_radius, a2, a3)]
    return arcs, p3


def rail_head_points(head: RailHeadArcs, spacing: float = 5.0e-5):
    """Points (u, v) (m) of a symmetric rail head built from tangent-continuous arcs, ordered by u."""
    arcs, p3 = rail_head_arcs(head)
    segments = []
    for centre, radius, a0, a1 in arcs:
        n = max(3, int(math.ceil(abs(a1 - a0) * radius / spacing)) + 1)
        t = np.linspace(a0, a1, n)
        segments.append((centre[0] + radius * np.cos(t), centre[1] + radius * np.sin(t)))
    side_length = (p3[1] + head.depth) * math.sqrt(1.0 + head.side_slope**2)
    n_side = max(3, int(math.ceil(side_length / spacing)) + 1)
    v_side = np.linspace(p3[1], -head.depth, n_side)
    segments.append((p3[0] + (p3[1] - v_side) * head.side_slope, v_side))
    u = np.concatenate([seg[0][1:] if k else seg[0] for k, seg in enumerate(segments)])
    v = np.concatenate([seg[1][1:] if k else seg[1] for k, seg in enumerate(segments)])
    return np.concatenate((-u[:0:-1], u)), np.concatenate((v[:0:-1], v))


def rail_50e3() -> Profile:
    """The 50E3 (Swedish BV50) rail head, upright, lateral from the head centre line (kind ``"rail"``).

    Source: EN 13674-1 head arcs R300 / R80 / R13 and 1:20 sides (``../shared/reference/rail_50E3.md``).
    """
    u, v = rail_head_points(HEAD_50E3)
    return Profile(u, v, "rail", "50E3")


def rail_60e1() -> Profile:
    """The 60E1 (UIC60) rail head from its arcs, for comparison (kind ``"rail"``)."""
    u, v = rail_head_points(HEAD_60E1)
    return Profile(u, v, "rail", "60E1")


# ---------------------------------------------------------------------- readers
