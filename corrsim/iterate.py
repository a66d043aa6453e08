"""The iteration loop of ``corrsim iterate``: dynamics -> contact re-evaluation -> wear -> rail update.

Run directory (every file written atomically; an iteration is complete when its ``summary.json`` exists)::

    config.toml          resolved study configuration
    manifest.json        command, versions, seed, wheelset positions, derived run positions
    run_in/              corrsim simulate from run_in_start to the restart position (state.npz)
    iterations/0000/     rail.npz (initial rail state)
    iterations/0001/     dynamics/ (contacts.parquet, summary.json, ...), wear.npz (wear of one passage per
                         wheelset), rail.npz (after the update), spectra.json, summary.json
    summary.json         totals after the last iteration

Re-running the same command on the same directory resumes after the last complete iteration; a directory made
with another configuration is refused. Positions: the vehicle's position is its centre; the continuation runs
start where the leading selected wheelset is ``margin`` before the section and end where the trailing one is
``margin`` beyond it.
"""

from __future__ import annotations

import json
import math
import os
import platform
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from .config import Config
from .errors import ConfigError
from .rail_state import LEFT, RIGHT, RailState
from .store import atomic_write_json, atomic_write_text

MANIFEST_VERSION = 1


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def wheelset_offsets(model: str) -> list:
    """Longitudinal positions (m, from the vehicle centre, + forward) of the model's wheelsets, in order."""
    from models.vehicle import VehicleBuilder

    from .simulate import load_vehicle_module

    module = load_vehicle_module(model)
    builder = VehicleBuilder()
    module.build(builder, dict(module.PARAMETERS))
    return [float(x) for _, x, _ in builder.wheelsets]


def run_positions(config: Config) -> dict:
    offsets = wheelset_offsets(config.study.model)
    selected = config.contact.wheelsets
    if max(selected) > len(offsets):
        raise ConfigError(f"contact.wheelsets {list(selected)}: the model has {len(offsets)} wheelsets")
    xs = [offsets[w - 1] for w in selected]
    sec = config.section
    # the leading wheelset starts before the worn-profile transition (no step onto a partly worn rail)
    restart = sec.start - max(xs) - max(sec.margin, config.mesh.transition_length + 0.1)
    end = sec.start + sec.length - min(xs) + sec.margin
    if restart <= sec.run_in_start:
        raise ConfigError(f"the run-in start ({sec.run_in_start} m) must lie before the restart position "
                          f"({restart:.3f} m, vehicle centre)")
    return {"wheelset_offsets": offsets, "restart": restart, "end": end}


def initial_rail(config: Config) -> RailState:
    """The rail state before the first passage: the configured initial irregularity on the mesh (seeded)."""
    from .roughness import harmonic_irregularity, iso3095_realisation, lateral_irregularity, read_irregularity

    m, r, sec = config.mesh, config.roughness, config.section
    rail = RailState(sec.start, sec.length, m.dx, m.u_min, m.du, m.nu, m.ramp_length, m.transition_length)
    length = max(sec.length + 2 * m.dx, 10.0)     # the realisation is exact over its own length
    sides = (LEFT, RIGHT) if r.both_rails else (_study_side(config),)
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


def _study_side(config: Config) -> int:
    """Index of the studied rail: the low rail is the inner one, the left rail of the left-hand reference curve."""
    from .track import TrackLayout

    left_curve = TrackLayout().left
    low = LEFT if left_curve else RIGHT
    return low if config.contact.rail == "low" else 1 - low


