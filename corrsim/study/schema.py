"""The study config's schema: one frozen dataclass per TOML section, every value with its default (the thesis'
reference case), unit, range and basis (:class:`Range`). :mod:`corrsim.study.config` reads and checks it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, make_dataclass

from contact.geometry import TrackSetup
from contact.hertz import STEEL_POISSON_RATIO, STEEL_SHEAR_MODULUS
from contact.kalker import SPIN_OFFSET
from contact.profiles import MAX_SMOOTHING
from models.track_model import RAIL_SECTION_FIELDS, TrackParameters

from corrsim import defaults
from corrsim.study.track import TrackLayout
from corrsim.study.toml_io import check_writable


def number_text(value) -> str:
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
                return f"{'' if k is None else f'[{k}]'} = {number_text(v)}{unit} {span} ({self.basis})"
        return None


def _ranged(default, low, high, unit, basis):
    """A numeric field with its physical :class:`Range` (checked by :func:`validate`)."""
    return field(default=default, metadata={"range": Range(low, high, unit, basis)})


def _list_of(kind, value_range: Range | None = None):
    """A list-valued field whose items are ``kind`` (int, float or str), optionally each in ``value_range``."""
    return field(default=(), metadata={"item": kind, **({"range": value_range} if value_range else {})})


@dataclass(frozen=True)
class StudyConfig:
    """What is studied and how long: ``passes`` in all, ``passes_per_iteration`` between rail updates, the
    wheel-rail ``friction`` coefficient (-), ``speed`` (km/h), the vehicle ``model``, the random ``seed`` and
    whether the leading bogie's wheelsets are ``flexible`` (FFRF)."""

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


# the explicit integrators a study may use (models.runner.EXUDYN_INTEGRATORS names them in Exudyn), and the
# step (s) each is stable at at STABLE_STEP_SPEED (km/h) on the reference vehicle-track system (DynamicsConfig)
STABLE_TIME_STEP = {"verlet": 4e-5, "rk44": 6e-5}
STABLE_STEP_SPEED = 30.0


def stable_time_step(integrator: str, speed_kmh: float) -> float:
    """The step (s) of ``integrator`` at ``speed_kmh`` (km/h) when a study gives none: the stable step at
    :data:`STABLE_STEP_SPEED` scaled with the speed, as the creep damping that bounds it falls as 1 / V
    (:class:`DynamicsConfig`)."""
    return STABLE_TIME_STEP[integrator] * speed_kmh / STABLE_STEP_SPEED


INTEGRATOR_NAMES = {"verlet": "velocity Verlet", "rk44": "RK44 (classical Runge-Kutta)"}


