"""The car held at the study speed along the track, as in a multibody package's constant-speed run.

A multibody package runs a vehicle at constant speed by prescribing the car body's longitudinal coordinate
along the track, s(t) = s0 + V t (SIMPACK: the car body's rail-track joint with its longitudinal motion given
by the constant-velocity reference frame; the thesis, section 3.2: "no driving torque was applied to the
wheelsets"). The wheelsets stay free: they roll, and their creep forces are whatever the contact gives; what
the curving resistance takes out of the car is put back by the prescribed motion, as a locomotive or the other
cars of a train would through the couplers. Without it the car coasts: on the reference curve it slowed from
30.0 to 27.3 km/h by the studied section, and every wavelength came out 9 % short (lambda = V / f).

Here the prescribed coordinate is a stiff, critically damped penalty on the held body (the car body): a force
along the track tangent at the body's centre of mass,

    F = m w^2 (s0 + V t - s) + 2 m w (V - ds/dt),        w = 2 pi HOLD_FREQUENCY,

with s the arc length of the body's projection onto the track centre line (Newton steps from the scheduled
value on a dense table of the centre line) and ds/dt = v . T / (1 - kappa d) its rate (d the body's lateral
offset towards the curve's centre, kappa the curvature). The body's lateral, vertical and angular motion stay
free. The penalty's mode (HOLD_FREQUENCY, critically damped) lies far below the bands that corrugation
depends on (50-300 Hz) and filters the car body's longitudinal motion there as a constraint would; its
static error under the curving resistance (about 3 kN on the reference curve) is F / (m w^2) = 0.1 mm, and the
speed error in steady curving is nil (the error does not grow). Tested: the reference car over 20 m of the
reference circle keeps 30 km/h within 0.2 % (tests/test_vehicle.py).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contact.errors import InputError

# Hz, critically damped: the penalty's mode of the held body on its prescribed path. Chosen well below the
# vehicle-track modes that set corrugation (the P2 resonance near 50 Hz and above) and well above the curving
# resistance's growth over a transition (seconds), so the force follows the resistance quasi-statically
HOLD_FREQUENCY = 5.0
HOLD_DAMPING_RATIO = 1.0
_TABLE_STEP = 0.02            # m, centre-line table spacing: linear interpolation errs by step^2 / (8 R)
_ROTATION_VECTOR_NODE = "RigidBodyRotVecLG"    # position (global) and rotation-vector coordinates


# its own small interpolation and projection rather than models.wheel_rail's: numba caches a kernel per source file
# and does not see a change in a kernel it inlined from another file (wheel_rail needs _drop_stale_kernel_cache
# for that); the two are a few lines each
@njit(cache=True)
def _lerp(table, start, step, s):
    f = (s - start) / step
    i = min(max(int(math.floor(f)), 0), table.size - 2)
    w = f - i
    return (1.0 - w) * table[i] + w * table[i + 1]


@njit(cache=True)
def hold_force(q, q_t, reference, target, speed, stiffness, damping, start, step, tx, ty, heading, curvature,
               out):
    """Generalized force (N) on a rigid body's node (position and rotation-vector coordinates) that holds its
    arc length along the track centre line at ``target`` (m) and its rate at ``speed`` (m/s): ``q``, ``q_t``
    the node's coordinates (displacements from ``reference``, m) and velocities; the centre line as tables
    (x, y in m, heading in rad, curvature in 1/m) from ``start`` (m) at spacing ``step`` (m). Writes ``out``
    (6,): the force along the tangent at the body's centre (no torque). Returns (arc length, its rate).

    The projection's Newton steps start from ``target``, so the force is a function of the time and the state
    alone (the same bit for bit however often a state is evaluated); from an error e the next is about
    e^2 / (2 R), converged to round-off within mm of the schedule after two steps."""
    px, py = reference[0] + q[0], reference[1] + q[1]
    s = target
    for _ in range(4):
        th = _lerp(heading, start, step, s)
        s += (px - _lerp(tx, start, step, s)) * math.cos(th) + (py - _lerp(ty, start, step, s)) * math.sin(th)
    th = _lerp(heading, start, step, s)
    c, sn = math.cos(th), math.sin(th)
    offset = -(px - _lerp(tx, start, step, s)) * sn + (py - _lerp(ty, start, step, s)) * c   # + left
    rate = (q_t[0] * c + q_t[1] * sn) / (1.0 - _lerp(curvature, start, step, s) * offset)
    f = stiffness * (target - s) + damping * (speed - rate)
    out[0], out[1] = f * c, f * sn
    for i in range(2, 6):
        out[i] = 0.0
    return s, rate


def centre_line_table(layout, lo: float, hi: float, step: float = _TABLE_STEP) -> tuple:
    """The track centre line from ``lo`` to at least ``hi`` (m of arc length) every ``step`` (m) as the tables the
    compiled kernels read: (lo, step, x, y (m), heading (rad), curvature (1/m))."""
    s = lo + step * np.arange(int(math.ceil((hi - lo) / step)) + 1)
    x, y = layout.position(s)
    return (float(lo), float(step), np.asarray(x, dtype=float), np.asarray(y, dtype=float),
            np.asarray(layout.heading(s), dtype=float), np.asarray(layout.curvature(s), dtype=float))


class SpeedHold:
    """Hold the arc length of ``body`` (an Exudyn rigid body with a rotation-vector node, mass ``mass`` kg, at
    ``body_offset`` m ahead of the vehicle's centre) along ``layout`` at ``origin + speed t`` (m; ``speed`` m/s)
    with the penalty of this module's docstring.
    ``force`` (6,) and ``arc`` / ``rate`` (m, m/s) are those of the last evaluation."""

    def __init__(self, mbs, body: int, mass: float, layout, speed: float, origin: float, body_offset: float = 0.0,
                 frequency: float = HOLD_FREQUENCY, damping_ratio: float = HOLD_DAMPING_RATIO,
                 own_object: bool = True):
        """``own_object``: the force reaches Exudyn through an object of its own (a Python force user function
        per Runge-Kutta stage); False: another load object hands it over (:meth:`evaluate_into`, the wheel-rail
        element's, which saves that call)."""
        import exudyn.itemInterface as eii

        if not (speed > 0 and mass > 0 and frequency > 0 and damping_ratio >= 0):
            raise InputError("the speed hold needs a positive speed, mass and frequency")
        node = self.node = mbs.GetObject(body)["nodeNumber"]
        if mbs.GetNode(node)["nodeType"] != _ROTATION_VECTOR_NODE:
            raise InputError("the speed hold acts on a rigid body with a rotation-vector node")
        self.speed, self.origin, self.body_offset = float(speed), float(origin), float(body_offset)
        omega = 2.0 * math.pi * frequency
        self.stiffness, self.damping = mass * omega ** 2, 2.0 * damping_ratio * mass * omega
        self.reference = np.asarray(mbs.GetNode(node)["referenceCoordinates"], dtype=float)[:3]
        # the centre line as tables from 100 m before the body to the layout's end
        self._table = centre_line_table(layout, min(0.0, origin - 100.0), layout.end + 10.0)
        self.arc, self.rate = float(origin), float(speed)
        self.force = np.zeros(6)

        self.object = None
        if own_object:
            def uf(mbs, t, item, q, q_t):
                return self.evaluate(t, q, q_t)
            self.object = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[node], forceUserFunction=uf))

    def target(self, t: float) -> float:
        """The held arc length (m) at time t (s)."""
        return self.origin + self.speed * t

    def vehicle_centre(self, t: float) -> float:
        """Where the vehicle's centre is held at time t (s): arc length (m), the body ``body_offset`` behind."""
        return self.target(t) - self.body_offset

    def evaluate(self, t, q, q_t) -> np.ndarray:
        """The force (6,) for time t (s) and the body node's coordinates ``q`` and velocities ``q_t``."""
        self.arc, self.rate = hold_force(np.asarray(q), np.asarray(q_t), self.reference, self.target(t),
                                         self.speed, self.stiffness, self.damping, *self._table, self.force)
        return self.force

    def evaluate_into(self, t, q, q_t, first: int, out) -> None:
        """The force for time t (s) from the whole system's coordinates ``q`` and velocities ``q_t`` (the body
        node's six from index ``first``), written into ``out`` (6,)."""
        self.arc, self.rate = hold_force(q[first:first + 6], q_t[first:first + 6], self.reference, self.target(t),
                                         self.speed, self.stiffness, self.damping, *self._table, out)
        self.force[:] = out
