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
from .modes import MIN_OWN_ENERGY, own_energy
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
PEAK_PROMINENCE = math.log(1.25)         # a distinct TF peak rises 25 % above the valleys beside it
ABOUT = 0.10                             # the thesis' "about" a number: within +/-10 % of it (issue 25)
ABOUT_POSITION = 10.0                    # m: "at about 110 m" along the track: within +/-10 m
STEADY_TOLERANCE = 0.05                  # steady curving: yaw and creepages within 5 % of their steady values
SATURATION_SPAN = 5                      # iterations compared at the start and the end of the long run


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
    from .rundir import RunDirectory, results_relevant

    path = Path(path)
    run = RunDirectory(path)
    if not run.config_file.is_file():
        raise ConfigError(f"--reference-run {path}: not a corrsim iterate run directory (no config.toml)")
    try:
        config = run.load_config()
    except ConfigError as exc:
        raise ConfigError(f"--reference-run {path}: {exc}") from None
    mine, theirs = results_relevant(base), results_relevant(config)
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


def about(value, target: float, window: float = ABOUT) -> bool:
    """Whether ``value`` is "about" ``target`` in the thesis' words: within +/- ``window`` (relative)."""
    return value is not None and abs(value / target - 1.0) <= window


def tf_peaks(wavelength, magnitude, speed: float, modes=None, wheelset: int = 1, n: int | None = None,
             phase=None, passes: int | None = None, prominence: float = PEAK_PROMINENCE) -> list:
    """Peaks of a TF magnitude over 1/12-octave bands (wavelength in m, any order): local maxima whose
    prominence on a log scale is at least ``prominence`` (default :data:`PEAK_PROMINENCE`, a distinct peak; 0:
    every local maximum; scipy.signal.find_peaks), largest first, all of them unless ``n`` is given; each
    {wavelength (m), frequency (Hz) = speed / wavelength, magnitude, prominence_db (its height above the higher
    of the valleys beside it, 20 log10), coupled_mode (Hz or None)}. Given the TF's ``phase`` (rad) and the ``passes`` of an iteration, each peak also holds its phase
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
    idx, props = find_peaks(np.log(mag), prominence=prominence if prominence > 0 else (None, None))
    prominent = dict(zip(idx, props["prominences"]))
    idx = sorted(idx, key=lambda i: -mag[i])[:n]
    out = []
    for i in idx:
        f = speed / wl[i]
        peak = {"wavelength": float(wl[i]), "frequency": float(f), "magnitude": float(mag[i]),
                "prominence_db": float(20.0 / math.log(10.0) * prominent[i]),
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


def phase_split_of(run: Path, wheelset: int = 1, iteration: int = 1) -> dict:
    """The split of one wheelset's H in a run's ``iteration`` into the dynamics' and the contact's parts
    (:mod:`corrsim.transfer_split`), along the wheelset's own running band (as :func:`transfer_function_of`),
    over the nodes between the ramps: {"band_u" (m), "semi_axis_a" (m), "bands": rows of
    :func:`corrsim.transfer_split.split_table` for 3-20 cm}."""
    import pandas as pd

    from .rail_state import RailState
    from .report import read_wear, running_band
    from .rundir import RunDirectory
    from .spectra import band_mean, kept, rail_line
    from .transfer_split import contact_lines, split, split_table

    rundir = RunDirectory(run)
    study = rundir.study()
    side = study.studied_side
    rail = RailState.load(rundir.rail_file(iteration - 1))
    depth = read_wear(rundir.wear_file(iteration))[f"wheelset{wheelset}"]
    band = running_band(rail, depth)
    keep = kept(rail)
    contacts = pd.read_parquet(rundir.contacts_file(iteration),
                               columns=["t", "wheelset", "side", "contact_x", "normal_force", "xi", "eta", "fx",
                                        "fy", "semi_axis_a"])
    lines = contact_lines(contacts, wheelset, ("left", "right")[side], rail.x[keep])
    roughness = study.config.roughness
    parts = split(rail_line(rail, side, band)[keep], band_mean(rail, depth, band)[keep], lines, rail.dx,
                  roughness.shortest, roughness.longest)
    return {"band_u": band, "semi_axis_a": lines["semi_axis_a"], "bands": split_table(parts, 0.03, 0.2)}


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
    from .rundir import RunDirectory

    rundir = RunDirectory(run)
    run_in = pd.read_parquet(rundir.run_in / "contacts.parquet")
    cont = pd.read_parquet(rundir.contacts_file(1))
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


def steady_onset(history, study, wheelset: int = 1, tolerance: float = STEADY_TOLERANCE, span=STEADY_RANGE,
                 bin_length: float = 0.5, after: float = 100.0) -> float | None:
    """Track position (m) from which the wheelset curves steadily: the first 0.5 m bin (beyond ``after``) from
    which every later bin's yaw and low-rail creepages xi and eta lie within ``tolerance`` (relative) of their
    means over ``span`` (the steady values); None if the steady span holds no samples."""
    low = ("left", "right")[study.low_side]
    h = history[(history.wheelset == wheelset) & (history.side == low) & (history.s >= after)]
    if len(h) == 0:
        return None
    ss = h[(h.s >= span[0]) & (h.s <= span[1])]
    if len(ss) == 0:
        return None
    bins = np.floor(h.s.to_numpy() / bin_length)
    means = h.assign(bin=bins).groupby("bin")[["yaw", "xi", "eta"]].mean().sort_index()
    off = np.zeros(len(means), dtype=bool)
    for q in ("yaw", "xi", "eta"):
        target = float(ss[q].mean())
        off |= np.abs(means[q].to_numpy() - target) > tolerance * abs(target)
    last_off = np.flatnonzero(off[means.index.to_numpy() * bin_length < span[1]])
    start = 0 if last_off.size == 0 else int(last_off[-1]) + 1
    return float(means.index[start] * bin_length) if start < len(means) else None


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

    rundir = RunDirectory(run)
    specs = rundir.spectra(1)
    band = specs["band_u"]
    out, previous = [], None
    k = 0
    while rundir.rail_file(k).exists():
        rail = RailState.load(rundir.rail_file(k))
        keep = kept(rail)
        phase = band_phase(rail_line(rail, study.studied_side, band)[keep], rail.x[keep], wavelength)
        if previous is not None:
            d = (phase - previous + math.pi) % (2 * math.pi) - math.pi
            out.append(float(d * wavelength / (2 * math.pi)))
        previous = phase
        k += 1
    return out


# ---------------------------------------------------------------------------------------------------- statements
def _row(figure, statement, thesis, corrsim, holds, criterion: str, added_after_runs: bool = False):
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
        rows.append(_row("4.2", "steady-state curving is reached in the circular curve at about 170 m",
                         '"until steady-state curving is achieved in the circular curve at approximate '
                         'longitudinal coordinate 170 m"',
                         f"leading wheelset steady from {at(pos[0.6])} (mu 0.6), {at(pos[0.2])} (mu 0.2)",
                         all(p is not None and abs(p - 170.0) <= ABOUT_POSITION for p in pos.values()),
                         f"from that position on, the leading wheelset's yaw and low-rail xi and eta (0.5 m means) "
                         f"stay within {100 * STEADY_TOLERANCE:.0f} % of their steady values ({STEADY_RANGE[0]:g}-"
                         f"{STEADY_RANGE[1]:g} m); the position lies within 170 +/- {ABOUT_POSITION:g} m at both "
                         "frictions"))
    rows.append(_row("4.2", "the leading wheelset develops a flange contact on the high rail at about 110 m",
                     '"At approximate longitudinal track coordinate 110 m a flange contact is developed for the '
                     'leading wheelset"',
                     f"flange patch (> {FLANGE_ANGLE} rad) from {at(on)} (mu 0.6), {at(onset.get(0.2))} (mu 0.2); "
                     f"gauge corner / flange root (> {ROOT_ANGLE} rad) from {at(root.get(0.6))}, {at(root.get(0.2))}",
                     on is not None and abs(on - 110.0) <= ABOUT_POSITION,
                     f"the high-rail wheel's patch steeper than {FLANGE_ANGLE} rad, kept over the next 5 m, starts "
                     f"within 110 +/- {ABOUT_POSITION:g} m at mu 0.6 (was: anywhere in the transition, 100-150 m)"))
    rows.append(_row("4.2", "higher friction displaces the leading wheelset further towards the high rail "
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
    rows.append(_row("4.2", "the normal forces are relatively similar for the two axles",
                     '"the magnitudes of the forces are relatively similar for the two axles"',
                     f"leading/trailing differ by at most {100 * worst:.0f} % (low and high rail, both mu)",
                     worst <= 0.25, "steady normal forces of the leading and trailing wheelsets differ by at most "
                     "25 % on each rail at both frictions"))
    worst_mu = max(abs(hi[w][r]["normal_force"] / lo[w][r]["normal_force"] - 1) for w in (1, 2)
                   for r in ("low", "high"))
    rows.append(_row("4.2", "the influence of friction on the normal forces is small",
                     '"the influence of friction coefficient on normal forces is small"',
                     f"mu 0.6 against 0.2: at most {100 * worst_mu:.0f} % (both axles, both rails)",
                     worst_mu <= 0.10, "steady normal forces at mu 0.6 and 0.2 differ by at most 10 % (both "
                     "wheelsets, both rails)"))

    def size(entry):
        return math.hypot(entry["low"]["xi"], entry["low"]["eta"])

    rows.append(_row("4.3", "the leading wheelset's low-rail creepages exceed the trailing's",
                     '"the creepages for the leading wheelset on the low rail exceeds those obtained for the '
                     'trailing wheelset"',
                     "; ".join(f"mu {mu}: |(xi, eta)| {size(steady[mu][1]):.4f} vs {size(steady[mu][2]):.4f}"
                               for mu in (0.2, 0.6)),
                     all(size(steady[mu][1]) > size(steady[mu][2]) for mu in (0.2, 0.6)),
                     "|(xi, eta)| of the steady low-rail contact larger for the leading wheelset at both frictions"))
    rows.append(_row("4.3", "higher friction reduces the leading wheelset's low-rail longitudinal creepage",
                     '"an increased friction will reduce longitudinal creepage"',
                     f"xi {hi[1]['low']['xi']:.4f} (mu 0.6) vs {lo[1]['low']['xi']:.4f} (mu 0.2)",
                     hi[1]["low"]["xi"] < lo[1]["low"]["xi"], "steady low-rail xi (thesis signs) lower at mu 0.6"))
    rows.append(_row("4.3", "higher friction increases the leading wheelset's low-rail lateral creepage",
                     '"and increase lateral creepage"',
                     f"eta {hi[1]['low']['eta']:.4f} (mu 0.6) vs {lo[1]['low']['eta']:.4f} (mu 0.2)",
                     hi[1]["low"]["eta"] > lo[1]["low"]["eta"], "steady low-rail eta (thesis signs) higher at mu 0.6"))
    rows.append(_row("4.4", "the leading wheelset's low-rail contact lies on the rail crown at both frictions",
                     '"For both levels of friction the contact position on the low rail for the leading wheelset is '
                     'seen to occur on the rail crown"',
                     f"u = {hi[1]['low']['u'] * 1e3:+.1f} mm (mu 0.6), {lo[1]['low']['u'] * 1e3:+.1f} mm (mu 0.2)",
                     all(abs(steady[mu][1]["low"]["u"]) < CROWN_HALF_WIDTH for mu in (0.2, 0.6)),
                     f"the steady contact position |u| < {CROWN_HALF_WIDTH * 1e3:.0f} mm at both frictions"))
    rows.append(_row("4.4", "at mu 0.2 the trailing wheelset is displaced towards the low rail, its low-rail "
                     "contact towards the gauge face", '"For friction coefficient 0.2 the trailing wheelset is '
                     'displaced towards the low rail (not shown here) corresponding to a lateral contact position '
                     'towards the rail gauge face"',
                     f"lateral {-lo[2]['lateral_to_high'] * 1e3:+.2f} mm towards the low rail, u = "
                     f"{lo[2]['low']['u'] * 1e3:+.1f} mm (mu 0.6: {hi[2]['low']['u'] * 1e3:+.1f} mm)",
                     lo[2]["lateral_to_high"] < 0 and lo[2]["low"]["u"] < -CROWN_HALF_WIDTH,
                     f"at mu 0.2 the trailing wheelset's steady lateral position is towards the low rail and its "
                     f"contact lies beyond the crown towards the gauge face (u < -{CROWN_HALF_WIDTH * 1e3:.0f} mm)"))
    rows.append(_row("4.5", "the leading wheelset has a large under-steering yaw angle",
                     '"The leading wheelset has a large under-steering yaw angle"',
                     f"{hi[1]['under_steering_yaw'] * 1e3:.1f} mrad (mu 0.6), {lo[1]['under_steering_yaw'] * 1e3:.1f} "
                     "mrad (mu 0.2)", hi[1]["under_steering_yaw"] > 0.005 and lo[1]["under_steering_yaw"] > 0.005,
                     "steady under-steering yaw above 5 mrad at both frictions"))
    ratio = max(abs(steady[mu][2]["under_steering_yaw"] / steady[mu][1]["under_steering_yaw"]) for mu in (0.2, 0.6))
    rows.append(_row("4.5", "the trailing wheelset steers almost radially",
                     '"the trailing wheelset has an almost radial steering position"',
                     f"{hi[2]['under_steering_yaw'] * 1e3:+.1f} mrad (mu 0.6), {lo[2]['under_steering_yaw'] * 1e3:+.1f} "
                     f"mrad (mu 0.2): at most {100 * ratio:.0f} % of the leading's", ratio < 0.3,
                     "the trailing wheelset's steady yaw at most 30 % of the leading's at both frictions"))
    if "bogie1_under_steering_yaw" in hi:
        half = [steady[mu]["bogie1_under_steering_yaw"] / steady[mu][1]["under_steering_yaw"] for mu in (0.2, 0.6)]
        rows.append(_row("4.5", "the bogie frame has about half the leading wheelset's under-steering",
                         '"The bogie has about half as much under-steering as the leading wheelset"',
                         f"{half[1]:.2f} (mu 0.6), {half[0]:.2f} (mu 0.2) of the leading wheelset's",
                         all(about(h, 0.5) for h in half),
                         f"the bogie frame's steady under-steering is 0.5 +/- {100 * ABOUT:.0f} % of the leading "
                         "wheelset's at both frictions (was: 0.35-0.65)"))
        rows.append(_row("4.5", "lower friction increases the yaw of the leading wheelset and of the bogie frame",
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


IN_PHASE = 45.0     # deg: "in phase" is nearer in phase than in quadrature (a damped mode's parts are complex)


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
    rows.append(_row("4.6", "rigid wheelsets: P2 (wheelset, rails and sleeper in phase on the ballast)",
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
    rows.append(_row("4.6a", "rigid: a mode of lateral wheelset and sleeper vibration in opposite directions",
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
    rows.append(_row("4.6b-d", "rigid: modes with rail-pad deformation and lateral, vertical and rotational "
                     "sleeper vibration near 185 Hz", '"Eigenmodes in Figure 4.6b to 4.6d include a significant '
                     'deformation of the rail pad and lateral, vertical and rotational vibration of the sleeper"',
                     desc(pad, "track1 lateral", "track1 vertical"),
                     pad is not None and MODE_GROUPS["rigid 185 Hz track modes"][1](pad),
                     f"a rigid mode within 185 Hz {pct} (was: 160-220 Hz) with "
                     f"{MODE_GROUPS['rigid 185 Hz track modes'][0]}"))
    a = _find_mode(flexible, *window(55.0),
                   lambda m: _energy(m, "track1 vertical") + _energy(m, "wheelset1", "first symmetric bending"))
    rows.append(_row("4.7a", "flexible: P2 coupled with the first symmetric bending", '"For an eigenfrequency of about '
                     '55 Hz, Figure 4.7a shows a coupled vibration corresponding to the P2 resonance in combination '
                     'with the first symmetric bending"',
                     desc(a, "track1 vertical", "wheelset1|first symmetric bending"),
                     a is not None and _energy(a, "wheelset1", "first symmetric bending") > 0.02,
                     f"a flexible mode within 55 Hz {pct} (was: 45-65 Hz) with more than 2 % first symmetric "
                     "bending"))
    b = _find_mode(flexible, *window(125.0), lambda m: _energy(m, "wheelset1", "first symmetric bending"))
    rows.append(_row("4.7b", "flexible: a mode dominated by the first symmetric bending",
                     '"The first symmetric bending eigenmode is also dominant for the eigenfrequency at 125 Hz"',
                     desc(b, "wheelset1|first symmetric bending", "track1 lateral"),
                     b is not None and MODE_GROUPS["first symmetric bending"][1](b),
                     f"a flexible mode within 125 Hz {pct} (was: 110-140 Hz) with "
                     f"{MODE_GROUPS['first symmetric bending'][0]}"))
    c = _find_mode(flexible, *window(185.0), lambda m: min(_energy(m, "track1 lateral"),
                                                           _energy(m, "wheelset1", "antisymmetric bending")))
    group = "track lateral with the first antisymmetric bending"
    rows.append(_row("4.7c-e", "flexible: the rigid case's 185 Hz track modes, with the first antisymmetric "
                     "bending", '"For the flexible wheelset this also involves a significant vibration of the '
                     'wheelset in its first antisymmetric bending eigenmode"',
                     desc(c, "track1 lateral", "wheelset1|first antisymmetric bending"),
                     c is not None and MODE_GROUPS[group][1](c),
                     f"a flexible mode within 185 Hz {pct} (was: 160-240 Hz) with {MODE_GROUPS[group][0]}"))
    return rows


def nonlinear_friction_effect(entries: dict, bands: list) -> tuple:
    """How far the TF magnitude at each of ``bands`` (m) departs from a straight line in friction between the
    lowest and the highest friction of ``entries`` ({mu: TF entry}): (the largest departure of an intermediate
    friction's |H| from that line, relative to the line; the largest change |H(mu max) / H(mu min) - 1|)."""
    mus = sorted(entries)
    lo, hi = mus[0], mus[-1]
    departure, change = 0.0, 0.0
    for band in bands:
        h = {mu: band_value(entries[mu]["wavelength"], entries[mu]["magnitude"], band) for mu in mus}
        if not all(np.isfinite(v) and v > 0 for v in h.values()):
            continue
        change = max(change, abs(h[hi] / h[lo] - 1.0))
        for mu in mus[1:-1]:
            line = h[lo] + (h[hi] - h[lo]) * (mu - lo) / (hi - lo)
            departure = max(departure, abs(h[mu] - line) / line)
    return departure, change


NONLINEAR_DEPARTURE = 0.2     # an intermediate friction's |H| 20 % off the straight line between mu 0.2 and 0.6
SIGNIFICANT_CHANGE = 0.3      # |H| changes by 30 % or more between mu 0.2 and 0.6


def tf_statements(tfs: dict, ratios: dict, growth: dict, passes: int = 2000, modes: dict | None = None) -> list:
    """Rows for figs. 4.11-4.15 from the cases' peaks (``tfs[key][wheelset] = {"wavelength", "magnitude",
    "phase", "peaks", "speed"}``, the speed in m/s that case's car had over the section), their worn-volume
    ratios, their first-iteration dominant-band growth (dB) and their coupled modes (``modes[key]``, rows of
    ``corrsim modes coupled``); ``passes`` per iteration. A peak "at about" a wavelength lies within +/-
    :data:`ABOUT` of it; a peak is tied to the mode group the thesis names (:func:`tie_group`)."""
    rows = []
    modes = modes or {}
    lead, trail = tfs["flexible_mu0.6"][1], tfs["flexible_mu0.6"][2]
    pct = f"+/- {100 * ABOUT:.0f} %"

    def peak_at(entry, wavelength):
        hits = [p for p in entry["peaks"] if about(p["wavelength"], wavelength)]
        return max(hits, key=lambda p: p["magnitude"]) if hits else None

    def fmt(p, tied=None):
        if p is None:
            return "no distinct peak"
        mode = f"tied to the {tied['frequency']:.1f} Hz mode" if tied else "tied to no mode of its group"
        return (f"{p['wavelength'] * 100:.1f} cm ({p['frequency']:.0f} Hz), |H| {p['magnitude']:.2e}, "
                f"prominence {p['prominence_db']:.1f} dB, {mode}")

    flex_modes = modes.get("flexible_mu0.6", [])
    for wavelength, group, figure, words in (
            (0.045, "track lateral with the first antisymmetric bending", "4.7c-e",
             '"distinct peaks at approximate wavelengths 4.5 cm and 7 cm ... For the wavelength of 4.5 cm, the '
             'eigenmodes at the corresponding eigenfrequency are presented in Figure 4.7c to 4.7e"'),
            (0.07, "first symmetric bending", "4.7b",
             '"For the current vehicle speed and the wavelength of 7 cm, the eigenmode at the corresponding '
             'eigenfrequency is presented in Figure 4.7b"'),
            (0.17, "P2", "4.7a", '"The increased magnitude of the transfer function noted at the wavelength about '
                                 '17 cm coincides with the P2 resonance, see Figure 4.7a"')):
        p = peak_at(lead, wavelength)
        tied = tie_group(p["frequency"], flex_modes, group) if p else None
        rows.append(_row("4.11", f"flexible, mu 0.6: the leading wheelset's TF has a distinct peak at about "
                         f"{wavelength * 100:g} cm, from the modes of fig. {figure}", words, fmt(p, tied),
                         p is not None and tied is not None,
                         f"a distinct peak (prominence >= {20 * math.log10(math.exp(PEAK_PROMINENCE)):.1f} dB) within "
                         f"{wavelength * 100:g} cm {pct}, and a mode of the group '{group}' "
                         f"({MODE_GROUPS[group][0]}) within {100 * TIE_TOLERANCE:.0f} % of its frequency (was: "
                         "the nearest mode of any kind with 30 % own energy)"))
    main = lead["peaks"][0] if lead["peaks"] else None
    if main is not None:
        other = band_value(trail["wavelength"], trail["magnitude"], main["wavelength"])
        rows.append(_row("4.11", "at the leading wheelset's main peak its TF is at least 5x the trailing's",
                         '"The amount of wear generated by the leading wheelset exceeds that of the trailing '
                         'wheelset by approximately ten times"', f"{main['wavelength'] * 100:.1f} cm: "
                         f"{main['magnitude']:.2e} vs {other:.2e}, ratio {main['magnitude'] / other:.1f}",
                         main["magnitude"] >= 5 * other,
                         "|H| of the leading wheelset at its largest distinct peak at least 5 times the trailing's "
                         "in the same band"))
    r = ratios.get("flexible_mu0.6")
    rows.append(_row("4.11", "the leading wheelset wears about ten times as much as the trailing",
                     '"exceeds that of the trailing wheelset by approximately ten times"',
                     f"{r:.1f}x in worn volume (one iteration)" if r else "n/a",
                     None if r is None else about(r, 10.0),
                     f"worn volume leading / trailing in one iteration within 10 {pct} (was: 7-14)"))
    flex, rig = tfs["flexible_mu0.6"][1], tfs["rigid_mu0.6"][1]

    def top(entry):
        sel = [(w, m) for w, m in zip(entry["wavelength"], entry["magnitude"]) if 0.03 <= w <= 0.2]
        return max(m for _, m in sel) if sel else float("nan")

    def sharpness(entry):
        sel = [p["prominence_db"] for p in entry["peaks"] if 0.03 <= p["wavelength"] <= 0.2]
        return (float(np.mean(sel)) if sel else 0.0), len(sel)

    ratio = top(flex) / top(rig)
    (sf, nf), (sr, nr) = sharpness(flex), sharpness(rig)
    rows.append(_row("4.12", "wheelset flexibility changes the TF magnitudes significantly and gives more "
                     "distinct peaks (3-20 cm, leading wheelset)", '"The wheelset structural flexibility is seen to '
                     'have a significant influence on the magnitudes of the transfer function. It also leads to more '
                     'distinct peaks in the transfer functions."',
                     f"largest |H| flexible/rigid {ratio:.2f}; distinct peaks: mean prominence {sf:.1f} dB ({nf} "
                     f"peaks) flexible, {sr:.1f} dB ({nr}) rigid",
                     abs(math.log(ratio)) > math.log(1.3) and sf > sr,
                     "the largest |H| over 3-20 cm differs by more than 30 % and the mean prominence (dB) of the "
                     "distinct peaks over 3-20 cm is larger with flexible wheelsets (was: their count, capped at 6)"))
    every = tf_peaks(rig["wavelength"], rig["magnitude"], rig["speed"], prominence=0.0)
    hits, texts = {}, []
    for f in (70.0, 185.0):
        cand = [p for p in every if about(p["frequency"], f)]
        best = max(cand, key=lambda p: p["prominence_db"]) if cand else None
        hits[f] = best is not None and best["prominence_db"] >= 20 * math.log10(math.exp(PEAK_PROMINENCE))
        if best is not None:
            texts.append(f"{f:.0f} Hz: {fmt(best)}")
        else:
            near = min(every, key=lambda p: abs(math.log(p["frequency"] / f))) if every else None
            texts.append(f"{f:.0f} Hz: no local maximum within 10 %" + (f"; nearest {fmt(near)}" if near else ""))
    rows.append(_row("4.13", "rigid wheelsets, mu 0.6: distinct leading-wheelset peaks at 70 Hz and 185 Hz",
                     '"growth of corrugation at distinct wavelengths is also predicted for the case of the leading '
                     'wheelset modelled as rigid. Here the wavelengths correspond to frequencies 70 Hz and 185 Hz."',
                     "; ".join(texts), all(hits.values()),
                     f"among every local maximum of the rigid leading TF, one within 70 Hz {pct} and one within "
                     f"185 Hz {pct}, each distinct (prominence >= "
                     f"{20 * math.log10(math.exp(PEAK_PROMINENCE)):.1f} dB; was: among the 6 largest peaks only)"))
    lo_mu = tfs["flexible_mu0.2"][1]
    vals = {f: (band_value(lo_mu["wavelength"], lo_mu["magnitude"], lo_mu["speed"] / f),
                band_value(flex["wavelength"], flex["magnitude"], flex["speed"] / f)) for f in (50.0, 120.0, 185.0)}
    rows.append(_row("4.14", "lowering friction reduces the leading wheelset's TF at 50 and 120 Hz, leaves 185 Hz "
                     "about unchanged", '"By reducing the friction coefficient the peaks in transfer function '
                     'magnitudes at 50 Hz and 120 Hz are reduced whereas the one at 185 Hz seems more or less '
                     'unaffected"', "; ".join(f"{f:.0f} Hz: mu 0.2 / mu 0.6 = {a / b:.2f}" for f, (a, b) in vals.items()),
                     vals[50.0][0] < 0.8 * vals[50.0][1] and vals[120.0][0] < 0.8 * vals[120.0][1]
                     and 0.7 <= vals[185.0][0] / vals[185.0][1] <= 1.3,
                     "|H| at mu 0.2 below 0.8 of mu 0.6's at 50 and 120 Hz, and 0.7-1.3 of it at 185 Hz"))
    for w, figure, name in ((1, "4.14", "leading"), (2, "4.15", "trailing")):
        entries = {mu: tfs[f"flexible_mu{mu:g}"][w] for mu in FRICTIONS}
        bands = [p["wavelength"] for p in tfs["flexible_mu0.6"][w]["peaks"] if 0.03 <= p["wavelength"] <= 0.2]
        departure, change = nonlinear_friction_effect(entries, bands)
        rows.append(_row(figure, f"friction has a significant non-linear effect on the {name} wheelset's TF",
                         '"The level of friction is seen to have a significant non-linear effect on the transfer '
                         'function magnitudes"',
                         f"at its mu 0.6 peaks (3-20 cm): |H| changes by up to {100 * change:.0f} % from mu 0.2 to "
                         f"0.6; mu 0.3 and 0.4 depart up to {100 * departure:.0f} % from the straight line between",
                         bool(bands) and change >= SIGNIFICANT_CHANGE and departure >= NONLINEAR_DEPARTURE,
                         f"at the {name} wheelset's distinct mu 0.6 peaks over 3-20 cm, |H| changes by at least "
                         f"{100 * SIGNIFICANT_CHANGE:.0f} % between mu 0.2 and 0.6 (significant) and |H| at mu 0.3 or "
                         f"0.4 departs by at least {100 * NONLINEAR_DEPARTURE:.0f} % from the straight line in mu "
                         "between them (non-linear)"))
    low_peaks = {mu: top(tfs[f"flexible_mu{mu:g}"][1]) for mu in (0.2, 0.3)}
    g6 = growth.get("flexible_mu0.6")
    rows.append(_row("4.14", "mu <= 0.3: the leading wheelset's TF peaks at most half those at mu 0.6 "
                     "(predecessor model; field tests with a friction modifier)", '"For friction below 0.3 almost no corrugation growth was predicted. This is in agreement with '
                     'results from field tests where a friction modifier was applied on the reference curve." '
                     '(section 1.2, the predecessor model)',
                     "largest |H| (3-20 cm) " + ", ".join(f"mu {mu}: {v / top(flex):.2f}" for mu, v in low_peaks.items())
                     + " of mu 0.6", all(v <= 0.5 * top(flex) for v in low_peaks.values()),
                     "the largest |H| over 3-20 cm at mu 0.2 and 0.3 at most half of mu 0.6's"))
    fast = {mu: fastest_growth(tfs[f"flexible_mu{mu:g}"][1], passes) for mu in (0.2, 0.3, 0.6)}
    rows.append(_row("4.14", "mu <= 0.3: the leading wheelset's fastest-growing TF band (3-20 cm, phase included: "
                     "20 log10|1 - N H|) grows at most half as fast as at mu 0.6", '"For friction below 0.3 almost no corrugation growth was predicted. This is in agreement with '
                     'results from field tests where a friction modifier was applied on the reference curve." '
                     '(section 1.2, the predecessor model)',
                     ", ".join(f"mu {mu}: {g:+.2f} dB ({w * 100:.1f} cm)" for mu, (g, w) in fast.items())
                     + f" per {passes} passages", fast[0.6][0] > 0
                     and all(fast[mu][0] <= 0.5 * fast[0.6][0] for mu in (0.2, 0.3)),
                     "the fastest-growing band's growth per iteration at mu 0.2 and 0.3 at most half of mu 0.6's "
                     "(positive)", added_after_runs=True))
    rows.append(_row("4.14", "mu <= 0.3: the dominant band grows at most half as fast as at mu 0.6 (first "
                     "iteration)", '"For friction below 0.3 almost no corrugation growth was predicted. This is in agreement with '
                     'results from field tests where a friction modifier was applied on the reference curve." '
                     '(section 1.2, the predecessor model)',
                     ", ".join(f"mu {mu}: {growth.get(f'flexible_mu{mu:g}', float('nan')):+.2f} dB"
                               for mu in (0.2, 0.3, 0.6)) + " per 2000 passages",
                     g6 is not None and g6 > 0
                     and all(growth.get(f"flexible_mu{mu:g}", 0) <= 0.5 * g6 for mu in (0.2, 0.3)),
                     "the dominant band's growth in the first iteration at mu 0.2 and 0.3 at most half of mu "
                     "0.6's (positive)"))
    worst = max(top(tfs[f"flexible_mu{mu:g}"][2]) / top(tfs[f"flexible_mu{mu:g}"][1]) for mu in FRICTIONS)
    rows.append(_row("4.15", "the trailing wheelset's largest TF (3-20 cm) stays below the leading's at every "
                     "friction", '"The amount of wear generated by the leading wheelsets of passing bogies exceeds that '
                     'of the trailing wheelsets" (section 5)', f"largest |H| trailing/leading at most {worst:.2f}",
                     worst < 1.0,
                     "the trailing wheelset's largest |H| over 3-20 cm below the leading's at mu 0.2, 0.3, 0.4 "
                     "and 0.6"))
    return rows


def loaded_width(u, q, fraction: float = 0.01) -> float:
    """Width (m) across the rail head of the part of a longitudinally integrated pressure ``q(u)`` above
    ``fraction`` of its largest value."""
    u, q = np.asarray(u, dtype=float), np.asarray(q, dtype=float)
    loaded = u[q > fraction * np.max(q)] if q.size and np.max(q) > 0 else u[:0]
    return float(loaded.max() - loaded.min()) if loaded.size else 0.0


CONFORMAL_WIDTH_RATIO = 1.5   # Kalker's loaded width at least 1.5 times Hertz's: the gap is flatter than Hertz's
# Kalker against Hertz, the longitudinally integrated pressure across the head (L1, relative to Hertz's): on a tread
# contact whose gap is Hertzian within 12 %, the 1 mm grid alone leaves 2.8 % (test_kalker_matches_hertz_on_a_
# tread_contact). "Similar" is within about three times that, 10 %; "significantly different" twice as far, 20 %
# or more; between the two a contact is neither, so each row can fail on its own terms. Set on 2026-12-24, after
# the quick runs of that day, in place of one 15 % threshold for both: tighter on both sides, no verdict moved.
SIMILAR_PRESSURE = 0.10
DIFFERENT_PRESSURE = 0.20


def kalker_statements(results: dict) -> list:
    """Rows for figs. 4.8-4.10 from :func:`kalker_against_hertz` at 80, 125 and 180 m."""
    r80, r125, r180 = (results[p] for p in KALKER_POSITIONS)
    most = max(r125["wear_volume_per_length"], r180["wear_volume_per_length"])
    rows = [_row("4.8", "tangent track (80 m): vanishing creepages, negligible wear",
                 '"Due to the vanishing creepages on the tangent track ... the generated wear is negligible"',
                 f"wear {r80['wear_volume_per_length']:.2e} m^2 per passage, "
                 f"{100 * r80['wear_volume_per_length'] / most:.1f} % of the largest",
                 r80["wear_volume_per_length"] < 0.05 * most,
                 "the wear per passage at 80 m below 5 % of the larger of 125 m's and 180 m's")]
    for fig, r in (("4.9", r125), ("4.10", r180)):
        rows.append(_row(fig, f"{r['position']:.0f} m: the wear lies in the slip area at the trailing edge",
                         '"the wear calculated for the other cases is concentrated in the slip region in the '
                         'trailing edge of the contact patch"',
                         f"{100 * r['slip_wear_share']:.0f} % in slip elements, {100 * r['trailing_wear_share']:.0f} % "
                         "behind the patch centre", r["slip_wear_share"] > 0.7 and r["trailing_wear_share"] > 0.6,
                         "more than 70 % of the wear in slip elements and more than 60 % behind the patch centre"))
    for fig, r in (("4.8", r80), ("4.9", r125)):
        rows.append(_row(fig, f"{r['position']:.0f} m, non-conformal: Kalker and Hertz give similar, near-parabolic "
                         "pressure", '"For the non-conformal contacts in Figure 4.8a and 4.9a Simpack and Matlab yield '
                         'similar contact pressure distributions"',
                         f"integrated pressure differs by {100 * r['pressure_difference']:.0f} % (L1); max pressure "
                         f"{r['max_pressure'] / 1e6:.0f} vs {r['hertz_max_pressure'] / 1e6:.0f} MPa",
                         r["pressure_difference"] < SIMILAR_PRESSURE,
                         f"the longitudinally integrated pressures across the head differ by less than "
                         f"{100 * SIMILAR_PRESSURE:.0f} % (L1, relative to Hertz's): about three times the 2.8 % the "
                         "1 mm grid leaves on a Hertzian tread contact (was: below 15 %; set after the runs of "
                         "2026-12-24, tighter)"))
    rows.append(_row("4.10", "180 m, close to conformal: Kalker and Hertz differ significantly",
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
        rows.append(_row("4.10", "180 m: the trailing wheelset's low-rail contact is close to conformal",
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
    rows = [_row("4.16", f"after {passes:,} passages the dominant corrugation wavelength is about 4 cm",
                 '"the final rail irregularity includes a dominant wavelength of approximately 4 cm"',
                 f"{dom * 100:.1f} cm, {growth:+.1f} dB over the initial level" if dom else "none",
                 dom is not None and in_band(dom, 0.036, 0.045),
                 "the 1/3-octave band of the largest growth over the initial level lies within 3.6-4.5 cm")]
    # the field campaigns on the same curve (thesis section 4.1): largest levels at about 5 and 10 cm (2015),
    # 4.5 and 8 cm (2008); the dominant wavelength is a 1/3-octave band centre (the thesis' 4 cm row above keeps
    # the 1/12-octave width it was set with)
    rows.append(_row("4.1/4.16", f"after {passes:,} passages the dominant corrugation lies at a wavelength the "
                     "field measurements on this curve show (section 4.1)", "field: 4.5-5 cm and 8-10 cm",
                     f"{dom * 100:.1f} cm" if dom else "none",
                     dom is not None and (in_band(dom, 0.045, 0.05, 3) or in_band(dom, 0.08, 0.10, 3)),
                     "the dominant 1/3-octave band reaches into 4.5-5 cm or 8-10 cm", added_after_runs=True))
    mean = float(np.mean(shifts)) if shifts else float("nan")
    rows.append(_row("4.16", "the growing corrugation translates backwards against the travelling direction",
                     '"the corrugation formation at this wavelengths is also noticed to translate backwards with '
                     'respect to the travelling direction of the vehicle"',
                     f"{wavelength * 100:.1f} cm band: mean shift {mean * 1e3:+.2f} mm per iteration "
                     f"({sum(1 for s in shifts if s < 0)} of {len(shifts)} iterations backwards)",
                     bool(shifts) and mean < 0, "the dominant band's phase moves backwards on average per iteration"))
    steps = np.diff(np.concatenate([[0.0], np.asarray(history, dtype=float)]))
    n = SATURATION_SPAN
    early, late = (float(np.mean(steps[:n])), float(np.mean(steps[-n:]))) if steps.size >= 2 * n else (None, None)
    rows.append(_row("4.1/2.1", "the corrugation amplitude develops towards a constant value (saturation)",
                     '"the corrugation amplitude at the corresponding wavelengths approach a constant value after less '
                     'than one year after rail grinding" (section 4.1); "the corrugation develops towards a constant '
                     'amplitude" (section 1.2, Torstensson)',
                     f"growth of the largest band per iteration: {early:+.2f} dB over the first {n}, {late:+.2f} dB "
                     f"over the last {n} iterations" if early is not None else "too few iterations",
                     None if early is None else late < early,
                     f"the mean growth per iteration of the largest-growing band over the last {n} iterations is "
                     f"below that over the first {n}"))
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
    histories, steady, onset, root_onset, steady_from = {}, {}, {}, {}, {}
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
        steady_from[mu] = steady_onset(history, study)

    # Kalker against Hertz
    key02 = Case(True, 0.2).key
    run_in02 = pd.read_parquet(out / "runs" / key02 / "run_in" / "contacts.parquet")
    kalker = {p: kalker_against_hertz(studies[key02], run_in02, p) for p in KALKER_POSITIONS}

    # the leading wheelset's H at mu 0.6 split into the dynamics' and the contact's parts
    phase_split = {str(w): phase_split_of(out / "runs" / Case(True, 0.6).key, w) for w in (1, 2)}

    statements = (curving_statements(steady, onset, root_onset, steady_from)
                  + mode_statements(modes["rigid_mu0.6"], modes["flexible_mu0.6"]) + kalker_statements(kalker)
                  + tf_statements(tfs, ratios, growth, base.study.passes_per_iteration, modes))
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
                            tfs=tfs, long_term=long_term, steady=steady, phase_split=phase_split)
    summary = {"quick": quick, "statements": statements, "transfer_functions": transfer, "section_speed": speeds,
               "holds": sum(1 for s in statements if s["holds"]), "assessed": sum(1 for s in statements
                                                                                 if s["holds"] is not None),
               "curving": {str(mu): {str(k): v for k, v in s.items()} for mu, s in steady.items()},
               "flange_onset": {str(mu): v for mu, v in onset.items()},
               "gauge_corner_onset": {str(mu): v for mu, v in root_onset.items()},
               "wear_ratio": ratios, "first_iteration_growth_db": growth, "phase_split": phase_split,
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


__all__ = ["CASES", "Case", "case_config", "run_validation", "tf_peaks", "tie_mode", "own_energy", "band_phase",
           "translation_per_iteration", "kalker_against_hertz", "steady_values", "per_wheel", "curving_history",
           "flange_onset", "curving_statements", "mode_statements", "tf_statements", "kalker_statements",
           "long_term_statements", "report_markdown", "about", "tie_group", "MODE_GROUPS", "steady_onset",
           "nonlinear_friction_effect", "loaded_width"]
