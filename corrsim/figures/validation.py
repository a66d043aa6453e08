"""Figures of ``corrsim validate`` (matplotlib, imported here only): :mod:`corrsim.studies.validate` computes, this draws.

Each figure is named after the thesis figure it re-draws (``fig4_2_forces.png`` ...). Forces in kN, lengths in
mm or cm on the axes; the data stay in SI units.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from corrsim.figures.modes import mode_shapes_figure
from corrsim.figures.canvas import figure_axes, wavelength_axis, write_figure
from corrsim.figures.report import tf_figure

_STYLE = {0.2: "-", 0.3: "-.", 0.4: ":", 0.6: "--"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _sides(study):
    low = ("left", "right")[study.low_side]
    high = ("left", "right")[1 - study.low_side]
    return {"low": low, "high": high}


def _low_rail(histories: dict, low: str):
    """(mu, colour, "leading" or "trailing", rows sorted by position) of the first two wheelsets' low-rail
    wheel, per friction."""
    for mu, h in histories.items():
        for w, colour in ((1, "C0"), (2, "C2")):
            yield mu, colour, "leading" if w == 1 else "trailing", h[(h.wheelset == w) & (h.side == low)].sort_values("s")


def curving_figures(out: Path, histories: dict, study, steady: dict | None = None) -> dict:
    """Figs. 4.2-4.5 written into ``out``: forces, creepages, contact positions on the low rail and yaw along the
    track, mu 0.2 and 0.6, leading and trailing wheelset of the leading bogie; returns {name: path}."""
    return {"fig4_2_forces": write_figure(forces_figure(histories, study), out / "fig4_2_forces.png"),
            "fig4_3_creepages": write_figure(creepages_figure(histories, study), out / "fig4_3_creepages.png"),
            "fig4_4_contact_position": write_figure(contact_position_figure(histories, study),
                                                    out / "fig4_4_contact_position.png"),
            "fig4_5_yaw": write_figure(yaw_figure(histories, study, steady), out / "fig4_5_yaw.png")}


def _finish(fig, axes, title: str) -> None:
    """Grid every panel; the title over the figure (several panels) or over its one panel; tight layout."""
    panels = list(np.asarray(axes, dtype=object).flat)
    for ax in panels:
        ax.grid(True, lw=0.3)
    if len(panels) > 1:
        fig.suptitle(title, fontsize=10)
    else:
        panels[0].set_title(title, fontsize=10)
    fig.tight_layout()


def forces_figure(histories: dict, study, axes=None):
    """Fig. 4.2: normal and resultant tangential force on the low and the high rail along the track, leading
    (top) and trailing axle, for each friction of ``histories`` ({mu: run-in contact history}). ``axes``: 2 x 2
    axes or None; returns the figure."""
    sides = _sides(study)
    fig, axes = figure_axes(axes, (11, 7), 2, 2, sharex=True)
    for row, w in enumerate((1, 2)):
        for mu, h in histories.items():
            for rail, colour in (("low", "C0"), ("high", "C3")):
                r = h[(h.wheelset == w) & (h.side == sides[rail])].sort_values("s")
                axes[row, 0].plot(r.s, r.normal_force / 1e3, _STYLE[mu], color=colour, lw=0.8,
                                  label=f"mu {mu} {rail} rail")
                axes[row, 1].plot(r.s, r.tangential_force / 1e3, _STYLE[mu], color=colour, lw=0.8)
        axes[row, 0].set_ylabel(f"{'leading' if w == 1 else 'trailing'} axle: normal force (kN)")
        axes[row, 1].set_ylabel("resultant tangential force (kN)")
    axes[0, 0].legend(fontsize=7)
    for ax in axes[1]:
        ax.set_xlabel("track position of the wheelset (m)")
    _finish(fig, axes, "fig. 4.2: wheel-rail forces, leading bogie, 30 km/h")
    return fig


def creepages_figure(histories: dict, study, axes=None):
    """Fig. 4.3: longitudinal and lateral creepage on the low rail along the track. ``axes``: two axes or None;
    returns the figure."""
    fig, axes = figure_axes(axes, (11, 4), 1, 2)
    for mu, colour, word, r in _low_rail(histories, _sides(study)["low"]):
        axes[0].plot(r.s, r.xi, _STYLE[mu], color=colour, lw=0.8, label=f"mu {mu} {word}")
        axes[1].plot(r.s, r.eta, _STYLE[mu], color=colour, lw=0.8, label=f"mu {mu} {word}")
    axes[0].set_ylabel("longitudinal creepage (-, + travelling direction)")
    axes[1].set_ylabel("lateral creepage (-, + field side)")
    for ax in axes:
        ax.set_xlabel("track position (m)")
    axes[0].legend(fontsize=7)
    _finish(fig, axes, "fig. 4.3: creepages on the low rail")
    return fig


def contact_position_figure(histories: dict, study, ax=None):
    """Fig. 4.4: the contact point's position across the low rail along the track; returns the figure."""
    fig, ax = figure_axes(ax, (7, 4))
    for mu, colour, word, r in _low_rail(histories, _sides(study)["low"]):
        ax.plot(r.s, r.u * 1e3, _STYLE[mu], color=colour, lw=0.8, label=f"mu {mu} {word}")
    ax.set_xlabel("track position (m)")
    ax.set_ylabel("contact position on the low rail u (mm, + field side)")
    ax.legend(fontsize=7)
    _finish(fig, ax, "fig. 4.4: lateral contact position, low rail")
    return fig


