"""One passage of the vehicle over the track (``corrsim simulate``): model loading, run, outputs.

Outputs in the run directory (written atomically): ``contacts.parquet`` (per-contact time histories, one
sample per ``sample_distance`` of travel), ``summary.json`` (per wheelset over the last ``summary_length``
metres: lateral displacement, normal and lateral forces, creepages per wheel, flange contact; and ``travel`` and
``section``: each wheelset's speed and travel per sample, read from its histories, over the whole record and
over the study's section), ``state.npz``
(restart state at ``restart_at`` if the run passes it, else at its end) and ``run.json`` (resolved settings and
versions).
"""

from __future__ import annotations

import math
import os
import platform
import time
from pathlib import Path

import numpy as np

from contact.errors import InputError

from models.errors import DynamicsError

from corrsim.errors import ConfigError
from corrsim.store import atomic_write_json

FLANGE_ANGLE = 0.6    # rad (34 deg): a patch steeper than this is on the flange (S1002: root 29 deg, flank 70 deg)


def _progress_bar(position0: float, to: float, start: float, speed: float):
    """A tqdm bar over the simulated distance (m) on a terminal and its per-sample update; (None, None)
    otherwise (or without tqdm)."""
    import sys

    if not sys.stderr.isatty():
        return None, None
    try:
        from tqdm import tqdm
    except ImportError:
        return None, None
    bar = tqdm(total=round(to - position0, 3), unit="m", desc=f"dynamics {position0:.1f}-{to:.1f} m", leave=False,
               file=sys.stderr, bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} m [{elapsed}<{remaining}]")
    state = {"shown": position0}

    def update(t):
        here = start + speed * t
        if here - state["shown"] >= 0.1:
            bar.update(here - state["shown"])
            state["shown"] = here

    return bar, update


def read_rail_surface(path):
    """(x0, dx, y0, dy, dz) from a rail surface file (.npz with scalars x0, dx, y0, dy in m and dz of shape
    (2 rails [left, right], nx, ny) in m: height above the design profile at track arc length x0 + i dx and rail
    profile coordinate y0 + j dy)."""
    from contact.files import read_npz

    z = read_npz(path, "rail surface", ConfigError)
    try:
        values = tuple(float(z[k]) for k in ("x0", "dx", "y0", "dy")) + (np.array(z["dz"], dtype=float),)
    except (KeyError, ValueError, TypeError) as exc:
        raise ConfigError(f"cannot read rail surface {path}: {type(exc).__name__}: {exc}") from None
    dz = values[4]
    if dz.ndim != 3 or dz.shape[0] != 2 or min(dz.shape[1:]) < 2 or not np.all(np.isfinite(dz)) \
            or not (values[1] > 0 and values[3] > 0):
        raise ConfigError(f"rail surface {path}: dz must be finite with shape (2, nx >= 2, ny >= 2) and the "
                          "spacings dx, dy positive")
    return values


def body_positions(system, layout) -> dict:
    """Arc length (m), lateral offset (m, + left) and yaw (rad, + anticlockwise from above) relative to the
    track of each vehicle body at the end of a run."""
    import exudyn as exu

    ovt = exu.OutputVariableType
    centre = float(np.mean(system.element.arc))
    out = {}
    for name, (_, node, _, ref) in system.vehicle.bodies.items():
        p = np.asarray(system.mbs.GetNodeOutput(node, ovt.Position))
        rot = np.asarray(system.mbs.GetNodeOutput(node, ovt.RotationMatrix)).reshape(3, 3)
        s = centre + float(ref[0])
        for _ in range(5):
            x, y = layout.position(s)
            th = float(layout.heading(s))
            s += (p[0] - float(x)) * math.cos(th) + (p[1] - float(y)) * math.sin(th)
        x, y = layout.position(s)
        th = float(layout.heading(s))
        lateral = -(p[0] - float(x)) * math.sin(th) + (p[1] - float(y)) * math.cos(th)
        yaw = math.atan2(rot[1, 0], rot[0, 0]) - th
        out[name] = {"arc": s, "lateral": lateral, "yaw": (yaw + math.pi) % (2 * math.pi) - math.pi}
    return out


# m: how far the wheelsets may trail the held car body's schedule at the end of a run (the suspensions' deflection
# under the curving resistance: about 5 mm on the reference curve); a coasting car falls metres short
REACH_TOLERANCE = 0.05
SPEED_WINDOW = 0.1    # m of travel over which a speed is measured (the samples' own spacing is checked apart)


