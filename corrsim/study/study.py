"""One study, every stage: the :class:`Study` built once from a :class:`corrsim.study.config.Config`.

The study holds everything the stages need, resolved from the configuration alone: the curve
(:class:`corrsim.study.track.TrackLayout`), the rail profile of each side and the inclination applied to it, the wheel
profile of each wheelset, the wheel-rail geometry (:class:`contact.geometry.TrackSetup` per wheelset) and its
contact tables, the material, the moving-track parameters, the vehicle module with its parameters and flexible
wheelsets, and the re-evaluation settings. ``simulate``, ``modes coupled``, ``iterate``, ``report`` and ``sweep``
take it, so the re-evaluation sees exactly the rail, wheel, inclination and material that the dynamics saw.

Input files (profiles, a track-model file, a model file, a roughness file) are named in the configuration;
:meth:`Study.input_hashes` gives their SHA-256 for the run manifest. A vehicle model file is Python code that
runs: only name files you trust. A study read back from a run directory (``build_study(config, recorded)``,
:meth:`corrsim.record.rundir.RunDirectory.study`) takes its wheelsets from the manifest and loads no model at all.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from contact.errors import InputError
from contact.geometry import ContactGeometry, TrackSetup, check_profile_orientation
from contact.profile_files import read_profile
from contact.profiles import Profile, rail_50e3, rail_60e1, wheel_s1002

from corrsim.study.schema import Config
from corrsim.study.values import BUILTIN_RAILS, BUILTIN_WHEELS, is_builtin_profile
from corrsim.study.config import track_parameters as track_parameters_of, with_rail_section
from corrsim.errors import ConfigError
from corrsim.study.track import TrackLayout
from corrsim.study.vehicle import describe_vehicle, load_vehicle_module, merge_vehicle_parameters, recorded_wheelsets, RecordedVehicle

LEFT, RIGHT = 0, 1
SIDES = ("left", "right")

# lateral shifts (m) of the dynamics' contact tables: +/- 15 mm every 0.1 mm (resolves the flange jump)
TABLE_SHIFTS = np.round(np.arange(-150, 151) * 1e-4, 10)


def load_profile(spec: str, kind: str, mirror: bool = False, smoothing: float = 0.0, key: str = "") -> Profile:
    """A built-in profile by name (50E3, 60E1 rails; S1002 wheel; case-insensitive) or a profile file."""
    where = f"profiles.{key}: " if key else ""
    name = spec.upper()
    if name in BUILTIN_RAILS + BUILTIN_WHEELS:
        if mirror:
            raise ConfigError(f"{where}mirroring applies to profile files, not to the built-in {spec}")
        builtin = {"50E3": rail_50e3, "60E1": rail_60e1, "S1002": wheel_s1002}[name]
        profile = builtin()
        if profile.kind != kind:
            raise ConfigError(f"{where}{spec} is a {profile.kind} profile, expected a {kind} profile")
        return profile
    path = Path(spec)
    if not path.is_file():
        raise ConfigError(f"{where}{spec!r} is neither a built-in profile ({', '.join(BUILTIN_RAILS if kind == 'rail' else BUILTIN_WHEELS)}) "
                          "nor a profile file")
    try:
        return read_profile(path, kind=kind, mirror=mirror, smoothing=smoothing)
    except InputError as exc:
        raise ConfigError(f"{where}{exc}") from None


@dataclass(frozen=True)
class ProfileData:
    """A profile as plain arrays (for worker processes): rebuilt with :meth:`profile`."""

    lateral: np.ndarray
    height: np.ndarray
    kind: str
    name: str
    smoothing: float = 0.0

    @classmethod
    def of(cls, profile: Profile) -> "ProfileData":
        return cls(profile.points_lateral.copy(), profile.points_height.copy(), profile.kind, profile.name,
                   profile.smoothing)

    def profile(self) -> Profile:
        return Profile(self.lateral, self.height, self.kind, self.name, self.smoothing)


# --------------------------------------------------------------------------------------- the study
@dataclass(frozen=True)
class Study:
    """Everything a stage needs, built once from a configuration by :func:`build_study` (plain data apart from
    the vehicle module). Units SI."""

    config: Config
    layout: TrackLayout
    rails: tuple                     # (left, right) rail profiles, upright, each in its own side's terms
    inclinations: tuple              # (left, right) inclination slope applied to each rail (0 if canted)
    wheels: tuple                    # one wheel profile per wheelset of the vehicle
    material: tuple                  # (shear modulus Pa, Poisson's ratio)
    track_parameters: object         # models.track_model.TrackParameters, or None for rigid rails
    vehicle_module: object
    vehicle_parameters: dict
    flexible_wheelsets: tuple        # per wheelset: FFRF body (True) or rigid
    wheelset_offsets: tuple          # m, from the vehicle centre, + forward
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    @property
    def traffic(self) -> tuple:
        """The traffic mix: ((TrafficClass, its Study), ...); empty for a study of one vehicle."""
        return self._cache.get("traffic", ())

    # ------------------------------------------------------------------ sides
    @property
    def low_side(self) -> int:
        """Index of the low (inner) rail: the left one on a left-hand curve."""
        return LEFT if self.layout.left else RIGHT

    @property
    def studied_side(self) -> int:
        """Index of the rail whose contacts are re-evaluated and worn (``contact.rail``)."""
        return self.low_side if self.config.contact.rail == "low" else 1 - self.low_side

    def inclined_rail(self, side: int) -> Profile:
        """The rail of ``side`` inclined towards the track centre by its inclination (as in the dynamics)."""
        key = ("inclined", side)
        if key not in self._cache:
            self._cache[key] = self.rails[side].transformed(angle=math.atan(self.inclinations[side]))
        return self._cache[key]

    # ------------------------------------------------------------------ wheel-rail geometry
    def setup(self, wheelset: int = 1) -> TrackSetup:
        """The wheel-rail geometry of wheelset ``wheelset`` (from 1): its wheel on both rails."""
        t, p = self.config.track, self.config.profiles
        return TrackSetup(wheel=self.wheels[wheelset - 1], rail=self.rails[LEFT], rail_right=self.rails[RIGHT],
                          gauge=t.gauge, inclination=self.inclinations[LEFT],
                          inclination_right=self.inclinations[RIGHT], flange_back=t.flange_back,
                          nominal_radius=p.nominal_radius, taping_line_offset=p.taping_line_offset,
                          gauge_depth=t.gauge_depth)

    def setups(self) -> list:
        """One :class:`contact.geometry.TrackSetup` per wheelset (wheelsets with the same wheel share one)."""
        if "setups" not in self._cache:
            by_wheel = {}
            for w, wheel in enumerate(self.wheels):
                by_wheel.setdefault(id(wheel), self.setup(w + 1))
            self._cache["setups"] = [by_wheel[id(wheel)] for wheel in self.wheels]
        return self._cache["setups"]

    def contact_tables(self) -> list:
        """One :class:`contact.geometry.ContactTable` per wheelset over :data:`TABLE_SHIFTS` (wheelsets with the
        same wheel profile share one); built on first use."""
        if "tables" not in self._cache:
            by_wheel = {}
            tables = []
            for w in range(len(self.wheels)):
                key = id(self.wheels[w])
                if key not in by_wheel:
                    setup = self.setup(w + 1)
                    try:
                        check_profile_orientation(setup)
                        by_wheel[key] = ContactGeometry(setup).table(TABLE_SHIFTS)
                    except InputError as exc:
                        raise ConfigError(f"wheel-rail geometry of wheelset {w + 1} ({self.wheels[w].name} on "
                                          f"{self.rails[0].name}/{self.rails[1].name}): {exc}") from None
                tables.append(by_wheel[key])
            self._cache["tables"] = tables
        return self._cache["tables"]

    # ------------------------------------------------------------------ dynamics
    def build_system(self, speed: float, s0: float, modal_wheels: bool = True):
        """The Exudyn system of this study (:func:`models.runner.build_system`): the vehicle at ``s0`` (m,
        vehicle centre) at ``speed`` (m/s), with the study's friction and flexible wheelsets (one source: the
        study config); ``modal_wheels`` as :class:`models.wheel_rail.WheelRailElement`."""
        from models.runner import build_system

        return build_system(self.vehicle_module, self.layout, speed, s0, self.config.study.friction,
                            parameters=self.vehicle_parameters, track_parameters=self.track_parameters,
                            setups=self.setups(), material=self.material,
                            flexible_wheelsets=self.flexible_wheelsets, modal_wheels=modal_wheels)

    @property
    def rail_profile_slopes(self):
        """(2, nu) profile slope dz/du of each inclined rail at the rail mesh's u nodes (the lateral
        irregularity enters the surface height as -slope * shift)."""
        from contact.reevaluate import inclined_lateral

        m = self.config.mesh
        u = m.u_min + m.du * np.arange(m.nu)
        return np.stack([self.inclined_rail(side).height_slope(
            inclined_lateral(self.inclined_rail(side), u, math.atan(self.inclinations[side])))[1]
            for side in (LEFT, RIGHT)])

    # ------------------------------------------------------------------ re-evaluation
    def reevaluation_settings(self, side: int):
        """Kalker re-evaluation settings of the contacts on rail ``side``: grid from ``[contact]``, material,
        friction, nominal radius and the rail's inclination from the study."""
        from contact.reevaluate import ReevaluationSettings

        k = self.config.contact
        return ReevaluationSettings(element_size=k.element_size, half_length=k.half_length,
                                    half_width=k.half_width, shear_modulus=self.material[0],
                                    poisson_ratio=self.material[1], friction=self.config.study.friction,
                                    nominal_radius=self.config.profiles.nominal_radius,
                                    inclination=self.inclinations[side], tolerance=k.tolerance,
                                    spin_offset=k.spin_offset)

    # ------------------------------------------------------------------ provenance
    def state_fingerprint(self) -> dict:
        """What a saved vehicle state belongs to (checked by ``--from-state``): the vehicle model (module name,
        and the SHA-256 of its source file) and a hash of its resolved parameters and flexible wheelsets."""
        import json

        module = self.vehicle_module
        source = getattr(module, "__file__", None)
        model = getattr(module, "__name__", "?")
        if source:
            model += " sha256:" + sha256_file(source, "vehicle model file")[:16]
        flexible = [bool(f and self.config.study.flexible) for f in self.flexible_wheelsets]
        text = json.dumps({"parameters": self.vehicle_parameters, "flexible": flexible}, sort_keys=True, default=repr)
        return {"vehicle_model": model, "vehicle_parameters": hashlib.sha256(text.encode()).hexdigest()[:16]}

    def input_files(self) -> dict:
        """Input files named by the configuration: {config key: absolute path}."""
        c = self.config
        out = {}
        for key in ("rail_left", "rail_right", "wheel"):
            value = getattr(c.profiles, key)
            if not is_builtin_profile(value):
                out[f"profiles.{key}"] = value
        for k, value in enumerate(c.profiles.wheels):
            if not is_builtin_profile(value):
                out[f"profiles.wheels[{k}]"] = value
        if c.study.model.endswith(".py") or os.path.sep in c.study.model:
            out["study.model"] = c.study.model
        elif getattr(self.vehicle_module, "__file__", None):
            out["study.model"] = self.vehicle_module.__file__
        if c.roughness.kind == "file" and c.roughness.file:
            out["roughness.file"] = c.roughness.file
        if c.track_model.file:
            out["track_model.file"] = c.track_model.file
        return out

    def input_hashes(self) -> dict:
        """SHA-256 of every input file: {config key: {"path": ..., "sha256": ...}}."""
        return {k: {"path": str(p), "sha256": sha256_file(p, k.replace(".file", "") + " file")}
                for k, p in self.input_files().items()}

    def describe(self) -> dict:
        """What the study resolved beyond its config: profiles, inclinations, wheelsets (for manifests)."""
        return {"rails": [r.name for r in self.rails], "rail_inclinations": list(self.inclinations),
                "rails_canted": [bool(r.canted) for r in self.rails], "wheels": [w.name for w in self.wheels],
                "flexible_wheelsets": [w + 1 for w, f in enumerate(self.flexible_wheelsets) if f],
                "wheelset_offsets": list(self.wheelset_offsets), "curve": "left" if self.layout.left else "right",
                "moving_track": self.track_parameters is not None,
                **({"traffic": {cls.name: s.describe() for cls, s in self.traffic}} if self.traffic else {})}


