"""The iteration loop of ``corrsim iterate``: dynamics -> contact re-evaluation -> wear -> rail update.

Each iteration runs a continuation of the study's vehicle over the section on the current rail surface
(:func:`corrsim.run.simulate.simulate`), re-evaluates the studied rail's contacts of the selected wheelsets with
Kalker's method (:mod:`corrsim.run.reevaluation`), multiplies one passage's Archard wear by the passages per
iteration and updates the rail (:class:`corrsim.study.rail_state.RailState`). The run directory
(:class:`corrsim.record.rundir.RunDirectory`) makes it resumable. Positions: the vehicle's position is its centre; the
continuation runs start where the leading selected wheelset is before the worn-profile transition and end where
the trailing one is the re-evaluation grid's half length and ``margin`` beyond the section. The car is held at
the study speed (:mod:`models.speed_hold`); a passage whose measured section speed is off by more than
:data:`SPEED_TOLERANCE`, or whose wear leaves part of the section unworn by a studied wheelset, is refused.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time

import numpy as np

from corrsim.analysis.growth import class_growth, final_summary
from corrsim.analysis.spectra import band_mean, rail_line, spectra
from corrsim.errors import ConfigError
from corrsim.record.results import IterationResult, load_results
from corrsim.record.rundir import RunDirectory
from corrsim.run.legs import leg_job, leg_worker, passage_wear, run_leg, traffic_legs
from corrsim.store import atomic_write_json, atomic_write_npz
from corrsim.study.rail_state import RailState
from corrsim.study.study import SIDES, Study
from corrsim.study.track import constant_curvature


# m of travel between the run-in's recorded samples: its curving histories (entry, transition, curve; thesis figs
# 4.2-4.5) at 20 samples per metre. The time step stays the study's (a whole number per 1 mm sample): a coarser
# step for the run-in alone gave another curving state (at 2e-4 s against 1.2e-4 s, on the track before its rails
# rolled: the flexible bogie's trailing wheelset 0.8 mm further out, the leading wheelset's yaw 2 % larger, its
# wear 30 % more), and on the rolling rails the step is bound by stability (corrsim.study.schema.DynamicsConfig)
RUN_IN_RECORD_DISTANCE = 0.05


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


# relative: a passage whose speed over the section (the slowest or fastest 0.1 m window of any studied wheelset;
# the means lie between them) differs from the study's by more than this is refused
SPEED_TOLERANCE = 0.005


def run_positions(study: Study) -> dict:
    """Wheelset offsets (m, + forward), the restart position of the continuation runs and their end (m,
    vehicle centre), and the run-in: how (``run_in``: "steady" or "full", :class:`corrsim.study.schema.SectionConfig`)
    and where its vehicle centre starts (``run_in_from``, m; the continuations are built there too). The end is
    where the last studied wheelset has passed the section's end by the re-evaluation grid's half length (its
    last contacts' wear reaches the end) and the margin."""
    config = study.config
    offsets = list(study.wheelset_offsets)
    xs = [offsets[w - 1] for w in config.contact.wheelsets]
    sec = config.section
    # the leading wheelset starts before the worn-profile transition (no step onto a partly worn rail)
    restart = sec.start - max(xs) - max(sec.margin, config.mesh.transition_length + 0.1)
    end = sec.start + sec.length + config.contact.half_length - min(xs) + sec.margin
    if end + max(offsets) > study.layout.end:
        raise ConfigError(f"the section ends beyond the track layout ({study.layout.end:.1f} m: tangent, transition "
                          "and one full circle)")
    steady_from = restart - sec.relax_length - sec.settle_length
    steady = steady_from + min(offsets) >= 0.0 and constant_curvature(study.layout, steady_from + min(offsets),
                                                                      restart + max(offsets))
    # unless the study says, the steady start where it can be and is the shorter run-in
    mode = sec.run_in or ("steady" if steady and steady_from >= sec.run_in_start else "full")
    if mode == "steady" and not steady:
        raise ConfigError(f"the steady-curving start needs the same curvature under the whole car from "
                          f"{steady_from:.1f} m to the restart position {restart:.1f} m (vehicle centre), and the track "
                          f"changes curvature there: set section.run_in = \"full\"")
    start = steady_from if mode == "steady" else sec.run_in_start
    if restart <= start:
        raise ConfigError(f"the run-in start ({start} m) must lie before the restart position "
                          f"({restart:.3f} m, vehicle centre)")
    return {"wheelset_offsets": offsets, "restart": restart, "end": end, "run_in": mode, "run_in_from": start}


def run_in_options(study: Study, positions: dict) -> dict:
    """The keyword arguments of :func:`corrsim.run.simulate.simulate` for the run-in of ``positions``: its relaxation
    for a steady-curving start, nothing for a full one."""
    from corrsim.run.simulate import steady_start_options

    if positions["run_in"] != "steady":
        return {}
    return steady_start_options(study, positions["run_in_from"])


def initial_rail(study: Study) -> RailState:
    """The rail state before the first passage: the configured initial irregularity on the mesh (seeded)."""
    from corrsim.analysis.roughness import harmonic_irregularity, iso3095_realisation, lateral_irregularity, read_irregularity

    config = study.config
    m, r, sec = config.mesh, config.roughness, config.section
    rail = RailState(sec.start, sec.length, m.dx, m.u_min, m.du, m.nu, m.ramp_length, m.transition_length)
    length = max(sec.length + 2 * m.dx, 10.0)     # the realisation is exact over its own length
    # the studied rail first: it gets the seed itself (and a harmonic roughness its given phases), so a mirrored
    # study (a right-hand curve) has mirrored input
    sides = (study.studied_side, 1 - study.studied_side) if r.both_rails else (study.studied_side,)
    for k, side in enumerate(sides):
        seed = config.study.seed + k
        if r.kind == "none":
            continue
        if r.kind == "iso3095":
            irr = iso3095_realisation(length, m.dx, seed, r.shortest, r.longest)
        elif r.kind == "harmonic":
            irr = harmonic_irregularity(r.wavelengths, r.amplitudes, length, m.dx, seed, random_phase=k > 0)
        else:
            irr = read_irregularity(r.file, m.dx, sec.length)
        lateral = lateral_irregularity(irr.x, r.lateral_amplitude, seed=seed) if r.lateral_amplitude else None
        rail.set_irregularity(side, irr.z, lateral)
    return rail


def section_speed(study: Study, dynamics: dict, what: str) -> dict:
    """The studied wheelsets' speed over the section (m/s: mean, and min and max over 0.1 m windows) from a
    passage's ``summary.json`` (``dynamics``), checked: a studied wheelset without samples in the section, or a
    speed beyond :data:`SPEED_TOLERANCE` of the study's, is refused (``what`` names the passage)."""
    speed = study.config.study.speed / 3.6
    section = dynamics.get("section", {}).get("wheelsets", {})
    entries = []
    for w in study.config.contact.wheelsets:
        entry = section.get(str(w))
        if entry is None:
            raise ConfigError(f"{what}: wheelset {w} has no samples in the section")
        entries.append(entry["speed"])
    out = {"mean": float(np.mean([e["mean"] for e in entries])), "min": float(min(e["min"] for e in entries)),
           "max": float(max(e["max"] for e in entries))}
    worst = max(abs(out["min"] / speed - 1.0), abs(out["max"] / speed - 1.0))
    if worst > SPEED_TOLERANCE:
        raise ConfigError(f"{what}: the car ran the section at {out['min'] * 3.6:.2f}-{out['max'] * 3.6:.2f} km/h, "
                          f"not the study's {speed * 3.6:g} km/h within {SPEED_TOLERANCE:.1%}")
    return out


def worn_extent(study: Study, rail: RailState, depth: dict, what: str) -> dict:
    """Per studied wheelset (str), the part of the section its passage wore (``worn_from``, ``worn_to``: the first
    and last rail-mesh node along the track with wear, m), from its wear depth on the mesh (``depth``, by
    wheelset); a passage that leaves more than one mesh spacing at either end of the section unworn by a studied
    wheelset is refused (``what`` names the passage)."""
    out = {}
    sec = study.config.section
    end = sec.start + sec.length
    for w in study.config.contact.wheelsets:
        d = depth.get(w)
        worn = np.flatnonzero(d.sum(axis=1) > 0) if d is not None else np.zeros(0, dtype=int)
        if worn.size == 0:
            raise ConfigError(f"{what}: wheelset {w} wore nothing of the section")
        lo, hi = float(rail.x[worn[0]]), float(rail.x[worn[-1]])
        if lo > sec.start + rail.dx * 1.0001 or hi < end - rail.dx * 1.0001:
            raise ConfigError(f"{what}: wheelset {w} wore only {lo:.3f}-{hi:.3f} m of the section {sec.start:g}-"
                              f"{end:g} m: the passage must cover the whole section")
        out[str(w)] = {"worn_from": lo, "worn_to": hi}
    return out


def plan_iterate(study: Study, out=None) -> dict:
    """What ``corrsim iterate`` would do with ``study`` (in the run directory ``out``, whose path is checked),
    every input checked (the initial rail built), nothing run or written: iterations, passages, run positions,
    the rail mesh's size, what the study resolved."""
    if out is not None:
        RunDirectory(out).check_path()
    config = study.config
    positions = run_positions(study)
    rail = initial_rail(study)
    return {"iterations": config.iterations, "passes": config.study.passes,
            "passes_per_iteration": config.study.passes_per_iteration, "run_in_start": config.section.run_in_start,
            **positions, "rail_mesh": {"nx": int(rail.x.size), "nu": int(rail.u.size)}, "study": study.describe(),
            "inputs": study.input_hashes()}


def _progress(total: int, initial: int):
    if sys.stderr.isatty():
        try:
            from tqdm import tqdm

            return tqdm(total=total, initial=initial, unit="iteration", desc="corrsim iterate", file=sys.stderr)
        except ImportError:
            pass
    return None


def run_iterate(study: Study, out, command: str = "corrsim iterate", scheduler: str | None = None) -> dict:
    """Run (or resume) a study in ``out``; returns the final summary. The parallel work of an iteration (the
    traffic classes, else the re-evaluation's jobs) goes to a process pool of ``contact.workers`` or, given a
    Dask ``scheduler`` (an address, or "local"), to that cluster; the results do not depend on where it ran."""
    from corrsim.run.simulate import simulate

    config = study.config
    run = RunDirectory(out)
    positions = run_positions(study)
    if study.traffic:
        positions = dict(positions, traffic={cls.name: run_positions(s) for cls, s in study.traffic})
    rail0 = run.rail_file(0)
    # the initial rail reads the roughness file: before anything is written, so bad input leaves nothing behind
    initial = None if rail0.exists() else initial_rail(study)
    with run.locked():                  # one process per run directory
        manifest = run.prepare(study, command, positions)
        n_iter = config.iterations
        side = study.studied_side
        done = run.completed_iterations()
        run.check_iterations(done + 1, n_iter)
        started = time.perf_counter()
        run_in_s = 0.0
        for leg in traffic_legs(study, run, manifest):
            if (leg.run_in / "summary.json").exists():
                continue
            where = manifest if leg.name is None else manifest["traffic"][leg.name]
            restart, start = where["restart"], where["run_in_from"]
            _log(f"run-in ({where['run_in']}) {start:g} -> {restart:.3f} m" + ("" if leg.name is None else f" ({leg.name})"))
            t0 = time.perf_counter()
            simulate(leg.study, leg.run_in, start, restart, restart_at=restart, record_from=start,
                     record_distance=RUN_IN_RECORD_DISTANCE, **run_in_options(leg.study, where))
            run_in_s += time.perf_counter() - t0
        if not rail0.exists():
            rail0.parent.mkdir(parents=True, exist_ok=True)
            (initial or initial_rail(study)).save(rail0)
        results = load_results(run)
        pool = None
        if done < n_iter:
            from corrsim.pool import executor

            pool = executor(config.contact.workers, scheduler)
        bar = _progress(n_iter, done)
        try:
            for k in range(done + 1, n_iter + 1):
                result = run_iteration(study, run, manifest, k, side, pool)
                results.append(result)
                if bar is not None:
                    bar.update(1)
                else:
                    _log(f"iteration {k}/{n_iter}: dynamics {result.timings['dynamics_s']:.1f} s, "
                         f"re-evaluation {result.timings['reevaluation_s']:.1f} s, wear volume "
                         f"{result.wear_volume_per_passage_total:.3e} m^3 per passage")
        finally:
            if bar is not None:
                bar.close()
            if pool is not None:
                pool.shutdown()
        final = final_summary(study, run, results)
        final["wall_time_this_call_s"] = time.perf_counter() - started
        final["timings"]["run_in_s"] = run_in_s or final["timings"].get("run_in_s", 0.0)
        atomic_write_json(run.path / "summary.json", final)
        return final


def run_iteration(study: Study, run: RunDirectory, manifest: dict, k: int, side: int, pool) -> IterationResult:
    """One iteration, assembled in a hidden directory and renamed into place when complete. With a traffic
    mix, every class runs its continuation and re-evaluation on the same rail, and the rail update is the
    share-weighted sum of their wear times the passages per iteration (a single class: exactly the study). With
    a process pool the classes run in parallel, one per worker."""
    config = study.config
    it_dir = run.iteration(k)
    if it_dir.exists():
        shutil.rmtree(it_dir)            # an interrupted iteration starts again from its beginning
    work = run.partial(k)
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    rail = RailState.load(run.rail_file(k - 1))
    surface = work / "surface.npz"
    rail.save_surface_grid(surface, study.rail_profile_slopes)
    per_wheelset, per_class, all_jobs, speeds, extents = {}, {}, [], {}, {}
    t_dyn = t_re = 0.0
    band = None
    legs = traffic_legs(study, run, manifest)
    done = {}
    if len(legs) > 1 and pool is not None:
        # the classes of a traffic mix in parallel, each in one worker (its dynamics, then its re-evaluation)
        futures = {leg.name: pool.submit(leg_worker, leg_job(leg, run.rail_file(k - 1), surface,
                                                             leg.dynamics_folder(work), side)) for leg in legs}
        done = {name: f.result() for name, f in futures.items()}
    for leg in legs:
        out = leg.dynamics_folder(work)
        # else the re-evaluation runs beside the dynamics, piece by piece as the recorder fills; the dynamics
        # keeps one core of its own (without workers, the same pieces are solved here afterwards)
        passage = done.get(leg.name) or run_leg(leg, rail, side, out, surface, pool,
                                                in_flight=config.contact.workers - 1)
        t_dyn, t_re = t_dyn + passage.dynamics_s, t_re + passage.reevaluation_s
        jobs = passage.jobs
        if not jobs:
            raise ConfigError(f"iteration {k}: no {config.contact.rail}-rail contacts of wheelsets "
                              f"{list(config.contact.wheelsets)} in the section"
                              + ("" if leg.name is None else f" (traffic class {leg.name!r})"))
        if band is None:                 # the running band of the (first class's) leading wheelset
            band = passage.band_u
        mine = passage_wear(jobs, rail.wear[side].shape)
        for w, d in mine.items():
            per_wheelset.setdefault(w, np.zeros_like(rail.wear[side]))
            per_wheelset[w] += d if leg.share == 1.0 else leg.share * d
        what = leg.what(k)
        speeds[leg.name] = section_speed(leg.study, json.loads((out / "summary.json").read_text()), what)
        extents[leg.name] = worn_extent(leg.study, rail, mine, what)
        if leg.name is not None:
            per_class[leg.name] = (leg.share, mine)
        all_jobs += [(leg.share, r) for r in jobs]
    passes = config.study.passes_per_iteration
    previous_line = rail_line(rail, side, band)
    new = rail.copy()
    for depth in per_wheelset.values():
        new.wear[side] += passes * depth
    wear_lines = {w: band_mean(rail, d, band) for w, d in per_wheelset.items()}
    for name, (_, mine) in per_class.items():
        wear_lines.update({f"{name}:{w}": band_mean(rail, d, band) for w, d in mine.items()})
    spec = spectra(new, side, band, config.roughness.shortest, config.roughness.longest, previous_line, wear_lines)
    if per_class:
        spec["class_growth_db"] = class_growth(rail, side, band, passes, per_class, config.roughness)
    cell = rail.dx * rail.du
    result = IterationResult(
        iteration=k, passes=k * passes, side=SIDES[side],
        wear_volume_per_passage={str(w): float(d.sum() * cell) for w, d in per_wheelset.items()},
        wear_volume_per_passage_total=float(sum(d.sum() for d in per_wheelset.values()) * cell),
        max_wear_depth=float(new.wear[side].max()),
        lost_volume_per_passage=float(sum(share * r.lost_volume for share, r in all_jobs)),
        reevaluated_steps=int(sum(r.steps for _, r in all_jobs)),
        skipped_steps=int(sum(r.skipped for _, r in all_jobs)),
        skipped_grid=int(sum(r.skipped_grid for _, r in all_jobs)),
        skipped_convergence=int(sum(r.skipped_convergence for _, r in all_jobs)),
        max_pressure=float(max(r.max_pressure for _, r in all_jobs)),
        section_speed=speeds[None] if None in speeds else speeds,
        worn=extents[None] if None in extents else extents,
        timings={"dynamics_s": t_dyn, "reevaluation_s": t_re,
                 "reevaluation_cpu_s": float(sum(r.seconds for _, r in all_jobs))},
        classes={name: {"share": share, "wear_volume_per_passage": {str(w): float(d.sum() * cell)
                                                                    for w, d in mine.items()}}
                 for name, (share, mine) in per_class.items()})
    arrays = {f"wheelset{w}": d for w, d in per_wheelset.items()}
    for name, (_, mine) in per_class.items():
        arrays.update({f"class_{name}_wheelset{w}": d for w, d in mine.items()})
    atomic_write_npz(work / "wear.npz", compressed=True, **arrays, u=rail.u, x=rail.x)
    new.save(work / "rail.npz")
    atomic_write_json(work / "spectra.json", spec)
    atomic_write_json(work / "summary.json", result.to_dict())
    os.replace(work, it_dir)             # the whole iteration appears at once
    return result
