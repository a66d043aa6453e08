"""Wheel-rail force element for Exudyn: multi-point contact search, Hertz normal forces, FASTSIM creep forces.

For every wheel the element reads its state (position, velocity, angular velocity, axle direction) and, in one
compiled call for all wheels, finds every contact patch the wheel has on its rail at its actual pose (lateral
shift, height, roll and yaw relative to the rail under it) with :func:`contact.search.wheel_patches`: the local
minima of the gap between the wheel and rail profiles (tread, gauge corner or flange root, flange; up to
``MAX_PATCHES``), each on both profiles, with its own gap, contact angle, rolling radius, curvatures and
longitudinal position (the contact point's lead under yaw). No force is ever applied at an interpolated point.
Each patch is loaded by its own penetration (a shallower patch whose hump to a deeper one penetrates too, so
that both are one connected contact region, counts only its depth below the hump: a patch appears and vanishes
at zero force):

* normal force from Hertz: penetration along the contact normal delta = (-gap + dz) cos(contact angle), dz the
  rail surface's height above the design profile there; N = (delta / delta_1)^(3/2) with delta_1 the Hertz
  approach at 1 N of the patch's curvatures (semi-axes scale as N^(1/3)); a normal damping c = normal_damping *
  dN/d(delta) (default 2e-4 s, about 13 % of critical for a wheel bouncing at 200 Hz) keeps the contact from
  ringing;
* tangential forces from FASTSIM with the creepages of the patch's contact point in the contact frame
  (x forward, t lateral in the contact plane, n normal into the wheel): xi = v.x / V, eta = v.t / V,
  phi = omega.n / V, with v the wheel material velocity at the contact point relative to the rail and V the
  reference speed.

Frames: the track frame of each wheelset (x forward along the track, y left, z up, origin on the centre line at
top-of-rail height); the moving track model's rail displacements are subtracted from the wheel's pose, and the
forces act on the wheel markers at the contact points (lever arms from the marker, including the lead).
The loads are evaluated at every evaluation of the integrator (each Runge-Kutta stage, each Verlet step) and
reach Exudyn as generalized forces through one force user function over the wheelsets' and the moving tracks'
nodes (:meth:`WheelRailElement._load_object`). The wheel states are computed from the bodies' coordinates (:mod:`models.modal_wheels`, the kinematics of Exudyn's ring
markers), so the contact sees a flexible (FFRF) wheel's own motion including the deformation modes; the rigid
wheelsets' states come from their nodes by the same kinematics without modes (other wheel markers: Exudyn's
marker outputs and force and torque loads). Integrate with an explicit method (velocity Verlet or RK44; the
study's step, 4e-5 or 6e-5 s at 30 km/h, is bound by the stability of the rail head's creep-damped lateral motion,
:class:`corrsim.study.schema.DynamicsConfig`).
Verified against Klingel's kinematic oscillation of a free conical wheelset and against
:class:`contact.geometry.ContactGeometry` at rigid-contact poses (tests/test_wheel_rail.py).

Why one module of some 870 lines: it is a compiled kernel. The element's numba kernels (wheel states, contact
search of all wheels, Hertz and FASTSIM loads, generalized forces) call one another and compile as one unit,
and numba keys their on-disk cache on this file alone (:func:`_drop_stale_kernel_cache` watches the files they
compile in): kernels spread over several files could keep a stale cache of one part after another changed.
"""

from __future__ import annotations

import math
from time import perf_counter as _clock

import numpy as np
from numba import njit

from contact.creep import COEFFICIENT_TABLE, kalker_cij
from contact.errors import InputError
from contact.fastsim import fastsim_kernel
from contact.friction import friction_problem
from contact.geometry import ContactGeometry, TrackSetup
from contact.hertz import STEEL_POISSON_RATIO, STEEL_SHEAR_MODULUS
from contact.search import (HERTZ_TABLE, MAX_PATCHES, P_A, P_ANGLE, P_B, P_RADIUS, P_S, P_U, P_X,
                            P_PEN, P_Y, P_Z, PATCH_FIELDS, SearchTables, hertz_unit, wheel_patches)

from .errors import DynamicsError
from .modal_wheels import ModalWheel, modal_wheel_forces, modal_wheel_states

# the node type whose coordinates give the wheel states directly (velocity coordinates = local angular velocity;
# models.modal_wheels): the flexible bodies' reference frames and the rigid wheelsets' nodes
_LIE_GROUP_NODE = "RigidBodyRotVecLG"


def _drop_stale_kernel_cache() -> None:
    """numba's on-disk cache of this module's kernels is keyed on this file alone, but the kernels compile in
    the contact search, FASTSIM and the creep coefficients of :mod:`contact` and the wheel kinematics of
    :mod:`models.modal_wheels`: when one of those files changed
    since the cache was written, remove this module's cache files so the kernel is compiled afresh."""
    import hashlib
    from pathlib import Path

    import contact.search

    here = Path(__file__)
    digest = hashlib.sha256()
    # the folder of a module actually imported (a stale numba cache folder of an earlier installation can make
    # the package itself a namespace package without __file__)
    sources = Path(contact.search.__file__).parent
    for path in [sources / name for name in ("search.py", "fastsim.py", "creep.py")] + [here.parent / "modal_wheels.py"]:
        try:
            digest.update(path.read_bytes())
        except OSError:
            return
    cache = here.parent / "__pycache__"
    stamp = cache / f"{here.stem}.contact-sources"
    try:
        if stamp.is_file() and stamp.read_text() == digest.hexdigest():
            return
        for old in cache.glob(f"{here.stem}.*.nb[ic]"):
            old.unlink(missing_ok=True)
        cache.mkdir(exist_ok=True)
        stamp.write_text(digest.hexdigest())
    except OSError:
        pass            # a read-only installation: its cache was written with its own sources


_drop_stale_kernel_cache()

