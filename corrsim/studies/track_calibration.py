"""Calibration of the moving track to model properties (``corrsim track calibrate --targets``).

A target is a property of the model that a source reports, with a tolerance and a weight:

* ``receptance_peak``: the largest peak of the track's direct receptance in a direction (lateral at the head,
  vertical on the rail's axis) lies at ``frequency`` within ``tolerance`` (relative), its nearest track mode
  damped below ``damping_ratio_max``;
* ``coupled_mode``: the vehicle-track system linearised in steady curving (``wheelsets`` "rigid" or
  "flexible") has a mode within ``tolerance`` of ``frequency`` whose kinetic energy holds at least ``min`` in
  each of its ``energy`` requirements (the groups of :func:`models.linearise.coordinate_groups` whose names
  start with one of ``groups``).

A target with ``use = false`` is evaluated and reported but left out of the fit: a target this model cannot
reach with any track (its targets file says why) would otherwise pull the others off theirs.

Coupled targets linearise the study's car once about steady curving (per kind of wheelsets) and then vary only
the tracks' matrices (:class:`models.linearise.TrackVariation`): an evaluation is one eigenvalue problem. The
fit is least squares over the logarithms of the chosen parameters (scipy's trust-region reflective method,
bounded to a decade either side of the start), with per target a frequency residual (f - f_target) /
(tolerance f_target) and an energy or damping shortfall, each times the target's weight. The report gives each
target's residual and whether it holds, and the sensitivity of the fit: the singular values of the weighted
residuals' Jacobian in the log parameters (its rank: how many parameter combinations the targets fix) and per
parameter the targets that move it most; a parameter whose column is small is left free by the targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from contact.errors import InputError
from models.track_model import TrackParameters, receptance_peaks

from corrsim.errors import ConfigError
from corrsim.defaults import DATA

KINDS = ("receptance_peak", "coupled_mode")
THESIS_TARGETS = DATA / "thesis_targets.toml"

def check_fitted_ranges(params: TrackParameters, names) -> None:
    """Raise :class:`InputError` if a fitted parameter (of ``names``) lies outside its physical range, the one
    a study config holds it to (:data:`corrsim.study.schema.TRACK_MODEL_RANGES`): a fit that ends there has found no
    track (an unbounded receptance fit to a file of wrong units or nonsense runs off by tens of decades) and is
    refused, not reported; parameters without a range are not checked."""
    from corrsim.study.schema import TRACK_MODEL_RANGES

    for name in names:
        if name not in TRACK_MODEL_RANGES:
            continue
        problem = TRACK_MODEL_RANGES[name].problem(getattr(params, name))
        if problem:
            raise InputError(f"the fitted {name}{problem.replace(' is outside ', ' is outside its physical range ', 1)}: "
                             "the measurements or targets describe no track this model represents (receptance "
                             "magnitudes in m/N, phases in degrees?)")


@dataclass(frozen=True)
class EnergyRequirement:
    groups: tuple            # prefixes of coordinate-group names
    min: float               # least share of the mode's kinetic energy (0-1)


@dataclass(frozen=True)
class Target:
    name: str
    kind: str
    frequency: float                 # Hz
    tolerance: float = 0.05          # relative
    weight: float = 1.0
    direction: str = "lateral"       # receptance_peak
    damping_ratio_max: float = math.inf
    wheelsets: str = "rigid"         # coupled_mode: "rigid" or "flexible"
    energy: tuple = ()               # coupled_mode: EnergyRequirement, ...
    source: str = ""
    use: bool = True                 # in the fit; false: reported only (say why in the targets file)


@dataclass
class TargetFile:
    targets: list
    parameters: tuple                # the track parameters the targets are to fix
    path: str = ""


def read_targets(path) -> TargetFile:
    """A targets TOML file: ``[calibration] parameters = [...]`` and ``[[target]]`` tables (see the module)."""
    from corrsim.study.toml_io import read_toml

    data = read_toml(Path(path))
    where = f"targets file {path}"
    cal = data.get("calibration", {})
    if not isinstance(cal, dict):
        raise ConfigError(f"{where}: [calibration] must be a table")
    names = cal.get("parameters", ["pad_stiffness_lateral", "pad_damping_lateral"])
    known = set(TrackParameters.__dataclass_fields__)
    if not (isinstance(names, list) and names and all(isinstance(n, str) and n in known for n in names)):
        raise ConfigError(f"{where}: calibration.parameters must list track parameters (known: "
                          f"{', '.join(sorted(known))})")
    raw = data.get("target", [])
    if not (isinstance(raw, list) and raw and all(isinstance(t, dict) for t in raw)):
        raise ConfigError(f"{where}: needs at least one [[target]] table")
    targets = []
    for i, t in enumerate(raw):
        label = f"{where}: target {i + 1} ({t.get('name', 'unnamed')})"
        unknown = set(t) - set(Target.__dataclass_fields__)
        if unknown:
            raise ConfigError(f"{label}: unknown keys {', '.join(sorted(unknown))}")
        if t.get("kind") not in KINDS:
            raise ConfigError(f"{label}: kind must be one of {', '.join(KINDS)}")
        try:
            energy = tuple(EnergyRequirement(tuple(str(g) for g in e["groups"]), float(e["min"]))
                           for e in t.get("energy", ()))
            target = Target(name=str(t.get("name", f"target {i + 1}")), kind=t["kind"],
                            frequency=float(t["frequency"]), tolerance=float(t.get("tolerance", 0.05)),
                            weight=float(t.get("weight", 1.0)), direction=str(t.get("direction", "lateral")),
                            damping_ratio_max=float(t.get("damping_ratio_max", math.inf)),
                            wheelsets=str(t.get("wheelsets", "rigid")), energy=energy,
                            source=str(t.get("source", "")), use=t.get("use", True))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{label}: {exc!r} (frequency, tolerance, weight are numbers; energy a list of "
                              "{groups = [...], min = ...})") from None
        if not (target.frequency > 0 and 0 < target.tolerance < 1 and target.weight > 0
                and target.damping_ratio_max > 0 and all(0 < e.min <= 1 and e.groups for e in energy)):
            raise ConfigError(f"{label}: frequency and weight must be positive, tolerance in (0, 1), energy "
                              "minima in (0, 1]")
        if not isinstance(target.use, bool):
            raise ConfigError(f"{label}: use must be true or false")
        if target.kind == "receptance_peak" and target.direction not in ("vertical", "lateral"):
            raise ConfigError(f"{label}: direction must be vertical or lateral")
        if target.kind == "coupled_mode" and target.wheelsets not in ("rigid", "flexible"):
            raise ConfigError(f"{label}: wheelsets must be rigid or flexible")
        targets.append(target)
    return TargetFile(targets, tuple(names), str(path))


def share(energy: dict, groups) -> float:
    """The share of a mode's kinetic energy in the coordinate groups whose names start with one of ``groups``."""
    return float(sum(e for g, e in energy.items() if any(g.startswith(p) for p in groups)))


