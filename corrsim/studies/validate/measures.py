"""What ``corrsim validate`` measures in its runs: transfer-function peaks tied to coupled modes, the
phase split, the curving histories and their steady state and flange onset, Kalker against Hertz on single
contacts, and the translation of the corrugation over the long run.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from corrsim.errors import ConfigError
from corrsim.analysis.modes import MIN_OWN_ENERGY, own_energy
from corrsim.study.rail_state import LEFT
from corrsim.analysis.spectra import band_growth_db
from corrsim.studies.validate.criteria import (ABOUT, FLANGE_ANGLE, KALKER_WHEELSET, PEAK_PROMINENCE, STEADY_RANGE,
                                               STEADY_TOLERANCE, TIE_TOLERANCE)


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
    from corrsim.analysis.transfer import transfer_functions
    from corrsim.record.rundir import RunDirectory

    study = RunDirectory(run).study()
    out = {}
    for w, (_, wl, h) in transfer_functions(study.config, run, study.studied_side).items():
        ok = np.isfinite(h)
        out[int(w)] = (wl[ok], np.abs(h[ok]), np.angle(h[ok]))
    return out


def phase_split_of(run: Path, wheelset: int = 1, iteration: int = 1) -> dict:
    """The split of one wheelset's H in a run's ``iteration`` into the dynamics' and the contact's parts
    (:mod:`corrsim.analysis.transfer_split`), along the wheelset's own running band (as :func:`transfer_function_of`),
    over the nodes between the ramps: {"band_u" (m), "semi_axis_a" (m), "bands": rows of
    :func:`corrsim.analysis.transfer_split.split_table` for 3-20 cm}."""
    import pandas as pd

    from corrsim.study.rail_state import RailState
    from corrsim.analysis.transfer import read_wear, running_band
    from corrsim.record.rundir import RunDirectory
    from corrsim.analysis.spectra import band_mean, kept, rail_line
    from corrsim.analysis.transfer_split import contact_lines, split, split_table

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

    from corrsim.run.iterate import RUN_IN_RECORD_DISTANCE
    from corrsim.record.rundir import RunDirectory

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

    from corrsim.run.reevaluation import one_contact_per_sample
    from corrsim.study.study import SIDES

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
    from corrsim.study.rail_state import RailState
    from corrsim.record.rundir import RunDirectory
    from corrsim.analysis.spectra import kept, rail_line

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
