"""Vehicle assembly on the track: the builder interface a vehicle model uses, and the system it yields.

A vehicle model is a Python module (file path, dotted name, or ``corrsim.models`` entry point) with

    PARAMETERS: dict            documented parameters (SI units), overridable by the study config
    def build(builder, parameters) -> None

``build`` describes the vehicle in its own frame (x forward, y left, z up; origin on the track centre line at
top-of-rail height, under the vehicle centre) with three calls on the :class:`VehicleBuilder`:

    builder.body(name, mass, inertia=(Ixx, Iyy, Izz), position=(x, y, z))
    builder.wheelset(name, x, flexible=False)          # axle centre at (x, 0, r0)
    builder.spring(name, body_a, point_a, body_b, point_b, stiffness=(kx, ky, kz, krx, kry, krz),
                   damping=(cx, cy, cz, crx, cry, crz), preload=(fx, fy, fz, mx, my, mz))
                                                  # points in the vehicle frame; the spring acts in body_a's
                                                  # frame; preload = static force on body_b at the reference
                                                  # position (so the vehicle starts in equilibrium)

``builder.wheel_radius`` (m) is the study's nominal wheel radius: the axle centre's height above the rails, for
placing axle-box springs. ``builder.held_body`` names the body whose motion along the track is held at the study
speed (:mod:`models.speed_hold`, the car body of a constant-speed run; default the heaviest body). Wheelset
bodies are named by their wheelset name; a spring attaches to a wheelset's axle box with ``point = ("axlebox",
side)`` (side "left" or "right"). The framework owns the track, the moving track, the
wheel-rail contact and the output: a new vehicle needs no contact code.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from contact.errors import InputError

GRAVITY = 9.81


@dataclass
class _Body:
    name: str
    mass: float
    inertia: tuple
    position: tuple


@dataclass
class _Spring:
    name: str
    body_a: str
    point_a: object
    body_b: str
    point_b: object
    stiffness: tuple
    damping: tuple
    preload: tuple = (0.0,) * 6


@dataclass
class VehicleBuilder:
    """Collects the description of a vehicle; :func:`assemble_vehicle` turns it into Exudyn items."""

    bodies: list = field(default_factory=list)
    wheelsets: list = field(default_factory=list)   # (name, x, flexible)
    springs: list = field(default_factory=list)
    wheel_radius: float = 0.4125    # m, the wheels' nominal rolling radius (the study's): axle height over the rails
    held_body: str | None = None    # held at the study speed along the track (default: the heaviest body)

    def _check_name(self, name):
        names = [b.name for b in self.bodies] + [w[0] for w in self.wheelsets]
        if not isinstance(name, str) or not name or name in names:
            raise InputError(f"vehicle part name {name!r} is empty or used twice")

    def body(self, name, mass, inertia, position):
        self._check_name(name)
        if not (mass > 0 and len(inertia) == 3 and all(v > 0 for v in inertia)):
            raise InputError(f"body {name!r}: mass and inertia must be positive")
        self.bodies.append(_Body(name, float(mass), tuple(map(float, inertia)), tuple(map(float, position))))

    def wheelset(self, name, x, flexible=False):
        self._check_name(name)
        self.wheelsets.append((name, float(x), bool(flexible)))

    def spring(self, name, body_a, point_a, body_b, point_b, stiffness, damping, preload=(0.0,) * 6):
        if len(stiffness) != 6 or len(damping) != 6 or min(stiffness) < 0 or min(damping) < 0:
            raise InputError(f"spring {name!r}: give six non-negative stiffness and damping values")
        if len(preload) != 6 or any(f != 0 and k == 0 for f, k in zip(preload, stiffness)):
            raise InputError(f"spring {name!r}: a preload needs a stiffness in the same direction")
        self.springs.append(_Spring(name, body_a, point_a, body_b, point_b, tuple(map(float, stiffness)),
                                    tuple(map(float, damping)), tuple(map(float, preload))))

    @property
    def total_mass(self) -> float:
        return sum(b.mass for b in self.bodies)

    def held(self):
        """The body held at the study speed: ``held_body``, else the heaviest (None for a vehicle of wheelsets
        alone)."""
        if self.held_body is not None:
            for b in self.bodies:
                if b.name == self.held_body:
                    return b
            raise InputError(f"held_body {self.held_body!r} is not a body of the vehicle")
        return max(self.bodies, key=lambda b: b.mass, default=None)


@dataclass
class VehicleSystem:
    """Exudyn indices of an assembled vehicle."""

    bodies: dict        # name -> (body, node, marker at its reference point)
    wheelsets: list     # WheelsetHandles in the order described
    springs: dict       # name -> connector object
    mass: float         # total mass including wheelsets (kg)


def assemble_vehicle(mbs, builder: VehicleBuilder, placement, speed: float, wheelset_mass: float,
                     wheelset_inertia, rigid_wheelset, flexible_wheelset, turning=None,
                     compiled_springs: bool = True) -> VehicleSystem:
    """Create the vehicle's Exudyn items.

    ``placement(x_vehicle) -> (origin (3,), rotation (3, 3))`` gives the track frame (forward, left, up) at a
    point x along the vehicle; ``rigid_wheelset(mbs, x, name)`` and ``flexible_wheelset(mbs, x, name)`` create
    the wheelset ``name`` at x and return :class:`models.wheelset.WheelsetHandles`;
    ``turning(x) -> (3,)`` the angular velocity of a body following the track at x (curves).
    ``compiled_springs``: translational springs to a flexible wheelset's axle box in one compiled force function
    (:mod:`models.springs`; the same law as Exudyn's connector), else every spring as Exudyn's
    ``ObjectConnectorRigidBodySpringDamper``. ``VehicleSystem.springs`` maps each spring's name to its Exudyn
    object (for compiled ones, the shared force object).
    """
    from .springs import CompiledSprings, compilable

    import exudyn as exu
    import exudyn.itemInterface as eii
    from exudyn.utilities import RigidBodyInertia

    out = {}
    for b in builder.bodies:
        origin, rot = placement(b.position[0])
        pos = origin + rot @ np.array([0.0, b.position[1], b.position[2]])
        res = mbs.CreateRigidBody(inertia=RigidBodyInertia(mass=b.mass, inertiaTensor=np.diag(b.inertia)),
                                  referencePosition=list(pos), referenceRotationMatrix=rot,
                                  nodeType=exu.NodeType.RotationRotationVector,
                                  initialVelocity=list(speed * rot[:, 0]),
                                  initialAngularVelocity=list(turning(b.position[0]) if turning else np.zeros(3)),
                                  gravity=[0.0, 0.0, -GRAVITY],
                                  returnDict=True)
        marker = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=res["bodyNumber"], localPosition=[0.0, 0.0, 0.0]))
        out[b.name] = (res["bodyNumber"], res["nodeNumber"], marker, np.array(b.position))
    handles = []
    index = {}
    for name, x, flexible in builder.wheelsets:
        make = flexible_wheelset if flexible else rigid_wheelset
        ws = make(mbs, x, name)
        handles.append(ws)
        index[name] = ws
    springs = {}
    compiled = CompiledSprings(mbs)
    for sp in builder.springs:
        markers = []
        for body, point in ((sp.body_a, sp.point_a), (sp.body_b, sp.point_b)):
            if body in index:
                if not (isinstance(point, tuple) and point[0] == "axlebox" and point[1] in ("left", "right")):
                    raise InputError(f"spring {sp.name!r}: attach to a wheelset with ('axlebox', 'left'|'right')")
                markers.append(index[body].axlebox_markers[0 if point[1] == "left" else 1])
            elif body in out:
                b_num, _, _, ref = out[body]
                local = np.asarray(point, dtype=float) - ref
                markers.append(mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=b_num, localPosition=list(local))))
            else:
                raise InputError(f"spring {sp.name!r}: unknown body {body!r}")
        offset = [f / k if k > 0 else 0.0 for f, k in zip(sp.preload, sp.stiffness)]
        if compiled_springs and compilable(mbs, markers[0], markers[1], sp.stiffness, sp.damping, offset):
            compiled.add(markers[0], markers[1], sp.stiffness, sp.damping, offset)
            springs[sp.name] = None
            continue
        springs[sp.name] = mbs.AddObject(eii.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=markers, stiffness=np.diag(sp.stiffness), damping=np.diag(sp.damping), offset=offset))
    shared = compiled.finish()
    springs = {name: shared if obj is None else obj for name, obj in springs.items()}
    mass = builder.total_mass + wheelset_mass * len(handles)
    return VehicleSystem(out, handles, springs, mass)
