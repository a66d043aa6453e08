"""Per-contact time histories of a running simulation, sampled per distance travelled.

``ContactRecorder`` samples the wheel-rail element at a fixed travelled distance, by position (default 1 mm,
the thesis' re-evaluation resolution: 8320 Hz at 30 km/h) from Exudyn's pre-step hook and collects one row per
wheel and contact candidate in contact:

    t (s), s (m, arc length of the wheelset), wheelset, side ("left"/"right"), slot (the wheel's contact patch,
    numbered from the tread towards the flange among the gap's minima: a number, not an identity, with gaps
    where a minimum carries no load), lateral (m, wheelset centre relative to the track, + left), normal_force (N), xi, eta (-),
    phi (1/m), semi_axis_a, semi_axis_b (m), fx, fy (N, contact frame), contact_y (m, contact point on the
    track, + left), contact_angle (rad, + leaning towards the track centre), rolling_radius (m), penetration
    (m, Hertz approach), contact_x (m, track arc length of the contact point), rail_u, wheel_s (m, the contact
    point's rail profile coordinate, + field side, and wheel profile coordinate from the taping line), wheel_y, wheel_z (m, the wheel's centre on the axle relative to the track centre line,
    track axes), yaw, roll (rad, the wheel's axle relative to the track: yaw about the track's up axis, roll
    about its forward axis, + lifts the left wheel), rail_y, rail_z (m, displacement of the centroid of the
    rail under the wheel, moving track; 0 on rigid track), rail_roll (rad, that rail's roll, + lifts its left
    side; the wheel's roll relative to its rail is roll - rail_roll)

``to_pandas()`` returns a DataFrame, ``to_parquet(path)`` writes it atomically.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numba import njit

from contact.errors import InputError

from .wheel_rail import CONTACT_FIELDS

# one row per wheel and contact slot: these, then the force element's contact record, then the wheel's pose
_LEADING = ("t", "s", "wheelset", "side", "slot", "lateral")
_PER_WHEEL = ("wheel_y", "wheel_z", "yaw", "roll", "rail_y", "rail_z", "rail_roll")
COLUMNS = _LEADING + CONTACT_FIELDS + _PER_WHEEL
_NORMAL_FORCE = CONTACT_FIELDS.index("normal_force")   # in the element's contact record
_WHEELSET, _CONTACT_X = COLUMNS.index("wheelset"), COLUMNS.index("contact_x")
assert len(_LEADING) == 6 and len(_PER_WHEEL) == 7         # the column layout _append_rows writes


_SIDES = ("left", "right")


@njit(cache=True)
def _append_rows(buffer, size, t, arc, pos, axle, rail, contact, normal_column):
    """Write one row per wheel and contact slot that carries a normal force into ``buffer`` from row ``size``
    (the columns of ``COLUMNS``); return the new size, or -1 (nothing written) if the buffer is too small."""
    n, slots, fields = contact.shape
    count = 0
    for k in range(n):
        for m in range(slots):
            if contact[k, m, normal_column] > 0.0:
                count += 1
    if size + count > buffer.shape[0]:
        return -1
    r = size
    for k in range(n):
        w = k // 2
        lateral = 0.5 * (pos[2 * w, 1] + pos[2 * w + 1, 1])
        yaw = np.arctan2(-axle[k, 0], axle[k, 1])
        roll = np.arcsin(min(max(axle[k, 2], -1.0), 1.0))
        for m in range(slots):
            if not contact[k, m, normal_column] > 0.0:
                continue
            row = buffer[r]
            row[0], row[1], row[2], row[3], row[4], row[5] = t, arc[w], w + 1.0, k % 2, m, lateral
            for f in range(fields):
                row[6 + f] = contact[k, m, f]
            c = 6 + fields
            row[c], row[c + 1], row[c + 2], row[c + 3], row[c + 4], row[c + 5], row[c + 6] = (
                pos[k, 1], pos[k, 2], yaw, roll, rail[k, 0], rail[k, 1], rail[k, 2])
            r += 1
    return r


class ContactRecorder:
    """Collects contact samples of a :class:`models.wheel_rail.WheelRailElement` once per ``sample_distance``
    (m) of travel, by position on the vehicle's schedule: ``schedule(t)`` (m) is where the vehicle is held at
    time t (:meth:`models.speed_hold.SpeedHold.vehicle_centre`; default ``speed * t``, for a rig without a held
    car). A sample is taken at the first step whose scheduled position lies within half a step's travel of the
    next multiple of ``sample_distance`` after ``start_position`` (m, default the position at the first step).
    With the car held at its speed and a whole number of steps per sample, the samples are one
    ``sample_distance`` of travel apart; what the wheelsets actually travelled is recorded (``s``) and checked
    by the re-evaluation, not assumed. About 200 bytes per contact sample, in a growing numpy buffer."""

    def __init__(self, mbs, element, speed: float, sample_distance: float = 1e-3, step: float = 0.0,
                 start_position: float | None = None, schedule=None):
        if not (speed > 0 and sample_distance > 0 and step >= 0):
            raise InputError("recorder needs a positive speed and sample distance")
        if speed * step > sample_distance * (1.0 + 1e-9):
            raise InputError(f"a time step of {step:g} s travels {speed * step * 1e3:.3g} mm, more than the sample "
                             f"distance ({sample_distance * 1e3:g} mm): sampling by travel needs shorter steps")
        self.element = element
        self.sample_distance = float(sample_distance)
        self.schedule = schedule if schedule is not None else (lambda t: speed * t)
        self._next = None if start_position is None else float(start_position)
        self._tolerance = 0.5 * speed * step + 1e-9      # m: half a step's travel
        # Exudyn calls the pre-step function with the time the step will reach, t_n + h, and the state at t_n
        self.step = float(step)
        self.on_sample = None           # optional callable(t), e.g. a progress bar
        self._buffer = np.zeros((1024, len(COLUMNS)))
        self._size = 0
        mbs.SetPreStepUserFunction(self._sample)

    def _sample(self, mbs, t_reached):
        t = t_reached - self.step          # the time of the state the solver holds now
        if abs(t) < 1e-12:
            t = 0.0
        here = float(self.schedule(t))
        if self._next is None:
            self._next = here
        if here > self._next + self._tolerance:
            # the grid's point is behind this step (a record start before the run's): on to the first ahead
            self._next += self.sample_distance * math.ceil((here - self._tolerance - self._next)
                                                           / self.sample_distance)
        if here < self._next - self._tolerance:
            return True
        # the next sample's position from the grid, not from here: the samples do not drift off it
        self._next += self.sample_distance
        if self.on_sample is not None:
            self.on_sample(t)
        el = self.element
        # the accepted state at t: the first Runge-Kutta stage of the coming step evaluates exactly this state,
        # so it takes this evaluation from the element's cache and the sample costs nothing extra (without it
        # the sample would show the last stage of the previous step, y_n + h k3 instead of y_n); velocity Verlet
        # evaluates its forces at the half step's velocity, so here the sample costs one evaluation of its own
        # and shows the accepted velocities, not those
        el.evaluate(t)
        pos, axle = el.wheel_position, el.wheel_axle            # track axes, from the last evaluation
        arc = self.wheelset_arcs()
        size = _append_rows(self._buffer, self._size, t, arc, pos, axle, el.rail, el.contact, _NORMAL_FORCE)
        if size < 0:
            grown = np.zeros((2 * self._buffer.shape[0] + el.contact.shape[0] * el.contact.shape[1], len(COLUMNS)))
            grown[:self._size] = self._buffer[:self._size]
            self._buffer = grown
            size = _append_rows(self._buffer, self._size, t, arc, pos, axle, el.rail, el.contact, _NORMAL_FORCE)
        self._size = size
        return True

    def wheelset_arcs(self) -> np.ndarray:
        """The wheelsets' arc lengths on the track (m) at the element's last evaluation."""
        el = self.element
        if el.layout is not None:
            return np.asarray(el.arc, dtype=float)
        pos = getattr(el, "wheel_position", None)
        if pos is None:                     # not evaluated yet
            return np.full(len(el.arc), -np.inf)
        return 0.5 * (pos[0::2, 0] + pos[1::2, 0])

    def first_row(self, wheelset: int, contact_x: float) -> int:
        """Index of the first recorded row of ``wheelset`` (1-based) whose contact point lies at or beyond
        ``contact_x`` (m; the number of rows if none does yet): where a tail of the record that holds everything
        from there on begins."""
        rows = self._buffer[:self._size]
        hit = np.flatnonzero((rows[:, _WHEELSET] == wheelset) & (rows[:, _CONTACT_X] >= contact_x))
        return int(hit[0]) if hit.size else self._size

    def to_pandas(self, first_row: int = 0):
        """The samples (from row ``first_row`` on) as a DataFrame of :data:`COLUMNS`."""
        import pandas as pd

        df = pd.DataFrame(self._buffer[first_row:self._size], columns=list(COLUMNS))
        df["wheelset"] = df["wheelset"].astype(np.int64)
        df["slot"] = df["slot"].astype(np.int64)
        df["side"] = np.asarray(_SIDES, dtype=object)[df["side"].to_numpy(dtype=np.int64)]
        return df

    def to_parquet(self, path) -> Path:
        """Write the samples to a Parquet file through a temporary file and a rename."""
        from contact.files import atomic_write

        df = self.to_pandas()
        return atomic_write(path, lambda fh: df.to_parquet(fh, index=False))
