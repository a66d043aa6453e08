"""Rigid contact geometry of a wheelset on a track: contact points, rolling radii, contact angles, curvatures.

Frames and conventions
----------------------
The track cross-section is described in (Y, Z): Y lateral from the track centre, positive to the **right**
(looking in the running direction), Z upwards, the top of both rails at Z = 0. A positive ``lateral_shift``
moves the wheelset towards the right rail. The wheelset roll angle is positive when the right wheel rises.
The yaw angle is a rotation about the upward vertical, positive when the right wheel moves forward.

Each wheel-rail pair is reported in its own side's terms, so left and right read alike: ``wheel_lateral`` is
the wheel profile coordinate S (from the taping line, negative towards the flange), ``rail_lateral`` the rail
profile coordinate u (from the rail head centre line for the built-in rails, from the file's origin for a
profile file; positive towards the field side), ``contact_angle`` the angle (rad) of the common tangent plane to
the track plane, positive where the contact normal on the rail leans towards the track centre (tread about
+0.03 rad, flange up to about +1.2 rad).

Track build (EN 13848-1 gauge definition): each rail profile is inclined by ``atan(inclination)`` towards the
track centre and placed so that its gauge point, the innermost point within ``gauge_depth`` (14 mm) below
the top of rail, lies at Y = +/- gauge / 2. The wheel profile's taping line lies ``taping_line_offset``
(70 mm for S1002) outside the flange back, and the flange backs lie at Y = +/- flange_back / 2.

Method
------
For a given lateral shift and yaw, the wheelset's vertical position and roll are found so that each wheel
touches its rail with zero gap (rigid bodies). The gap is the vertical distance between the wheel surface and
the rail at each wheel profile sample (every 0.05 mm of S), refined by a parabola through the three samples
around each minimum; the roll follows from a bracketed root of "left gap = right gap". Local minima of the gap
with a distinct hump between them give the second (tread / flange) contact candidate; its remaining gap is
kept, so a penetration-based force element can load it when the wheel comes close enough.

Yaw is handled with the equivalent-profile approximation: on the wheel circle at S the contact point lies at
the angle theta with tan(theta) = (wheel slope) * sin(yaw), which moves it longitudinally by r sin(theta)
(the "contact point lead") and lowers the effective profile by r (1 - cos theta). This is first-order exact for
a rail of constant cross-section and small yaw; the curvatures are those of the unyawed wheel.

Curvatures for Hertz (h = A x^2 + B y^2): A = cos(delta_w) / (2 r), with delta_w the wheel profile angle to the
axle and r the rolling radius (the wheel's rolling-direction radius is r / cos(delta_w)); the straight rail adds
nothing; B = (kappa_wheel + kappa_rail) / 2 with the signed profile curvatures (convex > 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq
from scipy.signal import find_peaks

from .errors import ContactGeometryError, InputError
from .profiles import Profile, rail_50e3, wheel_s1002

SIDES = ("left", "right")
_POINT_KEYS = ("gap", "normal_gap", "wheel_lateral", "rail_lateral", "rolling_radius", "contact_angle", "curvature_a",
               "curvature_b", "track_lateral", "track_vertical", "longitudinal")
_BIG_GAP = 1.0  # m, stands for "no rail below this wheel sample"


@dataclass(frozen=True)
class TrackSetup:
    """Wheel and rail profiles and the track / wheelset dimensions (SI units).

    ``rail`` is the left rail's profile, and the right one's unless ``rail_right`` is given (each in its own
    side's terms: lateral + towards the field side). ``inclination`` is the rail cant towards the track centre
    as a slope (1:40 -> 0.025; 0 for profiles that are already canted), for the left rail and, unless
    ``inclination_right`` is given, the right one. ``wheel_spacing`` is the spacing (m) of the wheel samples
    used in the contact search.
    """

    wheel: Profile = field(default_factory=wheel_s1002)
    rail: Profile = field(default_factory=rail_50e3)
    gauge: float = 1.435
    inclination: float = 0.025
    flange_back: float = 1.360
    nominal_radius: float = 0.4125
    taping_line_offset: float = 0.070
    gauge_depth: float = 0.014
    wheel_spacing: float = 5.0e-5
    rail_right: Profile | None = None
    inclination_right: float | None = None

    def __post_init__(self):
        if self.wheel.kind != "wheel":
            raise InputError(f"wheel profile {self.wheel.name!r} is a {self.wheel.kind} profile")
        for rail in (self.rail, self.rail_right):
            if rail is not None and rail.kind != "rail":
                raise InputError(f"rail profile {rail.name!r} is a {rail.kind} profile")
        for name in ("gauge", "flange_back", "nominal_radius", "taping_line_offset", "gauge_depth",
                     "wheel_spacing"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"{name} must be positive, got {value}")
        for inclination in (self.inclination, self.inclination_right):
            if inclination is not None and not (math.isfinite(inclination) and 0.0 <= inclination <= 0.1):
                raise InputError(f"inclination must be a slope from 0 to 0.1 towards the track centre "
                                 f"(1:40 -> 0.025), got {inclination}")
        if self.flange_back >= self.gauge:
            raise InputError(f"flange_back ({self.flange_back} m) must be smaller than gauge ({self.gauge} m)")
        s = np.linspace(self.wheel.lateral_min, self.wheel.lateral_max, 2001)
        f = self.wheel.height(s)
        if self.nominal_radius + np.min(f) <= 0.05:
            raise InputError(f"nominal_radius {self.nominal_radius} m is too small for wheel profile "
                             f"{self.wheel.name!r} (radius {self.nominal_radius + np.min(f):.4g} m somewhere)")

    def side(self, side: str) -> tuple:
        """(rail profile, inclination slope) of the ``"left"`` or ``"right"`` rail."""
        if side == "right":
            return (self.rail_right if self.rail_right is not None else self.rail,
                    self.inclination if self.inclination_right is None else self.inclination_right)
        return self.rail, self.inclination


# A rail head and a wheel told apart by their shape: the part of the profile within CAP_DEPTH below its top (the
# highest point towards the partner body) is a rail's crown, 60-65 mm wide (50E3 61 mm, 60E1 63 mm, the
# Manchester UIC60 62 mm; heads are 65-75 mm wide, EN 13674-1), or a wheel's flange tip, about 20 mm wide (S1002
# 20 mm, EN 13715: a flange 22-33 mm thick 10 mm above the tread); MIN_CROWN_WIDTH lies between the two, with
# room for a worn (side-worn) head and a worn (thicker or thinner) flange
CAP_DEPTH = 5.0e-3          # m
MIN_CROWN_WIDTH = 0.035     # m


def _cap_width(lateral, height) -> float:
    """Width (m) of the connected part of a sampled profile within :data:`CAP_DEPTH` below its top."""
    top = int(np.argmax(height))
    inside = height > height[top] - CAP_DEPTH
    lo = top
    while lo > 0 and inside[lo - 1]:
        lo -= 1
    hi = top
    while hi < lateral.size - 1 and inside[hi + 1]:
        hi += 1
    return float(lateral[hi] - lateral[lo])


def check_profile_orientation(setup: TrackSetup) -> None:
    """Refuse profiles that cannot be a flanged wheel and a rail head in this module's orientation
    (a mirrored file, a rail file given as the wheel, a wheel file given as the rail); raises :class:`InputError`.
    A wheel has its flange, its highest point, on its negative (inner) side, and the flange's tip is narrow; a
    rail has its highest point, the crown, inside and the crown is wide (:data:`MIN_CROWN_WIDTH`)."""
    s = np.linspace(setup.wheel.lateral_min, setup.wheel.lateral_max, 2001)
    f = setup.wheel.height(s)
    tip = int(np.argmax(f))
    if s[tip] > -0.02 or f[0] > f[tip] - 1e-3:
        raise InputError(f"wheel profile {setup.wheel.name!r} has no flange on its negative (inner) side: "
                         "is it mirrored, or a rail profile?")
    width = _cap_width(s, f)
    if width >= MIN_CROWN_WIDTH:
        raise InputError(f"wheel profile {setup.wheel.name!r} has no flange: its top is {width * 1e3:.0f} mm wide "
                         f"{CAP_DEPTH * 1e3:g} mm below it, a rail head's crown (a flange tip is about 20 mm): is it "
                         "a rail profile?")
    for rail in {id(setup.side(s)[0]): setup.side(s)[0] for s in SIDES}.values():
        u = np.linspace(rail.lateral_min, rail.lateral_max, 2001)
        v = rail.height(u)
        top = u[np.argmax(v)]
        if not (rail.lateral_min + 0.01 < top < rail.lateral_max - 0.01):
            raise InputError(f"rail profile {rail.name!r} has its highest point at an edge: "
                             "is it a wheel profile?")
        width = _cap_width(u, v)
        if width < MIN_CROWN_WIDTH:
            raise InputError(f"rail profile {rail.name!r} has a top only {width * 1e3:.0f} mm wide "
                             f"{CAP_DEPTH * 1e3:g} mm below it, a flange tip, not a rail head's crown (about 60 mm): "
                             "is it a wheel profile?")


@dataclass(frozen=True)
class ContactPoint:
    """One wheel-rail contact point (SI units; conventions in the module docstring)."""

    wheel_lateral: float
    rail_lateral: float
    rolling_radius: float
    contact_angle: float
    curvatures: tuple  # (A, B) 1/m
    gap: float         # vertical gap (m) left at this point by the rigid wheelset, 0 where it carries
    track_lateral: float
    track_vertical: float
    longitudinal: float

    @property
    def normal_gap(self) -> float:
        """Gap along the contact normal (m): the vertical gap times cos(contact angle)."""
        return self.gap * math.cos(self.contact_angle)

    def to_dict(self) -> dict:
        return {"rail_lateral": self.rail_lateral, "wheel_lateral": self.wheel_lateral,
                "rolling_radius": self.rolling_radius, "contact_angle": self.contact_angle,
                "curvatures": list(self.curvatures), "gap": self.gap, "normal_gap": self.normal_gap,
                "track_lateral": self.track_lateral,
                "track_vertical": self.track_vertical, "longitudinal": self.longitudinal}


@dataclass(frozen=True)
class WheelsetContact:
    """Contact state of a wheelset at one lateral shift and yaw.

    ``left`` / ``right`` hold the contact points in contact (gap <= tolerance), ordered from the tread towards
    the flange; ``candidates`` holds, per side, the up to two candidates including those with a small gap.
    ``vertical`` (m) is the height of the axle centre above the top-of-rail plane, ``roll`` (rad) the roll
    angle. A point's ``longitudinal`` (m) is its position along the track relative to the axle centre.
    """

    lateral_shift: float
    yaw: float
    roll: float
    vertical: float
    left: list
    right: list
    candidates: dict

    @property
    def rolling_radius_difference(self) -> float:
        """r_right - r_left (m) of the points that carry the wheelset (smallest gap on each side)."""
        rr = min(self.candidates["right"], key=lambda p: p.gap).rolling_radius
        rl = min(self.candidates["left"], key=lambda p: p.gap).rolling_radius
        return rr - rl

    def to_dict(self) -> dict:
        return {"lateral_shift": self.lateral_shift, "yaw": self.yaw, "roll": self.roll,
                "vertical": self.vertical, "left": [p.to_dict() for p in self.left],
                "right": [p.to_dict() for p in self.right]}


class SideGeometry:
    """Precomputed rail placement and wheel samples for one (right-hand, local) wheel-rail pair."""

    def __init__(self, setup: TrackSetup, side: str = "right"):
        self.setup = setup
        rail, inclination = setup.side(side)
        self.rail = rail
        self.beta = math.atan(inclination)
        rail_rot = rail.transformed(angle=self.beta)
        y_tab, z_tab = rail_rot.sample(2.0e-6)
        top = float(np.max(z_tab))
        target = top - setup.gauge_depth
        if z_tab[0] >= target:
            raise ContactGeometryError(f"rail profile {rail.name!r} does not reach {setup.gauge_depth * 1e3:g}"
                                       " mm below the top on its gauge side: cannot place the gauge point")
        # gauge point: the innermost point not more than gauge_depth below the top (EN 13848-1); for a profile
        # single-valued in Y this is where the gauge side first rises to gauge_depth below the top
        k = int(np.flatnonzero(z_tab >= target)[0])
        gauge_y = brentq(lambda y: rail_rot.height(y) - target, y_tab[k - 1], y_tab[k], xtol=1e-12)
        self.rail_rot = rail_rot
        self.rail_offset_y = setup.gauge / 2.0 - gauge_y   # track Y of the rail profile origin
        self.rail_offset_z = -top
        self.rail_y = y_tab + self.rail_offset_y
        self.rail_z = z_tab + self.rail_offset_z
        wheel = setup.wheel
        n = int(math.ceil((wheel.lateral_max - wheel.lateral_min) / setup.wheel_spacing)) + 1
        self.s = np.linspace(wheel.lateral_min, wheel.lateral_max, n)
        self.f, self.df, _ = wheel.evaluate(self.s)
        self.taping_y = setup.flange_back / 2.0 + setup.taping_line_offset
        self.radius = setup.nominal_radius + self.f
        self.flange_tip = float(self.s[np.argmax(self.f)])  # S of the largest radius

    def wheel_points(self, roll, yaw, idx=None):
        """Wheel samples in the local track frame (Y, Z without the wheelset's vertical offset), and X."""
        s = self.s if idx is None else self.s[idx]
        r = self.radius if idx is None else self.radius[idx]
        axial = self.taping_y + s
        if yaw != 0.0:
            df = self.df if idx is None else self.df[idx]
            theta = np.arctan(-df * math.sin(yaw))
            y_eff = r * np.sin(theta) * math.sin(yaw) + axial * math.cos(yaw)
            z_eff = -r * np.cos(theta)
            x_eff = r * np.sin(theta) * math.cos(yaw) - axial * math.sin(yaw)
        else:
            y_eff, z_eff, x_eff = axial, -r, np.zeros_like(axial)
        c, sn = math.cos(roll), math.sin(roll)
        return c * y_eff - sn * z_eff, sn * y_eff + c * z_eff, x_eff

    def gaps(self, shift, roll, yaw):
        """Vertical gap (m) at every wheel sample for the axle at nominal height (add the vertical offset)."""
        y, z, _ = self.wheel_points(roll, yaw)
        zr = np.interp(y + shift, self.rail_y, self.rail_z, left=np.nan, right=np.nan)
        g = z - zr
        return np.where(np.isnan(g), _BIG_GAP, g)

    @staticmethod
    def refine(g, k):
        """Parabolic refinement of a sampled minimum at index k: (fractional index, gap)."""
        if 0 < k < g.size - 1:
            gm, g0, gp = g[k - 1], g[k], g[k + 1]
            den = gm - 2.0 * g0 + gp
            if den > 0:
                t = 0.5 * (gm - gp) / den
                return k + t, g0 - 0.25 * (gm - gp) * t
        return float(k), g[k]

    def min_gap(self, shift, roll, yaw):
        g = self.gaps(shift, roll, yaw)
        return self.refine(g, int(np.argmin(g)))[1]


class ContactGeometry:
    """Solver of the rigid wheelset-track contact geometry for one :class:`TrackSetup`."""

    def __init__(self, setup: TrackSetup | None = None, contact_tolerance: float = 1.0e-6,
                 separation: float = 2.0e-3):
        self.setup = setup or TrackSetup()
        # one rail placement per side; both sides share it when they have the same rail and inclination
        right = SideGeometry(self.setup, "right")
        same = self.setup.side("left") == self.setup.side("right")
        self.sides = {"right": right, "left": right if same else SideGeometry(self.setup, "left")}
        self.contact_tolerance = contact_tolerance
        self.separation = separation

    # local (right-like) arguments of each side: the left pair is mirrored
    @staticmethod
    def _local(side, shift, roll, yaw):
        return (shift, roll, -yaw) if side == "right" else (-shift, -roll, yaw)

    def solve(self, lateral_shift: float, yaw: float = 0.0) -> WheelsetContact:
        """Contact points for a wheelset shifted by ``lateral_shift`` (m, + to the right) and yawed by ``yaw``."""
        if not (math.isfinite(lateral_shift) and math.isfinite(yaw)):
            raise InputError("lateral shift and yaw must be finite")
        if abs(yaw) > 0.1:
            raise InputError(f"yaw {yaw} rad is beyond the small-angle contact geometry (|yaw| <= 0.1)")
        sides = self.sides

        def imbalance(roll):
            return (sides["right"].min_gap(*self._local("right", lateral_shift, roll, yaw))
                    - sides["left"].min_gap(*self._local("left", lateral_shift, roll, yaw)))

        lo, hi = -0.05, 0.05
        f_lo, f_hi = imbalance(lo), imbalance(hi)
        if not (f_lo < 0 < f_hi):
            raise ContactGeometryError(
                f"no rigid contact on both rails at lateral shift {lateral_shift * 1e3:.3f} mm "
                "(profiles do not overlap or the wheelset has climbed the rail)")
        roll = brentq(imbalance, lo, hi, xtol=1e-13, rtol=1e-12)
        vertical = -sides["right"].min_gap(*self._local("right", lateral_shift, roll, yaw))
        candidates = {side: self._candidates(side, lateral_shift, roll, yaw, vertical) for side in SIDES}
        for side in SIDES:
            carrying = min(candidates[side], key=lambda p: p.gap)
            if carrying.wheel_lateral < sides[side].flange_tip:
                raise ContactGeometryError(
                    f"{side} wheel derailed at lateral shift {lateral_shift * 1e3:.3f} mm "
                    f"(contact at S = {carrying.wheel_lateral * 1e3:.2f} mm, beyond the flange tip)")
        in_contact = {side: [p for p in candidates[side] if p.gap <= self.contact_tolerance] for side in SIDES}
        return WheelsetContact(float(lateral_shift), float(yaw), float(roll), float(vertical),
                               in_contact["left"], in_contact["right"], candidates)

    def _candidates(self, side, shift, roll, yaw, vertical):
        sg = self.sides[side]
        shift_l, roll_l, yaw_l = self._local(side, shift, roll, yaw)
        g = sg.gaps(shift_l, roll_l, yaw_l) + vertical
        k0 = int(np.argmin(g))
        picks = [k0]
        peaks, props = find_peaks(-g, prominence=1.0e-7)
        min_sep = self.separation / self.setup.wheel_spacing
        others = [(g[p], p) for p in peaks if abs(p - k0) > min_sep and g[p] < 0.5 * _BIG_GAP]
        if others:
            picks.append(min(others)[1])
        points = []
        for k in picks:
            t, gap = sg.refine(g, k)
            points.append(self._point(side, shift_l, roll_l, yaw_l, vertical, t, max(gap, 0.0)))
        points.sort(key=lambda p: -p.wheel_lateral)
        return points

    def _point(self, side, shift_l, roll_l, yaw_l, vertical, index, gap) -> ContactPoint:
        sg = self.sides[side]
        setup = self.setup
        s_c = float(np.interp(index, np.arange(sg.s.size), sg.s))
        f, df, kappa_w = (float(v[0]) for v in setup.wheel.evaluate(np.array([s_c])))
        radius = setup.nominal_radius + f
        axial = sg.taping_y + s_c
        if yaw_l != 0.0:
            theta = math.atan(-df * math.sin(yaw_l))
            y_eff = radius * math.sin(theta) * math.sin(yaw_l) + axial * math.cos(yaw_l)
            z_eff = -radius * math.cos(theta)
            x_eff = radius * math.sin(theta) * math.cos(yaw_l) - axial * math.sin(yaw_l)
        else:
            y_eff, z_eff, x_eff = axial, -radius, 0.0
        c, sn = math.cos(roll_l), math.sin(roll_l)
        y_c = c * y_eff - sn * z_eff + shift_l
        z_c = sn * y_eff + c * z_eff + vertical
        # back to the (unrotated) rail profile coordinate
        y_rot = y_c - sg.rail_offset_y
        z_rot = float(sg.rail_rot.height(np.array([y_rot]))[0])
        u = math.cos(sg.beta) * y_rot + math.sin(sg.beta) * z_rot
        _, dv, kappa_r = (float(v[0]) for v in sg.rail.evaluate(np.array([u])))
        contact_angle = math.atan(dv) + sg.beta
        wheel_angle = math.atan(-df)
        curv_a = math.cos(wheel_angle) / (2.0 * radius)
        curv_b = 0.5 * (kappa_w + kappa_r)
        track_lateral = y_c if side == "right" else -y_c
        return ContactPoint(s_c, u, radius, contact_angle, (curv_a, curv_b), float(gap), track_lateral, z_c,
                            float(x_eff))

    def table(self, shifts, yaw: float = 0.0) -> "ContactTable":
        """A :class:`ContactTable` over the lateral shifts (m) at one yaw angle (rad)."""
        shifts = np.unique(np.asarray(shifts, dtype=float).ravel())  # sorted, as ``ContactTable.at`` needs
        if shifts.size < 1 or not np.all(np.isfinite(shifts)):
            raise InputError("table shifts must be finite numbers")
        n = shifts.size
        data = {k: np.full((n, 2, 2), np.nan) for k in _POINT_KEYS}
        roll = np.empty(n)
        vertical = np.empty(n)
        solved = []
        for i, y in enumerate(shifts):
            wc = self.solve(float(y), yaw)
            roll[i], vertical[i] = wc.roll, wc.vertical
            solved.append(wc)
        # slots follow each contact continuously over the shifts (tread side in slot 0, flange side in slot 1
        # where both exist), so that interpolation in shift never mixes a tread point with a flange point
        start = int(np.argmin(np.abs(shifts)))
        for j, side in enumerate(SIDES):
            for order in (range(start, n), range(start, -1, -1)):
                last = [None, None]
                for i in order:
                    cands = sorted(solved[i].candidates[side], key=lambda q: -q.wheel_lateral)
                    if len(cands) == 2:
                        slots = [0, 1]
                    else:
                        c = cands[0].wheel_lateral
                        dist = [abs(c - last[k]) if last[k] is not None else (0.0 if k == 0 else np.inf)
                                for k in (0, 1)]
                        slots = [int(np.argmin(dist))]
                    for slot, p in zip(slots, cands):
                        last[slot] = p.wheel_lateral
                        d = p.to_dict()
                        for key in _POINT_KEYS:
                            if key == "curvature_a":
                                data[key][i, j, slot] = p.curvatures[0]
                            elif key == "curvature_b":
                                data[key][i, j, slot] = p.curvatures[1]
                            else:
                                data[key][i, j, slot] = d[key]
        return ContactTable(shifts, float(yaw), roll, vertical, data, self.contact_tolerance)


@dataclass
class ContactTable:
    """Contact geometry over lateral shift, for look-up in the time integration.

    Arrays in ``data`` have shape (n_shift, 2 sides [left, right], 2 slots); each slot follows one contact
    continuously over the shifts (where a tread and a flange candidate coexist the tread-side one is in slot
    0), with its remaining vertical gap (m, 0 for the carrying point; ``normal_gap`` along the contact
    normal), or NaN where that contact does not exist. ``at`` interpolates linearly in shift, so the table spacing must resolve
    the contact jumps (0.1 mm or finer near the flange).
    """

    lateral_shift: np.ndarray
    yaw: float
    roll: np.ndarray
    vertical: np.ndarray
    data: dict
    contact_tolerance: float = 1.0e-6

    def primary(self, key: str) -> np.ndarray:
        """``key`` of the carrying point (smallest gap) on each side: array (n_shift, 2)."""
        gap = np.where(np.isnan(self.data["gap"]), np.inf, self.data["gap"])
        slot = np.argmin(gap, axis=2)
        return np.take_along_axis(self.data[key], slot[:, :, None], axis=2)[:, :, 0]

    def at(self, lateral_shift) -> dict:
        """All quantities interpolated linearly at the given shift(s) (m): arrays (..., 2 sides, 2 slots),
        plus ``roll`` and ``vertical``. Shifts outside the table raise :class:`InputError`."""
        y = np.asarray(lateral_shift, dtype=float)
        lo, hi = self.lateral_shift[0], self.lateral_shift[-1]
        if np.any((y < lo) | (y > hi)) or not np.all(np.isfinite(y)):
            raise InputError(f"lateral shift outside the table range [{lo * 1e3:g}, {hi * 1e3:g}] mm")
        pos = np.interp(y, self.lateral_shift, np.arange(self.lateral_shift.size))
        i0 = np.clip(np.floor(pos).astype(int), 0, self.lateral_shift.size - 2)
        w = (pos - i0)[..., None, None]
        # exact at the nodes, so a NaN slot next to a node does not leak into it
        out = {k: np.where(w == 0.0, v[i0], np.where(w == 1.0, v[i0 + 1], (1.0 - w) * v[i0] + w * v[i0 + 1]))
               for k, v in self.data.items()}
        out["roll"] = np.interp(y, self.lateral_shift, self.roll)
        out["vertical"] = np.interp(y, self.lateral_shift, self.vertical)
        return out

    @property
    def rolling_radius_difference(self) -> np.ndarray:
        """r_right - r_left (m) at each shift."""
        r = self.primary("rolling_radius")
        return r[:, 1] - r[:, 0]

    def n_contact(self) -> np.ndarray:
        """Number of points in contact (gap <= tolerance) per shift and side: (n_shift, 2)."""
        return np.sum(self.data["gap"] <= self.contact_tolerance, axis=2)

    def to_pandas(self):
        """Long table: one row per shift, side and candidate slot (SI units)."""
        import pandas as pd

        n = self.lateral_shift.size
        rows = {"lateral_shift": np.repeat(self.lateral_shift, 4),
                "side": np.tile(np.repeat(np.array(SIDES), 2), n),
                "slot": np.tile([0, 1], 2 * n),
                "roll": np.repeat(self.roll, 4), "vertical": np.repeat(self.vertical, 4)}
        for key, arr in self.data.items():
            rows[key] = arr.reshape(-1)
        df = pd.DataFrame(rows)
        return df[df["gap"].notna()].reset_index(drop=True)

    def save(self, path) -> None:
        """Write the table to an ``.npz`` file (atomically)."""
        from .files import atomic_write_npz

        atomic_write_npz(path, lateral_shift=self.lateral_shift, yaw=self.yaw, roll=self.roll,
                         vertical=self.vertical, contact_tolerance=self.contact_tolerance,
                         **{f"data_{k}": v for k, v in self.data.items()})

    @classmethod
    def load(cls, path) -> "ContactTable":
        from .files import read_npz

        z = read_npz(path, "contact table")
        data = {k[5:]: v for k, v in z.items() if k.startswith("data_")}
        try:
            return cls(z["lateral_shift"], float(z["yaw"]), z["roll"], z["vertical"], data,
                       float(z["contact_tolerance"]))
        except (KeyError, ValueError, TypeError) as exc:
            raise InputError(f"cannot read contact table {path}: {type(exc).__name__}: {exc}") from None



def wheelset_contact(setup: TrackSetup | None = None, lateral_shift: float = 0.0, yaw: float = 0.0) -> WheelsetContact:
    """Contact points of a rigid wheelset at one lateral shift (m) and yaw (rad)."""
    return ContactGeometry(setup).solve(lateral_shift, yaw)


def contact_table(setup: TrackSetup | None = None, shifts=None, yaw: float = 0.0) -> ContactTable:
    """Contact geometry table over lateral shifts (m; default -10 ... 10 mm every 0.1 mm)."""
    if shifts is None:
        shifts = np.round(np.arange(-100, 101) * 1e-4, 10)
    return ContactGeometry(setup).table(shifts, yaw)


def equivalent_conicity(geometry: ContactGeometry, amplitude: float = 0.003, n: int = 64) -> dict:
    """Equivalent conicity at a lateral amplitude (m).

    ``harmonic``: first-harmonic (describing function) linearisation of the rolling radius difference over a
    sinusoidal lateral motion y = A sin(t): lambda = 1/(pi A) * integral_0^2pi (dr(A sin t) / 2) sin t dt.
    ``secant``: dr(A) / (2 A).
    """
    if not amplitude > 0:
        raise InputError(f"amplitude must be positive, got {amplitude}")
    t = (np.arange(n) + 0.5) * 2.0 * math.pi / n
    dr = np.array([geometry.solve(amplitude * math.sin(ti)).rolling_radius_difference for ti in t])
    harmonic = float(np.sum(0.5 * dr * np.sin(t)) * (2.0 * math.pi / n) / (math.pi * amplitude))
    secant = geometry.solve(amplitude).rolling_radius_difference / (2.0 * amplitude)
    return {"amplitude": amplitude, "harmonic": harmonic, "secant": float(secant)}
