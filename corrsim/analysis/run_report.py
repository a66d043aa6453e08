"""What ``corrsim report`` shows of a run directory, computed and not drawn: :class:`RunReport` holds the rail
lines of a few iterations, the summary (worn volumes, band levels, dominant wavelength, growth, the transfer
functions' peaks) and the transfer functions per wheelset and per traffic class; :mod:`corrsim.figures.report`
draws it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from corrsim.analysis.growth import final_summary
from corrsim.analysis.spectra import fastest_growth, rail_line
from corrsim.analysis.transfer import read_wear, tf_entry, transfer_functions
from corrsim.errors import ConfigError
from corrsim.record.results import load_results
from corrsim.record.rundir import RunDirectory
from corrsim.study.rail_state import RailState


@dataclass
class RunReport:
    """A run directory's report, as data.

    - ``summary``: :func:`corrsim.analysis.growth.final_summary` plus ``transfer_function_peaks`` (per wheelset)
      and, for a traffic mix, ``transfer_function_peaks_by_class``;
    - ``rail_lines``: {iteration: (x (m), roughness the wheels roll on along the running band (m))} after 0, 1/4,
      1/2, 3/4 and all iterations, and the section's ramps ``ramps`` [(x0, x1)] (m) left out of the spectra;
    - ``transfer``: {wheelset: (label, entry)} with entry {"wavelength", "magnitude", "phase", "peaks"};
    - ``class_transfer``: {(class, wheelset): (wavelength (m), |H|)} of each traffic class alone;
    - ``last_wear``: the last iteration's wear arrays (u, and wheelset<k> (nx, nu), m per passage);
    - ``iso_limit``: the ISO 3095 limit (band centres (m), levels (dB)) or None.
    """

    run: Path
    side: int
    rail: str
    band_u: float
    passes_per_iteration: int
    summary: dict
    rail_lines: dict
    ramps: list
    transfer: dict
    class_transfer: dict = field(default_factory=dict)
    last_wear: dict = field(default_factory=dict)
    iso_limit: tuple | None = None


def run_report(run_dir, study=None) -> RunReport:
    """The :class:`RunReport` of a run directory; ``study`` defaults to the one its ``config.toml`` describes,
    read as data (:meth:`RunDirectory.study`: no model code runs)."""
    rundir = RunDirectory(run_dir)
    if study is None:
        study = rundir.study()
    config = study.config
    results = load_results(rundir)
    n = len(results)
    if n == 0:
        raise ConfigError(f"{rundir.path}: no completed iteration yet")
    side = study.studied_side
    band_u = rundir.spectra(1)["band_u"]
    shown = sorted({0, n // 4, n // 2, (3 * n) // 4, n})
    rails = {k: RailState.load(rundir.rail_file(k)) for k in shown}
    lines = {k: (r.x, rail_line(r, side, band_u, rolled=True)) for k, r in rails.items()}
    first = next(iter(rails.values()))
    ramps = [(first.x[0], first.x[0] + first.ramp_length), (first.x[-1] - first.ramp_length, first.x[-1])]

    summary = final_summary(study, rundir, results)
    summary["transfer_function_peaks"] = {}
    transfer = {}
    passes = config.study.passes_per_iteration
    # the section speed the car had (a mix of classes has one per class): lambda = V / f at the measured V
    speed = None if study.traffic else rundir.section_speed(1)
    for w, (band, wl, h) in transfer_functions(config, rundir.path, side).items():
        entry = dict(tf_entry(wl, h), peaks=[])
        if not entry["magnitude"].size:
            continue
        transfer[w] = (f"wheelset {w} (u = {band * 1e3:.1f} mm)", entry)
        growth, growth_wl = fastest_growth(entry, passes, 0.0, np.inf)      # over every band of the TF
        peak_wl = float(entry["wavelength"][np.argmax(entry["magnitude"])])
        summary["transfer_function_peaks"][w] = {"running_band_u": band, "wavelength": peak_wl,
                                                 "magnitude_per_passage": float(entry["magnitude"].max()),
                                                 "fastest_growing": {"wavelength": growth_wl,
                                                                     "growth_db_per_iteration": growth}}
        if speed is not None:
            summary["transfer_function_peaks"][w].update(frequency=speed / peak_wl, section_speed=speed)

    class_transfer = {}
    classes = sorted({k[len("class_"):].rsplit("_wheelset", 1)[0]
                      for k in read_wear(rundir.wear_file(1)) if k.startswith("class_")})
    if classes:                  # a traffic mix: each class's own TF (its wear per passage, not weighted)
        summary["transfer_function_peaks_by_class"] = {}
        for name in classes:
            for w, (band, wl, h) in transfer_functions(config, rundir.path, side,
                                                       prefix=f"class_{name}_wheelset").items():
                mag = np.abs(h)
                ok = np.isfinite(mag) & (mag > 0)
                if ok.any():
                    class_transfer[(name, w)] = (wl[ok], mag[ok])
                    peak_wl = float(wl[ok][np.argmax(mag[ok])])
                    class_speed = rundir.section_speed(1, name)
                    summary["transfer_function_peaks_by_class"][f"{name}:{w}"] = {
                        "wavelength": peak_wl, "magnitude_per_passage": float(mag[ok].max()),
                        "frequency": class_speed / peak_wl, "section_speed": class_speed}
    iso = None
    try:
        from corrsim.analysis.roughness import iso3095_bands

        c, lim, _ = iso3095_bands(config.roughness.shortest, config.roughness.longest)
        iso = (c, lim)
    except ConfigError:
        pass
    return RunReport(run=rundir.path, side=side, rail=config.contact.rail, band_u=band_u, passes_per_iteration=passes,
                     summary=summary, rail_lines=lines, ramps=ramps, transfer=transfer, class_transfer=class_transfer,
                     last_wear=read_wear(rundir.wear_file(n)), iso_limit=iso)
