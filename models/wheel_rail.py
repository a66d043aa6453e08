"""Wheel-rail force element for Exudyn: contact geometry tables, Hertz normal force and FASTSIM creep forces.

For every wheelset the element reads its reference-frame state (position, velocity, angular velocity, axle
direction) and evaluates, in one compiled call for all wheelsets, both wheels and both contact candidates
(tread and flange) per wheel:

* geometry from a :class:`contact.geometry.ContactTable` over the lateral shift of the wheelset relative to the
  track: contact point, rolling radius, contact angle, curvatures and the rigid-contact height and roll;
* normal force from Hertz: the normal penetration of each candidate follows from the wheelset height and roll
  against the rigid-contact ones (minus the candidate's remaining gap), N = (delta / delta_1)^(3/2) with
  delta_1 the Hertz approach at 1 N (semi-axes scale as N^(1/3)); a normal damping c = normal_damping *
  dN/d(delta) (default 2e-4 s, about 13 % of critical for a wheel bouncing at 200 Hz) keeps the contact from
  ringing: with 2e-5 s the leading wheels chattered against the gauge corner in curving runs;
* tangential forces from FASTSIM with the creepages of the wheel's contact point in the contact frame
  (x forward, t lateral in the contact plane, n normal into the wheel): xi = v.x / V, eta = v.t / V,
  phi = omega.n / V, with v the wheel material velocity at the contact point and V the reference speed.

Frames: Exudyn ground frame with x along the (straight) track, y to the left, z up; the geometry tables use a
lateral shift positive to the right, so shift = -y. The rails are rigid here; the moving track model adds its
rail displacements later. The loads are evaluated in Exudyn load user functions at every Runge-Kutta stage;
integrate with an explicit method (RK44, about 2e-4 s steps): the stiff Hertz contact set as a load once per
step (pre-step function) made the implicit solvers bounce the wheelset off the rail. Verified against
Klingel's kinematic oscillation of a free conical wheelset (tests/test_wheel_rail.py). Flexible wheelsets
take their wheel state from the wheel markers, so the contact sees the wheel's own motion including the
deformation modes; the contact geometry of each wheel is looked up with the wheelset centre that wheel
implies.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from time import perf_counter as _clock

import numpy as np
from numba import njit

from contact.creep import COEFFICIENT_TABLE, kalker_cij
from contact.errors import InputError
from contact.fastsim import fastsim_kernel
from contact.geometry import ContactTable
from contact.hertz import STEEL_POISSON_RATIO, STEEL_SHEAR_MODULUS, hertz_from_curvatures

# curvatures below this (1/m) are treated as this value: conformal flange-root contacts are outside Hertz
_MIN_CURVATURE = 0.5

# what the element records per wheel and contact slot (``WheelRailElement.contact[..., k]``), SI units: normal
# force (N), creepages xi, eta (-) and spin phi (1/m), Hertz semi-axes (m), FASTSIM forces fx, fy (N, contact
# frame), contact point's lateral position on the track (m, + left), contact angle (rad), rolling radius (m),
# penetration (m), the contact point's track arc length (m), its rail profile coordinate u and wheel profile
# coordinate S (m)
CONTACT_FIELDS = ("normal_force", "xi", "eta", "phi", "semi_axis_a", "semi_axis_b", "fx", "fy", "contact_y",
                  "contact_angle", "rolling_radius", "penetration", "contact_x", "rail_u", "wheel_s")
# their positions, compile-time constants of the kernel
_N, _XI, _ETA, _PHI, _A, _B, _FX, _FY, _CY, _ANGLE, _RADIUS, _PEN, _CX, _U, _S = range(len(CONTACT_FIELDS))


@dataclass
class ContactTableArrays:
    """Arrays (n_tables, n_shift, 2 sides, 2 slots) for the compiled force element, plus Hertz scale factors;
    ``vertical`` and ``roll`` are (n_tables, n_shift), ``shift`` (n_shift,) is shared by all tables."""

    shift: np.ndarray
    vertical: np.ndarray
    roll: np.ndarray
    gap: np.ndarray
    track_lateral: np.ndarray
    rolling_radius: np.ndarray
    contact_angle: np.ndarray
    rail_lateral: np.ndarray   # contact point in the rail profile's coordinate u (m, + field side)
    wheel_lateral: np.ndarray  # contact point in the wheel profile's coordinate S (m, from the taping line)
    a1: np.ndarray        # semi-axis along x at N = 1 N (m)
    b1: np.ndarray
    delta1: np.ndarray    # Hertz approach at N = 1 N (m)


def table_arrays(tables, shear_modulus: float, poisson_ratio: float) -> ContactTableArrays:
    """Stack contact tables (one or a list, all over the same lateral shifts) for the force element (Hertz at
    1 N for every entry; absent slots: infinite gap)."""
    if isinstance(tables, ContactTable):
        tables = [tables]
    shifts = tables[0].lateral_shift
    if any(t.lateral_shift.shape != shifts.shape or np.any(t.lateral_shift != shifts) for t in tables):
        raise InputError("the contact tables of one vehicle must share their lateral shifts")
    parts = [_one_table(t, shear_modulus, poisson_ratio) for t in tables]
    stacked = {f: np.ascontiguousarray(np.stack([getattr(p, f) for p in parts]))
               for f in ContactTableArrays.__dataclass_fields__ if f != "shift"}
    return ContactTableArrays(shift=shifts.copy(), **stacked)


def _one_table(table: ContactTable, shear_modulus: float, poisson_ratio: float) -> ContactTableArrays:
    d = table.data
    n = table.lateral_shift.size
    a1 = np.full((n, 2, 2), np.nan)
    b1 = np.full((n, 2, 2), np.nan)
    delta1 = np.full((n, 2, 2), np.nan)
    for i in range(n):
        for j in range(2):
            for k in range(2):
                if not np.isfinite(d["gap"][i, j, k]):
                    continue
                A = max(d["curvature_a"][i, j, k], _MIN_CURVATURE)
                B = max(d["curvature_b"][i, j, k], _MIN_CURVATURE)
                hz = hertz_from_curvatures(A, B, 1.0, shear_modulus, poisson_ratio)
                a1[i, j, k], b1[i, j, k], delta1[i, j, k] = hz.a, hz.b, hz.approach
    gap = np.where(np.isfinite(d["gap"]), d["gap"], np.inf)
    return ContactTableArrays(table.lateral_shift.copy(), table.vertical.copy(), table.roll.copy(), gap,
                              d["track_lateral"], d["rolling_radius"], d["contact_angle"], d["rail_lateral"],
                              d["wheel_lateral"], a1, b1, delta1)


@njit(cache=True)
def _lerp(arr, i0, w):
    return (1.0 - w) * arr[i0] + w * arr[i0 + 1]


@njit(cache=True)
def _surface_height(dz, origin, step, x, y):
    """Bilinear height (m) and its x-slope on one rail's surface grid; 0 outside the grid."""
    fx = (x - origin[0]) / step[0]
    fy = (y - origin[1]) / step[1]
    nx, ny = dz.shape
    if not (fx >= 0.0 and fx < nx - 1 and fy >= 0.0 and fy < ny - 1):
        return 0.0, 0.0
    i, j = int(fx), int(fy)
    u, v = fx - i, fy - j
    lo = (1.0 - v) * dz[i, j] + v * dz[i, j + 1]
    hi = (1.0 - v) * dz[i + 1, j] + v * dz[i + 1, j + 1]
    return (1.0 - u) * lo + u * hi, (hi - lo) / step[0]


