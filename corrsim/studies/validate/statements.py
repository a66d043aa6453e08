"""The verdicts of ``corrsim validate`` on the thesis' curving (figs. 4.2-4.5), coupled modes (figs.
4.6-4.7), Kalker contacts (figs. 4.8-4.10) and long-term (fig. 4.16) statements, one row each with its criterion.
"""

from __future__ import annotations

import math

import numpy as np

from corrsim.analysis.modes import MIN_OWN_ENERGY, own_energy
from corrsim.studies.validate.criteria import (ABOUT, ABOUT_POSITION, CONFORMAL_WIDTH_RATIO, CROWN_HALF_WIDTH,
                                               DIFFERENT_PRESSURE, FLANGE_ANGLE, IN_PHASE, KALKER_POSITIONS,
                                               ROOT_ANGLE, SATURATION_SPAN, SIMILAR_PRESSURE, STEADY_RANGE,
                                               STEADY_TOLERANCE, TIE_TOLERANCE)
from corrsim.studies.validate.measures import about, in_band


# ---------------------------------------------------------------------------------------------------- statements
def row(figure, statement, thesis, corrsim, holds, criterion: str, added_after_runs: bool = False):
    """One statement: the thesis' figure and words, what corrsim found, the ``criterion`` that decides it (set
    before the runs it is judged on, unless ``added_after_runs``) and whether it holds (None: not assessed)."""
    return {"figure": figure, "statement": statement, "thesis": thesis, "corrsim": corrsim,
            "criterion": criterion, "added_after_runs": bool(added_after_runs),
            "holds": None if holds is None else bool(holds)}


