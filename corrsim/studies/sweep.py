"""``corrsim sweep``: independent ``corrsim iterate`` runs over parameter lists, in parallel.

Every combination of the given lists (e.g. friction 0.2, 0.3, 0.4, 0.6) becomes one run directory
``OUT/friction=0.3[,speed=30]`` holding a complete ``corrsim iterate`` run (so each one resumes on its own and
``corrsim report`` works on it).

Besides the study's own values, any number, word or flag of the study configuration can be swept by its dotted
name (``--set track_model.pad_stiffness_lateral=60e6,73e6,90e6``); a value takes the type of the default it
replaces. A run-in start the base study derived from its track is derived again for each swept ``track.*`` or
``section.*`` value. A vehicle-model parameter can be swept once the base config's ``[vehicle]`` table gives it.

Runs go to a local process pool (``workers``) or to a Dask distributed cluster (``scheduler``: a scheduler
address, or ``"local"`` for a ``dask.distributed.LocalCluster`` on this machine). Only plain data crosses
process boundaries: the configuration as a dict and the directory path; each worker builds its own Exudyn model
(solved systems do not pickle). Inside a sweep every run re-evaluates its contacts in one process, the
parallelism being the sweep's.
"""

from __future__ import annotations

import copy
import itertools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from corrsim.study.config import load_config
from corrsim.study.schema import Config, default_run_in_start
from corrsim.study.traffic import directory_name_problem
from corrsim.errors import ConfigError
from corrsim.store import atomic_write_json
from corrsim.study.study import build_study

SWEEPABLE = ("friction", "speed", "passes", "passes_per_iteration", "seed")


def _run_one(job: dict) -> dict:
    """Worker entry point: one iterate run from a config dict and a directory."""
    from corrsim.study.config import load_config
    from corrsim.run.iterate import run_iterate
    from corrsim.study.study import build_study

    try:
        study = build_study(load_config(None, job["config"]))
        summary = run_iterate(study, job["out"], job["command"])
        return {"out": job["out"], "values": job["values"], "ok": True, "summary": summary}
    except Exception as exc:       # one failed run must not lose the others' results
        return {"out": job["out"], "values": job["values"], "ok": False,
                "error": (str(exc).splitlines() or [repr(exc)])[0]}


def _typed(name: str, default, text):
    """``text`` (a value given on the command line, or already typed) as the type of the config's ``default``."""
    if not isinstance(text, str):
        return text
    word = text.strip()
    if isinstance(default, bool):
        if word.lower() not in ("true", "false"):
            raise ConfigError(f"--set {name} takes true or false, got {word!r}")
        return word.lower() == "true"
    if isinstance(default, (int, float)):
        try:
            value = float(word)
        except ValueError:
            raise ConfigError(f"--set {name} takes numbers, got {word!r}") from None
        if isinstance(default, int):
            if not value.is_integer():
                raise ConfigError(f"--set {name} takes whole numbers, got {word!r}")
            return int(value)
        return value + 0.0                   # -0 and 0 are one run
    if isinstance(default, str):
        return word
    raise ConfigError(f"--set {name}: a {type(default).__name__} cannot be swept (numbers, words and flags can)")


def _label_value(value) -> str:
    """A swept value as it appears in a run directory's name: its repr, with path separators replaced (a
    profile file's path must not make nested directories or leave the sweep's directory)."""
    return repr(value).replace("/", "_").replace("\\", "_")


def _config_values(data: dict, values: dict) -> dict:
    """The lists of ``values`` by dotted name (``section.key``), checked against the config dict ``data`` and
    typed as its defaults: {name: [values]}."""
    out = {}
    for name, items in values.items():
        section, _, key = name.partition(".")
        table = data.get(section)
        if not key or not isinstance(table, dict) or key not in table:
            known = ", ".join(s for s, t in data.items() if isinstance(t, dict))
            hint = (" (a vehicle-model parameter: give it in the base config's [vehicle] table first)"
                    if section == "vehicle" and key else "")
            raise ConfigError(f"cannot sweep {name!r}: give SECTION.KEY of the study config (sections: {known})"
                              + hint)
        if (section, key) == ("contact", "workers"):
            raise ConfigError(f"cannot sweep {name}: a sweep runs each study in one process")
        if (section, key) == ("track_model", "file"):
            raise ConfigError(f"cannot sweep {name}: the config already holds every track parameter; sweep the "
                              "parameters themselves (--set track_model.pad_stiffness_lateral=...)")
        typed = [_typed(name, table[key], v) for v in items]
        if len(set(map(repr, typed))) < len(typed):
            raise ConfigError(f"--set {name} lists a value twice: each value would be the same run")
        out[name] = typed
    return out


