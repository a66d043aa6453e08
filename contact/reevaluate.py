"""Re-evaluation of recorded wheel-rail contacts with Kalker's variational method (seed thesis section 3.3).

Inside the time integration the contact is Hertz + FASTSIM on one rail profile per wheel position. Here each
recorded sample of one contact (one wheel on one rail, one contact slot, in time order, one sample per element
length of travel) is solved again on the true 3D surfaces: the wheel (revolved profile at the recorded pose)
over the rail surface z(x, u) = inclined profile + irregularity - wear, non-Hertzian and non-steady
(:class:`contact.kalker.TransientRolling`, one element of travel per step), with the normal force of the
dynamics (force control: the wheel's vertical position is whatever gives that force, as in the thesis) and the
recorded creepages. A two-point contact of one wheel is solved as one problem on a grid centred between its
points (``grid_u``) with the total normal force: the true geometry shares the force between the patches. Each
step's solution goes to ``on_step`` with the rail coordinates of the grid's element
centres, so the caller can turn pressure and slip into wear (``wear/``) without this module knowing about it.

Frames: rail-local x along the track (the recorded contact point's arc length), u the rail profile coordinate
(+ towards the field side), z up; the left rail is taken as it is; a right-rail contact is mirrored (yaw,
roll, lateral creepage and spin change sign), which leaves its wear field unchanged in (x, u). The rail profile
is inclined by atan(inclination) towards the track centre (field side up), like the geometry tables.
Approximations (documented, small): the grid follows the recorded contact point laterally from step to step
while the transient memory stays element-fixed; grid element u-positions use u_c + s cos(contact angle). After
a skipped step or a gap in the samples the transient starts from rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ContactGridError, ConvergenceError, InputError
from .friction import friction_problem
from .kalker import Grid, KalkerSolver
from .profiles import Profile
from .surface import RailSurface, WheelPose, undeformed_distance

# "s" is the wheelset's arc length on the track (m): its steps are the travel per sample, checked against the
# element size (the transient moves its traction memory one element per step)
SAMPLE_FIELDS = ("s", "contact_x", "rail_u", "wheel_s", "normal_force", "xi", "eta", "phi", "contact_angle", "yaw",
                 "roll")
# relative: the travel between two samples must be a whole number of elements within this (one element between
# successive samples; more where samples are missing, which restarts the transient)
TRAVEL_TOLERANCE = 0.01


def check_travel(s, element_size: float) -> np.ndarray:
    """The number of elements (int array, len(s) - 1) travelled between successive samples at arc lengths ``s``
    (m); raises :class:`InputError` where a travel is not a whole number (>= 1) of ``element_size`` (m) within
    :data:`TRAVEL_TOLERANCE`: the histories were not recorded one element of travel apart."""
    steps = np.diff(np.asarray(s, dtype=float)) / element_size
    whole = np.maximum(np.round(steps), 1.0)
    bad = ~(np.abs(steps - whole) <= TRAVEL_TOLERANCE * whole)
    if bad.any():
        k = int(np.argmax(bad))
        raise InputError(f"the travel between contact samples {k} and {k + 1} (s = {s[k]:.4f} m) is "
                         f"{steps[k] * element_size * 1e3:.4f} mm, not a whole number of {element_size * 1e3:g} mm "
                         f"elements within {TRAVEL_TOLERANCE:.0%} ({int(bad.sum())} of {bad.size} samples): the "
                         "histories must be recorded once per element of travel")
    return whole.astype(np.int64)


def inclined_lateral(inclined_profile: Profile, u, beta: float) -> np.ndarray:
    """Lateral coordinate (m) in the inclined rail frame of the points with profile coordinate ``u`` (m) of the
    un-inclined profile: y = u cos(beta) - z(u) sin(beta), z(u) taken from the inclined profile to first order
    in beta (z_inclined(u) - u tan(beta)); the error is of order beta^2 |u| (0.02 mm at 35 mm, 1:40). Where u lies
    beyond the inclined profile's lateral range (the mesh's edge nodes on a steeply inclined rail) the height is
    taken at the range's end."""
    u = np.asarray(u, dtype=float)
    z = inclined_profile.height(np.clip(u, inclined_profile.lateral_min, inclined_profile.lateral_max)) \
        - u * math.tan(beta)
    return u * math.cos(beta) - z * math.sin(beta)


