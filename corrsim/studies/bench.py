"""Benchmarks behind ``corrsim bench``: speed of the contact kernels on this machine.

Figures (JSON keys):

* ``fastsim_solves_per_s``: FASTSIM solves per second in one batched call, metro patch a = 5 mm, b = 4 mm on
  1 mm elements (10 x 8), creepages (-0.002, 0.005, 0.5 1/m), mu = 0.6, N = 50 kN (the CONTACT metro case);
* ``fastsim_solves_per_s_40x40``: the same at 40 x 40 elements;
* ``fastsim_single_call_us``: one ``contact.fastsim`` Python call (validation and result object included);
* ``geometry_table_build_s``: S1002 on 50E3 at 1:40, table over -10 ... 10 mm every 0.1 mm (201 shifts);
* ``kalker_transient_steps_per_s``: Kalker transient rolling of the metro case on 1 mm elements, potential
  area [-7.5, 7.5] x [-6.5, 6.5] mm, normal problem (force control) included, 200 steps from rest;
  ``kalker_scaling`` gives ms per step and the split between normal and tangential solves at 1, 0.5 and
  0.25 mm elements, ms per normal and per steady-rolling case (from scratch), the steady solver's Newton
  iterations and ``fallback_count`` (steady solves that fell back to transient marching: 0 expected);
* ``wheel_rail_case_s``: a wheel-rail case from profiles at 0.2 mm elements (:func:`bench_wheel_rail`);
  ``fallback_count``: steady solves of all the Kalker benchmarks that fell back to transient marching;
* ``large_patch``: a conformal patch of about 24,000 contact elements on 0.1 mm elements in steady rolling
  (seconds, peak resident memory of the process); not with ``--quick``;
* ``reference_study_wall_s`` (with ``--reference-study``): the whole reference study, ``corrsim iterate
  --passes 40000`` on 2 workers, with its results for comparing faster variants;
* with ``--compare-accurate`` as well: ``accurate_wall_s``, the same study with the careful settings the fast
  defaults replaced (the full run-in from the tangent, equal 2 m re-evaluation pieces, the worn profile's 4 m
  transition), and the fast run's
  ``max_band_difference_db`` (final 1/3-octave levels), ``worn_volume_difference`` (relative, per wheelset) and
  both ``dominant_wavelength`` (:func:`compare_studies`);
* ``continuation_190_205_wall_s``: ``corrsim simulate`` continuation run 190 -> 205 m at 30 km/h, mu = 0.6,
  default car (leading bogie flexible, moving track), from the restart state of a run-in (``dynamics`` gives
  steps, us per step and the time spent in the wheel-rail element; the rest is Exudyn's own work);
* ``full_run_0_205_wall_s``: the run-in 0 -> 205 m that writes that state (skipped with ``--quick``, which
  runs in from 185 m instead).
"""

from __future__ import annotations

import platform
import time

import numpy as np

from contact import fastsim, fastsim_batch
from contact.geometry import ContactGeometry, TrackSetup
from contact.hertz import STEEL_POISSON_RATIO, STEEL_SHEAR_MODULUS, hertz_from_semi_axes
from contact.kalker import Grid, KalkerSolver, hertz_undeformed_distance

_METRO = dict(a=0.005, b=0.004, normal_force=5.0e4, creepages=(-0.002, 0.005, 0.5), friction=0.6)
_G, _NU = STEEL_SHEAR_MODULUS, STEEL_POISSON_RATIO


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


