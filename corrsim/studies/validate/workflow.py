"""``corrsim validate``: the runs on a process pool, the measures and verdicts, the figures and the report.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from corrsim.study.config import load_config
from corrsim.study.schema import Config
from corrsim.errors import ConfigError
from corrsim.analysis.modes import MIN_OWN_ENERGY, own_energy
from corrsim.store import atomic_write_json, atomic_write_text
from corrsim.studies.validate.cases import Case, case_config, CASES, check_reference_run, reference_config, run_case
from corrsim.studies.validate.criteria import CURVING_FRICTIONS, KALKER_POSITIONS, ROOT_ANGLE
from corrsim.studies.validate.markdown import report_markdown
from corrsim.studies.validate.measures import (curving_history, flange_onset, kalker_against_hertz, phase_split_of,
                                               steady_onset, steady_values, tf_peaks, transfer_function_of,
                                               translation_per_iteration)
from corrsim.studies.validate.statements import (curving_statements, kalker_statements, long_term_statements,
                                                 mode_statements)
from corrsim.studies.validate.tf_statements import tf_statements


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------------- the study
def _pool_map(function, jobs: list, workers: int) -> list:
    if workers > 1 and len(jobs) > 1:
        from corrsim.pool import process_pool

        with process_pool(min(workers, len(jobs))) as pool:
            return list(pool.map(function, jobs))
    return [function(j) for j in jobs]


def _prepare_out(out) -> Path:
    out = Path(out)
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create the validation directory {out}: {exc.strerror or exc}") from None
    return out


def run_validation(out, quick: bool = False, workers: int = 2, reference_run=None) -> dict:
    """Run (or resume) the validation study in ``out``: ``out/report.md``, the figures and ``out/summary.json``
    (statements, transfer-function peaks, modes, timings). Returns the summary. Holds ``out``'s lock."""
    from corrsim.record.rundir import RunDirectory

    started = time.perf_counter()
    base = reference_config()
    if reference_run is not None and quick:
        raise ConfigError("--reference-run is for the full validation (without --quick)")
    reference = check_reference_run(reference_run, base) if reference_run is not None else None
    if not 1 <= workers <= 64:
        raise ConfigError(f"--workers must lie between 1 and 64, got {workers}")
    out = _prepare_out(out)
    with RunDirectory(out).locked():
        return _run_validation(out, quick, workers, reference, base, started)


