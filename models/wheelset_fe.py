"""Finite element model of a flexible wheelset: axle with wheels, free-free modes with shape labels.

Geometry (parametric, :class:`WheelsetGeometry`): a stepped axle along the y axis (journals, wheel seats, body)
and two wheels, each a hub, a web disc and a rim, meshed with second-order tetrahedra by netgen (OCC kernel).
As in the seed thesis (section 3.2.2.1: "the wheels were modelled as rigid and added to the axle"), the wheels
are given a stiffness 100 times that of steel, so the flexible modes are those of the axle loaded by the wheel
masses; all parts have the density of steel. The default dimensions were tuned (Nelder-Mead on a coarse mesh) towards mass, inertia and
the seven lowest distinct mode shapes of Table 3.1 of the thesis (mass 794 kg, Ixx = Izz = 374, Iyy = 50 kg m^2;
79, 95, 225, 518, 570, 605, 708 Hz).

Frame: y along the axle (wheelset axis), x longitudinal, z vertical; origin at the wheelset centre.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from contact.errors import InputError

STEEL = {"youngsModulus": 2.1e11, "poissonsRatio": 0.3, "density": 7850.0}

THESIS_TABLE_3_1 = {
    "mass": 794.0, "inertia": (374.0, 50.0, 374.0),
    "modes": [(79.0, "first antisymmetric torsion"), (95.0, "first symmetric bending"),
              (225.0, "first antisymmetric bending"), (518.0, "second symmetric bending"),
              (570.0, "first symmetric torsion"), (605.0, "first symmetric axial"),
              (708.0, "second antisymmetric bending")],
}


@dataclass(frozen=True)
class WheelsetGeometry:
    """Dimensions (m) of the axle and wheels, wheels symmetric about y = 0, and the axle boxes' mass (kg)."""

    journal_end: float = 1.14            # axle end (half length)
    journal_diameter: float = 0.12
    body_half_length: float = 0.66       # axle body between the wheel seats
    body_diameter: float = 0.153
    seat_diameter: float = 0.164
    seat_half_width: float = 0.09
    wheel_centre: float = 0.73           # y of the wheel hub / web centre
    rim_centre: float = 0.745            # y of the rim centre (taping-line side)
    hub_radius: float = 0.16
    hub_half_width: float = 0.047
    web_radius: float = 0.37
    web_half_width: float = 0.0119
    rim_inner_radius: float = 0.3519
    rim_outer_radius: float = 0.4125
    rim_half_width: float = 0.0569
    gear_radius: float = 0.1972          # spur gear on the axle body centre (motorised wheelset), 0 = none
    gear_half_width: float = 0.016
    wheel_stiffness_factor: float = 100.0
    # kg per axle box (bearing, housing, what moves with the journal but not with the bogie), lumped on the
    # journal's end ring, where the primary springs act: 0 as in the seed thesis, whose section 5.1 names its
    # omission as a reason why its wheelset eigenfrequencies may be too high and its wavelengths too short. A real
    # bearing's centre lies 0.1-0.15 m inboard of the axle end, where bending moves the journal less, so for a
    # given mass this overstates the shift of the bending modes. Translational mass: on the ring it also adds
    # m r^2 to the spin inertia (both boxes of 100 kg: 0.7 kg m^2, 1.4 % of Iyy), which a real bearing does not.
    axle_box_mass: float = 0.0

    def __post_init__(self):
        for k, v in asdict(self).items():
            if k == "axle_box_mass":
                if not (math.isfinite(v) and v >= 0):
                    raise InputError(f"axle_box_mass must be a mass of at least 0 kg, got {v}")
            elif not (math.isfinite(v) and (v > 0 or (k == "gear_radius" and v == 0))):
                raise InputError(f"wheelset dimension {k} must be positive, got {v}")
        if not (self.journal_diameter <= self.seat_diameter and self.body_diameter <= self.seat_diameter):
            raise InputError("wheel seats must be the thickest part of the axle")
        if not (self.rim_inner_radius < self.rim_outer_radius and self.hub_radius < self.rim_inner_radius):
            raise InputError("wheel radii must grow from hub to rim")


@dataclass
class WheelsetModes:
    """Mass (kg), inertia (Ixx, Iyy, Izz) (kg m^2) and free-free flexible modes of a wheelset FE model."""

    mass: float
    inertia: tuple
    frequencies: np.ndarray
    labels: list
    n_nodes: int
    fem: object = field(default=None, repr=False)   # exudyn FEMinterface holding mesh and modes

    def to_dict(self) -> dict:
        return {"mass": self.mass, "inertia": list(self.inertia), "n_nodes": self.n_nodes,
                "modes": [{"frequency": float(f), "label": lab} for f, lab in zip(self.frequencies, self.labels)]}

    def distinct(self):
        """One (frequency, label) per distinct shape: the pairs of bending modes in x and z counted once."""
        out = []
        for f, lab in zip(self.frequencies, self.labels):
            base = lab.split(" (")[0]
            if out and out[-1][1] == base and abs(f - out[-1][0]) < 0.02 * f:
                continue
            out.append((float(f), base))
        return out


