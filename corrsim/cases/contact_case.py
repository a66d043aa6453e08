"""Solving one contact case (``corrsim contact solve CASE.toml``): the case as :mod:`corrsim.cases.case_file`
reads it, solved by the method it names (Hertz, Kalker's linear theory, FASTSIM or Kalker's variational method),
its result as a dict, the element fields written on request, and the result as lines for a person."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from contact import fastsim, hertz_from_curvatures, hertz_from_semi_axes, linear_creep_forces
from contact.errors import InputError
from contact.kalker import Grid, KalkerSolver, hertz_undeformed_distance

from corrsim.errors import ConfigError
from corrsim.cases.case_file import ContactCase, load_case, load_undeformed_distance


def _solve_kalker(case: ContactCase, out: dict, hertz) -> dict:
    dx, dy = case.element_size
    if case.undeformed_distance is not None:
        x, y, h = load_undeformed_distance(case.undeformed_distance)
        if abs(x[1] - x[0] - dx) > 1e-9 or abs(y[1] - y[0] - dy) > 1e-9:
            raise ConfigError("solver.element_size must equal the spacing of the undeformed distance's x and y")
        grid = Grid(float(x[0]), float(y[0]), dx, dy, x.size, y.size)
    else:
        a, b = hertz.semi_axes
        area = case.potential_area or (-1.25 * a, 1.25 * a, -1.25 * b, 1.25 * b)
        grid = Grid.covering(*area, dx, dy)
        h = hertz_undeformed_distance(grid, *hertz.curvatures)
    solver = KalkerSolver(grid, case.shear_modulus, case.poisson_ratio, case.friction or 0.0, tol=case.tolerance,
                          spin_offset=case.spin_offset)
    creep = case.creepages or (0.0, 0.0, 0.0)
    history = None
    if case.mode == "transient":
        patch = max(1, int(np.count_nonzero(np.any(solver.normal(h, case.normal_force)[0] > 0, axis=1))))
        steps = case.steps or 3 * patch
        run = solver.transient()
        history = []
        for k in range(steps):
            res = run.step(h, case.normal_force, creep, case.tangential_force, speed=case.speed)
            history.append({"step": k + 1, "distance": (k + 1) * grid.dx, "fx": res.fx, "fy": res.fy, "mz": res.mz})
    elif case.mode == "shift":
        res = solver.solve(h, case.normal_force, "shift", tangential_force=case.tangential_force,
                           rigid_shift=None, speed=case.speed)
    else:
        res = solver.solve(h, case.normal_force, case.mode, creep, case.tangential_force, speed=case.speed)
    summary = res.summary()
    out.update(fx=res.fx, fy=res.fy, mz=res.mz, max_pressure=res.max_pressure, approach=res.approach,
               n_contact=res.n_contact, n_adhesion=res.n_adhesion if case.mode != "normal" else None,
               n_slip=res.n_slip if case.mode != "normal" else None, mode=case.mode,
               element_size=[dx, dy], grid=[grid.nx, grid.ny], creepages=summary["creepages"],
               frictional_power=summary["frictional_power"], iterations=summary["iterations"])
    if case.mode == "steady":
        # steady solves that had to march transient steps (the active-set solver did not converge)
        out["fallback"] = int(summary["iterations"].get("fallback", 0))
    if case.mode == "normal":
        out.update(fx=None, fy=None, mz=None)
    if case.mode == "shift":
        out["shift"] = summary["shift"]
    if history is not None:
        out["history"] = history
    out["_result"] = res
    return out


def solve_case(case: ContactCase, keep_result: bool = False) -> dict:
    """Solve a :class:`ContactCase`; returns the result as a JSON-ready dict (SI units).

    Keys: method, normal_force, fx, fy, mz, semi_axes, curvatures, max_pressure, approach, n_contact,
    n_adhesion, n_slip (None where a method does not define them); Kalker cases add mode, shift (shift
    problems), creepages, frictional_power, element_size, grid, iterations and, for transient runs, history.
    With ``keep_result`` the Kalker result object is returned under ``"_result"`` (not JSON).
    """
    out = {"method": case.method, "normal_force": case.normal_force, "fx": None, "fy": None, "mz": None,
           "semi_axes": None, "curvatures": None, "max_pressure": None, "approach": None,
           "n_contact": None, "n_adhesion": None, "n_slip": None}
    hz = None
    if case.wheel_rail is not None:
        from corrsim.cases.wheel_rail_case import solve_wheel_rail

        try:
            return _finish(solve_wheel_rail(case, case.wheel_rail), keep_result)
        except InputError as exc:
            raise ConfigError(str(exc)) from None
    try:
        if case.curvatures is not None:
            hz = hertz_from_curvatures(*case.curvatures, case.normal_force, case.shear_modulus, case.poisson_ratio)
        elif case.semi_axes is not None:
            hz = hertz_from_semi_axes(*case.semi_axes, case.normal_force, case.shear_modulus, case.poisson_ratio)
        if hz is not None:
            a, b = (float(v) for v in hz.semi_axes)
            out.update(semi_axes=[a, b], curvatures=[float(v) for v in hz.curvatures],
                       max_pressure=float(hz.max_pressure), approach=float(hz.approach))
        if case.method == "linear":
            lin = linear_creep_forces(a, b, case.creepages, case.shear_modulus, case.poisson_ratio)
            out.update(fx=lin.fx, fy=lin.fy, mz=lin.mz)
        elif case.method == "fastsim":
            res = fastsim(a, b, case.normal_force, case.creepages, case.friction, case.shear_modulus,
                          case.poisson_ratio, case.grid, case.traction_bound)
            out.update(fx=res.fx, fy=res.fy, mz=res.mz, n_contact=res.n_contact, n_adhesion=res.n_adhesion,
                       n_slip=res.n_slip, traction_bound=res.traction_bound)
        elif case.method == "kalker":
            out = _solve_kalker(case, out, hz)
    except ConfigError:
        raise
    except InputError as exc:
        raise ConfigError(str(exc)) from None
    return _finish(out, keep_result)


def _finish(out: dict, keep_result: bool) -> dict:
    result = out.pop("_result", None)
    bad = [k for k, v in out.items() if isinstance(v, float) and not math.isfinite(v)]
    if bad:
        raise ConfigError(f"the case gives non-finite {', '.join(bad)}; check its inputs")
    if keep_result:
        out["_result"] = result
    return out


def solve_case_file(path, fields=None) -> dict:
    """Load, validate and solve a CASE.toml file; ``fields`` names an .npz file for the element fields
    (Kalker cases), written atomically."""
    case = load_case(path)
    if fields is not None:
        if case.method != "kalker":
            raise ConfigError("--fields needs method 'kalker'")
        if case.wheel_rail is not None:
            raise ConfigError("--fields applies to a single Kalker problem, not to a wheel-rail case (its patches "
                              "are in the JSON output)")
        check_writable(fields)
    out = solve_case(case, keep_result=fields is not None)
    bad = _non_finite(out)
    if bad:
        raise ConfigError(f"{path}: the case gives a non-finite result ({bad}); check its material, load and "
                          "geometry for values out of physical range")
    if fields is not None:
        res = out.pop("_result")
        arrays = dict(res.fields(), x=res.grid.x, y=res.grid.y)
        if res.speed is not None and res.step_length > 0:
            arrays["slip_velocity_x"], arrays["slip_velocity_y"] = res.slip_velocity()
        write_npz_atomic(fields, arrays)
    return out


def _non_finite(value, name: str = "") -> str:
    """The name of the first non-finite number in a result (nested dicts and lists), or ''."""
    if isinstance(value, dict):
        for k, v in value.items():
            if k != "_result":
                found = _non_finite(v, f"{name}.{k}" if name else str(k))
                if found:
                    return found
    elif isinstance(value, (list, tuple, np.ndarray)):
        for i, v in enumerate(value):
            found = _non_finite(v, f"{name}[{i}]")
            if found:
                return found
    elif isinstance(value, (float, np.floating)) and not math.isfinite(value):
        return f"{name} = {value}"
    return ""


def check_writable(path) -> None:
    path = Path(path)
    if path.suffix != ".npz":
        raise ConfigError(f"fields file must end in .npz, got {path.name}")
    if not path.parent.is_dir():
        raise ConfigError(f"folder {path.parent} does not exist")
    if not os.access(path.parent, os.W_OK):
        raise ConfigError(f"folder {path.parent} is not writable")


def write_npz_atomic(path, arrays: dict) -> None:
    """Write arrays to ``path`` (.npz) through a temporary file in the same folder and a rename."""
    from corrsim.store import atomic_write_npz

    path = Path(path)
    check_writable(path)
    try:
        atomic_write_npz(path, **arrays)
    except OSError as exc:
        raise ConfigError(f"cannot write {path}: {exc.strerror or exc}") from None


def format_case_result(res: dict) -> str:
    """A solved case (:func:`solve_case_file`) as lines for a person: forces, patch sizes, element counts."""
    lines = []
    if res.get("wheel_rail"):
        t = res["total_forces"]
        lines.append(f"wheel-rail    left wheel, lateral shift {res['lateral_shift'] * 1e3:g} mm, yaw {res['yaw'] * 1e3:g} "
                     f"mrad, wheelset roll {res['wheelset_roll'] * 1e3:.4f} mrad, {len(res['patches'])} patch(es)")
        lines.append(f"on the rail   vertical {t['vertical']:.6g} N, lateral {t['lateral']:.6g} N, longitudinal "
                     f"{t['longitudinal']:.6g} N")
        for k, q in enumerate(res["patches"], 1):
            lines.append(f"patch {k}       rail u {q['rail_u'] * 1e3:.3f} mm, wheel s {q['wheel_s'] * 1e3:.3f} mm, contact "
                         f"angle {q['contact_angle']:.4f} rad, N {q['normal_force']:.6g} N, Fx {q['fx']:.6g} N, "
                         f"Fs {q['fs']:.6g} N, Mz {q['mz']:.4g} N m, p max {q['max_pressure'] / 1e6:.1f} MPa, "
                         f"area {q['area'] * 1e6:.2f} mm2, {q['n_adhesion']} adhesion / {q['n_slip']} slip elements")
        return "\n".join(lines)
    lines.append(f"method        {res['method']}" + (f" ({res['mode']})" if "mode" in res else ""))
    lines.append(f"normal force  {res['normal_force']:.6g} N")
    if res["semi_axes"] is not None:
        a, b = res["semi_axes"]
        lines.append(f"semi-axes     a = {a * 1e3:.4f} mm, b = {b * 1e3:.4f} mm (Hertz)")
    lines.append(f"max pressure  {res['max_pressure'] / 1e6:.2f} MPa")
    lines.append(f"approach      {res['approach'] * 1e3:.5f} mm")
    if res["fx"] is not None:
        lines.append(f"forces        Fx = {res['fx']:.6g} N, Fy = {res['fy']:.6g} N, Mz = {res['mz']:.6g} N m")
    if "shift" in res:
        lines.append(f"rigid shift   {res['shift'][0] * 1e6:.4f}, {res['shift'][1] * 1e6:.4f} um")
    if res["n_contact"] is not None and res["n_adhesion"] is not None:
        lines.append(f"elements      {res['n_contact']} in contact: {res['n_adhesion']} adhesion, {res['n_slip']} slip")
    elif res["n_contact"] is not None:
        lines.append(f"elements      {res['n_contact']} in contact")
    return "\n".join(lines)