def bench_kalker(element: float, steps: int) -> dict:
    """Transient, normal and steady Kalker solves of the metro case on square elements of ``element`` metres,
    on the potential area that ``corrsim contact solve`` gives by default (1.25 x the semi-axes: 13 x 10
    elements at 1 mm, as in CONTACT's inputs in ``tools/contact-reference``). Medians over repeats."""
    m = _METRO
    hz = hertz_from_semi_axes(m["a"], m["b"], m["normal_force"], _G, _NU)
    grid = Grid.covering(-1.25 * m["a"], 1.25 * m["a"], -1.25 * m["b"], 1.25 * m["b"], element)
    t0 = time.perf_counter()
    solver = KalkerSolver(grid, _G, _NU, m["friction"])  # default tolerance, as the CLI
    t_influence = time.perf_counter() - t0
    h = hertz_undeformed_distance(grid, *hz.curvatures)
    warm = solver.transient()
    warm.step(h, m["normal_force"], m["creepages"])  # compile / load the numba cache
    solver.solve(h, m["normal_force"], "steady", m["creepages"])
    run = solver.transient()
    t0 = time.perf_counter()
    for _ in range(steps):
        run.step(h, m["normal_force"], m["creepages"])
    wall = time.perf_counter() - t0
    n_repeat = 5
    normal = []
    for _ in range(n_repeat):
        t0 = time.perf_counter()
        solver.normal(h, m["normal_force"])
        normal.append(time.perf_counter() - t0)
    solver.fallbacks = 0
    steady = []
    for _ in range(n_repeat):
        solver.clear_cache()
        t0 = time.perf_counter()
        res = solver.solve(h, m["normal_force"], "steady", m["creepages"])
        steady.append(time.perf_counter() - t0)
    return {"element_size": element, "grid": [grid.nx, grid.ny], "steps": steps, "tolerance": solver.tol,
            "ms_per_step": wall / steps * 1e3, "normal_ms_per_step": run.timings["normal"] / steps * 1e3,
            "tangential_ms_per_step": run.timings["tangential"] / steps * 1e3,
            "normal_ms_per_case": float(np.median(normal)) * 1e3,
            "influence_setup_ms": t_influence * 1e3, "steady_ms_per_case": float(np.median(steady)) * 1e3,
            "steady_newton_iterations": int(res.iterations["tangential"]),
            "steady_forces": [res.fx, res.fy, res.mz], "fallback_count": int(solver.fallbacks),
            "influence_bytes": solver.influence.nbytes}


