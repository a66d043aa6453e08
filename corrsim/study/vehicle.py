"""The vehicle model of a study: a model named by a file, a module or an entry point, loaded (it is Python code
that runs: only name models you trust), its ``PARAMETERS`` merged with the study's overrides and checked against the
model's ``PARAMETER_RANGES``, and the vehicle of a run directory read back as plain data (no model runs)."""

from __future__ import annotations

import importlib
import importlib.util
import math
import os
from pathlib import Path

from contact.errors import InputError

from corrsim.errors import ConfigError


# --------------------------------------------------------------------------------------- vehicle models
def load_vehicle_module(spec: str):
    """A vehicle module from a file path, a dotted module name or an entry point of group ``corrsim.models``.

    A model file is Python code and runs here; a model that fails to load, calls ``sys.exit`` or lacks
    ``build(builder, parameters)`` and a ``PARAMETERS`` dict is refused with a :class:`ConfigError`."""
    if spec.endswith(".py") or os.path.sep in spec:
        path = Path(spec)
        if not path.is_file():
            raise ConfigError(f"vehicle model file not found: {spec}")
        if path.suffix != ".py":
            raise ConfigError(f"vehicle model file {spec}: a model file is Python source ending in .py")
        mod_spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(mod_spec)
        try:
            mod_spec.loader.exec_module(module)
        except (Exception, SystemExit) as exc:  # a broken model file is the user's input
            raise ConfigError(f"vehicle model {spec} failed to load: {_first_line(exc)}") from None
    else:
        module = None
        try:
            from importlib.metadata import entry_points

            for ep in entry_points(group="corrsim.models"):
                if ep.name == spec:
                    module = ep.load()
        except Exception:
            module = None
        if module is None:
            name = {"c20": "models.c20"}.get(spec, spec)
            try:
                module = importlib.import_module(name)
            except ImportError:
                raise ConfigError(f"unknown vehicle model {spec!r} (a .py file, a module name or an entry point)") from None
            except (Exception, SystemExit) as exc:
                raise ConfigError(f"vehicle model {spec} failed to load: {_first_line(exc)}") from None
    if not (callable(getattr(module, "build", None)) and isinstance(getattr(module, "PARAMETERS", None), dict)):
        raise ConfigError(f"vehicle model {spec!r} lacks build(builder, parameters) or a PARAMETERS dict")
    return module


class RecordedVehicle:
    """The vehicle of a study read from a run directory, as its manifest recorded it: plain data, never code.

    ``corrsim report``, ``plan`` and ``validate --reference-run`` read run directories that may come from someone
    else. They need the wheelsets (their number, offsets and which were flexible), not the model, so the model the
    directory's ``config.toml`` names is never imported: a model file or module name planted there cannot run.
    Building dynamics from it is refused."""

    PARAMETERS: dict = {}

    def __init__(self, spec: str):
        self.__name__ = spec

    def build(self, builder, parameters):
        raise ConfigError(f"the vehicle model {self.__name__!r} of a study read from a run directory is not run "
                          "(reading a run directory never runs code); give the model with --model or --config")


