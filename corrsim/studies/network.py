"""``corrsim network CURVES.csv``: every curve of a line as one study, screened in parallel and ranked by
corrugation growth and days to grinding.

Each row of the CSV is one curve (:data:`REQUIRED` and :data:`OPTIONAL` columns; an empty cell takes the base
config's value). Each curve is an ordinary, resumable ``corrsim iterate`` run directory ``OUT/curves/<name>/``
(its progress lines in ``OUT/logs/<name>.log``);
the table ``network.csv`` / ``network.json`` and the figure ``network.png`` are written from those directories
(read as data: no model code of theirs runs) after every curve that ends, so a killed network keeps the rows it
finished.

By default a curve is *screened*: :data:`SCREENING_PASSES` passages in iterations of the base config's
``passes_per_iteration`` (four of 2000 in the reference study), with velocity Verlet instead of RK44
(:class:`corrsim.study.schema.DynamicsConfig`) and the steady-curving start wherever its section lies in the
circle. docs/network.md compares the screening with the full 40,000-passage study on three curves. ``passes``
gives a study of that many passages with the base config's own integrator instead.

A row with bad input (a radius of 5 m, an unknown rail) or a study that fails (a derailment) is recorded with its
``error:`` line; the other rows run. Only plain data crosses process boundaries (each curve's config as a dict
and its directory), so the rows run on a process pool (one curve per worker) or on a Dask cluster (one task per
curve and per traffic class of a curve's mix, the run directories on a shared file system), as ``corrsim sweep``
runs; a worker that dies is retried once, and its curve resumes from its run directory.
"""

from __future__ import annotations

import copy
import csv
import json
import math
import shutil
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

from corrsim.errors import ConfigError
from corrsim.store import atomic_write_json, atomic_write_text

# the columns every CURVES.csv has (a cell may be empty: the base config's value), and those it may have
REQUIRED = ("name", "radius", "direction", "cant", "transition_length", "speed", "friction")
OPTIONAL = ("rail", "inclination", "wheel", "model", "passages_per_day", "config")
# each column's place in the study config (rail: both rails; passages_per_day and config are the network's)
_TARGETS = {"radius": ("track", "radius"), "direction": ("track", "direction"), "cant": ("track", "cant"),
            "transition_length": ("track", "transition_length"), "speed": ("study", "speed"),
            "friction": ("study", "friction"), "inclination": ("track", "inclination"),
            "wheel": ("profiles", "wheel"), "model": ("study", "model")}
_NUMBERS = ("radius", "cant", "transition_length", "speed", "friction", "inclination", "passages_per_day")
_FILES = ("rail", "wheel", "model", "config")        # may name files, relative to the CSV's folder

# the screening study: four iterations of the reference study's 2000 passages (its growth rates settle in
# them: docs/network.md), with velocity Verlet (worn volumes and the bands from 4 cm up as RK44's, the dynamics
# twice as fast)
SCREENING_PASSES = 8000
SCREENING_INTEGRATOR = "verlet"
MAX_CURVES = 10000

STATUS_COMPLETE, STATUS_BAD_INPUT, STATUS_FAILED = "complete", "bad input", "failed"


@dataclass(frozen=True)
class Curve:
    """One row of CURVES.csv: its ``name``, its cells by column (text; "" for the base config's value) and
    its line in the file."""

    name: str
    cells: dict
    line: int


