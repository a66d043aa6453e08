"""The Markdown report of ``corrsim validate`` (``report.md``).
"""

from __future__ import annotations

import math
from pathlib import Path


def phase_split_markdown(phase_split: dict) -> list:
    """Report lines: per wheelset the table of :func:`phase_split_of` (flexible, mu 0.6, first iteration)."""
    lines = ["", "## The phase of H split into the dynamics' and the contact's parts (flexible, mu 0.6)", "",
             "Per 1/12-octave band: H = dZ / R; the normal force's and the creepages' response to R; H of a "
             "steady contact (Archard on the creep forces' frictional work per unit travel, put at the contact "
             "point, scaled to the same mean wear); and what the Kalker re-evaluation adds, H / H_steady, with "
             "its phase as a shift of the wear behind the contact point (mm; + towards the trailing edge).", ""]
    for w, entry in sorted(phase_split.items()):
        lines += [f"Wheelset {w}: running band u = {1e3 * entry['band_u']:.1f} mm, mean semi-axis a = "
                  f"{1e3 * entry['semi_axis_a']:.1f} mm.", "",
                  "| wavelength (cm) | \\|H\\| | phase H | \\|N/R\\| (MN/m) | phase N | phase xi | phase eta | "
                  "phase H_steady | \\|H/H_steady\\| | phase H/H_steady | shift (mm) |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for b in entry["bands"]:
            lines.append(f"| {100 * b['wavelength']:.1f} | {b['h']['magnitude']:.2e} | {b['h']['phase_deg']:+.0f} | "
                         f"{b['normal_force']['magnitude'] / 1e6:.2f} | {b['normal_force']['phase_deg']:+.0f} | "
                         f"{b['xi']['phase_deg']:+.0f} | {b['eta']['phase_deg']:+.0f} | "
                         f"{b['steady']['phase_deg']:+.0f} | {b['contact']['magnitude']:.2f} | "
                         f"{b['contact']['phase_deg']:+.0f} | {b['contact_shift_mm']:+.1f} |")
        lines.append("")
    return lines


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def report_markdown(summary: dict) -> str:
    """``report.md``: the statements table, the TF peaks and the figures."""
    mark = {True: "yes", False: "**no**", None: "n/a"}
    lines = ["# corrsim against the thesis, chapter 4", "",
             f"{'Quick validation (without the 40,000-passage run)' if summary['quick'] else 'Full validation'}: "
             f"{summary['holds']} of {summary['assessed']} assessed statements hold. Wall time of this call "
             f"{summary['wall_time_s'] / 60:.1f} min.", "",
             "Each row's criterion was set before the runs it is judged on, except where the last column says "
             "*added after the runs*.", "",
             "| fig. | statement | thesis | corrsim | criterion | holds | set |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {_cell(s['figure'])} | {_cell(s['statement'])} | {_cell(s['thesis'])} | {_cell(s['corrsim'])} | "
              f"{_cell(s.get('criterion', ''))} | {mark[s['holds']]} | "
              f"{'*added after the runs*' if s.get('added_after_runs') else 'before the runs'} |"
              for s in summary["statements"]]
    lines += ["", "## Transfer-function peaks (1/12-octave bands, largest first)", "",
              "Each peak: wavelength (frequency), |H|, the phase of H, the growth of that band in one iteration "
              "from this wheelset's wear alone (20 log10 \\|1 - N H\\|, N passages per iteration: it grows where "
              "cos(phase) < N\\|H\\|/2, so for N\\|H\\| << 1 a phase within about +/-90 degrees wears the band "
              "down), and the coupled mode it is tied to.", "",
              "| case | peaks: wavelength (frequency) \\|H\\|, phase, growth per iteration -> coupled mode |",
              "|---|---|"]
    def growth(p):
        return f", {math.degrees(p['phase']):+.0f} deg, {p['growth_db']:+.2f} dB" if "phase" in p else ""

    for key, entry in summary["transfer_functions"].items():
        peaks = "; ".join(f"{p['wavelength'] * 100:.1f} cm ({p['frequency']:.0f} Hz) {p['magnitude']:.2e}"
                          + growth(p) + (f" -> {p['coupled_mode']:.1f} Hz" if p["coupled_mode"] else "")
                          for p in entry["peaks"])
        lines.append(f"| {key} | {peaks or 'none'} |")
    if summary.get("phase_split"):
        lines += phase_split_markdown(summary["phase_split"])
    lines += ["", "## Figures", ""]
    for name, path in summary["figures"].items():
        lines += [f"### {name}", "", f"![{name}]({Path(path).name})", ""]
    return "\n".join(lines) + "\n"