# curvatures below this (1/m) are treated as this value: conformal flange-root contacts are outside Hertz
_MIN_CURVATURE = 0.5
# the coarse pass of the contact search every this many wheel samples (1 mm at 0.05 mm), and the distance (m,
# in the wheel profile coordinate) below which two gap minima are one patch
_SEARCH_STRIDE = 20
_PATCH_PROMINENCE = 1.0e-7     # m, as ContactGeometry's candidate search
_MAX_YAW = 0.1                 # rad: the equivalent-profile treatment of yaw holds for small angles only
_MAX_GAP = 1.0e-2      # m: minima with a larger gap are not candidates
_MAX_SHIFT = 0.04      # m: a wheelset this far off the track centre has derailed

# what the element records per wheel and contact patch (``WheelRailElement.contact[..., k]``), SI units: normal
# force (N), creepages xi, eta (-) and spin phi (1/m), Hertz semi-axes (m), FASTSIM forces fx, fy (N, contact
# frame), contact point's lateral position on the track (m, + left), contact angle (rad), rolling radius (m),
# penetration (m), the contact point's track arc length (m), its rail profile coordinate u and wheel profile
# coordinate S (m)
CONTACT_FIELDS = ("normal_force", "xi", "eta", "phi", "semi_axis_a", "semi_axis_b", "fx", "fy", "contact_y",
                  "contact_angle", "rolling_radius", "penetration", "contact_x", "rail_u", "wheel_s")
# their positions, compile-time constants of the kernel
_N, _XI, _ETA, _PHI, _A, _B, _FX, _FY, _CY, _ANGLE, _RADIUS, _PEN, _CX, _U, _S = range(len(CONTACT_FIELDS))