def travel_statistics(contacts, start: float = -math.inf, end: float = math.inf) -> dict:
    """Per wheelset (str), from its recorded samples whose arc length ``s`` lies in [start, end] (m): its
    ``speed`` (m/s: the mean over that stretch, and the smallest and largest over windows of
    :data:`SPEED_WINDOW` of travel) and its ``travel_per_sample`` (m: min, median, max of the arc length between
    successive samples). A wheelset with fewer than two samples there is left out. The speed is the car's as
    the wheels see it, read from the histories, not the speed it was told to run at."""
    out = {}
    for w, g in contacts.groupby("wheelset", sort=True):
        first = g.drop_duplicates("t").sort_values("t")
        first = first[(first.s >= start) & (first.s <= end)]
        t, s = first.t.to_numpy(), first.s.to_numpy()
        if t.size < 2:
            continue
        travel = np.diff(s)
        every = max(1, int(round(SPEED_WINDOW / max(float(np.median(travel)), 1e-12))))
        marks = np.arange(0, t.size, every)            # whole windows (a shorter last one would be noise)
        if marks.size < 2:
            marks = np.array([0, t.size - 1])
        window = np.diff(s[marks]) / np.diff(t[marks])
        out[str(int(w))] = {"speed": {"mean": float((s[-1] - s[0]) / (t[-1] - t[0])), "min": float(window.min()),
                                      "max": float(window.max())},
                            "travel_per_sample": {"min": float(travel.min()), "median": float(np.median(travel)),
                                                  "max": float(travel.max())},
                            "from": float(s[0]), "to": float(s[-1])}
    return out


def steady_start_options(study, start: float) -> dict:
    """The relaxation of a steady-curving start at ``start`` (m, vehicle centre) with the study's
    ``section.relax_length`` and ``relax_rate``, as :func:`simulate`'s keyword arguments; refused where the
    curvature under the car changes within the relaxation."""
    from corrsim.study.track import constant_curvature

    sec = study.config.section
    offsets = list(study.wheelset_offsets) or [0.0]
    lo, hi = start + min(offsets), start + sec.relax_length + max(offsets)
    if lo < 0 or not constant_curvature(study.layout, lo, hi):
        raise ConfigError(f"a steady-curving start needs the same curvature under the whole car from {start:g} m "
                          f"over the relaxation ({sec.relax_length:g} m): start in the circle or on the tangent")
    return {"relax_length": sec.relax_length, "relax_rate": sec.relax_rate}


def _holding_its_folder(function):
    """``function(study, out, ...)`` run while this process holds ``out`` (:meth:`RunDirectory.locked`) and,
    when ``out`` lies in a ``corrsim iterate`` run directory (its run-in), that directory too: a simulation
    never writes beside another process's run. An iterate run directory itself is not a simulation's folder
    (its ``summary.json`` is the run's)."""
    import functools
    from contextlib import ExitStack

    from corrsim.record.rundir import RunDirectory

    @functools.wraps(function)
    def held(study, out, *args, **kwargs):
        out = Path(out)
        if RunDirectory(out).is_run_directory():
            raise ConfigError(f"{out} is a corrsim iterate run directory; give corrsim simulate a folder of its own")
        with ExitStack() as stack:
            if RunDirectory(out.parent).is_run_directory():
                stack.enter_context(RunDirectory(out.parent).locked())
            stack.enter_context(RunDirectory(out).locked())
            return function(study, out, *args, **kwargs)

    return held


