"""The figure of ``corrsim network`` (matplotlib, imported here only): :mod:`corrsim.studies.network` computes,
this draws."""

from __future__ import annotations

import numpy as np

from corrsim.figures.canvas import figure_axes


def network_figure(result: dict, ax=None):
    """The curves of a network (``network.json``'s content) ranked by days to grinding (passages where no
    passages per day are given; by growth without a limit), coloured by their dominant wavelength, and beside it
    the leading wheelset's fastest growth against the radius. A curve that does not reach the limit within its
    horizon stands at the horizon, hatched; curves that failed are listed in the title. Draws on ``ax`` (two
    axes; a new figure when None); returns the figure."""
    import matplotlib as mpl
    from matplotlib.ticker import FuncFormatter, NullFormatter

    by_name = {r["name"]: r for r in result["curves"]}
    ranked = [by_name[n] for n in result["ranking"]]
    fig, axes = figure_axes(ax, (11, max(3.5, 0.35 * len(ranked) + 1.5)), 1, 2,
                            gridspec_kw={"width_ratios": [1.4, 1]})
    left, right = axes
    wavelengths = [r.get("dominant_wavelength") for r in ranked]
    known = [w for w in wavelengths if w]
    norm = mpl.colors.LogNorm(min(known) * 0.9, max(known) * 1.1) if known else None
    cmap = mpl.colormaps["viridis"]

    def colour(w):
        return cmap(norm(w)) if norm is not None and w else "0.6"

    days = any(r.get("days_to_limit") is not None for r in ranked)
    if result.get("criterion"):
        def value(r):
            if r.get("limit_reached") is False:
                reach = r.get("horizon_passages")
                per_day = r.get("passages_per_day")
                return (reach / per_day if days and per_day else reach), False
            return (r.get("days_to_limit") if days else r.get("passages_to_limit")), True
        label = "days to the grinding limit" if days else "passages to the grinding limit"
    else:
        def value(r):
            return r.get("growth_db_per_1000"), True
        label = "fastest growth, leading wheelset (dB / 1000 passages)"
    y = np.arange(len(ranked))[::-1]
    for k, r in zip(y, ranked):
        v, reached = value(r)
        if v is None:
            continue
        bar = left.barh(k, v, color=colour(r.get("dominant_wavelength")), edgecolor="k", lw=0.4)
        if not reached:
            bar[0].set_hatch("//")
        if result.get("criterion") and r.get("limit_method") == "met by the initial rail":
            left.annotate("met by the initial rail", (0.0, k), fontsize=7, xytext=(4, -3), textcoords="offset points")
    left.set_yticks(y)
    left.set_yticklabels([f"{r['name']}  (R {r['radius']:g} m)" for r in ranked], fontsize=8)
    left.set_xlabel(label)
    left.grid(True, axis="x", lw=0.3)
    failed = [r["name"] for r in result["curves"] if r.get("status") != "complete"]
    title = (f"{result['criterion']} (hatched: not reached by the horizon)" if result.get("criterion")
             else "ranked by growth (no grinding limit given)")
    if failed:
        title += f"; not complete: {', '.join(failed[:6])}" + (" ..." if len(failed) > 6 else "")
    left.set_title(title, fontsize=9)
    for r in ranked:
        g = r.get("growth_db_per_1000")
        if g is not None:
            right.scatter(r["radius"], g, color=colour(r.get("dominant_wavelength")), edgecolor="k", lw=0.4, s=40)
            right.annotate(r["name"], (r["radius"], g), fontsize=7, xytext=(3, 3), textcoords="offset points")
    right.set_xscale("log")
    radii = [r["radius"] for r in ranked if r.get("growth_db_per_1000") is not None]
    if radii:
        ticks = [t for t in (50, 100, 150, 200, 300, 500, 700, 1000, 1500, 2000, 3000, 5000)
                 if min(radii) / 1.5 <= t <= max(radii) * 1.5]
        right.set_xticks(ticks)
        right.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        right.xaxis.set_minor_formatter(NullFormatter())
    right.set_xlabel("radius (m)")
    right.set_ylabel("fastest growth, leading wheelset\n(dB / 1000 passages)")
    right.axhline(0.0, color="k", lw=0.6)
    right.grid(True, lw=0.3)
    if norm is not None:
        bar = fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=right)
        centimetres = FuncFormatter(lambda v, _: f"{v * 100:.3g}")
        bar.ax.yaxis.set_major_formatter(centimetres)
        bar.ax.yaxis.set_minor_formatter(centimetres)
        bar.set_label("dominant wavelength (cm)")
    fig.tight_layout()
    return fig
