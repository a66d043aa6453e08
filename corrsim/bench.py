"""Benchmarks behind ``corrsim bench``: speed of the contact kernels on this machine.

Figures (JSON keys):

* ``fastsim_solves_per_s``: FASTSIM solves per second in one batched call, metro patch a = 5 mm, b = 4 mm on
  1 mm elements (10 x 8), creepages (-0.002, 0.005, 0.5 1/m), mu = 0.6, N = 50 kN (the CONTACT metro case);
* ``fastsim_solves_per_s_40x40``: the same at 40 x 40 elements;
* ``fastsim_single_call_us``: one ``contact.fastsim`` Python call (validation and result object included);
* ``geometry_table_build_s``: S1002 on 50E3 at 1:40, table over -10 ... 10 mm every 0.1 mm (201 shifts).
"""

from __future__ import annotations

import platform
import time

import numpy as np

from contact import fastsim, fastsim_batch
from contact.geometry import ContactGeometry, TrackSetup

_METRO = dict(a=0.005, b=0.004, normal_force=5.0e4, creepages=(-0.002, 0.005, 0.5), friction=0.6)
_G, _NU = 8.2e10, 0.28


def _best_of(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def bench_fastsim(grid, n_contacts: int, repeats: int = 3) -> float:
    """Solves per second of ``fastsim_batch`` on ``n_contacts`` copies of the metro case."""
    m = _METRO
    a = np.full(n_contacts, m["a"])
    args = (a, np.full(n_contacts, m["b"]), m["normal_force"], m["creepages"][0], m["creepages"][1],
            m["creepages"][2], m["friction"], _G, _NU, grid)
    fastsim_batch(*args)  # compile / load cache
    return n_contacts / _best_of(lambda: fastsim_batch(*args), repeats)


def bench_fastsim_single(repeats: int = 2000) -> float:
    """Microseconds per single ``fastsim`` call (10 x 8 grid)."""
    m = _METRO
    call = lambda: fastsim(m["a"], m["b"], m["normal_force"], m["creepages"], m["friction"], _G, _NU, (10, 8))
    call()
    t0 = time.perf_counter()
    for _ in range(repeats):
        call()
    return (time.perf_counter() - t0) / repeats * 1e6


def bench_geometry_table(repeats: int = 2) -> float:
    """Seconds to build the reference contact table (setup, rail placement and 201 shifts)."""
    shifts = np.round(np.arange(-100, 101) * 1e-4, 10)

    def build():
        ContactGeometry(TrackSetup()).table(shifts)

    return _best_of(build, repeats)


def run_benchmarks(quick: bool = False) -> dict:
    """Run all benchmarks; ``quick`` uses fewer contacts and repeats."""
    n = 20000 if quick else 200000
    return {
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "fastsim_solves_per_s": bench_fastsim((10, 8), n),
        "fastsim_solves_per_s_40x40": bench_fastsim((40, 40), max(n // 20, 1000)),
        "fastsim_single_call_us": bench_fastsim_single(500 if quick else 2000),
        "geometry_table_build_s": bench_geometry_table(1 if quick else 3),
    }


def format_benchmarks(res: dict) -> str:
    return "\n".join([
        f"machine                         {res['machine']}, Python {res['python']}",
        f"FASTSIM 10x8 (metro, 1 mm)      {res['fastsim_solves_per_s']:12,.0f} solves/s (batched, one core)",
        f"FASTSIM 40x40                   {res['fastsim_solves_per_s_40x40']:12,.0f} solves/s",
        f"FASTSIM single Python call      {res['fastsim_single_call_us']:12.1f} us",
        f"geometry table (201 shifts)     {res['geometry_table_build_s']:12.3f} s",
    ])
