"""``corrsim validate``: chapter 4 of the seed thesis re-run with corrsim, figure by figure, with a verdict.

What it runs (every run a normal, resumable ``corrsim iterate`` run directory under ``OUT/runs/``):

* one iteration (2000 passages) per case, flexible and rigid wheelsets at mu = 0.2, 0.3, 0.4 and 0.6, each
  followed by ``corrsim modes coupled`` about its run-in's end (``modes.json``): the transfer functions of
  figs. 4.11-4.15 and the coupled modes of figs. 4.6-4.7 that each peak is tied to. The two flexible cases at
  mu 0.2 and 0.6 run in from the start of the track (0 m): their run-in histories give the curving of
  figs. 4.2-4.5; the others run in from :data:`SHORT_RUN_IN_START`, well inside the tangent, to save time
  (steady curving is reached near 170 m either way);
* the Kalker re-evaluation of single contacts of the trailing wheelset at 80, 125 and 180 m, mu 0.2, against
  the Hertz ellipse of the dynamics (figs. 4.8-4.10);
* without ``quick``: the reference study, 40,000 passages (fig. 4.16), or an existing complete run of it.

Cases run on a process pool (``workers``; each run uses one process). Computation and drawing are apart: the
functions here return plain data (dicts, DataFrames), :mod:`corrsim.validation_figures` draws them. The
statements compare with what the thesis' text says of each figure (its figures carry no numbers in the text),
so most verdicts are on trends and ranges, each stated with its criterion.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .config import Config, load_config
from .errors import ConfigError
from .rail_state import LEFT
from .spectra import band_growth_db, fastest_growth
from .store import atomic_write_json, atomic_write_text

FRICTIONS = (0.2, 0.3, 0.4, 0.6)
CURVING_FRICTIONS = (0.2, 0.6)          # thesis figs. 4.2-4.5
# m: where the cases that are not needed for the curving figures start; 10 m before the transition curve (100 m),
# so the car enters the curve from straight running as the full-length cases do
SHORT_RUN_IN_START = 90.0
CURVING_RUN_IN_START = 0.0                # m: the curving figures' cases run along the thesis' whole 0-205 m
KALKER_POSITIONS = (80.0, 125.0, 180.0)  # m, thesis figs. 4.8-4.10 (tangent, transition, circular curve)
KALKER_WHEELSET = 2                      # the leading bogie's trailing wheelset, low rail, mu 0.2 (thesis 4.2.3)
STEADY_RANGE = (175.0, 186.0)            # m, wheelset position: steady curving on the smooth rail of the run-in
FLANGE_ANGLE = 0.6                       # rad, as corrsim.simulate: a steeper patch is on the flange
ROOT_ANGLE = 0.3                         # rad: a steeper patch is on the gauge corner or flange root (S1002/50E3)
CROWN_HALF_WIDTH = 0.010                 # m: the rail crown, |u| below this (50E3's head is 72 mm wide)
TIE_TOLERANCE = 0.05                     # frequency x wavelength = speed within 5 % (the criterion)
MIN_OWN_ENERGY = 0.3                     # a mode of a wheelset's subsystem: this much energy in it and its track
PEAK_PROMINENCE = math.log(1.25)         # a distinct TF peak rises 25 % above the valleys beside it


@dataclass(frozen=True)
class Case:
    """One transfer-function case: flexible or rigid wheelsets, a friction coefficient."""

    flexible: bool
    friction: float

    @property
    def key(self) -> str:
        return f"{'flexible' if self.flexible else 'rigid'}_mu{self.friction:g}"

    @property
    def full_length(self) -> bool:
        """Run in from the start of the track: the curving figures need the whole run-in."""
        return self.flexible and self.friction in CURVING_FRICTIONS


CASES = tuple(Case(flex, mu) for flex in (True, False) for mu in FRICTIONS)


def _log(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


def reference_config() -> Config:
    """The reference study (the defaults: the thesis' case)."""
    return load_config(None, {})


def case_config(base: Config, case: Case) -> Config:
    """The config of one case: the reference with the case's wheelsets and friction, one iteration, one
    process (the cases themselves run in parallel)."""
    run_in = CURVING_RUN_IN_START if case.full_length else max(base.section.run_in_start, SHORT_RUN_IN_START)
    return replace(base, study=replace(base.study, friction=case.friction, flexible=case.flexible,
                                       passes=base.study.passes_per_iteration),
                   section=replace(base.section, run_in_start=run_in, run_in="full" if case.full_length else base.section.run_in),
                   contact=replace(base.contact, workers=1))


def _run_case(job: dict) -> dict:
    """Worker: one iterate run, then its coupled modes about the run-in's end (``modes.json``)."""
    from .iterate import run_iterate
    from .modes import coupled_report
    from .study import build_study

    t0 = time.perf_counter()
    out = Path(job["out"])
    try:
        study = build_study(load_config(None, job["config"]))
        summary = run_iterate(study, out, f"corrsim validate ({job['key']})")
        if job["modes"] and not (out / "modes.json").exists():
            atomic_write_json(out / "modes.json", coupled_report(study, out / "run_in"))
        return {"key": job["key"], "ok": True, "seconds": time.perf_counter() - t0,
                "summary": {k: summary.get(k) for k in ("passes", "complete", "dominant_wavelength",
                                                        "leading_trailing_wear_ratio", "wear_volume")}}
    except Exception as exc:           # one failed case must not lose the others
        return {"key": job["key"], "ok": False, "seconds": time.perf_counter() - t0,
                "error": (str(exc).splitlines() or [repr(exc)])[0]}


def check_reference_run(path, base: Config) -> Path:
    """An existing run directory of the complete reference study (same results-relevant config), or an error."""
    from .rundir import RunDirectory, _results_relevant

    path = Path(path)
    run = RunDirectory(path)
    if not run.config_file.is_file():
        raise ConfigError(f"--reference-run {path}: not a corrsim iterate run directory (no config.toml)")
    try:
        config = run.load_config()
    except ConfigError as exc:
        raise ConfigError(f"--reference-run {path}: {exc}") from None
    mine, theirs = _results_relevant(base), _results_relevant(config)
    differ = sorted(f"{s}.{k}" for s in mine if isinstance(mine[s], dict)
                    for k in set(mine[s]) | set(theirs.get(s, {})) if mine[s].get(k) != theirs.get(s, {}).get(k))
    if "traffic" in theirs:
        differ.append("traffic")
    if differ:
        raise ConfigError(f"--reference-run {path} is not the reference study ({', '.join(differ[:5])} differ)")
    if run.completed_iterations() < config.iterations:
        raise ConfigError(f"--reference-run {path} is incomplete ({run.completed_iterations()} of "
                          f"{config.iterations} iterations): resume it with corrsim iterate --out {path}")
    return path


# ---------------------------------------------------------------------------------------------- transfer functions
def own_energy(mode: dict, wheelset: int) -> float:
    """Share of a mode's kinetic energy in ``wheelset`` and the track under it (its rigid motion, its bending
    and torsion, the rails and sleeper of its moving track)."""
    return sum(e for g, e in mode.get("energy", {}).items()
               if g.startswith(f"wheelset{wheelset} ") or g.startswith(f"track{wheelset} "))


def tie_mode(frequency: float, modes: list, wheelset: int = 1, tolerance: float = TIE_TOLERANCE,
             min_energy: float = MIN_OWN_ENERGY):
    """The coupled mode (frequency in Hz) a TF peak of ``wheelset`` at ``frequency`` (Hz) is tied to: of the
    modes (rows of ``corrsim modes coupled``) with at least ``min_energy`` of their energy in that wheelset and
    its track, the nearest one within ``tolerance`` (relative); None if there is none. A mode of the wheelset's
    own subsystem, not its share in the normal receptance: lateral and torsional modes act on the wear through
    the creepages, which the normal receptance does not see."""
    best = None
    for m in modes:
        f = m["frequency"]
        if own_energy(m, wheelset) >= min_energy and abs(f - frequency) <= tolerance * frequency:
            if best is None or abs(f - frequency) < abs(best - frequency):
                best = f
    return best


def tf_peaks(wavelength, magnitude, speed: float, modes=None, wheelset: int = 1, n: int = 6, phase=None,
             passes: int | None = None) -> list:
    """Distinct peaks of a TF magnitude over 1/12-octave bands (wavelength in m, any order): local maxima whose
    prominence on a log scale is at least :data:`PEAK_PROMINENCE` (scipy.signal.find_peaks), largest first, at
    most ``n``; each {wavelength (m), frequency (Hz) = speed / wavelength, magnitude, coupled_mode (Hz or
    None)}. Given the TF's ``phase`` (rad) and the ``passes`` of an iteration, each peak also holds its phase
    (rad) and ``growth_db``: what this wheelset's wear alone does to the band in one iteration,
    20 log10 |1 - passes H| (dB). The rail loses passes H R, so a band grows where cos(phase) < passes |H| / 2:
    for passes |H| << 1, only a phase beyond about +/-90 degrees (wear in the troughs) makes a peak grow, and a
    large |H| near 0 degrees wears the crests down."""
    from scipy.signal import find_peaks

    wl = np.asarray(wavelength, dtype=float)
    mag = np.asarray(magnitude, dtype=float)
    ph = np.zeros_like(mag) if phase is None else np.asarray(phase, dtype=float)
    ok = np.isfinite(mag) & (mag > 0)
    wl, mag, ph = wl[ok], mag[ok], ph[ok]
    order = np.argsort(wl)
    wl, mag, ph = wl[order], mag[order], ph[order]
    if mag.size < 3:
        return []
    idx, _ = find_peaks(np.log(mag), prominence=PEAK_PROMINENCE)
    idx = sorted(idx, key=lambda i: -mag[i])[:n]
    out = []
    for i in idx:
        f = speed / wl[i]
        peak = {"wavelength": float(wl[i]), "frequency": float(f), "magnitude": float(mag[i]),
                "coupled_mode": tie_mode(f, modes or [], wheelset)}
        if phase is not None and passes:
            peak["phase"] = float(ph[i])
            peak["growth_db"] = float(band_growth_db(mag[i] * np.exp(1j * ph[i]), passes))
        out.append(peak)
    return out


def transfer_function_of(run: Path) -> dict:
    """{wheelset: (wavelength (m), magnitude, phase (rad))} of a run's first iteration, each wheelset's along its
    own running band (where its wear is largest across the head: a trailing wheelset at mu 0.2 runs 20 mm from
    the leading one), as ``corrsim report`` draws it."""
    from .report import transfer_functions
    from .rundir import RunDirectory

    study = RunDirectory(run).study()
    out = {}
    for w, (_, wl, h) in transfer_functions(study.config, run, study.studied_side).items():
        ok = np.isfinite(h)
        out[int(w)] = (wl[ok], np.abs(h[ok]), np.angle(h[ok]))
    return out


def band_value(wavelength, magnitude, at: float) -> float:
    """|H| of the band whose centre is nearest to the wavelength ``at`` (m)."""
    wl = np.asarray(wavelength)
    return float(np.asarray(magnitude)[int(np.argmin(np.abs(np.log(wl / at))))])


def in_band(wavelength: float, low: float, high: float, fraction: int = 12) -> bool:
    """A 1/``fraction``-octave band (centre ``wavelength``) overlaps [low, high] (m)."""
    half = 2.0 ** (1.0 / (2 * fraction))
    return wavelength * half >= low and wavelength / half <= high


# ------------------------------------------------------------------------------------------------------ curving
def thesis_eta(eta, side):
    """Lateral creepage in the thesis' sign (+ towards the field side) from corrsim's (+ towards the left)."""
    return np.where(np.asarray(side) == "left", 1.0, -1.0) * np.asarray(eta)


def per_wheel(contacts, every: int = 1):
    """One row per sample and wheel: total normal force (N), resultant tangential force (N), force-weighted
    creepages in the thesis' signs (xi + travelling direction, eta + field side), rail coordinate u (m, + field
    side) and contact angle (rad), the largest contact angle, the wheelset's lateral position (m, + left) and
    yaw (rad), its arc length s (m). ``every``: keep every n-th sample time."""
    import pandas as pd

    c = contacts
    if every > 1:
        times = np.sort(c.t.unique())[::every]
        c = c[c.t.isin(times)]
    c = c.assign(eta_field=thesis_eta(c.eta, c.side))
    w = c.normal_force
    c = c.assign(wxi=c.xi * w, weta=c.eta_field * w, wu=c.rail_u * w, wangle=c.contact_angle * w)
    g = c.groupby(["t", "wheelset", "side"], sort=True)
    out = g.agg(s=("s", "first"), normal_force=("normal_force", "sum"), fx=("fx", "sum"), fy=("fy", "sum"),
                wxi=("wxi", "sum"), weta=("weta", "sum"), wu=("wu", "sum"), wangle=("wangle", "sum"),
                max_angle=("contact_angle", "max"), lateral=("lateral", "first"), yaw=("yaw", "first"),
                patches=("normal_force", "size")).reset_index()
    n = out.normal_force
    out = out.assign(xi=out.wxi / n, eta=out.weta / n, u=out.wu / n, angle=out.wangle / n,
                     tangential_force=np.hypot(out.fx, out.fy))
    return pd.DataFrame(out.drop(columns=["wxi", "weta", "wu", "wangle"]))


def curving_history(run: Path):
    """The per-wheel history of a full-length case along the whole track: its run-in (one sample per 5 cm) and
    its first iteration's continuation (thinned to the same spacing)."""
    import pandas as pd

    from .iterate import RUN_IN_RECORD_DISTANCE

    run_in = pd.read_parquet(run / "run_in" / "contacts.parquet")
    cont = pd.read_parquet(run / "iterations" / "0001" / "dynamics" / "contacts.parquet")
    a = per_wheel(run_in)
    b = per_wheel(cont, every=max(1, round(RUN_IN_RECORD_DISTANCE / 1e-3)))
    return pd.concat([a, b[b.s > a.s.max()] if len(a) else b], ignore_index=True)


def steady_values(history, study, body_yaws: dict | None = None, span=STEADY_RANGE) -> dict:
    """Means over ``span`` (m, wheelset position) of the first two wheelsets: lateral position towards the high
    rail (m), yaw under-steering (rad, + the wheelset points out of the curve), and per rail (low, high):
    normal and tangential force (N), xi and eta (thesis' signs), u (m) and the largest contact angle (rad)."""
    low, high = study.low_side, 1 - study.low_side
    sides = {"low": ("left", "right")[low], "high": ("left", "right")[high]}
    turn = 1.0 if study.config.track.direction == "left" else -1.0
    to_high = 1.0 if high == LEFT else -1.0
    out = {}
    for w in (1, 2):
        h = history[(history.wheelset == w) & (history.s >= span[0]) & (history.s <= span[1])]
        if len(h) == 0:
            continue
        entry = {"lateral_to_high": float(to_high * h.lateral.mean()), "under_steering_yaw": float(-turn * h.yaw.mean())}
        for name, side in sides.items():
            r = h[h.side == side]
            if len(r) == 0:
                continue
            entry[name] = {"normal_force": float(r.normal_force.mean()),
                           "tangential_force": float(r.tangential_force.mean()),
                           "xi": float(np.average(r.xi, weights=r.normal_force)),
                           "eta": float(np.average(r.eta, weights=r.normal_force)),
                           "u": float(np.average(r.u, weights=r.normal_force)),
                           "max_angle": float(r.max_angle.max())}
        out[w] = entry
    if body_yaws:
        out["bogie1_under_steering_yaw"] = float(-turn * body_yaws.get("bogie1", {}).get("yaw", np.nan))
    return out


def flange_onset(history, study, wheelset: int = 1, angle: float = FLANGE_ANGLE) -> float | None:
    """Track position (m) where the wheelset's high-rail wheel first carries a patch steeper than ``angle`` (rad;
    default a flange patch) and keeps one over the next 5 m."""
    high = ("left", "right")[1 - study.low_side]
    h = history[(history.wheelset == wheelset) & (history.side == high)].sort_values("s")
    flange = (h.max_angle > angle).to_numpy()
    s = h.s.to_numpy()
    for i in np.flatnonzero(flange):
        ahead = (s >= s[i]) & (s <= s[i] + 5.0)
        if flange[ahead].mean() > 0.9:
            return float(s[i])
    return None


# --------------------------------------------------------------------------------------------- Kalker vs Hertz
def kalker_against_hertz(study, run_in_contacts, position: float, wheelset: int = KALKER_WHEELSET,
                         steps: int | None = None) -> dict:
    """One recorded contact (the sample of ``wheelset``'s studied-rail wheel nearest to track position
    ``position``, m) solved with Kalker's method on the design surfaces, rolled over the same geometry until
    steady (``steps`` grid elements of travel, default the grid length plus 10), against the Hertz ellipses of
    the dynamics. Returns the rail coordinate u (m) of the grid's columns, the longitudinally integrated pressure
    (N/m) of Kalker and of Hertz on that axis, the wear depth of one passage (m) across u, the shares of the wear
    in the slip area and behind the patch's centre (the trailing half: the wheel rolls in +x), and the
    sample's data."""
    from contact.reevaluate import SAMPLE_FIELDS, reevaluate_sequence
    from contact.surface import RailSurface
    from wear import archard_depth, slip_distance

    from .reevaluation import one_contact_per_sample
    from .study import SIDES

    side = study.studied_side
    c = run_in_contacts[(run_in_contacts.wheelset == wheelset) & (run_in_contacts.side == SIDES[side])]
    if len(c) == 0:
        raise ConfigError(f"no {SIDES[side]}-rail contact of wheelset {wheelset} in the run-in")
    t = float(c.t.iloc[int(np.argmin(np.abs(c.contact_x.to_numpy() - position)))])
    rows = c[c.t == t]
    sample = one_contact_per_sample(rows, SAMPLE_FIELDS)
    settings = study.reevaluation_settings(side)
    grid_n = int(round(2 * settings.half_length / settings.element_size))
    steps = steps or grid_n + 10
    samples = {k: np.repeat(v, steps) for k, v in sample.items()}
    samples["contact_x"] = sample["contact_x"][0] + settings.element_size * np.arange(steps)
    samples["s"] = sample["s"][0] + settings.element_size * np.arange(steps)
    surface = RailSurface(study.inclined_rail(side))
    kept = {}

    def on_step(res, x_centres, u_centres):
        kept["res"], kept["u"] = res, u_centres

    summary = reevaluate_sequence(samples, surface, study.wheels[wheelset - 1], settings, on_step,
                                  mirror=side != LEFT)
    if "res" not in kept or summary.skipped:
        raise ConfigError(f"the Kalker problem at {position} m could not be solved ({summary.skipped} of "
                          f"{steps} steps skipped)")
    res, u = kept["res"], kept["u"]
    g = res.grid
    q_kalker = res.pressure.sum(axis=0) * g.dx              # N/m along the grid's lateral axis
    depth = archard_depth(res.pressure, slip_distance(res.shift_x, res.shift_y), study.config.wear.coefficient,
                          study.config.wear.hardness)
    wear_u = depth.sum(axis=0)                               # one passage: every element of a column passes
    q_hertz = np.zeros_like(q_kalker)
    for _, r in rows.iterrows():
        a, b, n = r.semi_axis_a, r.semi_axis_b, r.normal_force
        p0 = 3.0 * n / (2.0 * math.pi * a * b)
        s_lat = (u - r.rail_u) / math.cos(r.contact_angle)      # lateral coordinate in the patch's plane
        q_hertz += np.where(np.abs(s_lat) < b, p0 * 0.5 * math.pi * a * (1.0 - (s_lat / b) ** 2), 0.0)
    from contact.kalker import SLIP

    slip = res.state == SLIP
    total = float(depth.sum())
    xs = np.broadcast_to(g.x[:, None], depth.shape)
    centre = float(np.average(xs, weights=res.pressure)) if res.pressure.sum() > 0 else 0.0
    difference = float(np.abs(q_kalker - q_hertz).sum() / max(np.abs(q_hertz).sum(), 1e-300))
    return {"position": position, "contact_x": float(sample["contact_x"][0]), "t": t, "u": u,
            "q_kalker": q_kalker, "q_hertz": q_hertz, "wear_depth": wear_u,
            "wear_volume_per_length": float(wear_u.sum() * g.dy),
            "slip_wear_share": float(depth[slip].sum() / total) if total > 0 else float("nan"),
            "trailing_wear_share": float(depth[xs < centre].sum() / total) if total > 0 else float("nan"),
            "pressure_difference": difference, "max_pressure": float(res.pressure.max()),
            "hertz_max_pressure": float(max(3.0 * r.normal_force / (2 * math.pi * r.semi_axis_a * r.semi_axis_b)
                                            for _, r in rows.iterrows())),
            "normal_force": float(sample["normal_force"][0]), "patches": int(len(rows)),
            "contact_angle": float(sample["contact_angle"][0]), "rail_u": float(sample["rail_u"][0]),
            "creepages": [float(sample[k][0]) for k in ("xi", "eta", "phi")]}


# -------------------------------------------------------------------------------------------------- 40k passages
def band_phase(line, x, wavelength: float) -> float:
    """Phase phi (rad) of the component A cos(2 pi x / wavelength - phi) of ``line`` (m) sampled at ``x`` (m),
    from its Hann-windowed Fourier coefficient at that wavelength."""
    line = np.asarray(line, dtype=float) - np.mean(line)
    x = np.asarray(x, dtype=float)
    win = np.hanning(line.size)
    coefficient = np.sum(win * line * np.exp(-2j * math.pi * x / wavelength))
    return float(-np.angle(coefficient))


def translation_per_iteration(run: Path, study, wavelength: float) -> list:
    """Shift (m, + in the travelling direction) of the rail roughness's component at ``wavelength`` from each
    iteration to the next: from the change of its phase, wrapped to half a wavelength."""
    from .rail_state import RailState
    from .rundir import RunDirectory
    from .spectra import kept, rail_line

    specs = RunDirectory(run).spectra(1)
    band = specs["band_u"]
    out, previous = [], None
    k = 0
    while (run / "iterations" / f"{k:04d}" / "rail.npz").exists():
        rail = RailState.load(run / "iterations" / f"{k:04d}" / "rail.npz")
        keep = kept(rail)
        phase = band_phase(rail_line(rail, study.studied_side, band)[keep], rail.x[keep], wavelength)
        if previous is not None:
            d = (phase - previous + math.pi) % (2 * math.pi) - math.pi
            out.append(float(d * wavelength / (2 * math.pi)))
        previous = phase
        k += 1
    return out


# ---------------------------------------------------------------------------------------------------- statements
def _row(figure, statement, thesis, corrsim, holds):
    return {"figure": figure, "statement": statement, "thesis": thesis, "corrsim": corrsim,
            "holds": None if holds is None else bool(holds)}


def curving_statements(steady: dict, onset: dict, root_onset: dict | None = None) -> list:
    """Rows for figs. 4.2-4.5 from :func:`steady_values` per friction ({0.2: ..., 0.6: ...}) and the flange
    onset (and gauge-corner onset) of the leading wheelset per friction."""
    lo, hi = steady[0.2], steady[0.6]
    rows = []
    on = onset.get(0.6)
    root = root_onset or {}

    def at(v):
        return f"{v:.1f} m" if v is not None else "nowhere"

    rows.append(_row("4.2", "the leading wheelset develops a flange contact on the high rail in the transition "
                     "curve (100-150 m)", "at about 110 m",
                     f"flange patch (> {FLANGE_ANGLE} rad) from {at(on)} (mu 0.6), {at(onset.get(0.2))} (mu 0.2); "
                     f"gauge corner / flange root (> {ROOT_ANGLE} rad) from {at(root.get(0.6))}, {at(root.get(0.2))}",
                     on is not None and 100.0 <= on <= 150.0))
    rows.append(_row("4.2", "higher friction displaces the leading wheelset further towards the high rail "
                     "(severer flange contact)", "further at mu 0.6",
                     f"{hi[1]['lateral_to_high'] * 1e3:.2f} mm (mu 0.6) vs {lo[1]['lateral_to_high'] * 1e3:.2f} mm "
                     f"towards the high rail; largest high-rail contact angle {hi[1]['high']['max_angle']:.2f} vs "
                     f"{lo[1]['high']['max_angle']:.2f} rad",
                     hi[1]["lateral_to_high"] > lo[1]["lateral_to_high"]))
    worst = max(abs(steady[mu][1][r]["normal_force"] / steady[mu][2][r]["normal_force"] - 1)
                for mu in (0.2, 0.6) for r in ("low", "high"))
    rows.append(_row("4.2", "the normal forces are relatively similar for the two axles", "similar",
                     f"leading/trailing differ by at most {100 * worst:.0f} % (low and high rail, both mu)",
                     worst <= 0.25))
    worst_mu = max(abs(hi[w][r]["normal_force"] / lo[w][r]["normal_force"] - 1) for w in (1, 2)
                   for r in ("low", "high"))
    rows.append(_row("4.2", "the influence of friction on the normal forces is small", "small",
                     f"mu 0.6 against 0.2: at most {100 * worst_mu:.0f} % (both axles, both rails)",
                     worst_mu <= 0.10))

    def size(entry):
        return math.hypot(entry["low"]["xi"], entry["low"]["eta"])

    rows.append(_row("4.3", "the leading wheelset's low-rail creepages exceed the trailing's", "larger for leading",
                     "; ".join(f"mu {mu}: |(xi, eta)| {size(steady[mu][1]):.4f} vs {size(steady[mu][2]):.4f}"
                               for mu in (0.2, 0.6)),
                     all(size(steady[mu][1]) > size(steady[mu][2]) for mu in (0.2, 0.6))))
    rows.append(_row("4.3", "higher friction reduces the leading wheelset's low-rail longitudinal creepage",
                     "xi lower at mu 0.6",
                     f"xi {hi[1]['low']['xi']:.4f} (mu 0.6) vs {lo[1]['low']['xi']:.4f} (mu 0.2)",
                     hi[1]["low"]["xi"] < lo[1]["low"]["xi"]))
    rows.append(_row("4.3", "higher friction increases the leading wheelset's low-rail lateral creepage",
                     "eta higher at mu 0.6",
                     f"eta {hi[1]['low']['eta']:.4f} (mu 0.6) vs {lo[1]['low']['eta']:.4f} (mu 0.2)",
                     hi[1]["low"]["eta"] > lo[1]["low"]["eta"]))
    rows.append(_row("4.4", "the leading wheelset's low-rail contact lies on the rail crown at both frictions",
                     "on the crown", f"u = {hi[1]['low']['u'] * 1e3:+.1f} mm (mu 0.6), {lo[1]['low']['u'] * 1e3:+.1f} mm "
                     f"(mu 0.2); crown |u| < {CROWN_HALF_WIDTH * 1e3:.0f} mm",
                     all(abs(steady[mu][1]["low"]["u"]) < CROWN_HALF_WIDTH for mu in (0.2, 0.6))))
    rows.append(_row("4.4", "at mu 0.2 the trailing wheelset is displaced towards the low rail, its low-rail "
                     "contact towards the gauge face", "towards the gauge face",
                     f"lateral {-lo[2]['lateral_to_high'] * 1e3:+.2f} mm towards the low rail, u = "
                     f"{lo[2]['low']['u'] * 1e3:+.1f} mm (mu 0.6: {hi[2]['low']['u'] * 1e3:+.1f} mm)",
                     lo[2]["lateral_to_high"] < 0 and lo[2]["low"]["u"] < -CROWN_HALF_WIDTH))
    rows.append(_row("4.5", "the leading wheelset has a large under-steering yaw angle", "large under-steering",
                     f"{hi[1]['under_steering_yaw'] * 1e3:.1f} mrad (mu 0.6), {lo[1]['under_steering_yaw'] * 1e3:.1f} "
                     "mrad (mu 0.2)", hi[1]["under_steering_yaw"] > 0.005 and lo[1]["under_steering_yaw"] > 0.005))
    ratio = max(abs(steady[mu][2]["under_steering_yaw"] / steady[mu][1]["under_steering_yaw"]) for mu in (0.2, 0.6))
    rows.append(_row("4.5", "the trailing wheelset steers almost radially", "almost radial",
                     f"{hi[2]['under_steering_yaw'] * 1e3:+.1f} mrad (mu 0.6), {lo[2]['under_steering_yaw'] * 1e3:+.1f} "
                     f"mrad (mu 0.2): at most {100 * ratio:.0f} % of the leading's", ratio < 0.3))
    if "bogie1_under_steering_yaw" in hi:
        half = [steady[mu]["bogie1_under_steering_yaw"] / steady[mu][1]["under_steering_yaw"] for mu in (0.2, 0.6)]
        rows.append(_row("4.5", "the bogie frame has about half the leading wheelset's under-steering",
                         "about half", f"{half[1]:.2f} (mu 0.6), {half[0]:.2f} (mu 0.2) of the leading wheelset's",
                         all(0.35 <= h <= 0.65 for h in half)))
        rows.append(_row("4.5", "lower friction increases the yaw of the leading wheelset and of the bogie frame",
                         "larger at mu 0.2",
                         f"wheelset {lo[1]['under_steering_yaw'] * 1e3:.1f} vs {hi[1]['under_steering_yaw'] * 1e3:.1f} "
                         f"mrad, frame {lo['bogie1_under_steering_yaw'] * 1e3:.1f} vs "
                         f"{hi['bogie1_under_steering_yaw'] * 1e3:.1f} mrad",
                         lo[1]["under_steering_yaw"] > hi[1]["under_steering_yaw"]
                         and lo["bogie1_under_steering_yaw"] > hi["bogie1_under_steering_yaw"]))
    return rows


def _energy(mode: dict, *needles: str) -> float:
    return sum(e for g, e in mode["energy"].items() if all(n in g for n in needles))


def _find_mode(modes: list, low: float, high: float, score) -> dict | None:
    cands = [m for m in modes if low <= m["frequency"] <= high and own_energy(m, 1) >= MIN_OWN_ENERGY]
    return max(cands, key=score) if cands else None


def mode_statements(rigid: list, flexible: list) -> list:
    """Rows for figs. 4.6-4.7 from the coupled modes (``corrsim modes coupled`` rows) of the rigid and
    flexible mu 0.6 cases."""
    rows = []

    def desc(m, *parts):
        if m is None:
            return "no such mode with a contact share"
        shares = ", ".join(f"{p} {100 * _energy(m, *p.split('|')):.0f} %" for p in parts)
        return f"{m['frequency']:.1f} Hz, zeta {m['damping_ratio']:.3f}, share {m['contact_share']:.3f}; {shares}"

    p2 = _find_mode(rigid, 35.0, 70.0, lambda m: _energy(m, "track1 vertical") + _energy(m, "wheelset1 z"))
    rows.append(_row("4.6", "rigid wheelsets: P2 (wheelset, rails and sleeper in phase on the ballast)",
                     "about 50 Hz", desc(p2, "track1 vertical", "wheelset1 z"),
                     p2 is not None and 45.0 <= p2["frequency"] <= 55.0))
    lat = _find_mode(rigid, 40.0, 150.0, lambda m: min(_energy(m, "wheelset1 y"), _energy(m, "track1 lateral")))
    rows.append(_row("4.6a", "rigid: a mode of lateral wheelset and track vibration (their phase is not checked)",
                     "below the 185 Hz modes (frequency not given)", desc(lat, "wheelset1 y", "track1 lateral"),
                     lat is not None and min(_energy(lat, "wheelset1 y"), _energy(lat, "track1 lateral")) > 0.1))
    pad = _find_mode(rigid, 160.0, 220.0, lambda m: _energy(m, "track1 lateral") * m["contact_share"])
    rows.append(_row("4.6b-d", "rigid: modes with rail-pad deformation and lateral, vertical and rotational "
                     "sleeper vibration near 185 Hz", "near 185 Hz", desc(pad, "track1 lateral", "track1 vertical"),
                     pad is not None and _energy(pad, "track1") > 0.3))
    a = _find_mode(flexible, 40.0, 70.0, lambda m: _energy(m, "track1 vertical") + _energy(m, "wheelset1", "first symmetric bending"))
    rows.append(_row("4.7a", "flexible: P2 coupled with the first symmetric bending", "about 55 Hz",
                     desc(a, "track1 vertical", "wheelset1|first symmetric bending"),
                     a is not None and 45.0 <= a["frequency"] <= 65.0
                     and _energy(a, "wheelset1", "first symmetric bending") > 0.02))
    b = _find_mode(flexible, 100.0, 150.0, lambda m: _energy(m, "wheelset1", "first symmetric bending"))
    rows.append(_row("4.7b", "flexible: a mode dominated by the first symmetric bending", "about 125 Hz",
                     desc(b, "wheelset1|first symmetric bending", "track1 lateral"),
                     b is not None and 110.0 <= b["frequency"] <= 140.0
                     and _energy(b, "wheelset1", "first symmetric bending") >= 0.3))
    c = _find_mode(flexible, 160.0, 240.0, lambda m: min(_energy(m, "track1 lateral"),
                                                         _energy(m, "wheelset1", "antisymmetric bending")))
    rows.append(_row("4.7c-e", "flexible: the rigid case's 185 Hz track modes, with the first antisymmetric "
                     "bending", "about 185 Hz (the 4.5 cm peak)",
                     desc(c, "track1 lateral", "wheelset1|first antisymmetric bending"),
                     c is not None and _energy(c, "wheelset1", "antisymmetric bending") > 0.1
                     and _energy(c, "track1 lateral") > 0.2))
    return rows


def tf_statements(tfs: dict, ratios: dict, growth: dict, passes: int = 2000) -> list:
    """Rows for figs. 4.11-4.15 from the cases' peaks (``tfs[key][wheelset] = {"wavelength", "magnitude",
    "phase", "peaks", "speed"}``, the speed in m/s that case's car had over the section), their worn-volume
    ratios and their first-iteration dominant-band growth (dB); ``passes`` per iteration."""
    rows = []
    lead, trail = tfs["flexible_mu0.6"][1], tfs["flexible_mu0.6"][2]

    def peak_in(entry, low, high):
        hits = [p for p in entry["peaks"] if in_band(p["wavelength"], low, high)]
        return max(hits, key=lambda p: p["magnitude"]) if hits else None

    def fmt(p):
        if p is None:
            return "no distinct peak"
        tied = f"tied to the {p['coupled_mode']:.1f} Hz mode" if p["coupled_mode"] else "tied to no coupled mode"
        return f"{p['wavelength'] * 100:.1f} cm ({p['frequency']:.0f} Hz), |H| {p['magnitude']:.2e}, {tied}"

    p45 = peak_in(lead, 0.04, 0.05)
    rows.append(_row("4.11", "flexible, mu 0.6: the leading wheelset's TF has a distinct peak within 4-5 cm, "
                     "tied to a coupled mode", "4.5 cm (185 Hz)", fmt(p45),
                     p45 is not None and p45["coupled_mode"] is not None))
    p7 = peak_in(lead, 0.06, 0.08)
    rows.append(_row("4.11", "flexible, mu 0.6: a distinct peak within 6-8 cm, tied to a coupled mode",
                     "7 cm (120 Hz)", fmt(p7), p7 is not None and p7["coupled_mode"] is not None))
    p17 = peak_in(lead, 0.14, 0.20)
    rows.append(_row("4.11", "flexible, mu 0.6: raised |H| near 17 cm from P2", "about 17 cm (50 Hz)", fmt(p17),
                     p17 is not None))
    main = lead["peaks"][0] if lead["peaks"] else None
    if main is not None:
        other = band_value(trail["wavelength"], trail["magnitude"], main["wavelength"])
        rows.append(_row("4.11", "at the leading wheelset's main peak its TF is at least 5x the trailing's",
                         "about 10x in wear", f"{main['wavelength'] * 100:.1f} cm: {main['magnitude']:.2e} vs "
                         f"{other:.2e}, ratio {main['magnitude'] / other:.1f}", main["magnitude"] >= 5 * other))
    r = ratios.get("flexible_mu0.6")
    rows.append(_row("4.11", "the leading wheelset wears about ten times as much as the trailing", "about 10x",
                     f"{r:.1f}x in worn volume (one iteration)" if r else "n/a",
                     None if r is None else 7.0 <= r <= 14.0))
    flex, rig = tfs["flexible_mu0.6"][1], tfs["rigid_mu0.6"][1]

    def top(entry):
        sel = [(w, m) for w, m in zip(entry["wavelength"], entry["magnitude"]) if 0.03 <= w <= 0.2]
        return max(m for _, m in sel) if sel else float("nan")

    ratio = top(flex) / top(rig)
    nf = sum(1 for p in flex["peaks"] if 0.03 <= p["wavelength"] <= 0.2)
    nr = sum(1 for p in rig["peaks"] if 0.03 <= p["wavelength"] <= 0.2)
    rows.append(_row("4.12", "wheelset flexibility changes the TF magnitudes significantly and gives more "
                     "distinct peaks (3-20 cm, leading wheelset)", "significant, more distinct",
                     f"largest |H| flexible/rigid {ratio:.2f}; distinct peaks {nf} flexible, {nr} rigid",
                     abs(math.log(ratio)) > math.log(1.3) and nf > nr))
    hits, texts = {}, []
    for f in (70.0, 185.0):
        cand = [p for p in rig["peaks"] if abs(p["frequency"] / f - 1) <= 0.10]
        hits[f] = max(cand, key=lambda p: p["magnitude"]) if cand else None
        if hits[f] is not None:
            texts.append(f"{f:.0f} Hz: {fmt(hits[f])}")
        elif rig["peaks"]:
            near = min(rig["peaks"], key=lambda p: abs(math.log(p["frequency"] / f)))
            texts.append(f"{f:.0f} Hz: none within 10 %; nearest {fmt(near)}")
        else:
            texts.append(f"{f:.0f} Hz: no distinct peak")
    rows.append(_row("4.13", "rigid wheelsets, mu 0.6: distinct leading-wheelset peaks at 70 Hz and 185 Hz "
                     "(within 10 %)", "70 Hz (11.9 cm) and 185 Hz (4.5 cm)", "; ".join(texts), all(hits.values())))
    lo_mu = tfs["flexible_mu0.2"][1]
    vals = {f: (band_value(lo_mu["wavelength"], lo_mu["magnitude"], lo_mu["speed"] / f),
                band_value(flex["wavelength"], flex["magnitude"], flex["speed"] / f)) for f in (50.0, 120.0, 185.0)}
    rows.append(_row("4.14", "lowering friction reduces the leading wheelset's TF at 50 and 120 Hz, leaves 185 Hz "
                     "about unchanged", "50, 120 Hz reduced; 185 Hz unaffected",
                     "; ".join(f"{f:.0f} Hz: mu 0.2 / mu 0.6 = {a / b:.2f}" for f, (a, b) in vals.items()),
                     vals[50.0][0] < 0.8 * vals[50.0][1] and vals[120.0][0] < 0.8 * vals[120.0][1]
                     and 0.7 <= vals[185.0][0] / vals[185.0][1] <= 1.3))
    low_peaks = {mu: top(tfs[f"flexible_mu{mu:g}"][1]) for mu in (0.2, 0.3)}
    g6 = growth.get("flexible_mu0.6")
    rows.append(_row("4.14", "mu <= 0.3: the leading wheelset's TF peaks at most half those at mu 0.6 "
                     "(predecessor model; field tests with a friction modifier)", "almost no growth below 0.3",
                     "largest |H| (3-20 cm) " + ", ".join(f"mu {mu}: {v / top(flex):.2f}" for mu, v in low_peaks.items())
                     + " of mu 0.6", all(v <= 0.5 * top(flex) for v in low_peaks.values())))
    fast = {mu: fastest_growth(tfs[f"flexible_mu{mu:g}"][1], passes) for mu in (0.2, 0.3, 0.6)}
    rows.append(_row("4.14", "mu <= 0.3: the leading wheelset's fastest-growing TF band (3-20 cm, phase included: "
                     "20 log10|1 - N H|) grows at most half as fast as at mu 0.6", "almost no growth below 0.3",
                     ", ".join(f"mu {mu}: {g:+.2f} dB ({w * 100:.1f} cm)" for mu, (g, w) in fast.items())
                     + f" per {passes} passages", fast[0.6][0] > 0
                     and all(fast[mu][0] <= 0.5 * fast[0.6][0] for mu in (0.2, 0.3))))
    rows.append(_row("4.14", "mu <= 0.3: the dominant band grows at most half as fast as at mu 0.6 (first "
                     "iteration)", "almost no growth below 0.3",
                     ", ".join(f"mu {mu}: {growth.get(f'flexible_mu{mu:g}', float('nan')):+.2f} dB"
                               for mu in (0.2, 0.3, 0.6)) + " per 2000 passages",
                     g6 is not None and g6 > 0
                     and all(growth.get(f"flexible_mu{mu:g}", 0) <= 0.5 * g6 for mu in (0.2, 0.3))))
    worst = max(top(tfs[f"flexible_mu{mu:g}"][2]) / top(tfs[f"flexible_mu{mu:g}"][1]) for mu in FRICTIONS)
    rows.append(_row("4.15", "the trailing wheelset's largest TF (3-20 cm) stays below the leading's at every "
                     "friction",
                     "leading dominates", f"largest |H| trailing/leading at most {worst:.2f}", worst < 1.0))
    return rows


def kalker_statements(results: dict) -> list:
    """Rows for figs. 4.8-4.10 from :func:`kalker_against_hertz` at 80, 125 and 180 m."""
    r80, r125, r180 = (results[p] for p in KALKER_POSITIONS)
    most = max(r125["wear_volume_per_length"], r180["wear_volume_per_length"])
    rows = [_row("4.8", "tangent track (80 m): vanishing creepages, negligible wear", "negligible",
                 f"wear {r80['wear_volume_per_length']:.2e} m^2 per passage, "
                 f"{100 * r80['wear_volume_per_length'] / most:.1f} % of the largest", r80["wear_volume_per_length"]
                 < 0.05 * most)]
    for fig, r in (("4.9", r125), ("4.10", r180)):
        rows.append(_row(fig, f"{r['position']:.0f} m: the wear lies in the slip area at the trailing edge",
                         "concentrated at the trailing edge",
                         f"{100 * r['slip_wear_share']:.0f} % in slip elements, {100 * r['trailing_wear_share']:.0f} % "
                         "behind the patch centre", r["slip_wear_share"] > 0.7 and r["trailing_wear_share"] > 0.6))
    for fig, r in (("4.8", r80), ("4.9", r125)):
        rows.append(_row(fig, f"{r['position']:.0f} m, non-conformal: Kalker and Hertz give similar, near-parabolic "
                         "pressure", "similar", f"integrated pressure differs by {100 * r['pressure_difference']:.0f} % "
                         f"(L1); max pressure {r['max_pressure'] / 1e6:.0f} vs {r['hertz_max_pressure'] / 1e6:.0f} MPa",
                         r["pressure_difference"] < 0.15))
    rows.append(_row("4.10", "180 m, close to conformal: Kalker and Hertz differ significantly", "significant",
                     f"integrated pressure differs by {100 * r180['pressure_difference']:.0f} % (L1); max pressure "
                     f"{r180['max_pressure'] / 1e6:.0f} vs {r180['hertz_max_pressure'] / 1e6:.0f} MPa; "
                     f"{r180['patches']} Hertz patch(es), u = {r180['rail_u'] * 1e3:+.1f} mm",
                     r180["pressure_difference"] >= 0.15))
    return rows


def long_term_statements(summary: dict, shifts: list, wavelength: float) -> list:
    """Rows for fig. 4.16 from the reference run's final summary and the shifts of its dominant band."""
    dom = summary.get("dominant_wavelength")
    growth = (summary.get("growth_per_iteration_db") or [float("nan")])[-1]
    passes = summary.get("passes", 40000)
    rows = [_row("4.16", f"after {passes:,} passages the dominant corrugation wavelength is about 4 cm",
                 "4 cm (field: 4.5-5 cm and 8-10 cm)",
                 f"{dom * 100:.1f} cm, {growth:+.1f} dB over the initial level" if dom else "none",
                 dom is not None and in_band(dom, 0.036, 0.045))]
    # the field campaigns on the same curve (thesis section 4.1): largest levels at about 5 and 10 cm (2015),
    # 4.5 and 8 cm (2008); the dominant wavelength is a 1/3-octave band centre (the thesis' 4 cm row above keeps
    # the 1/12-octave width it was set with)
    rows.append(_row("4.1/4.16", f"after {passes:,} passages the dominant corrugation lies at a wavelength the "
                     "field measurements on this curve show (section 4.1)", "field: 4.5-5 cm and 8-10 cm",
                     f"{dom * 100:.1f} cm" if dom else "none",
                     dom is not None and (in_band(dom, 0.045, 0.05, 3) or in_band(dom, 0.08, 0.10, 3))))
    mean = float(np.mean(shifts)) if shifts else float("nan")
    rows.append(_row("4.16", "the growing corrugation translates backwards against the travelling direction",
                     "backwards", f"{wavelength * 100:.1f} cm band: mean shift {mean * 1e3:+.2f} mm per iteration "
                     f"({sum(1 for s in shifts if s < 0)} of {len(shifts)} iterations backwards)",
                     bool(shifts) and mean < 0))
    return rows


# ---------------------------------------------------------------------------------------------------- the study
def _pool_map(function, jobs: list, workers: int) -> list:
    if workers > 1 and len(jobs) > 1:
        from .pool import process_pool

        with process_pool(min(workers, len(jobs))) as pool:
            return list(pool.map(function, jobs))
    return [function(j) for j in jobs]


def _prepare_out(out) -> Path:
    out = Path(out)
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"cannot create the validation directory {out}: {exc.strerror or exc}") from None
    return out


