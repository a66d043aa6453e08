"""The ``[[traffic]]`` classes of a study: a mix of vehicle classes by share, each optionally spread over a
distribution of one input (quadrature or sampling), and the config of one class.
"""

from __future__ import annotations

import unicodedata

from corrsim.errors import ConfigError
from corrsim.study.schema import TrafficClass
from corrsim.study.values import DISTRIBUTION_KEYS, scalar_value, TRAFFIC_KEYS, vehicle_config


def distribution_points(table: dict, where: str) -> list:
    """(value, weight) pairs of a ``[traffic.distribution]`` table, weights summing to 1.

    ``kind`` "normal" (``mean``, ``std``), "uniform" (``low``, ``high``) or "table" (``values`` with optional
    ``weights``); ``method`` "quadrature" (Gauss-Hermite for normal, Gauss-Legendre for uniform, with ``points``
    nodes: exact for polynomials of degree 2 points - 1 in the parameter) or "sampling" (``points`` seeded
    random draws of equal weight, ``seed``). A table is used as it is."""
    import numpy as np

    unknown = [k for k in table if k not in DISTRIBUTION_KEYS]
    if unknown:
        raise ConfigError(f"unknown key {where}.{unknown[0]} (known: {', '.join(DISTRIBUTION_KEYS)})")
    kind = scalar_value(str, table.get("kind", "normal"), f"{where}.kind")
    method = scalar_value(str, table.get("method", "quadrature"), f"{where}.method")
    points = scalar_value(int, table.get("points", 3), f"{where}.points")
    if not 1 <= points <= 20:
        raise ConfigError(f"{where}.points must lie between 1 and 20, got {points}")
    if method not in ("quadrature", "sampling"):
        raise ConfigError(f"{where}.method must be quadrature or sampling, got {method!r}")
    seed = scalar_value(int, table.get("seed", 0), f"{where}.seed")
    if seed < 0:
        raise ConfigError(f"{where}.seed must be a non-negative integer, got {seed}")
    if kind == "normal":
        mean = scalar_value(float, table.get("mean"), f"{where}.mean")
        std = scalar_value(float, table.get("std"), f"{where}.std")
        if not std > 0:
            raise ConfigError(f"{where}.std must be positive (a spread), got {std}")
        if method == "quadrature":
            x, w = np.polynomial.hermite_e.hermegauss(points)          # weight exp(-x^2 / 2)
            return [(mean + std * float(a), float(b / w.sum())) for a, b in zip(x, w)]
        return [(float(v), 1.0 / points) for v in np.random.default_rng(seed).normal(mean, std, points)]
    if kind == "uniform":
        low = scalar_value(float, table.get("low"), f"{where}.low")
        high = scalar_value(float, table.get("high"), f"{where}.high")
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
        values = [scalar_value(float, v, f"{where}.values[{k}]") for k, v in enumerate(values)]
        weights = table.get("weights", [1.0] * len(values))
        if not isinstance(weights, list) or len(weights) != len(values):
            raise ConfigError(f"{where}.weights must list one weight per value")
        weights = [scalar_value(float, v, f"{where}.weights[{k}]") for k, v in enumerate(weights)]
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
    parameter = scalar_value(str, dist.get("parameter", ""), f"{where}.parameter")
    if parameter not in ("speed", "friction") and not parameter.startswith("vehicle."):
        raise ConfigError(f"{where}.parameter must be speed, friction or vehicle.<key>, got {parameter!r}")
    if parameter == "vehicle.flexible_wheelsets":
        raise ConfigError(f"{where}.parameter: vehicle.flexible_wheelsets lists wheelset numbers, not a quantity "
                          "to distribute; give the class's flexible wheelsets in its [traffic.vehicle] table")
    points = distribution_points(dist, where)
    base = {key: v for key, v in table.items() if key != "distribution"}
    if not isinstance(base.get("vehicle", {}), dict):
        raise ConfigError(f"traffic[{k}].vehicle must be a table of the model's parameters")
    name = scalar_value(str, base.get("name", f"class{k}"), f"traffic[{k}].name")
    share = scalar_value(float, base["share"], f"traffic[{k}].share") if "share" in base else None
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
    unknown = [key for key in table if key not in TRAFFIC_KEYS]
    if unknown:
        raise ConfigError(f"unknown key {where}.{unknown[0]} (known: {', '.join(TRAFFIC_KEYS)})")
    if "share" not in table:
        raise ConfigError(f"{where} needs a share (of the passages)")
    share = scalar_value(float, table["share"], f"{where}.share")
    if not share > 0:
        raise ConfigError(f"{where}.share must be positive, got {share}")
    name = scalar_value(str, table.get("name", f"class{k}"), f"{where}.name")
    if not name or not name.replace("_", "").replace("-", "").isalnum():
        raise ConfigError(f"{where}.name must be letters, digits, - or _, got {name!r}")
    problem = directory_name_problem(name, TRAFFIC_DIRECTORY_PREFIX)
    if problem:
        raise ConfigError(f"{where}.name {problem} (a class's name names its directories in the run directory)")
    values = {}
    for key, kind in (("model", str), ("speed", float), ("friction", float), ("wheel", str)):
        if key in table:
            values[key] = scalar_value(kind, table[key], f"{where}.{key}")
    vehicle = table.get("vehicle", {})
    if not isinstance(vehicle, dict):
        raise ConfigError(f"{where}.vehicle must be a table of the model's parameters")
    # its flexible wheelsets as [vehicle]'s, for this class's vehicle (which may be another model)
    parsed = vehicle_config(vehicle, f"{where}.vehicle")
    flexible = parsed.flexible_wheelsets if "flexible_wheelsets" in vehicle else None
    if flexible and any(w < 1 for w in flexible):
        raise ConfigError(f"{where}.vehicle.flexible_wheelsets must list wheelset numbers from 1")
    return TrafficClass(name, share, vehicle=parsed.parameters, flexible_wheelsets=flexible, **values)


# A name that becomes a directory name: a traffic class's (``traffic/<name>`` and, during an iteration,
# ``dynamics_<name>`` in the run directory, :mod:`corrsim.run.iterate`) and a sweep's run (``OUT/<label>``,
# :mod:`corrsim.studies.sweep`). ext4, XFS, btrfs, ZFS and APFS allow 255 bytes in one name (NTFS 255 UTF-16 units,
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


def traffic_classes(values) -> tuple:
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
