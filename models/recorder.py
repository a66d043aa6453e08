"""Per-contact time histories of a running simulation, sampled per distance travelled.

``ContactRecorder`` samples the wheel-rail element at a fixed travelled distance (default 1 mm, the thesis'
re-evaluation resolution: 8320 Hz at 30 km/h) from Exudyn's pre-step hook and collects one row per wheel and
contact candidate in contact:

    t (s), s (m, arc length of the wheelset), wheelset, side ("left"/"right"), slot (0 tread side, 1 flange
    side), lateral (m, wheelset centre relative to the track, + left), normal_force (N), xi, eta (-),
    phi (1/m), semi_axis_a, semi_axis_b (m), fx, fy (N, contact frame), contact_y (m, contact point on the
    track, + left), contact_angle (rad, + leaning towards the track centre), rolling_radius (m), penetration
    (m, Hertz approach), wheel_y, wheel_z (m, the wheel's centre on the axle relative to the track centre line,
    track axes), yaw, roll (rad, the wheel's axle relative to the track: yaw about the track's up axis, roll
    about its forward axis, + lifts the left wheel), rail_y, rail_z (m, displacement of the rail under the
    wheel, moving track; 0 on rigid track)

``to_pandas()`` returns a DataFrame, ``to_parquet(path)`` writes it atomically.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from contact.errors import InputError

COLUMNS = ("t", "s", "wheelset", "side", "slot", "lateral", "normal_force", "xi", "eta", "phi", "semi_axis_a",
           "semi_axis_b", "fx", "fy", "contact_y", "contact_angle", "rolling_radius", "penetration", "wheel_y",
           "wheel_z", "yaw", "roll", "rail_y", "rail_z")


class ContactRecorder:
    """Collects contact samples of a :class:`models.wheel_rail.WheelRailElement` every ``sample_distance``."""

    def __init__(self, mbs, element, speed: float, sample_distance: float = 1e-3):
        if not (speed > 0 and sample_distance > 0):
            raise InputError("recorder needs a positive speed and sample distance")
        self.element = element
        self.period = sample_distance / speed
        self._next = 0.0
        self._rows = []
        mbs.SetPreStepUserFunction(self._sample)

    def _sample(self, mbs, t):
        if t + 1e-12 < self._next or self.element._key is None:
            return True
        self._next = t + self.period
        el = self.element
        pos, axle = el.wheel_position, el.wheel_axle            # track axes, from the last evaluation
        centre = 0.5 * (pos[0::2] + pos[1::2])
        lateral = centre[:, 1]
        arc = el.arc.copy() if el.layout is not None else centre[:, 0]
        yaw = np.arctan2(-axle[:, 0], axle[:, 1])
        roll = np.arcsin(np.clip(axle[:, 2], -1.0, 1.0))
        for k in range(el.contact.shape[0]):
            w, side = divmod(k, 2)
            pose = (pos[k, 1], pos[k, 2], yaw[k], roll[k], el.rail[k, 0], el.rail[k, 1])
            for slot in range(2):
                rec = el.contact[k, slot]
                if rec[0] > 0.0:
                    self._rows.append((t, arc[w], w + 1, ("left", "right")[side], slot, lateral[w], *rec, *pose))
        return True

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame(self._rows, columns=list(COLUMNS))

    def to_parquet(self, path) -> Path:
        """Write the samples to a Parquet file through a temporary file and a rename."""
        path = Path(path)
        fd, tmp = tempfile.mkstemp(prefix=path.stem + ".", suffix=".tmp.parquet", dir=path.parent)
        os.close(fd)
        try:
            self.to_pandas().to_parquet(tmp, index=False)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return path
