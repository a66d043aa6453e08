"""Reading the values of a config table: a scalar of its kind, a section's keys into its dataclass, the
``[vehicle]`` table, finite numbers and the built-in profile names.
"""

from __future__ import annotations

import math
from dataclasses import fields, replace

from corrsim.errors import ConfigError
from corrsim.study.schema import Config, VehicleConfig
from corrsim.study.toml_io import encodable


SECTIONS = {f.name: f.type for f in fields(Config)}
SECTION_CLASSES = {f.name: type(getattr(Config(), f.name)) for f in fields(Config) if f.name != "traffic"}
TRAFFIC_KEYS = ("name", "share", "model", "speed", "friction", "wheel", "vehicle", "distribution")
DISTRIBUTION_KEYS = ("parameter", "kind", "mean", "std", "low", "high", "values", "weights", "method", "points",
                      "seed")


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


def scalar_value(kind, value, name: str):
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
        return encodable(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise bad
    number = finite_number(value, name)
    if kind is int:
        if not number.is_integer() or abs(value) > 2**53:
            raise bad
        return int(value)
    return number


def section_config(cls, section: str, values: dict):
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
            out[key] = tuple(scalar_value(item, v, f"{name}[{k}]") for k, v in enumerate(items))
        else:
            out[key] = scalar_value(type(default), value, name)
    return replace(defaults, **out)


def vehicle_config(values: dict, where: str = "vehicle") -> VehicleConfig:
    flexible = values.get("flexible_wheelsets", [])
    flexible = tuple(scalar_value(int, v, f"{where}.flexible_wheelsets[{k}]")
                     for k, v in enumerate(flexible if isinstance(flexible, (list, tuple)) else [flexible]))
    params = []
    for key, value in values.items():
        if key == "flexible_wheelsets":
            continue
        name = f"{where}.{key}"
        if isinstance(value, dict):
            raise ConfigError(f"{name}: a table is not a vehicle parameter value")
        if isinstance(value, (list, tuple)):
            value = tuple(scalar_value(float, v, f"{name}[{k}]") for k, v in enumerate(value))
        elif not isinstance(value, (bool, str)):
            value = scalar_value(float, value, name) if isinstance(value, float) else scalar_value(int, value, name)
        params.append((str(key), value))
    return VehicleConfig(flexible, tuple(sorted(params)))


def is_builtin_profile(name: str) -> bool:
    return name.upper() in BUILTIN_RAILS + BUILTIN_WHEELS
