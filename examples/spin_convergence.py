"""Grid convergence of steady rolling with the two discretisations of the spin term.

Kalker's rigid shift of an element over a rolling step dq has the lateral part W_y = dq (eta + phi x). Taken at
the element centre (``spin_offset`` 0) or a sixth of the step further on (``spin_offset`` 1/6, CONTACT's default
FACPHI), the two agree in the limit of small elements; the study measures which one gets there faster, on

* the metro case of CONTACT's performance test: a = 5 mm, b = 4 mm (A = 1.5496431198, B = 2.1660669487 1/m),
  N = 50 kN, mu = 0.6, G = 82 GPa, nu = 0.28, creepages (-0.002, 0.005, 0.5 1/m); square elements of 1, 0.5, 0.25
  (and 0.125) mm on CONTACT's potential area (element centres at multiples of dx in x over +-6 mm, y over
  +-5 mm);
* Kalker's 8 x 4 mm case (CONTACT's ``examples/fastsim.inp``, case 1): N = 82 kN, mu = 0.3, creepages
  (0, -0.000625, 0.625 1/m), a 1.1 x (2a x 2b) potential area of 44 x 44 elements (0.4 x 0.2 mm), and 88 x 88.

Reference values: CONTACT's own grid-convergence runs of the same cases (``../shared/tools/contact-reference``),
and their Richardson limits, reproduced in ``REFERENCE`` below.

    python examples/spin_convergence.py [OUTDIR] [--fine]      # --fine adds 0.125 mm and 88 x 88 (minutes)
"""

import json
import sys
import time
from pathlib import Path

from contact import hertz_from_semi_axes
from contact.kalker import Grid, KalkerSolver, hertz_undeformed_distance

G, NU = 8.2e10, 0.28
METRO = dict(curvatures=(1.5496431198, 2.1660669487), normal_force=5.0e4, friction=0.6,
             creepages=(-0.002, 0.005, 0.5))
KALKER_8X4 = dict(semi_axes=(8e-3, 4e-3), normal_force=8.2e4, friction=0.3, creepages=(0.0, -0.000625, 0.625))
SPIN_OFFSETS = {"element centre (0)": 0.0, "CONTACT's default (1/6)": 1.0 / 6.0}

# CONTACT (open-source version, commit d431cdb built with gfortran; tolerance 1e-8) on the same grids:
# {case: {element size (m): {spin offset: (Fx, Fy, Mz)}}} (its printed digits), and the Richardson limits (order 1)
# of its finest grids (to 1/32 mm); the 8 x 4 case gives Fy / (mu N) only
REFERENCE = {
    "metro": {1e-3: {0.0: (9271, -25755, -1.449), 1 / 6: (9205, -25924, -1.555)},
              0.5e-3: {0.0: (9159, -25811, -0.897), 1 / 6: (9125, -25892, -0.947)},
              0.25e-3: {0.0: (9104, -25750, -0.3481), 1 / 6: (9088, -25790, -0.3766)},
              0.125e-3: {0.0: (9080, -25730, -0.1430), 1 / 6: (9072, -25760, -0.1574)}},
    "metro_limit": (9050.0, -25693.0, 0.14),
    "kalker_8x4_fy_per_mu_n": {0.4e-3: {0.0: -0.5930, 1 / 6: -0.6074}, 0.2e-3: {0.0: -0.6099, 1 / 6: -0.6167}},
    "kalker_8x4_limit_fy_per_mu_n": -0.625,
}


def metro_grid(dx: float) -> Grid:
    """CONTACT's metro grid: element centres at k dx for |x| <= 6 mm, edges at y = +-5 mm."""
    half = 6e-3 + 0.5 * dx
    return Grid.covering(-half, half, -5e-3, 5e-3, dx)


def kalker_grid(n: int) -> Grid:
    """n x n elements over 1.1 x (2a x 2b), centred (CONTACT's IPOTCN = -3)."""
    a, b = KALKER_8X4["semi_axes"]
    return Grid.covering(-1.1 * a, 1.1 * a, -1.1 * b, 1.1 * b, 2.2 * a / n, 2.2 * b / n)


