"""Archard's sliding wear per contact element.

Archard (1953): worn volume V = k N s / H for normal force N sliding a distance s, wear coefficient k (-) and
hardness H (Pa) of the softer body. Per element of a discretised contact (seed thesis eq. 2.12):
dz = k p s / H with the element's pressure p (Pa) and its slip distance s (m) during the step; Kalker's
transient solution gives s directly (the slip |S| of the element over one element of travel, i.e. the
thesis' gamma dx). Defaults: k = 1e-4, H = 3.4e9 Pa (thesis section 3.3.1, after Jendel).
"""

from __future__ import annotations

import numpy as np

from contact.errors import InputError

WEAR_COEFFICIENT = 1e-4
HARDNESS = 3.4e9


def archard_depth(pressure, slip_distance, wear_coefficient: float = WEAR_COEFFICIENT,
                  hardness: float = HARDNESS) -> np.ndarray:
    """Wear depth (m) per element: k p |s| / H, with pressure p (Pa) and slip distance |s| (m) per element."""
    if not (wear_coefficient >= 0 and hardness > 0):
        raise InputError("wear coefficient must be >= 0 and hardness > 0")
    p = np.asarray(pressure, dtype=float)
    s = np.abs(np.asarray(slip_distance, dtype=float))
    return wear_coefficient * np.maximum(p, 0.0) * s / hardness


def slip_distance(shift_x, shift_y) -> np.ndarray:
    """Magnitude (m) of an element's slip vector (shift_x, shift_y)."""
    return np.hypot(np.asarray(shift_x, dtype=float), np.asarray(shift_y, dtype=float))