@njit(cache=True)
def contact_forces(pos, vel, omega, axle, offset, side_of, rail, rail_rate, speed, table_of, shift_tab,
                   vertical_tabs, roll_tabs, gap_tabs, lat_tabs, radius_tabs, angle_tabs, a1_tabs, b1_tabs,
                   d1_tabs, friction, shear_modulus, nu, normal_damping, grid, out_force, out_torque, out_contact,
                   wheel_arc, rail_lat_tabs, wheel_lat_tabs, surface_origin, surface_step, surface_dz):
    """Contact forces on n wheels in one call.

    Geometry: wheel k uses contact table ``table_of[k]`` of the stacked tables (``*_tabs``, see
    :class:`ContactTableArrays`), all over the lateral shifts ``shift_tab``.

    Per wheel k (arrays (n, 3), ground frame, x forward, y left, z up): ``pos``, ``vel``, ``omega`` of the wheel
    marker (the wheel's centre on the axle), ``axle`` the unit axle direction (towards the left wheel);
    ``offset[k]`` the marker's position along the axle from the wheelset centre (m, + left) and ``side_of[k]``
    0 for a left, 1 for a right wheel; ``rail`` / ``rail_rate`` (n, 2): displacement and velocity (lateral along
    y, vertical) of the rail under wheel k (zeros for rigid rails). Results: ``out_force`` / ``out_torque`` (n, 3) on the wheel about its
    marker; ``out_contact`` (n, 2 slots, len(CONTACT_FIELDS)): the fields named in :data:`CONTACT_FIELDS`.
    Returns -1 - k if wheel k left the table's range of lateral shift (or its state is not finite), else n.

    Rail surface: ``surface_dz`` (2 sides, nx, ny) is the height of the rail surface above its design profile
    (m, irregularity minus wear) on a grid with origin ``surface_origin`` = (x0, y0) and spacing ``surface_step``
    = (dx, dy), x the track arc length (m) and y the rail profile's lateral coordinate (m); ``wheel_arc[k]`` is
    the arc length of wheel k's track frame. At each contact point the rail is raised by dz (bilinear), which
    adds dz cos(delta) to the penetration and speed * d(dz)/dx cos(delta) to its rate; the profile's shape
    stays the design one (the thesis' Simpack model, too, takes one profile per wheel position). An empty grid
    (nx < 2) means a smooth design rail.
    """
    n = pos.shape[0]
    ns = shift_tab.size
    dummy = np.zeros((1, 1))
    for k in range(n):
        for c in range(3):
            out_force[k, c] = 0.0
            out_torque[k, c] = 0.0
        side = side_of[k]
        sgn = 1.0 if side == 1 else -1.0                     # + for the right wheel
        tab = table_of[k]
        vertical_tab, roll_tab, gap_tab, lat_tab = vertical_tabs[tab], roll_tabs[tab], gap_tabs[tab], lat_tabs[tab]
        radius_tab, angle_tab, a1_tab, b1_tab = radius_tabs[tab], angle_tabs[tab], a1_tabs[tab], b1_tabs[tab]
        d1_tab, rail_lat_tab, wheel_lat_tab = d1_tabs[tab], rail_lat_tabs[tab], wheel_lat_tabs[tab]
        # the wheelset centre this wheel implies (lateral and vertical), and its lateral shift (+ to the right)
        cy = pos[k, 1] - offset[k] * axle[k, 1] - rail[k, 0]   # relative to the rail under this wheel
        cz = pos[k, 2] - offset[k] * axle[k, 2] - rail[k, 1]
        shift = -cy
        if not (shift > shift_tab[0] and shift < shift_tab[ns - 1] and math.isfinite(cz)):
            return -1 - k
        fpos = (shift - shift_tab[0]) / (shift_tab[1] - shift_tab[0])
        i0 = min(int(fpos), ns - 2)
        wt = fpos - i0
        z0 = _lerp(vertical_tab, i0, wt)
        roll0 = _lerp(roll_tab, i0, wt)
        roll = -math.asin(max(-1.0, min(1.0, axle[k, 2])))  # geometry roll: + raises the right wheel
        for slot in range(2):
            for q in range(out_contact.shape[2]):
                out_contact[k, slot, q] = 0.0
            gap = _lerp(gap_tab[:, side, slot], i0, wt)
            if not (gap < 1e-2):
                continue
            yc = _lerp(lat_tab[:, side, slot], i0, wt)          # track lateral of the point, + right
            rc = _lerp(radius_tab[:, side, slot], i0, wt)
            dlt = _lerp(angle_tab[:, side, slot], i0, wt)
            arm = yc - shift                                     # from the wheelset centre, + right
            rise = (cz - z0) + arm * (roll - roll0)
            cos_d = math.cos(dlt)
            pen = (-rise - gap) * cos_d
            surface_rate = 0.0
            xc = wheel_arc[k] + pos[k, 0] + (-arm - offset[k]) * axle[k, 0]
            uc = _lerp(rail_lat_tab[:, side, slot], i0, wt)
            if surface_dz.shape[1] > 1:
                dz, dzdx = _surface_height(surface_dz[side], surface_origin, surface_step, xc, uc)
                pen += dz * cos_d
                surface_rate = speed * dzdx * cos_d
            if pen <= 0.0:
                continue
            d1 = _lerp(d1_tab[:, side, slot], i0, wt)
            normal = (pen / d1) ** 1.5
            # contact point relative to the wheel marker (ground frame, y left): along the axle by the lateral
            # offset from the marker, and rc down the wheel's radial direction (perpendicular to the axle, in
            # its vertical plane); building it from the wheelset centre instead would add the marker's height
            # change under roll as a false lever for the spin
            along = -arm - offset[k]
            ax0, ax1, ax2 = axle[k, 0], axle[k, 1], axle[k, 2]
            dx_, dy_, dz_ = -ax2 * ax0, -ax2 * ax1, 1.0 - ax2 * ax2   # z minus its axle component
            norm = math.sqrt(dx_ * dx_ + dy_ * dy_ + dz_ * dz_)
            rx = along * ax0 - rc * dx_ / norm
            ry = along * ax1 - rc * dy_ / norm
            rz = along * ax2 - rc * dz_ / norm
            # wheel material velocity at the contact point relative to the rail
            vx = vel[k, 0] + omega[k, 1] * rz - omega[k, 2] * ry
            vy = vel[k, 1] + omega[k, 2] * rx - omega[k, 0] * rz - rail_rate[k, 0]
            vz = vel[k, 2] + omega[k, 0] * ry - omega[k, 1] * rx - rail_rate[k, 1]
            s_ = math.sin(dlt)
            ny, nz = sgn * s_, cos_d
            pen_rate = -(vy * ny + vz * nz) + surface_rate   # approach speed along the normal
            normal += normal_damping * 1.5 * normal / pen * pen_rate
            if normal <= 0.0:
                continue
            scale = normal ** (1.0 / 3.0)
            a = _lerp(a1_tab[:, side, slot], i0, wt) * scale
            b = _lerp(b1_tab[:, side, slot], i0, wt) * scale
            # contact frame (x, t, n) right-handed, n into the wheel, leaning towards the track centre
            ty, tz = cos_d, -sgn * s_
            xi = vx / speed
            eta = (vy * ty + vz * tz) / speed
            phi = (omega[k, 1] * ny + omega[k, 2] * nz) / speed
            cij = kalker_cij(a / b, nu, _COEFFICIENTS)
            l1 = 8.0 * a / (3.0 * cij[0] * shear_modulus)
            l2 = 8.0 * a / (3.0 * cij[1] * shear_modulus)
            l3 = math.pi * a * math.sqrt(a / b) / (4.0 * cij[2] * shear_modulus)
            fx, fy, mz, nsl = fastsim_kernel(a, b, xi, eta, phi, l1, l2, l3, friction, normal, grid, grid,
                                              False, False, dummy, dummy, dummy, dummy, dummy)
            f0 = fx
            f1 = fy * ty + normal * ny
            f2 = fy * tz + normal * nz
            out_force[k, 0] += f0
            out_force[k, 1] += f1
            out_force[k, 2] += f2
            out_torque[k, 0] += ry * f2 - rz * f1
            out_torque[k, 1] += rz * f0 - rx * f2 + mz * ny   # FASTSIM's spin moment about the normal
            out_torque[k, 2] += rx * f1 - ry * f0 + mz * nz
            rec = out_contact[k, slot]
            rec[_N], rec[_XI], rec[_ETA], rec[_PHI] = normal, xi, eta, phi
            rec[_A], rec[_B], rec[_FX], rec[_FY] = a, b, fx, fy
            rec[_CY], rec[_ANGLE], rec[_RADIUS], rec[_PEN] = -yc, dlt, rc, pen
            rec[_CX], rec[_U], rec[_S] = xc, uc, _lerp(wheel_lat_tab[:, side, slot], i0, wt)
    return n


