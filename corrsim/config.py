"""Study configuration: frozen dataclasses with the thesis' reference case as defaults.

A TOML file overrides the defaults (sections as below), command-line flags override the file, and the resolved
configuration is saved with every run (``config.toml``): that file alone describes (and reproduces) the run::

    [study]       passes, passes_per_iteration, friction, speed (km/h), model, seed, flexible
    [section]     start, length (m), run_in_start (m, vehicle centre), margin (m), run_in ("steady" | "full" | ""
                  for steady where it can be), relax_length (m), relax_rate (1/s), settle_length (m)
    [track]       direction ("left" | "right"), tangent_length, transition_length, radius, cant, rail_distance,
                  gauge, flange_back, gauge_depth (m), inclination (slope, 1:40 -> 0.025)
    [profiles]    rail_left, rail_right, wheel: a built-in name (50E3, 60E1, S1002) or a profile file (.prr,
                  .prw, .ban, .csv); wheels = [...] one per wheelset (overrides wheel); nominal_radius,
                  taping_line_offset (m); mirror_rail_left, mirror_rail_right, mirror_wheel (flip a file's
                  lateral axis); smoothing (m^3, of the splines through profile files: measured profiles)
    [material]    shear_modulus (Pa), poisson_ratio
    [track_model] moving (false: rigid rails), file (a parameter file of ``corrsim track calibrate``), or any
                  parameter of :class:`models.track_model.TrackParameters`
    [vehicle]     flexible_wheelsets = [...] (which wheelsets are FFRF bodies; default: the model's choice),
                  any other key: an override of the vehicle model's PARAMETERS
    [roughness]   kind = "iso3095" | "harmonic" | "file" | "none", wavelengths, amplitudes (m), file, shortest,
                  longest, lateral_amplitude (m), both_rails
    [contact]     element_size, half_length, half_width (m), tolerance, spin_offset (-, the spin term's lateral
                  offset as a fraction of the rolling step: CONTACT's FACPHI), wheelsets (list),
                  rail ("low" | "high"), workers
    [wear]        coefficient (-), hardness (Pa)
    [mesh]        dx, du (m), u_min (m), nu, ramp_length, transition_length (m)

Paths in a config file (profiles, model, roughness and track-model files) are taken relative to the file and
saved absolute, so a resumed run or a sweep worker elsewhere finds them.
"""

from __future__ import annotations

import math
import tomllib
import unicodedata
from dataclasses import asdict, dataclass, field, fields, make_dataclass, replace
from pathlib import Path

from contact.errors import InputError
from contact.geometry import TrackSetup
from contact.hertz import STEEL_POISSON_RATIO, STEEL_SHEAR_MODULUS
from contact.kalker import SPIN_OFFSET
from contact.profiles import MAX_SMOOTHING
from models.rail_section import BUILTIN_SECTIONS
from models.track_model import RAIL_SECTION_FIELDS, TrackParameters, parameter_problem, section_parameters

from . import defaults
from .errors import ConfigError
from .track import TrackLayout


def _number_text(value) -> str:
    """A number as an error line shows it: short (``%g``) where that is exact, else its repr."""
    if isinstance(value, int) and not isinstance(value, bool):
        return str(value)
    text = f"{value:g}"
    return text if float(text) == value else repr(value)


def _bound_text(value: float) -> str:
    return str(int(value)) if float(value).is_integer() and abs(value) < 1e7 else f"{value:g}"


@dataclass(frozen=True)
class Range:
    """The physical range of a value (SI units): ``low`` <= value <= ``high`` (None: no bound on that side, the
    value's own check holds it), ``unit`` (per item for a list of mixed quantities) and ``basis``, the physics
    that bounds it, in words. A list's items are checked one by one.

    A range bounds what a study can mean physically, well outside any real value, so that a mistyped exponent
    (1e308 for 1e8) or a sign is refused when the study is built rather than computed into nonsense or a
    failed run; the strict checks (positive, a multiple, ...) remain those of :func:`validate`."""

    low: float | None
    high: float | None
    unit: object = ""
    basis: str = ""

    def problem(self, value) -> str | None:
        """What is wrong with ``value``, as the end of an error line after its key (``"[1] = 1e+308 N/m is
        outside 0-1e+10 N/m (basis)"``), or None."""
        items = list(enumerate(value)) if isinstance(value, (list, tuple)) else [(None, value)]
        for k, v in items:
            unit = self.unit[k or 0] if isinstance(self.unit, (list, tuple)) else self.unit
            unit = f" {unit}" if unit else ""
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                return f"{'' if k is None else f'[{k}]'} = {v!r} is not a number"
            if math.isnan(v) or (self.low is not None and v < self.low) or (self.high is not None and v > self.high):
                if self.low is None:
                    span = f"is above {_bound_text(self.high)}{unit}"
                elif self.high is None:
                    span = f"is below {_bound_text(self.low)}{unit}"
                else:
                    span = f"is outside {_bound_text(self.low)}-{_bound_text(self.high)}{unit}"
                return f"{'' if k is None else f'[{k}]'} = {_number_text(v)}{unit} {span} ({self.basis})"
        return None


def _ranged(default, low, high, unit, basis):
    """A numeric field with its physical :class:`Range` (checked by :func:`validate`)."""
    return field(default=default, metadata={"range": Range(low, high, unit, basis)})


def _list_of(kind, value_range: Range | None = None):
    """A list-valued field whose items are ``kind`` (int, float or str), optionally each in ``value_range``."""
    return field(default=(), metadata={"item": kind, **({"range": value_range} if value_range else {})})


@dataclass(frozen=True)
class StudyConfig:
    """``time_step`` (s): the largest RK44 step of the dynamics, shortened to a whole number of steps per 1 mm
    sample (6e-5 s: two steps per sample at 30 km/h). Its bound is stability, not accuracy: with the rails
    rolling on their pads the rail head's lateral motion under a wheel has a small effective mass
    (1 / (1 / m + e^2 / I_roll), 23 kg for 50E3, e the head above the centroid) damped by the wheel's lateral
    creep (f22 / V, about 8e5 N s/m at 30 km/h), a real eigenvalue near -3.6e4 1/s; RK44 is stable for
    h |lambda| below 2.79. A wheelset loaded with 100 kN on the moving track at 8 m/s oscillated at 8e-5 s and
    above and was steady at 6e-5 s (its lateral creepage 6e-6 against 0.03)."""

    # a busy metro or main line carries 100-500 trains a day on one track, 4e4-2e5 a year, and a rail is
    # replaced after some 1e6-1e7 passages: 1e8 passages are centuries of traffic
    passes: int = _ranged(defaults.PASSES, 1, 1e8, "passages", "1e8 passages are centuries of traffic on one track")
    passes_per_iteration: int = _ranged(defaults.PASSES_PER_ITERATION, 1, 1e8, "passages",
                                        "at most the study's passages, 1e8")
    friction: float = defaults.FRICTION
    speed: float = defaults.SPEED
    model: str = defaults.MODEL
    seed: int = defaults.SEED
    flexible: bool = True
    time_step: float = 6e-5


