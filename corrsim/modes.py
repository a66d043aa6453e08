"""Modal analyses behind ``corrsim modes``: the free-free flexible wheelset (and, later, the coupled system)."""

from __future__ import annotations

from contact.errors import InputError


def wheelset_report(n_modes: int = 12, maxh: float = 0.05) -> dict:
    """Mass (kg), inertia [Ixx, Iyy, Izz] (kg m^2, y along the axle) and the lowest free-free flexible modes
    (Hz, with shape labels) of the default flexible wheelset, with Table 3.1 of the thesis for comparison."""
    from models.wheelset_fe import THESIS_TABLE_3_1, wheelset_modes

    if not 1 <= n_modes <= 60:
        raise InputError(f"number of modes must be between 1 and 60, got {n_modes}")
    modes = wheelset_modes(n_modes=n_modes, maxh=maxh)
    out = modes.to_dict()
    out["distinct"] = [{"frequency": f, "label": lab} for f, lab in modes.distinct()]
    out["reference"] = {"source": "seed thesis, Table 3.1", "mass": THESIS_TABLE_3_1["mass"],
                        "inertia": list(THESIS_TABLE_3_1["inertia"]),
                        "modes": [{"frequency": f, "label": lab} for f, lab in THESIS_TABLE_3_1["modes"]]}
    return out


def format_wheelset(rep: dict) -> str:
    ref = rep["reference"]
    lines = [f"mass     {rep['mass']:8.1f} kg        (thesis {ref['mass']:.0f} kg)",
             "inertia  " + ", ".join(f"{v:.1f}" for v in rep["inertia"]) + " kg m^2 (Ixx, Iyy, Izz; thesis "
             + ", ".join(f"{v:.0f}" for v in ref["inertia"]) + ")",
             f"{'mode':>4} {'frequency':>10}  label"]
    lines += [f"{k + 1:4d} {m['frequency']:8.1f} Hz  {m['label']}" for k, m in enumerate(rep["modes"])]
    lines.append("thesis: " + ", ".join(f"{m['frequency']:.0f} Hz {m['label']}" for m in ref["modes"]))
    return "\n".join(lines)
