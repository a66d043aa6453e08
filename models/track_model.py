"""Moving track model under one wheelset: rails, rail pads, sleeper and ballast as masses, springs and dampers.

Layout (after the seed thesis, fig. 3.2, and the moving-track models of the multibody packages it cites): per
wheelset one sleeper body with vertical, lateral and roll motion on the ballast, and two rail bodies, each with
vertical, lateral and roll motion on its rail pad above the sleeper. The bending and torsion of the continuous
rail, which a moving model cannot represent, are undamped springs from each rail to the ground (the thesis'
"added undamped connection"). The left rail is at y = +rail_half_distance from the track centre (y to the left,
as the wheelset's wheels and the wheel-rail element's side 0), the right rail at -rail_half_distance, the ballast
support at +/- ballast_half_width.

Degrees of freedom (:data:`COORDINATES`): z_rail_left, z_rail_right, z_sleeper, roll_sleeper ("vertical set");
y_rail_left, y_rail_right, y_sleeper ("lateral set"); roll_rail_left, roll_rail_right (the rails' roll, coupled
to the sleeper's roll by the pad and, through the lever lengths, to the lateral set). A rail's coordinates are
the displacements of its centroid, ``rail_centroid_height`` above the rail seat, and its roll about it (a
roll + about the travelling direction lifts the +y side: a point at height e above the axis moves by -e roll
laterally, a point at lateral offset d by +d roll vertically), so the mass matrix is diagonal. The rail rests
on its pad at the seat: the pad's vertical springs spread over the seat width w roll it with k_z w^2 / 12, and
its lateral (shear) spring acts at the seat, c below the centroid. The sleeper's rail seats lie
``sleeper_seat_height`` above its roll axis, where the lateral ballast acts. So a lateral load on the head rolls
the rail on its pad (the largest compliance at the head) and, through the pad, rolls the sleeper and moves both
rails vertically (the thesis' coupled modes near 185 Hz include "lateral, vertical and rotational vibration of
the sleeper", section 4.2.2); a vertical load off the rail's axis rolls the rail too.

The receptance H = u / F at a rail (m/N, complex) follows from (K - w^2 M + i w C) u = F, with the load and the
response taken where a wheel touches: a lateral load at the head top, a vertical load at a lateral offset from
the rail's axis (:func:`receptance`). Parameters live in one place, :class:`TrackParameters`; :func:`calibrate`
fits them to a measured receptance (magnitude and phase) with scipy's least squares, as the thesis did with
particle swarm optimisation (50-600 Hz). Each default's basis is given in :class:`TrackParameters`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from contact.errors import InputError

# sleeper spacing (m) over which the continuous rail spreads its roll (Zhai et al., JSV 270, 2004: 0.6 m) and the
# steel's shear modulus (Pa, as contact.hertz); the basis of the default roll restraint
SLEEPER_SPACING = 0.6
RAIL_SHEAR_MODULUS = 8.2e10


def section_parameters(name: str) -> dict:
    """The rail-section parameters (:data:`RAIL_SECTION_FIELDS`) of a built-in rail, from its outline."""
    from .rail_section import rail_section

    s = rail_section(name)
    return {"rail_height": s.height, "rail_centroid_height": float(s.centroid_height),
            "rail_seat_width": s.foot_width, "rail_area": float(s.area), "rail_polar_moment": float(s.polar_moment)}


_REFERENCE_RAIL = section_parameters("50E3")


@dataclass(frozen=True)
class TrackParameters:
    """Moving-track parameters (SI units: kg, kg m^2, N/m, N s/m, N m/rad, m, m^2, m^4).

    Basis of the defaults (the reference curve of the seed thesis, Stockholm metro, 50E3 rails):

    * the rail's section, ``rail_height`` (head top above the seat), ``rail_centroid_height``,
      ``rail_seat_width`` (the foot), ``rail_area`` and ``rail_polar_moment`` (about the centroid): the 50E3
      rail, computed from its EN 13674-1 outline (:mod:`models.rail_section`; 60E1's computed values are
      within 0.7 % of those the standard tabulates). A study takes them from its rail profile
      (:func:`corrsim.study.config.with_rail_section`). The rail's roll inertia is ``rail_mass`` x polar moment / area
      (the same length of rail as its mass), and its pad's roll stiffness and damping are the vertical ones
      x w^2 / 12 (vertical springs spread uniformly over the seat width w).
    * calibrated to the model properties the thesis reports (``corrsim track calibrate --targets thesis``, the
      targets in ``corrsim/data/thesis_targets.toml``, each with its thesis section; ``docs/validation.md``):
      ``ballast_stiffness_vertical`` 61.6 MN/m per rail seat (P2 with rigid wheelsets at 50 Hz, section
      4.2.2), ``pad_stiffness_lateral`` 133 MN/m and ``rail_ground_stiffness_roll`` 1.17 MN m/rad (the
      poorly damped lateral receptance peak at 185 Hz, fig. 3.3b, and the rigid-wheelset track modes there,
      figs. 4.6b-d), ``ballast_stiffness_lateral`` 139 MN/m (the first symmetric bending at 125 Hz with
      flexible wheelsets, fig. 4.7b). The four are fixed by the four targets (the fit's Jacobian has rank 4);
      ``pad_damping_lateral`` 11.9 kN s/m is left free by them (only the peak's damping below 0.1 bounds it):
      the value the fit ended at. The targets of figs. 4.7a (P2 with the first symmetric bending at 55 Hz) and
      4.7c-e (the 185 Hz modes with the first antisymmetric bending) are reached by no track of this model and
      are reported, not fitted. Before the calibration: 55 MN/m, 73 MN/m, 1.91e5 N m/rad, 50 MN/m, 7 kN s/m.
    * the rail's roll restraint: the continuous rail's torsion alone gives 1.91e5 N m/rad, a lower bound. A
      rail of torsional stiffness G J_t on pads of roll stiffness k_theta per sleeper spacing a resists a torque
      at one point with 2 sqrt(G J_t k_theta / a) (the torsion analogue of a beam on an elastic foundation);
      the pad under the wheel already gives k_theta, the rail to the ground the rest (:func:`roll_restraint`:
      J_t 1.57e-6 m^4 for 50E3 by Prandtl's stress function, :func:`models.rail_section.torsion_constant`,
      G 82 GPa, a 0.6 m, the pad's 95.8 kN m/rad). The calibrated 1.17 MN m/rad is 6.1 times that: the
      fastening clips and the pad's load-dependent contact across the seat, left out of both, restrain the
      roll too; no public value was found to check it against.
    * vertical pad stiffness and damping, ballast damping, sleeper mass: Zhai et al. (JSV 270, 2004).
    * rail mass (the rail moving with one wheel), sleeper roll inertia and the vertical and lateral
      rail-to-ground springs (the continuous rail's bending, undamped as in the thesis): assumptions of this
      model, left out of the calibration.
    * ``sleeper_seat_height`` 0.10 m: assumed, half the depth of a concrete monoblock sleeper at the rail seat
      (about 0.2 m) with the pad; the sleeper's roll axis is taken at its centroid and the lateral ballast to
      act there. Geometry, not calibrated. The lever lengths (``rail_height``, ``rail_centroid_height``,
      ``sleeper_seat_height``) may be 0: all three 0 uncouple the lateral set from the vertical set and the
      rails' roll (which the pad's roll always ties to the sleeper's).
    """

    rail_mass: float = 60.0                  # effective rail mass per rail moving with the wheel
    sleeper_mass: float = 251.0              # whole sleeper (Zhai: 125.5 kg per half)
    sleeper_roll_inertia: float = 80.0       # about the track axis
    pad_stiffness_vertical: float = 65e6     # per rail (Zhai)
    pad_damping_vertical: float = 75e3
    pad_stiffness_lateral: float = 1.33e8    # calibrated (thesis targets)
    pad_damping_lateral: float = 1.19e4      # left free by the targets
    ballast_stiffness_vertical: float = 6.16e7     # per rail seat, calibrated (thesis targets)
    ballast_damping_vertical: float = 58.8e3
    ballast_stiffness_lateral: float = 1.39e8      # whole sleeper, calibrated (thesis targets)
    ballast_damping_lateral: float = 40e3
    rail_ground_stiffness_vertical: float = 20e6   # rail bending, undamped (thesis)
    rail_ground_stiffness_lateral: float = 8e6
    rail_ground_stiffness_roll: float = 1.17e6     # calibrated; the rail's torsion alone: 1.91e5
    rail_half_distance: float = 0.75
    ballast_half_width: float = 0.75
    rail_height: float = _REFERENCE_RAIL["rail_height"]                    # 0.155 m: head top above the seat
    rail_centroid_height: float = _REFERENCE_RAIL["rail_centroid_height"]  # 0.0757 m above the seat
    rail_seat_width: float = _REFERENCE_RAIL["rail_seat_width"]            # 0.133 m: the foot
    rail_area: float = _REFERENCE_RAIL["rail_area"]                        # 63.6 cm^2
    rail_polar_moment: float = _REFERENCE_RAIL["rail_polar_moment"]        # 2409 cm^4 about the centroid
    sleeper_seat_height: float = 0.10        # rail seat above the sleeper's roll axis, assumption

    def __post_init__(self):
        for f in fields(self):
            problem = parameter_problem(f.name, getattr(self, f.name))
            if problem:
                raise InputError(f"track parameter {f.name} {problem}")
        if self.rail_centroid_height > self.rail_height:
            raise InputError(f"track parameter rail_centroid_height ({self.rail_centroid_height} m) must not lie "
                             f"above the head (rail_height {self.rail_height} m)")

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def rail_roll_inertia(self) -> float:
        """Roll inertia of the rail about its centroid (kg m^2): its mass times polar moment / area."""
        return self.rail_mass * self.rail_polar_moment / self.rail_area

    @property
    def pad_stiffness_roll(self) -> float:
        """The pad's roll stiffness (N m/rad): vertical stiffness x seat width^2 / 12 (uniform pad)."""
        return self.pad_stiffness_vertical * self.rail_seat_width**2 / 12.0

    @property
    def pad_damping_roll(self) -> float:
        """The pad's roll damping (N m s/rad): vertical damping x seat width^2 / 12."""
        return self.pad_damping_vertical * self.rail_seat_width**2 / 12.0


# the section of a rail, which a study takes from its rail profile
RAIL_SECTION_FIELDS = ("rail_height", "rail_centroid_height", "rail_seat_width", "rail_area", "rail_polar_moment")
# lengths that may be 0 (no lever: the vertical and lateral sets uncouple); every other parameter must be > 0
LEVER_LENGTHS = ("rail_height", "rail_centroid_height", "sleeper_seat_height")

# the coordinates of :func:`track_matrices`, in order (the sets they belong to: :data:`SETS`)
COORDINATES = ("z_rail_left", "z_rail_right", "z_sleeper", "roll_sleeper", "y_rail_left", "y_rail_right",
               "y_sleeper", "roll_rail_left", "roll_rail_right")
# per side (0 left, 1 right): the rail's (vertical, lateral, roll) coordinates
RAIL_COORDINATES = ((0, 4, 7), (1, 5, 8))


def roll_restraint(pad_stiffness_vertical: float, rail_seat_width: float, torsion_constant: float,
                   shear_modulus: float = RAIL_SHEAR_MODULUS, spacing: float = SLEEPER_SPACING) -> float:
    """Rail-to-ground roll stiffness (N m/rad) from the continuous rail's torsion: 2 sqrt(G J_t k / a) - k,
    with k the pad's roll stiffness (see :class:`TrackParameters`)."""
    k = pad_stiffness_vertical * rail_seat_width**2 / 12.0
    return 2.0 * math.sqrt(shear_modulus * torsion_constant * k / spacing) - k


def parameter_problem(name: str, value) -> str | None:
    """What is wrong with a track parameter's value (``None`` if nothing): every parameter is a finite number,
    above 0, or at least 0 for the lever lengths."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return f"must be a number, got {value!r}"
    if name in LEVER_LENGTHS:
        return None if math.isfinite(v) and v >= 0 else f"must be at least 0, got {value}"
    return None if math.isfinite(v) and v > 0 else f"must be positive, got {value}"


def _springs(p: TrackParameters):
    """Every spring and damper of the track as (deflection vector over :data:`COORDINATES`, stiffness,
    damping)."""
    n = len(COORDINATES)
    out = []

    def vec(**entries):
        t = np.zeros(n)
        for name, value in entries.items():
            t[COORDINATES.index(name)] = value
        return t

    l, b, c, s = p.rail_half_distance, p.ballast_half_width, p.rail_centroid_height, p.sleeper_seat_height
    for side, y in (("left", l), ("right", -l)):
        # pad, vertical: the rail's seat (below its centroid) against the sleeper's seat at lateral y
        out.append((vec(**{f"z_rail_{side}": 1.0, "z_sleeper": -1.0, "roll_sleeper": -y}),
                    p.pad_stiffness_vertical, p.pad_damping_vertical))
        # pad, roll: the rail's roll against the sleeper's
        out.append((vec(**{f"roll_rail_{side}": 1.0, "roll_sleeper": -1.0}), p.pad_stiffness_roll,
                    p.pad_damping_roll))
        # pad, lateral (shear) at the seat: the rail's seat moves y + c roll, the sleeper's seat y_s - s roll_s
        out.append((vec(**{f"y_rail_{side}": 1.0, f"roll_rail_{side}": c, "y_sleeper": -1.0, "roll_sleeper": s}),
                    p.pad_stiffness_lateral, p.pad_damping_lateral))
        # the continuous rail to the ground (undamped)
        out.append((vec(**{f"z_rail_{side}": 1.0}), p.rail_ground_stiffness_vertical, 0.0))
        out.append((vec(**{f"y_rail_{side}": 1.0}), p.rail_ground_stiffness_lateral, 0.0))
        out.append((vec(**{f"roll_rail_{side}": 1.0}), p.rail_ground_stiffness_roll, 0.0))
    for y in (-b, b):          # ballast under the two rail seats
        out.append((vec(z_sleeper=1.0, roll_sleeper=y), p.ballast_stiffness_vertical, p.ballast_damping_vertical))
    out.append((vec(y_sleeper=1.0), p.ballast_stiffness_lateral, p.ballast_damping_lateral))
    return out


def track_matrices(p: TrackParameters):
    """M, C, K (9 x 9) of the track in :data:`COORDINATES` (see the module's description for the kinematics)."""
    n = len(COORDINATES)
    M = np.diag([p.rail_mass, p.rail_mass, p.sleeper_mass, p.sleeper_roll_inertia, p.rail_mass, p.rail_mass,
                 p.sleeper_mass, p.rail_roll_inertia, p.rail_roll_inertia])
    C, K = np.zeros((n, n)), np.zeros((n, n))
    for t, k, c in _springs(p):
        K += k * np.outer(t, t)
        C += c * np.outer(t, t)
    return M, C, K


def point_vector(p: TrackParameters, direction: str, side: int = 0, offset: float = 0.0) -> np.ndarray:
    """The generalized load of a unit force on rail ``side`` (0 left, 1 right), and equally the displacement
    there (reciprocity): ``"lateral"`` (+y) at the head top, ``"vertical"`` (up) at ``offset`` (m) from the
    rail's axis towards its field side (+u of the rail profile: +y on the left rail, -y on the right)."""
    z, y, roll = RAIL_COORDINATES[side]
    v = np.zeros(len(COORDINATES))
    if direction == "lateral":
        v[y], v[roll] = 1.0, -(p.rail_height - p.rail_centroid_height)
    elif direction == "vertical":
        v[z], v[roll] = 1.0, (offset if side == 0 else -offset)
    else:
        raise InputError(f"direction must be 'vertical' or 'lateral', got {direction!r}")
    return v


def receptance(p: TrackParameters, frequencies, direction: str = "vertical", response: str | None = None,
               offset: float = 0.0, side: int = 0):
    """Receptance (m/N, complex) of rail ``side`` (0 left) at the given frequencies (Hz): its displacement in
    ``response`` (default: ``direction``, the direct receptance) under a unit harmonic load in ``direction``,
    both where a wheel acts (:func:`point_vector`: lateral at the head top, vertical ``offset`` m off the rail's
    axis towards the field side)."""
    f = np.asarray(frequencies, dtype=float)
    if np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise InputError("receptance frequencies must be positive")
    load = point_vector(p, direction, side, offset)
    out = point_vector(p, response or direction, side, offset)
    M, C, K = track_matrices(p)
    singular = InputError("the track parameters make the track singular (no finite receptance): check their sizes")
    if not np.isfinite(K).all() or np.linalg.cond(K) > 1e14:
        raise singular
    w = 2.0 * math.pi * f
    dyn = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    rhs = np.broadcast_to(load.astype(complex)[None, :, None], (f.size, M.shape[0], 1))
    try:
        with np.errstate(all="ignore"):
            h = np.linalg.solve(dyn, rhs)[:, :, 0] @ out
    except np.linalg.LinAlgError:
        raise singular from None
    if not np.all(np.isfinite(h)):
        raise singular
    return h


def _direction(direction: str) -> str:
    if direction not in ("vertical", "lateral", "rail_roll"):
        raise InputError(f"direction must be 'vertical', 'lateral' or 'rail_roll', got {direction!r}")
    return direction


# kinetic-energy groups of the track's coordinates, for naming its modes
ENERGY_GROUPS = {"rails vertical": (0, 1), "sleeper vertical": (2,), "sleeper roll": (3,),
                 "rails lateral": (4, 5), "sleeper lateral": (6,), "rails roll": (7, 8)}


def _shares(shapes, mass_diagonal):
    """Per mode (column), its kinetic energy (M_ii |v_i|^2) share in each of :data:`ENERGY_GROUPS`."""
    energy = mass_diagonal[:, None] * np.abs(shapes) ** 2
    total = energy.sum(axis=0)
    return {g: energy[list(ix)].sum(axis=0) / total for g, ix in ENERGY_GROUPS.items()}


# the three sets of coordinates a mode is sorted into (by its largest kinetic-energy share)
SETS = {"vertical": ("rails vertical", "sleeper vertical", "sleeper roll"),
        "lateral": ("rails lateral", "sleeper lateral"), "rail_roll": ("rails roll",)}


def _in_direction(shapes, mass_diagonal, direction: str):
    """Which mode shapes (columns) belong to ``direction``'s set (:data:`SETS`): the set that carries the
    largest share of their kinetic energy (M_ii |v_i|^2)."""
    shares = _shares(shapes, mass_diagonal)
    per_set = np.array([sum(shares[g] for g in groups) for groups in SETS.values()])
    return np.argmax(per_set, axis=0) == list(SETS).index(direction)


def natural_frequencies(p: TrackParameters, direction: str = "vertical"):
    """Undamped natural frequencies (Hz) of the track's modes that belong to ``direction`` (by kinetic energy,
    :data:`SETS`: "vertical", "lateral" or "rail_roll"), sorted; with the sets uncoupled, those of the set
    alone."""
    from scipy.linalg import LinAlgError, eigh

    _direction(direction)
    M, _, K = track_matrices(p)
    try:
        w2, shapes = eigh(K, M)
    except (LinAlgError, ValueError):
        raise InputError("the track parameters make the track singular (no modes): check their sizes") from None
    keep = _in_direction(shapes, np.diag(M), direction)
    return np.sort(np.sqrt(np.abs(w2[keep]))) / (2 * math.pi)


def _damped(p: TrackParameters):
    M, C, K = track_matrices(p)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, vectors = np.linalg.eig(A)
    keep = lam.imag > 1e-9
    lam, vectors = lam[keep], vectors[:n, keep]
    order = np.argsort(np.abs(lam))
    return lam[order], vectors[:, order], np.diag(M)


def damped_modes(p: TrackParameters, direction: str = "vertical"):
    """Damped modes of the track that belong to ``direction`` (see :func:`natural_frequencies`): natural
    frequencies |lambda| / 2 pi (Hz) and damping ratios -Re(lambda) / |lambda| of the oscillating eigenvalues
    of (M s^2 + C s + K) u = 0, sorted by frequency."""
    _direction(direction)
    lam, vectors, mass = _damped(p)
    keep = _in_direction(vectors, mass, direction)
    lam = lam[keep]
    return np.abs(lam) / (2 * math.pi), -lam.real / np.abs(lam)


def track_modes(p: TrackParameters) -> list:
    """Every oscillating mode of the track alone: frequency (Hz), damping ratio, kinetic-energy share per
    group of :data:`ENERGY_GROUPS` (above 1 %), and its largest group as its name."""
    lam, vectors, mass = _damped(p)
    shares = _shares(vectors, mass)
    rows = []
    for r in range(lam.size):
        energy = {g: float(v[r]) for g, v in shares.items() if v[r] >= 0.01}
        rows.append({"frequency": float(abs(lam[r]) / (2 * math.pi)),
                     "damping_ratio": float(-lam[r].real / abs(lam[r])),
                     "name": max(energy, key=energy.get), "energy": energy})
    return rows


def receptance_peaks(p: TrackParameters, direction: str = "lateral", f_min: float = 10.0, f_max: float = 600.0,
                     points: int = 4000) -> list:
    """Local maxima of |H| of the direct receptance in ``direction`` on a log grid (Hz), largest first: each
    with its frequency, magnitude (m/N) and the damping ratio of the track mode nearest to it."""
    f = np.geomspace(f_min, f_max, points)
    h = np.abs(receptance(p, f, direction))
    inner = np.nonzero((h[1:-1] > h[:-2]) & (h[1:-1] >= h[2:]))[0] + 1
    modes = track_modes(p)
    out = []
    for i in inner[np.argsort(-h[inner])]:
        nearest = min(modes, key=lambda m: abs(m["frequency"] - f[i]))
        out.append({"frequency": float(f[i]), "magnitude": float(h[i]),
                    "damping_ratio": nearest["damping_ratio"], "mode": nearest["name"],
                    "mode_frequency": nearest["frequency"]})
    return out


CALIBRATED = ("rail_mass", "sleeper_mass", "pad_stiffness_vertical", "pad_damping_vertical",
              "ballast_stiffness_vertical", "ballast_damping_vertical", "rail_ground_stiffness_vertical",
              "pad_stiffness_lateral", "pad_damping_lateral", "ballast_stiffness_lateral",
              "ballast_damping_lateral", "rail_ground_stiffness_lateral", "rail_ground_stiffness_roll")


def fitted_names(vertical: bool, lateral: bool, names=CALIBRATED) -> list:
    """The parameters of ``names`` a receptance fit moves with a vertical and/or a lateral measurement: those of
    the directions measured (a parameter named for the other direction is kept)."""
    return [n for n in names if (vertical or "vertical" not in n) and (lateral or "lateral" not in n)]


def calibrate(frequencies, vertical=None, lateral=None, start: TrackParameters | None = None,
              names=CALIBRATED):
    """Fit track parameters to measured direct receptances (complex m/N at ``frequencies`` Hz).

    Least squares on log(H_model / H_measured) (magnitude and phase alike, so that every frequency weighs
    the same on a log scale), over log-parameters (positivity kept). Returns (TrackParameters, result).
    """
    from scipy.optimize import least_squares

    start = start or TrackParameters()
    f = np.asarray(frequencies, dtype=float)
    if vertical is None and lateral is None:
        raise InputError("calibration needs a vertical or a lateral receptance")
    used = fitted_names(vertical is not None, lateral is not None, names)
    # each frequency gives two values per measured direction (log magnitude and phase): a fit needs at least as
    # many values as parameters (fewer leave a parameter undetermined; the least-squares method refuses them)
    directions = (vertical is not None) + (lateral is not None)
    needed = math.ceil(len(used) / (2 * directions))
    if np.unique(f).size < needed:
        raise InputError(f"a receptance fit of {len(used)} track parameters needs at least {needed} frequencies "
                         f"(each gives a magnitude and a phase per direction, at least as many values as "
                         f"parameters), got {np.unique(f).size}")
    x0 = np.log([getattr(start, n) for n in used])

    def params(x):
        return replace(start, **{n: float(v) for n, v in zip(used, np.exp(x))})

    def residual(x):
        p = params(x)
        out = []
        for direction, measured in (("vertical", vertical), ("lateral", lateral)):
            if measured is None:
                continue
            r = np.log(receptance(p, f, direction) / np.asarray(measured))
            out += [r.real, r.imag]
        return np.concatenate(out)

    res = least_squares(residual, x0, method="lm", xtol=1e-12, ftol=1e-12, max_nfev=2000)
    return params(res.x), res


def read_receptance_csv(path):
    """Measured receptance file: columns frequency (Hz), then for vertical and/or lateral either magnitude
    (m/N) and phase (deg), as header names ``vertical_magnitude, vertical_phase, lateral_magnitude,
    lateral_phase``. Returns (frequencies, vertical or None, lateral or None) with complex receptances."""
    import pandas as pd

    from contact.files import check_input_file

    check_input_file(path, "receptance file", "table")
    try:
        df = pd.read_csv(path, comment="#")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read receptance file {path}: {exc}") from None
    cols = {c.strip().lower(): c for c in df.columns}
    if "frequency" not in cols:
        raise InputError(f"{path}: needs a 'frequency' column (Hz)")

    def numbers(column):
        # real numbers only: pandas reads True/False as booleans, which would pass as 1 and 0
        values = df[column]
        if values.dtype.kind == "b" or (values.dtype.kind == "O" and any(isinstance(v, (bool, np.bool_))
                                                                          for v in values)):
            raise InputError(f"{path}: column {column!r} holds values that are not numbers (True/False)")
        try:
            return df[column].to_numpy(float)
        except (TypeError, ValueError):
            raise InputError(f"{path}: column {column!r} holds values that are not numbers") from None

    f = numbers(cols["frequency"])
    out = []
    for d in ("vertical", "lateral"):
        mag, ph = cols.get(f"{d}_magnitude"), cols.get(f"{d}_phase")
        if mag is None and ph is None:
            out.append(None)
            continue
        if mag is None or ph is None:
            raise InputError(f"{path}: {d} receptance needs both {d}_magnitude and {d}_phase")
        m, a = numbers(mag), numbers(ph)
        if not (np.all(np.isfinite(m)) and np.all(m > 0) and np.all(np.isfinite(a))):
            raise InputError(f"{path}: {d} receptance must be positive magnitudes and finite phases")
        out.append(m * np.exp(1j * np.radians(a)))
    if out[0] is None and out[1] is None:
        raise InputError(f"{path}: no vertical_* or lateral_* receptance columns")
    if not (np.all(np.isfinite(f)) and np.all(f > 0)):
        raise InputError(f"{path}: frequencies must be positive")
    return f, out[0], out[1]