def curving_statements(steady: dict, onset: dict, root_onset: dict | None = None,
                       steady_from: dict | None = None) -> list:
    """Rows for figs. 4.2-4.5 from :func:`steady_values` per friction ({0.2: ..., 0.6: ...}), the flange
    onset (and gauge-corner onset) of the leading wheelset per friction and, given, where it curves steadily
    (:func:`steady_onset`) per friction."""
    lo, hi = steady[0.2], steady[0.6]
    rows = []
    on = onset.get(0.6)
    root = root_onset or {}

    def at(v):
        return f"{v:.1f} m" if v is not None else "nowhere"

    if steady_from is not None:
        pos = {mu: steady_from.get(mu) for mu in (0.2, 0.6)}
        rows.append(row("4.2", "steady-state curving is reached in the circular curve at about 170 m",
                         '"until steady-state curving is achieved in the circular curve at approximate '
                         'longitudinal coordinate 170 m"',
                         f"leading wheelset steady from {at(pos[0.6])} (mu 0.6), {at(pos[0.2])} (mu 0.2)",
                         all(p is not None and abs(p - 170.0) <= ABOUT_POSITION for p in pos.values()),
                         f"from that position on, the leading wheelset's yaw and low-rail xi and eta (0.5 m means) "
                         f"stay within {100 * STEADY_TOLERANCE:.0f} % of their steady values ({STEADY_RANGE[0]:g}-"
                         f"{STEADY_RANGE[1]:g} m); the position lies within 170 +/- {ABOUT_POSITION:g} m at both "
                         "frictions"))
    rows.append(row("4.2", "the leading wheelset develops a flange contact on the high rail at about 110 m",
                     '"At approximate longitudinal track coordinate 110 m a flange contact is developed for the '
                     'leading wheelset"',
                     f"flange patch (> {FLANGE_ANGLE} rad) from {at(on)} (mu 0.6), {at(onset.get(0.2))} (mu 0.2); "
                     f"gauge corner / flange root (> {ROOT_ANGLE} rad) from {at(root.get(0.6))}, {at(root.get(0.2))}",
                     on is not None and abs(on - 110.0) <= ABOUT_POSITION,
                     f"the high-rail wheel's patch steeper than {FLANGE_ANGLE} rad, kept over the next 5 m, starts "
                     f"within 110 +/- {ABOUT_POSITION:g} m at mu 0.6 (was: anywhere in the transition, 100-150 m)"))
    rows.append(row("4.2", "higher friction displaces the leading wheelset further towards the high rail "
                     "(severer flange contact)", '"the flange contact is much more severe if friction is increased, '
                     'corresponding to a further displacement of the leading wheelset towards the high rail"',
                     f"{hi[1]['lateral_to_high'] * 1e3:.2f} mm (mu 0.6) vs {lo[1]['lateral_to_high'] * 1e3:.2f} mm "
                     f"towards the high rail; largest high-rail contact angle {hi[1]['high']['max_angle']:.2f} vs "
                     f"{lo[1]['high']['max_angle']:.2f} rad",
                     hi[1]["lateral_to_high"] > lo[1]["lateral_to_high"],
                     "the leading wheelset's steady lateral position towards the high rail is larger at mu 0.6 "
                     "than at mu 0.2"))
    worst = max(abs(steady[mu][1][r]["normal_force"] / steady[mu][2][r]["normal_force"] - 1)
                for mu in (0.2, 0.6) for r in ("low", "high"))
    rows.append(row("4.2", "the normal forces are relatively similar for the two axles",
                     '"the magnitudes of the forces are relatively similar for the two axles"',
                     f"leading/trailing differ by at most {100 * worst:.0f} % (low and high rail, both mu)",
                     worst <= 0.25, "steady normal forces of the leading and trailing wheelsets differ by at most "
                     "25 % on each rail at both frictions"))
    worst_mu = max(abs(hi[w][r]["normal_force"] / lo[w][r]["normal_force"] - 1) for w in (1, 2)
                   for r in ("low", "high"))
    rows.append(row("4.2", "the influence of friction on the normal forces is small",
                     '"the influence of friction coefficient on normal forces is small"',
                     f"mu 0.6 against 0.2: at most {100 * worst_mu:.0f} % (both axles, both rails)",
                     worst_mu <= 0.10, "steady normal forces at mu 0.6 and 0.2 differ by at most 10 % (both "
                     "wheelsets, both rails)"))

    def size(entry):
        return math.hypot(entry["low"]["xi"], entry["low"]["eta"])

    rows.append(row("4.3", "the leading wheelset's low-rail creepages exceed the trailing's",
                     '"the creepages for the leading wheelset on the low rail exceeds those obtained for the '
                     'trailing wheelset"',
                     "; ".join(f"mu {mu}: |(xi, eta)| {size(steady[mu][1]):.4f} vs {size(steady[mu][2]):.4f}"
                               for mu in (0.2, 0.6)),
                     all(size(steady[mu][1]) > size(steady[mu][2]) for mu in (0.2, 0.6)),
                     "|(xi, eta)| of the steady low-rail contact larger for the leading wheelset at both frictions"))
    rows.append(row("4.3", "higher friction reduces the leading wheelset's low-rail longitudinal creepage",
                     '"an increased friction will reduce longitudinal creepage"',
                     f"xi {hi[1]['low']['xi']:.4f} (mu 0.6) vs {lo[1]['low']['xi']:.4f} (mu 0.2)",
                     hi[1]["low"]["xi"] < lo[1]["low"]["xi"], "steady low-rail xi (thesis signs) lower at mu 0.6"))
    rows.append(row("4.3", "higher friction increases the leading wheelset's low-rail lateral creepage",
                     '"and increase lateral creepage"',
                     f"eta {hi[1]['low']['eta']:.4f} (mu 0.6) vs {lo[1]['low']['eta']:.4f} (mu 0.2)",
                     hi[1]["low"]["eta"] > lo[1]["low"]["eta"], "steady low-rail eta (thesis signs) higher at mu 0.6"))
    rows.append(row("4.4", "the leading wheelset's low-rail contact lies on the rail crown at both frictions",
                     '"For both levels of friction the contact position on the low rail for the leading wheelset is '
                     'seen to occur on the rail crown"',
                     f"u = {hi[1]['low']['u'] * 1e3:+.1f} mm (mu 0.6), {lo[1]['low']['u'] * 1e3:+.1f} mm (mu 0.2)",
                     all(abs(steady[mu][1]["low"]["u"]) < CROWN_HALF_WIDTH for mu in (0.2, 0.6)),
                     f"the steady contact position |u| < {CROWN_HALF_WIDTH * 1e3:.0f} mm at both frictions"))
    rows.append(row("4.4", "at mu 0.2 the trailing wheelset is displaced towards the low rail, its low-rail "
                     "contact towards the gauge face", '"For friction coefficient 0.2 the trailing wheelset is '
                     'displaced towards the low rail (not shown here) corresponding to a lateral contact position '
                     'towards the rail gauge face"',
                     f"lateral {-lo[2]['lateral_to_high'] * 1e3:+.2f} mm towards the low rail, u = "
                     f"{lo[2]['low']['u'] * 1e3:+.1f} mm (mu 0.6: {hi[2]['low']['u'] * 1e3:+.1f} mm)",
                     lo[2]["lateral_to_high"] < 0 and lo[2]["low"]["u"] < -CROWN_HALF_WIDTH,
                     f"at mu 0.2 the trailing wheelset's steady lateral position is towards the low rail and its "
                     f"contact lies beyond the crown towards the gauge face (u < -{CROWN_HALF_WIDTH * 1e3:.0f} mm)"))
    rows.append(row("4.5", "the leading wheelset has a large under-steering yaw angle",
                     '"The leading wheelset has a large under-steering yaw angle"',
                     f"{hi[1]['under_steering_yaw'] * 1e3:.1f} mrad (mu 0.6), {lo[1]['under_steering_yaw'] * 1e3:.1f} "
                     "mrad (mu 0.2)", hi[1]["under_steering_yaw"] > 0.005 and lo[1]["under_steering_yaw"] > 0.005,
                     "steady under-steering yaw above 5 mrad at both frictions"))
    ratio = max(abs(steady[mu][2]["under_steering_yaw"] / steady[mu][1]["under_steering_yaw"]) for mu in (0.2, 0.6))
    rows.append(row("4.5", "the trailing wheelset steers almost radially",
                     '"the trailing wheelset has an almost radial steering position"',
                     f"{hi[2]['under_steering_yaw'] * 1e3:+.1f} mrad (mu 0.6), {lo[2]['under_steering_yaw'] * 1e3:+.1f} "
                     f"mrad (mu 0.2): at most {100 * ratio:.0f} % of the leading's", ratio < 0.3,
                     "the trailing wheelset's steady yaw at most 30 % of the leading's at both frictions"))
    if "bogie1_under_steering_yaw" in hi:
        half = [steady[mu]["bogie1_under_steering_yaw"] / steady[mu][1]["under_steering_yaw"] for mu in (0.2, 0.6)]
        rows.append(row("4.5", "the bogie frame has about half the leading wheelset's under-steering",
                         '"The bogie has about half as much under-steering as the leading wheelset"',
                         f"{half[1]:.2f} (mu 0.6), {half[0]:.2f} (mu 0.2) of the leading wheelset's",
                         all(about(h, 0.5) for h in half),
                         f"the bogie frame's steady under-steering is 0.5 +/- {100 * ABOUT:.0f} % of the leading "
                         "wheelset's at both frictions (was: 0.35-0.65)"))
        rows.append(row("4.5", "lower friction increases the yaw of the leading wheelset and of the bogie frame",
                         '"Lowering the friction increases the yaw angle of the leading wheelset and the bogie frame"',
                         f"wheelset {lo[1]['under_steering_yaw'] * 1e3:.1f} vs {hi[1]['under_steering_yaw'] * 1e3:.1f} "
                         f"mrad, frame {lo['bogie1_under_steering_yaw'] * 1e3:.1f} vs "
                         f"{hi['bogie1_under_steering_yaw'] * 1e3:.1f} mrad",
                         lo[1]["under_steering_yaw"] > hi[1]["under_steering_yaw"]
                         and lo["bogie1_under_steering_yaw"] > hi["bogie1_under_steering_yaw"],
                         "steady under-steering of the leading wheelset and of the bogie frame larger at mu 0.2"))
    return rows