@dataclass(frozen=True)
class SectionConfig:
    """The studied section (``start``, ``length``, m of track) and the run-in to the continuation runs' restart
    position (:func:`corrsim.iterate.run_positions`).

    ``run_in``: "full" starts the vehicle centre at ``run_in_start`` (m; not given, :func:`default_run_in_start`:
    10 m of straight track before the curve's transition, 90 m on the reference curve, or 0 where the tangent is
    shorter or the section lies near the start) and runs it through the transition; "steady" starts it
    ``relax_length + settle_length`` before the restart position in the circle, where the curvature under the whole
    car is constant, with the relaxation damping of :mod:`models.steady_start` at ``relax_rate`` (1/s) over the
    first ``relax_length`` (m), then ``settle_length`` (m) on its own; "" (the default) is "steady" where the
    curvature allows it and it is the shorter run-in, "full" elsewhere (a section in a transition, a
    ``run_in_start`` given just before the section).

    The defaults (20 m at 4 1/s, then 3 m settling: 23 m of track against 94.7 m from the tangent) were measured on
    the reference car (2026-12-23, docs/validation.md, "The steady-curving start"): at the restart position every
    wheelset's lateral position is that of the full run-in within 0.009 mm, its yaw within 0.004 mrad, the wheel
    loads within 0.02 kN, the lateral forces within 0.01 kN and the creepages within 1e-5 (0.5 m means), and one
    iteration's worn volume within 0.07 % per wheelset. A 12 m relaxation with 5 m settling left 0.14 kN at the
    restart position and a swing of +/- 0.13 kN through the section (the car body's sway), which moved the trailing
    wheelset's wear by 0.5 % and the 2-4 cm bands of the 40,000-passage study by up to 0.4 dB. Over 12 m, rates of
    2, 3 and 5 1/s left 1.35, 0.67 and 0.40 kN (below 4 the car's load transfer still swings when the damping
    goes, above it creeps to its equilibrium too slowly: the leading wheelset's jump to its flange at the start
    shifts 8 kN from the inner wheel, which the relaxation must return); started in the circle without
    relaxation, 24.7 m left 2.2 kN."""

    start: float = 195.0
    length: float = 10.0
    run_in_start: float = math.nan          # not given: default_run_in_start (resolved by load_config)
    margin: float = 0.5
    run_in: str = ""
    relax_length: float = 20.0
    relax_rate: float = 4.0
    settle_length: float = 3.0


# m of straight track the run-in starts before the transition curve, and the least distance (m) from its start to
# the section's start that leaves room for the continuation's lead
RUN_IN_TANGENT = 10.0
RUN_IN_LEAD = 40.0


def default_run_in_start(track: "TrackConfig", section: SectionConfig) -> float:
    """Where the run-in starts unless the study says (m, vehicle centre): ``RUN_IN_TANGENT`` before the
    transition, or 0 where the tangent is shorter or the section too near the start.

    Why not at 0: the car's start transient has died out after a few metres. Measured on the reference car
    (2026-12-17): started at 90 m, every wheelset's lateral position from 95 m to the restart position is that
    of a run-in from 0 m to 0.005 mm and its yaw to 0.002 mrad; the first 90 m were half the run-in's time."""
    start = track.tangent_length - RUN_IN_TANGENT
    if start < 0.0 or start > section.start - RUN_IN_LEAD:
        return 0.0
    return start


@dataclass(frozen=True)
class TrackConfig:
    """The curve (:class:`corrsim.track.TrackLayout`) and the track's wheel-rail dimensions
    (:class:`contact.geometry.TrackSetup`); defaults are theirs (the reference curve)."""

    direction: str = "left"
    tangent_length: float = _ranged(TrackLayout.tangent_length, 0.0, 1e4, "m",
                                    "the straight track before the transition: 10 km, where a car's start "
                                    "transient dies out within metres")
    transition_length: float = _ranged(TrackLayout.transition_length, 0.0, 1e3, "m",
                                       "a transition curve (clothoid): 20-300 m, up to about 600 m on high-speed "
                                       "lines")
    radius: float = _ranged(TrackLayout.radius, 10.0, 1e5, "m",
                            "a curve's radius: 10 m (tram depots) to 100 km, a straight track in effect (the "
                            "largest design radii are 10-20 km)")
    cant: float = TrackLayout.cant
    rail_distance: float = TrackLayout.rail_distance
    gauge: float = TrackSetup.gauge
    flange_back: float = TrackSetup.flange_back
    gauge_depth: float = _ranged(TrackSetup.gauge_depth, 1e-3, 0.05, "m",
                                 "the gauge is measured 14 mm below the running surface (EN 13848-1; other "
                                 "standards 10-16 mm), within the rail head (50E3's is 49 mm deep)")
    inclination: float = TrackSetup.inclination


@dataclass(frozen=True)
class ProfilesConfig:
    """Rail and wheel profiles: built-in names or files (see :mod:`corrsim.study`)."""

    rail_left: str = "50E3"
    rail_right: str = "50E3"
    wheel: str = "S1002"
    wheels: tuple = _list_of(str)
    nominal_radius: float = TrackSetup.nominal_radius
    taping_line_offset: float = TrackSetup.taping_line_offset
    mirror_rail_left: bool = False
    mirror_rail_right: bool = False
    mirror_wheel: bool = False
    # lam of make_smoothing_spline (m^3), at most contact.profiles.MAX_SMOOTHING (its basis there): checked here
    # too, since the built-in profiles ignore it
    smoothing: float = _ranged(0.0, 0.0, MAX_SMOOTHING, "m^3",
                               "a spline smoothing over 1-2 cm of a profile erases its gauge corner")


@dataclass(frozen=True)
class MaterialConfig:
    shear_modulus: float = STEEL_SHEAR_MODULUS
    poisson_ratio: float = STEEL_POISSON_RATIO


# The physical ranges of the moving track's parameters (:class:`models.track_model.TrackParameters`, whose own
# check asks for positive values, or at least 0 for its lever lengths). Every spring: at 1e5 N/m a 50 kN wheel
# load would sink it 0.5 m (no track), at 1e10 N/m 5 um, less than the wheel-rail contact's own Hertzian approach
# (about 0.1 mm): a rigid support. Every damper: at most 1e7 N s/m, beyond the critical damping of any of its
# masses on the stiffest spring (2 sqrt(1e10 N/m x 60 kg) = 1.5e6 N s/m).
_TRACK_SPRING = (1e5, 1e10, "N/m", "a track spring: 1e5 N/m sinks 0.5 m under a 50 kN wheel, 1e10 N/m is rigid")
_TRACK_DAMPER = (0.0, 1e7, "N s/m", "a track damper: 1e7 N s/m overdamps any of the track's masses")
TRACK_MODEL_RANGES = {
    "rail_mass": Range(1.0, 1e3, "kg", "the rail moving with one wheel: 50-60 kg/m over 0.5-5 m of rail"),
    "sleeper_mass": Range(10.0, 5e3, "kg", "a sleeper: timber 70-100 kg, concrete monoblock 250-320 kg, a slab "
                                           "segment a few t"),
    "sleeper_roll_inertia": Range(1.0, 5e3, "kg m^2", "a sleeper about the track axis: 2.6 m and 300 kg give "
                                                      "170 kg m^2 (m L^2 / 12)"),
    "pad_stiffness_vertical": Range(*_TRACK_SPRING),
    "pad_damping_vertical": Range(*_TRACK_DAMPER),
    "pad_stiffness_lateral": Range(*_TRACK_SPRING),
    "pad_damping_lateral": Range(*_TRACK_DAMPER),
    "ballast_stiffness_vertical": Range(*_TRACK_SPRING),
    "ballast_damping_vertical": Range(*_TRACK_DAMPER),
    "ballast_stiffness_lateral": Range(*_TRACK_SPRING),
    "ballast_damping_lateral": Range(*_TRACK_DAMPER),
    "rail_ground_stiffness_vertical": Range(*_TRACK_SPRING),
    "rail_ground_stiffness_lateral": Range(*_TRACK_SPRING),
    "rail_ground_stiffness_roll": Range(1e3, 1e9, "N m/rad", "the rail's roll restraint: its torsion alone gives "
                                                             "1.9e5 N m/rad, 1e9 N m/rad clamps it rigid"),
    "rail_half_distance": Range(0.2, 1.5, "m", "half the rails' distance on gauges of 0.5-2 m (0.75 m on 1435 mm)"),
    "ballast_half_width": Range(0.1, 2.0, "m", "the ballast's supports under the sleeper: within half its "
                                               "length (1.3 m for a 2.6 m sleeper)"),
    "rail_height": Range(0.0, 0.3, "m", "a rail's head top above its seat: 0 (no lever) or 0.1-0.2 m"),
    "rail_centroid_height": Range(0.0, 0.3, "m", "a rail's centroid above its seat: 0 (no lever) or 0.05-0.1 m"),
    "rail_seat_width": Range(0.03, 0.3, "m", "a rail's foot: 125-150 mm"),
    "rail_area": Range(1e-3, 3e-2, "m^2", "a rail's section: 10-300 cm^2 (50E3 64 cm^2, 60E1 77 cm^2)"),
    "rail_polar_moment": Range(1e-7, 1e-3, "m^4", "a rail's polar moment: 50E3 2409 cm^4, 60E1 about 3550 cm^4"),
    "sleeper_seat_height": Range(0.0, 0.5, "m", "the rail seat above the sleeper's roll axis: half a sleeper's "
                                                "depth (about 0.1 m)"),
}