def _evaluate_receptance(target: Target, params: TrackParameters) -> dict:
    peaks = receptance_peaks(params, target.direction, 10.0, 600.0)
    top = peaks[0]
    r_f = (top["frequency"] - target.frequency) / (target.tolerance * target.frequency)
    zeta = top["damping_ratio"]
    r_z = max(0.0, zeta - target.damping_ratio_max) / min(target.damping_ratio_max, 1.0) \
        if math.isfinite(target.damping_ratio_max) else 0.0
    holds = abs(r_f) <= 1.0 and zeta < target.damping_ratio_max
    return {"frequency": top["frequency"], "damping_ratio": zeta, "mode": top["mode"], "residuals": [r_f, r_z],
            "holds": bool(holds)}


def _evaluate_coupled(target: Target, rows: list) -> dict:
    near = [m for m in rows if target.frequency / 1.5 <= m["frequency"] <= 1.5 * target.frequency]
    if not near:
        return {"frequency": math.nan, "residuals": [10.0, 5.0], "holds": False, "energy": {}}

    def score(m):
        return min((share(m["energy"], e.groups) / e.min for e in target.energy), default=1.0)

    satisfied = [m for m in near if score(m) >= 1.0]
    if satisfied:
        best = min(satisfied, key=lambda m: abs(m["frequency"] - target.frequency))
        r_e = 0.0
    else:
        best = max(near, key=score)
        r_e = (1.0 - score(best)) / 0.2          # a shortfall of a fifth of the required share is one tolerance
    r_f = (best["frequency"] - target.frequency) / (target.tolerance * target.frequency)
    return {"frequency": best["frequency"], "damping_ratio": best["damping_ratio"], "label": best.get("label", ""),
            "shares": [share(best["energy"], e.groups) for e in target.energy], "residuals": [r_f, r_e],
            "holds": bool(satisfied) and abs(r_f) <= 1.0}


