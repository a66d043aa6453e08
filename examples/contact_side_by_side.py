"""corrsim's Kalker solver timed beside CONTACT on the metro case (CONTACT's own grids and inputs).

For each element size (1, 0.5, 0.25 mm) corrsim solves the normal problem and steady rolling from scratch (medians
of repeats) and 100 transient steps from rest, one core; forces beside. Given the CONTACT executable (built as in
``tools/contact-reference``) and the folder of its ``nrm_*``, ``std_*``, ``trn_*`` inputs, the same cases run in
CONTACT (repeated in one input file, its ``Algorithm Norm`` and ``Algorithm Tang`` CPU timers divided by the
cases), so the ratios are measured side by side on the same machine at the same time.

    python examples/contact_side_by_side.py [--contact BIN --inputs DIR] [--json]
"""

import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from contact.kalker import Grid, KalkerSolver, hertz_undeformed_distance

G, NU, MU, N = 8.2e10, 0.28, 0.6, 5.0e4
CURVATURES = (1.5496431198, 2.1660669487)
CREEPAGES = (-0.002, 0.005, 0.5)
# CONTACT's potential areas (mm): MX, MY, XC1, YC1 for each element size
GRIDS = {1e-3: (13, 10, -6.0, -4.5), 0.5e-3: (25, 20, -6.0, -4.75), 0.25e-3: (49, 40, -6.0, -4.875)}


def grid_of(dx: float) -> Grid:
    mx, my, xc, yc = GRIDS[dx]
    x0, y0 = xc * 1e-3 - 0.5 * dx, yc * 1e-3 - 0.5 * dx
    return Grid.covering(x0, x0 + mx * dx, y0, y0 + my * dx, dx)


def time_corrsim(dx: float, transient_steps: int = 100) -> dict:
    grid = grid_of(dx)
    h = hertz_undeformed_distance(grid, *CURVATURES)
    solver = KalkerSolver(grid, G, NU, MU)
    solver.solve(h, N, "steady", CREEPAGES)               # compile / load the numba cache
    solver.transient().step(h, N, CREEPAGES)
    repeats = max(3, int(0.2e-3 / dx ** 2 * 1e-3))
    normal, steady = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        solver.normal(h, N)
        normal.append(time.perf_counter() - t0)
    for _ in range(repeats):
        solver.clear_cache()
        t0 = time.perf_counter()
        res = solver.solve(h, N, "steady", CREEPAGES)
        steady.append(time.perf_counter() - t0)
    run = solver.transient()
    t0 = time.perf_counter()
    for _ in range(transient_steps):
        step = run.step(h, N, CREEPAGES)
    return {"grid": [grid.nx, grid.ny], "contact_elements": res.n_contact,
            "normal_ms": float(np.median(normal)) * 1e3, "steady_ms": float(np.median(steady)) * 1e3,
            "transient_ms_per_step": (time.perf_counter() - t0) / transient_steps * 1e3,
            "steady_forces": [res.fx, res.fy, res.mz], "transient_forces": [step.fx, step.fy, step.mz],
            "fallback": res.iterations.get("fallback", 0)}


def contact_input(template: Path, dx: float) -> str:
    """A CONTACT input of ``template`` (written for 1 mm) on the grid of ``dx``."""
    mx, my, xc, yc = GRIDS[dx]
    text = template.read_text()
    text = re.sub(r"^.*MX,MY,XC1,YC1,DX,DY.*$", f"  {mx}  {my}  {xc:g}  {yc:g}  {dx * 1e3:g}  {dx * 1e3:g}     "
                  "MX,MY,XC1,YC1,DX,DY", text, flags=re.M)
    return re.sub(r"^(\s*0\.0\s+)1(\s+8333)", rf"\g<1>{dx * 1e3:g}\g<2>", text, flags=re.M)


def time_contact(binary: str, template: Path, dx: float, cases: int) -> float:
    """CONTACT's CPU ms per case (normal + tangential algorithm timers) over ``cases`` repeats."""
    body = contact_input(template, dx).rstrip().splitlines()
    assert body[-1].split()[:2] == ["0", "MODULE"], template
    with tempfile.TemporaryDirectory() as tmp:
        text = "\n".join(body[:-1] * cases) + "\n 0  MODULE\n"
        (Path(tmp) / "case.inp").write_text(text)
        subprocess.run([binary, "2", "case"], cwd=tmp, capture_output=True, check=True,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
        out = (Path(tmp) / "case.out").read_text()
    total = 0.0
    for name in ("Algorithm Norm", "Algorithm Tang"):
        row = re.search(rf"\|{name}\s*\|\s*(\d+)\s*\|\s*([\d.]+)", out)
        total += float(row.group(2)) if row else 0.0
    runs = int(re.search(r"\|Algorithm Norm\s*\|\s*(\d+)", out).group(1))
    return total / runs * 1e3


def main(contact_binary=None, inputs=None) -> dict:
    out = {}
    for dx in GRIDS:
        row = {"corrsim": time_corrsim(dx)}
        if contact_binary:
            folder = Path(inputs)
            scale = (1e-3 / dx) ** 2
            row["contact"] = {
                "normal_ms": time_contact(contact_binary, folder / "nrm_f0_1.inp", dx, max(10, int(2000 / scale ** 1.5))),
                "steady_ms": time_contact(contact_binary, folder / "std_f0_1.inp", dx, max(2, int(1000 / scale ** 2))),
                "transient_ms_per_step": time_contact(contact_binary, folder / "trn_f0_1.inp", dx,
                                                      max(1, int(20 / scale ** 1.5)))}
        out[f"{dx * 1e3:g} mm"] = row
    return out


if __name__ == "__main__":
    args = sys.argv[1:]
    binary = args[args.index("--contact") + 1] if "--contact" in args else None
    folder = args[args.index("--inputs") + 1] if "--inputs" in args else None
    res = main(binary, folder)
    if "--json" in args:
        print(json.dumps(res, indent=1))
    else:
        for size, row in res.items():
            c = row["corrsim"]
            line = (f"{size:7} {c['grid'][0]}x{c['grid'][1]} m={c['contact_elements']}: normal {c['normal_ms']:.3f}, "
                    f"steady {c['steady_ms']:.2f}, transient {c['transient_ms_per_step']:.3f} ms/step")
            if "contact" in row:
                k = row["contact"]
                line += (f" | CONTACT normal {k['normal_ms']:.3f}, steady {k['steady_ms']:.2f}, transient "
                         f"{k['transient_ms_per_step']:.3f}")
            print(line)
