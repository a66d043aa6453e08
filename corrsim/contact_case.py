"""One contact problem described in a TOML file (``corrsim contact solve CASE.toml``).

Schema (SI units)::

    [material]   shear_modulus (Pa), poisson_ratio (-)
    [friction]   coefficient (-)                      required by method "fastsim"
    [geometry]   semi_axes = [a, b] (m)  or  curvatures = [A, B] (1/m, h = A x^2 + B y^2)
    [load]       normal_force (N)
    [kinematics] creepages = [xi, eta, phi]  (-, -, 1/m)  required by "linear" and "fastsim"
    [solver]     method = "hertz" | "linear" | "fastsim", grid = [nx, ny], traction_bound = "parabolic" | "elliptic"

Unknown sections or keys, missing sections and non-physical values raise :class:`ConfigError`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from contact import fastsim, hertz_from_curvatures, hertz_from_semi_axes, linear_creep_forces
from contact.errors import InputError

from .errors import ConfigError

METHODS = ("hertz", "linear", "fastsim")
MAX_GRID = 2000

_SCHEMA = {
    "material": {"shear_modulus", "poisson_ratio"},
    "friction": {"coefficient"},
    "geometry": {"semi_axes", "curvatures"},
    "load": {"normal_force"},
    "kinematics": {"creepages"},
    "solver": {"method", "grid", "traction_bound"},
}
_REQUIRED = ("material", "geometry", "load", "solver")


@dataclass(frozen=True)
class ContactCase:
    """A validated contact problem."""

    shear_modulus: float
    poisson_ratio: float
    normal_force: float
    method: str
    semi_axes: tuple | None = None
    curvatures: tuple | None = None
    friction: float | None = None
    creepages: tuple | None = None
    grid: tuple = (40, 40)
    traction_bound: str = "parabolic"


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where} must be a number, got {value!r}")
    try:
        value = float(value)
    except OverflowError:
        raise ConfigError(f"{where} is too large") from None
    if not math.isfinite(value):
        raise ConfigError(f"{where} must be finite, got {value}")
    return value


def _vector(value, n: int, where: str) -> tuple:
    if not isinstance(value, list) or len(value) != n:
        raise ConfigError(f"{where} must be a list of {n} numbers, got {value!r}")
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))


def parse_case(data: dict, source: str = "case") -> ContactCase:
    """Validate a parsed TOML mapping into a :class:`ContactCase`."""
    for section, body in data.items():
        if section not in _SCHEMA:
            raise ConfigError(f"{source}: unknown section [{section}] (known: {', '.join(_SCHEMA)})")
        if not isinstance(body, dict):
            raise ConfigError(f"{source}: [{section}] must be a table")
        for key in body:
            if key not in _SCHEMA[section]:
                raise ConfigError(f"{source}: unknown key {key!r} in [{section}] "
                                  f"(known: {', '.join(sorted(_SCHEMA[section]))})")
    for section in _REQUIRED:
        if section not in data:
            raise ConfigError(f"{source}: missing section [{section}]")
    mat, geo, load, solver = (data[s] for s in _REQUIRED)
    for key in ("shear_modulus", "poisson_ratio"):
        if key not in mat:
            raise ConfigError(f"{source}: missing key {key!r} in [material]")
    g = _number(mat["shear_modulus"], "material.shear_modulus")
    nu = _number(mat["poisson_ratio"], "material.poisson_ratio")
    if g <= 0:
        raise ConfigError(f"{source}: material.shear_modulus must be positive, got {g}")
    if not 0.0 <= nu < 0.5:
        raise ConfigError(f"{source}: material.poisson_ratio must satisfy 0 <= nu < 0.5, got {nu}")
    if "normal_force" not in load:
        raise ConfigError(f"{source}: missing key 'normal_force' in [load]")
    n = _number(load["normal_force"], "load.normal_force")
    if n <= 0:
        raise ConfigError(f"{source}: load.normal_force must be positive, got {n} N")
    if ("semi_axes" in geo) == ("curvatures" in geo):
        raise ConfigError(f"{source}: [geometry] needs exactly one of semi_axes or curvatures")
    semi = curv = None
    if "semi_axes" in geo:
        semi = _vector(geo["semi_axes"], 2, "geometry.semi_axes")
        if not all(1e-6 <= v <= 0.5 for v in semi) or max(semi) / min(semi) > 1e3:
            raise ConfigError(f"{source}: geometry.semi_axes must lie between 1e-6 and 0.5 m with a ratio "
                              f"below 1000, got {list(semi)} m")
    else:
        curv = _vector(geo["curvatures"], 2, "geometry.curvatures")
        if not all(1e-3 <= v <= 1e7 for v in curv):
            raise ConfigError(f"{source}: geometry.curvatures must lie between 1e-3 and 1e7 1/m, "
                              f"got {list(curv)} 1/m")
    method = solver.get("method")
    if method not in METHODS:
        raise ConfigError(f"{source}: solver.method must be one of {', '.join(METHODS)}, got {method!r}")
    grid = (40, 40)
    if "grid" in solver:
        grid_v = _vector(solver["grid"], 2, "solver.grid")
        if any(not 1 <= v <= MAX_GRID or v != int(v) for v in grid_v):
            raise ConfigError(f"{source}: solver.grid must be two integers from 1 to {MAX_GRID}, "
                              f"got {solver['grid']!r}")
        grid = (int(grid_v[0]), int(grid_v[1]))
    bound = solver.get("traction_bound", "parabolic")
    if bound not in ("parabolic", "elliptic"):
        raise ConfigError(f"{source}: solver.traction_bound must be 'parabolic' or 'elliptic', got {bound!r}")
    creep = mu = None
    if method in ("linear", "fastsim"):
        if "creepages" not in data.get("kinematics", {}):
            raise ConfigError(f"{source}: method {method!r} needs [kinematics] creepages = [xi, eta, phi]")
        creep = _vector(data["kinematics"]["creepages"], 3, "kinematics.creepages")
        if max(abs(creep[0]), abs(creep[1])) > 1.0 or abs(creep[2]) > 1e4:
            raise ConfigError(f"{source}: kinematics.creepages out of range (|xi|, |eta| <= 1, |phi| <= 1e4 1/m), "
                              f"got {list(creep)}")
    if method == "fastsim":
        if "coefficient" not in data.get("friction", {}):
            raise ConfigError(f"{source}: method 'fastsim' needs [friction] coefficient")
        mu = _number(data["friction"]["coefficient"], "friction.coefficient")
        if mu < 0:
            raise ConfigError(f"{source}: friction.coefficient must be >= 0, got {mu}")
    return ContactCase(g, nu, n, method, semi, curv, mu, creep, grid, bound)


def load_case(path) -> ContactCase:
    """Read and validate a CASE.toml file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read {path}: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{path.name}: not a UTF-8 text file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path.name}: malformed TOML: {exc}") from None
    return parse_case(data, path.name)


