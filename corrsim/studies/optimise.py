"""``corrsim optimise``: the study's config values that minimise corrugation growth (or maximise the passages to a
grinding limit), by an existing optimiser over short runs.

Each evaluation is a normal ``corrsim iterate`` run directory ``OUT/evaluations/<key>`` of the study with the
varied values set (a few iterations: a cheap objective), so it can be opened with ``corrsim report`` and a
killed optimisation resumes: an evaluation whose run is complete is read back, not run again. The search is
deterministic: a Latin-hypercube design (``scipy.stats.qmc``, seeded) of up to 2 d + 1 points, evaluated in
parallel on the process pool, then Nelder-Mead (``scipy.optimize.minimize``, bounded) for the rest of the
budget, from the best design point or, with several workers, one search chain per worker from the best few,
the chains in parallel (the budget split between them in advance). Objectives (smaller is better):

* ``growth``: the largest growth of a 1/3-octave roughness level over the run (dB), per 1000 passages;
* ``passages-to-limit``: minus the passages until ``limit`` (``corrsim plan``'s criterion) is met, extrapolated
  from the run (a limit not reached within ``horizon`` times the run counts as that horizon).
"""

from __future__ import annotations

import hashlib
import json
import math
import threading
import time
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from corrsim.study.config import load_config
from corrsim.study.schema import Config
from corrsim.errors import ConfigError
from corrsim.store import atomic_write_json

OBJECTIVES = ("growth", "passages-to-limit")


def parse_vary(texts, base: Config) -> list:
    """``section.key=LOW:HIGH`` items as (section, key, low, high), checked against the config's numeric keys."""
    out = []
    for text in texts:
        try:
            name, span = text.split("=", 1)
            section, key = name.strip().split(".", 1)
            low, high = (float(v) for v in span.split(":"))
        except ValueError:
            raise ConfigError(f"--vary must be SECTION.KEY=LOW:HIGH, got {text!r}") from None
        values = getattr(base, section, None)
        if section in ("vehicle", "traffic") or values is None or key not in {f.name for f in fields(values)}:
            raise ConfigError(f"--vary {text}: the config has no key {section}.{key}")
        current = getattr(values, key)
        if isinstance(current, bool) or not isinstance(current, (int, float)):
            raise ConfigError(f"--vary {text}: {section}.{key} is not a number")
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise ConfigError(f"--vary {text}: needs finite LOW < HIGH")
        out.append((section, key, low, high))
    if not out:
        raise ConfigError("give at least one --vary SECTION.KEY=LOW:HIGH")
    if len({(s, k) for s, k, _, _ in out}) < len(out):
        raise ConfigError("--vary lists a key twice")
    return out


def variant(base: Config, vary: list, x) -> Config:
    """The config with the varied values ``x`` (integers rounded for integer keys), validated."""
    from corrsim.study.config import validate
    from corrsim.study.schema import default_run_in_start

    sections = {}
    for (section, key, _, _), value in zip(vary, x):
        kind = type(getattr(getattr(base, section), key))
        sections.setdefault(section, {})[key] = int(round(value)) if kind is int else float(value)
    config = replace(base, **{s: replace(getattr(base, s), **v) for s, v in sections.items()})
    if "run_in_start" not in sections.get("section", {}) \
            and base.section.run_in_start == default_run_in_start(base.track, base.section):
        # the base's run-in start is the default one: so is the variant's (a varied section or tangent moves it)
        config = replace(config, section=replace(config.section,
                                                 run_in_start=default_run_in_start(config.track, config.section)))
    validate(config)
    return config


