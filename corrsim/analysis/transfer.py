"""Transfer functions of a run (thesis eq. 4.1, fig. 4.11): per wheelset, H = dZ / R per passage between the rail
roughness before an iteration and the wear depth of that iteration's passage, each along the wheelset's own
running band, in 1/12-octave bands; and the checked reading of an iteration's wear file."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from corrsim.analysis.spectra import band_mean, kept, rail_line
from corrsim.errors import ConfigError
from corrsim.record.rundir import RunDirectory
from corrsim.study.rail_state import RailState


class TransferFunction(NamedTuple):
    """One wheelset's transfer function: its running band ``running_band_u`` (m, across the head), the band
    centres ``wavelength`` (m) and the complex H = dZ / R per passage in each band (-). Unpacks as
    (running_band_u, wavelength, h)."""

    running_band_u: float
    wavelength: np.ndarray
    h: np.ndarray

    def entry(self) -> dict:
        """The bands where |H| is finite and positive (:func:`tf_entry`)."""
        return tf_entry(self.wavelength, self.h)


def read_wear(path) -> dict:
    """The arrays of an iteration's wear.npz (u, x, wheelset<k>), checked: a damaged file is an error line."""
    from contact.files import read_npz

    arrays = read_npz(path, "wear file", ConfigError)
    depths = [v for k, v in arrays.items() if k.startswith("wheelset")]
    if "u" not in arrays or not depths or any(d.ndim != 2 or d.shape[1] != arrays["u"].size
                                             or not np.all(np.isfinite(d)) for d in depths):
        raise ConfigError(f"{path}: not a wear file (needs u and finite wheelset<k> arrays of shape (nx, nu)); "
                          "the run directory is damaged")
    return arrays


def running_band(rail: RailState, depth: np.ndarray) -> float:
    """A wheelset's running band u (m): the mesh node across the head where its passage wear ``depth`` (nx, nu),
    averaged along the section, is largest."""
    return float(rail.u[int(np.argmax(depth.mean(axis=0)))])


def transfer_functions(config, run: Path, side: int, iteration: int = 1, prefix: str = "wheelset") -> dict:
    """Per wheelset (its number as a string), its :class:`TransferFunction` in iteration ``iteration`` of the run
    directory ``run`` on rail ``side``: the running band u (m, where its passage wear is largest across the head),
    the 1/12-octave band centres (m) and H = dZ / R per passage between the rail roughness before the iteration
    and that wheelset's wear depth, both along its own running band (thesis eq. 4.1, fig. 4.11). ``prefix``
    selects the wear arrays (``class_<name>_wheelset`` for one traffic class's)."""
    from corrsim.analysis.roughness import transfer_function

    rundir = RunDirectory(run)
    rail = RailState.load(rundir.rail_file(iteration - 1))
    wear = read_wear(rundir.wear_file(iteration))
    keep = kept(rail)
    out = {}
    for key in sorted(k for k in wear if k.startswith(prefix)):
        depth = wear[key]
        if not np.any(depth.mean(axis=0) > 0):
            continue
        band = running_band(rail, depth)
        r_line = rail_line(rail, side, band)
        dz = band_mean(rail, depth, band)
        wl, h = transfer_function(r_line[keep], dz[keep], rail.dx, config.roughness.shortest,
                                  config.roughness.longest, 12)
        out[key[len(prefix):]] = TransferFunction(band, wl, h)
    return out


def tf_entry(wavelength, h) -> dict:
    """A transfer function H over its bands as ``corrsim report`` reads it: the bands where |H| is finite and
    positive, {"wavelength" (m), "magnitude", "phase" (rad)}; the form :func:`corrsim.analysis.spectra.fastest_growth`
    takes."""
    mag = np.abs(h)
    ok = np.isfinite(mag) & (mag > 0)
    return {"wavelength": np.asarray(wavelength)[ok], "magnitude": mag[ok], "phase": np.angle(h[ok])}