def search_arrays(setups):
    """Stacked search tables for the kernel from one :class:`contact.geometry.TrackSetup` per wheelset (or one
    for all): ``wheel_of`` (per wheelset, index of its wheel's table), wheel tables (n_wheels, n_s, 3) with
    (s0, ds, n, taping_y) per wheel, rail tables (2 sides, n_y, 4) with (y0, dy, n) per side."""
    setups = list(setups)
    distinct = []
    for st in setups:
        if not any(st is d for d in distinct):
            distinct.append(st)
    wheel_of = np.array([next(i for i, d in enumerate(distinct) if d is st) for st in setups], dtype=np.int64)
    tabs = [SearchTables.of(st, "right") for st in distinct]
    rails = [SearchTables.of(distinct[0], side) for side in ("left", "right")]
    for st in distinct[1:]:
        if st.side("left") != distinct[0].side("left") or st.side("right") != distinct[0].side("right") \
                or (st.gauge, st.flange_back) != (distinct[0].gauge, distinct[0].flange_back):
            raise InputError("the wheelsets of one vehicle must run on the same rails and gauge")
    ns = max(t.wheel.shape[0] for t in tabs)
    wheels = np.full((len(tabs), ns, 3), np.nan)
    wheel_meta = np.zeros((len(tabs), 4))
    for i, t in enumerate(tabs):
        wheels[i, :t.wheel.shape[0]] = t.wheel
        wheel_meta[i] = (t.s0, t.ds, t.wheel.shape[0], t.taping_y)
    ny = max(t.rail.shape[0] for t in rails)
    rail = np.full((2, ny, 4), np.nan)
    rail_meta = np.zeros((2, 3))
    for j, t in enumerate(rails):
        rail[j, :t.rail.shape[0]] = t.rail
        rail_meta[j] = (t.y0, t.dy, t.rail.shape[0])
    return wheel_of, wheels, wheel_meta, rail, rail_meta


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
def contact_forces(pos, vel, omega, axle, offset, side_of, rail, rail_rate, rail_axis, speed, wheel_of, wheels,
                   wheel_meta, rails, rail_meta, friction, shear_modulus, nu, normal_damping, grid, out_force,
                   out_torque, out_rail_moment, out_contact, wheel_arc, surface_origin, surface_step, surface_dz,
                   hertz_table, patches):
    """Contact forces on n wheels in one call.

    Per wheel k (arrays (n, 3), track axes, x forward, y left, z up, positions relative to the track centre
    point): ``pos``, ``vel``, ``omega`` of the wheel marker (the wheel's centre on the axle), ``axle`` the unit
    axle direction (towards the left wheel); ``offset[k]`` the marker's position along the axle from the
    wheelset centre (m, + left), ``side_of[k]`` 0 for a left, 1 for a right wheel and ``wheel_of[k]`` the index
    of its wheel's search table (:func:`search_arrays`); ``rail`` / ``rail_rate`` (n, 3): displacement and
    velocity (lateral along y, vertical) of the centroid of the rail under wheel k and its roll (rad, + lifts
    the +y side) and roll rate (zeros for rigid rails); ``rail_axis`` (2 sides, 2): each rail's centroid at rest
    (m, outwards from the track centre, up from the top of rail). The wheel's pose and motion are taken relative
    to the displaced, rolled rail (a rigid-body change of frame: the contact search sees the design rail), and
    the forces turned back into track axes. Results: ``out_force`` / ``out_torque`` (n, 3) on the wheel about its
    marker; ``out_rail_moment`` (n,) the roll moment (N m, about the track's forward axis through the rail's
    centroid) of the contact forces on the rail under wheel k; ``out_contact`` (n, MAX_PATCHES,
    len(CONTACT_FIELDS)): the fields named in :data:`CONTACT_FIELDS` of each loaded patch (zeros elsewhere),
    patches ordered from the tread to the flange. ``patches`` (MAX_PATCHES, len(PATCH_FIELDS)) is work space.
    Returns -1 - k if wheel k is beyond +/- _MAX_SHIFT off the track centre (derailed), yawed beyond
    _MAX_YAW or its state is not finite, else n.

    Rail surface: ``surface_dz`` (2 sides, nx, ny) is the height of the rail surface above its design profile
    (m, irregularity minus wear) on a grid with origin ``surface_origin`` = (x0, y0) and spacing ``surface_step``
    = (dx, dy), x the track arc length (m) and y the rail profile's lateral coordinate (m); ``wheel_arc[k]`` is
    the arc length of wheel k's track frame. At each contact point the rail is raised by dz (bilinear), which
    adds dz cos(delta) to the penetration and speed * d(dz)/dx cos(delta) to its rate; the profile's shape
    stays the design one (the thesis' Simpack model, too, takes one profile per wheel position). An empty grid
    (nx < 2) means a smooth design rail.
    """
    n = pos.shape[0]
    dummy = np.zeros((1, 1))
    estar = shear_modulus / (1.0 - nu)
    for k in range(n):
        for c in range(3):
            out_force[k, c] = 0.0
            out_torque[k, c] = 0.0
        out_rail_moment[k] = 0.0
        for slot in range(out_contact.shape[1]):
            for q in range(out_contact.shape[2]):
                out_contact[k, slot, q] = 0.0
        side = side_of[k]
        sgn = 1.0 if side == 1 else -1.0                     # + for the right wheel
        # the wheel in the frame of the displaced, rolled rail (R(-theta) about the rail's centroid; the rail's
        # material velocity and roll rate taken off), so that below the rail is the design one at rest
        ay, az = -sgn * rail_axis[side, 0], rail_axis[side, 1]
        ct, st = math.cos(rail[k, 2]), math.sin(rail[k, 2])
        dy, dz_ = pos[k, 1] - ay - rail[k, 0], pos[k, 2] - az - rail[k, 1]
        px, py, pz = pos[k, 0], ay + ct * dy + st * dz_, az - st * dy + ct * dz_
        wy = vel[k, 1] - rail_rate[k, 0] + rail_rate[k, 2] * dz_
        wz = vel[k, 2] - rail_rate[k, 1] - rail_rate[k, 2] * dy
        qx, qy, qz = vel[k, 0], ct * wy + st * wz, -st * wy + ct * wz
        ox = omega[k, 0] - rail_rate[k, 2]
        oy, oz = ct * omega[k, 1] + st * omega[k, 2], -st * omega[k, 1] + ct * omega[k, 2]
        ex, ey, ez = axle[k, 0], ct * axle[k, 1] + st * axle[k, 2], -st * axle[k, 1] + ct * axle[k, 2]
        # the wheelset centre this wheel implies, relative to the rail under it, and its pose
        cx = px - offset[k] * ex
        cy = py - offset[k] * ey
        cz = pz - offset[k] * ez
        if not (math.isfinite(cx) and math.isfinite(cy) and math.isfinite(cz) and math.isfinite(ex)):
            return -1 - k
        shift = -cy                                          # + to the right
        if abs(shift) > _MAX_SHIFT or abs(ex) > math.sin(_MAX_YAW):
            return -1 - k
        roll = -math.asin(max(-1.0, min(1.0, ez)))           # + raises the right wheel
        yaw = math.atan2(-ex, ey)                            # + moves the right wheel forward
        if side == 1:
            shift_l, roll_l, yaw_l = shift, roll, -yaw
        else:
            shift_l, roll_l, yaw_l = -shift, -roll, yaw
        w = wheel_of[k]
        nw = int(wheel_meta[w, 2])
        nr = int(rail_meta[side, 2])
        n_p = wheel_patches(wheels[w, :nw], wheel_meta[w, 0], wheel_meta[w, 1], wheel_meta[w, 3],
                            rails[side, :nr], rail_meta[side, 0], rail_meta[side, 1], shift_l, cz, roll_l, yaw_l,
                            _SEARCH_STRIDE, _PATCH_PROMINENCE, _MAX_GAP, patches)
        for slot in range(n_p):          # none: the wheel is more than _MAX_GAP above its rail (lift-off watch)
            pt = patches[slot]
            dlt = pt[P_ANGLE]
            cos_d, s_ = math.cos(dlt), math.sin(dlt)
            lateral = -sgn * pt[P_Y]                         # contact point, track lateral + left
            xc = wheel_arc[k] + cx + pt[P_X]
            uc = pt[P_U]
            # the patch's share of the vertical penetration (contact.search: shared within a connected region)
            pen = pt[P_PEN] * cos_d
            surface_rate = 0.0
            if surface_dz.shape[1] > 1:
                dz, dzdx = _surface_height(surface_dz[side], surface_origin, surface_step, xc, uc)
                pen += dz * cos_d
                surface_rate = speed * dzdx * cos_d
            if not (pen > 0.0):
                continue
            A = max(pt[P_A], _MIN_CURVATURE)
            B = max(pt[P_B], _MIN_CURVATURE)
            a1, b1, d1 = hertz_unit(A, B, estar, hertz_table)
            normal = (pen / d1) ** 1.5
            # contact point relative to the wheel marker (rail frame)
            rx = cx + pt[P_X] - px
            ry = lateral - py
            rz = pt[P_Z] - pz
            # wheel material velocity at the contact point relative to the rail
            vx = qx + oy * rz - oz * ry
            vy = qy + oz * rx - ox * rz
            vz = qz + ox * ry - oy * rx
            ny, nz = sgn * s_, cos_d
            pen_rate = -(vy * ny + vz * nz) + surface_rate   # approach speed along the normal
            normal += normal_damping * 1.5 * normal / pen * pen_rate
            if normal <= 0.0:
                continue
            scale = normal ** (1.0 / 3.0)
            a = a1 * scale
            b = b1 * scale
            # contact frame (x, t, n) right-handed, n into the wheel, leaning towards the track centre
            ty, tz = cos_d, -sgn * s_
            xi = vx / speed
            eta = (vy * ty + vz * tz) / speed
            phi = (oy * ny + oz * nz) / speed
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
            # the reaction's roll moment about the rail's centroid (the same in the rail and the track frame)
            out_rail_moment[k] -= (lateral - ay) * f2 - (pt[P_Z] - az) * f1
            rec = out_contact[k, slot]
            rec[_N], rec[_XI], rec[_ETA], rec[_PHI] = normal, xi, eta, phi
            rec[_A], rec[_B], rec[_FX], rec[_FY] = a, b, fx, fy
            rec[_CY], rec[_ANGLE], rec[_RADIUS], rec[_PEN] = lateral, dlt, pt[P_RADIUS], pen
            rec[_CX], rec[_U], rec[_S] = xc, uc, pt[P_S]
        for arr in (out_force, out_torque):                  # back from the rail frame: R(+theta)
            g1, g2 = arr[k, 1], arr[k, 2]
            arr[k, 1], arr[k, 2] = ct * g1 - st * g2, st * g1 + ct * g2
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