def _run_validation(out: Path, quick: bool, workers: int, reference, base: Config, started: float) -> dict:
    import pandas as pd

    from corrsim.study.study import build_study

    jobs = []
    if not quick and reference is None:
        reference = out / "runs" / "reference"
        jobs.append({"key": "reference", "config": replace(base, contact=replace(base.contact, workers=1)).to_dict(),
                     "out": str(reference), "modes": False})
    for case in CASES:          # the full-length ones first: they take longest
        jobs.append({"key": case.key, "config": case_config(base, case).to_dict(),
                     "out": str(out / "runs" / case.key), "modes": True})
    jobs.sort(key=lambda j: (j["key"] != "reference", not j["key"].startswith("flexible_mu0.2")
                             and not j["key"].startswith("flexible_mu0.6"), not j["key"].startswith("flexible")))
    _log(f"validate: {len(jobs)} runs on {workers} process(es) in {out / 'runs'}")
    results = _pool_map(run_case, jobs, workers)
    failed = [r for r in results if not r["ok"]]
    if failed:
        raise ConfigError(f"{len(failed)} validation run(s) failed, first {failed[0]['key']}: {failed[0]['error']} "
                          f"(finished runs are kept in {out / 'runs'}; run again to resume)")
    call_seconds = {r["key"]: r["seconds"] for r in results}
    from corrsim.record.rundir import RunDirectory, read_checked_json

    # transfer functions and their modes
    studies = {}
    modes, tfs, ratios, growth, speeds = {}, {}, {}, {}, {}
    for case in CASES:
        run = out / "runs" / case.key
        modes[case.key] = read_checked_json(run / "modes.json", ("modes",))["modes"]
        summary = read_checked_json(run / "summary.json")
        ratios[case.key] = summary.get("leading_trailing_wear_ratio")
        levels = summary.get("growth_per_iteration_db") or [float("nan")]
        growth[case.key] = levels[0]
        tfs[case.key] = {}
        speeds[case.key] = RunDirectory(run).section_speed(1)       # measured: lambda = V / f at this V
        for w, (wl, mag, phase) in transfer_function_of(run).items():
            tfs[case.key][w] = {"wavelength": wl, "magnitude": mag, "phase": phase, "speed": speeds[case.key],
                                "peaks": tf_peaks(wl, mag, speeds[case.key], modes[case.key], w, phase=phase,
                                                  passes=base.study.passes_per_iteration)}
    transfer = {}
    for key, per_ws in tfs.items():
        for w, entry in per_ws.items():
            name = f"{key}_{'leading' if w == 1 else 'trailing'}"
            main = entry["peaks"][0] if entry["peaks"] else None
            transfer[name] = {"peaks": entry["peaks"], "coupled_mode": main["coupled_mode"] if main else None}

    # curving
    histories, steady, onset, root_onset, steady_from = {}, {}, {}, {}, {}
    for mu in CURVING_FRICTIONS:
        key = Case(True, mu).key
        run = out / "runs" / key
        study = studies.setdefault(key, build_study(load_config(None, case_config(base, Case(True, mu)).to_dict())))
        history = curving_history(run)
        histories[mu] = history
        bodies = read_checked_json(run / "run_in" / "summary.json").get("bodies", {})
        steady[mu] = steady_values(history, study, bodies)
        onset[mu] = flange_onset(history, study)
        root_onset[mu] = flange_onset(history, study, angle=ROOT_ANGLE)
        steady_from[mu] = steady_onset(history, study)

    # Kalker against Hertz
    key02 = Case(True, 0.2).key
    run_in02 = pd.read_parquet(out / "runs" / key02 / "run_in" / "contacts.parquet")
    kalker = {p: kalker_against_hertz(studies[key02], run_in02, p) for p in KALKER_POSITIONS}

    # the leading wheelset's H at mu 0.6 split into the dynamics' and the contact's parts
    phase_split = {str(w): phase_split_of(out / "runs" / Case(True, 0.6).key, w) for w in (1, 2)}

    statements = (curving_statements(steady, onset, root_onset, steady_from)
                  + mode_statements(modes["rigid_mu0.6"], modes["flexible_mu0.6"]) + kalker_statements(kalker)
                  + tf_statements(tfs, ratios, growth, base.study.passes_per_iteration, modes))
    long_term = None
    if reference is not None:
        from corrsim.analysis.growth import final_summary
        from corrsim.record.results import load_results

        ref_study = RunDirectory(reference).study()
        ref_summary = final_summary(ref_study, RunDirectory(reference), load_results(RunDirectory(reference)))
        dom = ref_summary.get("dominant_wavelength") or 0.04
        shifts = translation_per_iteration(reference, ref_study, dom)
        long_term = {"run": str(reference), "summary": ref_summary, "shifts": shifts, "wavelength": dom}
        statements += long_term_statements(ref_summary, shifts, dom)

    from corrsim.figures import validation as figures

    figs = figures.draw_all(out, histories, study_of=studies[Case(True, 0.6).key], modes=modes, kalker=kalker,
                            tfs=tfs, long_term=long_term, steady=steady, phase_split=phase_split)
    summary = {"quick": quick, "statements": statements, "transfer_functions": transfer, "section_speed": speeds,
               "holds": sum(1 for s in statements if s["holds"]), "assessed": sum(1 for s in statements
                                                                                 if s["holds"] is not None),
               "curving": {str(mu): {str(k): v for k, v in s.items()} for mu, s in steady.items()},
               "flange_onset": {str(mu): v for mu, v in onset.items()},
               "gauge_corner_onset": {str(mu): v for mu, v in root_onset.items()},
               "wear_ratio": ratios, "first_iteration_growth_db": growth, "phase_split": phase_split,
               "kalker": {str(p): {k: v for k, v in r.items() if not isinstance(v, np.ndarray)}
                          for p, r in kalker.items()},
               "modes": {k: [m for m in v if 30.0 <= m["frequency"] <= 400.0 and own_energy(m, 1) >= MIN_OWN_ENERGY]
                         for k, v in modes.items() if k in ("rigid_mu0.6", "flexible_mu0.6")},
               "long_term": None if long_term is None else {
                   "run": long_term["run"], "dominant_wavelength": long_term["summary"].get("dominant_wavelength"),
                   "growth_per_iteration_db": long_term["summary"].get("growth_per_iteration_db"),
                   "leading_trailing_wear_ratio": long_term["summary"].get("leading_trailing_wear_ratio"),
                   "shift_per_iteration": long_term["shifts"]},
               "figures": figs, "call_seconds": call_seconds,
               "run_seconds": {k: sum(read_checked_json(out / "runs" / k / "summary.json").get("timings", {}).values())
                               for k in [c.key for c in CASES]},
               "wall_time_s": time.perf_counter() - started}
    atomic_write_json(out / "summary.json", summary)
    atomic_write_text(out / "report.md", report_markdown(summary))
    from corrsim.figures.page import validation_page

    validation_page(out)
    return summary