def plan(base: Config, values: dict, out) -> list:
    """The jobs of a sweep: one per combination of ``values`` ({"friction": [0.2, 0.6], ...}; other config
    values by dotted name, {"track_model.pad_stiffness_lateral": [6e7, 9e7]})."""
    unknown = [k for k in values if k not in SWEEPABLE and "." not in k]
    if unknown:
        raise ConfigError(f"cannot sweep {', '.join(unknown)} (sweepable: {', '.join(SWEEPABLE)}, or any "
                          "SECTION.KEY of the study config with --set)")
    names = [k for k in SWEEPABLE if values.get(k)] + [k for k in values if "." in k and values[k]]
    # the study's own values are config values too: one way to apply them all
    target = {k: k if "." in k else f"study.{k}" for k in names}
    for k in names:
        if "." not in k and target[k] in names:
            raise ConfigError(f"{target[k]} is swept twice (also by --{k.replace('_', '-')})")
    if not names:
        raise ConfigError("give at least one parameter list to sweep, e.g. --friction 0.2,0.3,0.4,0.6")
    base_data = replace(base, contact=replace(base.contact, workers=1)).to_dict()
    lists = _config_values(base_data, {target[k]: values[k] for k in names})
    # a run-in start the base derived from its track and section is derived again for each swept track or
    # section (e.g. another tangent length), not carried over
    derive_run_in = any(t.partition(".")[0] in ("track", "section") and t != "section.run_in_start"
                        for t in target.values()) \
        and base.section.run_in_start == default_run_in_start(base.track, base.section)
    jobs = []
    for combo in itertools.product(*(lists[target[k]] for k in names)):
        chosen = dict(zip(names, combo))
        data = copy.deepcopy(base_data)
        for name, value in chosen.items():
            section, _, key = target[name].partition(".")
            data[section][key] = value
        if derive_run_in:
            del data["section"]["run_in_start"]
        build_study(load_config(None, data))          # validate every combination before any run starts
        label = ",".join(f"{k}={_label_value(v)}" for k, v in chosen.items())
        problem = directory_name_problem(label)
        if problem:
            raise ConfigError(f"the sweep's run directory name {problem}: sweep fewer parameters at once")
        cmd = "corrsim sweep (" + label + ")"
        jobs.append({"config": data, "out": str(Path(out) / label), "values": chosen, "command": cmd})
    outs = [j["out"] for j in jobs]
    if len(set(outs)) < len(outs):
        twice = sorted({o for o in outs if outs.count(o) > 1})[0]
        raise ConfigError(f"the sweep lists one run twice ({Path(twice).name}): give each value once")
    return jobs


def run_sweep(base, values: dict, out, workers: int = 2, scheduler: str | None = None) -> dict:
    """Run the sweep over ``values`` around ``base`` (a :class:`corrsim.study.study.Study` or its Config)."""
    base = getattr(base, "config", base)
    out = Path(out)
    jobs = plan(base, values, out)
    out.mkdir(parents=True, exist_ok=True)
    from corrsim.pool import map_jobs

    results = map_jobs(_run_one, jobs, workers, scheduler)
    table = []
    for r in results:
        row = {"out": r["out"], **r["values"], "ok": r["ok"]}
        if r["ok"]:
            s = r["summary"]
            row.update({k: s.get(k) for k in ("passes", "dominant_wavelength", "leading_trailing_wear_ratio",
                                              "max_wear_depth")})
            growth = s.get("growth_per_iteration_db") or [None]
            row["dominant_growth_db"] = growth[-1]          # the dominant band over the whole run (dB)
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


