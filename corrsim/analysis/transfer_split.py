"""What the dynamics and what the contact contribute to the transfer function H = dZ / R of one wheelset.

H (thesis eq. 4.1, :func:`corrsim.analysis.roughness.transfer_function`) runs from the rail roughness R before a passage
to the wear depth dZ the wheelset leaves along its running band. It is split at the contact point, each part
from the run's own records:

* **dynamics**: the response of the contact's normal force N (N/m) and of its creepages xi, eta (1/m) to R,
  from the 1 mm samples of the dynamics;
* **steady wear**: the wear a steady contact would leave, Archard's law on the frictional work per unit travel
  of the creep forces the dynamics used, W = |Fx xi + Fy eta| (J/m; spin left out), put at the contact point:
  H_steady = c W / R, with c scaling W's mean to the mean wear depth, so that |H_steady| compares with |H|;
* **contact**: H / H_steady, what the re-evaluation adds: the non-Hertzian, non-steady Kalker solution and where
  within the patch it wears. Its phase, read as a shift, is where the wear's centroid lies against the contact
  point: dZ(x) = W(x + d) gives a phase of + k d (k = 2 pi / wavelength), so a positive shift d is wear d behind
  the contact point (towards the trailing edge; the car runs towards + x).

The product H_steady * (H / H_steady) is H, band by band. All functions are pure: arrays and a table in, arrays
out.
"""

from __future__ import annotations

import math

import numpy as np

from corrsim.errors import ConfigError


def contact_lines(contacts, wheelset: int, side: str, x: np.ndarray) -> dict:
    """One wheelset's contacts on one rail (``side`` "left"/"right"), one value per sample time over its patches,
    interpolated onto the rail nodes ``x`` (m) at the force-weighted contact position: normal force N (N, the
    patches' sum), creepages xi, eta (force-weighted), frictional work per unit travel W = |sum Fx xi + Fy eta|
    (J/m) and the patches' force-weighted semi-axis a (m). Columns read: t, wheelset, side, contact_x,
    normal_force, xi, eta, fx, fy, semi_axis_a."""
    c = contacts[(contacts.wheelset == wheelset) & (contacts.side == side)]
    if len(c) == 0:
        raise ConfigError(f"no contacts of wheelset {wheelset} on the {side} rail")
    n = c.normal_force.to_numpy()
    c = c.assign(wx=c.contact_x * n, wxi=c.xi * n, weta=c.eta * n, wa=c.semi_axis_a * n,
                 work=c.fx * c.xi + c.fy * c.eta)
    g = c.groupby("t", sort=True).agg(n=("normal_force", "sum"), wx=("wx", "sum"), wxi=("wxi", "sum"),
                                      weta=("weta", "sum"), wa=("wa", "sum"), work=("work", "sum"))
    g = g[g.n > 0]
    pos = (g.wx / g.n).to_numpy()
    order = np.argsort(pos)
    pos = pos[order]

    def on_nodes(values):
        return np.interp(x, pos, np.asarray(values)[order])

    return {"normal_force": on_nodes(g.n), "xi": on_nodes(g.wxi / g.n), "eta": on_nodes(g.weta / g.n),
            "work": on_nodes(np.abs(g.work)), "semi_axis_a": float(np.average(g.wa / g.n, weights=g.n)),
            "covered": (x >= pos[0]) & (x <= pos[-1])}


def split(roughness: np.ndarray, wear_depth: np.ndarray, lines: dict, dx: float, shortest: float = 0.02,
          longest: float = 0.64) -> dict:
    """The parts of H = dZ / R per 1/12-octave band (see the module doc). ``roughness`` R and ``wear_depth`` dZ
    (m) and the :func:`contact_lines` on the same nodes (spacing ``dx``, m). Returns arrays per band:
    wavelength (m); complex H, normal force N / R (N/m), xi / R and eta / R (1/m), H_steady, contact = H /
    H_steady; and the contact's phase as a shift (m, + behind the contact point)."""
    from corrsim.analysis.roughness import transfer_function

    def tf(output):
        return transfer_function(roughness, output, dx, shortest, longest, 12)

    wl, h = tf(wear_depth)
    _, n = tf(lines["normal_force"])
    _, xi = tf(lines["xi"])
    _, eta = tf(lines["eta"])
    work = np.asarray(lines["work"], dtype=float)
    scale = float(np.mean(wear_depth)) / float(np.mean(work)) if np.mean(work) > 0 else 0.0
    _, steady = tf(scale * work)
    with np.errstate(invalid="ignore", divide="ignore"):
        contact = h / steady
    k = 2.0 * math.pi / wl
    return {"wavelength": wl, "h": h, "normal_force": n, "xi": xi, "eta": eta, "steady": steady,
            "contact": contact, "contact_shift": np.angle(contact) / k}


def split_table(parts: dict, low: float = 0.03, high: float = 0.2) -> list:
    """The bands of :func:`split` between ``low`` and ``high`` (m) as rows for a JSON file or a table:
    magnitudes and phases (deg) of each part, the contact's shift (mm)."""
    rows = []
    for i, wl in enumerate(parts["wavelength"]):
        if not (low <= wl <= high) or not np.isfinite(parts["h"][i]):
            continue
        row = {"wavelength": float(wl)}
        for name in ("h", "normal_force", "xi", "eta", "steady", "contact"):
            v = parts[name][i]
            row[name] = {"magnitude": float(abs(v)), "phase_deg": float(np.degrees(np.angle(v)))}
        row["contact_shift_mm"] = float(1e3 * parts["contact_shift"][i])
        rows.append(row)
    return rows
