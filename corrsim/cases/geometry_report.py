"""Contact geometry of a wheelset on a track, as rows and a readable table (``corrsim contact geometry``)."""

from __future__ import annotations

import math

import numpy as np

from contact import TrackSetup, rail_50e3, read_profile, wheel_s1002
from contact.geometry import SIDES, ContactGeometry, check_profile_orientation, equivalent_conicity

from corrsim.errors import ConfigError


def parse_range(text: str) -> np.ndarray:
    """``START:STOP:STEP`` (m) -> shifts from START to STOP inclusive; a single number gives one shift."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise ConfigError(f"shifts must be START:STOP:STEP in metres, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ConfigError(f"shifts must be finite numbers, got {text!r}")
    if len(values) == 1:
        return np.array(values)
    if len(values) != 3:
        raise ConfigError(f"shifts must be START:STOP:STEP in metres, got {text!r}")
    start, stop, step = values
    if step <= 0 or stop < start:
        raise ConfigError(f"shifts need STOP >= START and STEP > 0, got {text!r}")
    count = (stop - start) / step
    if not math.isfinite(count) or count > 1e5:
        raise ConfigError(f"shifts {text!r} give too many values; use a larger step")
    n = int(math.floor(count + 1e-9)) + 1
    return start + step * np.arange(n)


def build_setup(rail=None, wheel=None, inclination=None, gauge=1.435, flange_back=1.360,
                nominal_radius=0.4125, mirror_rail=False, mirror_wheel=False) -> TrackSetup:
    """TrackSetup from optional profile files (default S1002 on 50E3) and track dimensions (m); the inclination
    defaults to 1:40, or 0 for a rail file that says it is already canted."""
    rail_p = read_profile(rail, kind="rail", mirror=mirror_rail) if rail else rail_50e3()
    wheel_p = read_profile(wheel, kind="wheel", mirror=mirror_wheel) if wheel else wheel_s1002()
    if inclination is None:
        inclination = 0.0 if rail_p.canted else TrackSetup.inclination
    setup = TrackSetup(wheel=wheel_p, rail=rail_p, gauge=gauge, inclination=inclination,
                       flange_back=flange_back, nominal_radius=nominal_radius)
    check_profile_orientation(setup)
    return setup


def geometry_rows(setup: TrackSetup, shifts, yaw: float = 0.0):
    """Solve the contact geometry at each shift; returns (list of row dicts, ContactGeometry)."""
    geo = ContactGeometry(setup)
    return [geo.solve(float(y), yaw).to_dict() for y in shifts], geo


def format_table(rows, conicity: dict | None = None) -> str:
    """A readable table (mm, degrees) of the primary contact per side, with two-point contacts marked."""
    head = (f"{'shift':>7} {'dr':>8} {'roll':>7} | {'left S':>7} {'u':>7} {'r':>8} {'angle':>6} |"
            f" {'right S':>7} {'u':>7} {'r':>8} {'angle':>6}")
    units = f"{'mm':>7} {'mm':>8} {'mrad':>7} | {'mm':>7} {'mm':>7} {'mm':>8} {'deg':>6} | {'mm':>7} {'mm':>7} {'mm':>8} {'deg':>6}"
    lines = [head, units]
    for row in rows:
        cells = []
        radii = {}
        for side in SIDES:
            pts = row[side]
            p = pts[0] if len(pts) == 1 else min(pts, key=lambda q: q["gap"])
            radii[side] = p["rolling_radius"]
            mark = "*" if len(pts) > 1 else " "
            cells.append(f"{p['wheel_lateral'] * 1e3:7.2f}{mark}{p['rail_lateral'] * 1e3:6.2f} "
                         f"{p['rolling_radius'] * 1e3:8.3f} {math.degrees(p['contact_angle']):6.2f}")
        dr = radii["right"] - radii["left"]
        lines.append(f"{row['lateral_shift'] * 1e3:7.2f} {dr * 1e3:8.4f} {row['roll'] * 1e3:7.3f} | "
                     + " | ".join(cells))
    lines.append("* two contact points (tread and flange); dr = r_right - r_left; "
                 "S from the taping line (- towards the flange), u from the rail centre line (+ field side)")
    if conicity:
        lines.append(f"equivalent conicity at {conicity['amplitude'] * 1e3:g} mm amplitude: "
                     f"{conicity['harmonic']:.4f} (harmonic linearisation), {conicity['secant']:.4f} (dr/2y)")
    return "\n".join(lines)


def geometry_report(rail=None, wheel=None, inclination=None, gauge=1.435, flange_back=1.360,
                    nominal_radius=0.4125, shifts="-0.010:0.010:0.001", yaw=0.0, mirror_rail=False,
                    mirror_wheel=False):
    """Rows and equivalent conicity (3 mm) for the CLI."""
    setup = build_setup(rail, wheel, inclination, gauge, flange_back, nominal_radius, mirror_rail, mirror_wheel)
    rows, geo = geometry_rows(setup, parse_range(shifts), yaw)
    return rows, equivalent_conicity(geo, 0.003)