def bench_large_patch() -> dict:
    """A conformal patch on 0.1 mm elements (h = x^2 + 1200 y^4 m, 110 kN, mu 0.4, creepages (-0.001, 0.001,
    0.3 1/m): about 24,000 contact elements on a 160 x 280 grid) in steady rolling: seconds, contact elements,
    and the process's peak resident memory after it (``ru_maxrss``, which includes Python and the libraries)."""
    import resource

    grid = Grid.covering(-8e-3, 8e-3, -14e-3, 14e-3, 1e-4)
    X, Y = grid.mesh()
    solver = KalkerSolver(grid, _G, _NU, 0.4)
    t0 = time.perf_counter()
    res = solver.solve(1.0 * X ** 2 + 1.2e3 * Y ** 4, 1.1e5, "steady", (-0.001, 0.001, 0.3))
    return {"large_patch_s": time.perf_counter() - t0, "contact_elements": res.n_contact,
            "grid": [grid.nx, grid.ny], "fallback_count": int(res.iterations.get("fallback", 0)),
            "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}


def bench_wheel_rail() -> dict:
    """A wheel-rail case from profiles (``corrsim contact solve``): S1002 on 50E3 at 1:40, the left wheel of a
    wheelset 2 mm to the right, 50 kN, steady rolling at 30 km/h on 0.2 mm elements; the whole case (geometry,
    vertical approach, re-centred patch, steady solve) in seconds, and its contact elements."""
    from corrsim.cases.case_file import parse_case
    from corrsim.cases.contact_case import solve_case

    case = parse_case({"material": {"shear_modulus": _G, "poisson_ratio": _NU}, "friction": {"coefficient": 0.6},
                       "geometry": {"wheel": "S1002", "rail": "50E3", "inclination": 0.025, "nominal_radius": 0.4125,
                                    "lateral_shift": 0.002, "yaw": -0.001},
                       "load": {"vertical_force": 5.0e4},
                       "kinematics": {"speed": 8.333, "angular_velocity": 20.2012},
                       "solver": {"method": "kalker", "mode": "steady", "element_size": [2e-4, 2e-4]}}, "bench")
    solve_case(case)                                   # compile / load the numba cache
    t0 = time.perf_counter()
    res = solve_case(case)
    wall = time.perf_counter() - t0
    return {"wheel_rail_case_s": wall, "contact_elements": sum(p["n_contact"] for p in res["patches"]),
            "patches": len(res["patches"]), "fallback_count": res["fallback"]}


def bench_dynamics(quick: bool = False) -> dict:
    """Wall times of the full run and the continuation run of the default car on the reference curve."""
    import tempfile
    from pathlib import Path

    from corrsim.run.simulate import simulate
    from corrsim.study.study import study_from

    def figures(summary, wall):
        return {"wall_s": wall, "solve_s": summary["wall_time_s"], "steps": summary["steps"],
                "us_per_step": summary["us_per_step"], "contact_element_s": summary["contact_element_s"],
                "exudyn_and_rest_s": summary["wall_time_s"] - summary["contact_element_s"]}

    out = {}
    study = study_from()          # the reference case
    with tempfile.TemporaryDirectory() as tmp:
        run_in, cont = Path(tmp) / "run_in", Path(tmp) / "continuation"
        start = 185.0 if quick else 0.0
        t0 = time.perf_counter()
        summary = simulate(study, run_in, start=start, to=205.0, restart_at=190.0)
        out["run_in"] = dict(figures(summary, time.perf_counter() - t0), start=start, end=205.0)
        t0 = time.perf_counter()
        summary = simulate(study, cont, start=start, to=205.0, from_state=run_in)
        out["continuation"] = dict(figures(summary, time.perf_counter() - t0), start=190.0, end=205.0)
    return out


def _reference_run(overrides: dict, command: str) -> tuple:
    """The reference study with ``overrides`` of its config in a temporary run directory: (wall time s, summary)."""
    import tempfile

    from corrsim.run.iterate import run_iterate
    from corrsim.study.study import study_from

    import signal

    def stopped(signum, frame):                  # SIGTERM as Ctrl-C: the temporary run directory is removed
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stopped)
    try:
        with tempfile.TemporaryDirectory(prefix="corrsim-bench-", ignore_cleanup_errors=True) as tmp:
            t0 = time.perf_counter()
            summary = run_iterate(study_from(None, {"study": {"passes": 40000}, **overrides}), tmp, command)
            return time.perf_counter() - t0, summary
    finally:
        signal.signal(signal.SIGTERM, previous)


def _study_figures(wall: float, summary: dict) -> dict:
    return {"wall_s": wall, "timings": summary.get("timings"),
            "dominant_wavelength": summary.get("dominant_wavelength"),
            "growth_db": (summary.get("growth_per_iteration_db") or [None])[-1],
            "wear_volume": summary.get("wear_volume"), "band_levels": summary.get("band_levels")}


def bench_reference_study() -> dict:
    """The reference study as ``corrsim iterate --passes 40000`` runs it (2 workers), in a temporary run
    directory: wall time in all, the run-in, dynamics and re-evaluation times, the dominant wavelength and its
    growth, and the worn volume per wheelset (to compare the results of faster variants)."""
    wall, summary = _reference_run({}, "corrsim bench --reference-study")
    out = _study_figures(wall, summary)
    out["reference_study_wall_s"] = out.pop("wall_s")
    return out