def read_curves(path) -> list:
    """The curves of a CURVES.csv, checked as a file: a readable regular file of at most 4 MiB, a header with
    every :data:`REQUIRED` column and no unknown one, and a unique name per row that can be a folder's name. A
    value's own problems (a radius of 5 m) belong to its row (:func:`curve_config`)."""
    from contact.files import read_input_text

    from corrsim.study.traffic import directory_name_problem

    path = Path(path)
    text = read_input_text(path, "curves file", "config", ConfigError).removeprefix("\ufeff")   # a spreadsheet's BOM
    try:
        rows = list(csv.reader(text.splitlines()))
    except csv.Error as exc:
        raise ConfigError(f"{path}: not a CSV file ({exc})") from None
    rows = [(k + 1, r) for k, r in enumerate(rows) if any(c.strip() for c in r)]
    if not rows:
        raise ConfigError(f"{path}: empty (it needs a header: {', '.join(REQUIRED)})")
    header = [c.strip().lower() for c in rows[0][1]]
    missing = [c for c in REQUIRED if c not in header]
    unknown = [c for c in header if c not in REQUIRED + OPTIONAL]
    if missing or unknown or len(set(header)) < len(header):
        what = (f"lacks the column(s) {', '.join(missing)}" if missing else
                f"has unknown column(s) {', '.join(unknown)}" if unknown else "names a column twice")
        raise ConfigError(f"{path}: its header {what} (columns: {', '.join(REQUIRED)}; optional: "
                          f"{', '.join(OPTIONAL)})")
    curves, seen = [], {}
    for line, cells in rows[1:]:
        if len(cells) != len(header):
            raise ConfigError(f"{path}:{line}: {len(cells)} cells, the header has {len(header)}")
        values = {c: v.strip() for c, v in zip(header, cells)}
        name = values.pop("name")
        problem = directory_name_problem(name) if name else "is empty"
        if problem:
            raise ConfigError(f"{path}:{line}: the curve's name {problem}")
        if name in seen:
            raise ConfigError(f"{path}:{line}: the curve {name!r} is named twice (also on line {seen[name]})")
        seen[name] = line
        curves.append(Curve(name, values, line))
    if not curves:
        raise ConfigError(f"{path}: no curves (a header and no rows)")
    if len(curves) > MAX_CURVES:
        raise ConfigError(f"{path}: {len(curves)} curves, more than {MAX_CURVES}: split the line")
    return curves


def _number(curve: Curve, column: str) -> float | None:
    from corrsim.study.values import finite_number

    text = curve.cells.get(column, "")
    if text == "":
        return None
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{column} must be a number, got {text!r}") from None
    return finite_number(value, column) + 0.0


def _file_cell(text: str, folder: Path) -> str:
    """A cell that may name a file: a built-in name as it is, a path relative to the CSV's folder made absolute."""
    if not text:
        return text
    candidate = Path(text)
    if candidate.is_absolute():
        return text
    return str(folder / candidate) if (folder / candidate).exists() else text


def _merge(data: dict, overlay: dict) -> None:
    for section, values in overlay.items():
        if isinstance(values, dict) and isinstance(data.get(section), dict):
            data[section].update(values)
        else:
            data[section] = copy.deepcopy(values)


def curve_config(base, curve: Curve, folder: Path, passes: int | None) -> tuple:
    """One curve's study: (its config as a dict, the resolved :class:`corrsim.study.schema.Config`, its passages
    per day or None). The base config ``base`` <- the row's ``config`` overlay (a TOML file, its paths relative to
    itself) <- the row's cells. The section keeps the base's distance into the circle (and the run-in its distance
    before the section), so a longer transition does not put the section into it. A study of one process (the
    parallelism is the network's). Raises :class:`ConfigError` with the row's problem."""
    from corrsim.study.config import load_config, read_config_table
    from corrsim.study.schema import default_run_in_start
    from corrsim.study.study import build_study

    data = replace(base, contact=replace(base.contact, workers=1)).to_dict()
    run_in_derived = base.section.run_in_start == default_run_in_start(base.track, base.section)
    overlay_file = _file_cell(curve.cells.get("config", ""), folder)
    if overlay_file:
        _merge(data, read_config_table(overlay_file))
    cells = {}
    for column, (section, key) in _TARGETS.items():
        value = _number(curve, column) if column in _NUMBERS else curve.cells.get(column, "")
        if value is None or value == "":
            continue
        cells[(section, key)] = _file_cell(value, folder) if column in _FILES else value
    rail = _file_cell(curve.cells.get("rail", ""), folder)
    for (section, key), value in cells.items():
        data[section][key] = value
    if rail:
        data["profiles"]["rail_left"] = data["profiles"]["rail_right"] = rail
        data["track_model"].pop("rail_section", None)      # the section of the row's rail, not the base's
        from models.track_model import RAIL_SECTION_FIELDS

        for name in RAIL_SECTION_FIELDS:
            data["track_model"].pop(name, None)
    if ("profiles", "wheel") in cells:
        data["profiles"]["wheels"] = []
    # the section as far into the circle as the base's, the run-in as far before it
    into_circle = base.section.start - base.track.tangent_length - base.track.transition_length
    start = data["track"]["tangent_length"] + data["track"]["transition_length"] + into_circle
    shift = start - base.section.start
    data["section"]["start"] = start
    if run_in_derived:
        data["section"].pop("run_in_start", None)
    else:
        data["section"]["run_in_start"] = base.section.run_in_start + shift
    if passes is None:
        data["study"]["passes"] = SCREENING_PASSES
        data["dynamics"]["integrator"] = SCREENING_INTEGRATOR
        data["dynamics"]["time_step"] = 0.0                 # Verlet's own stable step at the curve's speed
    else:
        data["study"]["passes"] = int(passes)
    config = load_config(None, data)
    build_study(config)                                  # every check of the study, before any run starts
    per_day = _number(curve, "passages_per_day")
    if per_day is not None and not per_day > 0:
        raise ConfigError(f"passages_per_day must be positive, got {per_day:g}")
    return config.to_dict(), config, per_day


