"""One contact problem described in a TOML file (``corrsim contact solve CASE.toml``).

Schema (SI units)::

    [material]   shear_modulus (Pa), poisson_ratio (-)
    [friction]   coefficient (-)                      required by method "fastsim"
    [geometry]   semi_axes = [a, b] (m)  or  curvatures = [A, B] (1/m, h = A x^2 + B y^2)
    [load]       normal_force (N)
    [kinematics] creepages = [xi, eta, phi]  (-, -, 1/m)  required by "linear" and "fastsim"
    [solver]     method = "hertz" | "linear" | "fastsim", grid = [nx, ny], traction_bound = "parabolic" | "elliptic"

Kalker's variational method (``method = "kalker"``):

    [solver]     mode = "normal" | "shift" | "steady" | "transient", element_size = [dx, dy] (m),
                 potential_area = [x_min, x_max, y_min, y_max] (m, default 1.25 x the Hertz semi-axes),
                 tolerance (relative, default 1e-8), spin_offset (the spin term's lateral offset as a
                 fraction of the rolling step, CONTACT's FACPHI; default in docs/kalker.md)
    [geometry]   undeformed_distance = "file.npz" (arrays x (nx,), y (ny,) uniformly spaced, h (nx, ny), m)
                 instead of semi_axes / curvatures, for non-Hertzian cases
    [load]       tangential_force = [fx, fy] (N) instead of creepages (shift: the rigid shift is found)
    [kinematics] creepages, speed (m/s; frictional power and slip velocity), steps (transient, default
                 three patch lengths)

Unknown sections or keys, missing sections and non-physical values raise :class:`ConfigError`: a shear modulus
outside 1-1000 GPa, a Poisson ratio outside [0, 0.5), a normal force outside 1 N - 10 MN, curvatures outside
0.01-1e4 1/m, and semi-axes (given, or of the Hertz ellipse the curvatures give) outside 1 um - 0.5 m or with a
ratio above 1000 (the bases are given where the ranges are defined).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from contact import hertz_from_curvatures
from contact.errors import InputError
from contact.friction import friction_problem
from contact.kalker import SPIN_OFFSET

from corrsim.errors import ConfigError
from corrsim.study.values import finite_number


METHODS = ("hertz", "linear", "fastsim", "kalker")
# Physical ranges of a case (SI units):
# a shear modulus within 1 GPa - 1000 GPa: from engineering polymers (about 1 GPa) through aluminium (26 GPa) and
# wheel and rail steels (79-82 GPa) to diamond (about 0.5 TPa), the stiffest solid; outside, no body of a rolling
# contact (and beyond it the elastic formulas overflow)
SHEAR_MODULUS_RANGE = (1.0e9, 1.0e12)          # Pa
# a wheel-rail normal force within 1 N - 10 MN: static wheel loads are 20-175 kN (metro to 35 t axles) and dynamic
# peaks (a wheel flat, a rail joint) a few times that; 10 MN is some 50 times the largest, 1 N a laboratory
# rig's lightest load
NORMAL_FORCE_RANGE = (1.0, 1.0e7)               # N
# curvatures A, B of h = A x^2 + B y^2 within 0.01 - 1e4 1/m: half the relative curvature of two bodies, from a
# near-conformal worn contact (relative radius 50 m) to an edge of 0.05 mm radius; a wheel on a rail has A of
# 0.8-1.7 1/m (rolling radii 0.3-0.6 m) and B of 1-100 1/m (crown R300 to gauge corner R13 and flange root)
CURVATURE_RANGE = (1.0e-2, 1.0e4)               # 1/m
# Hertz semi-axes (given or following from the curvatures) within 1 um - 0.5 m, their ratio at most 1000
SEMI_AXIS_RANGE = (1.0e-6, 0.5)                 # m
MAX_SEMI_AXIS_RATIO = 1.0e3
KALKER_MODES = ("normal", "shift", "steady", "transient")
MAX_GRID = 2000

_SCHEMA = {
    "material": {"shear_modulus", "poisson_ratio"},
    "friction": {"coefficient"},
    "geometry": {"semi_axes", "curvatures", "undeformed_distance"},
    "load": {"normal_force", "tangential_force"},
    "kinematics": {"creepages", "speed", "steps"},
    "solver": {"method", "grid", "traction_bound", "mode", "element_size", "potential_area", "tolerance",
               "spin_offset"},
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
    mode: str = "steady"
    element_size: tuple | None = None
    potential_area: tuple | None = None
    tolerance: float = 1e-8
    undeformed_distance: str | None = None
    tangential_force: tuple | None = None
    speed: float | None = None
    steps: int | None = None
    spin_offset: float = SPIN_OFFSET
    wheel_rail: dict | None = None          # a wheel-rail case from profiles (corrsim.cases.wheel_rail_case)


def _number(value, where: str) -> float:
    return finite_number(value, where)


def _vector(value, n: int, where: str) -> tuple:
    if not isinstance(value, list) or len(value) != n:
        raise ConfigError(f"{where} must be a list of {n} numbers, got {value!r}")
    return tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(value))


def _semi_axes_in_range(semi) -> bool:
    """Semi-axes (m) within :data:`SEMI_AXIS_RANGE` and their ratio at most :data:`MAX_SEMI_AXIS_RATIO`."""
    return (all(SEMI_AXIS_RANGE[0] <= v <= SEMI_AXIS_RANGE[1] for v in semi)
            and max(semi) / min(semi) <= MAX_SEMI_AXIS_RATIO)


def parse_case(data: dict, source: str = "case") -> ContactCase:
    """Validate a case's tables (see the module docstring); a ``[geometry]`` with ``wheel`` and ``rail`` is a
    wheel-rail case (:mod:`corrsim.cases.wheel_rail_case`)."""
    geometry = data.get("geometry") if isinstance(data, dict) else None
    if isinstance(geometry, dict) and ("wheel" in geometry or "rail" in geometry):
        return _parse_wheel_rail_case(data, source)
    return _parse_case(data, source)


WHEEL_RAIL_SCHEMA = {"material": {"shear_modulus", "poisson_ratio"}, "friction": {"coefficient"},
                     "geometry": None, "load": {"vertical_force", "normal_force"},
                     "kinematics": {"creepages", "speed", "angular_velocity", "lateral_velocity"},
                     "solver": {"method", "mode", "element_size", "tolerance", "spin_offset", "half_length",
                                "half_width"}}


def _parse_wheel_rail_case(data: dict, source: str) -> ContactCase:
    from corrsim.cases.wheel_rail_case import parse_wheel_rail

    for section, body in data.items():
        if section not in WHEEL_RAIL_SCHEMA or not isinstance(body, dict):
            raise ConfigError(f"{source}: unknown section [{section}] of a wheel-rail case (known: "
                              f"{', '.join(WHEEL_RAIL_SCHEMA)})")
        known = WHEEL_RAIL_SCHEMA[section]
        if known is not None and set(body) - known:
            raise ConfigError(f"{source}: unknown key(s) {section}.{', '.join(sorted(set(body) - known))} of a "
                              f"wheel-rail case (known: {', '.join(sorted(known))})")

    solver = data.get("solver", {})
    if not isinstance(solver, dict) or solver.get("method") != "kalker" or solver.get("mode", "steady") != "steady":
        raise ConfigError(f"{source}: a wheel-rail case solves steady rolling: solver.method = \"kalker\", "
                          "mode = \"steady\"")
    # material, friction and the solver's grid settings checked as for any Kalker case, on a stand-in geometry
    kinematics = {k: v for k, v in data.get("kinematics", {}).items() if k == "creepages"}
    stand_in = {**{k: v for k, v in data.items() if k in ("material", "friction")},
                "geometry": {"semi_axes": [0.005, 0.005]}, "load": {"normal_force": 1.0},
                "kinematics": kinematics or {"creepages": [0.0, 0.0, 0.0]},
                "solver": {k: v for k, v in solver.items() if k not in ("half_length", "half_width")}}
    base = _parse_case(stand_in, source)
    wr = parse_wheel_rail(data, source)
    return replace(base, semi_axes=None, creepages=tuple(kinematics["creepages"]) if kinematics else None,
                   normal_force=wr["force"], wheel_rail=wr)


def _parse_case(data: dict, source: str = "case") -> ContactCase:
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
    if not SHEAR_MODULUS_RANGE[0] <= g <= SHEAR_MODULUS_RANGE[1]:
        raise ConfigError(f"{source}: material.shear_modulus must lie between 1 GPa and 1000 GPa (engineering "
                          f"polymers to diamond; steel 82 GPa), got {g:g} Pa")
    if not 0.0 <= nu < 0.5:
        raise ConfigError(f"{source}: material.poisson_ratio must satisfy 0 <= nu < 0.5, got {nu}")
    if "normal_force" not in load:
        raise ConfigError(f"{source}: missing key 'normal_force' in [load]")
    n = _number(load["normal_force"], "load.normal_force")
    if n <= 0:
        raise ConfigError(f"{source}: load.normal_force must be positive, got {n} N")
    if not NORMAL_FORCE_RANGE[0] <= n <= NORMAL_FORCE_RANGE[1]:
        raise ConfigError(f"{source}: load.normal_force must lie between 1 N and 10 MN (wheel loads are 20-175 kN), "
                          f"got {n:g} N")
    method = solver.get("method")
    if method not in METHODS:
        raise ConfigError(f"{source}: solver.method must be one of {', '.join(METHODS)}, got {method!r}")
    given = [k for k in ("semi_axes", "curvatures", "undeformed_distance") if k in geo]
    if len(given) != 1:
        raise ConfigError(f"{source}: [geometry] needs exactly one of semi_axes, curvatures"
                          + (" or undeformed_distance" if method == "kalker" else ""))
    semi = curv = hfile = None
    if "undeformed_distance" in geo:
        if method != "kalker":
            raise ConfigError(f"{source}: geometry.undeformed_distance needs method 'kalker'")
        hfile = geo["undeformed_distance"]
        if not isinstance(hfile, str):
            raise ConfigError(f"{source}: geometry.undeformed_distance must be a file name")
    elif "semi_axes" in geo:
        semi = _vector(geo["semi_axes"], 2, "geometry.semi_axes")
        if not _semi_axes_in_range(semi):
            raise ConfigError(f"{source}: geometry.semi_axes must lie between 1e-6 and 0.5 m with a ratio "
                              f"below 1000, got {list(semi)} m")
    else:
        curv = _vector(geo["curvatures"], 2, "geometry.curvatures")
        if not all(CURVATURE_RANGE[0] <= v <= CURVATURE_RANGE[1] for v in curv):
            raise ConfigError(f"{source}: geometry.curvatures must lie between 0.01 and 10000 1/m (a near-conformal "
                              f"contact to a 0.05 mm edge), got {list(curv)} 1/m")
        # after everything: the ellipse these curvatures give under this load and material
        try:
            ellipse = hertz_from_curvatures(*curv, n, g, nu).semi_axes
        except InputError as exc:
            raise ConfigError(f"{source}: {exc}") from None
        if not _semi_axes_in_range(ellipse):
            raise ConfigError(f"{source}: the Hertz semi-axes of geometry.curvatures {list(curv)} 1/m under "
                              f"{n:g} N are {[float(f'{v:.3g}') for v in ellipse]} m: they must lie between 1e-6 and "
                              "0.5 m with a ratio below 1000")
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
    kin = data.get("kinematics", {})
    creep = mu = tforce = speed = steps = None
    mode = solver.get("mode", "steady")
    if method == "kalker" and mode not in KALKER_MODES:
        raise ConfigError(f"{source}: solver.mode must be one of {', '.join(KALKER_MODES)}, got {mode!r}")
    if method != "kalker":
        for key in ("mode", "element_size", "potential_area", "tolerance", "spin_offset"):
            if key in solver:
                raise ConfigError(f"{source}: solver.{key} applies to method 'kalker' only")
    else:
        for key in ("grid", "traction_bound"):
            if key in solver:
                raise ConfigError(f"{source}: solver.{key} applies to method 'fastsim' only (kalker uses element_size)")
    if "steps" in kin and not (method == "kalker" and mode == "transient"):
        raise ConfigError(f"{source}: kinematics.steps applies to mode 'transient' only")
    if method == "kalker" and mode == "shift":
        if "creepages" in kin:
            raise ConfigError(f"{source}: mode 'shift' (no rolling) takes load.tangential_force, not creepages")
        if "tangential_force" not in load:
            raise ConfigError(f"{source}: mode 'shift' needs load.tangential_force = [fx, fy] (N)")
    if "tangential_force" in load:
        if method != "kalker" or mode not in ("shift", "steady", "transient"):
            raise ConfigError(f"{source}: load.tangential_force needs method 'kalker' with a tangential mode")
        tforce = _vector(load["tangential_force"], 2, "load.tangential_force")
    needs_creep = method in ("linear", "fastsim") or (method == "kalker" and mode in ("steady", "transient")
                                                      and tforce is None)
    if needs_creep and "creepages" not in kin:
        raise ConfigError(f"{source}: method {method!r} needs [kinematics] creepages = [xi, eta, phi]")
    if "creepages" in kin:
        creep = _vector(kin["creepages"], 3, "kinematics.creepages")
        if max(abs(creep[0]), abs(creep[1])) > 1.0 or abs(creep[2]) > 1e4:
            raise ConfigError(f"{source}: kinematics.creepages out of range (|xi|, |eta| <= 1, |phi| <= 1e4 1/m), "
                              f"got {list(creep)}")
    if "speed" in kin:
        speed = _number(kin["speed"], "kinematics.speed")
        if speed <= 0:
            raise ConfigError(f"{source}: kinematics.speed must be positive, got {speed} m/s")
    if "steps" in kin:
        st = _number(kin["steps"], "kinematics.steps")
        if st != int(st) or not 1 <= st <= 100000:
            raise ConfigError(f"{source}: kinematics.steps must be an integer from 1 to 100000, got {kin['steps']!r}")
        steps = int(st)
    if method == "fastsim" or (method == "kalker" and mode != "normal"):
        if "coefficient" not in data.get("friction", {}):
            raise ConfigError(f"{source}: method {method!r} needs [friction] coefficient")
    if "coefficient" in data.get("friction", {}):
        mu = _number(data["friction"]["coefficient"], "friction.coefficient")
        problem = friction_problem(mu, "friction.coefficient")      # 0: a frictionless case
        if problem:
            raise ConfigError(f"{source}: {problem}")
    element = area = None
    tol = 1e-8
    spin_offset = SPIN_OFFSET
    if method == "kalker":
        if "element_size" not in solver:
            raise ConfigError(f"{source}: method 'kalker' needs solver.element_size = [dx, dy] (m)")
        element = _vector(solver["element_size"], 2, "solver.element_size")
        if not all(1e-6 <= v <= 0.1 for v in element):
            raise ConfigError(f"{source}: solver.element_size must lie between 1e-6 and 0.1 m, got {list(element)}")
        if "potential_area" in solver:
            area = _vector(solver["potential_area"], 4, "solver.potential_area")
            if not (area[1] > area[0] and area[3] > area[2]):
                raise ConfigError(f"{source}: solver.potential_area must be [x_min, x_max, y_min, y_max] "
                                  "with max > min")
        if "tolerance" in solver:
            tol = _number(solver["tolerance"], "solver.tolerance")
            if not 1e-14 <= tol <= 1e-2:
                raise ConfigError(f"{source}: solver.tolerance must lie between 1e-14 and 1e-2, got {tol}")
        if "spin_offset" in solver:
            spin_offset = _number(solver["spin_offset"], "solver.spin_offset")
            if not -1 <= spin_offset <= 1:
                raise ConfigError(f"{source}: solver.spin_offset must lie between -1 and 1 (a fraction of the "
                                  f"rolling step), got {spin_offset}")
    return ContactCase(g, nu, n, method, semi, curv, mu, creep, grid, bound, mode, element, area, tol, hfile,
                       tforce, speed, steps, spin_offset)


def load_case(path) -> ContactCase:
    """Read and validate a CASE.toml file."""
    from contact.files import read_input_text

    from corrsim.study.toml_io import parse_toml

    path = Path(path)
    text = read_input_text(path, "contact case", "config", ConfigError)
    try:
        data = parse_toml(text)
    except ConfigError as exc:
        raise ConfigError(f"{path.name}: malformed TOML: {exc}") from None
    geometry = data.get("geometry")
    if isinstance(geometry, dict):
        from corrsim.study.values import is_builtin_profile

        for key in ("wheel", "rail"):          # profile files are taken from the case file's folder
            value = geometry.get(key)
            if isinstance(value, str) and not is_builtin_profile(value) and not Path(value).is_absolute():
                geometry[key] = str(path.parent / value)
    case = parse_case(data, path.name)
    if case.undeformed_distance is not None:
        # relative file names are taken from the case file's folder
        hpath = Path(case.undeformed_distance)
        if not hpath.is_absolute():
            hpath = path.parent / hpath
        case = replace(case, undeformed_distance=str(hpath))
    return case


def load_undeformed_distance(path: str):
    """x (nx,), y (ny,), h (nx, ny) from an .npz file, checked: uniform spacing, matching shapes, finite."""
    from contact.files import read_npz

    if not str(path).lower().endswith(".npz"):
        raise ConfigError(f"{Path(path).name}: not an .npz archive with arrays x, y, h")
    z = read_npz(path, "undeformed distance", ConfigError)
    missing = [k for k in ("x", "y", "h") if k not in z]
    if missing:
        raise ConfigError(f"{Path(path).name}: missing array(s) {', '.join(missing)} (need x, y, h)")
    arrays = [z[k] for k in ("x", "y", "h")]
    for name, a in zip("xyh", arrays):
        if not np.issubdtype(a.dtype, np.floating) and not np.issubdtype(a.dtype, np.integer):
            raise ConfigError(f"{Path(path).name}: array {name} must hold real numbers, got {a.dtype}")
    x, y, h = (np.asarray(a, dtype=float) for a in arrays)
    if x.ndim != 1 or y.ndim != 1 or x.size < 2 or y.size < 2:
        raise ConfigError(f"{Path(path).name}: x and y must be 1-D arrays of at least 2 element centres")
    if h.shape != (x.size, y.size):
        raise ConfigError(f"{Path(path).name}: h has shape {h.shape}, expected ({x.size}, {y.size}) from x and y")
    for name, v in (("x", x), ("y", y), ("h", h)):
        if not np.all(np.isfinite(v)):
            raise ConfigError(f"{Path(path).name}: {name} contains NaN or infinite values")
    dx, dy = np.diff(x), np.diff(y)
    if np.any(dx <= 0) or np.any(dy <= 0) or np.ptp(dx) > 1e-6 * dx[0] or np.ptp(dy) > 1e-6 * dy[0]:
        raise ConfigError(f"{Path(path).name}: x and y must be increasing with uniform spacing")
    return x, y, h