_COEFFICIENTS = COEFFICIENT_TABLE


@njit(cache=True)
def _track_lerp(table, start, step, s):
    f = min(max((s - start) / step, 0.0), table.size - 1.000001)
    i = int(f)
    return table[i] + (f - i) * (table[i + 1] - table[i])


@njit(cache=True)
def _to_track_axes(pos, vel, omega, axle, arc, start, step, tx, ty, heading, cant, frames):
    """Follow each wheelset's arc length on the track centre line (Newton steps on (c - P(s)) . T(s) = 0 from
    the previous value, c the mean of its two wheel markers), fill ``frames`` (n_wheelsets, 3, 3; columns: track
    forward, left, up in ground axes) and turn the wheel states (n_wheels = 2 n_wheelsets, 3) into track axes
    in place (positions relative to the track centre point)."""
    for w in range(arc.size):
        cx = 0.5 * (pos[2 * w, 0] + pos[2 * w + 1, 0])
        cy = 0.5 * (pos[2 * w, 1] + pos[2 * w + 1, 1])
        s = arc[w]
        for _ in range(3):
            th = _track_lerp(heading, start, step, s)
            s += (cx - _track_lerp(tx, start, step, s)) * math.cos(th) + (cy - _track_lerp(ty, start, step, s)) * math.sin(th)
        arc[w] = s
        x0, y0 = _track_lerp(tx, start, step, s), _track_lerp(ty, start, step, s)
        th, ca = _track_lerp(heading, start, step, s), _track_lerp(cant, start, step, s)
        c, sn, cc, sc = math.cos(th), math.sin(th), math.cos(ca), math.sin(ca)
        f = frames[w]
        f[0, 0], f[1, 0], f[2, 0] = c, sn, 0.0
        f[0, 1], f[1, 1], f[2, 1] = -cc * sn, cc * c, sc
        f[0, 2], f[1, 2], f[2, 2] = sc * sn, -sc * c, cc
        for k in (2 * w, 2 * w + 1):
            pos[k, 0] -= x0
            pos[k, 1] -= y0
            for arr in (pos, vel, omega, axle):
                g0, g1, g2 = arr[k, 0], arr[k, 1], arr[k, 2]
                for i in range(3):
                    arr[k, i] = f[0, i] * g0 + f[1, i] * g1 + f[2, i] * g2