def solve(case: dict, grid: Grid, spin_offset: float, h) -> dict:
    solver = KalkerSolver(grid, G, NU, case["friction"], spin_offset=spin_offset, max_contact_elements=6000)
    t0 = time.perf_counter()
    res = solver.solve(h, case["normal_force"], "steady", case["creepages"])
    return {"fx": res.fx, "fy": res.fy, "mz": res.mz, "contact_elements": res.n_contact,
            "newton_iterations": res.iterations["tangential"], "fallback": res.iterations.get("fallback", 0),
            "seconds": time.perf_counter() - t0}


def main(outdir="out", fine: bool = False) -> dict:
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    out = {"metro": {}, "kalker_8x4": {}}
    for dx in (1e-3, 0.5e-3, 0.25e-3) + ((0.125e-3,) if fine else ()):
        grid = metro_grid(dx)
        h = hertz_undeformed_distance(grid, *METRO["curvatures"])
        out["metro"][dx] = {off: solve(METRO, grid, off, h) for off in SPIN_OFFSETS.values()}
    hz = hertz_from_semi_axes(*KALKER_8X4["semi_axes"], KALKER_8X4["normal_force"], G, NU)
    for n in (44,) + ((88,) if fine else ()):
        grid = kalker_grid(n)
        h = hertz_undeformed_distance(grid, *hz.curvatures)
        out["kalker_8x4"][grid.dx] = {off: solve(KALKER_8X4, grid, off, h) for off in SPIN_OFFSETS.values()}
    limit = REFERENCE["metro_limit"]
    lines = ["| case | element (mm) | spin offset | Fx (N) | Fy (N) | Mz (N m) | error Fx, Fy, Mz against the limit "
             "| CONTACT Fx, Fy, Mz | Newton its | s |", "|---|---|---|---|---|---|---|---|---|---|"]
    for dx, by in out["metro"].items():
        for off, r in by.items():
            ref = REFERENCE["metro"].get(dx, {}).get(off)
            err = (r["fx"] - limit[0], r["fy"] - limit[1], r["mz"] - limit[2])
            r["error_against_limit"] = err
            lines.append(f"| metro | {dx * 1e3:g} | {off:.4f} | {r['fx']:.1f} | {r['fy']:.1f} | {r['mz']:.3f} | "
                         f"{err[0]:+.0f}, {err[1]:+.0f}, {err[2]:+.3f} | "
                         f"{'-' if ref is None else ', '.join(f'{v:g}' for v in ref)} | {r['newton_iterations']} | "
                         f"{r['seconds']:.2f} |")
    mun = KALKER_8X4["friction"] * KALKER_8X4["normal_force"]
    for dx, by in out["kalker_8x4"].items():
        for off, r in by.items():
            ref = REFERENCE["kalker_8x4_fy_per_mu_n"].get(round(dx, 7), {}).get(off)
            r["fy_per_mu_n"] = r["fy"] / mun
            err = r["fy_per_mu_n"] - REFERENCE["kalker_8x4_limit_fy_per_mu_n"]
            lines.append(f"| 8 x 4 mm | {dx * 1e3:g} x {dx * 0.5e3:g} | {off:.4f} | {r['fx']:.1f} | {r['fy']:.1f} "
                         f"(Fy/muN {r['fy_per_mu_n']:.4f}) | {r['mz']:.3f} | Fy/muN {err:+.4f} | "
                         f"{'-' if ref is None else f'Fy/muN {ref:g}'} | {r['newton_iterations']} | "
                         f"{r['seconds']:.2f} |")
    table = "\n".join(lines)
    (outdir / "spin_convergence.md").write_text(table + "\n")
    (outdir / "spin_convergence.json").write_text(json.dumps(
        {case: {f"{dx:g}": {f"{off:.6f}": r for off, r in by.items()} for dx, by in cases.items()}
         for case, cases in out.items()}, indent=1))
    print(table)
    return out


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(args[0] if args else "out", fine="--fine" in sys.argv)
