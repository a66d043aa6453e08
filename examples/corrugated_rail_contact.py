"""A wheel rolling over a corrugated rail: Kalker's method on the true geometry versus Hertz + FASTSIM.

S1002 wheel (r0 = 412.5 mm) on a 50E3 rail inclined 1:40 with a sinusoidal corrugation of wavelength 45 mm and
amplitude 0.1 mm; N = 50 kN, creepages of a low-rail contact in a curve, mu = 0.6, 1 mm elements, one element
of travel per step (transient). Hertz + FASTSIM, as inside the time integration, see a constant rail profile
under the axle: patch centre under the axle and constant pressure. The variational solution shifts the patch
towards the corrugation peaks (geometrically by up to r0 * 2 pi A / lambda = 5.8 mm) and its pressure varies.

    python examples/corrugated_rail_contact.py [OUTDIR]
"""

import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from contact import fastsim, hertz_from_curvatures, rail_50e3, wheel_s1002
from contact.kalker import Grid, KalkerSolver
from contact.surface import RailSurface, WheelPose, undeformed_distance, wheel_surface_height

G, NU, MU, N, R0 = 8.2e10, 0.28, 0.6, 5.0e4, 0.4125
WAVELENGTH, AMPLITUDE = 0.045, 1.0e-4
CREEPAGES = (-0.001, 0.003, 0.5)


def main(outdir="out", wavelengths: float = 2.0):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    rail = rail_50e3().transformed(angle=math.atan(1 / 40))
    wheel = wheel_s1002()
    x_rail = np.linspace(-0.5, 0.5, 4001)
    flat = RailSurface(rail)
    corrugated = RailSurface(rail, x_rail, AMPLITUDE * np.sin(2 * math.pi * x_rail / WAVELENGTH))
    # lateral contact position of the smooth rail
    ys = np.linspace(-0.02, 0.02, 4001)
    gap = wheel_surface_height(wheel, R0, WheelPose((0, 0, R0)), np.zeros_like(ys), ys) - flat.height(0 * ys, ys)
    y0 = float(ys[np.argmin(gap)])
    grid = Grid.covering(-20e-3, 20e-3, -7e-3, 7e-3, 1e-3)
    solver = KalkerSolver(grid, G, NU, MU, tol=1e-6)
    X, _ = grid.mesh()
    # Hertz + FASTSIM on the smooth rail (what the dynamics sees)
    smooth = solver.solve(undeformed_distance(flat, wheel, R0, WheelPose((0, 0, R0)), grid, (0, y0)), N, "normal")
    hz_curv = _fit_curvatures(undeformed_distance(flat, wheel, R0, WheelPose((0, 0, R0)), grid, (0, y0)), grid)
    hz = hertz_from_curvatures(*hz_curv, N, G, NU)
    fs = fastsim(*hz.semi_axes, N, CREEPAGES, MU, G, NU, (20, 20))
    run = solver.transient()
    rows = []
    n_steps = int(round(wavelengths * WAVELENGTH / grid.dx)) + 30
    for k in range(n_steps):
        pos = k * grid.dx
        h = undeformed_distance(corrugated, wheel, R0, WheelPose((pos, 0.0, R0)), grid, (pos, y0))
        res = run.step(h, N, CREEPAGES)
        rows.append((pos, (res.pressure * X).sum() / res.pressure.sum(), res.max_pressure, res.fx, res.fy,
                     res.n_contact * grid.area))
    rows = np.array(rows[30:])  # skip the run-in from rest
    pos, shift, pmax, fx, fy, area = rows.T
    fig, axes = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    rail_z = AMPLITUDE * np.sin(2 * math.pi * pos / WAVELENGTH)
    axes[0].plot(pos * 1e3, shift * 1e3, label="Kalker, true geometry")
    axes[0].axhline(0.0, color="k", ls="--", label="Hertz (patch under the axle)")
    axes[0].plot(pos * 1e3, rail_z / AMPLITUDE * 5, ":", color="grey", label="rail height (scaled)")
    axes[0].set_ylabel("patch shift (mm)")
    axes[0].legend(fontsize=8)
    axes[1].plot(pos * 1e3, pmax / 1e6, label="Kalker")
    axes[1].axhline(hz.max_pressure / 1e6, color="k", ls="--", label="Hertz")
    axes[1].set_ylabel("max pressure (MPa)")
    axes[1].legend(fontsize=8)
    axes[2].plot(pos * 1e3, fy / 1e3, label="Kalker Fy")
    axes[2].axhline(fs.fy / 1e3, color="k", ls="--", label="FASTSIM Fy")
    axes[2].plot(pos * 1e3, fx / 1e3, label="Kalker Fx")
    axes[2].axhline(fs.fx / 1e3, color="grey", ls="--", label="FASTSIM Fx")
    axes[2].set_ylabel("force (kN)")
    axes[2].set_xlabel("wheel position along the rail (mm)")
    axes[2].legend(fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(outdir / "corrugated_rail_contact.png", dpi=120)
    plt.close(fig)
    result = {"max_shift": float(np.max(np.abs(shift))),
              "geometric_shift": R0 * AMPLITUDE * 2 * math.pi / WAVELENGTH,
              "pressure_range": (float(pmax.min()), float(pmax.max())), "hertz_pressure": hz.max_pressure,
              "smooth_max_pressure": smooth.max_pressure, "fastsim": (fs.fx, fs.fy),
              "kalker_mean_force": (float(fx.mean()), float(fy.mean()))}
    print(f"patch shift up to {result['max_shift'] * 1e3:.2f} mm (geometric estimate "
          f"{result['geometric_shift'] * 1e3:.2f} mm); max pressure {pmax.min() / 1e6:.0f} ... "
          f"{pmax.max() / 1e6:.0f} MPa (Hertz {hz.max_pressure / 1e6:.0f} MPa)")
    return result


def _fit_curvatures(h, grid):
    """Curvatures A, B of h near its minimum from second differences (1/m)."""
    i, j = np.unravel_index(np.argmin(h), h.shape)
    a = (h[i + 1, j] + h[i - 1, j] - 2 * h[i, j]) / (2 * grid.dx**2)
    b = (h[i, j + 1] + h[i, j - 1] - 2 * h[i, j]) / (2 * grid.dy**2)
    return a, b


if __name__ == "__main__":
    main(*sys.argv[1:])
