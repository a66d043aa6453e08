"""One self-contained HTML page per run directory, sweep and validation (``report.html``).

The page is plain HTML with its CSS inline and its figures as ``data:image/png;base64`` URIs: it opens in any
browser without network access, scripts or fonts, and prints to PDF without cut figures (each figure keeps to one
page). It is written from what the directory already holds (its config, manifest, summaries and figures, read as
data; no model code runs), by the standard library's :mod:`html` escaping and :mod:`string` templates.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from string import Template

from corrsim.store import atomic_write_text
from corrsim.study.schema import INTEGRATOR_NAMES

_PAGE = Template("""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>$title</title>
<style>
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; color: #1b1b1b;
       max-width: 1100px; margin: 2em auto; padding: 0 1.2em; line-height: 1.45; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em; }
p.lead { color: #555; margin-top: 0; }
table { border-collapse: collapse; margin: 0.6em 0 1em; font-size: 0.92em; }
th, td { border: 1px solid #d0d0d0; padding: 0.25em 0.6em; text-align: left; vertical-align: top;
         overflow-wrap: break-word; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.holds { background: #e3f4e1; } .fails { background: #fbe3e1; } .open { background: #f4f4f4; }
.headline { display: flex; flex-wrap: wrap; gap: 0.8em; margin: 0.8em 0; }
.headline div { border: 1px solid #d0d0d0; border-radius: 4px; padding: 0.5em 0.9em; min-width: 12em; }
.headline b { display: block; font-size: 1.25em; }
figure { margin: 1.2em 0; break-inside: avoid; page-break-inside: avoid; }
figure img { max-width: 100%; height: auto; border: 1px solid #e0e0e0; }
figcaption { font-size: 0.9em; color: #444; margin-top: 0.3em; }
code { font-size: 0.9em; }
@media print { body { max-width: none; margin: 0; } h2 { break-after: avoid; } figure img { max-height: 24cm; } }
</style>
</head>
<body>
<h1>$title</h1>
<p class="lead">$lead</p>
$body
</body>
</html>
""")


def _e(value) -> str:
    return html.escape(str(value), quote=True)


def _number(value, unit: str = "", digits: int = 4) -> str:
    """A number as a page shows it: ``digits`` significant digits and its unit; "-" for none."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return _e(value)
    text = f"{value:.{digits}g}"
    return _e(f"{text} {unit}".strip())


def table(rows: list, header: tuple | None = None, numeric: tuple = ()) -> str:
    """An HTML table of ``rows`` (sequences of cell texts, escaped here); columns ``numeric`` right-aligned."""
    out = ["<table>"]
    if header:
        out.append("<tr>" + "".join(f"<th>{_e(h)}</th>" for h in header) + "</tr>")
    for row in rows:
        cells = []
        for k, cell in enumerate(row):
            klass = ' class="num"' if k in numeric else ""
            cells.append(f"<td{klass}>{_e(cell)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def figure(path: Path, caption: str) -> str:
    """A PNG embedded as a data URI with its caption; nothing when the file is missing."""
    path = Path(path)
    if not path.is_file():
        return ""
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{_e(path.stem)}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


def page(title: str, lead: str, sections: list) -> str:
    """The whole page: ``sections`` = [(heading, HTML body)], the body already escaped."""
    body = "\n".join(f"<h2>{_e(heading)}</h2>\n{content}" for heading, content in sections if content)
    return _PAGE.substitute(title=_e(title), lead=_e(lead), body=body)


def _read_json(path: Path, what: str) -> dict:
    """A JSON object of the directory, through the project's one checked reader (a damaged, oversized or special
    file is one error line)."""
    from corrsim.record.rundir import read_checked_json

    return read_checked_json(path, name=f"the {what} {path}")


def _headline(items: list) -> str:
    return '<div class="headline">' + "".join(f"<div>{_e(label)}<b>{value}</b></div>" for label, value in items) \
        + "</div>"


# what to look for in each figure of a run's report
RUN_FIGURES = (
    ("rail_surface.png", "The rail the wheels roll on along the leading wheelset's running band after 0, 1/4, 1/2, "
                         "3/4 and all iterations, offset per curve. Look for a regular wave that grows from "
                         "iteration to iteration: corrugation. The shaded ends are the ramps, left out of the "
                         "spectra."),
    ("spectra.png", "1/3-octave roughness levels before and after the passages, with the ISO 3095 limit. The bands "
                    "that rose most are where the rail corrugates; the dominant wavelength is the band of "
                    "largest growth."),
    ("transfer_function.png", "|H| = |dZ / R|: the wear depth per passage that each band of roughness brings about, "
                              "per wheelset (thesis eq. 4.1, fig. 4.11), and its phase. A band grows where the "
                              "phase lies beyond about +/-90 degrees (the wear falls into the troughs); a peak "
                              "at a fixed frequency shows a wavelength-fixing mode."),
    ("wear.png", "The worn volume of each wheelset over the section and the mean wear depth of one passage across "
                 "the rail head: which wheelset wears the rail, and where on the head."),
    ("transfer_function_classes.png", "The transfer function of each traffic class alone: whether the classes "
                                      "agree on the wavelengths they grow."),
    ("growth_classes.png", "Growth per iteration of every band for each class alone and for the mix, the classes' "
                           "range shaded: the spread a traffic mix implies."),
)


def run_page(run_dir) -> Path:
    """``RUN_DIR/report/report.html`` from the run directory's config, manifest, ``report/summary.json`` and
    figures (written by :func:`corrsim.figures.report.make_report`, which calls this), and ``plan.json`` where
    ``corrsim plan`` was run. Returns the page's path."""
    from corrsim.record.rundir import RunDirectory

    run = RunDirectory(run_dir)
    folder = run.path / "report"
    summary = _read_json(folder / "summary.json", "report summary")
    config = run.load_config()
    manifest = _read_json(run.manifest_file, "manifest")
    described = manifest.get("study", {})
    s, t, p, tm = config.study, config.track, config.profiles, config.track_model
    study_rows = [
        ("curve", f"{t.direction}-hand, radius {t.radius:g} m, cant {t.cant * 1e3:g} mm, transition "
                  f"{t.transition_length:g} m after {t.tangent_length:g} m of tangent"),
        ("section", f"{config.section.start:g}-{config.section.start + config.section.length:g} m, "
                    f"{config.contact.rail} rail, wheelsets {', '.join(str(w) for w in config.contact.wheelsets)}"),
        ("rails", f"{', '.join(described.get('rails', [p.rail_left, p.rail_right]))}, inclination "
                  f"{', '.join(f'{v:g}' for v in described.get('rail_inclinations', [t.inclination]))}"),
        ("wheels", ", ".join(dict.fromkeys(described.get("wheels", [p.wheel])))),
        ("speed", f"{s.speed:g} km/h"),
        ("friction", f"{s.friction:g}"),
        ("passages", f"{s.passes} in iterations of {s.passes_per_iteration}"),
        ("vehicle model", f"{s.model}; flexible wheelsets "
                          f"{', '.join(str(w) for w in described.get('flexible_wheelsets', [])) or 'none'}"),
        ("track model", ("moving track (rails on pads, sleepers on ballast): "
                         + (f"parameters from {tm.file}" if tm.file else
                            "the defaults of models.track_model.TrackParameters, fitted to the seed thesis' "
                            "receptance and mode targets")) if tm.moving else "rigid rails"),
        ("dynamics", f"{INTEGRATOR_NAMES[config.dynamics.integrator]}, step {config.dynamics.step_at(s.speed):g} s, a "
                     "contact sample every "
                     f"{config.dynamics.sample_distance * 1e3:g} mm"),
        ("initial roughness", f"{config.roughness.kind}, seed {s.seed}"),
    ]
    volumes = summary.get("wear_volume") or {}
    growth = summary.get("growth_per_iteration_db") or []
    peaks = (summary.get("transfer_function_peaks") or {}).get(str(min(config.contact.wheelsets)), {})
    fastest = peaks.get("fastest_growing") or {}
    items = [("dominant wavelength", _number(summary.get("dominant_wavelength", None) and
                                             summary["dominant_wavelength"] * 100, "cm", 3)),
             ("its growth over the run", _number(growth[-1] if growth else None, "dB", 3))]
    items += [(f"worn volume, wheelset {w}", _number(v * 1e9, "mm³", 4)) for w, v in volumes.items()]
    items.append(("leading / trailing wear", _number(summary.get("leading_trailing_wear_ratio"), "", 3)))
    if fastest:
        items.append(("fastest-growing band (TF)", f"{_number(fastest.get('wavelength', 0) * 100, 'cm', 3)}, "
                                                    f"{_number(fastest.get('growth_db_per_iteration'), 'dB', 3)}"))
    track_rows = [(k, _number(v, "", 6)) for k, v in config.to_dict()["track_model"].items()
                  if k not in ("moving", "file", "rail_section") and isinstance(v, (int, float))]
    track = ("<p>The moving track's parameters (SI units: kg, kg m², N/m, N s/m, N m/rad, m), as the run used "
             "them:</p>" + table(track_rows)) if tm.moving and track_rows else ""
    sections = [("The study", table(study_rows) + track),
                ("What came out", _headline(items) + _band_table(summary))]
    plan_file = run.path / "plan.json"
    if plan_file.is_file():
        sections.append(("Passages to the grinding limit", _plan_section(_read_json(plan_file, "plan"))))
    figures = "".join(figure(folder / name, caption) for name, caption in RUN_FIGURES)
    if plan_file.is_file():
        figures += figure(run.path / "plan.png", "The criterion's measure per iteration and where it reaches the "
                                                 "limit (extrapolated where the run stops short of it).")
    sections.append(("Figures", figures))
    sections.append(("Where the numbers came from", _provenance(manifest, summary, run.path)))
    text = page(f"corrsim run {run.path.name}", f"{summary.get('iterations')} iterations, "
                f"{summary.get('passes')} passages" + ("" if summary.get("complete") else " (not complete)"), sections)
    out = folder / "report.html"
    atomic_write_text(out, text)
    return out


def _band_table(summary: dict) -> str:
    bands = summary.get("band_levels") or []
    if not bands:
        return ""
    rows = [(f"{b['wavelength'] * 100:.1f}", f"{b['initial_db']:.2f}", f"{b['final_db']:.2f}",
             f"{b['final_db'] - b['initial_db']:+.2f}") for b in bands]
    return "<p>1/3-octave band levels (dB re 1 µm):</p>" + table(
        rows, ("wavelength (cm)", "initial", "final", "growth"), numeric=(0, 1, 2, 3))


def _plan_section(plan: dict) -> str:
    if "rows" in plan:
        rows = [(Path(str(r.get("run", ""))).name, _number(r.get("passages"), "", 4), _number(r.get("days"), "", 4),
                 r.get("method") or ("not reached" if r.get("reached") is False else "-")) for r in plan["rows"]]
        return f"<p>{_e(plan.get('criterion', ''))}</p>" + table(rows, ("run", "passages", "days", "method"),
                                                                    numeric=(1, 2))
    if plan.get("reached") is False:
        text = f"not reached within {_number(plan.get('horizon_passages'))} passages"
    else:
        low, high = (plan.get("passages_range") or (None, None))[:2]
        text = (f"{_number(plan.get('passages'))} passages ({_number(low)} to {_number(high)}), "
                f"{plan.get('method', '')}" + (f", {_number(plan.get('days'))} days" if plan.get("days") else ""))
    return f"<p>{_e(plan.get('criterion', ''))}: <b>{_e(text)}</b></p>"


def _provenance(manifest: dict, summary: dict, where: Path) -> str:
    rows = [("command", manifest.get("command", "-")), ("created", manifest.get("created", "-")),
            ("run directory", str(where))]
    rows += [(f"version: {k}", v) for k, v in (manifest.get("versions") or {}).items()]
    rows += [(f"input: {k}", f"{v.get('path', '')} (SHA-256 {str(v.get('sha256', ''))[:16]}…)")
             for k, v in (manifest.get("inputs") or {}).items()]
    rows += [(f"wall time: {k.removesuffix('_s').replace('_', ' ')}", f"{v:.0f} s")
             for k, v in (summary.get("timings") or {}).items() if isinstance(v, (int, float))]
    return table(rows) + "<p>The run directory's <code>config.toml</code> alone reproduces the run " \
                                   "(<code>corrsim iterate --config config.toml</code>).</p>"


def sweep_page(sweep_dir) -> Path:
    """``SWEEP_DIR/report.html`` from ``sweep_summary.json`` (written by :func:`corrsim.studies.sweep.sweep_report`,
    which calls this): a table of the runs and, with two swept parameters, the map."""
    folder = Path(sweep_dir)
    summary = _read_json(folder / "sweep_summary.json", "sweep summary")
    parameters = list(summary.get("parameters") or [])
    runs = summary.get("runs") or []
    header = ("run", *parameters, "fastest band (cm)", "growth (dB per iteration)", "dominant (cm)", "status")
    rows = []
    for k, r in enumerate(runs, 1):      # the runs' folder names spell every value: the columns do that here
        rows.append((str(k), *(_number(r.get(name)) for name in parameters),
                     _number((r.get("fastest_band_wavelength") or math.nan) * 100, "", 3),
                     _number(r.get("fastest_band_growth_db"), "", 3),
                     _number((r.get("dominant_wavelength") or math.nan) * 100, "", 3),
                     "ok" if r.get("ok") else (r.get("error") or "failed")))
    sections = [("The runs", table(rows, header, numeric=tuple(range(0, len(header) - 1)))
                 + "<p>Run k is the k-th folder that <code>sweep.json</code> lists.</p>")]
    if (folder / "map.png").is_file():
        sections.append(("The map", figure(folder / "map.png", "Each cell one run of the two swept parameters, "
                                           "coloured by the leading wheelset's fastest-growing wavelength and "
                                           "labelled with its growth: where the corrugation's wavelength moves "
                                           "with the parameters, and where it grows fastest.")))
    text = page(f"corrsim sweep {folder.name}", f"{len(runs)} runs over {', '.join(parameters) or 'no parameter'}",
                sections)
    out = folder / "report.html"
    atomic_write_text(out, text)
    return out


def validation_page(out_dir) -> Path:
    """``OUT/report.html`` of a ``corrsim validate`` directory from its ``summary.json``: the statements with
    their verdicts and criteria, then the figures."""
    folder = Path(out_dir)
    summary = _read_json(folder / "summary.json", "validation summary")
    statements = summary.get("statements") or []
    rows = []
    for st in statements:
        verdict = {True: "holds", False: "fails"}.get(st.get("holds"), "not assessed")
        rows.append((st.get("figure", ""), st.get("statement", ""), st.get("corrsim", ""),
                     st.get("criterion", ""), verdict + (" (criterion set after the runs)"
                                                         if st.get("added_after_runs") else "")))
    body = ['<table><tr><th>fig.</th><th>the thesis says</th><th>corrsim finds</th><th>criterion</th>'
            '<th>verdict</th></tr>']
    for row, st in zip(rows, statements):
        klass = {True: "holds", False: "fails"}.get(st.get("holds"), "open")
        body.append(f'<tr class="{klass}">' + "".join(f"<td>{_e(c)}</td>" for c in row) + "</tr>")
    body.append("</table>")
    def located(path) -> Path:
        """A figure where summary.json says, else beside it (a validation directory that was moved)."""
        path = Path(path) if Path(path).is_absolute() else folder / path
        return path if path.is_file() else folder / path.name

    figures = "".join(figure(located(path), name.replace("_", " "))
                      for name, path in (summary.get("figures") or {}).items())
    lead = (f"{summary.get('holds')} of {summary.get('assessed')} assessed statements hold"
            + (" (quick: without the 40,000-passage study)" if summary.get("quick") else ""))
    text = page("corrsim validate: chapter 4 of the seed thesis", lead,
                [("Statements", "\n".join(body)), ("Figures", figures)])
    out = folder / "report.html"
    atomic_write_text(out, text)
    return out
