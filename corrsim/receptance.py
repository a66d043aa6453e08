"""Track receptance and calibration behind ``corrsim track receptance`` / ``corrsim track calibrate``."""

from __future__ import annotations

import numpy as np

from models.track_model import TrackParameters, calibrate, natural_frequencies, read_receptance_csv, receptance


def receptance_report(f_min: float = 10.0, f_max: float = 600.0, n: int = 60,
                      params: TrackParameters | None = None) -> dict:
    """Direct vertical and lateral rail receptance (m/N: magnitude, phase in degrees) on a log frequency grid."""
    p = params or TrackParameters()
    f = np.geomspace(f_min, f_max, n)
    rows = []
    hv, hl = receptance(p, f, "vertical"), receptance(p, f, "lateral")
    for k in range(f.size):
        rows.append({"frequency": float(f[k]), "vertical_magnitude": float(abs(hv[k])),
                     "vertical_phase": float(np.degrees(np.angle(hv[k]))), "lateral_magnitude": float(abs(hl[k])),
                     "lateral_phase": float(np.degrees(np.angle(hl[k])))})
    return {"parameters": p.to_dict(), "natural_frequencies": {
        d: [float(v) for v in natural_frequencies(p, d)] for d in ("vertical", "lateral")}, "receptance": rows}


def calibration_report(path) -> dict:
    """Fit the track parameters to a measured receptance CSV; returns fitted parameters and the fit error."""
    f, vert, lat = read_receptance_csv(path)
    fitted, res = calibrate(f, vert, lat)
    rms = float(np.sqrt(np.mean(res.fun ** 2)))
    return {"parameters": fitted.to_dict(), "rms_log_error": rms, "evaluations": int(res.nfev),
            "frequencies": [float(f.min()), float(f.max())]}