def _key(values: dict) -> str:
    text = json.dumps(values, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _evaluate(job: dict) -> dict:
    """Worker: one evaluation (a run directory), its objective."""
    from corrsim.run.iterate import run_iterate
    from corrsim.study.study import build_study

    t0 = time.perf_counter()
    try:
        summary = run_iterate(build_study(load_config(None, job["config"])), job["out"], "corrsim optimise")
        value = objective_of(Path(job["out"]), summary, job["objective"], job.get("limit"))
        return {**job, "ok": True, "objective_value": value, "seconds": time.perf_counter() - t0}
    except Exception as exc:          # one failed evaluation is a bad point, not the end of the search
        return {**job, "ok": False, "error": (str(exc).splitlines() or [repr(exc)])[0],
                "seconds": time.perf_counter() - t0}


def objective_of(run: Path, summary: dict, objective: str, limit: str | None = None, horizon: float = 10.0) -> float:
    """The objective of a finished run (smaller is better)."""
    if objective == "growth":
        growth = (summary.get("growth_per_iteration_db") or [float("nan")])[-1]
        return float(growth / summary["passes"] * 1000.0)
    from corrsim.analysis.plan import Criterion, plan_run

    criterion = Criterion.parse(limit, (0.02, 0.64))
    found = plan_run(run, criterion, fit_last=2, horizon=horizon)
    # not reached within the horizon: as good as the horizon
    return -(found.passages if found.reached else horizon * summary["passes"])


def optimise(base: Config, vary: list, objective: str, budget: int, out, limit: str | None = None,
             workers: int = 2, seed: int = 0, scheduler: str | None = None) -> dict:
    """Run (or resume) the optimisation; returns and writes ``OUT/optimise.json``. The evaluations of one
    batch (the design) run on a process pool of ``workers`` or on a Dask cluster (``scheduler``)."""
    from scipy.optimize import minimize
    from scipy.stats import qmc

    if objective not in OBJECTIVES:
        raise ConfigError(f"--objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")
    if objective == "passages-to-limit":
        from corrsim.analysis.plan import Criterion

        if limit is None:
            raise ConfigError("--objective passages-to-limit needs --limit (as corrsim plan)")
        Criterion.parse(limit, (0.02, 0.64))
    if not 1 <= budget <= 1000:
        raise ConfigError(f"--budget must lie between 1 and 1000, got {budget}")
    out = Path(out)
    try:
        (out / "evaluations").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create {out}: {exc.strerror or exc}") from None
    lows = np.array([v[2] for v in vary])
    highs = np.array([v[3] for v in vary])
    variant(base, vary, lows), variant(base, vary, highs)          # both corners valid before any run
    cache_file = out / "optimise.json"
    done = {}
    if cache_file.exists():
        from corrsim.record.rundir import read_checked_json

        previous = read_checked_json(cache_file, ("evaluations",), dict, "", str(cache_file))
        try:
            done = {e["key"]: e for e in previous["evaluations"] if e.get("ok")}
            if not all(isinstance(k, str) for k in done):
                raise TypeError("a key is not a string")
        except (AttributeError, KeyError, TypeError):
            raise ConfigError(f"{cache_file} is damaged; remove it to start the optimisation again") from None
    order = []

    def jobs_for(points):
        jobs = []
        for x in points:
            x = np.clip(np.asarray(x, dtype=float), lows, highs)
            config = variant(base, vary, x)
            values = {f"{s}.{k}": getattr(getattr(config, s), k) for s, k, _, _ in vary}
            key = _key(values)
            jobs.append({"key": key, "values": values, "config": replace(config, contact=replace(
                config.contact, workers=1)).to_dict(), "out": str(out / "evaluations" / key),
                "objective": objective, "limit": limit})
        return jobs

    lock = threading.Lock()
    pool = [None]
    running = {}                              # key -> Future of an evaluation under way (search chains)

    def run(jobs):
        with lock:
            todo = [j for j in jobs if j["key"] not in done]
        unique = list({j["key"]: j for j in todo}.values())
        if unique:
            if pool[0] is not None:          # a search chain's point, on the shared pool
                futures = []
                with lock:                   # a point another chain is evaluating is waited for, not run twice
                    for j in unique:
                        if j["key"] not in done and j["key"] not in running:
                            running[j["key"]] = pool[0].submit(_evaluate, j)
                        futures.append(running.get(j["key"]))
                results = [f.result() for f in futures if f is not None]
            else:
                from corrsim.pool import map_jobs

                results = map_jobs(_evaluate, unique, workers, scheduler)
            with lock:
                for r in results:
                    done[r["key"]] = r
                    running.pop(r["key"], None)
                _save()
        values = []
        with lock:
            for j in jobs:
                r = done[j["key"]]
                if j["key"] not in order:
                    order.append(j["key"])
                values.append(r["objective_value"] if r.get("ok") else math.inf)
        return values

    def _save():
        evals = [{k: v for k, v in e.items() if k != "config"} for e in done.values()]
        best = min((e for e in evals if e.get("ok")), key=lambda e: e["objective_value"], default=None)
        atomic_write_json(cache_file, {"objective": objective, "limit": limit, "budget": budget,
                                       "vary": [{"key": f"{s}.{k}", "low": lo, "high": hi} for s, k, lo, hi in vary],
                                       "evaluations": evals, "best": best})

    d = len(vary)
    n0 = min(budget, 2 * d + 1)
    design = qmc.LatinHypercube(d, seed=seed).random(n0)
    points = lows + design * (highs - lows)
    first = run(jobs_for(points))
    remaining = budget - n0
    if remaining > 0:
        # Nelder-Mead from the best design points, one search chain per worker, the chains in parallel (each
        # is sequential); the budget is split between them in advance, so every chain repeats exactly
        chains = max(1, min(workers, remaining, n0))
        starts = [points[i] for i in np.argsort(first, kind="stable")[:chains]]
        shares = [remaining // chains + (1 if c < remaining % chains else 0) for c in range(chains)]

        design_keys = {j["key"] for j in jobs_for(points)}

        def search(start, share):
            counter = {"n": 0}
            seen = set(design_keys)          # the chain's own record: its budget does not depend on the others

            def f(x):
                job = jobs_for([x])
                known = job[0]["key"] in seen
                seen.add(job[0]["key"])
                if not known:                # a design point (the start) or one seen before costs no budget
                    if counter["n"] >= share:
                        return math.inf      # the chain's budget is spent
                    counter["n"] += 1
                return run(job)[0]

            # Nelder-Mead's own count includes points already known; the budget is kept by the counter above
            minimize(f, start, method="Nelder-Mead", bounds=list(zip(lows, highs)),
                     options={"maxfev": share + 2 * (d + 1), "xatol": 1e-3 * float(np.max(highs - lows)),
                              "fatol": 1e-9})

        if chains == 1:
            search(starts[0], shares[0])
        else:
            from concurrent.futures import ThreadPoolExecutor

            from corrsim.pool import executor

            pool[0] = executor(chains, scheduler)
            try:
                with ThreadPoolExecutor(chains) as threads:
                    for future in [threads.submit(search, x, n) for x, n in zip(starts, shares)]:
                        future.result()
            finally:
                pool[0].shutdown()
                pool[0] = None
    _save()
    result = json.loads(cache_file.read_text())
    if result["best"] is None:
        raise ConfigError(f"no evaluation succeeded; the first error: "
                          f"{next(iter(done.values())).get('error', '?')} (runs in {out / 'evaluations'})")
    result["evaluations_this_call"] = len(order)
    return result


__all__ = ["optimise", "parse_vary", "variant", "objective_of", "OBJECTIVES"]
