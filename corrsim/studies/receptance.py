"""Track receptance and calibration behind ``corrsim track receptance`` / ``corrsim track calibrate``."""

from __future__ import annotations

import numpy as np

from models.track_model import (TrackParameters, calibrate, natural_frequencies, read_receptance_csv, receptance,
                                receptance_peaks, track_modes)


def receptance_report(f_min: float = 10.0, f_max: float = 600.0, n: int = 60,
                      params: TrackParameters | None = None) -> dict:
    """Rail receptance (m/N: magnitude, phase in degrees) of the left rail on a log frequency grid, where a
    wheel acts (a lateral load and displacement at the head top, a vertical one on the rail's axis): direct
    vertical and lateral, and the cross receptance (vertical displacement under a lateral load, equal to the
    lateral displacement under a vertical load) through the rail's and the sleeper's roll. With the track's
    natural frequencies per set (vertical, lateral, the rails' roll), its damped modes with their energy, and
    the lateral receptance's three largest peaks."""
    p = params or TrackParameters()
    f = np.geomspace(f_min, f_max, n)
    rows = []
    series = {"vertical": receptance(p, f, "vertical"), "lateral": receptance(p, f, "lateral"),
              "cross": receptance(p, f, "lateral", "vertical")}
    for k in range(f.size):
        row = {"frequency": float(f[k])}
        for name, h in series.items():
            row[f"{name}_magnitude"] = float(abs(h[k]))
            row[f"{name}_phase"] = float(np.degrees(np.angle(h[k]))) if h[k] != 0 else 0.0
        rows.append(row)
    return {"parameters": p.to_dict(), "natural_frequencies": {
        d: [float(v) for v in natural_frequencies(p, d)] for d in ("vertical", "lateral", "rail_roll")},
        "modes": track_modes(p), "lateral_peaks": receptance_peaks(p, "lateral", f_min, f_max)[:3],
        "receptance": rows}


def study_track(config_file=None) -> TrackParameters:
    """The moving track of a study configuration (the reference track without one); rigid rails
    (``track_model.moving = false``) have no receptance, which is a :class:`ConfigError`."""
    from corrsim.study.config import load_config, track_parameters
    from corrsim.errors import ConfigError

    params = track_parameters(load_config(config_file))
    if params is None:
        raise ConfigError(f"{config_file}: track_model.moving is false: rigid rails have no receptance")
    return params


def calibration_report(path, out=None, start: TrackParameters | None = None) -> dict:
    """Fit the track parameters to a measured receptance CSV, starting from ``start`` (the reference track by
    default; its masses and stiffnesses are fitted, its geometry kept); returns fitted parameters and the fit
    error. With ``out``, also writes them as a ``[track_model]`` TOML file for a study's ``[track_model]
    file``."""
    from pathlib import Path

    from corrsim.study.toml_io import track_model_toml
    from corrsim.store import atomic_write_text, writable_file

    from models.track_model import fitted_names

    from corrsim.studies.track_calibration import check_fitted_ranges

    f, vert, lat = read_receptance_csv(path)
    fitted, res = calibrate(f, vert, lat, start)
    # an unbounded fit can run off to no track at all: refused, not reported as a fit
    check_fitted_ranges(fitted, fitted_names(vert is not None, lat is not None))
    rms = float(np.sqrt(np.mean(res.fun ** 2)))
    report = {"parameters": fitted.to_dict(), "rms_log_error": rms, "evaluations": int(res.nfev),
              "frequencies": [float(f.min()), float(f.max())]}
    if out is not None:
        comment = (f"moving-track parameters fitted by corrsim track calibrate to {Path(path).name}\n"
                   f"{f.min():g}-{f.max():g} Hz, rms log error {rms:.4g}")
        atomic_write_text(writable_file(out), track_model_toml(fitted.to_dict(), comment))
        report["written"] = str(out)
    return report


def format_receptance(rep: dict) -> str:
    """A receptance report (:func:`receptance_report`) as a table for a person, with the track's modes."""
    lines = []
    lines.append(f"{'f (Hz)':>8} {'|Hv| (m/N)':>11} {'phase':>7} {'|Hl| (m/N)':>11} {'phase':>7} "
                 f"{'|Hvl| (m/N)':>11} {'phase':>7}")
    for r in rep["receptance"]:
        lines.append(f"{r['frequency']:8.1f} {r['vertical_magnitude']:11.3e} {r['vertical_phase']:7.1f} "
                     f"{r['lateral_magnitude']:11.3e} {r['lateral_phase']:7.1f} "
                     f"{r['cross_magnitude']:11.3e} {r['cross_phase']:7.1f}")
    lines.append("track modes (f Hz, damping ratio, largest energy share):")
    for m in rep["modes"]:
        lines.append(f"{m['frequency']:8.1f} {m['damping_ratio']:6.3f}  {m['name']}")
    return "\n".join(lines)
