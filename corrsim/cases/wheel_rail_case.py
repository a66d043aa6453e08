"""A wheel-rail contact problem stated from profiles (``corrsim contact solve`` with ``[geometry] wheel``).

Schema (SI units; profile files in mm)::

    [material]   shear_modulus (Pa), poisson_ratio
    [friction]   coefficient
    [geometry]   wheel, rail (built-in names S1002, 50E3, 60E1 or profile files), inclination (slope, 1:40 ->
                 0.025; 0 for a profile already canted), nominal_radius (m), lateral_shift (m, + towards the left
                 rail: the wheelset moves to the right), yaw (rad, + turns the wheelset's left end backwards), and
                 optionally gauge, flange_back,
                 taping_line_offset, gauge_depth (m)
    [load]       vertical_force (N, on the left wheel) or normal_force (N, one patch only)
    [kinematics] creepages = [xi, eta, phi] (the same on every patch) or speed (m/s) and angular_velocity
                 (rad/s, the wheel's rolling rate) [and lateral_velocity (m/s)]: each patch's creepages from
                 the wheelset's motion at its own rolling radius and contact angle
    [solver]     method = "kalker", mode = "steady", element_size = [dx, dy] (m), optionally half_length,
                 half_width (m: the potential area around each patch), tolerance, spin_offset

The left wheel of the wheelset at ``lateral_shift`` and ``yaw`` is placed on its rail by the rigid contact
geometry (:func:`contact.geometry.wheelset_contact`); each candidate contact point of that wheel is the centre of a
potential contact area in the plane tilted by its contact angle, and the undeformed distance there is built on
the three-dimensional wheel and rail surfaces (:func:`contact.surface.undeformed_distance`, yaw and roll
included), all patches from one wheel pose, so that their gaps are consistent. With a vertical force the
wheel's vertical approach is found by iteration (each patch's normal problem approach-controlled by the
approach times the cosine of its contact angle) until the patches' normal forces carry it; each patch then
solves steady rolling with Kalker's method. Output per patch: the pressure centre on the rail (profile coordinate
u) and on the wheel (s), the contact angle there, normal and tangential forces, spin moment about the centre,
maximum pressure, area, elements in adhesion and slip; and CONTACT's contact reference location, the centre of
the rigid interpenetration (``interpenetration_centre``).

Conventions: the rail coordinate u and wheel coordinate s are the profiles' own (module ``contact.profiles``: +
towards the field side); x along the track in the rolling direction; in each patch y runs along the tilted
profile (+ towards the field side) and Fs is the tangential force along it (on the rail).
"""

from __future__ import annotations

import math

import numpy as np

from contact.errors import ContactGeometryError, ContactGridError, InputError
from contact.geometry import TrackSetup, check_profile_orientation, wheelset_contact
from contact.hertz import hertz_from_curvatures
from contact.kalker import SPIN_OFFSET, Grid, KalkerSolver
from contact.reevaluate import inclined_lateral
from contact.surface import RailSurface, WheelPose, undeformed_distance

from corrsim.errors import ConfigError

GEOMETRY_KEYS = {"wheel", "rail", "inclination", "nominal_radius", "lateral_shift", "yaw", "gauge", "flange_back",
                 "taping_line_offset", "gauge_depth"}
MAX_HALF_WIDTH = 0.04       # m: a patch wider than the rail head (about 70 mm) cannot be a wheel-rail contact
CANDIDATE_GAP = 1.0e-3       # m: candidate points with a larger rigid gap than this cannot carry and are left out


def _float(section: dict, key: str, where: str, default=None):
    if key not in section:
        if default is None:
            raise ConfigError(f"{where}: missing {key}")
        return default
    value = section[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}.{key} must be a finite number, got {value!r}")
    return float(value)


