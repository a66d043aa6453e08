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

from .errors import ConfigError
from .iterate import final_summary, load_results
from .rail_state import RailState
from .rundir import RunDirectory
from .spectra import band_mean, fastest_growth, kept, rail_line
from .store import atomic_write_json


def save_figure(fig, path: Path) -> None:
    """Write a matplotlib figure as a PNG (120 dpi), atomically."""
    from .store import atomic_write

    atomic_write(path, lambda fh: fig.savefig(fh, dpi=120, format="png"))


def read_wear(path) -> dict:
    """The arrays of an iteration's wear.npz (u, x, wheelset<k>), checked: a damaged file is an error line."""
    from contact.files import read_npz

    arrays = read_npz(path, "wear file", ConfigError)
    depths = [v for k, v in arrays.items() if k.startswith("wheelset")]
    if "u" not in arrays or not depths or any(d.ndim != 2 or d.shape[1] != arrays["u"].size
                                             or not np.all(np.isfinite(d)) for d in depths):
        raise ConfigError(f"{path}: not a wear file (needs u and finite wheelset<k> arrays of shape (nx, nu)); "
                          "the run directory is damaged")
    return arrays


def running_band(rail: RailState, depth: np.ndarray) -> float:
    """A wheelset's running band u (m): the mesh node across the head where its passage wear ``depth`` (nx, nu),
    averaged along the section, is largest."""
    return float(rail.u[int(np.argmax(depth.mean(axis=0)))])


def transfer_functions(config, run: Path, side: int, iteration: int = 1, prefix: str = "wheelset") -> dict:
    """Per wheelset: its running band u (m, where its passage wear is largest across the head), the
    1/12-octave band centres (m) and H = dZ / R per passage between the rail roughness before the iteration and
    that wheelset's wear depth, both along its own running band (thesis eq. 4.1, fig. 4.11)."""
    from .roughness import transfer_function

    from .rundir import RunDirectory

    rundir = RunDirectory(run)
    rail = RailState.load(rundir.rail_file(iteration - 1))
    wear = read_wear(rundir.wear_file(iteration))
    keep = kept(rail)
    out = {}
    for key in sorted(k for k in wear if k.startswith(prefix)):
        depth = wear[key]
        if not np.any(depth.mean(axis=0) > 0):
            continue
        band = running_band(rail, depth)
        r_line = rail_line(rail, side, band)
        dz = band_mean(rail, depth, band)
        wl, h = transfer_function(r_line[keep], dz[keep], rail.dx, config.roughness.shortest,
                                  config.roughness.longest, 12)
        out[key[len(prefix):]] = (band, wl, h)
    return out


def tf_entry(wavelength, h) -> dict:
    """A transfer function H over its bands as ``corrsim report`` reads it: the bands where |H| is finite and
    positive, {"wavelength" (m), "magnitude", "phase" (rad)}; the form :func:`corrsim.spectra.fastest_growth`
    takes."""
    mag = np.abs(h)
    ok = np.isfinite(mag) & (mag > 0)
    return {"wavelength": np.asarray(wavelength)[ok], "magnitude": mag[ok], "phase": np.angle(h[ok])}


def wavelength_axis(ax) -> None:
    """Readable cm ticks on a log wavelength axis, long wavelengths on the left (as in the thesis)."""
    from matplotlib.ticker import NullFormatter

    ticks = [2, 3.15, 5, 8, 12.5, 20, 31.5, 50]
    ax.set_xticks(ticks)
    ax.set_xticklabels([f"{t:g}" for t in ticks])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.invert_xaxis()


