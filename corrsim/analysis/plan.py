"""``corrsim plan``: passages (and days) until a grinding criterion is met, from a run's roughness growth.

Criteria (``--limit``):

* ``iso3095+X``: a 1/3-octave level of the studied rail's roughness along its running band exceeds the ISO 3095
  limit of its band plus X dB (any band within ``bands``);
* ``level:L``: a 1/3-octave level exceeds L dB re 1 um (any band within ``bands``);
* ``depth:D``: the peak-to-peak depth (m) of the roughness band-passed to ``bands`` exceeds D.

Where an iteration of the run already meets the criterion, the passages are interpolated between the two
iterations around the crossing (linearly in dB, or in log depth). Otherwise they are extrapolated from a
least-squares fit over the last ``fit_last`` iterations: a level in dB grows linearly with the passages when
the roughness grows exponentially (as it does in the linear regime of the thesis' model, where each passage
adds a fixed fraction H of the roughness), and so does the log of a depth. The output says which, and gives the
fit's standard error as a range of passages (one sigma of the crossing, from the fit's covariance). A fit that
does not grow, or a crossing beyond ``horizon`` times the simulated passages, is answered as not reached
(``"reached": false`` with the horizon in passages): the extrapolation cannot promise it, and within that horizon
no grinding is needed.

For a sweep directory (``sweep.json``) every run is planned and one row per run is returned.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from corrsim.errors import ConfigError

DB_PER_NEPER = 20.0 / math.log(10.0)     # a level in dB of an amplitude growing as exp(a n) rises 8.686 a per unit n


@dataclass(frozen=True)
class Criterion:
    """A grinding criterion: ``kind`` "iso3095" (margin in dB above the ISO 3095 limit), "level" (dB re 1 um)
    or "depth" (peak-to-peak, m), within wavelengths ``bands`` (m, shortest, longest)."""

    kind: str
    value: float
    bands: tuple

    @classmethod
    def parse(cls, text: str, bands: tuple) -> "Criterion":
        text = (text or "").strip().lower()
        try:
            if text.startswith("iso3095"):
                rest = text[len("iso3095"):]
                value = float(rest) if rest else 0.0
                kind = "iso3095"
            elif text.startswith("level:"):
                kind, value = "level", float(text[len("level:"):])
            elif text.startswith("depth:"):
                kind, value = "depth", float(text[len("depth:"):])
            else:
                raise ValueError
        except ValueError:
            raise ConfigError(f"--limit must be iso3095+DB, level:DB or depth:METRES, got {text!r}") from None
        if not math.isfinite(value) or (kind == "depth" and not value > 0):
            raise ConfigError(f"--limit {text}: the value must be finite{' and positive' if kind == 'depth' else ''}")
        lo, hi = bands
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
            raise ConfigError(f"--bands must be SHORTEST:LONGEST wavelengths in m with 0 < shortest < longest, got "
                              f"{lo}:{hi}")
        return cls(kind, value, (float(lo), float(hi)))

    def describe(self) -> str:
        lo, hi = (f"{b * 100:g} cm" for b in self.bands)
        if self.kind == "iso3095":
            return f"a 1/3-octave level {self.value:+g} dB above the ISO 3095 limit, {lo}-{hi}"
        if self.kind == "level":
            return f"a 1/3-octave level above {self.value:g} dB re 1 um, {lo}-{hi}"
        return f"a peak-to-peak depth above {self.value * 1e6:g} um in the {lo}-{hi} band"


@dataclass
class Plan:
    """The passages until the criterion is met, and how they were found."""

    run: str
    criterion: str
    passages: float | None          # None: not reached within the horizon
    days: float | None
    method: str                     # "within the simulation", "extrapolated" or "not reached within the horizon"
    wavelength: float | None        # m, the band that meets it first (level criteria), or comes nearest
    passages_range: tuple | None    # one sigma of the fit's crossing (extrapolated), or the two iterations
    simulated_passages: int
    fit: dict = field(default_factory=dict)
    history: dict = field(default_factory=dict)    # passes and the criterion's measure per iteration
    reached: bool = True            # False: no band reaches the limit within horizon_passages (an answer)
    horizon_passages: float | None = None           # how far the extrapolation is trusted (passages)

    def to_dict(self) -> dict:
        return asdict(self)


def _measures(run: Path, criterion: Criterion):
    """Passages per iteration (0 .. n) and, per iteration, the measure: levels per band (dB, columns by band
    centre) for level criteria, or the band-passed peak-to-peak depth (m)."""
    from corrsim.study.rail_state import RailState
    from corrsim.record.rundir import RunDirectory
    from corrsim.analysis.roughness import third_octave_levels
    from corrsim.analysis.spectra import kept, rail_line
    from corrsim.study.study import SIDES

    rundir = RunDirectory(run)
    if not rundir.config_file.is_file():
        raise ConfigError(f"{run} is not a corrsim iterate run directory (no config.toml)")
    config = rundir.load_config()
    n = rundir.completed_iterations()
    if n < 2:
        raise ConfigError(f"{run}: {n} completed iteration(s); planning needs at least 2")
    band_u = float(rundir.spectra(1)["band_u"])
    try:
        side = SIDES.index(rundir.iteration_summary(1, ("side",))["side"])
    except (KeyError, TypeError, ValueError):
        raise ConfigError(f"{run}: iteration 1's spectra.json or summary.json is incomplete") from None
    passes = np.arange(n + 1) * config.study.passes_per_iteration
    rails = [RailState.load(rundir.iteration(k) / "rail.npz") for k in range(n + 1)]
    lo, hi = criterion.bands
    if criterion.kind == "depth":
        values = []
        for rail in rails:
            line = rail_line(rail, side, band_u)[kept(rail)]
            values.append(band_peak_to_peak(line, rail.dx, lo, hi))
        return passes, np.array(values), None, config
    levels = []
    for rail in rails:
        centres, lev = third_octave_levels(rail_line(rail, side, band_u)[kept(rail)], rail.dx,
                                           config.roughness.shortest, config.roughness.longest)
        levels.append(lev)
    levels = np.array(levels)
    inside = (centres >= lo / 1.03) & (centres <= hi * 1.03) & np.all(np.isfinite(levels), axis=0)
    if not inside.any():
        raise ConfigError(f"--bands {lo}:{hi}: no 1/3-octave band of the run lies there "
                          f"(its range is {config.roughness.shortest}-{config.roughness.longest} m)")
    return passes, levels[:, inside], centres[inside], config


def band_peak_to_peak(line, dx: float, shortest: float, longest: float) -> float:
    """Peak-to-peak (m) of ``line`` (m, spacing ``dx``) band-passed to wavelengths [shortest, longest] (m) by
    zeroing its other Fourier components. The record's ends are tapered over two longest wavelengths (a cosine
    taper) and left out of the peak search: a sharp band-pass rings for a long way from the jump that a
    record's two ends make when joined (it overstated a sine's depth by 10-15 %). The band's edges roll off
    over a third of an octave (raised cosine) for the same reason."""
    z = np.asarray(line, dtype=float) - np.mean(line)
    taper = int(math.ceil(2 * longest / dx))
    if z.size > 4 * taper:
        ramp = 0.5 - 0.5 * np.cos(np.pi * np.arange(taper) / taper)
        z = z.copy()
        z[:taper] *= ramp
        z[-taper:] *= ramp[::-1]
    spec = np.fft.rfft(z)
    k = np.fft.rfftfreq(z.size, dx)
    spec *= _band_weight(k, 1.0 / longest, 1.0 / shortest)
    filtered = np.fft.irfft(spec, z.size)
    if filtered.size > 4 * taper:
        filtered = filtered[taper:-taper]
    return float(filtered.max() - filtered.min())


def _band_weight(k, k_low: float, k_high: float, roll: float = 2.0 ** (1.0 / 3.0)) -> np.ndarray:
    """1 inside [k_low, k_high] (1/m), falling to 0 over a factor ``roll`` outside each edge (raised cosine in
    log wavenumber)."""
    w = np.zeros_like(k)
    inside = (k >= k_low) & (k <= k_high)
    w[inside] = 1.0
    with np.errstate(divide="ignore"):
        logk = np.log(np.maximum(k, 1e-300))
    for edge, sign in ((k_low, -1.0), (k_high, 1.0)):
        t = sign * (logk - math.log(edge)) / math.log(roll)       # 0 at the edge, 1 a third of an octave out
        skirt = (t > 0) & (t < 1)
        w[skirt] = np.maximum(w[skirt], 0.5 + 0.5 * np.cos(np.pi * t[skirt]))
    return w


def _crossing_fit(n, y, target, fit_last: int):
    """Least squares y = a + b n over the last ``fit_last`` points; the crossing n* of ``target`` and its one-sigma
    range from the fit's covariance (delta method)."""
    n_fit, y_fit = n[-fit_last:], y[-fit_last:]
    design = np.column_stack([np.ones_like(n_fit, dtype=float), n_fit.astype(float)])
    coef, *_ = np.linalg.lstsq(design, y_fit, rcond=None)
    a, b = float(coef[0]), float(coef[1])
    resid = y_fit - design @ coef
    dof = max(n_fit.size - 2, 1)
    sigma2 = float(resid @ resid) / dof
    cov = sigma2 * np.linalg.inv(design.T @ design)
    fit = {"iterations": int(n_fit.size), "intercept": a, "slope_per_passage": b,
           "residual_rms": math.sqrt(sigma2) if n_fit.size > 2 else 0.0}
    if not b > 0:
        return None, None, fit
    crossing = (target - a) / b
    grad = np.array([-1.0 / b, -(target - a) / b ** 2])
    spread = math.sqrt(max(float(grad @ cov @ grad), 0.0))
    return crossing, (crossing - spread, crossing + spread), fit