def sha256_file(path, what: str = "input file") -> str:
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise ConfigError(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    return digest.hexdigest()


def build_study(config: Config, recorded: dict | None = None, where: str = "") -> Study:
    """Resolve a configuration into a :class:`Study`: read the profiles, load the vehicle model and check its
    parameters, build the layout and the track parameters. Every input error is a :class:`ConfigError`
    raised before any work is done (contact tables are built on first use).

    ``recorded`` (a run manifest's ``study`` entry, read from the run directory ``where``) takes the wheelsets
    from it instead: the vehicle model is not loaded (:class:`RecordedVehicle`), so reading a run directory never
    runs code."""
    t, p = config.track, config.profiles
    try:
        layout = TrackLayout(tangent_length=t.tangent_length, transition_length=t.transition_length,
                             radius=t.radius, cant=t.cant, rail_distance=t.rail_distance,
                             left=t.direction == "left")
    except InputError as exc:
        raise ConfigError(f"track: {exc}") from None
    rails = (load_profile(p.rail_left, "rail", p.mirror_rail_left, p.smoothing, "rail_left"),
             load_profile(p.rail_right, "rail", p.mirror_rail_right, p.smoothing, "rail_right"))
    if p.rail_right == p.rail_left and p.mirror_rail_right == p.mirror_rail_left:
        rails = (rails[0], rails[0])            # one profile object: the contact geometry shares its placement
    inclinations = tuple(0.0 if r.canted else t.inclination for r in rails)
    if recorded is None:
        module = load_vehicle_module(config.study.model)
        parameters = merge_vehicle_parameters(module, config.vehicle.overrides, config.study.model)
        builder = describe_vehicle(module, parameters, config.study.model, p.nominal_radius)
        wheelsets = tuple((x, bool(f)) for _, x, f in builder.wheelsets)
    else:
        module, parameters = RecordedVehicle(config.study.model), dict(config.vehicle.overrides)
        offsets, flags = recorded_wheelsets(recorded, where)
        wheelsets = tuple(zip(offsets, flags))
    n = len(wheelsets)
    if p.wheels and len(p.wheels) != n:
        raise ConfigError(f"profiles.wheels lists {len(p.wheels)} wheels; the vehicle has {n} wheelsets")
    wheel_specs = list(p.wheels) if p.wheels else [p.wheel] * n
    loaded = {}
    wheels = []
    for w, spec in enumerate(wheel_specs):
        if spec not in loaded:
            loaded[spec] = load_profile(spec, "wheel", p.mirror_wheel, p.smoothing,
                                        f"wheels[{w}]" if p.wheels else "wheel")
        wheels.append(loaded[spec])
    if recorded is not None:
        flexible = tuple(f for _, f in wheelsets)
    elif config.vehicle.flexible_wheelsets:
        bad = [w for w in config.vehicle.flexible_wheelsets if w > n]
        if bad:
            raise ConfigError(f"vehicle.flexible_wheelsets: wheelset {bad[0]} does not exist (the vehicle has {n})")
        flexible = tuple(w + 1 in config.vehicle.flexible_wheelsets for w in range(n))
    else:
        flexible = tuple(f for _, f in wheelsets)
    if not config.study.flexible:
        flexible = tuple(False for _ in flexible)
    if any(flexible):
        from models.wheelset_fe import WheelsetGeometry

        rim = WheelsetGeometry().rim_outer_radius
        if abs(p.nominal_radius - rim) > 0.01:
            raise ConfigError(f"profiles.nominal_radius {p.nominal_radius} m: the flexible (FE) wheelset's wheels have "
                              f"a {rim} m rim; give a radius within 10 mm of it or make the wheelsets rigid")
    bad = [w for w in config.contact.wheelsets if w > n]
    if bad:
        raise ConfigError(f"contact.wheelsets {list(config.contact.wheelsets)}: the model has {n} wheelsets")
    # the moving track's rail section from the rails now read (after their own errors): the study keeps the
    # resolved values, which a run directory's config.toml saves
    config = with_rail_section(config)
    track_parameters = track_parameters_of(config)
    material = (config.material.shear_modulus, config.material.poisson_ratio)
    study = Study(config, layout, rails, inclinations, tuple(wheels), material, track_parameters, module,
                  parameters, flexible, tuple(float(x) for x, _ in wheelsets))
    m = config.mesh
    u_max = m.u_min + m.du * (m.nu - 1)
    for name, rail in zip(("rail_left", "rail_right"), rails):
        if m.u_min < rail.lateral_min - 1e-9 or u_max > rail.lateral_max + 1e-9:
            raise ConfigError(f"the rail mesh across the head ({m.u_min * 1e3:.1f} to {u_max * 1e3:.1f} mm: [mesh] "
                              f"u_min, du, nu) reaches beyond profiles.{name} {rail.name} ({rail.lateral_min * 1e3:.1f} "
                              f"to {rail.lateral_max * 1e3:.1f} mm); narrow the mesh")
    # the geometry must be possible (rail reaches the gauge depth, the wheelset fits the gauge, its flanges
    # stop it within the contact tables' shifts): check it now, before any work
    edge = float(TABLE_SHIFTS[-1]) - 1e-3
    first_of = {}
    for w, wheel in enumerate(wheels):
        first_of.setdefault(id(wheel), w)
    for w in first_of.values():
        setup = study.setup(w + 1)
        where = (f"wheel-rail geometry of wheelset {w + 1} ({wheels[w].name} on {rails[0].name}/{rails[1].name}, "
                 f"gauge {t.gauge} m, flange back {t.flange_back} m)")
        try:
            check_profile_orientation(setup)
            geometry = ContactGeometry(setup)
            geometry.solve(0.0)
            flanges = [max(p.contact_angle for p in geometry.solve(sign * edge).candidates[side])
                       for sign, side in ((1.0, "right"), (-1.0, "left"))]
        except InputError as exc:
            raise ConfigError(f"{where}: {exc}") from None
        if min(flanges) < 0.5:
            raise ConfigError(f"{where}: no flange contact within a lateral shift of +/- {edge * 1e3:.0f} mm: the "
                              "gauge does not fit the wheels (too wide: the wheelset is too loose; or so tight that "
                              "the wheel rides on its flange)")
    classes = []
    for cls in config.traffic:        # each class is a study of its own, checked now, before any work
        from corrsim.study.config import class_config

        try:
            if recorded is None:
                classes.append((cls, build_study(class_config(config, cls))))
            else:
                recorded_classes = recorded.get("traffic")
                of_class = recorded_classes.get(cls.name) if isinstance(recorded_classes, dict) else None
                if of_class is None and cls.model is None:      # the study's own vehicle
                    of_class = recorded
                classes.append((cls, build_study(class_config(config, cls), of_class, where)))
        except ConfigError as exc:
            raise ConfigError(f"traffic class {cls.name!r}: {exc}") from None
    study._cache["traffic"] = tuple(classes)
    return study


def study_from(config_file=None, overrides: dict | None = None) -> Study:
    """The study of a TOML file (or the defaults) with command-line ``overrides`` ({section: {key: value}},
    None values ignored): :func:`corrsim.study.config.load_config` then :func:`build_study`."""
    from corrsim.study.config import load_config

    return build_study(load_config(config_file, overrides))
