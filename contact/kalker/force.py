"""A prescribed tangential force (N) instead of creepages or a rigid shift: its check against Coulomb's bound,
Broyden's method that finds the two unknowns (xi, eta, or the rigid shift of a shift problem) giving it, and
the start Jacobians of that method from the linear theory and Mindlin's solution."""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConvergenceError, InputError


def check_tangential_force(tangential_force, normal_force: float, friction: float) -> np.ndarray:
    """The prescribed tangential force (fx, fy) (N) as an array, refused (InputError) unless finite and
    below ``friction`` times ``normal_force`` (N)."""
    fx, fy = (float(v) for v in tangential_force)
    if not (math.isfinite(fx) and math.isfinite(fy)):
        raise InputError("tangential_force must be finite")
    if math.hypot(fx, fy) >= friction * normal_force:
        raise InputError(f"prescribed tangential force {math.hypot(fx, fy):.6g} N is not below mu N = "
                         f"{friction * normal_force:.6g} N")
    return np.array([fx, fy])


def match_force(solve_for, target, x0, jac0, tol_force: float):
    """Find the 2-vector x (creepages xi, eta or a rigid shift (m)) with solve_for(x) forces == target (N, to
    ``tol_force`` N), by Broyden's method from ``x0`` with the start Jacobian ``jac0`` (N per unit of x) and a
    halving line search. ``solve_for(x)`` returns a :class:`contact.kalker.result.KalkerResult`. Returns
    (result, x)."""
    x = np.array(x0, dtype=float)
    res = solve_for(x)
    f = np.array([res.fx, res.fy])
    jac = np.array(jac0, dtype=float)
    for _ in range(60):
        err = f - target
        if np.max(np.abs(err)) <= tol_force:
            return res, x
        step = np.linalg.solve(jac, -err)
        lam = 1.0
        for _ in range(30):
            trial = solve_for(x + lam * step)
            ft = np.array([trial.fx, trial.fy])
            if np.linalg.norm(ft - target) < np.linalg.norm(err) or lam < 1e-6:
                break
            lam *= 0.5
        dx = lam * step
        df = ft - f
        if np.dot(dx, dx) > 0:
            jac = jac + np.outer(df - jac @ dx, dx) / np.dot(dx, dx)  # Broyden update
        x, f, res = x + dx, ft, trial
    raise ConvergenceError("could not match the prescribed tangential force")


def creep_stiffness(p, area: float, shear_modulus: float) -> np.ndarray:
    """Rough dF/d(xi, eta) (N, 2 x 2) of the linear theory for a circle of the same contact area as the
    pressure ``p`` (Pa, (nx, ny)) on elements of ``area`` (m^2), shear modulus G (Pa) (Broyden start)."""
    ab = np.count_nonzero(p > 0) * area / math.pi
    k = -shear_modulus * ab * 4.0  # C11 = C22 of a circle is about 3.4 ... 4.1
    return np.diag([k, k])


def shift_stiffness(p, area: float, shear_modulus: float, poisson_ratio: float) -> np.ndarray:
    """dF/d(shift) (N/m, 2 x 2) of a shift problem at the start: Mindlin's initial stiffness of a circle of the
    same area as the contact of ``p`` (Pa, (nx, ny)), Q = 8 G a / (2 - nu) * shift (Broyden start)."""
    a_eq = math.sqrt(np.count_nonzero(p > 0) * area / math.pi)
    k0 = -8.0 * shear_modulus * a_eq / (2.0 - poisson_ratio)
    return np.diag([k0, k0])