@dataclass(frozen=True)
class ReevaluationSettings:
    """Grid, material and geometry of the re-evaluation (SI units). No defaults: a study gives all of them
    (the dynamics' material, friction, wheel radius and rail inclination), so the re-evaluation cannot
    silently differ from the dynamics."""

    element_size: float                 # m, square elements; the travel per sample (checked)
    half_length: float                  # m, potential contact area -half_length ... +half_length along x
    half_width: float                   # m, across (in the contact plane)
    shear_modulus: float                # Pa
    poisson_ratio: float
    friction: float
    nominal_radius: float               # m, wheel radius at the taping line
    inclination: float                  # slope of the rail's inclination (0 for a canted profile)
    tolerance: float                    # relative, of the Kalker solver
    spin_offset: float                  # the spin term's lateral offset in the rolling step (-, CONTACT's FACPHI)

    def __post_init__(self):
        for name in ("element_size", "half_length", "half_width", "shear_modulus", "nominal_radius", "tolerance"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise InputError(f"re-evaluation setting {name} must be positive")
        problem = friction_problem(self.friction, "re-evaluation friction", frictionless=False)   # Archard needs work
        if problem:
            raise InputError(problem)
        if not (0 <= self.poisson_ratio < 0.5 and 0 <= self.inclination <= 0.1):
            raise InputError("re-evaluation needs 0 <= nu < 0.5 and inclination in [0, 0.1]")


@dataclass
class SequenceSummary:
    """What a re-evaluated sequence did: steps solved, skipped (``skipped_grid``: the patch reached the grid's
    edge, a profile's end or was too small for the grid; ``skipped_convergence``: the solver did not converge;
    ``skipped_no_force``: no normal force in the sample), totals."""

    steps: int = 0
    skipped: int = 0
    skipped_grid: int = 0
    skipped_convergence: int = 0
    skipped_no_force: int = 0
    mean_normal_force: float = 0.0
    mean_contact_elements: float = 0.0
    max_pressure: float = 0.0


def reevaluate_sequence(samples: dict, rail: RailSurface, wheel: Profile, settings: ReevaluationSettings,
                        on_step, mirror: bool = False, warm_up: int = 0) -> SequenceSummary:
    """Solve the samples of one contact (dict of equal-length arrays named as in :data:`SAMPLE_FIELDS`, time
    order, one element of travel apart: :func:`check_travel`) on ``rail`` (profile already inclined) and call
    ``on_step(result, x_centres, u_centres)`` per step with the :class:`contact.kalker.KalkerResult` and the rail
    coordinates (m) of its element centres.

    The first ``warm_up`` samples only build the transient's traction memory: they are solved, but go neither
    to ``on_step`` nor into the summary. A piece of a longer sequence that starts this way equals the whole
    sequence's steps (to the solver's tolerance) once every element in contact entered it after the piece's
    start, i.e. after the patch's length of rolling: the traction memory moves with the material, one element
    per step."""
    missing = [k for k in SAMPLE_FIELDS if k not in samples]
    if missing:
        raise InputError(f"contact samples lack {', '.join(missing)}")
    arrays = {k: np.asarray(samples[k], dtype=float) for k in SAMPLE_FIELDS}
    # the grid's centre across the rail (default the contact point): between the points of a two-point contact
    arrays["grid_u"] = np.asarray(samples.get("grid_u", arrays["rail_u"]), dtype=float)
    n = arrays["contact_x"].size
    if any(a.size != n for a in arrays.values()):
        raise InputError("contact sample arrays differ in length")
    elements = check_travel(arrays["s"], settings.element_size)
    s = settings
    grid = Grid.covering(-s.half_length, s.half_length, -s.half_width, s.half_width, s.element_size)
    solver = KalkerSolver(grid, s.shear_modulus, s.poisson_ratio, s.friction, tol=s.tolerance,
                          spin_offset=s.spin_offset)
    run = solver.transient()
    beta = math.atan(s.inclination)
    sign = -1.0 if mirror else 1.0
    summary = SequenceSummary()
    force_sum = elements_sum = 0.0
    base = rail.profile
    previous_x = arrays["contact_x"][0] if n else 0.0
    # per-sample geometry in one vectorised call each: the contact and grid points in the inclined rail frame,
    # the wheel's rolling radius at its contact point
    with np.errstate(invalid="ignore"):              # samples without contact may carry NaN positions
        lateral = inclined_lateral(base, np.concatenate([arrays["rail_u"], arrays["grid_u"]]), beta)
        radii = s.nominal_radius + wheel.height_slope(arrays["wheel_s"])[0]
    warm_up = max(0, int(warm_up))
    for k in range(n):
        counted = k >= warm_up
        normal = arrays["normal_force"][k]
        if not (normal > 0 and math.isfinite(normal)):
            summary.skipped += counted
            summary.skipped_no_force += counted
            run = solver.transient()
            continue
        s_c, x_c = arrays["wheel_s"][k], arrays["contact_x"][k]
        # the contact point in the inclined rail frame, and the wheel placed so its profile point S_c is above it
        g_u = arrays["grid_u"][k]
        y_c, y_g = lateral[k], lateral[n + k]
        # a rolled wheel's profile point S at the bottom sits at c_y + S cos(roll) + r(S) sin(roll)
        roll = sign * arrays["roll"][k]
        radius = float(radii[k])
        pose = WheelPose((x_c, y_c - s_c * math.cos(roll) - radius * math.sin(roll), s.nominal_radius + 0.05),
                         sign * arrays["yaw"][k], roll)
        if k > 0 and (elements[k - 1] > 1 or abs(x_c - previous_x) > 1.5 * s.element_size):
            run = solver.transient()         # a gap in the samples: the traction memory no longer applies
        previous_x = x_c
        angle = arrays["contact_angle"][k]
        try:
            h = undeformed_distance(rail, wheel, s.nominal_radius, pose, grid, (x_c, y_g), angle, outside=0.01,
                                    fast=True)
            h = h - h.min()
            creep = (arrays["xi"][k], sign * arrays["eta"][k], sign * arrays["phi"][k])
            res = run.step(h, normal, creep)
        except (ContactGridError, ConvergenceError) as exc:
            # the patch does not fit the grid, or the solver did not converge: the step is left out (counted
            # by kind) and the transient starts afresh at the next step; any other error stops the run
            summary.skipped += counted
            if isinstance(exc, ConvergenceError):
                summary.skipped_convergence += counted
            else:
                summary.skipped_grid += counted
            run = solver.transient()
            continue
        if not counted:
            continue
        x_centres = x_c + grid.x
        u_centres = g_u + grid.y * math.cos(angle)
        on_step(res, x_centres, u_centres)
        summary.steps += 1
        force_sum += res.normal_force
        elements_sum += float(np.count_nonzero(res.pressure > 0))
        summary.max_pressure = max(summary.max_pressure, float(res.pressure.max()))
    if summary.steps:
        summary.mean_normal_force = force_sum / summary.steps
        summary.mean_contact_elements = elements_sum / summary.steps
    return summary
