"""Modal analyses behind ``corrsim modes``: the free-free flexible wheelset (and, later, the coupled system)."""

from __future__ import annotations

import numpy as np

from contact.errors import InputError

MIN_OWN_ENERGY = 0.3     # a mode of a wheelset's subsystem: this much of its energy in the wheelset and its track


def own_energy(mode: dict, wheelset: int) -> float:
    """Share of a mode row's kinetic energy (:func:`mode_rows`) in ``wheelset`` and the track under it (its rigid
    motion, its bending and torsion, the rails and sleeper of its moving track)."""
    return sum(e for g, e in mode.get("energy", {}).items()
               if g.startswith(f"wheelset{wheelset} ") or g.startswith(f"track{wheelset} "))


def wheelset_report(n_modes: int = 12, maxh: float = 0.05, axle_box_mass: float = 0.0) -> dict:
    """Mass (kg), inertia [Ixx, Iyy, Izz] (kg m^2, y along the axle) and the lowest free-free flexible modes
    (Hz, with shape labels) of the default flexible wheelset with ``axle_box_mass`` (kg per box) on its
    journals, with Table 3.1 of the thesis (no axle boxes) for comparison."""
    from models.wheelset_fe import THESIS_TABLE_3_1, WheelsetGeometry, wheelset_modes

    if not 1 <= n_modes <= 60:
        raise InputError(f"number of modes must be between 1 and 60, got {n_modes}")
    modes = wheelset_modes(WheelsetGeometry(axle_box_mass=axle_box_mass), n_modes=n_modes, maxh=maxh)
    out = modes.to_dict()
    out["distinct"] = [{"frequency": f, "label": lab} for f, lab in modes.distinct()]
    out["reference"] = {"source": "seed thesis, Table 3.1", "mass": THESIS_TABLE_3_1["mass"],
                        "inertia": list(THESIS_TABLE_3_1["inertia"]),
                        "modes": [{"frequency": f, "label": lab} for f, lab in THESIS_TABLE_3_1["modes"]]}
    return out


def format_wheelset(rep: dict) -> str:
    ref = rep["reference"]
    lines = [f"mass     {rep['mass']:8.1f} kg        (thesis {ref['mass']:.0f} kg)",
             "inertia  " + ", ".join(f"{v:.1f}" for v in rep["inertia"]) + " kg m^2 (Ixx, Iyy, Izz; thesis "
             + ", ".join(f"{v:.0f}" for v in ref["inertia"]) + ")",
             f"{'mode':>4} {'frequency':>10}  label"]
    lines += [f"{k + 1:4d} {m['frequency']:8.1f} Hz  {m['label']}" for k, m in enumerate(rep["modes"])]
    lines.append("thesis: " + ", ".join(f"{m['frequency']:.0f} Hz {m['label']}" for m in ref["modes"]))
    return "\n".join(lines)


def steady_linearisation(study, from_state=None, settle_from: float | None = None, settle_to: float | None = None,
                         step: float | None = None):
    """The study's vehicle-track system in steady curving, linearised (:func:`models.linearise.linearise_by_flow`)
    with the normal receptance of the leading bogie's low-rail wheels. The steady state comes from a
    ``corrsim simulate`` run directory (``from_state``: its state.npz; the run must have been made with the same
    study, checked against its run.json) or from a run-in from ``settle_from`` to ``settle_to`` (m; default 25 m
    into the study's circular curve for 12 m: 175 -> 187 m on the reference curve). The model is always the
    study's: a run directory never chooses code. Returns a dict: system, modes, time, position, measured speed
    (m/s), step (s)."""
    import json
    import math
    from pathlib import Path

    from models.linearise import linearise_by_flow
    from models.runner import dynamics_failure, load_state, solve_explicit

    from corrsim.errors import ConfigError

    if from_state is not None:
        run_dir = Path(from_state)
        from corrsim.record.rundir import read_checked_json

        run = read_checked_json(run_dir / "run.json", ("start",), dict, "", f"{run_dir}/run.json")
        try:
            settle_from = float(run["start"])
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"{run_dir}: not a corrsim simulate run directory ({exc})") from None
        saved = run.get("config")
        if not isinstance(saved, dict):
            raise ConfigError(f"{run_dir}: its run.json records no study config (made by an older corrsim); "
                              "simulate it again")
        mine = json.loads(json.dumps(study.config.to_dict()))       # tuples as lists, as read back
        differ = [f"{sec}.{k}" for sec in ("study", "track", "profiles", "material", "track_model", "vehicle")
                  for k in set(mine[sec]) | set(saved.get(sec, {}))
                  if not (sec == "study" and k in ("passes", "passes_per_iteration", "seed"))
                  and mine[sec].get(k) != saved.get(sec, {}).get(k)]
        if differ:
            raise ConfigError(f"{run_dir} was simulated with another study ({', '.join(sorted(differ)[:6])} "
                              "differ): give its config with --config")
    if settle_from is None:
        settle_from = study.layout.curve_start + 25.0
    if settle_to is None:
        settle_to = settle_from + 12.0
    speed = study.config.study.speed / 3.6
    step = study.config.dynamics.step_at(study.config.study.speed) if step is None else step
    period = study.config.dynamics.sample_distance / speed
    step = period / math.ceil(period / step - 1e-9)
    system = study.build_system(speed, settle_from)
    system.mbs.Assemble()
    if from_state is not None:
        t = load_state(system, Path(from_state) / "state.npz", study.state_fingerprint())
        # the speed its run measured (the leading wheelset's mean over its record, from its histories)
        summary = read_checked_json(Path(from_state) / "summary.json", ("travel",), dict, "",
                                    f"{from_state}/summary.json")
        try:
            measured = float(summary["travel"]["wheelsets"]["1"]["speed"]["mean"])
        except (ValueError, KeyError, TypeError) as exc:
            raise ConfigError(f"{from_state}: its summary.json records no measured speed ({exc}): simulate it "
                              "again") from None
    else:
        if not settle_to > settle_from:
            raise ConfigError("the run-in must end beyond its start")
        t = (settle_to - settle_from) / speed
        # the last metre (at most half the settling) apart, to read the speed the leading wheelset had on it
        t_before = t - min(1.0, 0.5 * (settle_to - settle_from)) / speed
        try:
            solve_explicit(system.mbs, t_before, step, integrator=study.config.dynamics.integrator)
            arc_before = float(system.element.arc[0])
            solve_explicit(system.mbs, t, step, start_time=t_before, integrator=study.config.dynamics.integrator)
        except InputError:
            raise
        except Exception as exc:         # a derailment in the settling run: exit 1 and one line, no traceback
            raise dynamics_failure(system.mbs, system.element, exc) from None
        measured = (float(system.element.arc[0]) - arc_before) / (t - t_before)
    position = float(system.element.arc.mean())
    # the low-rail wheel of each of the first two wheelsets (the leading bogie's): wheel index 2 (w - 1) + side
    modes = linearise_by_flow(system.mbs, t, step, system.element, contact=(study.low_side, None),
                              more_contacts=[(2 + study.low_side, None)])
    return {"system": system, "modes": modes, "time": t, "position": position, "measured_speed": measured,
            "step": step}