@njit(cache=True)
def _rails_of_state(q, q_t, firsts, dofs, rail, rail_rate):
    """Rail displacement (m, rad) and rate (m/s, rad/s), (lateral, vertical, roll), under each wheel from the
    moving tracks' coordinates: track w's coordinates start at ``firsts[w]`` of ``q``; ``dofs[side]`` =
    (vertical, lateral, roll) index there."""
    for w in range(firsts.size):
        for side in range(2):
            k = 2 * w + side
            vert, lat, roll = firsts[w] + dofs[side, 0], firsts[w] + dofs[side, 1], firsts[w] + dofs[side, 2]
            rail[k, 0], rail[k, 1], rail[k, 2] = q[lat], q[vert], q[roll]
            rail_rate[k, 0], rail_rate[k, 1], rail_rate[k, 2] = q_t[lat], q_t[vert], q_t[roll]


@njit(cache=True)
def _track_loads(loads, firsts, dofs, force_track, rail_moment):
    """Minus the wheel forces (N, track axes) and the contact's roll moment on each rail (N m) on the rails'
    coordinates of the moving tracks in ``loads``: track w's coordinates start at ``firsts[w]``."""
    for w in range(firsts.size):
        for side in range(2):
            k = 2 * w + side
            loads[firsts[w] + dofs[side, 0]] = -force_track[k, 2]
            loads[firsts[w] + dofs[side, 1]] = -force_track[k, 1]
            loads[firsts[w] + dofs[side, 2]] = rail_moment[k]


@njit(cache=True)
def _lift_watch(contact, lift_since, t, max_lift_time):
    """Keep in ``lift_since`` when each wheel lost all contact force (NaN while loaded); return the first wheel
    unloaded for longer than ``max_lift_time`` (s) at time ``t``, or -1."""
    lost = -1
    for k in range(contact.shape[0]):
        total = 0.0
        for m in range(contact.shape[1]):
            total += contact[k, m, 0]
        if not total <= 0.0:               # loaded (or a non-finite force, which the kernel reports)
            lift_since[k] = np.nan
            continue
        if np.isnan(lift_since[k]):
            lift_since[k] = t
        if lost < 0 and t - lift_since[k] > max_lift_time:
            lost = k
    return lost


@njit(cache=True)
def evaluate_kernel(q, q_t, m_frame, m_modal, m_n_modes, m_reference, m_rows, m_centre, m_phi, m_psi, m_body_of,
                    m_out, r_frame, r_reference, r_rows, r_centre, r_none, r_body_of, r_out, track_first, rail_dofs,
                    rail, rail_rate, on_layout, arc, t_start, t_step, tx, ty, heading, cant, frames, pos, vel, om,
                    axle, wheel_arc, offsets, sides, rail_axis, speed, wheel_of, wheels, wheel_meta, rails, rail_meta,
                    friction, shear_modulus, nu, normal_damping, grid, force, torque, rail_moment, contact,
                    surface_origin, surface_step, surface_dz, hertz_table, patches, force_track, loads, load_first,
                    lift_since, t, max_lift_time):
    """One evaluation of :class:`WheelRailElement` in one compiled call (each of its parts was a call of its own
    from Python, about a third of an evaluation): the compiled wheels' states from the system coordinates ``q``,
    ``q_t`` (:func:`models.modal_wheels.modal_wheel_states`, flexible ``m_*`` and rigid ``r_*`` groups; rows of
    other wheels in ``pos`` ... ``axle`` are given), the rails under them (:func:`_rails_of_state`), the track axes
    (``on_layout``: :func:`_to_track_axes`, each wheel's arc length into ``wheel_arc``), :func:`contact_forces`,
    the lift-off watch, the forces back in ground axes and as generalized forces on the wheelsets
    (:func:`models.modal_wheels.modal_wheel_forces`) and on the tracks (:func:`_track_loads`). Returns
    (the contact kernel's status, the lift-off watch's wheel or -1)."""
    if m_rows.size:
        modal_wheel_states(q, q_t, m_frame, m_modal, m_n_modes, m_reference, m_rows, m_centre, m_phi, m_psi, pos,
                           vel, om, axle)
    if r_rows.size:
        modal_wheel_states(q, q_t, r_frame, r_frame, 0, r_reference, r_rows, r_centre, r_none, r_none, pos, vel,
                           om, axle)
    if track_first.size:
        _rails_of_state(q, q_t, track_first, rail_dofs, rail, rail_rate)
    if on_layout:
        _to_track_axes(pos, vel, om, axle, arc, t_start, t_step, tx, ty, heading, cant, frames)
        for w in range(arc.size):
            wheel_arc[2 * w] = arc[w]
            wheel_arc[2 * w + 1] = arc[w]
    status = contact_forces(pos, vel, om, axle, offsets, sides, rail, rail_rate, rail_axis, speed, wheel_of, wheels,
                            wheel_meta, rails, rail_meta, friction, shear_modulus, nu, normal_damping, grid, force,
                            torque, rail_moment, contact, wheel_arc, surface_origin, surface_step, surface_dz,
                            hertz_table, patches)
    if status < 0:
        return status, -1
    lifted = _lift_watch(contact, lift_since, t, max_lift_time)
    if on_layout:
        _to_ground_axes(frames, force, torque, force_track)
    else:
        force_track[:, :] = force
    if m_rows.size:
        modal_wheel_forces(q, m_frame, m_modal, m_n_modes, m_reference, m_rows, m_centre, m_phi, m_psi, force,
                           torque, m_body_of, m_out)
    if r_rows.size:
        modal_wheel_forces(q, r_frame, r_frame, 0, r_reference, r_rows, r_centre, r_none, r_none, force, torque,
                           r_body_of, r_out)
    if track_first.size and loads.size:
        _track_loads(loads, load_first, rail_dofs, force_track, rail_moment)
    return status, lifted


