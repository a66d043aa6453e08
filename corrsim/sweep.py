"""``corrsim sweep``: independent ``corrsim iterate`` runs over parameter lists, in parallel.

Every combination of the given lists (e.g. friction 0.2, 0.3, 0.4, 0.6) becomes one run directory
``OUT/friction=0.3[,speed=30]`` holding a complete ``corrsim iterate`` run (so each one resumes on its own and
``corrsim report`` works on it). Runs go to a local process pool (``workers``) or to a Dask distributed
cluster (``scheduler``: a scheduler address, or ``"local"`` for a ``dask.distributed.LocalCluster`` on this
machine). Only plain data crosses process boundaries: the configuration as a dict and the directory path;
each worker builds its own Exudyn model (solved systems do not pickle). Inside a sweep every run re-evaluates
its contacts in one process, the parallelism being the sweep's.
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

from .config import Config, load_config
from .errors import ConfigError
from .store import atomic_write_json
from .study import build_study

SWEEPABLE = ("friction", "speed", "passes", "passes_per_iteration", "seed")


def _run_one(job: dict) -> dict:
    """Worker entry point: one iterate run from a config dict and a directory."""
    from .config import load_config
    from .iterate import run_iterate
    from .study import build_study

    try:
        study = build_study(load_config(None, job["config"]))
        summary = run_iterate(study, job["out"], job["command"])
        return {"out": job["out"], "values": job["values"], "ok": True, "summary": summary}
    except Exception as exc:       # one failed run must not lose the others' results
        return {"out": job["out"], "values": job["values"], "ok": False,
                "error": (str(exc).splitlines() or [repr(exc)])[0]}


def plan(base: Config, values: dict, out) -> list:
    """The jobs of a sweep: one per combination of ``values`` ({"friction": [0.2, 0.6], ...})."""
    unknown = [k for k in values if k not in SWEEPABLE]
    if unknown:
        raise ConfigError(f"cannot sweep {', '.join(unknown)} (sweepable: {', '.join(SWEEPABLE)})")
    names = [k for k in SWEEPABLE if values.get(k)]
    if not names:
        raise ConfigError("give at least one parameter list to sweep, e.g. --friction 0.2,0.3,0.4,0.6")
    jobs = []
    for combo in itertools.product(*(values[k] for k in names)):
        study = {k: v for k, v in zip(names, combo)}
        config = replace(base, study=replace(base.study, **study), contact=replace(base.contact, workers=1))
        data = config.to_dict()
        build_study(load_config(None, data))          # validate every combination before any run starts
        label = ",".join(f"{k}={v!r}" for k, v in study.items())
        cmd = "corrsim sweep (" + label + ")"
        jobs.append({"config": data, "out": str(Path(out) / label), "values": study, "command": cmd})
    outs = [j["out"] for j in jobs]
    if len(set(outs)) < len(outs):
        twice = sorted({o for o in outs if outs.count(o) > 1})[0]
        raise ConfigError(f"the sweep lists one run twice ({Path(twice).name}): give each value once")
    return jobs


def run_sweep(base, values: dict, out, workers: int = 2, scheduler: str | None = None) -> dict:
    """Run the sweep over ``values`` around ``base`` (a :class:`corrsim.study.Study` or its Config)."""
    base = getattr(base, "config", base)
    out = Path(out)
    jobs = plan(base, values, out)
    out.mkdir(parents=True, exist_ok=True)
    from .pool import map_jobs

    results = map_jobs(_run_one, jobs, workers, scheduler)
    table = []
    for r in results:
        row = {"out": r["out"], **r["values"], "ok": r["ok"]}
        if r["ok"]:
            s = r["summary"]
            row.update({k: s.get(k) for k in ("passes", "dominant_wavelength", "leading_trailing_wear_ratio",
                                              "max_wear_depth")})
            row["wear_volume"] = s.get("wear_volume")
        else:
            row["error"] = r["error"]
        table.append(row)
    summary = {"runs": table, "executor": scheduler or f"process pool ({workers})"}
    atomic_write_json(out / "sweep.json", summary)
    failed = [r for r in table if not r["ok"]]
    if failed:
        raise ConfigError(f"{len(failed)} of {len(table)} sweep runs failed, first: {failed[0]['out']}: "
                          f"{failed[0]['error']} (the others are in {out / 'sweep.json'})")
    return summary


def parse_list(text: str | None, kind=float, name: str = "") -> list | None:
    if text is None:
        return None
    try:
        values = [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"--{name} must be a comma-separated list of numbers, got {text!r}") from None
    if not values:
        raise ConfigError(f"--{name} is empty")
    seen = set()
    for v in values:
        if v in seen:
            raise ConfigError(f"--{name} lists {v!r} twice ({text}): each value would be the same run")
        seen.add(v)
    return values


__all__ = ["plan", "run_sweep", "parse_list"]