def recorded_wheelsets(recorded, where: str):
    """(offsets, flexible flags) from a manifest's ``study`` entry, each checked: a damaged one is refused."""
    offsets = recorded.get("wheelset_offsets") if isinstance(recorded, dict) else None
    flexible = recorded.get("flexible_wheelsets") if isinstance(recorded, dict) else None
    if (not isinstance(offsets, list) or not 1 <= len(offsets) <= 64
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in offsets)
            or not isinstance(flexible, list)
            or not all(isinstance(w, int) and not isinstance(w, bool) and 1 <= w <= len(offsets) for w in flexible)):
        raise ConfigError(f"{where}: its manifest.json does not record the vehicle's wheelsets (wheelset_offsets, "
                          "flexible_wheelsets); the run directory is damaged")
    return tuple(float(x) for x in offsets), tuple(w + 1 in flexible for w in range(len(offsets)))


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _parameter_ranges(module, params: dict, spec: str) -> dict:
    """The model's optional ``PARAMETER_RANGES`` as {name: :class:`corrsim.study.schema.Range`}, each checked: a
    parameter of the model whose default is a number or a list of numbers, and (low, high, unit, basis) or
    (low, high, text) with finite bounds (None: open on that side), low below high."""
    from corrsim.study.schema import Range

    declared = getattr(module, "PARAMETER_RANGES", None)
    if declared is None:
        return {}
    where = f"vehicle model {spec or module.__name__!r}: PARAMETER_RANGES"
    if not isinstance(declared, dict):
        raise ConfigError(f"{where} must be a dict {{name: (low, high, unit, basis)}}")
    out = {}
    for key, entry in declared.items():
        if key not in params:
            raise ConfigError(f"{where} names {key!r}, which is none of its PARAMETERS")
        default = params[key]
        items = default if isinstance(default, (list, tuple)) else [default]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in items):
            raise ConfigError(f"{where}[{key!r}]: its default {default!r} is not a number or a list of numbers")
        if not isinstance(entry, (list, tuple)) or len(entry) not in (3, 4):
            raise ConfigError(f"{where}[{key!r}] must be (low, high, unit, basis) or (low, high, text)")
        low, high = entry[0], entry[1]
        bounds = [b for b in (low, high) if b is not None]
        if not bounds or not all(isinstance(b, (int, float)) and not isinstance(b, bool) and math.isfinite(b)
                                 for b in bounds) or (len(bounds) == 2 and not low < high):
            raise ConfigError(f"{where}[{key!r}]: bounds {low!r}, {high!r} must be finite numbers (or None), low "
                              "below high")
        out[key] = Range(low, high, *(("", entry[2]) if len(entry) == 3 else entry[2:]))
    return out


def merge_vehicle_parameters(module, overrides: dict, spec: str = "") -> dict:
    """The model's PARAMETERS with the ``[vehicle]`` overrides, each checked against the model's keys and the
    type (number, list of the same length, bool, string) of its default, and, where the model declares
    ``PARAMETER_RANGES = {name: (low, high, unit, basis)}`` (or ``(low, high, text)``; None for an open side),
    every value of those parameters, its defaults too, against its physical range. A traffic class's
    overrides pass here too (each class is a study of its own), so a dry run refuses what its run would."""
    params = dict(module.PARAMETERS)
    ranges = _parameter_ranges(module, params, spec)
    for key, value_range in ranges.items():
        problem = value_range.problem(params[key])
        if problem:
            raise ConfigError(f"vehicle model {spec or module.__name__!r}: its default {key}{problem}")
    unknown = [k for k in overrides if k not in params]
    if unknown:
        raise ConfigError(f"vehicle.{unknown[0]}: the model {spec or module.__name__!r} has no such parameter "
                          f"(its parameters: {', '.join(sorted(params))})")
    for key, value in overrides.items():
        default = params[key]
        ok = True
        if isinstance(default, bool):
            ok = isinstance(value, bool)
        elif isinstance(default, (int, float)):
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        elif isinstance(default, (list, tuple)):
            ok = isinstance(value, (list, tuple)) and len(value) == len(default)
            value = tuple(value) if ok and isinstance(default, tuple) else value
        elif isinstance(default, str):
            ok = isinstance(value, str)
        if not ok:
            raise ConfigError(f"vehicle.{key} = {value!r} does not match the model's default {default!r}")
        params[key] = value
        if key in ranges:
            problem = ranges[key].problem(value)
            if problem:
                raise ConfigError(f"vehicle.{key}{problem}")
    return params


def describe_vehicle(module, parameters: dict, spec: str = "", wheel_radius: float = 0.4125):
    """Run the model's ``build`` on a :class:`models.vehicle.VehicleBuilder` (no Exudyn): its description, or
    a :class:`ConfigError` naming the failure."""
    from models.vehicle import VehicleBuilder

    builder = VehicleBuilder(wheel_radius=wheel_radius)
    try:
        module.build(builder, dict(parameters))
    except InputError:
        raise
    except (Exception, SystemExit) as exc:
        raise ConfigError(f"vehicle model {spec or module.__name__!r}: build() failed: {_first_line(exc)}") from None
    if not builder.wheelsets:
        raise ConfigError(f"vehicle model {spec or module.__name__!r} describes no wheelsets")
    return builder


# --------------------------------------------------------------------------------------- profiles