def _save_tf(fig, ax, path: Path, ylabel: str, title: str, legend_size: int) -> None:
    """Finish and write a transfer-function figure (log wavelength axis, long waves on the left)."""
    import matplotlib.pyplot as plt

    wavelength_axis(ax)
    ax.set_xlabel("wavelength (cm)")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=legend_size)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def tf_figure(path: Path, curves: list, title: str, annotate: bool = False) -> Path:
    """A TF figure: ``curves`` = [(label, entry, style)], entry {"wavelength", "magnitude", "peaks"} and, if
    every entry has it, "phase" (rad), drawn in a second panel. The rail loses N H R per iteration, so a band
    grows where cos(phase) < N |H| / 2: for N |H| << 1 (0.1-0.3 here), where the phase lies beyond about
    +/-90 degrees. The panel shades +/-90 degrees, where such a band wears down."""
    import matplotlib.pyplot as plt

    with_phase = all("phase" in entry for _, entry, _ in curves)
    if with_phase:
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
    save_figure(fig, path)
    plt.close(fig)
    return path


def _class_growth_figure(growth: dict, path: Path) -> None:
    """Growth per iteration of every 1/3-octave level, per traffic class alone and for the mix, with the
    classes' range shaded: the spread of growth that a traffic mix or an input distribution implies."""
    import matplotlib.pyplot as plt

    wl = np.array(growth["wavelength"]) * 100

    def arr(values):
        return np.array([np.nan if v is None else v for v in values])

    fig, ax = plt.subplots(figsize=(7, 4.5))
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
    save_figure(fig, path)
    plt.close(fig)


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


    rundir = RunDirectory(run)
    if study is None:
        study = rundir.study()
    config = study.config
    results = load_results(rundir)
    n = len(results)
    if n == 0:
        raise ConfigError(f"{run}: no completed iteration yet")
    out = rundir.folder("report")
    side = study.studied_side
    specs = [rundir.spectra(k) for k in range(1, n + 1)]
    band_u = specs[0]["band_u"]
    shown = sorted({0, n // 4, n // 2, (3 * n) // 4, n})
    rails = {k: RailState.load(rundir.rail_file(k)) for k in shown}

    fig, ax = plt.subplots(figsize=(9, 5))
    spread = max(np.ptp(rail_line(r, side, band_u, rolled=True)) for r in rails.values())
    for j, (k, r) in enumerate(rails.items()):
        line = rail_line(r, side, band_u, rolled=True)
        ax.plot(r.x, (line - line.mean()) * 1e6 + j * spread * 1e6, lw=0.6,
                label=f"{k} iterations ({k * config.study.passes_per_iteration} passes)")
    first = next(iter(rails.values()))
    for x0, x1 in ((first.x[0], first.x[0] + first.ramp_length), (first.x[-1] - first.ramp_length, first.x[-1])):
        ax.axvspan(x0, x1, color="0.9", zorder=0)      # the ramps: left out of the spectra
    ax.set_xlabel("track position (m)")
    ax.set_ylabel("rail roughness the wheels roll on, offset per curve (um)")
    ax.set_title(f"{('left', 'right')[side]} ({config.contact.rail}) rail, running band u = {band_u * 1e3:.1f} mm "
                 f"(grey: ramps, not in the spectra)")
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    save_figure(fig, out / "rail_surface.png")
    plt.close(fig)

    summary = final_summary(study, rundir, results)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if summary.get("band_levels"):
        wl = np.array([b["wavelength"] for b in summary["band_levels"]])
        ax.semilogx(wl * 100, [b["initial_db"] for b in summary["band_levels"]], "o-", label="initial")
        ax.semilogx(wl * 100, [b["final_db"] for b in summary["band_levels"]], "s-",
                    label=f"after {summary['passes']} passes")
    try:
        from .roughness import iso3095_bands

        c, lim, _ = iso3095_bands(config.roughness.shortest, config.roughness.longest)
        ax.semilogx(c * 100, lim, "k--", lw=0.8, label="ISO 3095 limit")
    except ConfigError:
        pass
    wavelength_axis(ax)
    ax.set_xlabel("wavelength (cm)")
    ax.set_ylabel("roughness level (dB re 1 um)")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    save_figure(fig, out / "spectra.png")
    plt.close(fig)

    transfer = transfer_functions(config, run, side)
    summary["transfer_function_peaks"] = {}
    curves = []
    passes = config.study.passes_per_iteration
    # the section speed the car had (a mix of classes has one per class): lambda = V / f at the measured V
    speed = None if study.traffic else rundir.section_speed(1)
    for k, (w, (band, wl, h)) in enumerate(transfer.items()):
        entry = dict(tf_entry(wl, h), peaks=[])
        if not entry["magnitude"].size:
            continue
        curves.append((f"wheelset {w} (u = {band * 1e3:.1f} mm)", entry, f"C{k}-"))
        growth, growth_wl = fastest_growth(entry, passes, 0.0, np.inf)      # over every band of the TF
        peak_wl = float(entry["wavelength"][np.argmax(entry["magnitude"])])
        summary["transfer_function_peaks"][w] = {"running_band_u": band, "wavelength": peak_wl,
                                                 "magnitude_per_passage": float(entry["magnitude"].max()),
                                                 "fastest_growing": {"wavelength": growth_wl,
                                                                     "growth_db_per_iteration": growth}}
        if speed is not None:
            summary["transfer_function_peaks"][w].update(frequency=speed / peak_wl, section_speed=speed)
    if curves:
        tf_figure(out / "transfer_function.png", curves,
                  "rail roughness -> wear depth per passage, 1/12-octave bands (iteration 1)")

    classes = sorted({k[len("class_"):].rsplit("_wheelset", 1)[0]
                      for k in read_wear(rundir.wear_file(1)) if k.startswith("class_")})
    if classes:                  # a traffic mix: each class's own TF (its wear per passage, not weighted)
        fig, ax = plt.subplots(figsize=(7, 4.5))
        summary["transfer_function_peaks_by_class"] = {}
        for k, name in enumerate(classes):
            for w, (band, wl, h) in transfer_functions(config, run, side, prefix=f"class_{name}_wheelset").items():
                mag = np.abs(h)
                ok = np.isfinite(mag) & (mag > 0)
                if ok.any():
                    ax.loglog(wl[ok] * 100, mag[ok], color=f"C{k}", ls="-" if w == "1" else "--",
                              label=f"{name}, wheelset {w}")
                    peak_wl = float(wl[ok][np.argmax(mag[ok])])
                    class_speed = rundir.section_speed(1, name)
                    summary["transfer_function_peaks_by_class"][f"{name}:{w}"] = {
                        "wavelength": peak_wl, "magnitude_per_passage": float(mag[ok].max()),
                        "frequency": class_speed / peak_wl, "section_speed": class_speed}
        _save_tf(fig, ax, out / "transfer_function_classes.png", "|H| per passage of the class (-)",
                 "transfer function per traffic class (iteration 1)", 7)
        growth = summary.get("class_spread", {}).get("growth")
        if growth:
            _class_growth_figure(growth, out / "growth_classes.png")

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    volumes = summary.get("wear_volume", {})
    a1.bar([f"wheelset {w}" for w in volumes], [v * 1e9 for v in volumes.values()])
    a1.set_ylabel("worn volume over the section (mm^3)")
    last = read_wear(rundir.wear_file(n))
    for key in sorted(k for k in last if k.startswith("wheelset")):
        a2.plot(last["u"] * 1e3, last[key].mean(axis=0) * 1e9, label=f"{key} (one passage)")
    a2.set_xlabel("rail profile coordinate u (mm, + field side)")
    a2.set_ylabel("mean wear depth per passage (nm)")
    a2.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "wear.png")
    plt.close(fig)

    summary["figures"] = [str(out / f) for f in ("rail_surface.png", "spectra.png", "transfer_function.png",
                                                 "wear.png", "transfer_function_classes.png", "growth_classes.png")
                          if (out / f).is_file() and (classes or "classes" not in f)]
    atomic_write_json(out / "summary.json", summary)
    return summary