# --------------------------------------------------------------------------------------- re-evaluation
def _reevaluate_job(job: dict) -> dict:
    """One contact sequence (worker process): Kalker re-evaluation and Archard wear on the rail mesh."""
    from contact import rail_50e3, wheel_s1002
    from contact.reevaluate import ReevaluationSettings, reevaluate_sequence
    from contact.surface import RailSurface
    from wear import WearMesh, archard_depth, slip_distance

    t0 = time.perf_counter()
    settings = ReevaluationSettings(**job["settings"])
    inclined = rail_50e3().transformed(angle=math.atan(settings.inclination))
    rail = RailSurface(inclined, job["x"], job["irregularity"], job["wear"], job["wear_y"])
    mesh = WearMesh(job["x"][0], job["x"][1] - job["x"][0], job["x"].size, job["u"][0], job["u"][1] - job["u"][0],
                    job["u"].size)
    k, hardness = job["wear_coefficient"], job["hardness"]
    area = settings.element_size ** 2

    def on_step(res, x_centres, u_centres):
        depth = archard_depth(res.pressure, slip_distance(res.shift_x, res.shift_y), k, hardness)
        mesh.add(depth, x_centres, u_centres, area)

    summary = reevaluate_sequence(job["samples"], rail, wheel_s1002(), settings, on_step, mirror=job["mirror"])
    return {"wheelset": job["wheelset"], "slot": job["slot"], "depth": mesh.depth, "lost": mesh.lost_volume,
            "steps": summary.steps, "skipped": summary.skipped, "max_pressure": summary.max_pressure,
            "mean_contact_elements": summary.mean_contact_elements, "seconds": time.perf_counter() - t0}


def _jobs(config: Config, contacts, rail: RailState, side: int) -> list:
    from contact.reevaluate import SAMPLE_FIELDS, inclined_lateral
    from contact import rail_50e3

    sec, k = config.section, config.contact
    side_name = ("left", "right")[side]
    settings = {"element_size": k.element_size, "half_length": k.half_length, "half_width": k.half_width,
                "friction": config.study.friction, "tolerance": k.tolerance}
    inclined = rail_50e3().transformed(angle=math.atan(0.025))
    wear_y = inclined_lateral(inclined, rail.u, math.atan(0.025))
    # a lateral shift of the profile lowers the surface by slope * shift: carried as extra "wear" on the mesh
    removed = rail.wear[side]
    if rail.lateral is not None:
        removed = removed + rail.lateral[side][:, None] * inclined.height_slope(rail.u)[1][None, :]
    jobs = []
    selected = contacts[(contacts.side == side_name) & contacts.wheelset.isin(list(k.wheelsets))
                        & (contacts.contact_x >= sec.start - k.half_length)
                        & (contacts.contact_x <= sec.start + sec.length + k.half_length)]
    for wheelset, g in selected.groupby("wheelset", sort=True):
        samples = _one_contact_per_sample(g, SAMPLE_FIELDS)
        jobs.append({"wheelset": int(wheelset), "slot": -1, "mirror": side == RIGHT,
                     "samples": samples, "settings": settings,
                     "x": rail.x, "u": rail.u, "irregularity": rail.irregularity[side], "wear": removed,
                     "wear_y": wear_y, "wear_coefficient": config.wear.coefficient,
                     "hardness": config.wear.hardness})
    # longest first, so two workers finish together
    return sorted(jobs, key=lambda j: -j["samples"]["contact_x"].size)


def _one_contact_per_sample(g, fields) -> dict:
    """One contact problem per time sample of a wheel: the pose, position and creepages of its most loaded
    point, the total normal force, and the grid centred at the force-weighted rail coordinate of its points."""
    g = g.sort_values(["t", "normal_force"], ascending=[True, False])
    total = g.groupby("t", sort=True).normal_force.transform("sum")
    weighted_u = (g.rail_u * g.normal_force).groupby(g.t).transform("sum") / total
    g = g.assign(total_force=total, grid_u=weighted_u)
    first = g.groupby("t", sort=True).head(1)
    out = {f: first[f].to_numpy() for f in fields}
    out["normal_force"] = first.total_force.to_numpy()
    out["grid_u"] = first.grid_u.to_numpy()
    return out


def reevaluate(config: Config, contacts, rail: RailState, side: int, pool=None) -> list:
    jobs = _jobs(config, contacts, rail, side)
    if pool is None:
        results = [_reevaluate_job(j) for j in jobs]
    else:
        results = list(pool.map(_reevaluate_job, jobs))
    return sorted(results, key=lambda r: (r["wheelset"], r["slot"]))


# --------------------------------------------------------------------------------------- spectra
def rail_line(rail: RailState, side: int, band_u: float, half_band: float = 3e-3) -> np.ndarray:
    """Longitudinal rail roughness (m) of one rail along its running band: irregularity minus the wear averaged
    over the mesh nodes within ``half_band`` of ``band_u``."""
    near = np.abs(rail.u - band_u) <= half_band
    if not near.any():
        near = np.abs(rail.u - band_u) == np.min(np.abs(rail.u - band_u))
    return rail.irregularity[side] - rail.wear[side][:, near].mean(axis=1)