def build_mesh(geom: WheelsetGeometry, maxh: float = 0.05):
    """netgen/ngsolve mesh (second-order curved) of the wheelset; materials "axle" and "wheel"."""
    from netgen.occ import Cylinder, Dir, Glue, OCCGeometry, Pnt
    import ngsolve as ngs

    def cyl(y0, y1, r):
        return Cylinder(Pnt(0, y0, 0), Dir(0, 1, 0), r, y1 - y0)

    g = geom
    axle = cyl(-g.journal_end, g.journal_end, g.journal_diameter / 2)
    axle = axle + cyl(-g.body_half_length, g.body_half_length, g.body_diameter / 2)
    for s in (-1.0, 1.0):
        yc = s * g.wheel_centre
        axle = axle + cyl(yc - g.seat_half_width, yc + g.seat_half_width, g.seat_diameter / 2)
    axle.mat("axle")
    parts = [axle]
    if g.gear_radius > g.body_diameter / 2:
        gear = cyl(-g.gear_half_width, g.gear_half_width, g.gear_radius) - cyl(-1.0, 1.0, g.body_diameter / 2)
        gear.mat("wheel")  # rigid like the wheels: its own modes lie far above the range of interest
        parts.append(gear)
    for s in (-1.0, 1.0):
        yc, yr = s * g.wheel_centre, s * g.rim_centre
        wheel = (cyl(yc - g.hub_half_width, yc + g.hub_half_width, g.hub_radius)
                 + cyl(yc - g.web_half_width, yc + g.web_half_width, g.web_radius)
                 + (cyl(yr - g.rim_half_width, yr + g.rim_half_width, g.rim_outer_radius)
                    - cyl(yr - 2 * g.rim_half_width, yr + 2 * g.rim_half_width, g.rim_inner_radius)))
        wheel = wheel - cyl(yc - 2 * g.hub_half_width, yc + 2 * g.hub_half_width, g.seat_diameter / 2)
        wheel.mat("wheel")
        parts.append(wheel)
    mesh = ngs.Mesh(OCCGeometry(Glue(parts)).GenerateMesh(maxh=maxh))
    mesh.Curve(2)
    return mesh


def rigid_body_properties(fem):
    """Mass (kg) and inertia about the centre of mass along x, y, z (kg m^2) from the consistent mass matrix."""
    M = fem.GetMassMatrix()
    pos = fem.GetNodePositionsAsArray()
    n = pos.shape[0]
    fields = []
    for k in range(3):
        t = np.zeros((n, 3))
        t[:, k] = 1.0
        fields.append(t.ravel())
    mass = float(fields[0] @ (M @ fields[0]))
    # centre of mass from the translational fields (first moments)
    com = np.array([float(fields[k] @ (M @ np.repeat(pos[:, k], 3) * fields[k])) for k in range(3)]) / mass
    rel = pos - com
    inertia = []
    for k in range(3):
        axis = np.zeros(3)
        axis[k] = 1.0
        u = np.cross(axis, rel).ravel()
        inertia.append(float(u @ (M @ u)))
    return mass, tuple(inertia)


_ORDINAL = {1: "first", 2: "second", 3: "third", 4: "fourth", 5: "fifth"}


