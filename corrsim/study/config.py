"""Study configuration: frozen dataclasses with the thesis' reference case as defaults.

A TOML file overrides the defaults (sections as below), command-line flags override the file, and the resolved
configuration is saved with every run (``config.toml``): that file alone describes (and reproduces) the run::

    [study]       passes, passes_per_iteration, friction, speed (km/h), model, seed, flexible
    [dynamics]    integrator ("verlet" | "rk44"), time_step (s, largest step; 0: the integrator's stable step
                  at the run's speed), sample_distance (m of travel per recorded contact sample; not given:
                  contact.element_size, which it must equal)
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
from dataclasses import fields, replace
from pathlib import Path

from contact.errors import InputError
from contact.friction import friction_problem
from models.rail_section import BUILTIN_SECTIONS
from models.track_model import RAIL_SECTION_FIELDS, TrackParameters, parameter_problem, section_parameters

from corrsim.errors import ConfigError
from corrsim.study.schema import TrafficClass
from corrsim.study.schema import STABLE_TIME_STEP, Config, default_run_in_start, number_text
from corrsim.study.toml_io import read_toml, read_track_model_file
from corrsim.study.traffic import traffic_classes
from corrsim.study.values import is_builtin_profile, section_config, SECTION_CLASSES, SECTIONS, vehicle_config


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


def read_config_table(path) -> dict:
    """A config file's tables as plain data (:func:`corrsim.study.toml_io.read_toml`), its file names made
    absolute relative to its folder: what :func:`load_config` starts from, and an overlay to merge onto another
    config's data (``corrsim network``'s per-curve ``config``)."""
    path = Path(path)
    data = read_toml(path)
    _resolve_paths(data, path.resolve().parent)
    return data


def load_config(path=None, overrides: dict | None = None) -> Config:
    """Defaults <- TOML file <- ``overrides`` ({"study": {"friction": 0.3}, ...}); validated. File names in the
    file are relative to its folder, those in ``overrides`` to the working directory."""
    data = {} if path is None else read_config_table(path)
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
    study_table = data.get("study")
    if isinstance(study_table, dict) and "time_step" in study_table:
        # config.toml of runs before [dynamics] (2026-12-24) kept the time step under [study]
        dynamics = data.setdefault("dynamics", {})
        if isinstance(dynamics, dict):
            dynamics.setdefault("time_step", study_table["time_step"])
            dynamics.setdefault("integrator", "rk44")       # their integrator, whose step it was
        data["study"] = {k: v for k, v in study_table.items() if k != "time_step"}
    parts = {}
    for section, values in data.items():
        if section == "traffic":
            parts["traffic"] = traffic_classes(values)
            continue
        if section not in SECTIONS:
            raise ConfigError(f"unknown config section [{section}] (known: {', '.join(SECTIONS)})")
        if not isinstance(values, dict):
            raise ConfigError(f"config [{section}] must be a table, got {values!r}")
        if section == "vehicle":
            parts[section] = vehicle_config(values)
        else:
            parts[section] = section_config(SECTION_CLASSES[section], section, values)
    config = Config(**parts)
    if math.isnan(config.section.run_in_start) and "run_in_start" not in (data.get("section") or {}):
        config = replace(config, section=replace(config.section,
                                                 run_in_start=default_run_in_start(config.track, config.section)))
    if math.isnan(config.dynamics.sample_distance):     # not given: one sample per contact element
        config = replace(config, dynamics=replace(config.dynamics, sample_distance=config.contact.element_size))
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
    problem = friction_problem(s.friction, "friction", frictionless=False)      # a study needs wear
    if problem:
        raise ConfigError(problem)
    if not (1 <= s.speed <= 200):
        raise ConfigError(f"speed must lie between 1 and 200 km/h, got {s.speed}")
    if s.seed < 0:
        raise ConfigError(f"study.seed must be a non-negative integer, got {s.seed}")
    d = c.dynamics
    if d.integrator not in STABLE_TIME_STEP:
        raise ConfigError(f"dynamics.integrator must be one of {', '.join(STABLE_TIME_STEP)}, got {d.integrator!r}")
    if not (d.time_step == 0 or 1e-5 <= d.time_step <= 1e-3):
        raise ConfigError(f"dynamics.time_step must be 0 (the integrator's stable step at the run's speed) or lie "
                          f"between 1e-5 and 1e-3 s, got {d.time_step}")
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
    if not (math.isfinite(d.sample_distance) and d.sample_distance > 0):
        raise ConfigError(f"dynamics.sample_distance must be a positive length (m), got {d.sample_distance}")
    if abs(d.sample_distance - k.element_size) > 1e-9 * k.element_size:
        raise ConfigError(f"dynamics.sample_distance ({number_text(d.sample_distance)} m) must equal "
                          f"contact.element_size ({number_text(k.element_size)} m): the re-evaluation rolls its grid "
                          "one element per recorded sample (leave sample_distance out to take the element size)")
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
        raise ConfigError(f"section.length = {number_text(sec.length)} m is shorter than the re-evaluation grid "
                          f"(2 x contact.half_length = {number_text(2 * k.half_length)} m): the section's rail must "
                          "hold at least one contact patch (corrugation sections are 0.1-10 m)")
    if sec.length - 2 * m.ramp_length < 4 * m.dx:
        raise ConfigError(f"section.length = {number_text(sec.length)} m leaves no rail between its two ramps, "
                          "where spectra and transfer functions are taken (2 x mesh.ramp_length = "
                          f"{number_text(2 * m.ramp_length)} m)")
    width = (m.nu - 1) * m.du
    if width < 2 * k.half_width - 1e-12:
        raise ConfigError(f"mesh.nu = {m.nu} nodes every mesh.du = {number_text(m.du)} m span {width * 1e3:.3g} mm "
                          f"across the rail head, narrower than the re-evaluation grid (2 x contact.half_width = "
                          f"{2e3 * k.half_width:.3g} mm): a contact patch's wear would fall off the rail mesh")
    if not r.shortest < r.longest:
        raise ConfigError(f"roughness.shortest ({number_text(r.shortest)} m) must be below roughness.longest "
                          f"({number_text(r.longest)} m): the band of wavelengths the spectra cover")


def check_ranges(c: Config, sections=None) -> None:
    """Every value of the config's ``sections`` (default: all) inside its field's physical :class:`Range`, or a
    ConfigError naming the key, the range and its basis. (The vehicle model's parameters are checked against the
    model's own ``PARAMETER_RANGES`` when the study is built: :func:`corrsim.study.study.merge_vehicle_parameters`.)"""
    for section in sections or SECTION_CLASSES:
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