@dataclass(frozen=True)
class DynamicsConfig:
    """How the dynamics is integrated and sampled.

    ``integrator``: the classical Runge-Kutta method ("rk44", the default: four evaluations of the forces per
    step, fourth order) or Exudyn's velocity Verlet ("verlet": one evaluation per step, second order in the
    positions, first order in velocity-dependent forces such as creep; for screening studies). The wheel-rail
    loads are user functions of the state, which an implicit method differentiates numerically: Exudyn's
    generalized-alpha at one 1.2e-4 s step per sample took 4-6 Newton iterations (each an evaluation of the forces)
    per step and numerical Jacobians, 2.0-2.7 ms per sample against RK44's 2.1, so both are explicit. Verlet
    runs the dynamics twice as fast (a 2 m continuation of the reference study: 2.4 s against 4.8 s, 402 against
    1202 us per step; the whole process 0.70 of RK44's, median of 5 pairs); over the
    whole reference study it left the worn volumes within 0.08 % of RK44's, the final 1/3-octave levels from 4 cm up
    within 0.052 dB, and those of the 2-3.2 cm bands (which fall by 3.6-14 dB in it) 0.17-0.33 dB off
    (docs/validation.md, "The integrator").

    ``time_step`` (s): the largest step, shortened to a whole number of steps per ``sample_distance``; 0 (the
    default): the integrator's stable step at the run's speed (:func:`stable_time_step`; at 30 km/h 4e-5 s for
    "verlet", three steps per 1 mm sample, and 6e-5 s for "rk44", two). Its bound is stability, not accuracy:
    with the rails rolling on their pads the rail head's lateral motion under a wheel has a small effective mass
    (1 / (1 / m + e^2 / I_roll), 23 kg for 50E3, e the head above the centroid) damped by the wheel's lateral
    creep (f22 / V, about 8e5 N s/m at 30 km/h), a real eigenvalue near -3.6e4 1/s that grows as 1 / V and with
    the wheel load. RK44 is stable for h |lambda| below 2.79, velocity Verlet for h |lambda| below about 2. A
    rigid wheelset carrying 100 kN on the moving track at 8 m/s, creeping unsaturated on a straight track
    (tests/test_wheel_rail.py), is steady with Verlet at 4e-5 s up to 110 kN and with RK44 at 6e-5 s up to 100 kN;
    above, its creepages go into a limit cycle (lateral creepage 1e-3 instead of 4e-7); at 4 m/s both need half
    the step. The reference car's wheelsets carry 100-107 kN; at 30 km/h RK44 at 6e-5 s rolls steadily with it in
    the 120 m curve (creep saturated) and on the 1000 m curve (wheel loads 46-53 kN, lateral creepages 4e-4 to
    1.2e-3). At 15 km/h on the 1000 m curve it had lateral creepages of 5.7e-3 at 6e-5 s against 6.3e-4 at
    3e-5 s: a limit cycle at the step's frequency, which the 1 mm samples, four steps apart, show as an offset.
    Per 1 mm sample Verlet evaluates the forces three times and RK44 eight times; the accuracy study behind the
    default is in docs/validation.md ("The integrator and its step").

    ``sample_distance`` (m): travel between two recorded contact samples of a continuation run. The
    re-evaluation rolls its Kalker grid one element per sample (transient rolling), so it equals
    ``contact.element_size`` (1 mm), which it takes when not given; the run-in samples the same way and keeps
    its curving histories every 5 cm."""

    integrator: str = "rk44"
    time_step: float = 0.0                  # 0: stable_time_step(integrator, the run's speed)
    sample_distance: float = math.nan       # not given: contact.element_size (resolved by load_config)

    def step_at(self, speed_kmh: float) -> float:
        """The largest step (s) of a run at ``speed_kmh`` (km/h): the given ``time_step``, or with 0 the
        integrator's stable step at that speed."""
        return self.time_step if self.time_step > 0 else stable_time_step(self.integrator, speed_kmh)


@dataclass(frozen=True)
class SectionConfig:
    """The studied section (``start``, ``length``, m of track) and the run-in to the continuation runs' restart
    position (:func:`corrsim.run.iterate.run_positions`).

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
    """The curve (:class:`corrsim.study.track.TrackLayout`) and the track's wheel-rail dimensions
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
    """Rail and wheel profiles: built-in names or files (see :mod:`corrsim.study.study`)."""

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
    (m) before the section (:class:`corrsim.study.rail_state.RailState`)."""

    dx: float = _ranged(1e-3, 1e-5, 0.01, "m", "the rail mesh's spacing: above 10 mm it resolves neither the 2-4 cm "
                                               "bands nor a contact patch")
    du: float = _ranged(1e-3, 1e-5, 0.01, "m", "the rail mesh's spacing across the head: above 10 mm it resolves no "
                                               "contact patch (6-30 mm wide)")
    u_min: float = -0.035
    nu: int = 71
    ramp_length: float = _ranged(0.3, 0.0, 10.0, "m", "the irregularity's ramp-in at the section start (and the "
                                                      "wear's in and out at both ends): 0.3 m in the seed thesis, "
                                                      "a section is metres long")
    # 1 m: the worn profile's ramp is a vertical slope of about 1e-4 (the deepest wear of the 40,000-passage
    # reference study is 0.1 mm), met over 0.12 s at 30 km/h, far below the track's and the wheelset's resonances;
    # the whole reference study with 1 m and with 4 m (the default before 2026-12-24; the thesis took 5 m, its
    # sec. 3.4.2) gave final band levels within 0.015 dB and worn volumes within 0.11 %, at 18 % fewer steps
    transition_length: float = _ranged(1.0, 0.0, 100.0, "m", "the worn profile ramped in before the section (1 m); "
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
    dynamics: DynamicsConfig = field(default_factory=DynamicsConfig)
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
        check_writable(data)
        return tomli_w.dumps(data)