def parse_wheel_rail(data: dict, source: str) -> dict:
    """The wheel-rail part of a case, checked (material, friction and solver settings are checked by the caller)."""
    from corrsim.study.study import load_profile

    geo = data["geometry"]
    unknown = set(geo) - GEOMETRY_KEYS
    if unknown:
        raise ConfigError(f"{source}: unknown key(s) geometry.{', geometry.'.join(sorted(unknown))}")
    for key in ("wheel", "rail"):
        if not isinstance(geo.get(key), str):
            raise ConfigError(f"{source}: geometry.{key} must name a profile (built-in or file)")
    try:
        wheel = load_profile(geo["wheel"], "wheel", key="geometry.wheel")
        rail = load_profile(geo["rail"], "rail", key="geometry.rail")
        defaults = TrackSetup()
        setup = TrackSetup(wheel=wheel, rail=rail,
                           gauge=_float(geo, "gauge", source + ": geometry", defaults.gauge),
                           inclination=_float(geo, "inclination", source + ": geometry", defaults.inclination),
                           flange_back=_float(geo, "flange_back", source + ": geometry", defaults.flange_back),
                           nominal_radius=_float(geo, "nominal_radius", source + ": geometry", defaults.nominal_radius),
                           taping_line_offset=_float(geo, "taping_line_offset", source + ": geometry",
                                                     defaults.taping_line_offset),
                           gauge_depth=_float(geo, "gauge_depth", source + ": geometry", defaults.gauge_depth))
        check_profile_orientation(setup)          # a wheel file given as the rail, a rail as the wheel, mirrored
    except InputError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    shift = _float(geo, "lateral_shift", source + ": geometry", 0.0)
    yaw = _float(geo, "yaw", source + ": geometry", 0.0)
    load = data.get("load", {})
    if ("vertical_force" in load) == ("normal_force" in load):
        raise ConfigError(f"{source}: a wheel-rail case needs exactly one of load.vertical_force and load.normal_force")
    force_key = "vertical_force" if "vertical_force" in load else "normal_force"
    force = _float(load, force_key, source + ": load")
    if force <= 0:
        raise ConfigError(f"{source}: load.{force_key} must be positive, got {force}")
    kin = data.get("kinematics", {})
    motion = None
    if "creepages" in kin and ("speed" in kin or "angular_velocity" in kin or "lateral_velocity" in kin):
        raise ConfigError(f"{source}: give kinematics.creepages or the motion (speed, angular_velocity, "
                          "lateral_velocity), not both")
    if "creepages" not in kin:
        speed = _float(kin, "speed", source + ": kinematics")
        omega = _float(kin, "angular_velocity", source + ": kinematics")
        if speed <= 0 or omega <= 0:
            raise ConfigError(f"{source}: kinematics.speed and angular_velocity must be positive")
        motion = (speed, omega, _float(kin, "lateral_velocity", source + ": kinematics", 0.0))
    solver = data.get("solver", {})
    half = tuple(_float(solver, k, source + ": solver", 0.0) for k in ("half_length", "half_width"))
    if any(h < 0 for h in half):
        raise ConfigError(f"{source}: solver.half_length and half_width must be positive")
    return {"setup": setup, "lateral_shift": shift, "yaw": yaw, "force_key": force_key, "force": force,
            "motion": motion, "half": half}


def _creepages(motion, creep, point, yaw: float, roll: float) -> tuple:
    """Creepages (xi, eta, phi [1/m]) of one patch: given, or from the wheelset's motion (V, omega, v_y) as in
    corrsim's dynamics (``models.wheel_rail``: the wheel material's velocity at the contact point relative to
    the rail, divided by the speed V). A wheel rolling at omega about an axle yawed by psi moves its material at
    the contact point (rolling radius r) by omega r (cos psi, sin psi) relative to its centre, so
    xi = (V - omega r cos psi) / V and eta = (v_y - omega r sin psi) / V cos(delta) along the tilted profile;
    the spin is the rotation about the contact normal, which leans by delta + roll from the axle's normal plane:
    phi = -omega sin(delta + roll) / V (Kalker 1990 ch. 1; e.g. Knothe & Stichel, *Rail Vehicle Dynamics*
    2017, ch. 4). CONTACT divides by the mean rolling speed V (1 - xi / 2) instead (its VELOC) and counts xi
    and eta with the opposite sign."""
    if motion is None:
        return tuple(creep)
    speed, omega, lateral = motion
    delta, rolling = point.contact_angle, omega * point.rolling_radius
    xi = (speed - rolling * math.cos(yaw)) / speed
    eta = (lateral - rolling * math.sin(yaw)) / speed * math.cos(delta)
    if max(abs(xi), abs(eta)) > 1.0:
        raise ConfigError(f"the motion gives creepages xi = {xi:.3g}, eta = {eta:.3g} (beyond +-1): check "
                          "kinematics.speed, angular_velocity and lateral_velocity")
    return xi, eta, -omega * math.sin(delta + roll) / speed