def yaw_figure(histories: dict, study, steady: dict | None = None, ax=None):
    """Fig. 4.5: the under-steering yaw of the leading bogie's wheelsets along the track, with the bogie
    frame's at the end of the run-in (``steady``); returns the figure."""
    turn = 1.0 if study.config.track.direction == "left" else -1.0
    fig, ax = figure_axes(ax, (7, 4))
    for mu, colour, word, r in _low_rail(histories, _sides(study)["low"]):
        ax.plot(r.s, -turn * r.yaw * 1e3, _STYLE[mu], color=colour, lw=0.8, label=f"mu {mu} wheelset {word}")
    for mu in histories:
        if steady and mu in steady and "bogie1_under_steering_yaw" in steady[mu]:
            ax.plot([186.0], [steady[mu]["bogie1_under_steering_yaw"] * 1e3], "k^" if mu == 0.2 else "kv",
                    label=f"mu {mu} bogie frame (end of run-in)")
    ax.set_xlabel("track position (m)")
    ax.set_ylabel("under-steering yaw (mrad)")
    ax.legend(fontsize=7)
    _finish(fig, ax, "fig. 4.5: yaw of the leading bogie's wheelsets and frame")
    return fig


_GROUPS = (("leading wheelset, rigid motion", "C0"), ("leading wheelset, symmetric bending", "C1"),
           ("leading wheelset, antisymmetric bending", "C2"), ("leading wheelset, other flexible", "C8"),
           ("track under it, vertical", "C3"), ("track under it, lateral", "C4"), ("rest of the system", "0.8"))


def _group_of(name: str) -> str:
    if name.startswith("wheelset1 "):
        rest = name[len("wheelset1 "):]
        if rest in ("x", "y", "z", "roll", "spin/pitch", "yaw"):
            return _GROUPS[0][0]
        if "antisymmetric bending" in rest:
            return _GROUPS[2][0]
        if "symmetric bending" in rest:
            return _GROUPS[1][0]
        return _GROUPS[3][0]
    if name == "track1 vertical":
        return _GROUPS[4][0]
    if name == "track1 lateral":
        return _GROUPS[5][0]
    return _GROUPS[6][0]


def _shown_modes(modes: list, lowest: float) -> list:
    """The modes of the leading wheelset's subsystem (at least :data:`corrsim.analysis.modes.MIN_OWN_ENERGY` of
    their energy in the wheelset and its track) from ``lowest`` (Hz) up, in order."""
    from corrsim.analysis.modes import MIN_OWN_ENERGY, own_energy

    return [m for m in modes if m["frequency"] >= lowest and own_energy(m, 1) >= MIN_OWN_ENERGY]


def modes_figure(modes: list, title: str, n: int = 8, ax=None):
    """Figs. 4.6-4.7 as the composition of the lowest ``n`` coupled modes above 30 Hz of the leading wheelset
    and its track (at least 30 % of their energy there): kinetic-energy shares of the wheelset (rigid motion,
    bending) and its track, per mode, with the mode's share in the wheelset's low-rail normal receptance. Draws on
    ``ax`` (a new figure when None); returns the figure."""
    _plt()                 # the Agg backend
    shown = _shown_modes(modes, 30.0)[:n]
    fig, ax = figure_axes(ax, (9, 0.5 * len(shown) + 1.6))
    for i, m in enumerate(shown):
        parts = {}
        for g, e in m["energy"].items():
            parts[_group_of(g)] = parts.get(_group_of(g), 0.0) + e
        left = 0.0
        for name, colour in _GROUPS:
            width = parts.get(name, 0.0)
            ax.barh(i, width, left=left, color=colour, label=name if i == 0 else None)
            left += width
        ax.text(1.01, i, f"{m['frequency']:.1f} Hz, zeta {m['damping_ratio']:.3f}, share {m['contact_share']:.3f}",
                va="center", fontsize=7)
    ax.set_yticks(range(len(shown)))
    ax.set_yticklabels([f"{m['frequency']:.0f} Hz" for m in shown])
    ax.invert_yaxis()
    ax.set_xlim(0, 1)
    ax.set_xlabel("share of the mode's kinetic energy")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=6, loc="lower center", bbox_to_anchor=(0.5, 1.08), ncol=4)
    fig.tight_layout()
    return fig


