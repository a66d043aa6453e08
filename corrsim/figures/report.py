"""``corrsim report DIR``: figures and a summary of a ``corrsim iterate`` run directory.

Writes into ``DIR/report/``: ``rail_surface.png`` (rail roughness along the section after 0, 1/4, 1/2, 3/4 and
all iterations, offset like the thesis' fig. 4.16a), ``spectra.png`` (1/3-octave roughness levels, initial and
final, with the ISO 3095 limit), ``transfer_function.png`` (|H| = |dZ / R| per wheelset in 1/12-octave bands,
first iteration, thesis fig. 4.11, and the phase of H, which decides whether a band grows), ``wear.png`` (worn
volume per wheelset and the mean wear depth across the rail head) and ``summary.json`` (dominant wavelength, band levels, wear per wheelset, growth per iteration).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from corrsim.analysis.run_report import RunReport, run_report
from corrsim.errors import ConfigError
from corrsim.figures.canvas import figure_axes, save_figure, wavelength_axis, write_figure
from corrsim.record.rundir import RunDirectory
from corrsim.store import atomic_write_json


def tf_figure(path: Path, curves: list, title: str, annotate: bool = False) -> Path:
    """:func:`transfer_function_figure` written to ``path``."""
    return write_figure(transfer_function_figure(curves, title, annotate), path)


def transfer_function_figure(curves: list, title: str, annotate: bool = False, axes=None):
    """A TF figure: ``curves`` = [(label, entry, style)], entry {"wavelength", "magnitude", "peaks"} and, if
    every entry has it, "phase" (rad), drawn in a second panel. The rail loses N H R per iteration, so a band
    grows where cos(phase) < N |H| / 2: for N |H| << 1 (0.1-0.3 here), where the phase lies beyond about
    +/-90 degrees. The panel shades +/-90 degrees, where such a band wears down. ``axes``: the magnitude's axes
    (and the phase's, when every curve has a phase), or None for a new figure; returns the figure."""
    import matplotlib.pyplot as plt

    with_phase = all("phase" in entry for _, entry, _ in curves)
    if axes is not None:
        ax, axp = (axes if with_phase else (axes[0] if isinstance(axes, (tuple, list)) else axes, None))
        fig = ax.figure
    elif with_phase:
        fig, (ax, axp) = plt.subplots(2, 1, figsize=(7.5, 6.5), sharex=True, height_ratios=(3, 2))
    else:
        fig, ax = plt.subplots(figsize=(7.5, 4.5))
    for label, entry, style in curves:
        wl, mag = np.asarray(entry["wavelength"]), np.asarray(entry["magnitude"])
        ok = np.isfinite(mag) & (mag > 0)
        ax.loglog(wl[ok] * 100, mag[ok], style, lw=0.9, label=label)
        if with_phase:
            axp.semilogx(wl[ok] * 100, np.degrees(np.asarray(entry["phase"])[ok]), style, lw=0.9, label=label)
        if annotate:
            for p in entry["peaks"][:4]:
                text = f"{p['wavelength'] * 100:.1f} cm\n{p['frequency']:.0f} Hz"
                if p["coupled_mode"]:
                    text += f" ({p['coupled_mode']:.0f})"
                ax.annotate(text, (p["wavelength"] * 100, p["magnitude"]), fontsize=6, ha="center",
                            xytext=(0, 6), textcoords="offset points")
    ax.set_ylabel("|H| = |dZ / R| per passage (-)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    bottom = ax
    if with_phase:
        axp.axhspan(-90.0, 90.0, color="0.9", zorder=0)
        axp.text(0.01, 0.5, "wear on the crests: the band wears down (N|H| << 1)", transform=axp.transAxes,
                 fontsize=6, va="center", color="0.4")
        axp.set_ylim(-180.0, 180.0)
        axp.set_yticks([-180, -90, 0, 90, 180])
        axp.set_ylabel("phase of H (deg)")
        axp.grid(True, which="both", lw=0.3)
        bottom = axp
    wavelength_axis(bottom)
    bottom.set_xlabel("wavelength (cm)")
    fig.tight_layout()
    return fig


def class_growth_figure(growth: dict, ax=None):
    """Growth per iteration of every 1/3-octave level, per traffic class alone and for the mix, with the
    classes' range shaded: the spread of growth that a traffic mix or an input distribution implies
    (``summary["class_spread"]["growth"]``). Draws on ``ax`` (a new figure when None); returns the figure."""
    wl = np.array(growth["wavelength"]) * 100

    def arr(values):
        return np.array([np.nan if v is None else v for v in values])

    fig, ax = figure_axes(ax, (7, 4.5))
    rows = np.array([arr(v) for v in growth["classes_db_per_iteration"].values()])
    with np.errstate(invalid="ignore"), warnings.catch_warnings():     # a band without content stays blank
        warnings.simplefilter("ignore", RuntimeWarning)
        low, high = np.nanmin(rows, axis=0), np.nanmax(rows, axis=0)
    ax.fill_between(wl, low, high, color="0.85", label="range of the classes")
    for k, (name, values) in enumerate(growth["classes_db_per_iteration"].items()):
        ax.semilogx(wl, arr(values), color=f"C{k}", lw=0.9, label=name)
    ax.semilogx(wl, arr(growth["mix_db_per_iteration"]), color="k", lw=2, label="the mix")
    dom = growth.get("dominant_band")
    title = "roughness growth per iteration, each class alone and the mix"
    if dom:
        title += (f"\nat {dom['wavelength'] * 100:.1f} cm: classes {dom['min_db_per_iteration']:.2f} to "
                  f"{dom['max_db_per_iteration']:.2f} dB, mean {dom['mean_db_per_iteration']:.2f} +- "
                  f"{dom['std_db_per_iteration']:.2f} dB")
    wavelength_axis(ax)
    ax.set_xlabel("wavelength (cm)")
    ax.set_ylabel("level growth per iteration (dB)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    return fig


def rail_surface_figure(report: RunReport, ax=None):
    """The rail roughness the wheels roll on along the running band after 0, 1/4, 1/2, 3/4 and all iterations,
    offset like the thesis' fig. 4.16a; the ramps (not in the spectra) shaded. Returns the figure."""
    fig, ax = figure_axes(ax, (9, 5))
    spread = max(np.ptp(line) for _, line in report.rail_lines.values())
    for j, (k, (x, line)) in enumerate(report.rail_lines.items()):
        ax.plot(x, (line - line.mean()) * 1e6 + j * spread * 1e6, lw=0.6,
                label=f"{k} iterations ({k * report.passes_per_iteration} passes)")
    for x0, x1 in report.ramps:
        ax.axvspan(x0, x1, color="0.9", zorder=0)      # the ramps: left out of the spectra
    ax.set_xlabel("track position (m)")
    ax.set_ylabel("rail roughness the wheels roll on, offset per curve (um)")
    ax.set_title(f"{('left', 'right')[report.side]} ({report.rail}) rail, running band u = "
                 f"{report.band_u * 1e3:.1f} mm (grey: ramps, not in the spectra)")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return fig


def spectra_figure(report: RunReport, ax=None):
    """1/3-octave roughness levels, initial and final, with the ISO 3095 limit. Returns the figure."""
    fig, ax = figure_axes(ax, (7, 4.5))
    summary = report.summary
    if summary.get("band_levels"):
        wl = np.array([b["wavelength"] for b in summary["band_levels"]])
        ax.semilogx(wl * 100, [b["initial_db"] for b in summary["band_levels"]], "o-", label="initial")
        ax.semilogx(wl * 100, [b["final_db"] for b in summary["band_levels"]], "s-",
                    label=f"after {summary['passes']} passes")
    if report.iso_limit is not None:
        c, lim = report.iso_limit
        ax.semilogx(c * 100, lim, "k--", lw=0.8, label="ISO 3095 limit")
    wavelength_axis(ax)
    ax.set_xlabel("wavelength (cm)")
    ax.set_ylabel("roughness level (dB re 1 um)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    return fig


def class_transfer_figure(report: RunReport, ax=None):
    """Each traffic class's own transfer function |H| per passage (its wear, not weighted by its share); solid
    the leading wheelset, dashed the others. Returns the figure."""
    fig, ax = figure_axes(ax, (7, 4.5))
    names = sorted({name for name, _ in report.class_transfer})
    for (name, w), (wl, mag) in report.class_transfer.items():
        ax.loglog(wl * 100, mag, color=f"C{names.index(name)}", ls="-" if w == "1" else "--",
                  label=f"{name}, wheelset {w}")
    wavelength_axis(ax)
    ax.set_xlabel("wavelength (cm)")
    ax.set_ylabel("|H| per passage of the class (-)")
    ax.set_title("transfer function per traffic class (iteration 1)", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    return fig


def wear_figure(report: RunReport, axes=None):
    """Worn volume per wheelset over the section, and the last iteration's mean wear depth per passage across the
    rail head. ``axes``: two axes, or None for a new figure. Returns the figure."""
    fig, (a1, a2) = figure_axes(axes, (10, 4), 1, 2)
    volumes = report.summary.get("wear_volume", {})
    a1.bar([f"wheelset {w}" for w in volumes], [v * 1e9 for v in volumes.values()])
    a1.set_ylabel("worn volume over the section (mm^3)")
    last = report.last_wear
    for key in sorted(k for k in last if k.startswith("wheelset")):
        a2.plot(last["u"] * 1e3, last[key].mean(axis=0) * 1e9, label=f"{key} (one passage)")
    a2.set_xlabel("rail profile coordinate u (mm, + field side)")
    a2.set_ylabel("mean wear depth per passage (nm)")
    a2.legend(fontsize=8)
    fig.tight_layout()
    return fig


def make_report(run_dir, study=None) -> dict:
    """Figures (PNG) and ``summary.json`` of a run directory in ``RUN_DIR/report``; ``study`` defaults to the
    one its ``config.toml`` describes, read as data (:meth:`RunDirectory.study`: no model code runs). Holds the
    run directory's lock while it writes."""
    run = Path(run_dir)
    if not (run / "config.toml").is_file():
        raise ConfigError(f"{run} is not a corrsim iterate run directory (no config.toml)")
    with RunDirectory(run).locked():
        return _make_report(run, study)


def _make_report(run: Path, study) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    report = run_report(run, study)
    out = RunDirectory(run).folder("report")
    summary = report.summary

    def write(fig, name):
        save_figure(fig, out / name)
        plt.close(fig)

    write(rail_surface_figure(report), "rail_surface.png")
    write(spectra_figure(report), "spectra.png")
    if report.transfer:
        tf_figure(out / "transfer_function.png",
                  [(label, entry, f"C{k}-") for k, (label, entry) in enumerate(report.transfer.values())],
                  "rail roughness -> wear depth per passage, 1/12-octave bands (iteration 1)")
    classes = "transfer_function_peaks_by_class" in summary
    if classes:
        write(class_transfer_figure(report), "transfer_function_classes.png")
        growth = summary.get("class_spread", {}).get("growth")
        if growth:
            write(class_growth_figure(growth), "growth_classes.png")
    write(wear_figure(report), "wear.png")
    summary["figures"] = [str(out / f) for f in ("rail_surface.png", "spectra.png", "transfer_function.png",
                                                 "wear.png", "transfer_function_classes.png", "growth_classes.png")
                          if (out / f).is_file() and (classes or "classes" not in f)]
    summary["page"] = str(out / "report.html")
    atomic_write_json(out / "summary.json", summary)
    from corrsim.figures.page import run_page

    run_page(run)
    return summary
