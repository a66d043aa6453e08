"""``corrsim plan DIR``: the grinding plan of a run directory, or of each run of a sweep directory, written as
``plan.json`` with its figure ``plan.png`` (:func:`corrsim.analysis.plan.plan_run` computes,
:mod:`corrsim.figures.plan` draws)."""

from __future__ import annotations

from pathlib import Path

from corrsim.analysis.plan import Criterion, plan_run
from corrsim.errors import ConfigError
from corrsim.record.rundir import RunDirectory, read_checked_json
from corrsim.store import atomic_write_json


def plan(path, criterion: Criterion, fit_last: int = 5, passages_per_day: float | None = None) -> dict:
    """Plan a run directory, or each run of a sweep directory (``sweep.json``); writes ``plan.json`` and
    ``plan.png`` into ``path`` and returns the JSON content. Holds the directory's lock while it writes."""
    path = Path(path)
    with RunDirectory(path).locked():
        return _plan(path, criterion, fit_last, passages_per_day)


def _plan(path: Path, criterion: Criterion, fit_last: int, passages_per_day: float | None) -> dict:
    if (path / "sweep.json").is_file():
        sweep = read_checked_json(path / "sweep.json", ("runs",), dict, "", "sweep.json")
        try:
            runs = [(r["out"], {k: v for k, v in r.items() if k in ("friction", "speed", "passes",
                                                                   "passes_per_iteration", "seed")
                                or "." in k})                  # and every value swept with --set
                    for r in sweep["runs"] if r.get("ok")]
            if not all(isinstance(out, str) and out for out, _ in runs):
                raise TypeError("a run's out is not a folder name")
        except (AttributeError, KeyError, TypeError) as exc:
            raise ConfigError(f"{path}/sweep.json is unreadable ({exc})") from None
        rows = []
        for out, values in runs:
            run = path / Path(out).name              # a sweep's runs lie in its folder: nothing outside is read
            rows.append({**values, **plan_run(run, criterion, fit_last, passages_per_day).to_dict()})
        result = {"sweep": str(path), "criterion": criterion.describe(), "rows": rows}
    else:
        result = plan_run(path, criterion, fit_last, passages_per_day).to_dict()
    from corrsim.figures.plan import plan_figure
    from corrsim.figures.canvas import write_figure

    result["figure"] = str(write_figure(plan_figure(result), path / "plan.png"))
    atomic_write_json(path / "plan.json", result)
    return result
