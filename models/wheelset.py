"""Wheelsets in Exudyn: a flexible FFRF reduced-order body built from the FE model, and a rigid one.

Both builders return a :class:`WheelsetHandles` with the same markers, so a vehicle model does not care which
kind it got: a rigid-body marker at each wheel (for the wheel-rail force element) and at each axle box (for the
primary suspension). Frame: y along the axle, z up; the wheelset centre at ``position``.

Flexible wheelsets: the interface markers are ``MarkerSuperElementRigid`` on node rings (the rim's inner edge
for the wheels, the journal end edge for the axle boxes) with arc-length weights; per Exudyn's measured costs
the number of nodes in such markers, not the number of modes, drives the time per step (a coarser mesh or a
ring subset is the lever when the dynamics needs speed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from contact.errors import InputError

from .wheelset_fe import WheelsetGeometry, WheelsetModes, wheelset_modes


@dataclass
class WheelsetHandles:
    """Exudyn indices of one wheelset."""

    kind: str                 # "flexible" or "rigid"
    node: int                 # rigid-body (reference frame) node
    body: int                 # object number
    wheel_markers: tuple      # (left, right) rigid-body markers at the wheels
    axlebox_markers: tuple    # (left, right) rigid-body markers at the axle boxes
    mass: float
    inertia: tuple
    n_modes: int = 0
    mode_labels: tuple = ()   # shape label of each flexible mode ("first symmetric bending (vertical)", ...)


def _interface(modes, interface_class):
    """Exudyn's reduced-order interface of ``modes``' FE model and a dict of its node rings, made once per model
    and kept on it (the interface's inertia invariants take about 0.9 s per wheelset, a ring 0.07 s; every
    wheelset and continuation run of a study uses the same). Sharing one interface is safe: of the attributes
    its AddObjectFFRFreducedOrder writes per object only its Python user functions read, which are not used."""
    entry = getattr(modes, "_ffrf_interface", None)
    if entry is None:
        # rotation-vector reference node: no algebraic constraint, so explicit Runge-Kutta integration works
        interface = interface_class(modes.fem, rigidBodyNodeType="NodeType.RotationRotationVector")
        entry = modes._ffrf_interface = (interface, {})
    return entry


def _ring(fem, centre_y: float, radius: float, max_nodes: int = 24):
    """Nodes on the circle of ``radius`` in the plane y = centre_y and their arc-length weights, so that the
    weighted mean of the ring is its centre (trapezoidal rule on the circle). Rings with more than
    ``max_nodes`` nodes keep every k-th node in angle: the marker's cost per step grows with its node count
    (90 nodes on the rim cost 4 ms per step for the bogie), and an even subset still averages the ring's rigid
    motion and its low circumferential harmonics."""
    nodes = np.asarray(fem.GetNodesOnCircle([0.0, centre_y, 0.0], [0.0, 1.0, 0.0], radius, tolerance=1e-4))
    if nodes.size < 3:
        raise InputError(f"no node ring of radius {radius} m at y = {centre_y} m in the wheelset mesh")
    pos = fem.GetNodePositionsAsArray()[nodes]
    angle = np.arctan2(pos[:, 2], pos[:, 0])
    order = np.argsort(angle)
    nodes, angle = nodes[order], angle[order]
    stride = -(-nodes.size // max_nodes)
    nodes, angle = nodes[::stride], angle[::stride]
    gaps = np.diff(np.concatenate([angle, [angle[0] + 2 * np.pi]]))
    weights = 0.5 * (gaps + np.roll(gaps, 1))
    weights /= weights.sum()
    # least-norm correction so the weighted centroid is exactly the circle's centre (mesh rings are not evenly
    # spaced; uncorrected, a 23-node subset of the rim put the wheel marker 0.16 mm off the axle)
    constraints = np.vstack([np.ones_like(angle), np.cos(angle), np.sin(angle)])
    residual = np.array([1.0, 0.0, 0.0]) - constraints @ weights
    weights += constraints.T @ np.linalg.solve(constraints @ constraints.T, residual)
    return [int(n) for n in nodes], weights


# modal damping ratio of the flexible wheelset's modes (structural damping of steel wheelsets: 0.1-1 %)
DAMPING_RATIO = 0.005


def add_flexible_wheelset(mbs, modes: WheelsetModes, geometry: WheelsetGeometry, position,
                          velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0),
                          damping_ratio: float = DAMPING_RATIO, rotation=None,
                          gravity=(0.0, 0.0, 0.0)) -> WheelsetHandles:
    """Add the FFRF reduced-order wheelset of ``modes`` (FE model with its eigenmodes) to ``mbs``.

    ``damping_ratio``: modal damping of every flexible mode (fraction of critical), applied as the diagonal
    modal damping matrix c_i = 2 zeta sqrt(k_i m_i) of the (M- and K-orthogonal) eigenmodes. Default 0.5 %:
    solid steel wheelsets have about 0.1-1 % structural damping; a stiffness-proportional factor would instead
    rise with frequency (1e-4 s gave 2.3 % at 74 Hz and 14 % at 449 Hz).
    """
    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.FEM import ObjectFFRFreducedOrderInterface

    fem = modes.fem
    cms, rings = _interface(modes, ObjectFFRFreducedOrderInterface)
    obj = cms.AddObjectFFRFreducedOrder(mbs, positionRef=list(position), initialVelocity=list(velocity),
                                        rotationMatrixRef=[] if rotation is None else np.asarray(rotation),
                                        initialAngularVelocity=list(angular_velocity),
                                        gravity=list(gravity))
    body = obj["oFFRFreducedOrder"]
    if damping_ratio > 0:
        m, k = np.diag(cms.massMatrixReduced), np.diag(cms.stiffnessMatrixReduced)
        damping = exu.MatrixContainer()
        damping.SetWithDenseMatrix(np.diag(2.0 * damping_ratio * np.sqrt(np.abs(k) * m)), useDenseMatrix=False)
        mbs.SetObjectParameter(body, "dampingMatrixReduced", damping)
    g = geometry

    def marker(ring):
        nodes, weights = ring
        return mbs.AddMarker(eii.MarkerSuperElementRigid(bodyNumber=body, meshNodeNumbers=np.array(nodes),
                                                          weightingFactors=weights,
                                                          useAlternativeApproach=True))

    def ring(y, radius):
        if (y, radius) not in rings:
            rings[(y, radius)] = _ring(fem, y, radius)
        return rings[(y, radius)]

    wheel_y = g.rim_centre - g.rim_half_width
    wheels = tuple(marker(ring(s * wheel_y, g.rim_inner_radius)) for s in (1.0, -1.0))  # (left, right): +y is left
    boxes = tuple(marker(ring(s * g.journal_end, g.journal_diameter / 2)) for s in (1.0, -1.0))  # (left, right): +y is left
    return WheelsetHandles("flexible", obj["nRigidBody"], body, wheels, boxes, modes.mass, modes.inertia,
                           int(modes.frequencies.size), tuple(modes.labels))


def add_rigid_wheelset(mbs, mass: float, inertia, geometry: WheelsetGeometry, position,
                       velocity=(0.0, 0.0, 0.0), angular_velocity=(0.0, 0.0, 0.0), rotation=None,
                       gravity=(0.0, 0.0, 0.0)) -> WheelsetHandles:
    """Add a rigid wheelset of ``mass`` (kg) and principal ``inertia`` (Ixx, Iyy, Izz) (kg m^2)."""
    import exudyn.itemInterface as eii
    from exudyn.utilities import RigidBodyInertia

    if not (mass > 0 and all(v > 0 for v in inertia)):
        raise InputError("wheelset mass and inertia must be positive")
    body_inertia = RigidBodyInertia(mass=mass, inertiaTensor=np.diag(inertia))
    import exudyn as exu

    res = mbs.CreateRigidBody(inertia=body_inertia, referencePosition=list(position),
                              referenceRotationMatrix=np.eye(3) if rotation is None else np.asarray(rotation),
                              nodeType=exu.NodeType.RotationRotationVector,
                              initialVelocity=list(velocity), initialAngularVelocity=list(angular_velocity),
                              gravity=list(gravity), returnDict=True)
    body, node = res["bodyNumber"], res["nodeNumber"]
    g = geometry

    def marker(y):
        return mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[0.0, y, 0.0]))

    wheels = tuple(marker(s * (g.rim_centre - g.rim_half_width)) for s in (1.0, -1.0))  # (left, right): +y is left
    boxes = tuple(marker(s * g.journal_end) for s in (1.0, -1.0))  # (left, right): +y is left
    return WheelsetHandles("rigid", node, body, wheels, boxes, float(mass), tuple(float(v) for v in inertia))


def trusted_cache_file(path) -> bool:
    """Whether a cache file may be used: a regular file (not a link) owned by this user, and neither it nor its
    folder writable by anyone else (as ssh treats its keys). The file is plain data and cannot run code; this
    keeps another user from feeding a study a wheelset of their making."""
    import os
    import stat
    from pathlib import Path

    path = Path(path)
    try:
        info = os.lstat(path)
        folder = os.stat(path.parent)
    except OSError:
        return False
    uid = os.getuid() if hasattr(os, "getuid") else info.st_uid
    open_to_others = stat.S_IWGRP | stat.S_IWOTH
    return (stat.S_ISREG(info.st_mode) and info.st_uid == uid and not info.st_mode & open_to_others
            and folder.st_uid == uid and not folder.st_mode & open_to_others)


def _modes_to_tree(modes: WheelsetModes, key: str) -> dict:
    """The cache content: the key it was made for, the modes' summary and the FEM interface's data."""
    return {"key": key, "mass": float(modes.mass), "inertia": [float(v) for v in modes.inertia],
            "frequencies": np.asarray(modes.frequencies, dtype=float), "labels": list(modes.labels),
            "n_nodes": int(modes.n_nodes), "fem": dict(vars(modes.fem))}


def _modes_from_tree(tree: dict, key: str) -> WheelsetModes:
    from exudyn.FEM import FEMinterface

    if tree.get("key") != key:
        raise ValueError("cache file made for another model")
    fem = FEMinterface()
    fem.__dict__.update(tree["fem"])
    return WheelsetModes(tree["mass"], tuple(tree["inertia"]), tree["frequencies"], list(tree["labels"]),
                         tree["n_nodes"], fem)


_MODELS = {}        # this process's models by cache key, with their file's stamp: every continuation run of a
                    # study builds the same one


def flexible_wheelset_model(n_modes: int = 7, maxh: float = 0.05, geometry: WheelsetGeometry | None = None,
                            cache: bool = True):
    """FE wheelset with ``n_modes`` free-free modes, ready for :func:`add_flexible_wheelset`.

    Meshing and the eigen solve take 10-15 s; with ``cache`` the result is kept in ``$CORRSIM_CACHE`` (default
    ``~/.cache/corrsim``, about 75 MB per model) under a key of the inputs and of the FE code's source, so every
    continuation run of a study reuses it; within one process, the model object itself. The file is plain data
    (:mod:`models.plain_data`: JSON and numeric arrays, read without pickle) with its key inside, so a planted or
    damaged file cannot run code. The mode basis is canonical (:func:`models.wheelset_fe.canonical_modes`), so a
    cached and a fresh model are the same. An unusable cache is rebuilt.
    """
    import dataclasses
    import hashlib
    import os
    from pathlib import Path

    from . import wheelset_fe
    from .plain_data import load_tree, save_tree

    geometry = geometry or WheelsetGeometry()
    if not cache:
        return wheelset_modes(geometry, n_modes=n_modes, maxh=maxh), geometry
    source = Path(wheelset_fe.__file__).read_bytes() + Path(__file__).read_bytes()
    key = hashlib.sha256(repr((n_modes, maxh, dataclasses.asdict(geometry), wheelset_fe.STEEL)).encode()
                         + source).hexdigest()[:20]
    folder = Path(os.environ.get("CORRSIM_CACHE", Path.home() / ".cache" / "corrsim"))
    path = folder / f"wheelset-{key}.npz"

    def stamp():                     # the file as it is now: a changed or removed file is read again
        try:
            st = path.stat()
            return str(path), st.st_ino, st.st_size, st.st_mtime_ns
        except OSError:
            return str(path), None
    if _MODELS.get(key, (None, None))[0] == stamp():
        return _MODELS[key][1], geometry
    try:
        if not trusted_cache_file(path):
            raise OSError("cache file not trusted")
        modes = _modes_from_tree(load_tree(path), key)
        if int(modes.frequencies.size) == n_modes:
            _MODELS[key] = (stamp(), modes)
            return modes, geometry
    except Exception:   # missing, truncated, planted or from another version: build again
        pass
    modes = wheelset_modes(geometry, n_modes=n_modes, maxh=maxh)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        save_tree(path, _modes_to_tree(modes, key))
    except (OSError, ValueError):
        pass            # a read-only home, or data that is not plain: run without the cache
    _MODELS[key] = (stamp(), modes)
    return modes, geometry
