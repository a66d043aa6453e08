"""Moving track model under one wheelset: rails, rail pads, sleeper and ballast as masses, springs and dampers.

Layout (after the seed thesis, fig. 3.2, and the moving-track models it cites): per wheelset one sleeper body
with vertical, lateral and roll motion on the ballast, and two rail bodies, each moving vertically and
laterally on its rail pad above the sleeper. The bending stiffness of the continuous rail, which a moving model
cannot represent, is an undamped spring from each rail to the ground (the thesis' "added undamped connection").
The left rail is at y = +rail_half_distance from the track centre (y to the left, as the wheelset's wheels and the
wheel-rail element's side 0), the right rail at -rail_half_distance, the ballast support at +/- ballast_half_width.

Degrees of freedom: z_rail_left, z_rail_right, z_sleeper, roll_sleeper ("vertical set"); y_rail_left,
y_rail_right, y_sleeper ("lateral set"). The sets are coupled through the sleeper's roll: the rails' lateral
loads act at the rail head, ``rail_height`` above the rail seat, which lies ``sleeper_seat_height`` above the
sleeper's roll axis, so a lateral load at the head rolls the sleeper and moves both rails vertically. (The
thesis' coupled modes near 185 Hz include "lateral, vertical and rotational vibration of the sleeper",
section 4.2.2.) Here the lever acts on the track's modes in which the sleeper moves, the sleeper's roll at
117 Hz and the rails' in-phase lateral mode at 225 Hz, and not on the rails' antiphase lateral mode at 185 Hz,
in which the sleeper rests. Simplifications: the rail is clamped in roll to the sleeper (its own roll on the
pad is not modelled; its lateral compliance at the head is lumped into the lateral pad, which is chosen to
reproduce the measured lateral receptance, see :class:`TrackParameters`); the rail's mass is lumped at the
head and its roll inertia left out (about 5 % of the sleeper's); the vertical wheel load acts on the rail's
axis, so the moment of its lateral offset on the head is left out (at the low rail's crown contact a few per
cent of the lateral load's moment: 0.23 against 6.3 kN m in the reference study, ``docs/validation.md``).
With both heights 0 the sets are uncoupled.

The direct receptance H = u / F at a rail (m/N, complex) follows from (K - w^2 M + i w C) u = F. Parameters
live in one place, :class:`TrackParameters`; :func:`calibrate` fits them to a measured receptance (magnitude
and phase) with scipy's least squares, as the thesis did with particle swarm optimisation (50-600 Hz).
Default values (the reference curve; the thesis' measured receptances are published only as a figure, so
each value's basis is given in :class:`TrackParameters`): vertical pad and ballast damping from Zhai et al.
(JSV 270, 2004) as listed in ``../shared/reference/vehicle_track.md``; the vertical ballast stiffness and the
lateral pad are chosen to reproduce what the thesis reports for the reference curve's track.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace

import numpy as np

from contact.errors import InputError


@dataclass(frozen=True)
class TrackParameters:
    """Moving-track parameters (SI units: kg, kg m^2, N/m, N s/m, m).

    Basis of the defaults (the reference curve of the seed thesis, Stockholm metro):

    * ``ballast_stiffness_vertical`` 55 MN/m per rail seat: chosen so that the P2 resonance of the vehicle-track
      system with rigid wheelsets lies at about 50 Hz, as the thesis reports for this track (section 4.3.1):
      ``corrsim modes coupled --rigid`` gives the leading wheelset's bounce on the track at 49.5 Hz and its roll
      at 54.2 Hz (50.8 and 52.5 Hz without the lateral lever below; Zhai's 137.75 MN/m gave 59 Hz). Within the
      range of ballast stiffness per sleeper end in the literature (about 20-200 MN/m).
    * ``pad_stiffness_lateral`` 73 MN/m and ``pad_damping_lateral`` 7 kN s/m: chosen to reproduce the poorly
      damped peak of the reference curve's measured lateral receptance near 185 Hz (thesis fig. 3.3b and
      section 4.3.2): the rails' lateral mode on their pads lies at 184.9 Hz with 5 % of critical damping
      (the earlier assumed 40 MN/m and 50 kN s/m gave modes at 142 and 170 Hz with 47 and 60 %).
    * vertical pad stiffness and damping, ballast damping, sleeper mass: Zhai et al. (JSV 270, 2004).
    * rail mass (the rail moving with one wheel), sleeper roll inertia, lateral ballast and the rail-to-ground
      springs (the continuous rail's bending stiffness, undamped as in the thesis): assumptions of this model.
      The lateral ballast decides a result: it sets the coupled mode near 75 Hz (track lateral motion with the
      wheelset's first symmetric bending and antisymmetric torsion), and the growth of the band that the
      leading wheelset's wear grows fastest in the reference study (10-10.6 cm, 79-83 Hz at 30 km/h) follows
      that mode: +0.47, +0.62 and +0.74 dB per iteration at 30, 50 and 80 MN/m (modes at 66.7, 74.2 and
      83.2 Hz; ``docs/validation.md``, one-iteration parameter study with the car held at 30 km/h). A
      measured lateral receptance below 100 Hz would fix it (:func:`calibrate`).
    * ``rail_height`` 0.155 m: the 50E3 rail's height (``../shared/reference/rail_50E3.md``); the contact
      forces act at the head top. ``sleeper_seat_height`` 0.10 m: assumed, half the depth of a concrete
      monoblock sleeper at the rail seat (about 0.2 m) with the pad; the sleeper's roll axis is taken at its
      centroid and the lateral ballast to act there. The two set the lever, 0.255 m, by which a lateral load at
      the head rolls the sleeper: the rail's vertical displacement under a lateral load is then 7 % (85 Hz) to
      38 % (220 Hz) of that under the same vertical load over 50-230 Hz (``corrsim track receptance``; tested
      at 185-230 Hz). Geometry, not calibrated, but not certain either: were the lateral ballast to act at the
      sleeper's base, 0.1 m lower, the cross receptance would be up to 70 % larger. ``rail_height`` belongs to
      the rail: give 0.172 for 60E1. Both 0 uncouple the vertical and lateral sets.
    """

    rail_mass: float = 60.0                  # effective rail mass per rail moving with the wheel
    sleeper_mass: float = 251.0              # whole sleeper (Zhai: 125.5 kg per half)
    sleeper_roll_inertia: float = 80.0       # about the track axis
    pad_stiffness_vertical: float = 65e6     # per rail (Zhai)
    pad_damping_vertical: float = 75e3
    pad_stiffness_lateral: float = 73e6      # lateral receptance peak near 185 Hz (thesis fig. 3.3b)
    pad_damping_lateral: float = 7e3
    ballast_stiffness_vertical: float = 55e6       # per rail seat: P2 at about 50 Hz (thesis 4.3.1)
    ballast_damping_vertical: float = 58.8e3
    ballast_stiffness_lateral: float = 50e6        # whole sleeper, assumption
    ballast_damping_lateral: float = 40e3
    rail_ground_stiffness_vertical: float = 20e6   # rail bending, undamped (thesis)
    rail_ground_stiffness_lateral: float = 8e6
    rail_half_distance: float = 0.75
    ballast_half_width: float = 0.75
    rail_height: float = 0.155               # head top above the rail seat (50E3)
    sleeper_seat_height: float = 0.10        # rail seat above the sleeper's roll axis, assumption

    def __post_init__(self):
        for f in fields(self):
            problem = parameter_problem(f.name, getattr(self, f.name))
            if problem:
                raise InputError(f"track parameter {f.name} {problem}")

    def to_dict(self) -> dict:
        return asdict(self)


# lengths that may be 0 (no lever: the vertical and lateral sets uncouple); every other parameter must be > 0
LEVER_LENGTHS = ("rail_height", "sleeper_seat_height")

# the coordinates of :func:`track_matrices`, in order; the first four are the vertical set
COORDINATES = ("z_rail_left", "z_rail_right", "z_sleeper", "roll_sleeper", "y_rail_left", "y_rail_right",
               "y_sleeper")
N_VERTICAL = 4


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


def vertical_matrices(p: TrackParameters):
    """M, C, K of the vertical set [z_rail_left, z_rail_right, z_sleeper, roll_sleeper]."""
    l, b = p.rail_half_distance, p.ballast_half_width
    M = np.diag([p.rail_mass, p.rail_mass, p.sleeper_mass, p.sleeper_roll_inertia])

    def assemble(k_pad, k_ballast, k_ground):
        K = np.zeros((4, 4))
        # rail pads between rail i and the sleeper point at y_i = +l (left), -l (right): z_s + y_i roll
        for i, y in ((0, l), (1, -l)):
            t = np.zeros(4)
            t[i], t[2], t[3] = 1.0, -1.0, -y
            K += k_pad * np.outer(t, t)
            K[i, i] += k_ground
        for y in (-b, b):  # ballast under the two rail seats
            t = np.zeros(4)
            t[2], t[3] = 1.0, y
            K += k_ballast * np.outer(t, t)
        return K

    K = assemble(p.pad_stiffness_vertical, p.ballast_stiffness_vertical, p.rail_ground_stiffness_vertical)
    C = assemble(p.pad_damping_vertical, p.ballast_damping_vertical, 0.0)
    return M, C, K


def track_matrices(p: TrackParameters):
    """M, C, K (7 x 7) of the whole track in :data:`COORDINATES`: the vertical set of
    :func:`vertical_matrices` and the lateral set, coupled by the lateral pad's lever about the sleeper's roll
    axis. A roll (about the travelling direction, + lifting the +y rail, as in :func:`vertical_matrices`)
    moves a point at height e above the axis by -e roll laterally; the rail seat is at sleeper_seat_height and
    the rail, clamped in roll to the sleeper, carries the head rail_height higher. So the pad's lateral
    deflection is y_rail - y_sleeper + (rail_height + sleeper_seat_height) roll_sleeper."""
    n, v = len(COORDINATES), N_VERTICAL
    M, C, K = (np.zeros((n, n)) for _ in range(3))
    M[:v, :v], C[:v, :v], K[:v, :v] = vertical_matrices(p)
    M[v:, v:] = np.diag([p.rail_mass, p.rail_mass, p.sleeper_mass])
    lever = p.rail_height + p.sleeper_seat_height
    for rail in (4, 5):
        t = np.zeros(n)
        t[rail], t[6], t[3] = 1.0, -1.0, lever
        K += p.pad_stiffness_lateral * np.outer(t, t)
        C += p.pad_damping_lateral * np.outer(t, t)
        K[rail, rail] += p.rail_ground_stiffness_lateral
    K[6, 6] += p.ballast_stiffness_lateral
    C[6, 6] += p.ballast_damping_lateral
    return M, C, K


_DIRECTION_INDEX = {"vertical": 0, "lateral": 4}   # the left rail's coordinate in each direction


def _direction(direction: str) -> int:
    if direction not in _DIRECTION_INDEX:
        raise InputError(f"direction must be 'vertical' or 'lateral', got {direction!r}")
    return _DIRECTION_INDEX[direction]


def receptance(p: TrackParameters, frequencies, direction: str = "vertical", response: str | None = None):
    """Receptance (m/N, complex) of the left rail at the given frequencies (Hz): its displacement in
    ``response`` (default: ``direction``, the direct receptance) under a unit harmonic load in ``direction``
    ("vertical" or "lateral")."""
    f = np.asarray(frequencies, dtype=float)
    if np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise InputError("receptance frequencies must be positive")
    load, out = _direction(direction), _direction(response or direction)
    M, C, K = track_matrices(p)
    w = 2.0 * math.pi * f
    dyn = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    rhs = np.zeros((f.size, M.shape[0], 1), dtype=complex)
    rhs[:, load, 0] = 1.0
    singular = InputError("the track parameters make the track singular (no finite receptance): check their sizes")
    try:
        with np.errstate(all="ignore"):
            h = np.linalg.solve(dyn, rhs)[:, out, 0]
    except np.linalg.LinAlgError:
        raise singular from None
    if not np.all(np.isfinite(h)):
        raise singular
    return h


def _in_direction(shapes, mass_diagonal, direction: str):
    """Which mode shapes (columns) carry more than half their kinetic energy (M_ii |v_i|^2) in ``direction``'s
    set of coordinates."""
    energy = mass_diagonal[:, None] * np.abs(shapes) ** 2
    vertical = energy[:N_VERTICAL].sum(axis=0) / energy.sum(axis=0)
    return vertical > 0.5 if direction == "vertical" else vertical <= 0.5


def natural_frequencies(p: TrackParameters, direction: str = "vertical"):
    """Undamped natural frequencies (Hz) of the track's modes that lie mostly (by kinetic energy) in
    ``direction``'s set, sorted; with the sets uncoupled, those of the set alone."""
    from scipy.linalg import LinAlgError, eigh

    _direction(direction)
    M, _, K = track_matrices(p)
    try:
        w2, shapes = eigh(K, M)
    except (LinAlgError, ValueError):
        raise InputError("the track parameters make the track singular (no modes): check their sizes") from None
    keep = _in_direction(shapes, np.diag(M), direction)
    return np.sort(np.sqrt(np.abs(w2[keep]))) / (2 * math.pi)


def damped_modes(p: TrackParameters, direction: str = "vertical"):
    """Damped modes of the track that lie mostly in ``direction``'s set: natural frequencies |lambda| / 2 pi
    (Hz) and damping ratios -Re(lambda) / |lambda| of the oscillating eigenvalues of (M s^2 + C s + K) u = 0,
    sorted by frequency."""
    _direction(direction)
    M, C, K = track_matrices(p)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, vectors = np.linalg.eig(A)
    keep = (lam.imag > 1e-9) & _in_direction(vectors[:n], np.diag(M), direction)
    lam = lam[keep]
    lam = lam[np.argsort(np.abs(lam))]
    return np.abs(lam) / (2 * math.pi), -lam.real / np.abs(lam)


CALIBRATED = ("rail_mass", "sleeper_mass", "pad_stiffness_vertical", "pad_damping_vertical",
              "ballast_stiffness_vertical", "ballast_damping_vertical", "rail_ground_stiffness_vertical",
              "pad_stiffness_lateral", "pad_damping_lateral", "ballast_stiffness_lateral",
              "ballast_damping_lateral", "rail_ground_stiffness_lateral")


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
    used = [n for n in names if (vertical is not None or "vertical" not in n)
            and (lateral is not None or "lateral" not in n)]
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

    try:
        df = pd.read_csv(path, comment="#")
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read receptance file {path}: {exc}") from None
    cols = {c.strip().lower(): c for c in df.columns}
    if "frequency" not in cols:
        raise InputError(f"{path}: needs a 'frequency' column (Hz)")

    def numbers(column):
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
