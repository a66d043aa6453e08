"""Figures of the kernels' results: the kernels compute, this module draws (matplotlib, imported here only).

Each ``*_figure`` function takes a result object and an optional axes and returns the figure it drew on.
"""

from __future__ import annotations

import numpy as np

from corrsim.figures.canvas import figure_axes


def _axes(ax):
    return figure_axes(ax, None)[1]


def contact_table_figure(table, ax=None):
    """Rolling radius difference (mm) over lateral shift (mm) of a :class:`contact.geometry.ContactTable`."""
    ax = _axes(ax)
    ax.plot(table.lateral_shift * 1e3, table.rolling_radius_difference * 1e3, ".-")
    ax.set_xlabel("lateral shift (mm)")
    ax.set_ylabel("r_right - r_left (mm)")
    ax.grid(True)
    return ax.figure


def kalker_result_figure(result, ax=None, quantity: str = "pressure"):
    """Colour map of ``quantity`` ("pressure" or "traction") of a :class:`contact.kalker.KalkerResult` over its
    grid, the slip area outlined in red."""
    from contact.kalker import SLIP

    ax = _axes(ax)
    g = result.grid
    val = result.pressure if quantity == "pressure" else np.hypot(result.traction_x, result.traction_y)
    ext = [(g.x0 - g.dx / 2) * 1e3, (g.x[-1] + g.dx / 2) * 1e3, (g.y0 - g.dy / 2) * 1e3, (g.y[-1] + g.dy / 2) * 1e3]
    im = ax.imshow(val.T / 1e6, origin="lower", extent=ext, aspect="equal", cmap="viridis")
    ax.contour(g.x * 1e3, g.y * 1e3, (result.state == SLIP).T.astype(float), levels=[0.5], colors="r")
    ax.figure.colorbar(im, ax=ax, label=f"{quantity} (MPa)")
    ax.set_xlabel("x, rolling direction (mm)")
    ax.set_ylabel("y (mm)")
    return ax.figure


def fastsim_result_figure(result, ax=None):
    """Tangential traction magnitude of a :class:`contact.fastsim.FastsimResult` (solved with fields) over the
    patch, the slip elements marked."""
    df = result.to_pandas()
    ax = _axes(ax)
    mag = np.hypot(df.traction_x, df.traction_y)
    sc = ax.scatter(df.x * 1e3, df.y * 1e3, c=mag / 1e6, s=8, cmap="viridis")
    slip = df.slipping.astype(bool)
    ax.scatter(df.x[slip] * 1e3, df.y[slip] * 1e3, s=2, c="r", label="slip")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_aspect("equal")
    ax.figure.colorbar(sc, ax=ax, label="|p_t| (MPa)")
    ax.legend(loc="upper right")
    return ax.figure
