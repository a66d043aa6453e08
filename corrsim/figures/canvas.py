"""What every figure of ``corrsim`` shares: the axes a ``*_figure(result, ax=None)`` function draws on, the
writer of a finished figure (PNG, atomically) and the wavelength axis of the spectra and transfer functions."""

from __future__ import annotations

from pathlib import Path

import numpy as np


def figure_axes(ax, figsize, nrows: int = 1, ncols: int = 1, **kwargs):
    """(figure, axes) to draw on: ``ax`` (one axes, or several) and the figure that owns them, or a new figure's
    ``nrows`` x ``ncols`` axes (``figsize`` inches; ``kwargs`` to :func:`matplotlib.pyplot.subplots`) when ``ax``
    is None."""
    if ax is None:
        import matplotlib.pyplot as plt

        return plt.subplots(nrows, ncols, figsize=figsize, **kwargs)
    return np.asarray(ax, dtype=object).flat[0].figure, ax


def save_figure(fig, path: Path) -> None:
    """Write a matplotlib figure as a PNG (120 dpi), atomically."""
    from corrsim.store import atomic_write

    atomic_write(path, lambda fh: fig.savefig(fh, dpi=120, format="png"))


def write_figure(fig, path: Path) -> Path:
    """Write a figure that a ``*_figure`` function drew (:func:`save_figure`), close it, return ``path``."""
    import matplotlib.pyplot as plt

    save_figure(fig, path)
    plt.close(fig)
    return path


def wavelength_axis(ax) -> None:
    """Readable cm ticks on a log wavelength axis, long wavelengths on the left (as in the thesis)."""
    from matplotlib.ticker import NullFormatter

    ticks = [2, 3.15, 5, 8, 12.5, 20, 31.5, 50]
    ax.set_xticks(ticks)
    ax.set_xticklabels([f"{t:g}" for t in ticks])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.invert_xaxis()