def kalker_figure(result: dict, study, figure: str, axes=None):
    """Figs. 4.8-4.10: (a) pressure integrated along the rolling direction, Kalker on the true surfaces against
    the dynamics' Hertz ellipse(s), the rail profile outlined; (b) wear depth of one passage across the rail.
    ``axes``: two axes, or None for a new figure; returns the figure."""
    _plt()                 # the Agg backend
    u = result["u"] * 1e3
    fig, (a, b) = figure_axes(axes, (11, 4), 1, 2)
    a.plot(u, result["q_kalker"] / 1e3, "C0-", label="Kalker (variational, 1 mm grid)")
    a.plot(u, result["q_hertz"] / 1e3, "C3--", label="Hertz (dynamics)")
    a.set_xlabel("rail profile coordinate u (mm, + field side)")
    a.set_ylabel("pressure integrated along x (kN/m)")
    a.legend(fontsize=7, loc="upper left")
    twin = a.twinx()
    rail = study.rails[study.studied_side]
    uu = np.linspace(u.min(), u.max(), 200) / 1e3
    inside = (uu >= rail.lateral_min) & (uu <= rail.lateral_max)
    twin.plot(uu[inside] * 1e3, rail.height(uu[inside]) * 1e3, "k-", lw=0.6)
    twin.set_ylabel("rail profile height (mm)", fontsize=7)
    b.plot(u, result["wear_depth"] * 1e9, "C0-")
    b.set_xlabel("rail profile coordinate u (mm, + field side)")
    b.set_ylabel("wear depth per passage (nm)")
    fig.suptitle(f"fig. {figure}: trailing wheelset, low rail, {result['position']:.0f} m, mu 0.2 "
                 f"(N {result['normal_force'] / 1e3:.1f} kN, {result['patches']} Hertz patch(es))", fontsize=9)
    for ax in (a, b):
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    return fig


def long_term_figures(out: Path, long_term: dict) -> dict:
    """Fig. 4.16: the reference run's own report figures (rail after 0, 5, 10, 15, 20 iterations; spectra) and
    the shift of the dominant band per iteration."""
    from corrsim.figures.report import make_report

    run = Path(long_term["run"])
    make_report(run)
    paths = {}
    for name, source in (("fig4_16a_rail", "rail_surface.png"), ("fig4_16b_spectra", "spectra.png")):
        paths[name] = out / f"{name}.png"
        shutil.copyfile(run / "report" / source, paths[name])
    paths["fig4_16c_translation"] = write_figure(translation_figure(long_term), out / "fig4_16c_translation.png")
    return paths


def translation_figure(long_term: dict, ax=None):
    """Fig. 4.16: the shift of the dominant band per iteration (mm, + travelling direction). Draws on ``ax`` (a
    new figure when None); returns the figure."""
    _plt()                 # the Agg backend
    fig, ax = figure_axes(ax, (7, 3.5))
    shifts = np.asarray(long_term["shifts"]) * 1e3
    ax.bar(np.arange(1, shifts.size + 1), shifts)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("iteration")
    ax.set_ylabel("shift (mm, + travelling direction)")
    ax.set_title(f"fig. 4.16: translation of the {long_term['wavelength'] * 100:.1f} cm band per iteration",
                 fontsize=9)
    fig.tight_layout()
    return fig