def classify_mode(pos, weights, shape, n_bins: int = 48):
    """Kind ("bending", "torsion", "axial"), symmetry ("symmetric"/"antisymmetric") and plane
    ("longitudinal", "vertical" or "") of a free-free wheelset mode shape (n, 3).

    The shape is averaged over slices along the axle: mean x and z displacement (bending), mean y
    displacement (axial) and rotation about y (torsion) of each slice; the largest of the slice energies
    gives the kind. Symmetry is that of the displacement field under the mirror y -> -y (x, z displacement
    and twist even, y displacement odd), as in the thesis' Table 3.1.
    """
    y = pos[:, 1]
    edges = np.linspace(-np.max(np.abs(y)) - 1e-9, np.max(np.abs(y)) + 1e-9, n_bins + 1)
    b = np.clip(np.digitize(y, edges) - 1, 0, n_bins - 1)
    mass = np.bincount(b, weights, n_bins)
    ok = mass > 0
    prof = {}
    for name, val in (("x", shape[:, 0]), ("z", shape[:, 2]), ("y", shape[:, 1])):
        prof[name] = np.where(ok, np.bincount(b, weights * val, n_bins) / np.where(ok, mass, 1), 0.0)
    polar = np.bincount(b, weights * (pos[:, 0] ** 2 + pos[:, 2] ** 2), n_bins)
    twist = np.bincount(b, weights * (pos[:, 2] * shape[:, 0] - pos[:, 0] * shape[:, 2]), n_bins)
    prof["t"] = np.where(polar > 0, twist / np.where(polar > 0, polar, 1), 0.0)
    energy = {"x": np.sum(mass * prof["x"] ** 2), "z": np.sum(mass * prof["z"] ** 2),
              "y": np.sum(mass * prof["y"] ** 2), "t": np.sum(polar * prof["t"] ** 2)}
    key = max(energy, key=energy.get)
    p = prof[key]
    mirrored = -p[::-1] if key == "y" else p[::-1]
    weight = polar if key == "t" else mass
    sym = np.sum(weight * (p + mirrored) ** 2) >= np.sum(weight * (p - mirrored) ** 2)
    kind = {"x": "bending", "z": "bending", "y": "axial", "t": "torsion"}[key]
    plane = {"x": "longitudinal", "z": "vertical"}.get(key, "")
    return kind, "symmetric" if sym else "antisymmetric", plane


def label_modes(frequencies, classes):
    """Labels such as "first symmetric bending (vertical)": the order counts the modes of the same kind,
    symmetry and plane in increasing frequency (the thesis' naming)."""
    seen = {}
    labels = []
    for f, (kind, sym, plane) in sorted(zip(frequencies, classes), key=lambda t: t[0]):
        n = seen.get((kind, sym, plane), 0) + 1
        seen[(kind, sym, plane)] = n
        labels.append(f"{_ORDINAL.get(n, f'{n}th')} {sym} {kind}" + (f" ({plane})" if plane else ""))
    return labels


def cylinder_mesh(length: float, diameter: float, maxh: float = 0.04):
    """Mesh of a plain cylinder along y, centred at the origin (material "axle"), for verification."""
    from netgen.occ import Cylinder, Dir, OCCGeometry, Pnt
    import ngsolve as ngs

    body = Cylinder(Pnt(0, -length / 2, 0), Dir(0, 1, 0), diameter / 2, length)
    body.mat("axle")
    mesh = ngs.Mesh(OCCGeometry(body).GenerateMesh(maxh=maxh))
    mesh.Curve(2)
    return mesh


def canonical_modes(frequencies, modes, positions, weights, tolerance: float = 1e-3) -> np.ndarray:
    """The mode basis in a reproducible form: the sparse eigensolver starts from a random vector, so each
    build returns degenerate pairs (the axisymmetric bending modes) in an arbitrary rotation and every mode
    with an arbitrary sign. Then the same modal coordinates of a restart state mean another deformation (a
    continuation run jumped by 70 kN). Within each group of frequencies closer than ``tolerance`` (relative)
    the basis is rotated to the principal axes of its longitudinal (x) mass-weighted content (the rotation is
    orthogonal, so mass-orthonormality stays); each mode's sign makes a fixed, asymmetric weighting of its
    displacements positive."""
    modes = np.array(modes, dtype=float, copy=True)
    f = np.asarray(frequencies, dtype=float)
    n = f.size
    k = 0
    while k < n:
        end = k + 1
        while end < n and abs(f[end] - f[k]) <= tolerance * f[k]:
            end += 1
        if end - k > 1:
            block = modes[:, k:end]
            ux = block.reshape(-1, 3, end - k)[:, 0, :]
            content = (ux * weights[:, None]).T @ ux
            _, axes = np.linalg.eigh(content)
            modes[:, k:end] = block @ axes[:, ::-1]        # largest x content first
        k = end
    x, y, z = positions[:, 0], positions[:, 1], positions[:, 2]
    probe = np.stack([1.0 + x + 2.3 * y + 3.1 * z, 0.7 + 2.9 * x + 1.3 * y + 0.4 * z,
                      0.3 + 1.7 * x + 3.7 * y + 2.1 * z], axis=1) * weights[:, None]
    for j in range(n):
        if np.sum(modes[:, j].reshape(-1, 3) * probe) < 0:
            modes[:, j] = -modes[:, j]
    return modes


