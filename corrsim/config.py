"""Study configuration of ``corrsim iterate``: frozen dataclasses with the thesis' reference case as defaults.

A TOML file overrides the defaults (sections as below), command-line flags override the file, and the resolved
configuration is saved with every run (``config.toml``)::

    [study]      passes, passes_per_iteration, friction, speed (km/h), model, seed, flexible
    [section]    start, length (m), run_in_start (m, vehicle centre), margin (m)
    [roughness]  kind = "iso3095" | "harmonic" | "file", wavelengths, amplitudes (m), file, shortest, longest,
                 lateral_amplitude (m), both_rails
    [contact]    element_size, half_length, half_width (m), tolerance, wheelsets (list), rail ("low" | "high"),
                 workers
    [wear]       coefficient (-), hardness (Pa)
    [mesh]       dx, du (m), u_min (m), nu, ramp_length, transition_length (m)
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

from .errors import ConfigError


@dataclass(frozen=True)
class StudyConfig:
    passes: int = 40000
    passes_per_iteration: int = 2000
    friction: float = 0.6
    speed: float = 30.0
    model: str = "c20"
    seed: int = 0
    flexible: bool = True


@dataclass(frozen=True)
class SectionConfig:
    start: float = 195.0
    length: float = 10.0
    run_in_start: float = 0.0
    margin: float = 0.5


@dataclass(frozen=True)
class RoughnessConfig:
    kind: str = "iso3095"
    wavelengths: tuple = ()
    amplitudes: tuple = ()
    file: str = ""
    shortest: float = 0.02
    longest: float = 0.64
    lateral_amplitude: float = 0.0
    both_rails: bool = True


@dataclass(frozen=True)
class ContactConfig:
    element_size: float = 1e-3
    half_length: float = 12e-3
    half_width: float = 18e-3
    tolerance: float = 1e-6
    wheelsets: tuple = (1, 2)
    rail: str = "low"
    workers: int = 2


@dataclass(frozen=True)
class WearConfig:
    coefficient: float = 1e-4
    hardness: float = 3.4e9


@dataclass(frozen=True)
class MeshConfig:
    dx: float = 1e-3
    du: float = 1e-3
    u_min: float = -0.035
    nu: int = 71
    ramp_length: float = 0.3
    transition_length: float = 4.0


@dataclass(frozen=True)
class Config:
    study: StudyConfig = field(default_factory=StudyConfig)
    section: SectionConfig = field(default_factory=SectionConfig)
    roughness: RoughnessConfig = field(default_factory=RoughnessConfig)
    contact: ContactConfig = field(default_factory=ContactConfig)
    wear: WearConfig = field(default_factory=WearConfig)
    mesh: MeshConfig = field(default_factory=MeshConfig)

    @property
    def iterations(self) -> int:
        return self.study.passes // self.study.passes_per_iteration

    def to_dict(self) -> dict:
        return asdict(self)

    def to_toml(self) -> str:
        lines = []
        for section, values in self.to_dict().items():
            lines.append(f"[{section}]")
            for key, value in values.items():
                lines.append(f"{key} = {_toml_value(value)}")
            lines.append("")
        return "\n".join(lines)


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(value)


_SECTIONS = {f.name: f.type for f in fields(Config)}


def _coerce(cls, section: str, values: dict):
    known = {f.name: f for f in fields(cls)}
    defaults = cls()
    out = {}
    for key, value in values.items():
        if key not in known:
            raise ConfigError(f"unknown key {section}.{key} (known: {', '.join(known)})")
        default = getattr(defaults, key)
        try:
            if isinstance(default, bool):
                if not isinstance(value, bool):
                    raise TypeError
                out[key] = value
            elif isinstance(default, int):
                if isinstance(value, bool) or not float(value).is_integer():
                    raise TypeError
                out[key] = int(value)
            elif isinstance(default, float):
                if isinstance(value, bool):
                    raise TypeError
                out[key] = float(value)
            elif isinstance(default, str):
                if not isinstance(value, str):
                    raise TypeError
                out[key] = value
            elif isinstance(default, tuple):
                out[key] = tuple(value if isinstance(value, (list, tuple)) else [value])
        except (TypeError, ValueError):
            raise ConfigError(f"{section}.{key}: expected {type(default).__name__}, got {value!r}") from None
    return replace(defaults, **out)


def load_config(path=None, overrides: dict | None = None) -> Config:
    """Defaults <- TOML file <- ``overrides`` ({"study": {"friction": 0.3}, ...}); validated."""
    data = {}
    if path is not None:
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"cannot read config {path}: {exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"config {path} is not valid TOML: {exc}") from None
    for section, values in (overrides or {}).items():
        data.setdefault(section, {}).update({k: v for k, v in values.items() if v is not None})
    parts = {}
    for section, values in data.items():
        if section not in _SECTIONS:
            raise ConfigError(f"unknown config section [{section}] (known: {', '.join(_SECTIONS)})")
        if not isinstance(values, dict):
            raise ConfigError(f"config [{section}] must be a table")
        parts[section] = _coerce(type(getattr(Config(), section)), section, values)
    config = Config(**parts)
    if config.study.model.endswith(".py"):
        # a model file: absolute, so resumed runs and sweep workers in other directories find it
        config = replace(config, study=replace(config.study, model=str(Path(config.study.model).resolve())))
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
    sec = c.section
    if not (sec.length > 0 and sec.start > 0 and sec.run_in_start >= 0 and sec.margin >= 0):
        raise ConfigError("section needs start > 0, length > 0, run_in_start >= 0 and margin >= 0")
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
    if not k.wheelsets or any(int(w) != w or w < 1 for w in k.wheelsets):
        raise ConfigError("contact.wheelsets must list wheelset numbers from 1")
    if k.rail not in ("low", "high"):
        raise ConfigError(f"contact.rail must be low or high, got {k.rail!r}")
    if not (0 < k.tolerance < 1):
        raise ConfigError(f"contact.tolerance must lie in (0, 1), got {k.tolerance}")
    if not (1 <= k.workers <= 64):
        raise ConfigError("contact.workers must lie between 1 and 64")
    if not (c.wear.coefficient >= 0 and c.wear.hardness > 0):
        raise ConfigError("wear needs coefficient >= 0 and hardness > 0")
    m = c.mesh
    if not (m.dx > 0 and m.du > 0 and m.nu >= 2):
        raise ConfigError("mesh needs dx, du > 0 and nu >= 2")
    ratio = m.dx / k.element_size
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6:
        raise ConfigError("rail mesh dx must be a whole multiple of the contact element size (not smaller): "
                          "other ratios leave a mesh-scale ripple in the mapped wear")
    if not all(math.isfinite(v) for v in (m.dx, m.du, m.u_min, m.ramp_length, m.transition_length)):
        raise ConfigError("mesh values must be finite")