def run_curve(job: dict) -> dict:
    """Worker entry point: one curve's ``corrsim iterate`` run (or its resumption) from a config dict; its log
    (the iterations' lines) goes to ``job["log"]``. Returns {"name", "ok", "error", "kind"} (plain data)."""
    import contextlib

    from contact.errors import ConvergenceError, InputError
    from models.errors import DynamicsError

    from corrsim.run.iterate import run_iterate
    from corrsim.study.config import load_config
    from corrsim.study.study import build_study

    try:
        Path(job["log"]).parent.mkdir(parents=True, exist_ok=True)
        study = build_study(load_config(None, job["config"]))
        # on a Dask cluster a traffic mix's classes are tasks of their own; a study of one vehicle stays in its task
        scheduler = job.get("scheduler") if study.traffic else None
        with open(job["log"], "a") as log, contextlib.redirect_stderr(log):
            run_iterate(study, job["out"], job["command"], scheduler)
        return {"name": job["name"], "ok": True}
    except (ConfigError, InputError) as exc:
        return {"name": job["name"], "ok": False, "kind": STATUS_BAD_INPUT, "error": _line(exc)}
    except (DynamicsError, ConvergenceError) as exc:
        return {"name": job["name"], "ok": False, "kind": STATUS_FAILED, "error": _line(exc)}
    except Exception as exc:           # one failed curve must not lose the others
        return {"name": job["name"], "ok": False, "kind": STATUS_FAILED,
                "error": _line(exc) or type(exc).__name__}


def _line(exc) -> str:
    return " ".join((str(exc).splitlines() or [""])[0].split())


def curve_results(run_dir, criterion=None, passages_per_day: float | None = None, fit_last: int = 5) -> dict:
    """What the table shows of a complete curve's run directory (read as data): the leading studied wheelset's
    fastest-growing band in the last iteration (the band where 20 log10|1 - N H| is largest, as ``corrsim report``
    finds it) and its growth per 1000 passages (dB), the dominant wavelength (m), each studied wheelset's worn
    volume per passage (m^3) and the leading/trailing ratio, and with ``criterion`` the passages (and days) to
    the grinding limit with ``corrsim plan``'s range and method."""
    import numpy as np

    from corrsim.analysis.plan import plan_run
    from corrsim.analysis.spectra import fastest_growth
    from corrsim.analysis.transfer import tf_entry, transfer_functions
    from corrsim.record.rundir import RunDirectory

    run = RunDirectory(run_dir)
    study = run.study()
    config = study.config
    summary = run.read_json("summary.json")
    last = run.completed_iterations()
    leading = min(config.contact.wheelsets)
    tfs = transfer_functions(config, run.path, study.studied_side, iteration=last)
    out = {"iterations": last, "passes": config.study.passes,
           "dominant_wavelength": summary.get("dominant_wavelength"),
           "leading_trailing_wear_ratio": summary.get("leading_trailing_wear_ratio")}
    tf = tfs.get(str(leading))
    if tf is not None:
        growth, wavelength = fastest_growth(tf_entry(tf.wavelength, tf.h), config.study.passes_per_iteration, 0.0,
                                            np.inf)
        out.update(fastest_band_wavelength=wavelength,
                   growth_db_per_1000=growth * 1000.0 / config.study.passes_per_iteration)
    volumes = summary.get("wear_volume") or {}
    wheelsets = sorted(int(w) for w in volumes)
    if wheelsets:
        out["leading_wear_volume"] = volumes[str(wheelsets[0])] / config.study.passes
        out["trailing_wear_volume"] = volumes[str(wheelsets[-1])] / config.study.passes
    if criterion is not None:
        plan = plan_run(run.path, criterion, min(fit_last, max(last, 2)), passages_per_day)
        out.update(passages_to_limit=plan.passages, days_to_limit=plan.days, limit_method=plan.method,
                   limit_reached=plan.reached, limit_wavelength=plan.wavelength,
                   passages_low=None if plan.passages_range is None else plan.passages_range[0],
                   passages_high=None if plan.passages_range is None else plan.passages_range[1],
                   horizon_passages=plan.horizon_passages)
    return out