def solve_wheel_rail(case, wr: dict) -> dict:
    """Solve the wheel-rail case; returns per patch and in total (JSON-ready, SI units)."""
    setup = wr["setup"]
    try:
        wc = wheelset_contact(setup, wr["lateral_shift"], wr["yaw"])
    except (ContactGeometryError, InputError) as exc:
        raise ConfigError(f"the profiles do not meet at lateral shift {wr['lateral_shift'] * 1e3:g} mm: {exc}") from None
    points = sorted((p for p in wc.candidates["left"] if p.gap <= CANDIDATE_GAP), key=lambda p: p.gap)
    if not points:
        raise ConfigError("the profiles do not meet: no contact point on the left wheel")
    rail_profile, inclination = setup.side("left")
    beta = math.atan(inclination)
    inclined = rail_profile.transformed(angle=beta) if inclination else rail_profile
    surface = RailSurface(inclined)
    dx, dy = case.element_size
    # the wheel pose from the carrying point: its profile point s_c sits above the rail point u_c
    p0 = points[0]
    y0 = float(inclined_lateral(inclined, np.array([p0.rail_lateral]), beta)[0])
    radius0 = setup.nominal_radius + float(setup.wheel.height_slope(np.array([p0.wheel_lateral]))[0][0])
    roll, yaw = -wc.roll, wc.yaw
    # x from the wheelset's centre: a yawed axle carries the left wheel's taping-line point to
    # x = -(flange_back / 2 + taping_line_offset) sin(yaw) (the geometry's candidates are placed the same way)
    x_wheel = -(0.5 * setup.flange_back + setup.taping_line_offset) * math.sin(yaw)
    pose = WheelPose((x_wheel, y0 - p0.wheel_lateral * math.cos(roll) - radius0 * math.sin(roll),
                      setup.nominal_radius + 0.05), yaw, roll)
    patches = []
    for group in _groups(points):
        ref = _Reference(group)
        y_c = float(inclined_lateral(inclined, np.array([ref.rail_lateral]), beta)[0])
        try:
            hz = hertz_from_curvatures(*ref.curvatures, wr["force"], case.shear_modulus, case.poisson_ratio)
            a, b = hz.semi_axes
        except InputError:                   # a conformal point: no Hertz estimate
            a, b = 6e-3, 10e-3
        if b > MAX_HALF_WIDTH:
            raise ConfigError(f"a vertical force of {wr['force']:g} N cannot be carried by these profiles: its "
                              f"Hertz patch would be {2 * b * 1e3:.0f} mm wide, wider than the rail head")
        span = 0.5 * (max(q.rail_lateral for q in group) - min(q.rail_lateral for q in group))
        half_length = wr["half"][0] or min(max(2.0 * a, 3e-3), 15e-3)
        half_width = wr["half"][1] or min(span + max(2.5 * b, 4e-3), 25e-3)
        patches.append({"point": ref, "centre": (ref.longitudinal, y_c), "half": [half_length, half_width]})
    def place():
        """Grids, undeformed distances (one pose: consistent gaps) and the vertical approach."""
        for attempt in range(4):
            for patch in patches:
                half = patch["half"]
                grid = Grid.covering(-half[0], half[0], -half[1], half[1], dx, dy)
                patch["grid"] = grid
                patch["h"] = undeformed_distance(surface, setup.wheel, setup.nominal_radius, pose, grid,
                                                 patch["centre"], patch["point"].contact_angle, outside=0.01,
                                                 fast=True)
                patch["solver"] = KalkerSolver(grid, case.shear_modulus, case.poisson_ratio, case.friction or 0.0,
                                               tol=case.tolerance, spin_offset=case.spin_offset)
            # h is the vertical gap times cos(delta) of each patch's plane: the common offset (the wheel placed
            # above the rail) comes off the vertical gap, then each patch's cosine applies again
            base = min(float(pt["h"].min()) / math.cos(pt["point"].contact_angle) for pt in patches)
            for patch in patches:
                patch["h"] = patch["h"] - base * math.cos(patch["point"].contact_angle)
            try:
                return _vertical_approach(patches, wr, wr["force"]) if wr["force_key"] == "vertical_force" else None
            except ContactGridError as exc:       # a patch reached its grid's edge: a larger potential area
                if attempt == 3 or "does not cover" not in str(exc):
                    raise ConfigError(f"the contact patch does not fit: {exc}") from None
                if max(1.5 * pt["half"][1] for pt in patches) > MAX_HALF_WIDTH:
                    raise ConfigError(f"a vertical force of {wr['force']:g} N cannot be carried by these profiles: "
                                      f"the contact would spread beyond +-{MAX_HALF_WIDTH * 1e3:g} mm of the rail "
                                      "head") from None
                for patch in patches:
                    patch["half"] = [1.5 * v for v in patch["half"]]

    if wr["force_key"] == "normal_force" and len(patches) > 1:
        raise ConfigError(f"the wheel touches the rail in {len(patches)} places: give load.vertical_force (a normal "
                          "force belongs to one patch)")
    approach = place()
    # the reference point of each patch moved to its pressure centre (CONTACT's is the interpenetration's centre,
    # reported beside it: the two agree except on a flat gap), its grid re-centred and tilted by the contact
    # angle there, so the creepages belong to the patch's centre
    for patch in patches:
        pressure = _normal_pressure(patch, approach, wr)
        if pressure is None:
            continue
        X, Y = patch["grid"].mesh()
        xc, yc = _centroid(pressure, X, Y)
        ref = patch["point"]
        moved = yc * math.cos(ref.contact_angle)
        y_new = patch["centre"][1] + moved
        slope = float(inclined.height_slope(np.array([y_new]))[1][0])
        slope_0 = float(inclined.height_slope(np.array([patch["centre"][1]]))[1][0])
        ref.contact_angle = (-1.0 if slope_0 * ref.contact_angle < 0 else 1.0) * math.atan(slope)
        ref.rail_lateral += moved
        ref.wheel_lateral += moved
        ref.rolling_radius = setup.nominal_radius + float(setup.wheel.height_slope(np.array([ref.wheel_lateral]))[0][0])
        ref.longitudinal += xc
        patch["centre"] = (patch["centre"][0] + xc, y_new)
        if not any(wr["half"]):
            # the potential area fitted to the contact: its extent about the new centre, 30 % and 3 elements more
            inside = pressure > 0
            ext_x = float(np.max(np.abs(X[inside] - xc))) + 0.5 * dx
            ext_y = float(np.max(np.abs(Y[inside] - yc))) + 0.5 * dy
            patch["half"] = [min(1.3 * ext_x + 3 * dx, patch["half"][0]), min(1.3 * ext_y + 3 * dy, patch["half"][1])]
        patch.pop("warm", None)
    approach = place()
    def tangential(approach):
        out_patches, total = [], np.zeros(3)
        for patch in patches:
            p, solver = patch["point"], patch["solver"]
            creep = _creepages(wr["motion"], case.creepages, p, wr["yaw"], wc.roll)
            try:
                if approach is None:
                    if len(patches) > 1:
                        raise ConfigError(f"the wheel touches the rail in {len(patches)} places: give "
                                          "load.vertical_force (a normal force belongs to one patch)")
                    res = solver.solve(patch["h"], wr["force"], "steady", creep)
                else:
                    delta = approach * math.cos(p.contact_angle)
                    if not np.any(patch["h"] < delta):
                        continue                      # this candidate stays open
                    res = solver.solve(patch["h"], None, "steady", creep, approach=delta)
            except ContactGridError as exc:
                raise ConfigError(f"the contact patch does not fit: {exc}") from None
            except InputError as exc:
                if "no contact" in str(exc):
                    continue
                raise ConfigError(str(exc)) from None
            out_patches.append(_patch_summary(res, patch, inclined, setup, creep))
            angle = out_patches[-1]["contact_angle"]
            # forces on the rail in track axes (longitudinal, vertical, lateral) from the normal and tangential ones
            total += np.array([res.fx, res.normal_force * math.cos(angle) + res.fy * math.sin(angle),
                               -res.normal_force * math.sin(angle) + res.fy * math.cos(angle)])
        return out_patches, total

    out_patches, total = tangential(approach)
    if approach is not None:
        # the vertical force is carried by the normal and the tangential forces together (as in CONTACT): the
        # normal part's target corrected by the tangential forces' vertical share, a few fixed-point passes
        target = wr["force"]
        for _ in range(4):
            error = total[1] - wr["force"]
            if abs(error) <= 1e-5 * wr["force"] or not out_patches:
                break
            target -= error
            approach = _vertical_approach(patches, wr, target)
            out_patches, total = tangential(approach)
        if out_patches and abs(total[1] - wr["force"]) > 1e-3 * wr["force"]:
            raise ConfigError(f"the vertical force could not be matched: {total[1]:.6g} N carried against "
                              f"{wr['force']:.6g} N")
    if not out_patches:
        raise ConfigError("no patch carries load: the vertical force cannot be carried by these profiles")
    return {"method": "kalker", "mode": "steady", "wheel_rail": True, "lateral_shift": wr["lateral_shift"],
            "yaw": wr["yaw"], "wheelset_roll": wc.roll, "vertical_approach": approach, "patches": out_patches,
            "total_forces": {"longitudinal": float(total[0]), "vertical": float(total[1]), "lateral": float(total[2])},
            "normal_force": float(sum(q["normal_force"] for q in out_patches)), "fallback": int(sum(
                q["fallback"] for q in out_patches))}