def _energy(mode: dict, *needles: str) -> float:
    return sum(e for g, e in mode["energy"].items() if all(n in g for n in needles))


def _find_mode(modes: list, low: float, high: float, score) -> dict | None:
    cands = [m for m in modes if low <= m["frequency"] <= high and own_energy(m, 1) >= MIN_OWN_ENERGY]
    return max(cands, key=score) if cands else None


# the mode groups the thesis names (figs. 4.6-4.7, section 4.3.2), by their energy shares in the leading wheelset
# and its track (``corrsim modes coupled`` rows); a TF peak is "tied" to a mode of its group only
MODE_GROUPS = {
    "P2": ("wheelset, rails and sleeper on the ballast: track1 vertical + wheelset1 z >= 30 %",
           lambda m: _energy(m, "track1 vertical") + _energy(m, "wheelset1 z") >= 0.3),
    "first symmetric bending": ("the first symmetric bending >= 30 %",
                                lambda m: _energy(m, "wheelset1", "first symmetric bending") >= 0.3),
    "track lateral with the first antisymmetric bending": (
        "track1 lateral >= 20 % and the first antisymmetric bending >= 10 %",
        lambda m: _energy(m, "track1 lateral") >= 0.2 and _energy(m, "wheelset1", "first antisymmetric bending") >= 0.1),
    "rigid 185 Hz track modes": ("track1 lateral + vertical >= 30 %", lambda m: _energy(m, "track1") >= 0.3),
}


