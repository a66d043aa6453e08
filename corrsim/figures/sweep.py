"""The map of ``corrsim report SWEEP_DIR`` (matplotlib, imported here only): :mod:`corrsim.studies.sweep` computes,
this draws."""

from __future__ import annotations


import numpy as np

from corrsim.figures.canvas import figure_axes

# wavelengths (m) marked on the colour scale: the thesis' dominant 4 cm after 40,000 passages, and the measured
# corrugation of its section 4.1 (5 and 10 cm; earlier campaigns 4.5-5 and 8 cm)
MARKED_WAVELENGTHS = {0.04: "thesis 4 cm", 0.05: "field 5 cm", 0.08: "field 8 cm", 0.10: "field 10 cm"}
# the two groups of wavelengths a cell's outline marks (m): 4-5 cm (the thesis' and the short field wavelength)
# and 8-10 cm (the long field wavelength); a 1/12-octave band counts when its centre lies within half a band
HALF_BAND = 2.0 ** (1.0 / 24.0)
OUTLINED = (((0.04 / HALF_BAND, 0.05 * HALF_BAND), "red", "4-5 cm"),
            ((0.08 / HALF_BAND, 0.10 * HALF_BAND), "white", "8-10 cm"))


def _axis_values(rows, name):
    values = sorted({r[name] for r in rows if isinstance(r.get(name), (int, float))})
    return values


def sweep_map_figure(summary: dict, ax=None):
    """A sweep over two parameters (``sweep_summary.json``'s content) as a grid of cells, each coloured by the
    leading wheelset's fastest-growing wavelength (log scale, the thesis' and the field's wavelengths marked on
    the colour bar) and labelled with it and its growth per iteration (dB); failed or missing runs blank. Draws on
    ``ax`` (a new figure when None); returns the figure."""
    from matplotlib.colors import LogNorm

    xname, yname = summary["parameters"]
    rows = [r for r in summary["runs"] if r.get("ok")]
    xs, ys = _axis_values(summary["runs"], xname), _axis_values(summary["runs"], yname)
    wavelength = np.full((len(ys), len(xs)), np.nan)
    growth = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        if r.get(xname) in xs and r.get(yname) in ys:
            i, j = ys.index(r[yname]), xs.index(r[xname])
            wavelength[i, j], growth[i, j] = r["fastest_band_wavelength"], r["fastest_band_growth_db"]
    fig, ax = figure_axes(ax, (7.5, 5.2))
    norm = LogNorm(vmin=0.02, vmax=0.32)
    image = ax.imshow(wavelength, origin="lower", cmap="viridis", norm=norm, aspect="auto")
    from matplotlib.patches import Rectangle

    for i in range(len(ys)):
        for j in range(len(xs)):
            if np.isfinite(wavelength[i, j]):
                ax.text(j, i, f"{wavelength[i, j] * 100:.1f} cm\n{growth[i, j]:+.2f} dB", ha="center",
                        va="center", fontsize=8, color="white" if wavelength[i, j] < 0.08 else "black")
                for (low, high), colour, _ in OUTLINED:
                    if low <= wavelength[i, j] <= high:
                        ax.add_patch(Rectangle((j - 0.46, i - 0.46), 0.92, 0.92, fill=False, lw=2.0, ec=colour))
    ax.set_xticks(range(len(xs)))
    ax.set_xticklabels([f"{v:.3g}" for v in xs])
    ax.set_yticks(range(len(ys)))
    ax.set_yticklabels([f"{v:.3g}" for v in ys])
    ax.set_xlabel(xname)
    ax.set_ylabel(yname)
    from matplotlib.ticker import NullFormatter, NullLocator

    bar = fig.colorbar(image, ax=ax)
    bar.ax.yaxis.set_minor_locator(NullLocator())
    bar.ax.yaxis.set_minor_formatter(NullFormatter())
    bar.set_ticks(list(MARKED_WAVELENGTHS))
    bar.set_ticklabels(list(MARKED_WAVELENGTHS.values()))
    bar.set_label("fastest-growing wavelength, leading wheelset")
    ax.set_title("fastest-growing band after one iteration (growth per iteration); outlined: "
                 + ", ".join(f"{name} ({colour})" for _, colour, name in OUTLINED), fontsize=9)
    fig.tight_layout()
    return fig