def phase_split_figure(phase_split: dict):
    """The phase of H of each wheelset (flexible, mu 0.6) beside its parts: the normal force's response to R,
    a steady contact's H, and what the Kalker re-evaluation adds (:func:`corrsim.studies.validate.measures.
    phase_split_of`). One panel per wheelset; returns the figure."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(phase_split), figsize=(5.5 * len(phase_split), 4), squeeze=False)
    for ax, (w, entry) in zip(axes[0], sorted(phase_split.items())):
        wl = np.array([b["wavelength"] for b in entry["bands"]]) * 100
        for key, label, style in (("h", "H = dZ / R", "k-o"), ("normal_force", "N / R (dynamics)", "C0-"),
                                  ("eta", "eta / R (dynamics)", "C2:"),
                                  ("steady", "H of a steady contact", "C1--"),
                                  ("contact", "H / H_steady (contact)", "C3-")):
            ax.semilogx(wl, [b[key]["phase_deg"] for b in entry["bands"]], style, ms=3, lw=1, label=label)
        ax.axhline(90.0, color="0.6", lw=0.6)
        ax.axhline(-90.0, color="0.6", lw=0.6)
        ax.set_xlabel("wavelength (cm)")
        ax.set_ylabel("phase (deg); beyond +/-90 the band grows")
        ax.set_ylim(-180, 180)
        wavelength_axis(ax)
        ax.set_xlim(21, 3)
        ax.set_title(f"wheelset {w}: phase of H and its parts", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def draw_all(out: Path, histories: dict, study_of, modes: dict, kalker: dict, tfs: dict,
             long_term: dict | None = None, steady: dict | None = None, phase_split: dict | None = None) -> dict:
    """Every figure of the validation; returns {name: path (str)}."""
    out = Path(out)
    paths = curving_figures(out, histories, study_of, steady)
    paths["fig4_6_modes_rigid"] = write_figure(
        modes_figure(modes["rigid_mu0.6"], "fig. 4.6: coupled modes, rigid wheelsets, mu 0.6 (energy composition)",
                     n=6), out / "fig4_6_modes_rigid.png")
    paths["fig4_7_modes_flexible"] = write_figure(
        modes_figure(modes["flexible_mu0.6"], "fig. 4.7: coupled modes, flexible wheelsets, mu 0.6 (energy "
                     "composition)", n=12), out / "fig4_7_modes_flexible.png")
    for name, key, n, what in (("fig4_6_mode_shapes", "rigid_mu0.6", 6, "rigid"),
                               ("fig4_7_mode_shapes", "flexible_mu0.6", 6, "flexible")):
        shown = [m for m in _shown_modes(modes[key], 30.0) if m.get("axle")][:n]
        if shown:                  # the shapes (modes.json of this corrsim; an older one has compositions only)
            paths[name] = write_figure(mode_shapes_figure(shown, f"fig. {name[3:6].replace('_', '.')}: coupled "
                                                                 f"modes of the leading wheelset, {what} "
                                                                 "wheelsets, mu 0.6, as shapes"),
                                       out / f"{name}.png")
    for figure, position in zip(("4.8", "4.9", "4.10"), sorted(kalker)):
        name = f"fig{figure.replace('.', '_')}_kalker_{position:.0f}m"
        paths[name] = write_figure(kalker_figure(kalker[position], study_of, figure), out / f"{name}.png")
    f06, r06 = tfs["flexible_mu0.6"], tfs["rigid_mu0.6"]
    paths["fig4_11_tf"] = tf_figure(out / "fig4_11_tf.png", [("leading", f06[1], "C0-"), ("trailing", f06[2], "C2-")],
                                    "fig. 4.11: TF, flexible wheelsets, mu 0.6 (peak: frequency, tied mode)",
                                    annotate=True)
    paths["fig4_12_tf_flexible_rigid"] = tf_figure(
        out / "fig4_12_tf_flexible_rigid.png",
        [("leading flexible", f06[1], "C0-"), ("trailing flexible", f06[2], "C2-"),
         ("leading rigid", r06[1], "C0--"), ("trailing rigid", r06[2], "C2--")],
        "fig. 4.12: TF, flexible against rigid wheelsets, mu 0.6")
    paths["fig4_13_tf_leading"] = tf_figure(out / "fig4_13_tf_leading.png",
                                            [("flexible", f06[1], "C0-"), ("rigid", r06[1], "C3--")],
                                            "fig. 4.13: TF of the leading wheelset, mu 0.6", annotate=True)
    for figure, w, word in (("4_14", 1, "leading"), ("4_15", 2, "trailing")):
        curves = [(f"mu {mu}", tfs[f"flexible_mu{mu:g}"][w], f"C{k}{_STYLE[mu]}")
                  for k, mu in enumerate((0.2, 0.3, 0.4, 0.6))]
        paths[f"fig{figure}_tf_friction_{word}"] = tf_figure(out / f"fig{figure}_tf_friction_{word}.png", curves,
                                                             f"fig. {figure.replace('_', '.')}: TF of the {word} "
                                                             "wheelset against friction, flexible")
    if phase_split:
        paths["phase_split"] = write_figure(phase_split_figure(phase_split), out / "phase_split.png")
    if long_term is not None:
        paths.update(long_term_figures(out, long_term))
    return {k: str(v) for k, v in paths.items()}