def shape_phase(mode: dict, part: str, reference: str) -> float | None:
    """Phase (deg, -180 ... 180) of ``part`` of a mode's shape against ``reference`` (names of
    :data:`models.linearise.SHAPE_POINTS`), or None where the row has no shape (older modes.json)."""
    from models.linearise import phase_difference

    shape = mode.get("shape") or {}
    if part not in shape or reference not in shape:
        return None
    return phase_difference(float(shape[part][1]), float(shape[reference][1]))


def vertical_in_phase(mode: dict) -> tuple:
    """(largest |phase| of the rails' and the sleeper's vertical displacement against the wheelset's (deg) or
    None, whether it is below :data:`IN_PHASE`)."""
    phases = [shape_phase(mode, part, "wheelset z") for part in ("rail left z", "rail right z", "sleeper z")]
    if any(ph is None for ph in phases):
        return None, False
    worst = max(abs(ph) for ph in phases)
    return worst, worst < IN_PHASE


def tie_group(frequency: float, modes: list, group: str, tolerance: float = TIE_TOLERANCE):
    """The mode of ``group`` (:data:`MODE_GROUPS`) nearest to ``frequency`` (Hz) within ``tolerance``
    (relative), or None: the mode group the thesis names for a peak, not the nearest mode of any kind."""
    test = MODE_GROUPS[group][1]
    cands = [m for m in modes if test(m) and abs(m["frequency"] / frequency - 1.0) <= tolerance]
    return min(cands, key=lambda m: abs(m["frequency"] - frequency)) if cands else None