# every parameter of the moving track, with TrackParameters' defaults (one source of truth) and its range, plus a
# parameter file and the switch to rigid rails
TrackModelConfig = make_dataclass(
    "TrackModelConfig",
    [("moving", bool, field(default=True)), ("file", str, field(default="")), ("rail_section", str, field(default=""))]
    + [(f.name, float, field(default=math.nan if f.name in RAIL_SECTION_FIELDS else f.default,
                             metadata={"range": TRACK_MODEL_RANGES[f.name]} if f.name in TRACK_MODEL_RANGES else {}))
       for f in fields(TrackParameters)],
    frozen=True)
TrackModelConfig.__doc__ = ("The moving track model under each wheelset: ``moving = false`` for rigid rails; "
                            "``file`` a TOML parameter file (as written by ``corrsim track calibrate --out``) "
                            "whose values the keys given here override; ``rail_section`` the built-in rail "
                            "(50E3, 60E1) whose section (height, centroid, seat width, area, polar moment) the "
                            "track takes, by default the study's rails' (a rail profile file needs it, or the "
                            "section's values).")


@dataclass(frozen=True)
class VehicleConfig:
    """Overrides of the vehicle model's ``PARAMETERS`` (checked against its keys when the study is built)
    and which wheelsets are flexible (numbers from 1; empty: the model's choice)."""

    flexible_wheelsets: tuple = _list_of(int)
    parameters: tuple = ()           # ((key, value), ...), sorted by key

    @property
    def overrides(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.parameters}


@dataclass(frozen=True)
class RoughnessConfig:
    """The rail's initial irregularity and the wavelength band (``shortest``-``longest``, m) its spectra cover."""

    kind: str = "iso3095"
    # rail roughness as EN 15610 / ISO 3095 measure it: 1/3-octave bands from 3 mm to 1 m of wavelength
    wavelengths: tuple = _list_of(float, Range(1e-3, 10.0, "m", "rail roughness: 3 mm-1 m wavelengths (EN 15610), "
                                                               "longer ones are track geometry"))
    amplitudes: tuple = _list_of(float, Range(0.0, 1e-3, "m", "severe corrugation is 0.1-0.3 mm deep; at 1 mm the "
                                                             "wheel leaves the rail in every trough"))
    file: str = ""
    shortest: float = _ranged(0.02, 1e-3, 10.0, "m", "a band of rail roughness: 3 mm-1 m (EN 15610)")
    longest: float = _ranged(0.64, 1e-3, 10.0, "m", "a band of rail roughness: 3 mm-1 m (EN 15610)")
    lateral_amplitude: float = _ranged(0.0, 0.0, 0.01, "m", "a lateral shift of the rail: alignment limits are a few "
                                                            "mm (EN 13848-5), 10 mm is half the rail head")
    both_rails: bool = True


@dataclass(frozen=True)
class ContactConfig:
    # a wheel-rail contact patch's semi-axes are 3-15 mm (up to about 30 mm in conformal contact)
    element_size: float = _ranged(1e-3, 1e-5, 0.01, "m", "an element of the contact grid must resolve a patch of "
                                                         "3-15 mm semi-axes")
    half_length: float = _ranged(12e-3, 0.0, 0.1, "m", "the grid around a contact patch of 3-30 mm semi-axes")
    half_width: float = _ranged(18e-3, 0.0, 0.1, "m", "the grid around a contact patch of 3-30 mm semi-axes")
    tolerance: float = 1e-6
    spin_offset: float = SPIN_OFFSET        # the spin term's lateral offset in the rolling step (CONTACT's FACPHI)
    wheelsets: tuple = field(default=(1, 2), metadata={"item": int})
    rail: str = "low"
    workers: int = 2


@dataclass(frozen=True)
class WearConfig:
    """Archard's wear law: worn volume = ``coefficient`` x normal force x sliding distance / ``hardness`` (Pa)."""

    # dimensionless: 1e-6-1e-4 in mild, 1e-3 in severe and about 1e-2 in catastrophic wear of rail steels
    # (Lewis & Olofsson, Wear 257, 2004)
    coefficient: float = _ranged(1e-4, 0.0, 0.1, "", "Archard's coefficient of rail steel: 1e-6-1e-4 mild, about "
                                                     "1e-2 catastrophic wear")
    hardness: float = _ranged(3.4e9, 1e9, 1e10, "Pa", "a steel's hardness: 1.2 GPa annealed mild steel, 2.6-4 GPa "
                                                      "rail grades (260-400 HB), 8 GPa hardened bearing steel")


@dataclass(frozen=True)
class MeshConfig:
    """The rail mesh of the section: ``dx`` along the rail, ``nu`` nodes every ``du`` across the head from
    ``u_min`` (m); the irregularity ramped in over ``ramp_length`` (and the wear's departure from the section's
    mean worn profile in and out over it), the mean worn profile over ``transition_length``
    (m) before the section (:class:`corrsim.rail_state.RailState`)."""

    dx: float = _ranged(1e-3, 1e-5, 0.01, "m", "the rail mesh's spacing: above 10 mm it resolves neither the 2-4 cm "
                                               "bands nor a contact patch")
    du: float = _ranged(1e-3, 1e-5, 0.01, "m", "the rail mesh's spacing across the head: above 10 mm it resolves no "
                                               "contact patch (6-30 mm wide)")
    u_min: float = -0.035
    nu: int = 71
    ramp_length: float = _ranged(0.3, 0.0, 10.0, "m", "the irregularity's ramp-in at the section start (and the "
                                                      "wear's in and out at both ends): 0.3 m in the seed thesis, "
                                                      "a section is metres long")
    transition_length: float = _ranged(4.0, 0.0, 100.0, "m", "the worn profile ramped in before the section (4 m); "
                                                             "beyond 100 m it reaches back past any run-in")


