"""The runs of ``corrsim validate``: the transfer-function cases (flexible and rigid wheelsets at four
frictions), their configs, the worker that runs one, and the check of an existing reference run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

from corrsim.study.config import load_config
from corrsim.study.schema import Config
from corrsim.errors import ConfigError
from corrsim.store import atomic_write_json
from corrsim.studies.validate.criteria import CURVING_FRICTIONS, CURVING_RUN_IN_START, FRICTIONS, SHORT_RUN_IN_START


@dataclass(frozen=True)
class Case:
    """One transfer-function case: flexible or rigid wheelsets, a friction coefficient."""

    flexible: bool
    friction: float

    @property
    def key(self) -> str:
        return f"{'flexible' if self.flexible else 'rigid'}_mu{self.friction:g}"

    @property
    def full_length(self) -> bool:
        """Run in from the start of the track: the curving figures need the whole run-in."""
        return self.flexible and self.friction in CURVING_FRICTIONS


CASES = tuple(Case(flex, mu) for flex in (True, False) for mu in FRICTIONS)


def reference_config() -> Config:
    """The reference study (the defaults: the thesis' case)."""
    return load_config(None, {})


def case_config(base: Config, case: Case) -> Config:
    """The config of one case: the reference with the case's wheelsets and friction, one iteration, one
    process (the cases themselves run in parallel)."""
    run_in = CURVING_RUN_IN_START if case.full_length else max(base.section.run_in_start, SHORT_RUN_IN_START)
    return replace(base, study=replace(base.study, friction=case.friction, flexible=case.flexible,
                                       passes=base.study.passes_per_iteration),
                   section=replace(base.section, run_in_start=run_in, run_in="full" if case.full_length else base.section.run_in),
                   contact=replace(base.contact, workers=1))


def run_case(job: dict) -> dict:
    """Worker: one iterate run, then its coupled modes about the run-in's end (``modes.json``)."""
    from corrsim.run.iterate import run_iterate
    from corrsim.analysis.modes import coupled_report
    from corrsim.study.study import build_study

    t0 = time.perf_counter()
    out = Path(job["out"])
    try:
        study = build_study(load_config(None, job["config"]))
        summary = run_iterate(study, out, f"corrsim validate ({job['key']})")
        if job["modes"] and not (out / "modes.json").exists():
            atomic_write_json(out / "modes.json", coupled_report(study, out / "run_in"))
        return {"key": job["key"], "ok": True, "seconds": time.perf_counter() - t0,
                "summary": {k: summary.get(k) for k in ("passes", "complete", "dominant_wavelength",
                                                        "leading_trailing_wear_ratio", "wear_volume")}}
    except Exception as exc:           # one failed case must not lose the others
        return {"key": job["key"], "ok": False, "seconds": time.perf_counter() - t0,
                "error": (str(exc).splitlines() or [repr(exc)])[0]}


def check_reference_run(path, base: Config) -> Path:
    """An existing run directory of the complete reference study (same results-relevant config), or an error."""
    from corrsim.record.rundir import RunDirectory, results_relevant

    path = Path(path)
    run = RunDirectory(path)
    if not run.config_file.is_file():
        raise ConfigError(f"--reference-run {path}: not a corrsim iterate run directory (no config.toml)")
    try:
        config = run.load_config()
    except ConfigError as exc:
        raise ConfigError(f"--reference-run {path}: {exc}") from None
    mine, theirs = results_relevant(base), results_relevant(config)
    differ = sorted(f"{s}.{k}" for s in mine if isinstance(mine[s], dict)
                    for k in set(mine[s]) | set(theirs.get(s, {})) if mine[s].get(k) != theirs.get(s, {}).get(k))
    if "traffic" in theirs:
        differ.append("traffic")
    if differ:
        raise ConfigError(f"--reference-run {path} is not the reference study ({', '.join(differ[:5])} differ)")
    if run.completed_iterations() < config.iterations:
        raise ConfigError(f"--reference-run {path} is incomplete ({run.completed_iterations()} of "
                          f"{config.iterations} iterations): resume it with corrsim iterate --out {path}")
    return path