def mode_statements(rigid: list, flexible: list) -> list:
    """Rows for figs. 4.6-4.7 from the coupled modes (``corrsim modes coupled`` rows) of the rigid and
    flexible mu 0.6 cases. Each named frequency is "about" the thesis' number: within +/- :data:`ABOUT`."""
    rows = []
    pct = f"+/- {100 * ABOUT:.0f} %"

    def desc(m, *parts):
        if m is None:
            return "no such mode with a contact share"
        shares = ", ".join(f"{p} {100 * _energy(m, *p.split('|')):.0f} %" for p in parts)
        return f"{m['frequency']:.1f} Hz, zeta {m['damping_ratio']:.3f}, share {m['contact_share']:.3f}; {shares}"

    def window(f):
        return f * (1 - ABOUT), f * (1 + ABOUT)

    def phase_text(m, worst, what):
        return "" if m is None else ("; no mode shape recorded" if worst is None
                                     else f"; {what} {worst:+.0f} deg")

    p2 = _find_mode(rigid, *window(50.0), lambda m: _energy(m, "track1 vertical") + _energy(m, "wheelset1 z"))
    worst, in_phase = vertical_in_phase(p2) if p2 is not None else (None, False)
    rows.append(row("4.6", "rigid wheelsets: P2 (wheelset, rails and sleeper in phase on the ballast)",
                     '"The so called P2 resonance, where the wheelset, rails and sleeper vibrate in phase on the '
                     'stiffness of the ballast occurs at about 50 Hz"',
                     desc(p2, "track1 vertical", "wheelset1 z")
                     + phase_text(p2, worst, "rails and sleeper against the wheelset, vertical, at most"),
                     p2 is not None and MODE_GROUPS["P2"][1](p2) and in_phase,
                     f"a rigid mode within 50 Hz {pct} with {MODE_GROUPS['P2'][0]}, and both rails' and the "
                     f"sleeper's vertical displacement within {IN_PHASE:.0f} deg of the wheelset's (the phase "
                     "criterion set after a linearisation about 179 m showed 32-34 deg)", added_after_runs=True))
    lat = _find_mode(rigid, 40.0, 150.0, lambda m: min(_energy(m, "wheelset1 y"), _energy(m, "track1 lateral")))
    apart = shape_phase(lat, "sleeper y", "wheelset y") if lat is not None else None
    opposite = apart is not None and abs(apart) > 180.0 - IN_PHASE
    rows.append(row("4.6a", "rigid: a mode of lateral wheelset and sleeper vibration in opposite directions",
                     '"an eigenmode including a lateral vibration in opposite directions of the wheelset and sleeper"',
                     desc(lat, "wheelset1 y", "track1 lateral")
                     + phase_text(lat, apart, "sleeper against the wheelset, lateral"),
                     lat is not None and min(_energy(lat, "wheelset1 y"), _energy(lat, "track1 lateral")) > 0.1
                     and opposite,
                     "a rigid mode of 40-150 Hz (below the 185 Hz modes; the thesis gives no frequency) with more "
                     "than 10 % each in wheelset1 y and track1 lateral, the sleeper's lateral displacement within "
                     f"{IN_PHASE:.0f} deg of opposite to the wheelset's (set with the P2 row's)",
                     added_after_runs=True))
    pad = _find_mode(rigid, *window(185.0), lambda m: _energy(m, "track1 lateral") * m["contact_share"])
    rows.append(row("4.6b-d", "rigid: modes with rail-pad deformation and lateral, vertical and rotational "
                     "sleeper vibration near 185 Hz", '"Eigenmodes in Figure 4.6b to 4.6d include a significant '
                     'deformation of the rail pad and lateral, vertical and rotational vibration of the sleeper"',
                     desc(pad, "track1 lateral", "track1 vertical"),
                     pad is not None and MODE_GROUPS["rigid 185 Hz track modes"][1](pad),
                     f"a rigid mode within 185 Hz {pct} (was: 160-220 Hz) with "
                     f"{MODE_GROUPS['rigid 185 Hz track modes'][0]}"))
    a = _find_mode(flexible, *window(55.0),
                   lambda m: _energy(m, "track1 vertical") + _energy(m, "wheelset1", "first symmetric bending"))
    rows.append(row("4.7a", "flexible: P2 coupled with the first symmetric bending", '"For an eigenfrequency of about '
                     '55 Hz, Figure 4.7a shows a coupled vibration corresponding to the P2 resonance in combination '
                     'with the first symmetric bending"',
                     desc(a, "track1 vertical", "wheelset1|first symmetric bending"),
                     a is not None and _energy(a, "wheelset1", "first symmetric bending") > 0.02,
                     f"a flexible mode within 55 Hz {pct} (was: 45-65 Hz) with more than 2 % first symmetric "
                     "bending"))
    b = _find_mode(flexible, *window(125.0), lambda m: _energy(m, "wheelset1", "first symmetric bending"))
    rows.append(row("4.7b", "flexible: a mode dominated by the first symmetric bending",
                     '"The first symmetric bending eigenmode is also dominant for the eigenfrequency at 125 Hz"',
                     desc(b, "wheelset1|first symmetric bending", "track1 lateral"),
                     b is not None and MODE_GROUPS["first symmetric bending"][1](b),
                     f"a flexible mode within 125 Hz {pct} (was: 110-140 Hz) with "
                     f"{MODE_GROUPS['first symmetric bending'][0]}"))
    c = _find_mode(flexible, *window(185.0), lambda m: min(_energy(m, "track1 lateral"),
                                                           _energy(m, "wheelset1", "antisymmetric bending")))
    group = "track lateral with the first antisymmetric bending"
    rows.append(row("4.7c-e", "flexible: the rigid case's 185 Hz track modes, with the first antisymmetric "
                     "bending", '"For the flexible wheelset this also involves a significant vibration of the '
                     'wheelset in its first antisymmetric bending eigenmode"',
                     desc(c, "track1 lateral", "wheelset1|first antisymmetric bending"),
                     c is not None and MODE_GROUPS[group][1](c),
                     f"a flexible mode within 185 Hz {pct} (was: 160-240 Hz) with {MODE_GROUPS[group][0]}"))
    return rows


