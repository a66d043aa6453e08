"""Moving track model under one wheelset: rails, rail pads, sleeper and ballast as masses, springs and dampers.

Layout (after the seed thesis, fig. 3.2, and the moving-track models it cites): per wheelset one sleeper body
with vertical, lateral and roll motion on the ballast, and two rail bodies, each moving vertically and
laterally on its rail pad above the sleeper. The bending stiffness of the continuous rail, which a moving model
cannot represent, is an undamped spring from each rail to the ground (the thesis' "added undamped connection").
Rails are at y = +/- rail_half_distance from the track centre, the ballast support at +/- ballast_half_width.

Degrees of freedom (vertical set): z_rail_left, z_rail_right, z_sleeper, roll_sleeper;
(lateral set): y_rail_left, y_rail_right, y_sleeper. The two sets are uncoupled here (the lateral load acts at
the rail head, whose height above the pad is neglected).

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
      ``corrsim modes coupled --rigid`` gives the leading wheelset's bounce on the track at 50.8 Hz and its roll
      at 52.5 Hz (Zhai's 137.75 MN/m gave 59 Hz). Within the range of ballast stiffness per sleeper end in the
      literature (about 20-200 MN/m).
    * ``pad_stiffness_lateral`` 73 MN/m and ``pad_damping_lateral`` 7 kN s/m: chosen to reproduce the poorly
      damped peak of the reference curve's measured lateral receptance near 185 Hz (thesis fig. 3.3b and
      section 4.3.2): the rails' lateral mode on their pads lies at 184.9 Hz with 5 % of critical damping
      (the earlier assumed 40 MN/m and 50 kN s/m gave modes at 142 and 170 Hz with 47 and 60 %).
    * vertical pad stiffness and damping, ballast damping, sleeper mass: Zhai et al. (JSV 270, 2004).
    * rail mass (the rail moving with one wheel), sleeper roll inertia, lateral ballast and the rail-to-ground
      springs (the continuous rail's bending stiffness, undamped as in the thesis): assumptions of this model.
      The lateral ballast decides a result: it sets the coupled mode near 75 Hz (track lateral motion with the
      wheelset's first symmetric bending and antisymmetric torsion), and the band that the leading
      wheelset's wear grows fastest in the reference study lies 12-16 % above that mode's frequency: 10 cm at
      50 MN/m, 10.6 and 8.9 cm at 30 and 80 MN/m (``docs/validation.md``, one-iteration parameter study; the
      rail's dominant band after that iteration: 10, 10 and 7.9 cm). A measured lateral receptance below 100 Hz
      would fix it (:func:`calibrate`).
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

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(f"track parameter {f.name} must be positive, got {v}")

    def to_dict(self) -> dict:
        return asdict(self)


def vertical_matrices(p: TrackParameters):
    """M, C, K of the vertical set [z_rail_left, z_rail_right, z_sleeper, roll_sleeper]."""
    l, b = p.rail_half_distance, p.ballast_half_width
    M = np.diag([p.rail_mass, p.rail_mass, p.sleeper_mass, p.sleeper_roll_inertia])

    def assemble(k_pad, k_ballast, k_ground):
        K = np.zeros((4, 4))
        # rail pads between rail i and the sleeper point at y_i = -l (left), +l (right): z_s + y_i roll
        for i, y in ((0, -l), (1, l)):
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


def lateral_matrices(p: TrackParameters):
    """M, C, K of the lateral set [y_rail_left, y_rail_right, y_sleeper]."""
    M = np.diag([p.rail_mass, p.rail_mass, p.sleeper_mass])

    def assemble(k_pad, k_ballast, k_ground):
        K = np.zeros((3, 3))
        for i in (0, 1):
            t = np.zeros(3)
            t[i], t[2] = 1.0, -1.0
            K += k_pad * np.outer(t, t)
            K[i, i] += k_ground
        K[2, 2] += k_ballast
        return K

    K = assemble(p.pad_stiffness_lateral, p.ballast_stiffness_lateral, p.rail_ground_stiffness_lateral)
    C = assemble(p.pad_damping_lateral, p.ballast_damping_lateral, 0.0)
    return M, C, K


def receptance(p: TrackParameters, frequencies, direction: str = "vertical"):
    """Direct receptance (m/N, complex) at the left rail in ``direction`` ("vertical" or "lateral") at the
    given frequencies (Hz)."""
    f = np.asarray(frequencies, dtype=float)
    if np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise InputError("receptance frequencies must be positive")
    if direction == "vertical":
        M, C, K = vertical_matrices(p)
    elif direction == "lateral":
        M, C, K = lateral_matrices(p)
    else:
        raise InputError(f"direction must be 'vertical' or 'lateral', got {direction!r}")
    w = 2.0 * math.pi * f
    dyn = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    rhs = np.zeros((f.size, M.shape[0], 1), dtype=complex)
    rhs[:, 0, 0] = 1.0
    return np.linalg.solve(dyn, rhs)[:, 0, 0]


def natural_frequencies(p: TrackParameters, direction: str = "vertical"):
    """Undamped natural frequencies (Hz) of a track set."""
    M, _, K = vertical_matrices(p) if direction == "vertical" else lateral_matrices(p)
    w2 = np.linalg.eigvals(np.linalg.solve(M, K))
    return np.sort(np.sqrt(np.abs(w2.real))) / (2 * math.pi)


def damped_modes(p: TrackParameters, direction: str = "vertical"):
    """Damped modes of a track set: natural frequencies |lambda| / 2 pi (Hz) and damping ratios -Re(lambda) /
    |lambda| of the oscillating eigenvalues of (M s^2 + C s + K) u = 0, sorted by frequency."""
    M, C, K = vertical_matrices(p) if direction == "vertical" else lateral_matrices(p)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 1e-9]
    order = np.argsort(np.abs(lam))
    lam = lam[order]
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
    f = df[cols["frequency"]].to_numpy(float)
    out = []
    for d in ("vertical", "lateral"):
        mag, ph = cols.get(f"{d}_magnitude"), cols.get(f"{d}_phase")
        if mag is None and ph is None:
            out.append(None)
            continue
        if mag is None or ph is None:
            raise InputError(f"{path}: {d} receptance needs both {d}_magnitude and {d}_phase")
        m, a = df[mag].to_numpy(float), df[ph].to_numpy(float)
        if not (np.all(np.isfinite(m)) and np.all(m > 0) and np.all(np.isfinite(a))):
            raise InputError(f"{path}: {d} receptance must be positive magnitudes and finite phases")
        out.append(m * np.exp(1j * np.radians(a)))
    if out[0] is None and out[1] is None:
        raise InputError(f"{path}: no vertical_* or lateral_* receptance columns")
    if not (np.all(np.isfinite(f)) and np.all(f > 0)):
        raise InputError(f"{path}: frequencies must be positive")
    return f, out[0], out[1]
