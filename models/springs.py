"""Translational spring-dampers between a rigid body and a flexible wheelset's axle box, in one compiled call.

A primary suspension spring of the reference car acts only on the relative displacement and velocity of its two
points, in the frame of the rigid body's marker (marker 0, the bogie frame): Exudyn's
``ObjectConnectorRigidBodySpringDamper`` with zero rotational stiffness and damping (its documentation, "connector
forces"):

    f = K (A0^T (p1 - p0) - offset) + D A0^T (v1 - v0),   F = A0 f (global)

with the force +F on marker 0 and -F on marker 1. Marker 1 is the axle box: Exudyn's
``MarkerSuperElementRigid`` on a ring of journal nodes, whose position is the weighted mean of the nodes'
positions, p1 = p + A (c + Phibar eta), exactly linear in the modal coordinates eta
(:mod:`models.modal_wheels`); its velocity and the generalized forces of a force there follow from that
(ibid.). Marker 0 is a rigid-body marker at c0 on a rotation-vector Lie-group node: p0 = p + A0 c0, v0 = v +
A0 (w0 x c0), generalized forces [F, c0 x (A0^T F)].

Why: Exudyn evaluates such a super-element marker with its rotation and full jacobian over every ring node and
mode at every Runge-Kutta stage: the four axle boxes of the flexible leading bogie were about 30 % of a step of
the reference car. Here all of them are one compiled call in one force user function, and the rotation of the
axle box, which these springs do not use, is not computed.
"""

from __future__ import annotations

import numpy as np

from .modal_wheels import ModalWheel, spring_loads

_LIE_GROUP_NODE = "RigidBodyRotVecLG"


def compilable(mbs, marker0: int, marker1: int, stiffness, damping, offset) -> bool:
    """Whether a spring can be compiled: translational only (no rotational stiffness, damping or offset), marker 0
    a rigid-body marker on a rigid body with a rotation-vector Lie-group node, marker 1 a super-element marker of
    a reduced-order flexible body whose frame node is one too."""
    if any(float(v) != 0.0 for v in (*stiffness[3:], *damping[3:], *offset[3:])):
        return False
    m0, m1 = mbs.GetMarker(marker0), mbs.GetMarker(marker1)
    if m0["markerType"] != "BodyRigid" or m1["markerType"] != "SuperElementRigid":
        return False
    body0, body1 = mbs.GetObject(m0["bodyNumber"]), mbs.GetObject(m1["bodyNumber"])
    if body0["objectType"] != "RigidBody" or body1["objectType"] != "FFRFreducedOrder":
        return False
    return (mbs.GetNode(body0["nodeNumber"])["nodeType"] == _LIE_GROUP_NODE
            and mbs.GetNode(body1["nodeNumbers"][0])["nodeType"] == _LIE_GROUP_NODE)


class CompiledSprings:
    """The compiled springs of one system (see the module), added with :meth:`add` and handed to Exudyn by
    :meth:`finish` as one ``ObjectGenericODE2`` without matrices over the bodies' nodes, whose force user function
    returns their generalized forces."""

    def __init__(self, mbs):
        self.mbs = mbs
        self._springs = []

    def add(self, marker0: int, marker1: int, stiffness, damping, offset) -> None:
        """A spring from rigid marker ``marker0`` to axle-box marker ``marker1`` (:func:`compilable`), with the
        translational parts of Exudyn's 6-vectors ``stiffness``, ``damping`` and ``offset``."""
        self._springs.append((marker0, marker1, np.asarray(stiffness[:3], dtype=float),
                              np.asarray(damping[:3], dtype=float), np.asarray(offset[:3], dtype=float)))

    def finish(self):
        """Add the force object (after every spring); returns its object number, or None without springs."""
        import exudyn.itemInterface as eii

        mbs = self.mbs
        if not self._springs:
            return None
        nodes, slot_of = [], {}

        def slot(node):
            if node not in slot_of:
                slot_of[node] = sum(len(mbs.GetNode(n)["referenceCoordinates"]) for n in nodes)
                nodes.append(node)
            return slot_of[node]

        rows = {"local0": [], "reference0": [], "reference1": [], "wheels": [], "slot0": [], "slot1": []}
        for marker0, marker1, *_ in self._springs:
            m0, m1 = mbs.GetMarker(marker0), mbs.GetMarker(marker1)
            node0 = mbs.GetObject(m0["bodyNumber"])["nodeNumber"]
            body1 = mbs.GetObject(m1["bodyNumber"])
            frame, modal = body1["nodeNumbers"]
            rows["slot0"].append(slot(node0))
            rows["slot1"].append(slot(frame))
            if slot(modal) != rows["slot1"][-1] + 6:
                raise AssertionError("a flexible body's modal node must follow its frame node")
            rows["local0"].append(np.asarray(m0["localPosition"], dtype=float))
            rows["reference0"].append(np.asarray(mbs.GetNode(node0)["referenceCoordinates"], dtype=float))
            rows["reference1"].append(np.asarray(mbs.GetNode(frame)["referenceCoordinates"], dtype=float))
            rows["wheels"].append(ModalWheel.of_marker(np.asarray(body1["modeBasis"]),
                                                       np.asarray(body1["referencePositions"]),
                                                       m1["meshNodeNumbers"], m1["weightingFactors"]))
        n_modes = rows["wheels"][0].phi.shape[1]
        size = slot_of[nodes[-1]] + len(mbs.GetNode(nodes[-1])["referenceCoordinates"])
        loads = np.zeros(size)
        fixed = (np.array(rows["local0"]), np.array(rows["reference0"]))
        flexible = (np.array(rows["reference1"]), np.array([w.centre for w in rows["wheels"]]),
                    np.array([w.phi for w in rows["wheels"]]))
        laws = tuple(np.array([spring[k] for spring in self._springs]) for k in (2, 3, 4))
        slots = (np.array(rows["slot0"], dtype=np.int64), np.array(rows["slot1"], dtype=np.int64))
        frames = (slots[0], slots[1], slots[1] + 6)      # where each body's coordinates start in the object's

        def uf(mbs, t, item, q, q_t):
            spring_loads(np.asarray(q), np.asarray(q_t), frames[0], fixed[1], fixed[0], frames[1], frames[2],
                         n_modes, *flexible, *laws, *slots, loads)
            return loads

        return mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=nodes, forceUserFunction=uf))