def loaded_width(u, q, fraction: float = 0.01) -> float:
    """Width (m) across the rail head of the part of a longitudinally integrated pressure ``q(u)`` above
    ``fraction`` of its largest value."""
    u, q = np.asarray(u, dtype=float), np.asarray(q, dtype=float)
    loaded = u[q > fraction * np.max(q)] if q.size and np.max(q) > 0 else u[:0]
    return float(loaded.max() - loaded.min()) if loaded.size else 0.0


def kalker_statements(results: dict) -> list:
    """Rows for figs. 4.8-4.10 from :func:`kalker_against_hertz` at 80, 125 and 180 m."""
    r80, r125, r180 = (results[p] for p in KALKER_POSITIONS)
    most = max(r125["wear_volume_per_length"], r180["wear_volume_per_length"])
    rows = [row("4.8", "tangent track (80 m): vanishing creepages, negligible wear",
                 '"Due to the vanishing creepages on the tangent track ... the generated wear is negligible"',
                 f"wear {r80['wear_volume_per_length']:.2e} m^2 per passage, "
                 f"{100 * r80['wear_volume_per_length'] / most:.1f} % of the largest",
                 r80["wear_volume_per_length"] < 0.05 * most,
                 "the wear per passage at 80 m below 5 % of the larger of 125 m's and 180 m's")]
    for fig, r in (("4.9", r125), ("4.10", r180)):
        rows.append(row(fig, f"{r['position']:.0f} m: the wear lies in the slip area at the trailing edge",
                         '"the wear calculated for the other cases is concentrated in the slip region in the '
                         'trailing edge of the contact patch"',
                         f"{100 * r['slip_wear_share']:.0f} % in slip elements, {100 * r['trailing_wear_share']:.0f} % "
                         "behind the patch centre", r["slip_wear_share"] > 0.7 and r["trailing_wear_share"] > 0.6,
                         "more than 70 % of the wear in slip elements and more than 60 % behind the patch centre"))
    for fig, r in (("4.8", r80), ("4.9", r125)):
        rows.append(row(fig, f"{r['position']:.0f} m, non-conformal: Kalker and Hertz give similar, near-parabolic "
                         "pressure", '"For the non-conformal contacts in Figure 4.8a and 4.9a Simpack and Matlab yield '
                         'similar contact pressure distributions"',
                         f"integrated pressure differs by {100 * r['pressure_difference']:.0f} % (L1); max pressure "
                         f"{r['max_pressure'] / 1e6:.0f} vs {r['hertz_max_pressure'] / 1e6:.0f} MPa",
                         r["pressure_difference"] < SIMILAR_PRESSURE,
                         f"the longitudinally integrated pressures across the head differ by less than "
                         f"{100 * SIMILAR_PRESSURE:.0f} % (L1, relative to Hertz's): about three times the 2.8 % the "
                         "1 mm grid leaves on a Hertzian tread contact (was: below 15 %; set after the runs of "
                         "2026-12-24, tighter)"))
    rows.append(row("4.10", "180 m, close to conformal: Kalker and Hertz differ significantly",
                     '"For this non-Hertzian contact condition the difference between the models is significant"',
                     f"integrated pressure differs by {100 * r180['pressure_difference']:.0f} % (L1); max pressure "
                     f"{r180['max_pressure'] / 1e6:.0f} vs {r180['hertz_max_pressure'] / 1e6:.0f} MPa; "
                     f"{r180['patches']} Hertz patch(es), u = {r180['rail_u'] * 1e3:+.1f} mm",
                     r180["pressure_difference"] >= DIFFERENT_PRESSURE,
                     f"the integrated pressures differ by {100 * DIFFERENT_PRESSURE:.0f} % or more (L1), twice the "
                     "'similar' bound (was: 15 % or more; set after the runs of 2026-12-24, tighter)"))
    widths = {p: (loaded_width(r["u"], r["q_kalker"]), loaded_width(r["u"], r["q_hertz"]))
              for p, r in results.items() if "q_kalker" in r}
    if 180.0 in widths:
        k, h = widths[180.0]
        rows.append(row("4.10", "180 m: the trailing wheelset's low-rail contact is close to conformal",
                         '"In the circular curve the low rail contact of the trailing wheelset becomes close to '
                         'conformal"', "loaded width across the head, Kalker / Hertz: " + ", ".join(
                             f"{p:.0f} m {a * 1e3:.1f} / {b * 1e3:.1f} mm" for p, (a, b) in sorted(widths.items())),
                         h > 0 and k >= CONFORMAL_WIDTH_RATIO * h,
                         f"at 180 m Kalker's loaded width across the head (integrated pressure above 1 % of its "
                         f"largest) at least {CONFORMAL_WIDTH_RATIO:g} times the Hertz ellipse's: the gap across the "
                         "patch is flatter than the quadratic Hertz assumes"))
    return rows