MERGE_ANGLE = 0.3          # rad: candidates of one wheel closer in contact angle than this share one grid
MERGE_DISTANCE = 0.03      # m: ... and closer along the rail profile than this


def _groups(points) -> list:
    """Candidate points of one wheel grouped into patches: neighbours along the rail profile (sorted by u),
    each within MERGE_DISTANCE and MERGE_ANGLE of the previous one (a chain), share one potential area (a tread and a gauge-corner
    point of a nearly conformal pair are one non-Hertzian patch); a flange point stays apart."""
    ordered = sorted(points, key=lambda p: p.rail_lateral)
    groups = [[ordered[0]]]
    for p in ordered[1:]:
        last = groups[-1][-1]
        if abs(p.contact_angle - last.contact_angle) < MERGE_ANGLE and abs(p.rail_lateral - last.rail_lateral) < MERGE_DISTANCE:
            groups[-1].append(p)
        else:
            groups.append([p])
    return groups


class _Reference:
    """The reference point of a group of candidates: midway between them along both profiles, their mean
    contact angle, the rolling radius and longitudinal position of the one with the smallest gap."""

    def __init__(self, group):
        carrying = min(group, key=lambda p: p.gap)
        self.rail_lateral = 0.5 * (min(p.rail_lateral for p in group) + max(p.rail_lateral for p in group))
        self.wheel_lateral = 0.5 * (min(p.wheel_lateral for p in group) + max(p.wheel_lateral for p in group))
        self.contact_angle = float(np.mean([p.contact_angle for p in group]))
        self.rolling_radius = carrying.rolling_radius
        self.longitudinal = carrying.longitudinal
        self.curvatures = carrying.curvatures
        self.candidates = len(group)


