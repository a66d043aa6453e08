"""A steady-curving start: the car placed in a curve of constant curvature, its transients damped away.

A run-in from the tangent reaches steady curving after about 100 m of track (the transition and 35 m of the
circle on the reference curve), most of it spent letting the car body's lightly damped modes on the secondary
suspension (bounce, roll and sway near 0.5-1 Hz, a period of 7-16 m of travel at 30 km/h) die out after the
transition. Started in the circle from its nominal placement, the same modes ring for tens of metres: the
reference car's leading wheel loads swung by +/- 8 kN over 20 m.

In a circle (or on a tangent) steady curving is a relative equilibrium: every body moves with the track-following
frame, its centre at v_ss = V (1 - kappa d) T (d its lateral offset from the centre line, + left, T the tangent,
kappa the curvature, V the held speed) and its angular velocity omega_ss = V kappa e_z (a wheelset spins about
its axle besides). :class:`RelaxationDamper` adds, for a first stretch of the run, a damping force and torque on
every rigid-body node of the vehicle against its velocity relative to that steady motion,

    F = -r m (v - v_ss),        T_local = -r J (omega_local - A^T omega_ss)   (a wheelset's axle component free),

mass-proportional at the rate r (1/s): a damped pseudo-time relaxation in which the wheel-rail forces, the
suspension and gravity are the model's own and the steady state is unchanged (the damping vanishes there); then
the damping is switched off and the car settles on its own. The relaxation's rate and length and the settling
length are chosen from measured residuals (``corrsim.run.iterate``, docs/validation.md).

One Python force user function over the nodes (one compiled call); it needs the vehicle's nodes to be
rotation-vector Lie-group nodes (velocity coordinates: global velocity, local angular velocity; the generalized
forces of a global force and a local torque are those two themselves).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from contact.errors import InputError

from .speed_hold import centre_line_table

_ROTATION_VECTOR_NODE = "RigidBodyRotVecLG"


# its own interpolation, as models.speed_hold's: numba caches a kernel per source file and would not see a change
# in one it inlined from another file
@njit(cache=True)
def _lerp(table, start, step, s):
    f = (s - start) / step
    i = min(max(int(math.floor(f)), 0), table.size - 2)
    w = f - i
    return (1.0 - w) * table[i] + w * table[i + 1]


@njit(cache=True)
def _third_row(v):
    """Row 2 of the rotation matrix of rotation vector v (Rodrigues): A^T e_z, the global vertical in body axes."""
    a2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    if a2 < 1e-300:
        return 0.0, 0.0, 1.0
    a = math.sqrt(a2)
    s, c1 = math.sin(a) / a, (1.0 - math.cos(a)) / a2
    return c1 * v[2] * v[0] - s * v[1], c1 * v[2] * v[1] + s * v[0], 1.0 + c1 * (v[2] * v[2] - a2)


@njit(cache=True)
def relaxation_forces(q, q_t, reference, mass, inertia, spin_free, arc0, time, speed, rate, start, step, tx, ty,
                      heading, curvature, out):
    """Generalized forces (N, N m) of the relaxation damping (module docstring) on ``n`` rotation-vector nodes
    whose coordinates follow one another in ``q``, ``q_t`` (6 per node: displacement from ``reference`` (n, 6)
    m and rad; global velocity m/s, local angular velocity rad/s). ``mass`` (n,) kg, ``inertia`` (n, 3) kg m^2
    (principal, body axes), ``spin_free`` (n,) 1 for a wheelset (its local y axle spins freely), ``arc0`` (n,)
    m each node's arc length at t = 0, held at ``speed`` m/s; the centre line as tables (x, y m, heading rad,
    curvature 1/m) from ``start`` at spacing ``step`` (m); ``rate`` 1/s. Writes ``out`` (6 n,)."""
    for b in range(mass.size):
        f = 6 * b
        px, py = reference[b, 0] + q[f], reference[b, 1] + q[f + 1]
        s = arc0[b] + speed * time
        for _ in range(3):         # projection onto the centre line, from the held schedule
            th = _lerp(heading, start, step, s)
            s += (px - _lerp(tx, start, step, s)) * math.cos(th) + (py - _lerp(ty, start, step, s)) * math.sin(th)
        th = _lerp(heading, start, step, s)
        c, sn = math.cos(th), math.sin(th)
        kappa = _lerp(curvature, start, step, s)
        offset = -(px - _lerp(tx, start, step, s)) * sn + (py - _lerp(ty, start, step, s)) * c   # + left
        along = speed * (1.0 - kappa * offset)
        damping = rate * mass[b]
        out[f] = -damping * (q_t[f] - along * c)
        out[f + 1] = -damping * (q_t[f + 1] - along * sn)
        out[f + 2] = -damping * q_t[f + 2]
        rot = np.empty(3)
        for i in range(3):
            rot[i] = reference[b, 3 + i] + q[f + 3 + i]
        ex, ey, ez = _third_row(rot)
        yaw_rate = speed * kappa
        relative = (q_t[f + 3] - yaw_rate * ex, q_t[f + 4] - yaw_rate * ey, q_t[f + 5] - yaw_rate * ez)
        for i in range(3):
            if i == 1 and spin_free[b]:
                out[f + 4] = 0.0
            else:
                out[f + 3 + i] = -rate * inertia[b, i] * relative[i]


class RelaxationDamper:
    """The relaxation damping of the module docstring on every rigid-body node of an assembled-to-be vehicle
    (``system``: :class:`models.runner.SimulationSystem`, before ``mbs.Assemble()``) on ``layout`` at ``speed``
    (m/s), at ``rate`` (1/s) until :meth:`switch_off`. Add it only where the curvature is constant under the
    whole car: elsewhere the track-following motion is no equilibrium."""

    def __init__(self, system, layout, speed: float, rate: float):
        import exudyn.itemInterface as eii

        if not (speed > 0 and rate >= 0):
            raise InputError("the relaxation needs a positive speed and a rate >= 0")
        mbs = system.mbs
        nodes, masses, inertias, spin = [], [], [], []
        for body, node, _, _ in system.vehicle.bodies.values():
            obj = mbs.GetObject(body)
            nodes.append(node)
            masses.append(float(obj["mass"]))
            inertias.append(np.asarray(obj["inertia"], dtype=float)[:3])
            spin.append(0)
        for ws in system.vehicle.wheelsets:
            nodes.append(ws.node)
            masses.append(float(ws.mass))
            inertias.append(np.asarray(ws.inertia, dtype=float))
            spin.append(1)
        if any(mbs.GetNode(nd)["nodeType"] != _ROTATION_VECTOR_NODE for nd in nodes):
            raise InputError("the steady-curving start needs rotation-vector Lie-group nodes for every body")
        self.reference = np.array([mbs.GetNode(nd)["referenceCoordinates"] for nd in nodes], dtype=float)
        self.mass, self.inertia = np.array(masses), np.array(inertias)
        self.spin_free = np.array(spin, dtype=np.int64)
        self.speed, self.rate = float(speed), float(rate)
        self._table = centre_line_table(layout, max(0.0, system.start - 50.0), min(layout.end, system.start + 2000.0))
        # each node's arc length at t = 0: its reference position projected from the build start
        x0, y0 = (float(v) for v in layout.position(system.start))
        h0 = float(layout.heading(system.start))
        self.arc0 = system.start + (self.reference[:, 0] - x0) * math.cos(h0) + (self.reference[:, 1] - y0) * math.sin(h0)
        self.forces = np.zeros(6 * len(nodes))
        self.nodes = nodes
        self._mbs = mbs

        def uf(mbs, t, item, q, q_t):
            if self.rate == 0.0:
                self.forces[:] = 0.0
            else:
                relaxation_forces(np.asarray(q), np.asarray(q_t), self.reference, self.mass, self.inertia,
                                  self.spin_free, self.arc0, t, self.speed, self.rate, *self._table, self.forces)
            return self.forces

        self.object = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes, forceUserFunction=uf))

    def switch_off(self) -> None:
        self.rate = 0.0

    def relative_energy(self, time: float) -> float:
        """Kinetic energy (J) of the vehicle's bodies' motion relative to the steady track-following motion at
        ``time`` (s) in the system's current state: sum of m |v - v_ss|^2 / 2 and J (omega - omega_ss)^2 / 2 (a
        wheelset's spin left out); zero in steady curving. (After Exudyn's assembly.)"""
        data = self._mbs.systemData
        q_all, v_all = np.asarray(data.GetODE2Coordinates()), np.asarray(data.GetODE2Coordinates_t())
        index = [self._mbs.GetNodeODE2Index(nd) + i for nd in self.nodes for i in range(6)]
        out = np.zeros(6 * len(self.nodes))
        relaxation_forces(q_all[index], v_all[index], self.reference, self.mass, self.inertia, self.spin_free,
                          self.arc0, time, self.speed, 1.0, *self._table, out)
        per = out.reshape(-1, 6) ** 2
        return float(0.5 * np.sum(per[:, :3] / self.mass[:, None]) + 0.5 * np.sum(per[:, 3:] / self.inertia))
