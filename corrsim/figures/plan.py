"""The figure of ``corrsim plan`` (matplotlib, imported here only): :mod:`corrsim.analysis.plan` computes, this draws."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from corrsim.figures.canvas import figure_axes


def plan_figure(result: dict, ax=None):
    """The figure of a plan (``plan.json``'s content): for one run, the criterion's measure per iteration, the
    fit (if extrapolated) up to the crossing, the limit; for a sweep, the passages to the limit per run. Draws on
    ``ax`` (a new figure when None); returns the figure."""

    fig, ax = figure_axes(ax, (7, 4.2))
    if "rows" in result:
        labels = [",".join(f"{k}={r[k]:g}" for k in ("friction", "speed", "passes_per_iteration", "seed")
                           if k in r and isinstance(r[k], (int, float))) or Path(r["run"]).name for r in result["rows"]]
        reached = [r.get("reached", True) for r in result["rows"]]
        # a run that does not reach the limit stands at its horizon, hatched: "at least this many"
        values = [r["passages"] if ok else r["horizon_passages"] for r, ok in zip(result["rows"], reached)]
        errors = [[r["passages"] - r["passages_range"][0] if ok else 0.0 for r, ok in zip(result["rows"], reached)],
                  [r["passages_range"][1] - r["passages"] if ok else 0.0 for r, ok in zip(result["rows"], reached)]]
        bars = ax.bar(labels, values, yerr=errors, capsize=4,
                      color=["0.85" if not ok else "C1" if r["method"] == "extrapolated" else "C0"
                             for r, ok in zip(result["rows"], reached)])
        for bar, ok in zip(bars, reached):
            if not ok:
                bar.set_hatch("//")
        ax.set_ylabel("passages to the limit")
        ax.set_title(f"{result['criterion']} (orange: extrapolated; hatched: not reached within the horizon)",
                     fontsize=9)
    else:
        h = result["history"]
        n = np.asarray(h["passes"], dtype=float)
        y = np.asarray(h["measure"], dtype=float)
        scale = 1e6 if h["log_fit"] else 1.0
        ax.plot(n, y * scale, "o-", label="run")
        fit = result["fit"]
        if result["method"] == "extrapolated" and fit:
            nn = np.linspace(n[-fit["iterations"]], result["passages"], 50)
            line = fit["intercept"] + fit["slope_per_passage"] * nn
            ax.plot(nn, (np.exp(line) if h["log_fit"] else line) * scale, "C1--",
                    label=f"fit over the last {fit['iterations']} iterations")
        ax.axhline(h["target"] * scale, color="k", lw=0.8, label="limit")
        if result.get("reached", True):
            ax.axvline(result["passages"], color="C3", lw=0.8,
                       label=f"{result['passages']:.3g} passages ({result['method']})")
            lo, hi = result["passages_range"]
            if hi > lo:
                ax.axvspan(lo, hi, color="C3", alpha=0.15)
        else:
            ax.axvline(result["horizon_passages"], color="0.5", lw=0.8, ls="--",
                       label=f"not reached within {result['horizon_passages']:.3g} passages")
        if h["log_fit"]:
            ax.set_yscale("log")
        ax.set_xlabel("passages")
        band = f", band {result['wavelength'] * 100:.1f} cm" if result.get("wavelength") else ""
        ax.set_ylabel("peak-to-peak depth (um)" if h["log_fit"] else f"1/3-octave level (dB re 1 um){band}")
        ax.set_title(result["criterion"], fontsize=9)
        ax.legend(fontsize=7)
    ax.grid(True, lw=0.3)
    fig.tight_layout()
    return fig