@njit(cache=True)
def _to_ground_axes(frames, force, torque, force_track):
    """Rotate per-wheel forces and torques from track to ground axes in place; keep the track-axes forces."""
    for k in range(force.shape[0]):
        f = frames[k // 2]
        for i in range(3):
            force_track[k, i] = force[k, i]
        for arr in (force, torque):
            v0, v1, v2 = arr[k, 0], arr[k, 1], arr[k, 2]
            for i in range(3):
                arr[k, i] = f[i, 0] * v0 + f[i, 1] * v1 + f[i, 2] * v2


class WheelRailElement:
    """Applies wheel-rail contact forces to the wheel markers of Exudyn wheelsets (rigid or flexible).

    One compiled call per evaluation computes all wheels; the results are cached per time and state, so the
    force and torque load user functions of every wheel share it.
    """

    def __init__(self, mbs, wheelsets, table, speed: float, friction: float,
                 shear_modulus: float = STEEL_SHEAR_MODULUS, poisson_ratio: float = STEEL_POISSON_RATIO,
                 normal_damping: float = 2e-4,
                 grid: int = 10, track_parameters=None, layout=None, max_lift_time: float = 0.05):
        import exudyn as exu
        import exudyn.itemInterface as eii

        if not (speed > 0 and friction >= 0):
            raise InputError("speed must be positive and friction >= 0")
        tables = [table] * len(wheelsets) if isinstance(table, ContactTable) else list(table)
        if len(tables) != len(wheelsets):
            raise InputError(f"{len(tables)} contact tables for {len(wheelsets)} wheelsets")
        distinct = []
        for t in tables:
            if not any(t is d for d in distinct):
                distinct.append(t)
        shifts = tables[0].lateral_shift
        if shifts.size < 3 or np.ptp(np.diff(shifts)) > 1e-9 * (shifts[1] - shifts[0]) + 1e-15:
            raise InputError("the contact table needs uniformly spaced lateral shifts")
        self.exu = exu
        self.mbs = mbs
        self.arrays = table_arrays(distinct, shear_modulus, poisson_ratio)
        per_wheelset = [next(i for i, d in enumerate(distinct) if d is t) for t in tables]
        self.speed, self.friction = float(speed), float(friction)
        self.material = (float(shear_modulus), float(poisson_ratio))
        self.normal_damping = float(normal_damping)
        self.grid = int(grid)
        self.markers = [m for ws in wheelsets for m in ws.wheel_markers]
        self.sides = np.array([side for ws in wheelsets for side in range(len(ws.wheel_markers))], dtype=np.int64)
        self.table_of = np.array([per_wheelset[w] for w, ws in enumerate(wheelsets) for _ in ws.wheel_markers],
                                 dtype=np.int64)
        self.offsets = None
        n = len(self.markers)
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.contact = np.zeros((n, 2, len(CONTACT_FIELDS)))
        self._key = None
        self.evaluations = 0           # distinct states evaluated (one per Runge-Kutta stage)
        self.evaluation_time = 0.0     # s spent in them (marker reads, transforms, contact kernel)
        self.failure = None
        self.set_rail_surface(0.0, 1.0, 0.0, 1.0, None)
        self.max_lift_time = float(max_lift_time)   # s without any contact force on a wheel before giving up
        self._lift_since = np.full(n, np.nan)
        self.layout = layout                      # corrsim.track.TrackLayout-like: position, heading, cant
        self.arc = np.zeros(len(wheelsets))       # arc length of each wheelset on the track centre line
        self._arc_ready = False
        self.frames = np.zeros((len(wheelsets), 3, 3))   # columns: track axes in ground coordinates
        self.force_track = np.zeros((n, 3))
        self.rail = np.zeros((n, 2))
        self.rail_rate = np.zeros((n, 2))
        self.tracks = []
        self._track_index = None
        if track_parameters is not None:
            from .track_exudyn import RAIL_DOFS, add_moving_track

            self._rail_dofs = RAIL_DOFS
            for w in range(len(wheelsets)):
                self.tracks.append(add_moving_track(mbs, track_parameters, self._reaction(w)))
        for k, marker in enumerate(self.markers):
            mbs.AddLoad(eii.LoadForceVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0],
                                            loadVectorUserFunction=self._force_uf(k)))
            mbs.AddLoad(eii.LoadTorqueVector(markerNumber=marker, loadVector=[0.0, 0.0, 0.0],
                                             loadVectorUserFunction=self._torque_uf(k)))

    def set_rail_surface(self, x0: float, dx: float, y0: float, dy: float, dz) -> None:
        """Rail surface seen by the wheels: ``dz`` (2 sides [left, right], nx, ny) height above the design
        profile (m, irregularity minus wear) at track arc length x0 + i dx and rail profile coordinate
        y0 + j dy (m); outside the grid the rail is the design profile. ``None`` for ``dz`` removes it."""
        if dz is None:
            self._surface = (np.zeros(2), np.ones(2), np.zeros((2, 0, 0)))
            return
        dz = np.ascontiguousarray(dz, dtype=float)
        if dz.ndim != 3 or dz.shape[0] != 2 or dz.shape[1] < 2 or dz.shape[2] < 2:
            raise InputError(f"rail surface must have shape (2, nx >= 2, ny >= 2), got {dz.shape}")
        if not (dx > 0 and dy > 0 and np.all(np.isfinite(dz))):
            raise InputError("rail surface needs positive spacings and finite heights")
        self._surface = (np.array([x0, y0], dtype=float), np.array([dx, dy], dtype=float), dz)
        self._key = None

    def start_on_track(self, arc) -> None:
        """Set each wheelset's arc length (m) on the track centre line (the Newton search of the track frame
        starts from it) and forget the cached evaluation: for a new start or a restored state."""
        self.arc[:] = np.asarray(arc, dtype=float)
        self._arc_ready = True
        self._key = None

    def invalidate(self) -> None:
        """Forget the cached evaluation, so the next one recomputes the forces (after a state was set)."""
        self._key = None

    def _fail(self, message: str):
        # Exudyn reports an exception in a user function as its own error: keep the cause for the caller
        self.failure = message
        raise InputError(message)

    def _where(self, wheel: int) -> str:
        return f", track position {self.arc[wheel // 2]:.3f} m" if self.layout is not None else ""

    def _force_uf(self, k):
        def uf(mbs, t, load):
            self.evaluate(t)
            return list(self.force[k])
        return uf

    def _torque_uf(self, k):
        def uf(mbs, t, load):
            self.evaluate(t)
            return list(self.torque[k])
        return uf

    def _reaction(self, w):
        """Generalized contact forces on the moving track of wheelset w: minus the wheel forces, on its rails."""
        def reaction(t, q, q_t):
            self.evaluate(t)
            out = np.zeros(7)
            for side in range(2):
                k = 2 * w + side
                vert, lat = self._rail_dofs[side]
                out[vert] -= self.force_track[k, 2]
                out[lat] -= self.force_track[k, 1]
            return out
        return reaction

    def _states(self):
        exu = self.exu
        ovt = exu.OutputVariableType
        n = len(self.markers)
        pos = np.empty((n, 3))
        vel = np.empty((n, 3))
        om = np.empty((n, 3))
        axle = np.empty((n, 3))
        for k, m in enumerate(self.markers):
            pos[k] = self.mbs.GetMarkerOutput(m, ovt.Position)
            vel[k] = self.mbs.GetMarkerOutput(m, ovt.Velocity)
            om[k] = self.mbs.GetMarkerOutput(m, ovt.AngularVelocity)
            axle[k] = np.asarray(self.mbs.GetMarkerOutput(m, ovt.RotationMatrix)).reshape(3, 3)[:, 1]
        return pos, vel, om, axle

    def _layout_table(self, s_min: float = -100.0, s_max: float = 2000.0, step: float = 0.02):
        """Dense table of the track centre line (x, y, heading, cant angle) for fast look-ups; linear
        interpolation errs by step^2 / (8 R) (0.4 um at R = 120 m)."""
        layout = self.layout
        s = s_min + step * np.arange(int(round((s_max - s_min) / step)) + 1)
        x, y = layout.position(s)
        cant = layout.cant_angle(s) * (-1.0 if layout.left else 1.0)   # raise the outer rail
        self._track_table = (s_min, step, x, y, layout.heading(s), cant)

    def evaluate(self, t):
        """Compute (or reuse) the forces for the current state at time t."""
        # the whole system's coordinates are the cheap key (0.5 us each; 32 marker reads cost 20-150 us): within a
        # Runge-Kutta stage every load and track function sees the same state
        data = self.mbs.systemData
        # the forces depend on the state only (t enters the lift-off watch and messages), so the key is the state:
        # the recorder's evaluation of the accepted state before a step then serves that step's first stage
        key = (np.asarray(data.GetODE2Coordinates()).tobytes(), np.asarray(data.GetODE2Coordinates_t()).tobytes())
        if key == self._key:
            return
        started = _clock()
        self.evaluations += 1
        if self._track_index is None:
            self._track_index = [self.mbs.GetNodeODE2Index(track.node) for track in self.tracks]
        pos, vel, om, axle = self._states()
        q, q_t = np.frombuffer(key[0]), np.frombuffer(key[1])
        for w, first in enumerate(self._track_index):
            for side in range(2):
                vert, lat = self._rail_dofs[side]
                self.rail[2 * w + side] = (q[first + lat], q[first + vert])
                self.rail_rate[2 * w + side] = (q_t[first + lat], q_t[first + vert])
        if self.layout is not None:
            if not hasattr(self, "_track_table"):
                self._layout_table()
            if not self._arc_ready:
                self.arc = 0.5 * (pos[0::2, 0] + pos[1::2, 0])     # the track starts along the ground x axis
                self._arc_ready = True
            _to_track_axes(pos, vel, om, axle, self.arc, *self._track_table, self.frames)
        self.wheel_position, self.wheel_axle = pos, axle    # track axes, for the recorder
        if self.offsets is None:
            # marker offsets along the axle from the wheelset centre: half the distance between the two wheel
            # markers of a wheelset in the reference configuration, + for the left wheel
            ref = np.array([self.mbs.GetMarkerOutput(m, self.exu.OutputVariableType.Position,
                                                     configuration=self.exu.ConfigurationType.Reference)
                            for m in self.markers])
            half = 0.5 * np.linalg.norm(ref[0::2] - ref[1::2], axis=1)
            self.offsets = np.column_stack([half, -half]).ravel()
        a = self.arrays
        wheel_arc = np.repeat(self.arc, 2) if self.layout is not None else np.zeros(len(self.markers))
        status = contact_forces(pos, vel, om, axle, self.offsets, self.sides, self.rail, self.rail_rate,
                                self.speed, self.table_of, a.shift, a.vertical,
                                a.roll, a.gap, a.track_lateral, a.rolling_radius, a.contact_angle, a.a1, a.b1,
                                a.delta1, self.friction, self.material[0], self.material[1],
                                self.normal_damping, self.grid, self.force, self.torque, self.contact,
                                wheel_arc, a.rail_lateral, a.wheel_lateral, *self._surface)
        if status < 0:
            k = -status - 1
            self._fail(f"wheel {k} (wheelset {k // 2 + 1}) left the contact table at t = {t:.4f} s"
                             f"{self._where(k)} (lateral shift beyond +/- {a.shift[-1] * 1e3:.1f} mm or a "
                             "non-finite state): derailment or solver divergence")
        lifted = self.contact[:, :, 0].sum(axis=1) <= 0.0
        self._lift_since[~lifted] = np.nan
        self._lift_since[lifted & np.isnan(self._lift_since)] = t
        lost = np.flatnonzero(t - self._lift_since > self.max_lift_time)
        if lost.size:
            k = int(lost[0])
            self._fail(f"wheel {k} (wheelset {k // 2 + 1}) lost rail contact for more than "
                             f"{self.max_lift_time:g} s at t = {t:.4f} s{self._where(k)}: derailment or solver "
                             "divergence")
        if self.layout is not None:
            # forces and torques back to ground axes (the rail reactions stay in track axes: the moving track
            # coordinates are track-fixed)
            _to_ground_axes(self.frames, self.force, self.torque, self.force_track)
        else:
            self.force_track[:] = self.force
        self._key = key
        self.evaluation_time += _clock() - started
