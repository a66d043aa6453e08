"""Linearisation of an assembled vehicle-track system about its current state (``corrsim modes coupled``).

The state is x = (q, v): Exudyn's ODE2 coordinates and their velocity coordinates (angular velocities for the
rotation-vector nodes). Exudyn's own linearisation (``ComputeLinearizedSystem``) assumes q' = v, which does not
hold for rotation vectors of spinning wheelsets (|theta| reaches 2 pi within a metre: it gave spurious unstable
real modes). Here the linear map is taken from the integrator itself: the state-transition matrix
Phi = dx(t0 + dt) / dx(t0) over a few Runge-Kutta steps, by central differences of perturbed runs. Its
eigenvalues mu give the continuous ones, lambda = log(mu) / dt (exact for a linear system; dt is short against
the highest frequency of interest: |Im lambda| dt < pi resolves up to 1 / (2 dt)). The eigenvectors of Phi are
those of the linearised system.

The contact row J = d(normal force) / dv of one contact gives the direction of the wheel-rail approach rate; the
mobility of that contact in normal direction is H(s) = J (sI - A)^-1 [0; M^-1 J^T]; a mode's share at the
contact is its part of the receptance H(s) / s, |residue / lambda|, normalised over the modes above 1 Hz (J's
scale cancels in the shares).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .track_model import COORDINATES as TRACK_COORDINATES, SETS as TRACK_SETS, ENERGY_GROUPS as TRACK_GROUPS


@dataclass
class LinearModes:
    """Eigenvalues (1/s), right eigenvectors (columns, state (q, v)) and contact shares of a linearised system."""

    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    contact_share: np.ndarray     # per eigenvalue: share in the contact's normal receptance (see module doc)
    n_ode2: int
    mass: np.ndarray              # mass matrix in velocity coordinates (n_ode2, n_ode2)
    contact_shares: np.ndarray | None = None   # (contacts, eigenvalues): the same for every contact asked for
    system_matrix: np.ndarray | None = None    # the continuous A (2 n_ode2 square): V diag(lambda) V^-1
    contact_rows: np.ndarray | None = None     # (contacts, n_ode2): d(normal force) / dv of each contact

    @property
    def frequency(self) -> np.ndarray:
        """Undamped natural frequency |lambda| / (2 pi) (Hz)."""
        return np.abs(self.eigenvalues) / (2 * np.pi)

    @property
    def damping_ratio(self) -> np.ndarray:
        return -self.eigenvalues.real / np.maximum(np.abs(self.eigenvalues), 1e-300)


def _reset(element, arc):
    if element is not None:
        element.start_on_track(arc)


def _solve_quiet(mbs, start: float, end: float, step: float):
    from .runner import solve_explicit

    solve_explicit(mbs, end, step, start_time=start)


def linearise_by_flow(mbs, time: float, step: float, element=None, n_steps: int = 2, contact=(0, 0),
                      position_eps: float = 1e-7, velocity_eps: float = 1e-5,
                      min_frequency: float = 1.0, more_contacts=()) -> LinearModes:
    """Linear modes of the assembled system ``mbs`` in its current state at ``time`` (s), from the
    state-transition matrix over ``n_steps`` RK44 steps of ``step`` s. With the wheel-rail ``element``,
    ``contact`` = (wheel index, slot, or None for all its patches) is the contact whose modal shares are
    wanted; ``more_contacts`` further ones (``contact_shares`` holds all, ``contact`` first). The system's state
    (and the element's track arc lengths) are restored afterwards."""
    import exudyn as exu

    data = mbs.systemData
    cur, init = exu.ConfigurationType.Current, exu.ConfigurationType.Initial
    base = [np.asarray(v, dtype=float).copy() for v in data.GetSystemState(configuration=cur)]
    arc0 = element.arc.copy() if element is not None else None
    n = base[0].size
    dt = n_steps * step

    def run(state):
        lists = [list(v) for v in state]
        data.SetSystemState(lists, configuration=init)
        data.SetSystemState(lists, configuration=cur)
        _reset(element, arc0)
        _solve_quiet(mbs, time, time + dt, step)
        out = data.GetSystemState(configuration=cur)
        return np.concatenate([np.asarray(out[0]), np.asarray(out[1])])

    contacts = [contact, *more_contacts]

    def normal_force(state):
        lists = [list(v) for v in state]
        data.SetSystemState(lists, configuration=cur)
        _reset(element, arc0)
        element.evaluate(time)
        # slot None: the wheel's total normal force (patch numbers are no identity: a patch may appear)
        return np.array([float(element.contact[w, :, 0].sum()) if slot is None else element.contact[w, slot, 0]
                         for w, slot in contacts])

    phi = np.zeros((2 * n, 2 * n))
    jacs = np.zeros((len(contacts), n))
    try:
        for j in range(2 * n):
            eps = position_eps if j < n else velocity_eps
            plus = [v.copy() for v in base]
            minus = [v.copy() for v in base]
            plus[j // n][j % n] += eps
            minus[j // n][j % n] -= eps
            phi[:, j] = (run(plus) - run(minus)) / (2 * eps)
            if j >= n and element is not None:
                jacs[:, j - n] = (normal_force(plus) - normal_force(minus)) / (2 * eps)
        # mass matrix in velocity coordinates, for the input of a contact force
        lists = [list(v) for v in base]
        data.SetSystemState(lists, configuration=init)
        data.SetSystemState(lists, configuration=cur)
        solver = exu.MainSolverStatic()
        settings = exu.SimulationSettings()
        settings.staticSolver.verboseMode = 0
        settings.solution.file.write = False      # InitializeSolver would write solution/ into the working dir
        settings.solution.file.writeInitialValues = False
        previous = exu.config.printToConsole
        exu.config.printToConsole = False
        try:
            solver.InitializeSolver(mbs, settings)
            solver.ComputeMassMatrix(mbs)
        finally:
            exu.config.printToConsole = previous
        mass = np.asarray(solver.GetSystemMassMatrix())[:n, :n].copy()
    finally:
        lists = [list(v) for v in base]
        data.SetSystemState(lists, configuration=init)
        data.SetSystemState(lists, configuration=cur)
        _reset(element, arc0)
    mu, vectors = np.linalg.eig(phi)
    lam = np.log(mu.astype(complex)) / dt
    # the continuous system matrix the flow map integrates (principal logarithm: |Im lambda| dt < pi)
    system = (vectors @ np.diag(lam) @ np.linalg.inv(vectors)).real
    if element is None:
        jacs = np.zeros((0, n))
    shares = _contact_shares(lam, vectors, mass, jacs, min_frequency)
    if not len(shares):
        shares = np.zeros((1, lam.size))
    return LinearModes(lam, vectors, shares[0], n, mass, shares, system, jacs)


def _contact_shares(lam, vectors, mass, jacs, min_frequency: float = 1.0) -> np.ndarray:
    """Each mode's share in the normal receptance of each contact (rows of ``jacs``, d(normal force) / dv)."""
    n = mass.shape[0]
    counted = (lam.imag >= 0) & (np.abs(lam) >= 2 * np.pi * min_frequency)
    shares = np.zeros((len(jacs), lam.size))
    for k, jac in enumerate(jacs):
        output = np.concatenate([np.zeros(n), jac])
        inp = np.concatenate([np.zeros(n), np.linalg.solve(mass, jac)])
        left = np.linalg.solve(vectors, inp)              # modal coordinates of the input
        # receptance (approach per normal force) = mobility / s: residue / lambda per mode; a complex pair
        # shares its residue, so both halves count on the Im >= 0 member; modes below min_frequency (the free
        # rolling and drift modes, lambda -> 0) are left out of the shares
        residue = np.abs((output @ vectors) * left) / np.maximum(np.abs(lam), 1e-300)
        share = np.where(counted, residue * np.where(np.abs(lam.imag) > 1e-9, 2.0, 1.0), 0.0)
        total = share.sum()
        shares[k] = share / total if total > 0 else share
    return shares


class TrackVariation:
    """A linearised vehicle-track system in which only the moving tracks' matrices change.

    Each track's coordinates T (plain coordinates: q_T' = v_T) obey M_T v_T' = -K_T q_T - C_T v_T + F(x), F the
    contact forces, linearised in the whole state x. From the system matrix A of :func:`linearise_by_flow` the
    contact part is dF/dx = M_T A[v_T, :] + K_T [q_T columns] + C_T [v_T columns]; another track's matrices
    (M', C', K') give A'[v_T, :] = M'^-1 (dF/dx - K' - C') and leave every other row. The operating point
    (the static deflection under the wheels) is that of the linearised track: a change of the track that moves
    it changes the contact's linearisation too, which this leaves out. One evaluation is one eigenvalue problem
    of A' (milliseconds for the car's 300 states)."""

    def __init__(self, modes: LinearModes, track_coordinates, parameters, min_frequency: float = 1.0):
        from .track_model import track_matrices

        if modes.system_matrix is None:
            raise ValueError("the linearisation keeps no system matrix")
        self.base = modes
        self.n = modes.n_ode2
        self.tracks = [np.asarray(t, dtype=np.int64) for t in track_coordinates]
        self.min_frequency = min_frequency
        M, C, K = track_matrices(parameters)
        A, n = modes.system_matrix, self.n
        self.contact_part = []
        for T in self.tracks:
            part = M @ A[n + T, :]
            part[:, T] += K
            part[:, n + T] += C
            self.contact_part.append(part)

    def system_matrix(self, parameters) -> np.ndarray:
        """A' with the tracks' matrices of ``parameters``."""
        from .track_model import track_matrices

        return self._with_tracks(*track_matrices(parameters))

    def _with_tracks(self, M, C, K) -> np.ndarray:
        A, n = self.base.system_matrix.copy(), self.n
        for T, part in zip(self.tracks, self.contact_part):
            rows = part.copy()
            rows[:, T] -= K
            rows[:, n + T] -= C
            A[n + T, :] = np.linalg.solve(M, rows)
        return A

    def modes(self, parameters) -> LinearModes:
        """The linear modes with the tracks' matrices of ``parameters`` (contact shares and mass matrix too)."""
        from .track_model import track_matrices

        M, C, K = track_matrices(parameters)
        A = self._with_tracks(M, C, K)
        lam, vectors = np.linalg.eig(A)
        mass = self.base.mass.copy()
        for T in self.tracks:
            mass[np.ix_(T, T)] = M
        jacs = self.base.contact_rows
        shares = _contact_shares(lam, vectors, mass, jacs, self.min_frequency) if jacs is not None and len(jacs) \
            else np.zeros((1, lam.size))
        return LinearModes(lam, vectors, shares[0], self.n, mass, shares, A, jacs)


_RIGID_COORDINATES = ("x", "y", "z", "roll", "spin/pitch", "yaw")


def coordinate_groups(system) -> list:
    """A group name for every ODE2 coordinate: '<body> <direction>' for vehicle bodies and wheelsets (x, y, z
    along the track axes, roll, spin/pitch, yaw), '<wheelset> <shape label of its flexible mode k>' (e.g.
    'wheelset1 first antisymmetric bending (longitudinal)'), 'track<k> vertical' / 'track<k> lateral' /
    'track<k> rail roll' (:data:`models.track_model.SETS`). Translations are Exudyn ground-axis coordinates; :func:`modal_energy` turns them into
    track axes."""
    mbs = system.mbs
    n = len(mbs.systemData.GetODE2Coordinates())
    names = ["other"] * n

    def rigid(node, body_name):
        first = mbs.GetNodeODE2Index(node)
        for i, d in enumerate(_RIGID_COORDINATES):
            names[first + i] = f"{body_name} {d}"

    for name, (_, node, _, _) in system.vehicle.bodies.items():
        rigid(node, name)
    for w, ws in enumerate(system.vehicle.wheelsets):
        rigid(ws.node, f"wheelset{w + 1}")
        if ws.kind == "flexible":
            for node in mbs.GetObject(ws.body)["nodeNumbers"]:
                # Exudyn's NodeIndex compares by identity: as ints, or the reference frame's coordinates get the
                # mode labels too (then every flexible mode showed 0 % rigid-body energy, P2 included)
                if int(node) != int(ws.node):
                    first = mbs.GetNodeODE2Index(node)
                    for k in range(ws.n_modes):
                        label = ws.mode_labels[k] if k < len(ws.mode_labels) else f"flexible mode {k + 1}"
                        names[first + k] = f"wheelset{w + 1} {label}"
    for w, track in enumerate(system.element.tracks):
        first = mbs.GetNodeODE2Index(track.node)
        for i in range(len(TRACK_COORDINATES)):
            group = next(g for g, ix in TRACK_GROUPS.items() if i in ix)
            kind = next(k for k, groups in TRACK_SETS.items() if group in groups)
            names[first + i] = f"track{w + 1} {kind.replace('_', ' ')}"
    return names


# the leading wheelset's and its track's displacements a mode shape is read at: (name, group of the coordinate,
# offset within the track node (None: the wheelset's own group), lateral)
SHAPE_POINTS = (("wheelset z", "wheelset1 z", None, False), ("rail left z", "track1", 0, False),
                ("rail right z", "track1", 1, False), ("sleeper z", "track1", 2, False),
                ("wheelset y", "wheelset1 y", None, True), ("rail left y", "track1", 4, True),
                ("rail right y", "track1", 5, True), ("sleeper y", "track1", 6, True))


def mode_shapes(modes: LinearModes, groups: list, heading: float) -> list:
    """Per mode, the leading wheelset's and its track's (track1) vertical and lateral displacements in the mode
    shape (:data:`SHAPE_POINTS`): {name: (amplitude, phase in degrees)}, the amplitudes relative to the largest
    of them and the phases relative to it. Vertical is up for both (the static deflection under load is negative
    for wheelset and rails alike); the wheelset's ground-axis translations are turned to the track's lateral at
    ``heading`` (rad), + to the left as the track's y. Empty where the system has no wheelset1 or track1."""
    if "wheelset1 z" not in groups or not any(g.startswith("track1 ") for g in groups):
        return [{} for _ in range(modes.eigenvalues.size)]
    out = []
    for r in range(modes.eigenvalues.size):
        values = _shape_values(modes.eigenvectors[: modes.n_ode2, r], groups, heading)
        ref = max(values.values(), key=abs)
        if abs(ref) == 0:
            out.append({})
            continue
        out.append({name: (float(abs(v / ref)), float(np.degrees(np.angle(v / ref)))) for name, v in values.items()})
    return out


# stations (m) along the leading wheelset's axle at which its deformed centre line is read: the axle's length in
# 0.1 m steps, the wheels' rim centres and the journals' ends among them (the reference wheelset's 2.28 m axle)
AXLE_STATIONS = tuple(np.round(np.linspace(-1.14, 1.14, 23), 4)) + (-0.745, 0.745)
AXLE_CORE = 0.05     # m: FE nodes within this of the axle's centre line stand for it (a bending section stays plane)


def axle_lines(system, modes: LinearModes, groups: list, heading: float) -> list:
    """Per mode, the leading wheelset's axle centre line displaced by the mode shape: at each of
    :data:`AXLE_STATIONS` (m along the axle, + to the left) its vertical and longitudinal displacement in track
    axes, complex, as (real, imaginary) pairs, in the same units as :func:`mode_shapes` (relative to the largest of
    the shape's points, whose phase is 0). The line is the rigid motion (translation; roll and yaw from the
    rotation increments, which a Lie-group node's velocity coordinates give in the body frame as its angular
    velocity, omega_b / lambda, turned to ground by the frame's rotation and to the track at ``heading``) plus, for
    a flexible (FFRF) wheelset, its modal displacements at the FE nodes near the centre line, turned from the body
    frame the same way. Empty where the system has no wheelset1 or track1."""
    import exudyn as exu

    if "wheelset1 z" not in groups or not any(g.startswith("track1 ") for g in groups):
        return [{} for _ in range(modes.eigenvalues.size)]
    mbs = system.mbs
    ws = system.vehicle.wheelsets[0]
    index = {d: groups.index(f"wheelset1 {d}") for d in ("x", "y", "z", "roll", "spin/pitch", "yaw")}
    c, s_ = np.cos(heading), np.sin(heading)
    stations = np.array(sorted(set(AXLE_STATIONS)))
    frame_rotation = np.asarray(mbs.GetNodeOutput(int(ws.node), exu.OutputVariableType.RotationMatrix)).reshape(3, 3)
    bending = None
    if ws.kind == "flexible":
        obj = mbs.GetObject(ws.body)
        modal = int(obj["nodeNumbers"][1])          # [0] is the frame: ws.node
        basis = np.asarray(obj["modeBasis"])                    # (3 n_nodes, n_modes), body frame
        positions = np.asarray(obj["referencePositions"]).reshape(-1, 3)
        # the axle lies along the body's y; a node of the core belongs to the nearest station
        core = np.flatnonzero(np.hypot(positions[:, 0], positions[:, 2]) <= AXLE_CORE)
        nearest = np.abs(positions[core, 1][:, None] - stations[None, :]).argmin(axis=1)
        shapes = np.zeros((stations.size, 3, basis.shape[1]))
        for j in range(stations.size):
            nodes = core[nearest == j]
            if nodes.size == 0:
                raise ValueError(f"no FE node of the axle's core near y = {stations[j]} m")
            rows = basis.reshape(-1, 3, basis.shape[1])[nodes]        # (nodes, 3, modes)
            shapes[j] = rows.mean(axis=0)
        first = mbs.GetNodeODE2Index(modal)
        # body frame -> ground -> track axes (x along, y left, z up)
        to_track = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]]) @ frame_rotation
        bending = (to_track @ shapes.transpose(1, 0, 2).reshape(3, -1)).reshape(3, stations.size, -1)
        bending = (bending, first, basis.shape[1])
    out = []
    for r in range(modes.eigenvalues.size):
        q = modes.eigenvectors[: modes.n_ode2, r]
        ref = _shape_reference(q, groups, heading)
        if ref == 0:
            out.append({})
            continue
        along = c * q[index["x"]] + s_ * q[index["y"]]
        v = modes.eigenvectors[modes.n_ode2:, r]
        turn = frame_rotation @ (v[index["roll"]:index["roll"] + 3] / modes.eigenvalues[r])   # ground axes
        roll = c * turn[0] + s_ * turn[1]                                # about the track's x
        vertical = q[index["z"]] + roll * stations
        longitudinal = along - turn[2] * stations
        if bending is not None:
            shape, first, n = bending
            eta = q[first:first + n]
            longitudinal = longitudinal + shape[0] @ eta
            vertical = vertical + shape[2] @ eta
        out.append({"y": [float(v) for v in stations],
                    "vertical": [[float(v.real), float(v.imag)] for v in vertical / ref],
                    "longitudinal": [[float(v.real), float(v.imag)] for v in longitudinal / ref]})
    return out


