"""Transient rolling from rest (Kalker's method): the force history from zero to the steady-state value.

Metro case of CONTACT's performance test: a = 5 mm, b = 4 mm, N = 50 kN, mu = 0.6, creepages xi = -0.002,
eta = 0.005, phi = 0.5 1/m, 1 mm elements, one element (1 mm) of travel per step, starting without traction.
The steady-state forces come from the steady solver on the same grid.

    python examples/transient_rolling.py [OUTDIR]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from contact import hertz_from_semi_axes
from contact.kalker import Grid, KalkerSolver, hertz_undeformed_distance
from corrsim.figures.contact import kalker_result_figure

G, NU, MU, N = 8.2e10, 0.28, 0.6, 5.0e4
CREEPAGES = (-0.002, 0.005, 0.5)


def main(outdir="out", steps: int = 60):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    hz = hertz_from_semi_axes(0.005, 0.004, N, G, NU)
    grid = Grid.covering(-7.5e-3, 7.5e-3, -6.5e-3, 6.5e-3, 1e-3)
    solver = KalkerSolver(grid, G, NU, MU)
    h = hertz_undeformed_distance(grid, *hz.curvatures)
    steady = solver.solve(h, N, "steady", CREEPAGES)
    run = solver.transient()
    history = np.array([(k + 1, r.fx, r.fy, r.mz) for k, r in
                        enumerate(run.step(h, N, CREEPAGES) for _ in range(steps))])
    distance = history[:, 0] * grid.dx
    patch = 2 * hz.a
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.plot(distance / patch, history[:, 1] / steady.fx, label="Fx / Fx steady")
    ax.plot(distance / patch, history[:, 2] / steady.fy, label="Fy / Fy steady")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhspan(0.995, 1.005, color="grey", alpha=0.3, label="0.5 % band")
    ax.set_xlabel("distance rolled (patch lengths 2a)")
    ax.set_ylabel("force / steady-state force")
    ax.set_title("Transient rolling from rest, metro case, 1 mm elements")
    ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(outdir / "transient_rolling.png", dpi=120)
    plt.close(fig)
    fig = kalker_result_figure(run.step(h, N, CREEPAGES), quantity="traction")     # the settled patch
    fig.axes[0].set_title("tangential traction after the run, slip area outlined")
    fig.savefig(outdir / "transient_rolling_patch.png", dpi=120)
    plt.close(fig)
    err = np.maximum(np.abs(history[:, 1] / steady.fx - 1), np.abs(history[:, 2] / steady.fy - 1))
    settled = distance[np.flatnonzero(err > 5e-3)[-1] + 1] / patch
    print(f"steady state Fx = {steady.fx:.1f} N, Fy = {steady.fy:.1f} N; within 0.5 % after {settled:.2f} "
          f"patch lengths ({settled * patch * 1e3:.0f} mm)")
    return {"distance": distance, "history": history, "steady": (steady.fx, steady.fy), "settled_patch_lengths": settled}


if __name__ == "__main__":
    main(*sys.argv[1:])