def spectra(config: Config, rail: RailState, side: int, band_u: float, previous_line=None, wear_lines=None):
    from .roughness import third_octave_levels, transfer_function

    r = config.roughness
    keep = rail.x >= rail.start + rail.ramp_length
    line = rail_line(rail, side, band_u)
    centres, levels = third_octave_levels(line[keep], rail.dx, r.shortest, r.longest)
    out = {"band_u": band_u, "third_octave": [{"wavelength": float(c),
                                                "level_db": float(v) if np.isfinite(v) else None}
                                               for c, v in zip(centres, levels)]}
    if previous_line is not None and wear_lines:
        out["transfer_function"] = {}
        for w, wear_line in wear_lines.items():
            c12, h = transfer_function(previous_line[keep], wear_line[keep], rail.dx, r.shortest, r.longest, 12)
            out["transfer_function"][str(w)] = [{"wavelength": float(c), "magnitude": float(abs(v)),
                                                 "phase": float(np.angle(v))}
                                                for c, v in zip(c12, h) if np.isfinite(v)]
    return out, line


# --------------------------------------------------------------------------------------- run directory
def _versions() -> dict:
    import numba
    import scipy

    import corrsim

    out = {"corrsim": corrsim.__version__, "python": platform.python_version(), "numpy": np.__version__,
           "scipy": scipy.__version__, "numba": numba.__version__}
    try:
        import exudyn

        out["exudyn"] = exudyn.__version__
    except ImportError:
        pass
    return out


def prepare_directory(config: Config, out: Path, command: str) -> dict:
    """Create or check the run directory; returns the manifest. A directory of another config is refused
    before anything in it is touched."""
    out = Path(out)
    saved = out / "config.toml"
    if saved.exists():
        from .config import load_config

        try:
            previous = load_config(saved)
        except ConfigError as exc:
            raise ConfigError(f"{out}: its config.toml is unreadable ({exc}); use another --out") from None
        def results_relevant(c):       # the worker count does not change results: a resume may change it
            d = c.to_dict()
            d["contact"].pop("workers")
            return d

        if results_relevant(previous) != results_relevant(config):
            diff = [f"{s}.{k}" for s, vals in results_relevant(config).items() for k, v in vals.items()
                    if results_relevant(previous)[s][k] != v]
            raise ConfigError(f"{out} was made with a different config ({', '.join(diff)} differ); use another "
                              "--out or the same options")
        manifest = json.loads((out / "manifest.json").read_text())
        return manifest
    if out.exists() and any(p.name != "manifest.json" for p in out.iterdir()):   # a manifest alone: killed here
        raise ConfigError(f"{out} exists and is not a corrsim iterate run directory (no config.toml)")
    out.mkdir(parents=True, exist_ok=True)
    positions = run_positions(config)
    manifest = {"version": MANIFEST_VERSION, "command": command, "seed": config.study.seed,
                "versions": _versions(), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **positions}
    atomic_write_json(out / "manifest.json", manifest)
    atomic_write_text(saved, config.to_toml())        # last: marks the directory as initialised
    return manifest


def completed_iterations(out: Path) -> int:
    k = 0
    while (Path(out) / "iterations" / f"{k + 1:04d}" / "summary.json").exists():
        k += 1
    return k


def _progress(total: int, initial: int):
    if sys.stderr.isatty():
        try:
            from tqdm import tqdm

            return tqdm(total=total, initial=initial, unit="iteration", desc="corrsim iterate", file=sys.stderr)
        except ImportError:
            pass
    return None