def run_validation(out, quick: bool = False, workers: int = 2, reference_run=None) -> dict:
    """Run (or resume) the validation study in ``out``: ``out/report.md``, the figures and ``out/summary.json``
    (statements, transfer-function peaks, modes, timings). Returns the summary. Holds ``out``'s lock."""
    from .rundir import RunDirectory

    started = time.perf_counter()
    base = reference_config()
    if reference_run is not None and quick:
        raise ConfigError("--reference-run is for the full validation (without --quick)")
    reference = check_reference_run(reference_run, base) if reference_run is not None else None
    if not 1 <= workers <= 64:
        raise ConfigError(f"--workers must lie between 1 and 64, got {workers}")
    out = _prepare_out(out)
    with RunDirectory(out).locked():
        return _run_validation(out, quick, workers, reference, base, started)


def _run_validation(out: Path, quick: bool, workers: int, reference, base: Config, started: float) -> dict:
    import pandas as pd

    from .study import build_study

    jobs = []
    if not quick and reference is None:
        reference = out / "runs" / "reference"
        jobs.append({"key": "reference", "config": replace(base, contact=replace(base.contact, workers=1)).to_dict(),
                     "out": str(reference), "modes": False})
    for case in CASES:          # the full-length ones first: they take longest
        jobs.append({"key": case.key, "config": case_config(base, case).to_dict(),
                     "out": str(out / "runs" / case.key), "modes": True})
    jobs.sort(key=lambda j: (j["key"] != "reference", not j["key"].startswith("flexible_mu0.2")
                             and not j["key"].startswith("flexible_mu0.6"), not j["key"].startswith("flexible")))
    _log(f"validate: {len(jobs)} runs on {workers} process(es) in {out / 'runs'}")
    results = _pool_map(_run_case, jobs, workers)
    failed = [r for r in results if not r["ok"]]
    if failed:
        raise ConfigError(f"{len(failed)} validation run(s) failed, first {failed[0]['key']}: {failed[0]['error']} "
                          f"(finished runs are kept in {out / 'runs'}; run again to resume)")
    call_seconds = {r["key"]: r["seconds"] for r in results}
    from .rundir import RunDirectory, read_checked_json

    # transfer functions and their modes
    studies = {}
    modes, tfs, ratios, growth, speeds = {}, {}, {}, {}, {}
    for case in CASES:
        run = out / "runs" / case.key
        modes[case.key] = read_checked_json(run / "modes.json", ("modes",))["modes"]
        summary = read_checked_json(run / "summary.json")
        ratios[case.key] = summary.get("leading_trailing_wear_ratio")
        levels = summary.get("growth_per_iteration_db") or [float("nan")]
        growth[case.key] = levels[0]
        tfs[case.key] = {}
        speeds[case.key] = RunDirectory(run).section_speed(1)       # measured: lambda = V / f at this V
        for w, (wl, mag, phase) in transfer_function_of(run).items():
            tfs[case.key][w] = {"wavelength": wl, "magnitude": mag, "phase": phase, "speed": speeds[case.key],
                                "peaks": tf_peaks(wl, mag, speeds[case.key], modes[case.key], w, phase=phase,
                                                  passes=base.study.passes_per_iteration)}
    transfer = {}
    for key, per_ws in tfs.items():
        for w, entry in per_ws.items():
            name = f"{key}_{'leading' if w == 1 else 'trailing'}"
            main = entry["peaks"][0] if entry["peaks"] else None
            transfer[name] = {"peaks": entry["peaks"], "coupled_mode": main["coupled_mode"] if main else None}

    # curving
    histories, steady, onset, root_onset = {}, {}, {}, {}
    for mu in CURVING_FRICTIONS:
        key = Case(True, mu).key
        run = out / "runs" / key
        study = studies.setdefault(key, build_study(load_config(None, case_config(base, Case(True, mu)).to_dict())))
        history = curving_history(run)
        histories[mu] = history
        bodies = read_checked_json(run / "run_in" / "summary.json").get("bodies", {})
        steady[mu] = steady_values(history, study, bodies)
        onset[mu] = flange_onset(history, study)
        root_onset[mu] = flange_onset(history, study, angle=ROOT_ANGLE)

    # Kalker against Hertz
    key02 = Case(True, 0.2).key
    run_in02 = pd.read_parquet(out / "runs" / key02 / "run_in" / "contacts.parquet")
    kalker = {p: kalker_against_hertz(studies[key02], run_in02, p) for p in KALKER_POSITIONS}

    statements = (curving_statements(steady, onset, root_onset) + mode_statements(modes["rigid_mu0.6"], modes["flexible_mu0.6"])
                  + kalker_statements(kalker) + tf_statements(tfs, ratios, growth, base.study.passes_per_iteration))
    long_term = None
    if reference is not None:
        from .iterate import final_summary, load_results

        ref_study = RunDirectory(reference).study()
        ref_summary = final_summary(ref_study, RunDirectory(reference), load_results(RunDirectory(reference)))
        dom = ref_summary.get("dominant_wavelength") or 0.04
        shifts = translation_per_iteration(reference, ref_study, dom)
        long_term = {"run": str(reference), "summary": ref_summary, "shifts": shifts, "wavelength": dom}
        statements += long_term_statements(ref_summary, shifts, dom)

    from . import validation_figures as figures

    figs = figures.draw_all(out, histories, study_of=studies[Case(True, 0.6).key], modes=modes, kalker=kalker,
                            tfs=tfs, long_term=long_term, steady=steady)
    summary = {"quick": quick, "statements": statements, "transfer_functions": transfer, "section_speed": speeds,
               "holds": sum(1 for s in statements if s["holds"]), "assessed": sum(1 for s in statements
                                                                                 if s["holds"] is not None),
               "curving": {str(mu): {str(k): v for k, v in s.items()} for mu, s in steady.items()},
               "flange_onset": {str(mu): v for mu, v in onset.items()},
               "gauge_corner_onset": {str(mu): v for mu, v in root_onset.items()},
               "wear_ratio": ratios, "first_iteration_growth_db": growth,
               "kalker": {str(p): {k: v for k, v in r.items() if not isinstance(v, np.ndarray)}
                          for p, r in kalker.items()},
               "modes": {k: [m for m in v if 30.0 <= m["frequency"] <= 400.0 and own_energy(m, 1) >= MIN_OWN_ENERGY]
                         for k, v in modes.items() if k in ("rigid_mu0.6", "flexible_mu0.6")},
               "long_term": None if long_term is None else {
                   "run": long_term["run"], "dominant_wavelength": long_term["summary"].get("dominant_wavelength"),
                   "growth_per_iteration_db": long_term["summary"].get("growth_per_iteration_db"),
                   "leading_trailing_wear_ratio": long_term["summary"].get("leading_trailing_wear_ratio"),
                   "shift_per_iteration": long_term["shifts"]},
               "figures": figs, "call_seconds": call_seconds,
               "run_seconds": {k: sum(read_checked_json(out / "runs" / k / "summary.json").get("timings", {}).values())
                               for k in [c.key for c in CASES]},
               "wall_time_s": time.perf_counter() - started}
    atomic_write_json(out / "summary.json", summary)
    atomic_write_text(out / "report.md", report_markdown(summary))
    return summary


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def report_markdown(summary: dict) -> str:
    """``report.md``: the statements table, the TF peaks and the figures."""
    mark = {True: "yes", False: "**no**", None: "n/a"}
    lines = ["# corrsim against the thesis, chapter 4", "",
             f"{'Quick validation (without the 40,000-passage run)' if summary['quick'] else 'Full validation'}: "
             f"{summary['holds']} of {summary['assessed']} assessed statements hold. Wall time of this call "
             f"{summary['wall_time_s'] / 60:.1f} min.", "",
             "| fig. | statement | thesis | corrsim | holds |", "|---|---|---|---|---|"]
    lines += [f"| {_cell(s['figure'])} | {_cell(s['statement'])} | {_cell(s['thesis'])} | {_cell(s['corrsim'])} | "
              f"{mark[s['holds']]} |" for s in summary["statements"]]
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
    lines += ["", "## Figures", ""]
    for name, path in summary["figures"].items():
        lines += [f"### {name}", "", f"![{name}]({Path(path).name})", ""]
    return "\n".join(lines) + "\n"


__all__ = ["CASES", "Case", "case_config", "run_validation", "tf_peaks", "tie_mode", "own_energy", "band_phase",
           "translation_per_iteration", "kalker_against_hertz", "steady_values", "per_wheel", "curving_history",
           "flange_onset", "curving_statements", "mode_statements", "tf_statements", "kalker_statements",
           "long_term_statements", "report_markdown"]