def compare_studies(fast: dict, accurate: dict) -> dict:
    """The fast run's results against the careful one's (both :func:`_study_figures`): the largest difference of
    the final 1/3-octave band levels (dB, over the bands both have), each wheelset's worn volume relative to the
    careful one's, and both dominant wavelengths (m)."""
    a = {round(b["wavelength"], 6): b["final_db"] for b in accurate.get("band_levels") or []}
    f = {round(b["wavelength"], 6): b["final_db"] for b in fast.get("band_levels") or []}
    common = sorted(set(a) & set(f))
    worn = {w: fast["wear_volume"][w] / v - 1.0 for w, v in (accurate.get("wear_volume") or {}).items()
            if v and w in (fast.get("wear_volume") or {})}
    return {"max_band_difference_db": max((abs(f[w] - a[w]) for w in common), default=None), "bands": len(common),
            "worn_volume_difference": worn,
            "dominant_wavelength": {"fast": fast.get("dominant_wavelength"),
                                    "accurate": accurate.get("dominant_wavelength")}}


def bench_compare_accurate() -> dict:
    """The reference study with the fast defaults and with the careful settings it replaced: the full run-in
    from the tangent (``section.run_in = "full"``), the re-evaluation in equal 2 m pieces to the section's end
    (no short tail pieces) and the worn profile ramped in over 4 m (``mesh.transition_length``, 1 m now). Both run
    here, one after the other; returns both runs' figures and :func:`compare_studies`."""
    from corrsim.run import reevaluation

    fast = _study_figures(*_reference_run({}, "corrsim bench --reference-study"))
    tail = reevaluation.TAIL_PIECE_LENGTH
    reevaluation.TAIL_PIECE_LENGTH = reevaluation.PIECE_LENGTH
    try:
        accurate = _study_figures(*_reference_run({"section": {"run_in": "full"}, "mesh": {"transition_length": 4.0}},
                                                  "corrsim bench --reference-study --compare-accurate"))
    finally:
        reevaluation.TAIL_PIECE_LENGTH = tail
    return {"reference_study_wall_s": fast["wall_s"], "accurate_wall_s": accurate["wall_s"],
            "fast": fast, "accurate": accurate, **compare_studies(fast, accurate)}