def run_iterate(config: Config, out, command: str = "corrsim iterate") -> dict:
    """Run (or resume) a study in ``out``; returns the final summary."""
    from .simulate import simulate

    out = Path(out)
    manifest = prepare_directory(config, out, command)
    n_iter = config.iterations
    side = _study_side(config)
    done = completed_iterations(out)
    started = time.perf_counter()
    timings = {"run_in_s": 0.0}
    run_in = out / "run_in"
    if not (run_in / "summary.json").exists():
        _log(f"run-in {config.section.run_in_start:g} -> {manifest['restart']:.3f} m")
        t0 = time.perf_counter()
        simulate(run_in, config.study.model, config.study.friction, config.study.speed, config.section.run_in_start,
                 manifest["restart"], restart_at=manifest["restart"], flexible=config.study.flexible,
                 record_from=max(config.section.run_in_start, manifest["restart"] - 1.0))   # histories unused
        timings["run_in_s"] = time.perf_counter() - t0
    rail0 = out / "iterations" / "0000" / "rail.npz"
    if not rail0.exists():
        rail0.parent.mkdir(parents=True, exist_ok=True)
        initial_rail(config).save(rail0)
    pool = None
    if config.contact.workers > 1 and done < n_iter:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(config.contact.workers, mp_context=mp.get_context("spawn"))
    bar = _progress(n_iter, done)
    try:
        for k in range(done + 1, n_iter + 1):
            _iteration(config, out, manifest, k, side, pool, simulate)
            summary = json.loads((out / "iterations" / f"{k:04d}" / "summary.json").read_text())
            if bar is not None:
                bar.update(1)
            else:
                _log(f"iteration {k}/{n_iter}: dynamics {summary['timings']['dynamics_s']:.1f} s, "
                     f"re-evaluation {summary['timings']['reevaluation_s']:.1f} s, wear volume "
                     f"{summary['wear_volume_per_passage_total']:.3e} m^3 per passage")
    finally:
        if bar is not None:
            bar.close()
        if pool is not None:
            pool.shutdown()
    final = final_summary(config, out)
    final["wall_time_this_call_s"] = time.perf_counter() - started
    final["timings"]["run_in_s"] = timings["run_in_s"] or final["timings"].get("run_in_s", 0.0)
    atomic_write_json(out / "summary.json", final)
    return final


def _iteration(config: Config, out: Path, manifest: dict, k: int, side: int, pool, simulate) -> None:
    import pandas as pd

    prev_dir = out / "iterations" / f"{k - 1:04d}"
    it_dir = out / "iterations" / f"{k:04d}"
    if it_dir.exists():
        shutil.rmtree(it_dir)            # an interrupted iteration starts again from its beginning
    work = it_dir.parent / f".{k:04d}.partial"
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    rail = RailState.load(prev_dir / "rail.npz")
    from contact import rail_50e3

    slope = rail_50e3().transformed(angle=math.atan(0.025)).height_slope(rail.u)[1]
    rail.save_surface_grid(work / "surface.npz", slope)
    t0 = time.perf_counter()
    simulate(work / "dynamics", config.study.model, config.study.friction, config.study.speed,
             config.section.run_in_start, manifest["end"], from_state=out / "run_in",
             restart_at=manifest["end"], flexible=config.study.flexible, rail_surface=work / "surface.npz",
             sample_distance=config.contact.element_size)        # one sample per element of travel
    t_dyn = time.perf_counter() - t0
    contacts = pd.read_parquet(work / "dynamics" / "contacts.parquet")
    t0 = time.perf_counter()
    results = reevaluate(config, contacts, rail, side, pool)
    t_re = time.perf_counter() - t0
    if not results:
        raise ConfigError(f"iteration {k}: no {config.contact.rail}-rail contacts of wheelsets "
                          f"{list(config.contact.wheelsets)} in the section")
    per_wheelset = {}
    for r in results:
        per_wheelset.setdefault(r["wheelset"], np.zeros_like(rail.wear[side]))
        per_wheelset[r["wheelset"]] += r["depth"]
    passes = config.study.passes_per_iteration
    band_u = _band_u(contacts, config, side)
    previous_line = rail_line(rail, side, band_u)
    new = rail.copy()
    for depth in per_wheelset.values():
        new.wear[side] += passes * depth
    wear_lines = {w: _band_mean(rail, d, band_u) for w, d in per_wheelset.items()}
    spec, _ = spectra(config, new, side, band_u, previous_line, wear_lines)
    cell = rail.dx * rail.du
    summary = {
        "iteration": k, "passes": k * passes, "side": ("left", "right")[side],
        "wear_volume_per_passage": {str(w): float(d.sum() * cell) for w, d in per_wheelset.items()},
        "wear_volume_per_passage_total": float(sum(d.sum() for d in per_wheelset.values()) * cell),
        "max_wear_depth": float(new.wear[side].max()),
        "lost_volume_per_passage": float(sum(r["lost"] for r in results)),
        "reevaluated_steps": int(sum(r["steps"] for r in results)),
        "skipped_steps": int(sum(r["skipped"] for r in results)),
        "max_pressure": float(max(r["max_pressure"] for r in results)),
        "timings": {"dynamics_s": t_dyn, "reevaluation_s": t_re,
                    "reevaluation_cpu_s": float(sum(r["seconds"] for r in results))},
    }
    np.savez_compressed(work / "wear.npz", **{f"wheelset{w}": d for w, d in per_wheelset.items()}, u=rail.u,
                        x=rail.x)
    new.save(work / "rail.npz")
    atomic_write_json(work / "spectra.json", spec)
    atomic_write_json(work / "summary.json", summary)
    os.replace(work, it_dir)             # the whole iteration appears at once