def parse_settings(settings) -> dict:
    """``--set SECTION.KEY=V1,V2`` options (repeatable) as {"SECTION.KEY": ["V1", "V2"]} (typed by :func:`plan`)."""
    out = {}
    for text in settings or ():
        name, eq, listed = text.partition("=")
        name = name.strip()
        items = [v for v in listed.split(",") if v.strip()]
        if not eq or "." not in name or not items:
            raise ConfigError(f"--set takes SECTION.KEY=V1,V2,..., got {text!r}")
        if name in out:
            raise ConfigError(f"--set {name} is given twice: list all its values in one --set")
        out[name] = items
    return out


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


__all__ = ["plan", "run_sweep", "parse_list", "parse_settings"]


# the values a sweep row holds besides its swept ones (run_sweep's table)
_RESULT_KEYS = ("out", "ok", "error", "dominant_wavelength", "leading_trailing_wear_ratio", "max_wear_depth",
                "dominant_growth_db", "wear_volume")
_OPTION_KEYS = ("friction", "speed", "passes", "passes_per_iteration", "seed")


def summarise_sweep(path) -> dict:
    """Per run of a sweep directory (``sweep.json``): its swept values, the leading wheelset's fastest-growing band
    after its first iteration (the band of the transfer function where 20 log10|1 - N H| is largest, as
    ``corrsim report`` finds it: :func:`corrsim.analysis.spectra.fastest_growth` over every band) and that band's growth
    in dB, and the run's dominant wavelength; and which parameters vary (more than one value). Each run is read
    as data (:meth:`RunDirectory.study`: no model code runs)."""
    from corrsim.analysis.transfer import tf_entry, transfer_functions
    from corrsim.record.rundir import RunDirectory, read_checked_json
    from corrsim.analysis.spectra import fastest_growth

    path = Path(path)
    sweep = read_checked_json(path / "sweep.json", ("runs",), dict, "", "sweep.json")
    if not isinstance(sweep["runs"], list) or not all(isinstance(r, dict) and isinstance(r.get("out"), str)
                                                      for r in sweep["runs"]):
        raise ConfigError(f"{path}/sweep.json is unreadable (its runs are not a list of runs)")
    rows = []
    for r in sweep["runs"]:
        values = {k: v for k, v in r.items() if k in _OPTION_KEYS or ("." in k and k not in _RESULT_KEYS)}
        row = {"run": Path(r["out"]).name, **values, "ok": bool(r.get("ok"))}
        if row["ok"]:
            run = RunDirectory(path / row["run"])        # a sweep's runs lie in its folder: nothing else is read
            study = run.study()
            leading = min(study.config.contact.wheelsets)
            tfs = transfer_functions(study.config, run.path, study.studied_side)
            band, wl, h = tfs.get(str(leading), (None, None, None))
            if h is None:
                raise ConfigError(f"{run.path}: the leading wheelset {leading} wore nothing in iteration 1")
            growth, wavelength = fastest_growth(tf_entry(wl, h), study.config.study.passes_per_iteration, 0.0, np.inf)
            summary = run.read_json("summary.json")
            row.update({"wheelset": leading, "running_band_u": band, "fastest_band_wavelength": wavelength,
                        "fastest_band_growth_db": growth,
                        "dominant_wavelength": summary.get("dominant_wavelength")})
        rows.append(row)
    names = sorted({k for row in rows for k in row if k in _OPTION_KEYS or "." in k})
    varied = [k for k in names if len({json.dumps(row.get(k)) for row in rows}) > 1]
    return {"sweep": str(path), "parameters": varied, "runs": rows}


def sweep_report(path) -> dict:
    """``corrsim report SWEEP_DIR``: :func:`summarise_sweep` written to ``sweep_summary.json``, and with two
    varied parameters the map of the fastest-growing band over their plane (``map.png``). Holds the directory's
    lock while it writes."""
    from corrsim.record.rundir import RunDirectory
    from corrsim.store import atomic_write_json

    path = Path(path)
    with RunDirectory(path).locked():
        summary = summarise_sweep(path)
        summary["map"] = None
        if len(summary["parameters"]) == 2 and any(r["ok"] for r in summary["runs"]):
            from corrsim.figures.canvas import write_figure
            from corrsim.figures.sweep import sweep_map_figure

            summary["map"] = str(write_figure(sweep_map_figure(summary), path / "map.png"))
        summary["page"] = str(path / "report.html")
        atomic_write_json(path / "sweep_summary.json", summary)
        from corrsim.figures.page import sweep_page

        sweep_page(path)
    return summary