@dataclass(frozen=True)
class TrafficClass:
    """One class of the traffic mix (a ``[[traffic]]`` table): its ``share`` of the passages and what differs
    from the study (None: the study's): vehicle ``model``, ``[traffic.vehicle]`` overrides, ``speed`` (km/h),
    ``friction`` and ``wheel`` profile; ``[traffic.vehicle] flexible_wheelsets`` as ``[vehicle]``'s, for this
    class's vehicle (None: the study's; empty: its model's choice)."""

    name: str
    share: float
    model: str | None = None
    speed: float | None = None
    friction: float | None = None
    wheel: str | None = None
    vehicle: tuple = ()              # ((key, value), ...) overrides of the model's PARAMETERS
    flexible_wheelsets: tuple | None = None

    def to_dict(self) -> dict:
        out = {"name": self.name, "share": self.share}
        out.update({k: getattr(self, k) for k in ("model", "speed", "friction", "wheel") if getattr(self, k) is not None})
        vehicle = {} if self.flexible_wheelsets is None else {"flexible_wheelsets": list(self.flexible_wheelsets)}
        vehicle.update(dict(self.vehicle))
        if vehicle:
            out["vehicle"] = vehicle
        return out


@dataclass(frozen=True)
class Config:
    study: StudyConfig = field(default_factory=StudyConfig)
    section: SectionConfig = field(default_factory=SectionConfig)
    track: TrackConfig = field(default_factory=TrackConfig)
    profiles: ProfilesConfig = field(default_factory=ProfilesConfig)
    material: MaterialConfig = field(default_factory=MaterialConfig)
    track_model: TrackModelConfig = field(default_factory=TrackModelConfig)
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    roughness: RoughnessConfig = field(default_factory=RoughnessConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    wear: WearConfig = field(default_factory=WearConfig)
    mesh: MeshConfig = field(default_factory=MeshConfig)
    traffic: tuple = ()              # TrafficClass, ...: a traffic mix; empty: the study's vehicle alone

    @property
    def iterations(self) -> int:
        return self.study.passes // self.study.passes_per_iteration

    def to_dict(self) -> dict:
        """Plain nested dict, as in the TOML file (the vehicle's overrides as keys of [vehicle])."""
        out = asdict(self)
        vehicle = out.pop("vehicle")
        out_vehicle = {"flexible_wheelsets": list(vehicle["flexible_wheelsets"])}
        out_vehicle.update(self.vehicle.overrides)
        result = {}
        for f in fields(self):
            if f.name == "traffic":
                if self.traffic:
                    result["traffic"] = [c.to_dict() for c in self.traffic]
                continue
            result[f.name] = out_vehicle if f.name == "vehicle" else out[f.name]
        return result

    def to_toml(self) -> str:
        """The config as a TOML file (``tomli-w``), every value checked to be one TOML can hold."""
        import tomli_w

        data = self.to_dict()
        _check_writable(data)
        return tomli_w.dumps(data)


def _toml_control(c: str) -> bool:
    """A character TOML forbids raw in a string or a comment: U+0000-U+001F but tab, and U+007F (TOML 1.0)."""
    return (c < " " and c != "\t") or c == "\x7f"


def _encodable(text: str) -> str:
    """``text`` if UTF-8 can hold it (a path of undecodable bytes holds lone surrogates, which no TOML file can)."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise ConfigError(f"{text.encode('utf-8', 'backslashreplace').decode()[:80]!r} is not valid UTF-8 text (a "
                          "file name of undecodable bytes?); rename it") from None
    return text


def toml_comment(text: str) -> list:
    """``text`` as TOML comment lines: one per line of it, every character TOML forbids in a comment escaped as
    \\uXXXX, so a user's string (a path, a name) can never end the comment or make the file unreadable."""
    return ["# " + "".join(f"\\u{ord(c):04X}" if _toml_control(c) else c for c in _encodable(line))
            for line in text.split("\n")]


def _check_writable(value) -> None:
    """Refuse a config value TOML cannot hold: a non-finite number, text that is not UTF-8, another type."""
    if isinstance(value, bool):
        return
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"config value {value} is not finite")
        return
    if isinstance(value, str):
        _encodable(value)
        return
    if isinstance(value, (list, tuple)):
        for v in value:
            _check_writable(v)
        return
    if isinstance(value, dict):
        for k, v in value.items():
            _encodable(str(k))
            _check_writable(v)
        return
    raise ConfigError(f"config value {value!r} cannot be written to TOML")


def toml_value(value) -> str:
    """One value as TOML text (``tomli-w``), for a line ``key = value`` of a hand-made file."""
    import tomli_w

    _check_writable(value)
    return tomli_w.dumps({"v": value})[len("v = "):].rstrip("\n")


_SECTIONS = {f.name: f.type for f in fields(Config)}
_SECTION_CLASSES = {f.name: type(getattr(Config(), f.name)) for f in fields(Config) if f.name != "traffic"}
_TRAFFIC_KEYS = ("name", "share", "model", "speed", "friction", "wheel", "vehicle", "distribution")
_DISTRIBUTION_KEYS = ("parameter", "kind", "mean", "std", "low", "high", "values", "weights", "method", "points",
                      "seed")


def distribution_points(table: dict, where: str) -> list:
    """(value, weight) pairs of a ``[traffic.distribution]`` table, weights summing to 1.

    ``kind`` "normal" (``mean``, ``std``), "uniform" (``low``, ``high``) or "table" (``values`` with optional
    ``weights``); ``method`` "quadrature" (Gauss-Hermite for normal, Gauss-Legendre for uniform, with ``points``
    nodes: exact for polynomials of degree 2 points - 1 in the parameter) or "sampling" (``points`` seeded
    random draws of equal weight, ``seed``). A table is used as it is."""
    import numpy as np

    unknown = [k for k in table if k not in _DISTRIBUTION_KEYS]
    if unknown:
        raise ConfigError(f"unknown key {where}.{unknown[0]} (known: {', '.join(_DISTRIBUTION_KEYS)})")
    kind = _scalar(str, table.get("kind", "normal"), f"{where}.kind")
    method = _scalar(str, table.get("method", "quadrature"), f"{where}.method")
    points = _scalar(int, table.get("points", 3), f"{where}.points")
    if not 1 <= points <= 20:
        raise ConfigError(f"{where}.points must lie between 1 and 20, got {points}")
    if method not in ("quadrature", "sampling"):
        raise ConfigError(f"{where}.method must be quadrature or sampling, got {method!r}")
    seed = _scalar(int, table.get("seed", 0), f"{where}.seed")
    if seed < 0:
        raise ConfigError(f"{where}.seed must be a non-negative integer, got {seed}")
    if kind == "normal":
        mean = _scalar(float, table.get("mean"), f"{where}.mean")
        std = _scalar(float, table.get("std"), f"{where}.std")
        if not std > 0:
            raise ConfigError(f"{where}.std must be positive (a spread), got {std}")
        if method == "quadrature":
            x, w = np.polynomial.hermite_e.hermegauss(points)          # weight exp(-x^2 / 2)
            return [(mean + std * float(a), float(b / w.sum())) for a, b in zip(x, w)]
        return [(float(v), 1.0 / points) for v in np.random.default_rng(seed).normal(mean, std, points)]
    if kind == "uniform":
        low = _scalar(float, table.get("low"), f"{where}.low")
        high = _scalar(float, table.get("high"), f"{where}.high")
        if not high > low:
            raise ConfigError(f"{where}: high must exceed low (a positive spread), got {low}, {high}")
        if method == "quadrature":
            x, w = np.polynomial.legendre.leggauss(points)
            return [(0.5 * (low + high) + 0.5 * (high - low) * float(a), float(b / 2.0)) for a, b in zip(x, w)]
        return [(float(v), 1.0 / points) for v in np.random.default_rng(seed).uniform(low, high, points)]
    if kind == "table":
        values = table.get("values")
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{where}.values must be a list of numbers")
        values = [_scalar(float, v, f"{where}.values[{k}]") for k, v in enumerate(values)]
        weights = table.get("weights", [1.0] * len(values))
        if not isinstance(weights, list) or len(weights) != len(values):
            raise ConfigError(f"{where}.weights must list one weight per value")
        weights = [_scalar(float, v, f"{where}.weights[{k}]") for k, v in enumerate(weights)]
        if any(w < 0 for w in weights) or not sum(weights) > 0:
            raise ConfigError(f"{where}.weights must be non-negative with a positive sum")
        total = sum(weights)
        return [(v, w / total) for v, w in zip(values, weights) if w > 0]
    raise ConfigError(f"{where}.kind must be normal, uniform or table, got {kind!r}")