def _band_u(contacts, config: Config, side: int) -> float:
    """Force-weighted mean rail coordinate u (m) of the studied contacts of the leading selected wheelset."""
    sec = config.section
    sel = contacts[(contacts.side == ("left", "right")[side]) & (contacts.wheelset == min(config.contact.wheelsets))
                   & (contacts.contact_x >= sec.start) & (contacts.contact_x <= sec.start + sec.length)]
    if len(sel) == 0:
        return 0.0
    return float(np.average(sel.rail_u, weights=sel.normal_force))


def _band_mean(rail: RailState, depth: np.ndarray, band_u: float, half_band: float = 3e-3) -> np.ndarray:
    near = np.abs(rail.u - band_u) <= half_band
    if not near.any():
        near = np.abs(rail.u - band_u) == np.min(np.abs(rail.u - band_u))
    return depth[:, near].mean(axis=1)


def final_summary(config: Config, out: Path) -> dict:
    """Totals over the completed iterations: wear per wheelset, leading/trailing ratio, band levels initial and
    final, dominant wavelength (largest level growth), growth per iteration, timings."""
    n = completed_iterations(out)
    its = [json.loads((out / "iterations" / f"{k:04d}" / "summary.json").read_text()) for k in range(1, n + 1)]
    specs = [json.loads((out / "iterations" / f"{k:04d}" / "spectra.json").read_text()) for k in range(1, n + 1)]
    result = {"iterations": n, "passes": n * config.study.passes_per_iteration, "complete": n == config.iterations,
              "timings": {"dynamics_s": sum(i["timings"]["dynamics_s"] for i in its),
                          "reevaluation_s": sum(i["timings"]["reevaluation_s"] for i in its)}}
    run_in = out / "run_in" / "summary.json"
    if run_in.exists():
        result["timings"]["run_in_s"] = json.loads(run_in.read_text()).get("wall_time_s", 0.0)
    if not its:
        return result
    per_ws = {}
    for i in its:
        for w, v in i["wear_volume_per_passage"].items():
            per_ws[w] = per_ws.get(w, 0.0) + v * config.study.passes_per_iteration
    result["wear_volume"] = per_ws
    ws = sorted(per_ws, key=int)
    if len(ws) >= 2 and per_ws[ws[1]] > 0:
        result["leading_trailing_wear_ratio"] = per_ws[ws[0]] / per_ws[ws[1]]
    rail = RailState.load(out / "iterations" / "0000" / "rail.npz")
    side = _study_side(config)
    from .roughness import third_octave_levels

    keep = rail.x >= rail.start + rail.ramp_length
    band_u = specs[0]["band_u"]
    c, initial = third_octave_levels(rail_line(rail, side, band_u)[keep], rail.dx, config.roughness.shortest,
                                     config.roughness.longest)
    def levels(spec):
        return np.array([np.nan if b["level_db"] is None else b["level_db"] for b in spec["third_octave"]])

    final = levels(specs[-1])
    growth = final - initial
    result["band_levels"] = [{"wavelength": float(w), "initial_db": float(a), "final_db": float(b)}
                             for w, a, b in zip(c, initial, final) if np.isfinite(a) and np.isfinite(b)]
    if np.any(np.isfinite(growth)):
        result["dominant_wavelength"] = float(c[int(np.nanargmax(growth))])
        result["growth_per_iteration_db"] = [float(np.nanmax(levels(s) - initial)) for s in specs]
    result["max_wear_depth"] = its[-1]["max_wear_depth"]
    return result
