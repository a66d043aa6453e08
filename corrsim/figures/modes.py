"""Coupled modes drawn as the thesis draws them (figs. 4.6-4.7): the leading wheelset's axle line with its wheels,
and both rails and the sleeper under it, deformed by the mode shape, the undeformed shape dashed.

A mode row of ``corrsim modes coupled`` carries the shape: ``shape`` the wheelset's and its track's
displacements as (amplitude, phase in degrees) and ``axle`` the axle's centre line as complex vertical and
longitudinal displacements at stations along it, all relative to the same largest point
(:func:`models.linearise.mode_shapes`, :func:`models.linearise.axle_lines`). The drawing shows the real part (the
shape when that point is at its largest) and, dotted, the shape a quarter period later (minus the imaginary part):
a damped or gyroscopic mode's parts are not all in phase.
"""

from __future__ import annotations

import math

import numpy as np

from corrsim.figures.canvas import figure_axes

WHEEL_RADIUS = 0.4125      # m, the drawn wheels (the reference wheel's nominal rolling radius)
WHEEL_Y = 0.745            # m, the wheels' rim centres on the axle
RAIL_Y = 0.75              # m, the rails' running circles (half the rail distance)
SLEEPER_HALF_LENGTH = 1.3  # m
SLEEPER_Z = -0.62          # m below the axle: where the sleeper is drawn
DRAWN_AMPLITUDE = 0.12     # m in the drawing: the largest displacement of a panel


def _complex(pair) -> complex:
    return complex(pair[0], pair[1])


def _point(shape: dict, name: str) -> complex:
    """A point of ``shape`` ({name: (amplitude, phase deg)}) as a complex number (0 where the row lacks it)."""
    if name not in shape:
        return 0j
    a, p = shape[name]
    return a * complex(math.cos(math.radians(p)), math.sin(math.radians(p)))


def axle_line(mode: dict):
    """The mode's axle centre line: stations y (m) and complex vertical and longitudinal displacements (arrays);
    None where the row has no axle line (modes of an older corrsim, a system without wheelset1)."""
    axle = mode.get("axle") or {}
    if not axle.get("y"):
        return None
    y = np.asarray(axle["y"], dtype=float)
    vertical = np.array([_complex(p) for p in axle["vertical"]])
    longitudinal = np.array([_complex(p) for p in axle["longitudinal"]])
    return y, vertical, longitudinal


def _scale(values) -> float:
    largest = max((abs(v) for v in values), default=0.0)
    return DRAWN_AMPLITUDE / largest if largest > 0 else 0.0


def _wheel(ax, y0: float, z0: float, slope: float, length: float, **style) -> None:
    """A wheel seen edge-on: a segment of the wheel's diameter through (y0, z0), perpendicular to the axle line
    of ``slope`` (dz/dy, as drawn)."""
    n = np.array([-slope, 1.0]) / math.hypot(slope, 1.0)
    ax.plot([y0 - length * n[0], y0 + length * n[0]], [z0 - length * n[1], z0 + length * n[1]], **style)