def solve_case(case: ContactCase) -> dict:
    """Solve a :class:`ContactCase`; returns the result as a JSON-ready dict (SI units).

    Keys: method, normal_force, fx, fy, mz, semi_axes, curvatures, max_pressure, approach, n_contact,
    n_adhesion, n_slip (None where a method does not define them).
    """
    try:
        if case.curvatures is not None:
            hz = hertz_from_curvatures(*case.curvatures, case.normal_force, case.shear_modulus, case.poisson_ratio)
        else:
            hz = hertz_from_semi_axes(*case.semi_axes, case.normal_force, case.shear_modulus, case.poisson_ratio)
    except InputError as exc:
        raise ConfigError(str(exc)) from None
    a, b = (float(v) for v in hz.semi_axes)
    out = {"method": case.method, "normal_force": case.normal_force, "fx": None, "fy": None, "mz": None,
           "semi_axes": [a, b], "curvatures": [float(v) for v in hz.curvatures],
           "max_pressure": float(hz.max_pressure), "approach": float(hz.approach),
           "n_contact": None, "n_adhesion": None, "n_slip": None}
    if case.method == "linear":
        lin = linear_creep_forces(a, b, case.creepages, case.shear_modulus, case.poisson_ratio)
        out.update(fx=lin.fx, fy=lin.fy, mz=lin.mz)
    elif case.method == "fastsim":
        res = fastsim(a, b, case.normal_force, case.creepages, case.friction, case.shear_modulus,
                      case.poisson_ratio, case.grid, case.traction_bound)
        out.update(fx=res.fx, fy=res.fy, mz=res.mz, n_contact=res.n_contact, n_adhesion=res.n_adhesion,
                   n_slip=res.n_slip, traction_bound=res.traction_bound)
    bad = [k for k, v in out.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        raise ConfigError(f"the case gives non-finite {', '.join(bad)}; check its inputs")
    return out


def solve_case_file(path) -> dict:
    """Load, validate and solve a CASE.toml file."""
    return solve_case(load_case(path))
