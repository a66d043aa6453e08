"""Creep force curves of the metro contact (a = 5 mm, b = 4 mm, N = 50 kN, mu = 0.6): FASTSIM with parabolic
and elliptic traction bounds against Kalker's linear theory, from zero to full sliding.

    python examples/creep_curves.py [OUTDIR]
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from contact import fastsim_batch, linear_creep_forces

A, B, N, MU, G, NU = 0.005, 0.004, 5.0e4, 0.6, 8.2e10, 0.28


def main(outdir="out"):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    xi = np.geomspace(1e-5, 3e-2, 80)
    ones = np.ones_like(xi)
    curves = {bound: -fastsim_batch(A * ones, B * ones, N, xi, 0.0, 0.0, MU, G, NU, (40, 40), bound)[0] / (MU * N)
              for bound in ("parabolic", "elliptic")}
    linear = -linear_creep_forces(A, B, (1.0, 0.0, 0.0), G, NU).fx * xi / (MU * N)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for bound, f in curves.items():
        ax.plot(xi * 1e3, f, label=f"FASTSIM, {bound} bound")
    ax.plot(xi * 1e3, np.minimum(linear, 1.2), "k--", label="Kalker linear theory")
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("longitudinal creepage xi (per mille)")
    ax.set_ylabel("-Fx / (mu N)")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(outdir / "creep_curves.png", dpi=120)
    plt.close(fig)
    saturation = {bound: float(f[-1]) for bound, f in curves.items()}
    print("traction ratio at xi = 3 %:", ", ".join(f"{k} {v:.4f}" for k, v in saturation.items()))
    return {"xi": xi, "linear": linear, **curves}


if __name__ == "__main__":
    main(*sys.argv[1:])