def mode_shape_figure(mode: dict, axes=None, title: str | None = None):
    """One mode (a row of ``corrsim modes coupled``) drawn in the cross-section (vertical and lateral: axle
    line, wheels, rails, sleeper) and in plan (longitudinal: axle line and wheels). ``axes``: two axes, or None
    for a new figure; the title gives the frequency, damping and the largest energy shares. Returns the
    figure."""

    own = axes is None
    fig, axes = figure_axes(axes, (11, 4.2), 1, 2)
    section, plan = axes
    shape = mode.get("shape") or {}
    line = axle_line(mode)
    lateral = _point(shape, "wheelset y")
    rails = {side: (_point(shape, f"rail {side} y"), _point(shape, f"rail {side} z")) for side in ("left", "right")}
    sleeper = (_point(shape, "sleeper y"), _point(shape, "sleeper z"))
    if line is None:
        y = np.array([-1.14, 0.0, 1.14])
        vertical = np.full(3, _point(shape, "wheelset z"))
        longitudinal = np.zeros(3, dtype=complex)
    else:
        y, vertical, longitudinal = line
    scale = _scale([*vertical, lateral, *(v for r in rails.values() for v in r), *sleeper])
    scale_plan = _scale(longitudinal)
    dashed = {"color": "0.55", "ls": "--", "lw": 1.0}
    # the undeformed shape
    section.plot([y[0], y[-1]], [0.0, 0.0], **dashed, label="undeformed")
    plan.plot([y[0], y[-1]], [0.0, 0.0], **dashed, label="undeformed")
    for s in (1.0, -1.0):
        _wheel(section, s * WHEEL_Y, 0.0, 0.0, WHEEL_RADIUS, **dashed)
        _wheel(plan, s * WHEEL_Y, 0.0, 0.0, WHEEL_RADIUS, **dashed)
        section.plot([s * RAIL_Y], [-WHEEL_RADIUS], "s", mfc="none", mec="0.55", ms=9)
    section.plot([-SLEEPER_HALF_LENGTH, SLEEPER_HALF_LENGTH], [SLEEPER_Z, SLEEPER_Z], **dashed)
    for part, style, label in ((1.0, {"color": "C0", "lw": 2.0}, "the mode"),
                               (-1j, {"color": "C0", "lw": 0.8, "ls": ":"}, "a quarter period later")):
        def real(v):
            return np.real(np.asarray(v) * part)

        z = scale * real(vertical)
        dy = scale * float(real(lateral))
        section.plot(y + dy, z, label=f"axle, {label}", **style)
        slope = np.gradient(z, y)
        for s in (1.0, -1.0):
            k = int(np.argmin(np.abs(y - s * WHEEL_Y)))
            _wheel(section, s * WHEEL_Y + dy, z[k], slope[k], WHEEL_RADIUS, **style)
        for side, s in (("left", 1.0), ("right", -1.0)):
            ry, rz = rails[side]
            section.plot([s * RAIL_Y + scale * float(real(ry))], [-WHEEL_RADIUS + scale * float(real(rz))], "s",
                         color=style["color"], ms=9 if part == 1.0 else 5, mfc=None if part == 1.0 else "none")
        sy, sz = (scale * float(real(v)) for v in sleeper)
        section.plot([-SLEEPER_HALF_LENGTH + sy, SLEEPER_HALF_LENGTH + sy], [SLEEPER_Z + sz, SLEEPER_Z + sz], **style)
        x = scale_plan * real(longitudinal)
        plan.plot(y, x, label=f"axle, {label}", **style)
        slope = np.gradient(x, y)
        for s in (1.0, -1.0):
            k = int(np.argmin(np.abs(y - s * WHEEL_Y)))
            _wheel(plan, s * WHEEL_Y, x[k], slope[k], WHEEL_RADIUS, **style)
    section.set_title("cross-section, looking along the track: vertical and lateral", fontsize=9)
    section.set_ylabel("vertical (not to scale)")
    plan.set_title("plan view: longitudinal (bending in x, yaw)", fontsize=9)
    plan.set_ylabel("longitudinal (not to scale)")
    for ax in (section, plan):
        ax.set_xlabel("lateral position on the axle y (m, + left)")
        ax.invert_xaxis()            # looking along the track: the left on the left
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3)
    plan.legend(fontsize=7, loc="lower center")
    top = sorted((mode.get("energy") or {}).items(), key=lambda kv: -kv[1])[:3]
    energy = ", ".join(f"{g} {100 * e:.0f} %" for g, e in top)
    title = title or (f"{mode['frequency']:.1f} Hz, damping {mode.get('damping_ratio', float('nan')):.3f}, "
                      f"contact share {mode.get('contact_share', float('nan')):.3f}\n{energy}")
    if own:
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
    else:                     # a panel of a larger figure: the mode's title over its cross-section
        section.set_title(title, fontsize=7)
        plan.set_title("")
    return fig


def mode_shapes_figure(modes: list, title: str):
    """Several modes (rows of ``corrsim modes coupled``), one row of panels each (:func:`mode_shape_figure`), under
    one ``title``; returns the figure."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(modes), 2, figsize=(11, 3.0 * len(modes) + 0.6), squeeze=False)
    for row, mode in zip(axes, modes):
        mode_shape_figure(mode, axes=row)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def mode_file_name(k: int, mode: dict) -> str:
    """The PNG file of mode number ``k`` (from 1): its frequency in the name."""
    return f"mode_{k:02d}_{mode['frequency']:.1f}Hz.png"


def write_mode_shapes(report: dict, folder) -> list:
    """One PNG per mode of a ``corrsim modes coupled`` report in ``folder`` (made if missing; a file in its place
    is refused): :func:`mode_shape_figure`, named by :func:`mode_file_name`. Returns the paths."""
    from pathlib import Path

    from corrsim.errors import ConfigError
    from corrsim.figures.canvas import write_figure

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"--plot {folder}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--plot {folder}: cannot make the folder ({exc.strerror or exc})") from None
    return [str(write_figure(mode_shape_figure(m), folder / mode_file_name(k, m)))
            for k, m in enumerate(report["modes"], 1)]