class Evaluator:
    """Evaluates targets for track parameters; ``coupled`` maps "rigid"/"flexible" to a callable giving the
    coupled system's mode rows (frequency, damping_ratio, energy, label) for given track parameters."""

    def __init__(self, targets, coupled: dict | None = None):
        self.targets = list(targets)
        self.coupled = coupled or {}
        missing = {t.wheelsets for t in self.targets if t.kind == "coupled_mode"} - set(self.coupled)
        if missing:
            raise InputError(f"coupled targets need the linearised {', '.join(sorted(missing))} system")
        self.evaluations = 0

    def evaluate(self, params: TrackParameters) -> list:
        self.evaluations += 1
        rows = {k: f(params) for k, f in self.coupled.items()
                if any(t.kind == "coupled_mode" and t.wheelsets == k for t in self.targets)}
        out = []
        for t in self.targets:
            res = _evaluate_receptance(t, params) if t.kind == "receptance_peak" else _evaluate_coupled(t, rows[t.wheelsets])
            out.append(res)
        return out

    @property
    def fitted(self) -> list:
        """The targets the fit uses (``use``)."""
        return [t for t in self.targets if t.use]

    def residuals(self, params: TrackParameters) -> np.ndarray:
        """The weighted residuals of the targets in use (two per target: frequency, shortfall)."""
        return np.concatenate([t.weight * np.asarray(r["residuals"]) for t, r in zip(self.targets,
                                                                                     self.evaluate(params))
                               if t.use])


def fit(evaluator: Evaluator, start: TrackParameters, names, max_evaluations: int = 200, starts: int = 1,
        seed: int = 0) -> dict:
    """Least squares of the weighted target residuals over log(parameters) (see the module), bounded to a decade
    either side of ``start``; with ``starts`` > 1 also from that many - 1 points drawn log-uniformly in the
    bounds (seeded), keeping the lowest cost (the residuals jump where another mode becomes the nearest that
    qualifies: a local method stops in such a basin). Returns the fitted parameters, each target's result
    before and after, the sensitivity of the fit and the cost of every start."""
    from scipy.optimize import least_squares

    names = list(names)
    x0 = np.log([getattr(start, n) for n in names])
    lower, upper = x0 - math.log(10.0), x0 + math.log(10.0)

    def params(x):
        return replace(start, **{n: float(v) for n, v in zip(names, np.exp(x))})

    def residual(x):
        try:
            return evaluator.residuals(params(x))
        except InputError:
            return np.full(2 * len(evaluator.fitted), 1e3)

    rng = np.random.default_rng(seed)
    points = [x0] + [rng.uniform(lower, upper) for _ in range(max(0, starts - 1))]
    runs = []
    for x in points:
        runs.append(least_squares(residual, x, method="trf", bounds=(lower, upper), diff_step=1e-3,
                                  max_nfev=max_evaluations, x_scale=1.0))
    best = min(runs, key=lambda r: r.cost)
    before = evaluator.evaluate(start)
    fitted = params(best.x)
    after = evaluator.evaluate(fitted)
    return {"parameters": fitted, "start": start, "before": before, "after": after,
            "sensitivity": sensitivity(best.jac, names, evaluator.fitted), "cost": float(best.cost),
            "costs": [float(r.cost) for r in runs], "evaluations": int(sum(r.nfev for r in runs)),
            "status": best.message}


def sensitivity(jac: np.ndarray, names, targets) -> dict:
    """Singular values of the weighted residuals' Jacobian in log(parameters), its numerical rank (singular
    values above 1 % of the largest), and per parameter its column's norm (residual change per e-fold) and the
    target it moves most."""
    jac = np.asarray(jac, dtype=float)
    sv = np.linalg.svd(jac, compute_uv=False) if jac.size else np.zeros(0)
    rank = int(np.sum(sv > 0.01 * sv.max())) if sv.size and sv.max() > 0 else 0
    rows = [f"{t.name} ({'frequency' if k == 0 else 'shortfall'})" for t in targets for k in range(2)]
    per = {}
    top = float(np.abs(jac).max()) if jac.size else 0.0
    for j, n in enumerate(names):
        col = jac[:, j]
        i = int(np.argmax(np.abs(col)))
        per[n] = {"norm": float(np.linalg.norm(col)), "moves_most": rows[i],
                  "free": bool(np.linalg.norm(col) < 0.05 * top)}
    return {"singular_values": [float(v) for v in sv], "rank": rank, "parameters": per}