def _changed(out: Path, config) -> list:
    """The config values (SECTION.KEY) in which a curve's existing run directory differs from ``config``."""
    from corrsim.record.rundir import RunDirectory, results_relevant

    mine, theirs = results_relevant(config), results_relevant(RunDirectory(out).load_config())
    diff = [f"{s}.{k}" for s, vals in mine.items() if isinstance(vals, dict) for k, v in vals.items()
            if theirs.get(s, {}).get(k) != v]
    diff += [s for s in mine if not isinstance(mine[s], dict) and mine[s] != theirs.get(s)]
    return sorted(set(diff))


def _complete(out: Path) -> bool:
    try:
        return bool(json.loads((out / "summary.json").read_text()).get("complete"))
    except (OSError, ValueError, AttributeError):
        return False


def _set_aside(out: Path, root: Path) -> Path:
    """Move a curve's run directory whose values changed to ``root/replaced/<name>-<k>`` (nothing computed is
    lost)."""
    target_root = root / "replaced"
    target_root.mkdir(parents=True, exist_ok=True)
    k = 1
    while (target_root / f"{out.name}-{k}").exists():
        k += 1
    target = target_root / f"{out.name}-{k}"
    shutil.move(str(out), str(target))
    return target


def _run_jobs(jobs: list, workers: int, scheduler: str | None, on_done) -> None:
    """Each job through :func:`run_curve` here, on a process pool of ``workers`` or on a Dask cluster; calls
    ``on_done(result)`` as each ends. A job whose worker died is run once more (on a fresh pool: the curve
    resumes from its run directory)."""
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    from corrsim.pool import DaskExecutor, process_pool

    if not jobs:
        return
    if scheduler:
        with DaskExecutor(scheduler, workers) as pool:
            print(f"Dask scheduler {pool.client.scheduler.address}, " +
                  (f"dashboard {pool.dashboard}" if pool.dashboard else "no dashboard (it needs bokeh)"),
                  file=sys.stderr, flush=True)
            futures = [pool.submit(run_curve, dict(job, scheduler=scheduler), retries=1) for job in jobs]
            from dask.distributed import as_completed as dask_completed

            for future in dask_completed(futures):
                on_done(future.result())
        return
    if workers <= 1 or len(jobs) == 1:
        for job in jobs:
            on_done(run_curve(job))
        return
    pending = list(jobs)
    for attempt in range(2):
        died = []
        with process_pool(min(workers, len(pending))) as pool:
            futures = {pool.submit(run_curve, job): job for job in pending}
            for future in as_completed(futures):
                try:
                    on_done(future.result())
                except BrokenProcessPool:
                    died.append(futures[future])
        if not died:
            return
        pending = died
        print(f"{len(died)} curve(s) lost their worker; running them once more", file=sys.stderr, flush=True)
    for job in pending:
        on_done({"name": job["name"], "ok": False, "kind": STATUS_FAILED,
                 "error": "its worker process died twice (out of memory, or killed)"})