def mode_rows(study, lin: dict, modes=None, max_frequency: float = 1000.0) -> list:
    """The oscillating modes (1 Hz to ``max_frequency``) of a linearisation (``modes``: another set of the same
    system's modes, e.g. with a varied track), sorted by frequency: frequency, damping, wavelength at the measured
    speed, contact shares, the kinetic energy per coordinate group and the leading wheelset's and its track's
    displacements in the shape (:func:`models.linearise.mode_shapes`) and its axle's centre line
    (:func:`models.linearise.axle_lines`)."""
    from models.linearise import axle_lines, coordinate_groups, modal_energy, mode_shapes

    modes = lin["modes"] if modes is None else modes
    groups = coordinate_groups(lin["system"])
    heading = float(study.layout.heading(lin["position"]))
    energy = modal_energy(modes, modes.mass, groups, heading)
    shapes = mode_shapes(modes, groups, heading)
    axles = axle_lines(lin["system"], modes, groups, heading)
    rows = []
    for r in np.argsort(modes.frequency):
        lam = modes.eigenvalues[r]
        f = float(modes.frequency[r])
        if lam.imag < 0 or not (1.0 <= f <= max_frequency) or abs(lam.imag) < 1e-9:
            continue          # conjugates, drift and overdamped (real) modes
        top = list(energy[r].items())[:3]
        rows.append({"frequency": f, "damped_frequency": float(lam.imag / (2 * np.pi)),
                     "wavelength": lin["measured_speed"] / f,       # where the mode would show on the rail, m
                     "damping_ratio": float(modes.damping_ratio[r]),
                     "contact_share": float(modes.contact_share[r]),
                     "contact_share_wheelset2": float(modes.contact_shares[1, r]),
                     "label": ", ".join(f"{g} {100 * e:.0f} %" for g, e in top if e >= 0.05),
                     "energy": {g: float(e) for g, e in energy[r].items() if e >= 0.01},
                     # the leading wheelset's and its track's displacements: (relative amplitude, phase deg)
                     "shape": {k: [a, p] for k, (a, p) in shapes[r].items()},
                     # the leading wheelset's axle centre line in the shape: stations (m) and complex
                     # vertical and longitudinal displacements, on the scale of "shape"
                     "axle": axles[r]})
    return rows


def coupled_report(study, from_state=None, settle_from: float | None = None, settle_to: float | None = None,
                   max_frequency: float = 1000.0, step: float | None = None) -> dict:
    """Eigenfrequencies (Hz), damping ratios and modal energy of the study's vehicle-track system linearised in
    steady curving (:func:`steady_linearisation`), with each mode's share in the normal receptance of the leading
    wheelset's low-rail wheel (all its patches; ``contact_share``) and of the second wheelset's
    (``contact_share_wheelset2``)."""
    lin = steady_linearisation(study, from_state, settle_from, settle_to, step)
    rows = mode_rows(study, lin, max_frequency=max_frequency)
    flexible = [w + 1 for w, f in enumerate(study.flexible_wheelsets) if f and study.config.study.flexible]
    side = ("left", "right")[study.low_side]
    return {"wheelsets": f"flexible {flexible}" if flexible else "rigid", "position": lin["position"],
            "time": lin["time"], "friction": study.config.study.friction, "speed": study.config.study.speed / 3.6,
            "measured_speed": lin["measured_speed"], "step": lin["step"],
            "contact": f"wheelset 1, low ({side}) rail, all patches", "modes": rows}


def format_coupled(rep: dict) -> str:
    lines = [f"vehicle-track modes in steady curving at {rep['position']:.1f} m ({rep['wheelsets']}, "
             f"{rep['measured_speed'] * 3.6:.2f} km/h measured); share = part of the normal receptance at "
             f"{rep['contact']}; wavelength = measured speed / f",
             f"{'f (Hz)':>8} {'lambda (cm)':>11} {'zeta':>6} {'share':>6}  main energy"]
    lines += [f"{m['frequency']:8.1f} {m['wavelength'] * 100:11.2f} {m['damping_ratio']:6.3f} "
              f"{m['contact_share']:6.3f}  {m['label']}" for m in rep["modes"]]
    return "\n".join(lines)