def coupled_source(study, wheelsets: str, settle_from=None, settle_to=None):
    """The linearised steady-curving system of ``study`` with ``wheelsets`` rigid or flexible, as a callable
    from track parameters to mode rows (the tracks' matrices varied, the car's linearisation kept)."""
    from models.linearise import TrackVariation
    from models.track_model import COORDINATES

    from corrsim.analysis.modes import mode_rows, steady_linearisation
    from corrsim.study.study import build_study

    variant = build_study(replace(study.config, study=replace(study.config.study,
                                                              flexible=wheelsets == "flexible")))
    if variant.track_parameters is None:
        raise ConfigError("coupled targets need the moving track (track_model.moving = true)")
    lin = steady_linearisation(variant, settle_from=settle_from, settle_to=settle_to)
    mbs = lin["system"].mbs
    tracks = [mbs.GetNodeODE2Index(t.node) + np.arange(len(COORDINATES)) for t in lin["system"].element.tracks]
    variation = TrackVariation(lin["modes"], tracks, variant.track_parameters)

    def rows(params):
        return mode_rows(variant, lin, variation.modes(params), max_frequency=600.0)

    return rows, lin


def _finite(obj):
    """``obj`` with non-finite floats as None (JSON has no NaN: a target with no mode near it)."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def targets_report(targets_path, study, out=None, settle_from=None, settle_to=None, starts: int = 6) -> dict:
    """Fit ``study``'s moving track to the targets of ``targets_path`` (:func:`read_targets`), starting from its
    parameters; the report lists each target before and after, the fitted parameters and the sensitivity. With
    ``out`` also a ``[track_model]`` TOML file of the fitted parameters."""
    from corrsim.study.toml_io import track_model_toml
    from corrsim.store import writable_file
    from corrsim.store import atomic_write_text

    spec = read_targets(targets_path)
    start = study.track_parameters
    if start is None:
        raise ConfigError("track_model.moving is false: rigid rails have nothing to calibrate")
    kinds = sorted({t.wheelsets for t in spec.targets if t.kind == "coupled_mode"})
    sources, where = {}, {}
    for k in kinds:
        sources[k], lin = coupled_source(study, k, settle_from, settle_to)
        where[k] = {"position": lin["position"], "measured_speed": lin["measured_speed"]}
    result = fit(Evaluator(spec.targets, sources), start, spec.parameters, starts=starts,
                 seed=study.config.study.seed)
    check_fitted_ranges(result["parameters"], spec.parameters)

    def table(results):
        return [{"name": t.name, "kind": t.kind, "target": t.frequency, "tolerance": t.tolerance,
                 "source": t.source, "used": t.use, **{k: v for k, v in r.items() if k != "residuals"},
                 "residuals": [float(v) for v in r["residuals"]]} for t, r in zip(spec.targets, results)]

    fitted = result["parameters"]
    report = {"targets_file": str(targets_path), "parameters": fitted.to_dict(),
              "fitted": {n: {"start": getattr(start, n), "fitted": getattr(fitted, n)} for n in spec.parameters},
              "before": table(result["before"]), "after": table(result["after"]),
              "holds": [r["holds"] for r in result["after"]], "sensitivity": result["sensitivity"],
              "evaluations": result["evaluations"], "costs": result["costs"], "linearised_at": where,
              "status": result["status"]}
    report = _finite(report)
    if out is not None:
        comment = (f"moving-track parameters fitted by corrsim track calibrate --targets {Path(targets_path).name}\n"
                   + "\n".join(f"{t.name}: {r['frequency']:.1f} Hz (target {t.frequency:g} Hz), "
                               f"{'holds' if r['holds'] else 'does not hold'}"
                               for t, r in zip(spec.targets, result["after"])))
        atomic_write_text(writable_file(out), track_model_toml(fitted.to_dict(), comment))
        report["written"] = str(out)
    return report