def _distributed(table: dict, k: int) -> list:
    """A class with a ``[traffic.distribution]``: one class per point of the distribution, named
    ``<name>-<i>``, with the share times the point's weight and the parameter (``speed``, ``friction`` or
    ``vehicle.<key>``, e.g. an axle load through the car mass) at the point's value."""
    where = f"traffic[{k}].distribution"
    dist = table["distribution"]
    parameter = _scalar(str, dist.get("parameter", ""), f"{where}.parameter")
    if parameter not in ("speed", "friction") and not parameter.startswith("vehicle."):
        raise ConfigError(f"{where}.parameter must be speed, friction or vehicle.<key>, got {parameter!r}")
    if parameter == "vehicle.flexible_wheelsets":
        raise ConfigError(f"{where}.parameter: vehicle.flexible_wheelsets lists wheelset numbers, not a quantity "
                          "to distribute; give the class's flexible wheelsets in its [traffic.vehicle] table")
    points = distribution_points(dist, where)
    base = {key: v for key, v in table.items() if key != "distribution"}
    if not isinstance(base.get("vehicle", {}), dict):
        raise ConfigError(f"traffic[{k}].vehicle must be a table of the model's parameters")
    name = _scalar(str, base.get("name", f"class{k}"), f"traffic[{k}].name")
    share = _scalar(float, base["share"], f"traffic[{k}].share") if "share" in base else None
    out = []
    for i, (value, weight) in enumerate(points, start=1):
        variant = dict(base, name=f"{name}-{i}")
        if share is not None:
            variant["share"] = share * weight
        if parameter.startswith("vehicle."):
            variant["vehicle"] = dict(base.get("vehicle", {}), **{parameter[len("vehicle."):]: value})
        else:
            variant[parameter] = value
        out.append(_one_class(variant, k))
    return out


def _one_class(table: dict, k: int) -> TrafficClass:
    where = f"traffic[{k}]"
    unknown = [key for key in table if key not in _TRAFFIC_KEYS]
    if unknown:
        raise ConfigError(f"unknown key {where}.{unknown[0]} (known: {', '.join(_TRAFFIC_KEYS)})")
    if "share" not in table:
        raise ConfigError(f"{where} needs a share (of the passages)")
    share = _scalar(float, table["share"], f"{where}.share")
    if not share > 0:
        raise ConfigError(f"{where}.share must be positive, got {share}")
    name = _scalar(str, table.get("name", f"class{k}"), f"{where}.name")
    if not name or not name.replace("_", "").replace("-", "").isalnum():
        raise ConfigError(f"{where}.name must be letters, digits, - or _, got {name!r}")
    problem = directory_name_problem(name, TRAFFIC_DIRECTORY_PREFIX)
    if problem:
        raise ConfigError(f"{where}.name {problem} (a class's name names its directories in the run directory)")
    values = {}
    for key, kind in (("model", str), ("speed", float), ("friction", float), ("wheel", str)):
        if key in table:
            values[key] = _scalar(kind, table[key], f"{where}.{key}")
    vehicle = table.get("vehicle", {})
    if not isinstance(vehicle, dict):
        raise ConfigError(f"{where}.vehicle must be a table of the model's parameters")
    # its flexible wheelsets as [vehicle]'s, for this class's vehicle (which may be another model)
    parsed = _vehicle(vehicle, f"{where}.vehicle")
    flexible = parsed.flexible_wheelsets if "flexible_wheelsets" in vehicle else None
    if flexible and any(w < 1 for w in flexible):
        raise ConfigError(f"{where}.vehicle.flexible_wheelsets must list wheelset numbers from 1")
    return TrafficClass(name, share, vehicle=parsed.parameters, flexible_wheelsets=flexible, **values)


# A name that becomes a directory name: a traffic class's (``traffic/<name>`` and, during an iteration,
# ``dynamics_<name>`` in the run directory, :mod:`corrsim.iterate`) and a sweep's run (``OUT/<label>``,
# :mod:`corrsim.sweep`). ext4, XFS, btrfs, ZFS and APFS allow 255 bytes in one name (NTFS 255 UTF-16 units,
# which 255 bytes of UTF-8 never exceed), and no "/" (nor "\\" on Windows), NUL or control characters.
NAME_MAX = 255
TRAFFIC_DIRECTORY_PREFIX = "dynamics_"


def directory_name_problem(name: str, prefix: str = "") -> str | None:
    """Why ``name`` (with ``prefix`` before it) cannot be one directory's name on common file systems, as the end
    of an error line after the name's key, or None."""
    shown = repr(name if len(name) <= 40 else name[:40] + "...")
    if name in ("", ".", ".."):
        return f"{shown} cannot name a directory"
    bad = [c for c in name if c in "/\\" or unicodedata.category(c) == "Cc"]
    if bad:
        return f"{shown} holds {bad[0]!r}: a directory's name holds no path separator, NUL or control character"
    try:
        size = len(name.encode("utf-8"))
    except UnicodeEncodeError:
        return f"{shown} is not valid UTF-8 text"
    total = size + len(prefix.encode("utf-8"))
    if total > NAME_MAX:
        within = f" ({prefix}<name> {total} bytes)" if prefix else ""
        return (f"{shown} is {size} bytes of UTF-8{within}, more than {NAME_MAX}, the longest name a file system "
                "allows")
    return None


def _traffic(values) -> tuple:
    """The ``[[traffic]]`` tables as :class:`TrafficClass` es, checked: known keys, shares positive and summing to
    1, names unique (default class1, class2, ...); a class with a ``[traffic.distribution]`` becomes one class
    per point of its distribution."""
    if not isinstance(values, list) or not values or not all(isinstance(v, dict) for v in values):
        raise ConfigError("traffic must be one or more [[traffic]] tables")
    classes = []
    for k, table in enumerate(values, start=1):
        if "distribution" in table:
            if not isinstance(table["distribution"], dict):
                raise ConfigError(f"traffic[{k}].distribution must be a table")
            classes += _distributed(table, k)
        else:
            classes.append(_one_class(table, k))
    total = sum(c.share for c in classes)
    if abs(total - 1.0) > 1e-9:
        raise ConfigError(f"the traffic shares sum to {total:g}, not 1")
    names = [c.name for c in classes]
    if len(set(names)) < len(names):
        raise ConfigError(f"traffic class names must differ, got {names}")
    folded = {}
    for n in names:
        if n.casefold() in folded:
            raise ConfigError(f"traffic class names {folded[n.casefold()]!r} and {n!r} differ only in case: on a "
                              "case-insensitive file system (macOS, Windows) their directories would be one")
        folded[n.casefold()] = n
    return tuple(classes)