def add_ring_masses(fem, rings) -> None:
    """Lump point masses on node rings of the FE mesh: ``rings`` = [(centre y (m), radius (m), mass (kg))], each
    mass shared equally by the ring's nodes in x, y and z (added to the consistent mass matrix)."""
    from scipy.sparse import diags

    extra = np.zeros(fem.massMatrix.shape[0])
    for centre_y, radius, mass in rings:
        nodes = np.asarray(fem.GetNodesOnCircle([0.0, centre_y, 0.0], [0.0, 1.0, 0.0], radius, tolerance=1e-4))
        if nodes.size < 3:
            raise InputError(f"no node ring of radius {radius} m at y = {centre_y} m for a lumped mass")
        for k in range(3):
            extra[3 * nodes + k] += mass / nodes.size
    fem.massMatrix = (fem.massMatrix + diags(extra, format="csr")).tocsr()


def axle_box_rings(geom: WheelsetGeometry) -> list:
    """The axle boxes as lumped ring masses [(centre y (m), radius (m), mass (kg))] on the journals' end rings,
    where the primary springs act (none for a mass of 0)."""
    if geom.axle_box_mass <= 0:
        return []
    return [(s * geom.journal_end, geom.journal_diameter / 2, geom.axle_box_mass) for s in (1.0, -1.0)]


def free_modes(mesh, materials: dict, n_modes: int, lumped=()) -> WheelsetModes:
    """Mass, inertia and labelled free-free flexible modes of an ngsolve mesh (second-order elements), with
    point masses ``lumped`` on node rings (:func:`add_ring_masses`)."""
    from exudyn.FEM import FEMinterface

    if not (1 <= n_modes <= 100):
        raise InputError(f"number of modes must be between 1 and 100, got {n_modes}")
    fem = FEMinterface()
    fem.ImportMeshFromNGsolve(mesh, materials=materials, meshOrder=2)
    if lumped:
        add_ring_masses(fem, lumped)
    mass, inertia = rigid_body_properties(fem)
    # the free-free modes by shift-invert Lanczos (scipy's ARPACK). Exudyn's ComputeEigenmodes shifts to
    # sigma = 0, where K is singular (the six rigid-body modes), and starts from ARPACK's own random vector: its
    # modes scattered by 1e-6 of their size from build to build. Here the shift lies just below every eigenvalue
    # (K - sigma M is positive definite) and the start vector is seeded, so a build repeats
    from scipy.sparse.linalg import eigsh

    stiffness, mass_matrix = fem.GetStiffnessMatrix(sparse=True), fem.GetMassMatrix(sparse=True)
    start = np.random.default_rng(0).standard_normal(stiffness.shape[0])
    values, vectors = eigsh(stiffness, k=n_modes + 6, M=mass_matrix, sigma=-(2 * np.pi) ** 2, which="LM",
                            v0=start, mode="normal")
    order = np.argsort(values)
    fem.modeBasis = {"matrix": vectors[:, order[6:]], "type": "NormalModes"}
    fem.eigenValues = np.abs(values[order[6:]])
    # the Rayleigh quotient of each mode, omega^2 = phi K phi / phi M phi (an error quadratic in the mode's)
    phi = np.asarray(fem.modeBasis["matrix"])
    omega2 = np.einsum("ij,ij->j", phi, stiffness @ phi) / np.einsum("ij,ij->j", phi, mass_matrix @ phi)
    freqs = np.sqrt(np.abs(omega2)) / (2 * np.pi)
    if freqs.size == 0 or freqs[0] < 1.0:
        raise InputError("the wheelset mesh has loose parts (a flexible mode below 1 Hz): check the dimensions")
    pos = fem.GetNodePositionsAsArray()
    weights = np.asarray(fem.GetMassMatrix().diagonal()).reshape(-1, 3)[:, 0]
    modes = canonical_modes(freqs, np.asarray(fem.modeBasis["matrix"]), pos, weights)
    fem.modeBasis["matrix"] = modes
    classes = [classify_mode(pos, weights, modes[:, k].reshape(-1, 3)) for k in range(freqs.size)]
    labels = label_modes(freqs, classes)
    return WheelsetModes(mass, inertia, freqs, labels, pos.shape[0], fem)


def wheelset_modes(geom: WheelsetGeometry | None = None, n_modes: int = 12, maxh: float = 0.05,
                   material: dict | None = None) -> WheelsetModes:
    """Build the FE wheelset, compute mass, inertia and the ``n_modes`` lowest free-free flexible modes."""
    geom = geom or WheelsetGeometry()
    steel = dict(STEEL, **(material or {}))
    wheel = dict(steel, youngsModulus=steel["youngsModulus"] * geom.wheel_stiffness_factor)
    return free_modes(build_mesh(geom, maxh), {"axle": steel, "wheel": wheel}, n_modes, axle_box_rings(geom))
