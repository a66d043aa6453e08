"""Rail roughness along a running band and its spectra: 1/3-octave levels and the transfer function of wear.

The rail roughness of one rail along its running band is the irregularity minus the wear averaged over the
mesh nodes within ``half_band`` (3 mm) of the band's rail coordinate u. Levels and transfer functions leave
out the ramps at both ends of the section (:mod:`corrsim.analysis.roughness` computes them).
"""

from __future__ import annotations

import numpy as np

from corrsim.study.rail_state import RailState

HALF_BAND = 3e-3     # m, half width of the running band averaged across the head


def band_nodes(rail: RailState, band_u: float, half_band: float = HALF_BAND) -> np.ndarray:
    """Mask of the mesh's u nodes within ``half_band`` of ``band_u`` (the nearest node if none)."""
    near = np.abs(rail.u - band_u) <= half_band
    if not near.any():
        near = np.abs(rail.u - band_u) == np.min(np.abs(rail.u - band_u))
    return near


def band_mean(rail: RailState, depth: np.ndarray, band_u: float, half_band: float = HALF_BAND) -> np.ndarray:
    """Mean over the running band of a depth field (nx, nu) on the rail mesh: (nx,)."""
    return depth[:, band_nodes(rail, band_u, half_band)].mean(axis=1)


def rail_line(rail: RailState, side: int, band_u: float, half_band: float = HALF_BAND,
              rolled: bool = False) -> np.ndarray:
    """Longitudinal rail roughness (m) of one rail along its running band: irregularity minus band-mean wear (the
    accumulated wear, or with ``rolled`` the wear the wheels roll on, ramped at the ends: :meth:`RailState.rolled_wear`)."""
    wear = rail.rolled_wear(side) if rolled else rail.wear[side]
    return rail.irregularity[side] - band_mean(rail, wear, band_u, half_band)


def band_u(contacts, side_name: str, wheelset: int, start: float, end: float) -> float:
    """Force-weighted mean rail coordinate u (m) of one wheelset's contacts on one rail between two track
    positions (m); 0 if it has none there."""
    sel = contacts[(contacts.side == side_name) & (contacts.wheelset == wheelset)
                   & (contacts.contact_x >= start) & (contacts.contact_x <= end)]
    if len(sel) == 0:
        return 0.0
    return float(np.average(sel.rail_u, weights=sel.normal_force))


def kept(rail: RailState) -> np.ndarray:
    """Mask of the mesh's x nodes between the ramps: beyond the irregularity's and the wear's ramp-in at the
    section start and before the wear's ramp-out at its end (:meth:`RailState.wear_ramp`)."""
    return rail.interior()


def spectra(rail: RailState, side: int, band: float, shortest: float, longest: float, previous_line=None,
            wear_lines=None) -> dict:
    """1/3-octave levels (dB re 1 um) of the rail roughness along the band, and, given the roughness before the
    passage and each wheelset's wear depth along the band, the transfer function H = dZ / R per wheelset in
    1/12-octave bands (magnitude, phase)."""
    from corrsim.analysis.roughness import third_octave_levels, transfer_function

    keep = kept(rail)
    line = rail_line(rail, side, band)
    centres, levels = third_octave_levels(line[keep], rail.dx, shortest, longest)
    out = {"band_u": band, "third_octave": [{"wavelength": float(c),
                                             "level_db": float(v) if np.isfinite(v) else None}
                                            for c, v in zip(centres, levels)]}
    if previous_line is not None and wear_lines:
        out["transfer_function"] = {}
        for w, wear_line in wear_lines.items():
            c12, h = transfer_function(previous_line[keep], wear_line[keep], rail.dx, shortest, longest, 12)
            out["transfer_function"][str(w)] = [{"wavelength": float(c), "magnitude": float(abs(v)),
                                                 "phase": float(np.angle(v))}
                                                for c, v in zip(c12, h) if np.isfinite(v)]
    return out


def band_growth_db(h, passes: int):
    """What a wheelset's wear does to a band of the rail in one iteration of ``passes`` passages, from its
    transfer function ``h`` = dZ / R (complex, per passage): 20 log10 |1 - passes h| (dB). The rail loses
    passes h R, so the band grows where cos(phase) < passes |h| / 2: for passes |h| << 1, where the phase lies
    beyond about +/-90 degrees (wear in the troughs)."""
    return 20.0 * np.log10(np.abs(1.0 - passes * np.asarray(h)))


def fastest_growth(entry: dict, passes: int, low: float = 0.03, high: float = 0.2) -> tuple:
    """The band of a TF (``{"wavelength", "magnitude", "phase"}``, 1/12-octave) between ``low`` and ``high`` (m)
    that one wheelset's wear grows fastest in one iteration of ``passes``: (:func:`band_growth_db` in dB, its
    wavelength in m); (-inf, nan) if no band lies in the range."""
    wl = np.asarray(entry["wavelength"], dtype=float)
    h = np.asarray(entry["magnitude"], dtype=float) * np.exp(1j * np.asarray(entry["phase"], dtype=float))
    inside = (wl >= low) & (wl <= high) & np.isfinite(h)
    if not inside.any():
        return -np.inf, float("nan")
    g = band_growth_db(h[inside], passes)
    i = int(np.argmax(g))
    return float(g[i]), float(wl[inside][i])


def levels_of(spec: dict) -> np.ndarray:
    """The 1/3-octave levels of a :func:`spectra` result (NaN where a band has no content)."""
    return np.array([np.nan if b["level_db"] is None else b["level_db"] for b in spec["third_octave"]])