def plan_run(run, criterion: Criterion, fit_last: int = 5, passages_per_day: float | None = None,
             horizon: float = 10.0) -> Plan:
    """The :class:`Plan` of one ``corrsim iterate`` run directory."""
    run = Path(run)
    if fit_last < 2:
        raise ConfigError(f"--fit-last must be at least 2, got {fit_last}")
    if passages_per_day is not None and not (math.isfinite(passages_per_day) and passages_per_day > 0):
        raise ConfigError(f"--passages-per-day must be positive, got {passages_per_day}")
    passes, measure, centres, config = _measures(run, criterion)
    fit_last = min(fit_last, passes.size)
    simulated = int(passes[-1])
    if criterion.kind == "depth":
        if not np.all(measure > 0):
            raise ConfigError(f"{run}: the roughness has no content in the {criterion.describe()}")
        columns = np.log(measure)[:, None]
        targets = np.array([math.log(criterion.value)])
    else:
        columns = measure
        if criterion.kind == "iso3095":
            from corrsim.analysis.roughness import iso3095_bands

            c, limit, _ = iso3095_bands(config.roughness.shortest, config.roughness.longest)
            targets = np.array([limit[int(np.argmin(np.abs(np.log(c / w))))] for w in centres]) + criterion.value
        else:
            targets = np.full(centres.size, criterion.value)
    best = None
    for j in range(columns.shape[1]):
        y, target = columns[:, j], targets[j]
        hit = np.flatnonzero(y >= target)
        if hit.size:
            k = int(hit[0])
            if k == 0:
                crossing, span, method, fit = 0.0, (0.0, 0.0), "met by the initial rail", {}
            else:
                t = (target - y[k - 1]) / (y[k] - y[k - 1])
                crossing = float(passes[k - 1] + t * (passes[k] - passes[k - 1]))
                span, method, fit = (float(passes[k - 1]), float(passes[k])), "within the simulation", {}
        else:
            crossing, span, fit = _crossing_fit(passes, y, target, fit_last)
            method = "extrapolated"
            if crossing is None or crossing > horizon * max(simulated, 1):
                continue
        if best is None or crossing < best[0]:
            best = (crossing, span, method, fit, j)
    depth = criterion.kind == "depth"

    def history_of(j):
        return {"passes": passes.tolist(), "measure": (np.exp(columns[:, j]) if depth else columns[:, j]).tolist(),
                "target": float(math.exp(targets[j]) if depth else targets[j]),
                "unit": "m (peak to peak)" if depth else "dB re 1 um", "log_fit": depth}

    reach = float(horizon * max(simulated, 1))
    if best is None:
        # an answer, not an error: no band reaches the limit within the horizon (no grinding needed that long).
        # The band nearest to its limit now is the one shown.
        j = int(np.argmax(columns[-1] - targets))
        return Plan(str(run), criterion.describe(), None, None,
                    f"not reached within {horizon:g} times the simulated passages",
                    None if centres is None else float(centres[j]), None, simulated,
                    _crossing_fit(passes, columns[:, j], targets[j], fit_last)[2], history_of(j), False, reach)
    crossing, span, method, fit, j = best
    return Plan(str(run), criterion.describe(), float(crossing),
                None if passages_per_day is None else float(crossing / passages_per_day), method,
                None if centres is None else float(centres[j]), tuple(float(v) for v in span), simulated, fit,
                history_of(j), True, reach)


__all__ = ["Criterion", "Plan", "plan_run", "band_peak_to_peak"]