@_holding_its_folder
def simulate(study, out, start: float = 175.0, to: float = 205.0, from_state=None, restart_at: float = 190.0,
             sample_distance: float | None = None, summary_length: float = 0.5,
             record_from: float | None = None, rail_surface=None, record_distance: float | None = None,
             on_sample=None, relax_length: float = 0.0, relax_rate: float = 0.0) -> dict:
    """Run one passage of the study's vehicle from ``start`` (or from the state in ``from_state``) to ``to``
    (m, vehicle centre), its car body held at the study's speed (:mod:`models.speed_hold`), at the study's
    friction, on its track; the run ends where the held vehicle reaches ``to`` (its wheelsets' arc lengths
    are checked to be there within :data:`REACH_TOLERANCE`), integrated by the study's ``dynamics.integrator``; the
    largest step is its ``dynamics.step_at(speed)`` (s), shortened to a whole number of steps per
    ``sample_distance`` (m of travel, default the study's ``dynamics.sample_distance``). The histories keep one
    sample per ``record_distance`` (m, a whole multiple of ``sample_distance``; default ``sample_distance``):
    a coarser record of a long run that leaves the time step, and so the motion, unchanged. Returns the
    summary (also written to ``out/summary.json``). ``on_sample(t, recorder)``, if given, is called at every
    recorded sample before it is recorded (the recorder holds the samples before t), e.g. to start work on the
    samples while the dynamics runs. ``relax_length`` (m, > 0 only for a run from ``start``): the first that many metres
    of travel under the relaxation damping of :mod:`models.steady_start` at ``relax_rate`` (1/s), the steady-curving
    start; the rest of the run is the model alone."""
    import exudyn as exu

    from models.recorder import ContactRecorder
    from models.runner import dynamics_failure, load_state, save_state, solve_explicit

    config = study.config
    friction, speed_kmh = config.study.friction, config.study.speed
    if not (to > start >= 0):
        raise ConfigError(f"--to ({to} m) must lie beyond the start ({start} m)")
    step, integrator = config.dynamics.step_at(speed_kmh), config.dynamics.integrator
    if sample_distance is None:
        sample_distance = config.dynamics.sample_distance
    layout_end = study.layout.end - max(study.wheelset_offsets, default=0.0)   # the leading wheelset's end
    if to > layout_end:
        raise ConfigError(f"--to ({to:g} m) lies beyond the track layout: it ends at {study.layout.end:.1f} m "
                          f"(tangent, transition and one full circle), so the vehicle centre can reach "
                          f"{layout_end:.1f} m")
    out = Path(out)
    surface = read_rail_surface(rail_surface) if rail_surface is not None else None   # inputs before outputs
    state_file = None
    if from_state is not None:
        state_file = Path(from_state) / "state.npz" if Path(from_state).is_dir() else Path(from_state)
        if not state_file.is_file():
            raise ConfigError(f"no restart state at {state_file}")
    speed = speed_kmh / 3.6
    # a whole number of steps per sample, so the histories are sampled exactly every sample_distance
    period = sample_distance / speed
    step = period / math.ceil(period / step - 1e-9)
    every = 1 if record_distance is None else round(record_distance / sample_distance)
    if every < 1 or abs(every * sample_distance - (record_distance or sample_distance)) > 1e-9 * every:
        raise ConfigError(f"the record distance ({record_distance} m) must be a whole multiple of the sample "
                          f"distance ({sample_distance} m)")
    layout = study.layout
    system = study.build_system(speed, start)
    damper = None
    if relax_length > 0:
        if state_file is not None:
            raise ConfigError("a relaxation belongs to a run from its start, not to a continuation")
        from models.steady_start import RelaxationDamper

        damper = RelaxationDamper(system, layout, speed, relax_rate)
    if surface is not None:
        system.element.set_rail_surface(*surface)
    centre_offset = float(np.mean(study.wheelset_offsets)) if study.wheelset_offsets else 0.0
    recorder = ContactRecorder(system.mbs, system.element, speed, every * sample_distance, step=step,
                               start_position=record_from,
                               schedule=None if system.hold is None else system.hold.vehicle_centre)
    system.mbs.Assemble()
    t0 = 0.0
    if state_file is not None:
        t0 = load_state(system, state_file, study.state_fingerprint())
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create the run directory {out}: {exc.strerror or exc}") from None
    # the car is held on its schedule (models.speed_hold), so the run ends by position: where the held
    # vehicle centre reaches `to` (checked from the wheelsets' arc lengths after the run)
    position0 = system.hold.vehicle_centre(t0) if system.hold is not None else start + speed * t0
    t_end = t0 + (to - position0) / speed
    bar, update = _progress_bar(position0, to, position0 - speed * t0, speed)
    if update is not None or on_sample is not None:
        def sampled(t):
            if update is not None:
                update(t)
            if on_sample is not None:
                on_sample(t, recorder)
        recorder.on_sample = sampled
    if t_end <= t0:
        raise ConfigError(f"the state is already at {position0:.3f} m, beyond --to {to} m")
    wall = time.perf_counter()
    t_restart = t0 + (restart_at - position0) / speed
    # the restart state goes to a staging file and replaces state.npz only when the whole run succeeded, so a
    # failing run leaves an earlier run's outputs in the directory untouched
    staged = out / ".state.partial.npz"
    try:
        if damper is not None:
            # whole steps: the relaxation ends at a step boundary
            t_relax = min(t_end, t0 + round(relax_length / speed / step) * step)
            solve_explicit(system.mbs, t_relax, step, start_time=t0, integrator=integrator)
            damper.switch_off()
            t0_run = t_relax
        else:
            t0_run = t0
        if t0_run < t_restart < t_end:
            solve_explicit(system.mbs, t_restart, step, start_time=t0_run, integrator=integrator)
            save_state(system, t_restart, staged, study.state_fingerprint())
            solve_explicit(system.mbs, t_end, step, start_time=t_restart, integrator=integrator)
        else:
            if t_end > t0_run + 0.5 * step:
                solve_explicit(system.mbs, t_end, step, start_time=t0_run, integrator=integrator)
            save_state(system, t_end, staged, study.state_fingerprint())
    except InputError:
        staged.unlink(missing_ok=True)
        raise
    except Exception as exc:
        # a derailment, a wheel off its rail or a diverged state: the dynamics' failure, not bad input (exit 1)
        staged.unlink(missing_ok=True)
        raise dynamics_failure(system.mbs, system.element, exc, centre_offset) from None
    wall = time.perf_counter() - wall
    if bar is not None:
        bar.close()
    df = recorder.to_pandas()
    if len(df) == 0 or not np.all(np.isfinite(df.normal_force)):
        raise DynamicsError("the dynamics failed: the passage produced no finite contact samples")
    reached = float(np.mean(system.element.arc)) - centre_offset
    if reached < to - REACH_TOLERANCE:
        raise DynamicsError(f"the dynamics failed: the vehicle reached {reached:.3f} m, short of --to {to:g} m "
                            "(it was not held at its speed)")
    recorder.to_parquet(out / "contacts.parquet")
    os.replace(staged, out / "state.npz")
    tail = df[df.t >= df.t.max() - summary_length / speed]
    summary = {"wheelsets": []}
    for w, group in tail.groupby("wheelset"):
        entry = {"wheelset": int(w), "lateral_displacement": float(group.lateral.mean()),
                 "yaw": float(group.yaw.mean())}
        for side, g in group.groupby("side"):
            by_time = g.groupby("t")
            entry[side] = {"normal_force": float(by_time.normal_force.sum().mean()),
                           "lateral_force": float(by_time.fy.sum().mean()),
                           "xi": float(g.xi.mean()), "eta": float(g.eta.mean()), "phi": float(g.phi.mean()),
                           "flange_contact": bool((g.contact_angle > FLANGE_ANGLE).any()),
                           "patches": int(by_time.size().max())}
        summary["wheelsets"].append(entry)
    summary["bodies"] = body_positions(system, layout)
    sec = config.section
    summary["travel"] = {"study_speed": speed, "wheelsets": travel_statistics(df)}
    summary["section"] = {"start": sec.start, "end": sec.start + sec.length,
                          "wheelsets": travel_statistics(df, sec.start, sec.start + sec.length)}
    steps = int(round((t_end - t0) / step))
    summary.update(start=position0, end=to, speed=speed, friction=friction, wall_time_s=wall, integrator=integrator,
                   step=step,
                   steps=steps, samples=int(df.t.nunique()), us_per_step=wall / steps * 1e6,
                   contact_element_s=system.element.evaluation_time,
                   contact_evaluations=system.element.evaluations)
    atomic_write_json(out / "summary.json", summary)
    import corrsim

    atomic_write_json(out / "run.json", {
        "config": config.to_dict(), "study": study.describe(), "inputs": study.input_hashes(),
        "start": start, "to": to, "from_state": None if from_state is None else str(from_state),
        "restart_at": restart_at, "step": step, "sample_distance": sample_distance, "record_from": record_from,
        "record_distance": every * sample_distance,
        "rail_surface": None if rail_surface is None else str(rail_surface),
        "parameters": study.vehicle_parameters,
        "versions": {"corrsim": corrsim.__version__, "exudyn": exu.__version__, "numpy": np.__version__,
                     "python": platform.python_version()}})
    return summary