def run_network(curves_file, out, base=None, passes: int | None = None, criterion=None,
                passages_per_day: float | None = None, workers: int = 2, scheduler: str | None = None,
                rerun_changed: bool = False, fit_last: int = 5) -> dict:
    """Run (or complete) every curve of ``curves_file`` in ``out/curves/<name>/`` and write the table and the
    figure; returns {"curves": [row, ...], "failed": n, ...}. ``base``: the base study config
    (:class:`corrsim.study.schema.Config`; the reference study if None); ``passes``: a study of that many
    passages instead of the screening; ``criterion``: the grinding limit (:class:`corrsim.analysis.plan.Criterion`)
    for the passages and days to it; ``passages_per_day``: for days, unless a row gives its own."""
    from corrsim.record.rundir import RunDirectory
    from corrsim.study.config import load_config

    if passes is not None and passes <= 0:
        raise ConfigError(f"--passes must be positive, got {passes}")
    if passages_per_day is not None and not (math.isfinite(passages_per_day) and passages_per_day > 0):
        raise ConfigError(f"--passages-per-day must be positive, got {passages_per_day}")
    curves_file = Path(curves_file)
    curves = read_curves(curves_file)
    base = load_config() if base is None else base
    out = Path(out)
    folder = curves_file.resolve().parent
    with RunDirectory(out).locked():                 # one network per directory
        (out / "curves").mkdir(parents=True, exist_ok=True)
        rows, jobs = {}, []
        for curve in curves:
            row = {"name": curve.name, "line": curve.line, "run_dir": str(out / "curves" / curve.name)}
            try:
                data, config, per_day = curve_config(base, curve, folder, passes)
            except ConfigError as exc:
                rows[curve.name] = dict(row, **_inputs(curve, None), status=STATUS_BAD_INPUT, error=_line(exc))
                continue
            row.update(_inputs(curve, config), passages_per_day=per_day if per_day is not None else passages_per_day)
            target = out / "curves" / curve.name
            if (target / "config.toml").is_file():
                try:
                    changed = _changed(target, config)
                except ConfigError as exc:
                    changed = [f"its config.toml ({_line(exc)})"]
                if changed and not rerun_changed:
                    rows[curve.name] = dict(row, status=STATUS_BAD_INPUT,
                                            error=f"its values changed since {target} was made "
                                                  f"({', '.join(changed[:6])} differ): run with --rerun-changed to run "
                                                  "it again (the old run is kept in replaced/), or use another --out")
                    continue
                if changed:
                    _set_aside(target, out)
            rows[curve.name] = dict(row, status=None)
            if _complete(target):
                continue
            jobs.append({"name": curve.name, "config": data, "out": str(target),
                         "log": str(out / "logs" / f"{curve.name}.log"),
                         "command": f"corrsim network {curves_file.name} ({curve.name})"})

        def finish(name: str) -> None:
            row = rows[name]
            try:
                row.update(curve_results(row["run_dir"], criterion, row.get("passages_per_day"), fit_last),
                           status=STATUS_COMPLETE, error=None)
            except ConfigError as exc:
                row.update(status=STATUS_FAILED, error=f"its results cannot be read: {_line(exc)}")

        pending = {job["name"] for job in jobs}
        for name, row in rows.items():
            if row["status"] is None and name not in pending:
                finish(name)                         # complete before: read, not recomputed
        bar = _progress(len(curves), sum(r["status"] is not None for r in rows.values()))
        started = time.perf_counter()

        def on_done(result: dict) -> None:
            name = result["name"]
            if result["ok"]:
                finish(name)
            else:
                rows[name].update(status=result["kind"], error=result["error"])
            bar(name, rows[name]["status"])
            _write_tables(out, [rows[c.name] for c in curves], criterion)

        _run_jobs(jobs, workers, scheduler, on_done)
        table = [rows[c.name] for c in curves]
        return _write_tables(out, table, criterion, time.perf_counter() - started, scheduler or
                             f"process pool ({workers})", figure=True)


def _inputs(curve: Curve, config) -> dict:
    """A row's inputs as the study used them (the base config's value for an empty cell), or as given when the
    row could not be read."""
    if config is None:
        return {c: curve.cells.get(c, "") for c in REQUIRED[1:] + OPTIONAL}
    return {"radius": config.track.radius, "direction": config.track.direction, "cant": config.track.cant,
            "transition_length": config.track.transition_length, "speed": config.study.speed,
            "friction": config.study.friction, "rail": config.profiles.rail_left,
            "inclination": config.track.inclination, "wheel": config.profiles.wheel, "model": config.study.model,
            "config": curve.cells.get("config", ""), "passes": config.study.passes,
            "integrator": config.dynamics.integrator}