def long_term_statements(summary: dict, shifts: list, wavelength: float) -> list:
    """Rows for fig. 4.16 from the reference run's final summary and the shifts of its dominant band."""
    dom = summary.get("dominant_wavelength")
    history = summary.get("growth_per_iteration_db") or [float("nan")]
    growth = history[-1]
    passes = summary.get("passes", 40000)
    rows = [row("4.16", f"after {passes:,} passages the dominant corrugation wavelength is about 4 cm",
                 '"the final rail irregularity includes a dominant wavelength of approximately 4 cm"',
                 f"{dom * 100:.1f} cm, {growth:+.1f} dB over the initial level" if dom else "none",
                 dom is not None and in_band(dom, 0.036, 0.045),
                 "the 1/3-octave band of the largest growth over the initial level lies within 3.6-4.5 cm")]
    # the field campaigns on the same curve (thesis section 4.1): largest levels at about 5 and 10 cm (2015),
    # 4.5 and 8 cm (2008); the dominant wavelength is a 1/3-octave band centre (the thesis' 4 cm row above keeps
    # the 1/12-octave width it was set with)
    rows.append(row("4.1/4.16", f"after {passes:,} passages the dominant corrugation lies at a wavelength the "
                     "field measurements on this curve show (section 4.1)", "field: 4.5-5 cm and 8-10 cm",
                     f"{dom * 100:.1f} cm" if dom else "none",
                     dom is not None and (in_band(dom, 0.045, 0.05, 3) or in_band(dom, 0.08, 0.10, 3)),
                     "the dominant 1/3-octave band reaches into 4.5-5 cm or 8-10 cm", added_after_runs=True))
    mean = float(np.mean(shifts)) if shifts else float("nan")
    rows.append(row("4.16", "the growing corrugation translates backwards against the travelling direction",
                     '"the corrugation formation at this wavelengths is also noticed to translate backwards with '
                     'respect to the travelling direction of the vehicle"',
                     f"{wavelength * 100:.1f} cm band: mean shift {mean * 1e3:+.2f} mm per iteration "
                     f"({sum(1 for s in shifts if s < 0)} of {len(shifts)} iterations backwards)",
                     bool(shifts) and mean < 0, "the dominant band's phase moves backwards on average per iteration"))
    steps = np.diff(np.concatenate([[0.0], np.asarray(history, dtype=float)]))
    n = SATURATION_SPAN
    early, late = (float(np.mean(steps[:n])), float(np.mean(steps[-n:]))) if steps.size >= 2 * n else (None, None)
    rows.append(row("4.1/2.1", "the corrugation amplitude develops towards a constant value (saturation)",
                     '"the corrugation amplitude at the corresponding wavelengths approach a constant value after less '
                     'than one year after rail grinding" (section 4.1); "the corrugation develops towards a constant '
                     'amplitude" (section 1.2, Torstensson)',
                     f"growth of the largest band per iteration: {early:+.2f} dB over the first {n}, {late:+.2f} dB "
                     f"over the last {n} iterations" if early is not None else "too few iterations",
                     None if early is None else late < early,
                     f"the mean growth per iteration of the largest-growing band over the last {n} iterations is "
                     f"below that over the first {n}"))
    return rows