def _normal_force(patch, approach: float) -> float:
    delta = approach * math.cos(patch["point"].contact_angle)
    if not np.any(patch["h"] < delta):
        return 0.0
    try:
        p, _, _ = patch["solver"].normal(patch["h"], approach=delta, warm=patch.get("warm"))
    except InputError as exc:
        if "no contact" in str(exc):
            return 0.0
        raise
    except ContactGridError as exc:
        if "does not cover" in str(exc):
            raise
        return 0.0                                # a touch of a few elements: negligible here
    patch["warm"] = p                             # the next approach starts from this pressure
    return float(p.sum() * patch["grid"].area)


def _normal_pressure(patch, approach, wr):
    """The patch's pressure field at the vertical ``approach`` (or at the prescribed normal force); None if it
    carries nothing."""
    if approach is None:
        return patch["solver"].normal(patch["h"], normal_force=wr["force"])[0]
    delta = approach * math.cos(patch["point"].contact_angle)
    if not np.any(patch["h"] < delta):
        return None
    try:
        return patch["solver"].normal(patch["h"], approach=delta)[0]
    except (InputError, ContactGridError):
        return None


def _vertical_approach(patches, wr, target: float) -> float:
    """The wheel's vertical approach (m) whose patches' normal forces carry the vertical force ``target`` (N)."""
    def vertical(approach):
        return sum(_normal_force(pt, approach) * math.cos(pt["point"].contact_angle) for pt in patches) - target

    # Hertz-like growth N ~ approach^(3/2) gives the next approach from the last (a Newton step on N^(2/3)),
    # kept inside the bracket [low, high] and falling back to bisection; about 4 normal solves
    low, high = 0.0, None
    approach = 2e-5
    for _ in range(60):
        err = vertical(approach)
        if abs(err) <= 1e-6 * target:
            return approach
        if err < 0:
            low = approach
        else:
            high = approach
        if high is None:
            carried = err + target
            approach = approach * 2.0 if carried <= 0 else approach * min((target / carried) ** (2.0 / 3.0), 4.0)
            if approach > 5e-3:
                raise ConfigError(f"a vertical force of {target:g} N cannot be carried: the wheel would sink more "
                                  "than 5 mm into the rail")
            continue
        carried = err + target
        guess = approach * (target / carried) ** (2.0 / 3.0) if carried > 0 else 0.5 * (low + high)
        approach = guess if low < guess < high else 0.5 * (low + high)
        if high - low <= 1e-12:
            return approach
    raise ConfigError("the vertical force could not be matched (the approach iteration did not converge)")