# built-in profiles (names are case-insensitive); anything else in [profiles] is a file
BUILTIN_RAILS = ("50E3", "60E1")
BUILTIN_WHEELS = ("S1002",)


def finite_number(value, name: str) -> float:
    """``value`` (an int or float of a parsed file, not a bool) as a finite float, or a ConfigError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:
        raise ConfigError(f"{name} is too large (beyond the range of a float)") from None
    if not math.isfinite(number):
        raise ConfigError(f"{name} must be finite, got {value!r}")
    return number


def read_toml(path, what: str = "config") -> dict:
    """A TOML file's tables, or one ConfigError line saying why it cannot be read."""
    from contact.files import read_input_bytes

    path = Path(path)
    data = read_input_bytes(path, what, "config", ConfigError)
    try:
        return parse_toml(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"cannot read {what} {path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except ConfigError as exc:
        raise ConfigError(f"{what} {path} is not valid TOML: {exc}") from None


def parse_toml(text: str) -> dict:
    """TOML text's tables, or a ConfigError: besides its syntax errors, Python's parser fails on an integer of
    thousands of digits (ValueError) and on arrays nested thousands deep (RecursionError)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(exc)) from None
    except ValueError as exc:               # int("1" * 5000): beyond Python's digit limit
        raise ConfigError((str(exc).splitlines() or ["a value cannot be read"])[0]) from None
    except RecursionError:
        raise ConfigError("values nested too deep") from None


def _scalar(kind, value, name: str):
    """``value`` as a ``kind`` (bool, int, float or str), or ConfigError."""
    bad = ConfigError(f"{name}: expected {kind.__name__}, got {value!r}")
    if kind is bool:
        if not isinstance(value, bool):
            raise bad
        return value
    if kind is str:
        if not isinstance(value, str):
            raise bad
        if "\0" in value:            # no file name, model or label holds one; open() would fail on it later
            raise ConfigError(f"{name}: holds a NUL character")
        return _encodable(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad
    number = finite_number(value, name)
    if kind is int:
        if not number.is_integer() or abs(value) > 2**53:
            raise bad
        return int(value)
    return number


def _coerce(cls, section: str, values: dict):
    known = {f.name: f for f in fields(cls)}
    defaults = cls()
    out = {}
    for key, value in values.items():
        if key not in known:
            raise ConfigError(f"unknown key {section}.{key} (known: {', '.join(known)})")
        default = getattr(defaults, key)
        name = f"{section}.{key}"
        if isinstance(default, tuple):
            item = known[key].metadata.get("item", float)
            items = value if isinstance(value, (list, tuple)) else [value]
            out[key] = tuple(_scalar(item, v, f"{name}[{k}]") for k, v in enumerate(items))
        else:
            out[key] = _scalar(type(default), value, name)
    return replace(defaults, **out)


def _vehicle(values: dict, where: str = "vehicle") -> VehicleConfig:
    flexible = values.get("flexible_wheelsets", [])
    flexible = tuple(_scalar(int, v, f"{where}.flexible_wheelsets[{k}]")
                     for k, v in enumerate(flexible if isinstance(flexible, (list, tuple)) else [flexible]))
    params = []
    for key, value in values.items():
        if key == "flexible_wheelsets":
            continue
        name = f"{where}.{key}"
        if isinstance(value, dict):
            raise ConfigError(f"{name}: a table is not a vehicle parameter value")
        if isinstance(value, (list, tuple)):
            value = tuple(_scalar(float, v, f"{name}[{k}]") for k, v in enumerate(value))
        elif not isinstance(value, (bool, str)):
            value = _scalar(float, value, name) if isinstance(value, float) else _scalar(int, value, name)
        params.append((str(key), value))
    return VehicleConfig(flexible, tuple(sorted(params)))


def is_builtin_profile(name: str) -> bool:
    return name.upper() in BUILTIN_RAILS + BUILTIN_WHEELS


def _resolve_paths(data: dict, base: Path) -> None:
    """Make the file names in a config's data absolute, relative to ``base`` (in place)."""
    def absolute(value):
        if isinstance(value, str) and "\0" in value:
            raise ConfigError(f"the file name {value!r:.80} holds a NUL character")
        if isinstance(value, str) and value and not Path(value).is_absolute():
            try:
                return str((base / value).resolve())
            except OSError as exc:         # a name too long, a loop of links
                raise ConfigError(f"the file name {value!r:.80}: {exc.strerror or exc}") from None
        return value

    profiles = data.get("profiles")
    if isinstance(profiles, dict):
        for key in ("rail_left", "rail_right", "wheel"):
            if isinstance(profiles.get(key), str) and not is_builtin_profile(profiles[key]):
                profiles[key] = absolute(profiles[key])
        if isinstance(profiles.get("wheels"), list):
            profiles["wheels"] = [v if not isinstance(v, str) or is_builtin_profile(v) else absolute(v)
                                  for v in profiles["wheels"]]
    study = data.get("study")
    if isinstance(study, dict):
        model = study.get("model")
        if isinstance(model, str) and (model.endswith(".py") or "/" in model or "\\" in model):
            study["model"] = absolute(model)
    for section in ("roughness", "track_model"):
        values = data.get(section)
        if isinstance(values, dict) and isinstance(values.get("file"), str):
            values["file"] = absolute(values["file"])
    for cls in data.get("traffic", []) if isinstance(data.get("traffic"), list) else []:
        if not isinstance(cls, dict):
            continue
        if isinstance(cls.get("wheel"), str) and not is_builtin_profile(cls["wheel"]):
            cls["wheel"] = absolute(cls["wheel"])
        model = cls.get("model")
        if isinstance(model, str) and (model.endswith(".py") or "/" in model or "\\" in model):
            cls["model"] = absolute(model)


def read_track_model_file(path) -> dict:
    """Moving-track parameters from a TOML file (as written by ``corrsim track calibrate --out``): a
    ``[track_model]`` table, or the parameters at the top level. Unknown keys are refused."""
    path = Path(path)
    data = read_toml(path, "track model file")
    values = data.get("track_model", data)
    if not isinstance(values, dict):
        raise ConfigError(f"track model file {path}: [track_model] must be a table")
    known = {f.name for f in fields(TrackParameters)}
    unknown = [k for k in values if k not in known]
    if unknown:
        raise ConfigError(f"track model file {path}: unknown parameter {unknown[0]!r} (known: {', '.join(sorted(known))})")
    return dict(values)


def track_model_toml(parameters: dict, comment: str = "") -> str:
    """A ``[track_model]`` TOML file of moving-track parameters (SI units), readable as ``[track_model] file``."""
    import tomli_w

    values = {k: float(v) for k, v in parameters.items()}
    _check_writable(values)
    return "\n".join(toml_comment(comment) + [""] if comment else []) + tomli_w.dumps({"track_model": values})


def class_config(config: Config, cls: TrafficClass) -> Config:
    """The study of one traffic class: ``config`` with the class's model, speed, friction, wheel and vehicle
    overrides (its flexible wheelsets too, where it gives them), and no traffic mix of its own."""
    study = replace(config.study, **{k: getattr(cls, k) for k in ("model", "speed", "friction")
                                     if getattr(cls, k) is not None})
    profiles = config.profiles if cls.wheel is None else replace(config.profiles, wheel=cls.wheel, wheels=())
    vehicle = config.vehicle
    if cls.vehicle:
        merged = dict(vehicle.parameters)
        merged.update(dict(cls.vehicle))
        vehicle = replace(vehicle, parameters=tuple(sorted(merged.items())))
    if cls.flexible_wheelsets is not None:
        vehicle = replace(vehicle, flexible_wheelsets=cls.flexible_wheelsets)
    variant = replace(config, study=study, profiles=profiles, vehicle=vehicle, traffic=())
    validate(variant)
    return variant


def track_parameters(config: Config) -> TrackParameters | None:
    """The moving track's parameters of a study config (``None`` with rigid rails, ``moving = false``)."""
    config = with_rail_section(config)
    tm = config.track_model
    if not tm.moving:
        return None
    try:
        return TrackParameters(**{f.name: getattr(tm, f.name) for f in fields(TrackParameters)})
    except InputError as exc:
        raise ConfigError(f"track_model: {exc}") from None


def with_rail_section(config: Config) -> Config:
    """The track's rail-section parameters that the config leaves open, from ``track_model.rail_section`` or,
    without it, from the study's rails when both are the same built-in rail (:mod:`models.rail_section`)."""
    tm = config.track_model
    missing = [n for n in RAIL_SECTION_FIELDS if math.isnan(getattr(tm, n))]
    if not missing:
        return config
    name = tm.rail_section.strip()
    if not name:
        rails = {config.profiles.rail_left.strip().upper(), config.profiles.rail_right.strip().upper()}
        if len(rails) == 1 and rails <= set(BUILTIN_SECTIONS):
            name = rails.pop()
        elif not tm.moving:             # rigid rails: no moving track uses the section; the reference track's
            return replace(config, track_model=replace(tm, **{n: getattr(TrackParameters, n) for n in missing}))
        else:
            raise ConfigError(f"track_model: the moving track needs its rails' section and the rails "
                              f"({config.profiles.rail_left}, {config.profiles.rail_right}) are not one built-in "
                              f"rail: give track_model.rail_section ({', '.join(BUILTIN_SECTIONS)}) or the values "
                              f"{', '.join(missing)}")
    if name.upper() not in BUILTIN_SECTIONS:
        raise ConfigError(f"track_model.rail_section must be one of {', '.join(BUILTIN_SECTIONS)}, got {name!r}")
    values = section_parameters(name)
    return replace(config, track_model=replace(tm, **{n: values[n] for n in missing}))


def load_config(path=None, overrides: dict | None = None) -> Config:
    """Defaults <- TOML file <- ``overrides`` ({"study": {"friction": 0.3}, ...}); validated. File names in the
    file are relative to its folder, those in ``overrides`` to the working directory."""
    data = {}
    if path is not None:
        path = Path(path)
        data = read_toml(path)
        _resolve_paths(data, path.resolve().parent)
    given = {}
    for section, values in (overrides or {}).items():
        if isinstance(values, list):            # the traffic mix (a config's dict, e.g. for a worker)
            data[section] = values
            continue
        if not isinstance(values, dict):
            raise ConfigError(f"config [{section}] must be a table")
        given[section] = {k: v for k, v in values.items() if v is not None}
    _resolve_paths(given, Path.cwd())
    for section, values in given.items():
        target = data.setdefault(section, {})
        if not isinstance(target, dict):
            raise ConfigError(f"config [{section}] must be a table")
        target.update(values)
    tm = data.get("track_model")
    if isinstance(tm, dict) and isinstance(tm.get("file"), str) and tm["file"] \
            and not {f.name for f in fields(TrackParameters)} <= set(tm):
        # the file's parameters under the keys the config gives itself; a saved config.toml gives all of them
        # and the file is not read again (it may have moved: config.toml alone reproduces the run)
        data["track_model"] = {**read_track_model_file(tm["file"]), **tm}
    parts = {}
    for section, values in data.items():
        if section == "traffic":
            parts["traffic"] = _traffic(values)
            continue
        if section not in _SECTIONS:
            raise ConfigError(f"unknown config section [{section}] (known: {', '.join(_SECTIONS)})")
        if not isinstance(values, dict):
            raise ConfigError(f"config [{section}] must be a table, got {values!r}")
        if section == "vehicle":
            parts[section] = _vehicle(values)
        else:
            parts[section] = _coerce(_SECTION_CLASSES[section], section, values)
    config = Config(**parts)
    if math.isnan(config.section.run_in_start) and "run_in_start" not in (data.get("section") or {}):
        config = replace(config, section=replace(config.section,
                                                 run_in_start=default_run_in_start(config.track, config.section)))
    try:
        config = with_rail_section(config)
    except ConfigError:
        pass                # rails that name no section: build_study says so, after the profiles' own errors
    validate(config)
    return config


def validate(c: Config) -> None:
    s = c.study
    if s.passes <= 0 or s.passes_per_iteration <= 0:
        raise ConfigError("passes and passes per iteration must be positive")
    if s.passes % s.passes_per_iteration:
        raise ConfigError(f"passes ({s.passes}) must be a multiple of passes per iteration "
                          f"({s.passes_per_iteration})")
    if not (0 < s.friction <= 2):
        raise ConfigError(f"friction must lie in (0, 2], got {s.friction}")
    if not (1 <= s.speed <= 200):
        raise ConfigError(f"speed must lie between 1 and 200 km/h, got {s.speed}")
    if s.seed < 0:
        raise ConfigError(f"study.seed must be a non-negative integer, got {s.seed}")
    if not (1e-5 <= s.time_step <= 1e-3):
        raise ConfigError(f"study.time_step must lie between 1e-5 and 1e-3 s, got {s.time_step}")
    if not s.model:
        raise ConfigError("study.model is empty")
    t = c.track
    if t.direction not in ("left", "right"):
        raise ConfigError(f"track.direction must be left or right, got {t.direction!r}")
    for name in ("tangent_length", "transition_length", "radius", "rail_distance", "gauge", "flange_back",
                 "gauge_depth"):
        if not getattr(t, name) > 0:
            raise ConfigError(f"track.{name} must be positive, got {getattr(t, name)}")
    if t.radius < 10.0:
        raise ConfigError(f"track.radius {t.radius} m is below 10 m")
    if not (0 <= t.cant < 0.2):
        raise ConfigError(f"track.cant must be between 0 and 0.2 m, got {t.cant}")
    if not (0 <= t.inclination <= 0.1):
        raise ConfigError(f"track.inclination must be a slope from 0 to 0.1 (1:40 -> 0.025), got {t.inclination}")
    if not (0.5 <= t.gauge <= 2.0 and 0.8 * t.gauge < t.flange_back < t.gauge):
        raise ConfigError(f"track.gauge {t.gauge} m and flange_back {t.flange_back} m: the wheelset cannot fit "
                          "(gauge 0.5-2 m, flange back between 0.8 gauge and the gauge)")
    if not (0.5 * t.gauge < t.rail_distance < 1.5 * t.gauge):
        raise ConfigError(f"track.rail_distance {t.rail_distance} m does not fit gauge {t.gauge} m")
    pr = c.profiles
    for name in ("rail_left", "rail_right", "wheel"):
        if not getattr(pr, name):
            raise ConfigError(f"profiles.{name} is empty")
    if any(not w for w in pr.wheels):
        raise ConfigError("profiles.wheels has an empty entry")
    if not (0.1 <= pr.nominal_radius <= 1.0 and 0 < pr.taping_line_offset < 0.2 and pr.smoothing >= 0):
        raise ConfigError("profiles: nominal_radius must lie in 0.1-1 m, taping_line_offset in (0, 0.2) m and "
                          "smoothing >= 0")
    mat = c.material
    if not (1e9 <= mat.shear_modulus <= 1e12 and 0 <= mat.poisson_ratio < 0.5):
        raise ConfigError(f"material: shear_modulus must lie in 1e9-1e12 Pa and poisson_ratio in [0, 0.5), got "
                          f"{mat.shear_modulus}, {mat.poisson_ratio}")
    tm = c.track_model
    for f in fields(TrackParameters):
        if f.name in RAIL_SECTION_FIELDS and math.isnan(getattr(tm, f.name)):
            continue                    # from the rails (with_rail_section)
        problem = parameter_problem(f.name, getattr(tm, f.name))
        if problem:
            raise ConfigError(f"track_model.{f.name} {problem}")
    if any(w < 1 for w in c.vehicle.flexible_wheelsets):
        raise ConfigError("vehicle.flexible_wheelsets must list wheelset numbers from 1")
    sec = c.section
    if not (sec.length > 0 and sec.start > 0 and sec.run_in_start >= 0 and sec.margin >= 0):
        raise ConfigError("section needs start > 0, length > 0, run_in_start >= 0 and margin >= 0")
    if sec.run_in not in ("", "steady", "full"):
        raise ConfigError(f"section.run_in must be \"steady\", \"full\" or \"\" (steady where it can be), got "
                          f"{sec.run_in!r}")
    if not (0 < sec.relax_length <= 100 and 0 < sec.relax_rate <= 100 and 0 <= sec.settle_length <= 100):
        raise ConfigError("section needs 0 < relax_length <= 100 m, 0 < relax_rate <= 100 1/s and "
                          "0 <= settle_length <= 100 m")
    r = c.roughness
    if r.kind not in ("iso3095", "harmonic", "file", "none"):
        raise ConfigError(f"roughness.kind must be iso3095, harmonic, file or none, got {r.kind!r}")
    if r.kind == "harmonic" and (not r.wavelengths or len(r.wavelengths) != len(r.amplitudes)):
        raise ConfigError("harmonic roughness needs as many amplitudes as wavelengths")
    if r.kind == "file" and not r.file:
        raise ConfigError("roughness.kind = file needs roughness.file")
    k = c.contact
    if not (k.element_size > 0 and k.half_length > k.element_size and k.half_width > k.element_size):
        raise ConfigError("contact grid needs element_size > 0 and half sizes larger than one element")
    check_ranges(c, ("contact",))           # before the grid's size is counted (1e308 overflows it)
    cells = math.ceil(2 * k.half_length / k.element_size - 1e-9) * math.ceil(2 * k.half_width / k.element_size - 1e-9)
    if cells > 200_000:
        raise ConfigError(f"the re-evaluation grid would have {cells} elements (more than 200000): use a larger "
                          "contact.element_size or smaller half sizes")
    if not k.wheelsets or any(w < 1 for w in k.wheelsets):
        raise ConfigError("contact.wheelsets must list wheelset numbers from 1")
    twice = sorted({w for w in k.wheelsets if k.wheelsets.count(w) > 1})
    if twice:
        raise ConfigError(f"contact.wheelsets lists wheelset {twice[0]} twice: each wheelset's contacts are "
                          "re-evaluated and wear the rail once per passage")
    if k.rail not in ("low", "high"):
        raise ConfigError(f"contact.rail must be low or high, got {k.rail!r}")
    if not (0 < k.tolerance < 1):
        raise ConfigError(f"contact.tolerance must lie in (0, 1), got {k.tolerance}")
    if not (1 <= k.workers <= 64):
        raise ConfigError("contact.workers must lie between 1 and 64")
    if not (-1 <= k.spin_offset <= 1):
        raise ConfigError(f"contact.spin_offset must lie between -1 and 1 (a fraction of the element), got "
                          f"{k.spin_offset}")
    if not (c.wear.coefficient >= 0 and c.wear.hardness > 0):
        raise ConfigError("wear needs coefficient >= 0 and hardness > 0")
    m = c.mesh
    if not (m.dx > 0 and m.du > 0 and m.nu >= 2):
        raise ConfigError("mesh needs dx, du > 0 and nu >= 2")
    check_ranges(c, ("mesh",))              # before the mesh's size is counted
    nodes = (sec.length / m.dx + 1) * m.nu
    if nodes > 5e7:
        raise ConfigError(f"the rail mesh would have {nodes:.3g} nodes per rail (section length / dx x nu): "
                          "more than 5e7; use a shorter section or a coarser mesh")
    ratio = m.dx / k.element_size
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
        raise ConfigError("rail mesh dx must be a whole multiple of the contact element size (not smaller): "
                          "other ratios leave a mesh-scale ripple in the mapped wear")
    if not all(math.isfinite(v) for v in (m.dx, m.du, m.u_min, m.ramp_length, m.transition_length)):
        raise ConfigError("mesh values must be finite")
    check_ranges(c)
    # the rail mesh must hold a contact patch: the re-evaluation grid (2 half_length x 2 half_width, the patch and
    # its surroundings) maps its wear onto it
    if sec.length < 2 * k.half_length:
        raise ConfigError(f"section.length = {_number_text(sec.length)} m is shorter than the re-evaluation grid "
                          f"(2 x contact.half_length = {_number_text(2 * k.half_length)} m): the section's rail must "
                          "hold at least one contact patch (corrugation sections are 0.1-10 m)")
    if sec.length - 2 * m.ramp_length < 4 * m.dx:
        raise ConfigError(f"section.length = {_number_text(sec.length)} m leaves no rail between its two ramps, "
                          "where spectra and transfer functions are taken (2 x mesh.ramp_length = "
                          f"{_number_text(2 * m.ramp_length)} m)")
    width = (m.nu - 1) * m.du
    if width < 2 * k.half_width - 1e-12:
        raise ConfigError(f"mesh.nu = {m.nu} nodes every mesh.du = {_number_text(m.du)} m span {width * 1e3:.3g} mm "
                          f"across the rail head, narrower than the re-evaluation grid (2 x contact.half_width = "
                          f"{2e3 * k.half_width:.3g} mm): a contact patch's wear would fall off the rail mesh")
    if not r.shortest < r.longest:
        raise ConfigError(f"roughness.shortest ({_number_text(r.shortest)} m) must be below roughness.longest "
                          f"({_number_text(r.longest)} m): the band of wavelengths the spectra cover")


def check_ranges(c: Config, sections=None) -> None:
    """Every value of the config's ``sections`` (default: all) inside its field's physical :class:`Range`, or a
    ConfigError naming the key, the range and its basis. (The vehicle model's parameters are checked against the
    model's own ``PARAMETER_RANGES`` when the study is built: :func:`corrsim.study.merge_vehicle_parameters`.)"""
    for section in sections or _SECTION_CLASSES:
        values = getattr(c, section)
        for f in fields(values):
            value_range = f.metadata.get("range")
            value = getattr(values, f.name)
            if value_range is None or (isinstance(value, float) and math.isnan(value)
                                       and section == "track_model" and f.name in RAIL_SECTION_FIELDS):
                continue                    # the rails' section, resolved from the rails (with_rail_section)
            problem = value_range.problem(value)
            if problem:
                raise ConfigError(f"{section}.{f.name}{problem}")