def _progress(total: int, done: int):
    """A callable(name, status) that reports each curve as it ends: a tqdm bar over the curves on a terminal,
    else one line per curve on stderr."""
    if sys.stderr.isatty():
        try:
            from tqdm import tqdm

            bar = tqdm(total=total, initial=done, unit="curve", desc="network", file=sys.stderr)

            def update(name, status):
                bar.update(1)
                bar.set_postfix_str(f"{name}: {status}")
                if bar.n >= bar.total:
                    bar.close()
            return update
        except ImportError:
            pass
    state = {"done": done}

    def line(name, status):
        state["done"] += 1
        print(f"curve {state['done']}/{total} {name}: {status}", file=sys.stderr, flush=True)
    return line


# the table's columns, in order (network.csv); network.json holds the same rows
COLUMNS = ("name", "status", "error", "radius", "direction", "cant", "transition_length", "speed", "friction",
           "rail", "inclination", "wheel", "model", "config", "passes", "integrator", "iterations",
           "fastest_band_wavelength", "growth_db_per_1000", "dominant_wavelength", "passages_to_limit",
           "passages_low", "passages_high", "days_to_limit", "passages_per_day", "limit_method", "limit_wavelength",
           "leading_wear_volume", "trailing_wear_volume", "leading_trailing_wear_ratio", "run_dir")


def rank(rows: list) -> list:
    """The complete rows ranked: by days to the limit (or passages, where no passages per day are given), the
    curves that never reach it last; without a limit by growth, fastest first."""
    done = [r for r in rows if r.get("status") == STATUS_COMPLETE]

    def key(r):
        reach = r.get("days_to_limit") if r.get("days_to_limit") is not None else r.get("passages_to_limit")
        growth = r.get("growth_db_per_1000")
        return (reach is None, reach if reach is not None else 0.0, -(growth if growth is not None else -math.inf))
    return sorted(done, key=key)


def _write_tables(out: Path, table: list, criterion, wall: float | None = None, executor: str = "",
                  figure: bool = False) -> dict:
    import io

    failed = [r for r in table if r.get("status") != STATUS_COMPLETE]
    result = {"curves": table, "ranking": [r["name"] for r in rank(table)], "failed": len(failed),
              "complete": len(table) - len(failed), "criterion": None if criterion is None else criterion.describe(),
              "executor": executor, "wall_s": wall}
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in table:
        writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in COLUMNS})
    atomic_write_text(out / "network.csv", buffer.getvalue())
    if figure:
        from corrsim.figures.canvas import write_figure
        from corrsim.figures.network import network_figure

        result["figure"] = str(write_figure(network_figure(result), out / "network.png"))
    atomic_write_json(out / "network.json", result)
    return result


def text_table(result: dict) -> str:
    """The network's result as lines for a person: the curves in ranked order (rank, name, radius, fastest band,
    its growth, dominant wavelength, passages and days to the limit), then those that did not complete with their
    error lines, and where the table is."""
    def number(v, fmt, scale=1.0):
        return "-" if v is None else format(v * scale, fmt)

    by_name = {row["name"]: row for row in result["curves"]}

    lines = [f"{'rank':>4}  {'curve':<16} {'R (m)':>7} {'fastest band (cm)':>17} {'dB/1000':>8} "
             f"{'dominant (cm)':>13} {'passages to limit':>17} {'days':>8}"]
    for k, name in enumerate(result["ranking"], 1):
        r = by_name[name]
        reach = r.get("passages_to_limit")
        reach_text = number(reach, ".3g") if r.get("limit_reached", True) else f">{r.get('horizon_passages'):.3g}"
        lines.append(f"{k:>4}  {name:<16.16} {r['radius']:>7g} "
                     f"{number(r.get('fastest_band_wavelength'), '.3g', 100.0):>17} "
                     f"{number(r.get('growth_db_per_1000'), '+.3f'):>8} "
                     f"{number(r.get('dominant_wavelength'), '.3g', 100.0):>13} "
                     f"{reach_text if result.get('criterion') else '-':>17} {number(r.get('days_to_limit'), '.4g'):>8}")
    for r in result["curves"]:
        if r.get("status") != STATUS_COMPLETE:
            lines.append(f"      {r['name']}: {r.get('status')}: error: {r.get('error')}")
    lines.append(f"{result['complete']} of {len(result['curves'])} curves complete; table: network.csv, network.json, "
                 "network.png")
    return "\n".join(lines)


__all__ = ["COLUMNS", "Curve", "REQUIRED", "OPTIONAL", "SCREENING_PASSES", "curve_config", "curve_results",
           "rank", "read_curves", "run_curve", "run_network", "text_table"]