def _centroid(weight, X, Y) -> tuple:
    """The ``weight``-weighted mean (m) of the grid's element centres X, Y."""
    return float(np.sum(weight * X) / weight.sum()), float(np.sum(weight * Y) / weight.sum())


def _patch_summary(res, patch, inclined, setup, creep) -> dict:
    """One patch's result: pressure centre on rail and wheel (m), contact angle there, forces, moment about the
    centre, maximum pressure, area, adhesion and slip elements; and the centre of the rigid interpenetration
    (CONTACT's contact reference location), which differs from the pressure centre where the gap is flat."""
    p, grid = patch["point"], patch["grid"]
    X, Y = grid.mesh()
    xc, yc = _centroid(res.pressure, X, Y)
    angle = p.contact_angle
    u = p.rail_lateral + yc * math.cos(angle)
    s = p.wheel_lateral + yc * math.cos(angle)
    # the contact angle at the pressure centre: the inclined rail's slope there, signed as the geometry's angle
    y_centre = patch["centre"][1] + yc * math.cos(angle)
    slope_at = float(inclined.height_slope(np.array([y_centre]))[1][0])
    slope_0 = float(inclined.height_slope(np.array([patch["centre"][1]]))[1][0])
    sign = -1.0 if slope_0 * angle < 0 else 1.0
    contact_angle = sign * math.atan(slope_at)
    mz_centre = res.mz - (xc * res.fy - yc * res.fx)
    # CONTACT's contact reference location, for comparison: the centre of gravity of the rigid interpenetration
    # weighted by its square (its default weights; m_wr_locatecp.f90, "interpenetration center of gravity")
    weight = np.maximum(res.approach - patch["h"], 0.0) ** 2
    xg, yg = _centroid(weight, X, Y) if weight.sum() > 0 else (xc, yc)
    reference = {"rail_u": p.rail_lateral + yg * math.cos(angle), "wheel_s": p.wheel_lateral + yg * math.cos(angle),
                 "x": patch["centre"][0] + xg}
    return {"rail_u": u, "wheel_s": s, "x": patch["centre"][0] + xc, "contact_angle": contact_angle,
            "interpenetration_centre": reference,
            "rolling_radius": p.rolling_radius,
            "normal_force": res.normal_force, "fx": res.fx, "fs": res.fy, "mz": mz_centre,
            "max_pressure": res.max_pressure, "area": res.n_contact * grid.area, "n_contact": res.n_contact,
            "n_adhesion": res.n_adhesion, "n_slip": res.n_slip, "approach": res.approach,
            "creepages": [float(c) for c in creep], "grid": [grid.nx, grid.ny], "element_size": [grid.dx, grid.dy],
            "fallback": int(res.iterations.get("fallback", 0)), "newton_iterations": int(res.iterations["tangential"])}


__all__ = ["parse_wheel_rail", "solve_wheel_rail", "SPIN_OFFSET"]