def rail_axes(setup: TrackSetup, track_parameters=None) -> np.ndarray:
    """Each rail's centroid at rest, (outwards from the track centre, up from the top of rail) in m, for the
    kernel's change of frame (2 sides, 2): the placed, inclined rail profile's crown (the highest point of the
    upright profile: its axis) lowered along the inclined axis by the head's height above the centroid
    (``rail_height - rail_centroid_height`` of the moving track; the crown itself on rigid track)."""
    from contact.geometry import SideGeometry

    out = np.zeros((2, 2))
    below = 0.0 if track_parameters is None else (track_parameters.rail_height
                                                  - track_parameters.rail_centroid_height)
    for j, side in enumerate(("left", "right")):
        sg = SideGeometry(setup, side)
        u = np.linspace(sg.rail.lateral_min, sg.rail.lateral_max, 2001)
        crown = float(u[int(np.argmax(sg.rail.height(u)))])
        v = float(sg.rail.height(np.array([crown]))[0]) - below
        # the upright profile point (crown, v) rotated by the inclination beta, then placed
        c, s_ = math.cos(sg.beta), math.sin(sg.beta)
        out[j] = (c * crown - s_ * v + sg.rail_offset_y, s_ * crown + c * v + sg.rail_offset_z)
    return out


class WheelRailElement:
    """Applies wheel-rail contact forces to the wheel markers of Exudyn wheelsets (rigid or flexible).

    One compiled call per evaluation computes all wheels; the results are cached per state. They reach Exudyn
    through one force user function over the compiled wheelsets' and the moving tracks' nodes
    (:meth:`_load_object`), and through force and torque loads on any other wheel markers.
    """

    def __init__(self, mbs, wheelsets, geometry, speed: float, friction: float,
                 shear_modulus: float = STEEL_SHEAR_MODULUS, poisson_ratio: float = STEEL_POISSON_RATIO,
                 normal_damping: float = 2e-4,
                 grid: int = 10, track_parameters=None, layout=None, max_lift_time: float = 0.05,
                 modal_wheels: bool = True, hold=None):
        """``geometry``: the wheel-rail geometry, a :class:`contact.geometry.TrackSetup` (or a
        :class:`contact.geometry.ContactGeometry`) for all wheelsets, or a list of them, one per wheelset.
        ``modal_wheels``: the wheelsets' wheel states and loads from their nodes' coordinates in one compiled
        call (:mod:`models.modal_wheels`; flexible and rigid wheelsets on rotation-vector Lie-group nodes), handed
        to Exudyn by the element's load object; False: through Exudyn's marker outputs and force and torque loads
        on the wheel markers (the same mechanics, several times the cost). ``hold``: a
        :class:`models.speed_hold.SpeedHold` made without its own object, whose force the load object hands over
        with the contact forces (one Python call per Runge-Kutta stage fewer)."""
        import exudyn as exu
        import exudyn.itemInterface as eii

        if not speed > 0:
            raise InputError(f"speed must be positive, got {speed}")
        problem = friction_problem(friction)                    # 0: no creep forces
        if problem:
            raise InputError(problem)
        items = list(geometry) if isinstance(geometry, (list, tuple)) else [geometry] * len(wheelsets)
        setups = [g.setup if isinstance(g, ContactGeometry) else g for g in items]
        if len(setups) != len(wheelsets) or not all(isinstance(st, TrackSetup) for st in setups):
            raise InputError(f"give one TrackSetup for all wheelsets or one per wheelset ({len(wheelsets)})")
        self.exu = exu
        self.mbs = mbs
        wheel_of, self._wheels, self._wheel_meta, self._rails, self._rail_meta = search_arrays(setups) if setups \
            else (np.zeros(0, dtype=np.int64), np.zeros((1, 2, 3)), np.zeros((1, 4)), np.zeros((2, 2, 4)),
                  np.zeros((2, 3)))
        self.speed, self.friction = float(speed), float(friction)
        self.material = (float(shear_modulus), float(poisson_ratio))
        self.normal_damping = float(normal_damping)
        self.grid = int(grid)
        self.markers = [m for ws in wheelsets for m in ws.wheel_markers]
        self.sides = np.array([side for ws in wheelsets for side in range(len(ws.wheel_markers))], dtype=np.int64)
        self.wheel_of = np.array([wheel_of[w] for w, ws in enumerate(wheelsets) for _ in ws.wheel_markers],
                                 dtype=np.int64)
        self._patches = np.zeros((MAX_PATCHES, len(PATCH_FIELDS)))
        self.offsets = None
        n = len(self.markers)
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        self.contact = np.zeros((n, MAX_PATCHES, len(CONTACT_FIELDS)))
        self._key = None
        self.evaluations = 0           # distinct states evaluated (one per Runge-Kutta stage)
        self.evaluation_time = 0.0     # s spent in them (marker reads, transforms, contact kernel)
        self.failure = None
        self.set_rail_surface(0.0, 1.0, 0.0, 1.0, None)
        self.max_lift_time = float(max_lift_time)   # s without any contact force on a wheel before giving up
        self._lift_since = np.full(n, np.nan)
        self.layout = layout                      # corrsim.study.track.TrackLayout-like: position, heading, cant
        self.arc = np.zeros(len(wheelsets))       # arc length of each wheelset on the track centre line
        self._arc_ready = False
        self.frames = np.zeros((len(wheelsets), 3, 3))   # columns: track axes in ground coordinates
        self.force_track = np.zeros((n, 3))
        self._arc_of_wheel = np.zeros(n)             # each wheel's track arc length (zeros without a layout)
        self.rail = np.zeros((n, 3))               # under each wheel: lateral, vertical (m), roll (rad)
        self.rail_rate = np.zeros((n, 3))
        self.rail_moment = np.zeros(n)             # roll moment of the contact forces on each rail (N m)
        self._rail_axis = rail_axes(setups[0], track_parameters) if setups else np.zeros((2, 2))
        self.tracks = []
        self._track_index = None
        if track_parameters is not None:
            from .track_exudyn import RAIL_DOFS, add_moving_track

            self._rail_dofs = np.array(RAIL_DOFS, dtype=np.int64)
            for w in range(len(wheelsets)):
                self.tracks.append(add_moving_track(mbs, track_parameters))
        self._modal = self._modal_wheels(wheelsets) if modal_wheels else None
        modal_rows = set() if self._modal is None else set(self._modal["rows"].tolist())
        self._rigid = self._rigid_wheels([k for k in range(len(self.markers)) if k not in modal_rows]) \
            if modal_wheels else None
        compiled = modal_rows | set(() if self._rigid is None else self._rigid["rows"].tolist())
        self._marker_rows = [k for k in range(len(self.markers)) if k not in compiled]
        for k in self._marker_rows:
            mbs.AddLoad(eii.LoadForceVector(markerNumber=self.markers[k], loadVector=[0.0, 0.0, 0.0],
                                            loadVectorUserFunction=self._force_uf(k)))
            mbs.AddLoad(eii.LoadTorqueVector(markerNumber=self.markers[k], loadVector=[0.0, 0.0, 0.0],
                                             loadVectorUserFunction=self._torque_uf(k)))
        self._hold = hold
        self._hold_first = None                   # the held body's first ODE2 index (after Assemble)
        self._loads = self._load_object()
        self._no_loads = np.zeros(0)
        self._kernel_args = None                  # evaluate_kernel's arrays, made at the first evaluation

    def _modal_wheels(self, wheelsets):
        """The flexible wheelsets' wheel markers as :class:`models.modal_wheels.ModalWheel` matrices, with their
        bodies' nodes for the load object (None without flexible wheelsets)."""
        mbs = self.mbs
        rows, bodies, nodes, wheels, reference, body_of = [], [], [], [], [], []
        k = 0
        for ws in wheelsets:
            n = len(ws.wheel_markers)
            if ws.kind == "flexible":
                obj = mbs.GetObject(ws.body)
                frame, modal = obj["nodeNumbers"]
                if mbs.GetNode(frame)["nodeType"] != _LIE_GROUP_NODE:
                    return None              # another reference node: through the wheel markers
                basis, positions = np.asarray(obj["modeBasis"]), np.asarray(obj["referencePositions"])
                b = len(bodies)
                bodies.append(ws.body)
                for j, marker in enumerate(ws.wheel_markers):
                    m = mbs.GetMarker(marker)
                    wheels.append(ModalWheel.of_marker(basis, positions, m["meshNodeNumbers"], m["weightingFactors"]))
                    rows.append(k + j)
                    nodes.append((frame, modal))
                    reference.append(np.asarray(mbs.GetNode(frame)["referenceCoordinates"], dtype=float))
                    body_of.append(b)
            k += n
        if not bodies:
            return None
        n_modes = wheels[0].phi.shape[1]
        if any(w.phi.shape[1] != n_modes for w in wheels):
            return None                  # wheelsets of different mode counts: through their markers
        body_nodes = [nodes[body_of.index(b)] for b in range(len(bodies))]
        return {"rows": np.array(rows, dtype=np.int64), "nodes": nodes, "n_modes": n_modes,
                "centre": np.array([w.centre for w in wheels]), "phi": np.array([w.phi for w in wheels]),
                "psi": np.array([w.psi for w in wheels]), "reference": np.array(reference),
                "body_of": np.array(body_of, dtype=np.int64), "frame_index": None, "modal_index": None,
                "generalized": np.zeros((len(bodies), 6 + n_modes)), "body_nodes": body_nodes}

    def _rigid_wheels(self, candidates):
        """The wheel markers among ``candidates`` (rows) that sit on rigid bodies with a Lie-group rotation-vector
        node, for :func:`models.modal_wheels.modal_wheel_states` with no modes: a rigid body's marker is a
        flexible one whose mode matrices are empty (position x + A c, velocity v + A (w x c), angular velocity
        A w, axle A e_y, with w the node's local angular velocity). Sixteen marker reads per evaluation cost
        40 of 48 us of the state (None where no marker qualifies)."""
        mbs = self.mbs
        rows, nodes, centre, reference = [], [], [], []
        for k in candidates:
            m = mbs.GetMarker(self.markers[k])
            if m["markerType"] != "BodyRigid":
                continue
            body = mbs.GetObject(m["bodyNumber"])
            if body["objectType"] != "RigidBody":
                continue
            node = mbs.GetNode(body["nodeNumber"])
            if node["nodeType"] != _LIE_GROUP_NODE:
                continue
            rows.append(k)
            nodes.append(body["nodeNumber"])
            centre.append(np.asarray(m["localPosition"], dtype=float))
            reference.append(np.asarray(node["referenceCoordinates"], dtype=float))
        if not rows:
            return None
        body_nodes = list(dict.fromkeys(nodes))
        return {"rows": np.array(rows, dtype=np.int64), "nodes": nodes, "centre": np.array(centre),
                "reference": np.array(reference), "none": np.zeros((len(rows), 3, 0)), "frame_index": None,
                "body_of": np.array([body_nodes.index(nd) for nd in nodes], dtype=np.int64),
                "body_nodes": body_nodes, "generalized": np.zeros((len(body_nodes), 6))}

    def _load_object(self):
        """One Exudyn ``ObjectGenericODE2`` without matrices over the nodes of the flexible and rigid wheelsets
        whose wheels are compiled and of the moving tracks: its force user function hands Exudyn all their
        contact forces at once, as generalized forces on those nodes' coordinates (the wheels' as in
        :func:`models.modal_wheels.modal_wheel_forces`, the tracks' minus the wheel forces on their rails).

        Why: a Python user function costs about 10 us per call (Exudyn's dispatch, the state key); the
        reference car had 14 per Runge-Kutta stage (a force and a torque load per rigid wheel, a force function
        per flexible body and per track), about a quarter of its step. Returns the (coordinates,) array the
        function returns, written at every evaluation: the bodies' generalized forces in place, the tracks'
        by :func:`_track_loads` (None without such nodes)."""
        import exudyn.itemInterface as eii

        nodes, parts, offset = [], [], 0
        for group in (self._modal, self._rigid):
            if group is None:
                continue
            first = len(nodes)
            for entry in group["body_nodes"]:
                nodes += list(entry) if isinstance(entry, tuple) else [entry]
            size = sum(len(self.mbs.GetNode(nd)["referenceCoordinates"]) for nd in nodes[first:])
            assert size == group["generalized"].size       # one body's generalized forces per row
            parts.append((group, offset))
            offset += size
        tracks = []
        for track in self.tracks:
            nodes.append(track.node)
            tracks.append(offset)
            offset += len(self.mbs.GetNode(track.node)["referenceCoordinates"])
        self._load_tracks = np.array(tracks, dtype=np.int64)
        hold_slot = None
        if self._hold is not None:
            nodes.append(self._hold.node)
            hold_slot = offset
            offset += 6
        if not nodes:
            return None
        loads = np.zeros(offset)
        for group, first in parts:
            # the bodies' generalized forces are written in place: each body's coordinates follow one another
            # in the object's node order (frame node, then modal node)
            shape = group["generalized"].shape
            group["generalized"] = loads[first:first + group["generalized"].size].reshape(shape)

        hold = self._hold
        if hold is None:
            def uf(mbs, t, item, q, q_t):
                self.evaluate(t)
                return loads
        else:
            hold_out = loads[hold_slot:hold_slot + 6]

            def uf(mbs, t, item, q, q_t):
                self.evaluate(t)
                # the hold's force depends on t as well as on the state (its schedule): never from the cache
                if self._hold_first is None:
                    self._hold_first = self.mbs.GetNodeODE2Index(hold.node)
                hold.evaluate_into(t, self._q, self._q_t, self._hold_first, hold_out)
                return loads
        self.mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes, forceUserFunction=uf))
        return loads

    def set_rail_surface(self, x0: float, dx: float, y0: float, dy: float, dz) -> None:
        """Rail surface seen by the wheels: ``dz`` (2 sides [left, right], nx, ny) height above the design
        profile (m, irregularity minus wear) at track arc length x0 + i dx and rail profile coordinate
        y0 + j dy (m); outside the grid the rail is the design profile. ``None`` for ``dz`` removes it."""
        if dz is None:
            self._surface = (np.zeros(2), np.ones(2), np.zeros((2, 0, 0)))
            self._key = None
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
        raise DynamicsError(message)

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

    def _layout_table(self, s_min: float = -100.0, s_max: float = 2000.0, step: float = 0.02):
        """Dense table of the track centre line (x, y, heading, cant angle) for fast look-ups; linear
        interpolation errs by step^2 / (8 R) (0.4 um at R = 120 m)."""
        layout = self.layout
        s = s_min + step * np.arange(int(round((s_max - s_min) / step)) + 1)
        x, y = layout.position(s)
        cant = layout.cant_angle(s) * (-1.0 if layout.left else 1.0)   # raise the outer rail
        self._track_table = (s_min, step, x, y, layout.heading(s), cant)

    def _kernel_arguments(self) -> tuple:
        """The arrays :func:`evaluate_kernel` reads and writes besides the state and the time (after Exudyn's
        assembly, once: the nodes' coordinate indices, the layout table, the marker offsets)."""
        mbs, exu = self.mbs, self.exu
        if self._track_index is None:
            self._track_index = np.array([mbs.GetNodeODE2Index(track.node) for track in self.tracks],
                                         dtype=np.int64)
        md, rigid = self._modal, self._rigid
        if md is not None and md["frame_index"] is None:
            md["frame_index"] = np.array([mbs.GetNodeODE2Index(f) for f, _ in md["nodes"]], dtype=np.int64)
            md["modal_index"] = np.array([mbs.GetNodeODE2Index(m) for _, m in md["nodes"]], dtype=np.int64)
        if rigid is not None and rigid["frame_index"] is None:
            rigid["frame_index"] = np.array([mbs.GetNodeODE2Index(nd) for nd in rigid["nodes"]], dtype=np.int64)
        if self.offsets is None:
            # marker offsets along the axle from the wheelset centre: half the distance between the two wheel
            # markers of a wheelset in the reference configuration, + for the left wheel
            ref = np.array([mbs.GetMarkerOutput(m, exu.OutputVariableType.Position,
                                                configuration=exu.ConfigurationType.Reference)
                            for m in self.markers])
            half = 0.5 * np.linalg.norm(ref[0::2] - ref[1::2], axis=1)
            self.offsets = np.column_stack([half, -half]).ravel()
        if self.layout is not None and not hasattr(self, "_track_table"):
            self._layout_table()
        none_i, none_3 = np.zeros(0, dtype=np.int64), np.zeros((0, 3))
        if md is not None:
            modal = (md["frame_index"], md["modal_index"], md["n_modes"], md["reference"], md["rows"], md["centre"],
                     md["phi"], md["psi"], md["body_of"], md["generalized"])
        else:
            modal = (none_i, none_i, 0, np.zeros((0, 6)), none_i, none_3, np.zeros((0, 3, 0)), np.zeros((0, 3, 0)),
                     none_i, np.zeros((0, 6)))
        if rigid is not None:
            rigid_args = (rigid["frame_index"], rigid["reference"], rigid["rows"], rigid["centre"], rigid["none"],
                          rigid["body_of"], rigid["generalized"])
        else:
            rigid_args = (none_i, np.zeros((0, 6)), none_i, none_3, np.zeros((0, 3, 0)), none_i, np.zeros((0, 6)))
        table = self._track_table if self.layout is not None else (0.0, 1.0, np.zeros(2), np.zeros(2), np.zeros(2),
                                                                      np.zeros(2))
        n = len(self.markers)
        self._pos, self._vel, self._om, self._axle = (np.zeros((n, 3)) for _ in range(4))
        return (*modal, *rigid_args, self._track_index, getattr(self, "_rail_dofs", np.zeros((2, 3), dtype=np.int64)),
                self.rail, self.rail_rate, self.layout is not None, self.arc, *table, self.frames, self._pos,
                self._vel, self._om, self._axle, self._arc_of_wheel, self.offsets, self.sides, self._rail_axis,
                self.speed, self.wheel_of, self._wheels, self._wheel_meta, self._rails, self._rail_meta,
                self.friction, self.material[0], self.material[1], self.normal_damping, self.grid, self.force,
                self.torque, self.rail_moment, self.contact)

    def _states(self, q, q_t):
        """The wheels' positions, velocities, angular velocities and axle directions (n_wheels, 3; ground axes)
        in the state ``q``, ``q_t`` (the system's; Exudyn's marker outputs for wheels on neither compiled path)."""
        if self._kernel_args is None:
            self._kernel_args = self._kernel_arguments()
        n = len(self.markers)
        pos, vel, om, axle = (np.zeros((n, 3)) for _ in range(4))
        self._marker_states(pos, vel, om, axle)
        self._compiled_states(q, q_t, pos, vel, om, axle)
        return pos, vel, om, axle

    def _marker_states(self, pos, vel, om, axle):
        ovt = self.exu.OutputVariableType
        for k in self._marker_rows:          # wheels on neither compiled path: Exudyn's marker outputs
            m = self.markers[k]
            pos[k] = self.mbs.GetMarkerOutput(m, ovt.Position)
            vel[k] = self.mbs.GetMarkerOutput(m, ovt.Velocity)
            om[k] = self.mbs.GetMarkerOutput(m, ovt.AngularVelocity)
            axle[k] = np.asarray(self.mbs.GetMarkerOutput(m, ovt.RotationMatrix)).reshape(3, 3)[:, 1]

    def _compiled_states(self, q, q_t, pos, vel, om, axle):
        args = self._kernel_args
        if self._modal is not None:
            modal_wheel_states(q, q_t, *args[:8], pos, vel, om, axle)
        if self._rigid is not None:
            frame, reference, rows, centre, none = args[10:15]
            modal_wheel_states(q, q_t, frame, frame, 0, reference, rows, centre, none, none, pos, vel, om, axle)

    def evaluate(self, t):
        """Compute (or reuse) the forces for the current state at time t."""
        # the whole system's coordinates are the cheap key (0.5 us each; 32 marker reads cost 20-150 us): within a
        # Runge-Kutta stage every load and track function sees the same state
        data = self.mbs.systemData
        # the forces depend on the state only (t enters the lift-off watch and messages), so the key is the state:
        # the recorder's evaluation of the accepted state before a step then serves that step's first stage
        q, q_t = np.asarray(data.GetODE2Coordinates()), np.asarray(data.GetODE2Coordinates_t())
        self._q, self._q_t = q, q_t
        key = (q.tobytes(), q_t.tobytes())
        if key == self._key:
            return
        started = _clock()
        self.evaluations += 1
        if self._kernel_args is None:
            self._kernel_args = self._kernel_arguments()
        pos, vel, om, axle = self._pos, self._vel, self._om, self._axle
        self._marker_states(pos, vel, om, axle)
        if self.layout is not None and not self._arc_ready:
            # the track starts along the ground x axis: the wheelsets' first arc lengths from their wheel states
            self._compiled_states(q, q_t, pos, vel, om, axle)
            self.arc[:] = 0.5 * (pos[0::2, 0] + pos[1::2, 0])
            self._arc_ready = True
        status, lifted = evaluate_kernel(q, q_t, *self._kernel_args, *self._surface, HERTZ_TABLE, self._patches,
                                         self.force_track, self._loads if self._loads is not None else self._no_loads,
                                         self._load_tracks, self._lift_since, t, self.max_lift_time)
        self.wheel_position, self.wheel_axle = pos, axle    # track axes, for the recorder
        if status < 0:
            k = -status - 1
            self._fail(f"wheel {k} (wheelset {k // 2 + 1}) derailed at t = {t:.4f} s{self._where(k)} (lateral "
                       f"shift beyond +/- {_MAX_SHIFT * 1e3:.0f} mm, yaw beyond {_MAX_YAW:g} rad, or a non-finite "
                       "state): derailment or solver divergence")
        if lifted >= 0:
            self._fail(f"wheel {lifted} (wheelset {lifted // 2 + 1}) lost rail contact for more than "
                       f"{self.max_lift_time:g} s at t = {t:.4f} s{self._where(lifted)}: derailment or solver "
                       "divergence")
        self._key = key
        self.evaluation_time += _clock() - started