def _shape_reference(q: np.ndarray, groups: list, heading: float) -> complex:
    """The complex value of the largest of a mode's :data:`SHAPE_POINTS` (0 where it has none): what
    :func:`mode_shapes` and :func:`axle_lines` give their amplitudes and phases relative to."""
    values = _shape_values(q, groups, heading)
    return max(values.values(), key=abs) if values else 0


def _shape_values(q: np.ndarray, groups: list, heading: float) -> dict:
    wz = groups.index("wheelset1 z")
    wx, wy = groups.index("wheelset1 x"), groups.index("wheelset1 y")
    track = next(i for i, g in enumerate(groups) if g.startswith("track1 "))
    c, s = np.cos(heading), np.sin(heading)
    values = {}
    for name, group, offset, _ in SHAPE_POINTS:
        if offset is not None:
            values[name] = q[track + offset]
        elif group.endswith(" z"):
            values[name] = q[wz]
        else:
            values[name] = -s * q[wx] + c * q[wy]
    return values


def phase_difference(a: float, b: float) -> float:
    """a - b (degrees) wrapped to (-180, 180]."""
    d = (a - b + 180.0) % 360.0 - 180.0
    return 180.0 if d == -180.0 else d


def modal_energy(modes: LinearModes, mass: np.ndarray, groups: list, heading: float) -> list:
    """Per mode, the share of kinetic energy (M_ii |v_i|^2, normalised) in each coordinate group, with
    ground-axis translations turned into track axes at ``heading`` (rad)."""
    n = modes.n_ode2
    c, s = np.cos(heading), np.sin(heading)
    out = []
    for r in range(modes.eigenvalues.size):
        v = modes.eigenvectors[n:, r]
        # diagonal kinetic energy M_ii |v_i|^2: the full |conj(v_i) (M v)_i| puts the FFRF body's large
        # rigid-flexible inertia coupling of a spinning wheelset into the modal coordinates' share
        e = np.diag(mass) * np.abs(v) ** 2
        shares = {}
        for i, g in enumerate(groups):
            if g.endswith(" x") and i + 1 < n and groups[i + 1].endswith(" y"):
                along, across = abs(c * v[i] + s * v[i + 1]), abs(-s * v[i] + c * v[i + 1])
                total = along ** 2 + across ** 2
                if total > 0:
                    shares[g] = shares.get(g, 0.0) + (e[i] + e[i + 1]) * along ** 2 / total
                    gy = groups[i + 1]
                    shares[gy] = shares.get(gy, 0.0) + (e[i] + e[i + 1]) * across ** 2 / total
                continue
            if g.endswith(" y") and i > 0 and groups[i - 1].endswith(" x"):
                continue
            shares[g] = shares.get(g, 0.0) + e[i]
        total = sum(shares.values())
        out.append({k: v / total for k, v in sorted(shares.items(), key=lambda kv: -kv[1])} if total > 0 else {})
    return out