def run_benchmarks(quick: bool = False, dynamics: bool = True, reference_study: bool = False,
                   compare_accurate: bool = False) -> dict:
    """Run all benchmarks; ``quick`` uses fewer contacts and repeats and no full vehicle run."""
    n = 20000 if quick else 200000
    out = {
        "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
        "python": platform.python_version(),
        "fastsim_solves_per_s": bench_fastsim((10, 8), n),
        "fastsim_solves_per_s_40x40": bench_fastsim((40, 40), max(n // 20, 1000)),
        "fastsim_single_call_us": bench_fastsim_single(500 if quick else 2000),
        "geometry_table_build_s": bench_geometry_table(1 if quick else 3),
    }
    scaling = [bench_kalker(1e-3, 50 if quick else 200), bench_kalker(0.5e-3, 20 if quick else 100)]
    if not quick:
        scaling.append(bench_kalker(0.25e-3, 20))
    out["kalker_transient_steps_per_s"] = 1e3 / scaling[0]["ms_per_step"]
    out["kalker_scaling"] = scaling
    out["wheel_rail"] = bench_wheel_rail()
    out["wheel_rail_case_s"] = out["wheel_rail"]["wheel_rail_case_s"]
    out["fallback_count"] = sum(k["fallback_count"] for k in scaling) + out["wheel_rail"]["fallback_count"]
    if not quick:
        out["large_patch"] = bench_large_patch()
        out["fallback_count"] += out["large_patch"]["fallback_count"]
    if dynamics:
        runs = bench_dynamics(quick)
        out["continuation_190_205_wall_s"] = runs["continuation"]["wall_s"]
        if not quick:
            out["full_run_0_205_wall_s"] = runs["run_in"]["wall_s"]
        out["dynamics"] = runs
    if compare_accurate:
        out["reference_study"] = bench_compare_accurate()
        out["reference_study_wall_s"] = out["reference_study"]["reference_study_wall_s"]
        out["accurate_wall_s"] = out["reference_study"]["accurate_wall_s"]
    elif reference_study:
        out["reference_study"] = bench_reference_study()
        out["reference_study_wall_s"] = out["reference_study"]["reference_study_wall_s"]
    return out


def format_benchmarks(res: dict) -> str:
    lines = [
        f"machine                         {res['machine']}, Python {res['python']}",
        f"FASTSIM 10x8 (metro, 1 mm)      {res['fastsim_solves_per_s']:12,.0f} solves/s (batched, one core)",
        f"FASTSIM 40x40                   {res['fastsim_solves_per_s_40x40']:12,.0f} solves/s",
        f"FASTSIM single Python call      {res['fastsim_single_call_us']:12.1f} us",
        f"geometry table (201 shifts)     {res['geometry_table_build_s']:12.3f} s",
        f"Kalker transient, 1 mm          {res['kalker_transient_steps_per_s']:12,.0f} steps/s",
    ]
    lines += [f"  {k['element_size'] * 1e3:5.2f} mm {k['grid'][0]:3d}x{k['grid'][1]:<3d}        "
              f"{k['ms_per_step']:8.3f} ms/step (normal {k['normal_ms_per_step']:.3f}, tangential "
              f"{k['tangential_ms_per_step']:.3f}), normal {k['normal_ms_per_case']:.3f} ms/case, steady "
              f"{k['steady_ms_per_case']:.2f} ms/case ({k['steady_newton_iterations']} Newton iterations, "
              f"{k['fallback_count']} fallbacks)"
              for k in res["kalker_scaling"]]
    w = res["wheel_rail"]
    lines.append(f"wheel-rail case, 0.2 mm        {w['wheel_rail_case_s']:12.2f} s ({w['contact_elements']} contact "
                 f"elements, {w['patches']} patch(es)); steady fallbacks in all {res['fallback_count']}")
    if "large_patch" in res:
        g = res["large_patch"]
        lines.append(f"conformal patch, 0.1 mm        {g['large_patch_s']:12.1f} s ({g['contact_elements']} contact "
                     f"elements), peak memory {g['peak_rss_bytes'] / 1e9:.2f} GB")
    if "reference_study" in res:
        r = res["reference_study"]
        fast = r.get("fast", r)
        lines.append(f"reference study (40,000 passes)  {r['reference_study_wall_s'] / 60:10.1f} min wall on 2 workers "
                     f"(dominant {fast['dominant_wavelength'] * 100:.1f} cm, growth {fast['growth_db']:.2f} dB)")
        if "accurate" in r:
            a = r["accurate"]
            worn = ", ".join(f"wheelset {w} {v:+.2%}" for w, v in sorted(r["worn_volume_difference"].items()))
            lines.append(f"  careful settings               {r['accurate_wall_s'] / 60:10.1f} min wall (dominant "
                         f"{a['dominant_wavelength'] * 100:.1f} cm); final bands within "
                         f"{r['max_band_difference_db']:.3f} dB, worn volume {worn}")
            for name, run in (("fast", fast), ("careful", a)):
                t = run.get("timings") or {}
                lines.append(f"  {name:<8} run-in {t.get('run_in_s', 0):6.1f} s, dynamics {t.get('dynamics_s', 0):6.1f} s, "
                             f"re-evaluation after it {t.get('reevaluation_s', 0):5.1f} s")
    if "dynamics" in res:
        runs = res["dynamics"]
        for name, d in ((f"run-in {runs['run_in']['start']:g}-205 m", runs["run_in"]),
                        ("continuation 190-205 m", runs["continuation"])):
            lines.append(f"dynamics, {name:<22} {d['wall_s']:8.1f} s wall, {d['steps']} steps, "
                         f"{d['us_per_step']:.0f} us/step, wheel-rail element {d['contact_element_s']:.1f} s")
    return "\n".join(lines)
