"""Transient rolling with Kalker's method (a contact-fixed grid moving one element per step), and steady rolling
as the limit of such steps (the steady solver's fallback, counted on the solver where it is taken).

Each step solves the normal problem and the tangential problem with u' the previous step's traction field seen
one element further on (Kalker 1990, ch. 5), through the public step interface of
:class:`contact.kalker.solver.KalkerSolver` (``normal``, ``shifted_displacement``, ``rigid_shift_field``,
``tangential``) and, for a prescribed force, :mod:`contact.kalker.force`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..errors import ConvergenceError, InputError
from .force import check_tangential_force, creep_stiffness, match_force
from .result import KalkerResult

# the solver is passed in (a contact.kalker.solver.KalkerSolver): this module is below it and imports none of it


class TransientRolling:
    """Transient rolling with a contact-fixed grid that moves one element (dq = dx) per step.

    Each :meth:`step` solves the normal problem (force- or approach-controlled) and the tangential problem with
    u' the previous step's traction field seen one element further on (Kalker 1990, ch. 5).
    """

    def __init__(self, solver):
        self.solver = solver
        g = solver.grid
        self.q_prev = np.zeros((2, g.nx, g.ny))
        self.q_before = None          # the traction of the step before the previous one (warm start's trend)
        self.p_prev = None
        self.p_before = None
        self.n_steps = 0
        self.timings = {"normal": 0.0, "tangential": 0.0}  # seconds spent, for benchmarks

    def step(self, h, normal_force: float | None = None, creepages=(0.0, 0.0, 0.0), tangential_force=None,
             approach: float | None = None, speed: float | None = None) -> KalkerResult:
        """One step of travel dq = dx with the undeformed distance h (m) of this step; forces or approach as in
        :meth:`KalkerSolver.normal`, creepages (xi, eta, phi [1/m]) or a tangential force (N, (fx, fy); xi and
        eta are then found, phi kept); ``speed`` (m/s) for the result's power."""
        s = self.solver
        g = s.grid
        t0 = time.perf_counter()
        p, delta, its = s.normal(h, normal_force, approach, warm=self.p_prev)
        t1 = time.perf_counter()
        creep = tuple(float(c) for c in creepages)
        if len(creep) != 3 or not all(math.isfinite(c) for c in creep):
            raise InputError(f"creepages must be three finite numbers, got {creepages}")
        uprev = s.shifted_displacement(self.q_prev, p, self.p_prev)
        # warm start: the previous traction field on the contact-fixed grid (exact in steady state), carried on
        # by its change over the last step (the decaying transient; 3045 -> 2660 sweeps over the metro case's
        # first 100 steps at 0.5 mm); any start gives the same solution
        warm = self.q_prev
        if self.q_before is not None:
            # only where the element carried load at both steps (an element that entered or left has no trend)
            both = (self.p_prev > 0) & (self.p_before > 0)
            warm = np.where(both, 2.0 * self.q_prev - self.q_before, self.q_prev)
        iterations = {"normal": its, "tangential": 0}

        def solve_for(x):
            c = (x[0], x[1], creep[2])
            w = s.rigid_shift_field(c, g.dx)
            qx, qy, sx, sy, state, sweeps = s.tangential(p, w, uprev, False, warm)
            iterations["tangential"] += sweeps
            return KalkerResult(g, "transient", p, qx, qy, sx, sy, state, delta, s.friction, c, (0.0, 0.0),
                                g.dx, speed, iterations)

        if tangential_force is None:
            res = solve_for(np.array(creep[:2]))
        else:
            force_n = float(p.sum() * g.area)
            target = check_tangential_force(tangential_force, force_n, s.friction)
            res, _ = match_force(solve_for, target, creep[:2], creep_stiffness(p, g.area, s.influence.shear_modulus),
                                 1e-9 * s.friction * force_n)
        self.q_before = self.q_prev if self.n_steps > 0 else None
        self.p_before = self.p_prev
        self.q_prev = np.stack([res.traction_x, res.traction_y])
        self.p_prev = p
        self.n_steps += 1
        self.timings["normal"] += t1 - t0
        self.timings["tangential"] += time.perf_counter() - t1
        return res


def steady_by_marching(solver, p, w, q, max_patch_lengths: int = 100, force_tol: float = 1e-5):
    """Steady rolling as the limit of transient steps of one element with constant inputs: pressure ``p``
    (Pa, (nx, ny)), rigid shift ``w`` (m, (2, nx, ny)) per step, start traction ``q`` (Pa, (2, nx, ny)).
    Returns (qx, qy, sx, sy, state, iterations) as :meth:`KalkerSolver.tangential` (the transient steps'
    iterations summed).

    Stops when the total tangential force changes by less than ``force_tol`` * mu N over one patch
    length (slowly decaying transients of long contacts make a per-element criterion impractical).
    """
    g = solver.grid
    q_prev = np.array(q, dtype=float)
    extent = np.flatnonzero(np.any(p > 0, axis=1))
    patch = max(int(extent[-1] - extent[0] + 1), 1)
    limit = force_tol * solver.friction * float(p.sum()) * g.area
    history = []
    total = 0
    for step in range(1, max_patch_lengths * patch + 1):
        uprev = solver.shifted_displacement(q_prev, p)
        qx, qy, sx, sy, state, its = solver.tangential(p, w, uprev, False, q_prev)
        total += its
        q_prev = np.stack([qx, qy])
        history.append((qx.sum() * g.area, qy.sum() * g.area))
        if step > 2 * patch:
            then = history[-1 - patch]
            if math.hypot(history[-1][0] - then[0], history[-1][1] - then[1]) <= limit:
                return qx, qy, sx, sy, state, total
    raise ConvergenceError(f"steady rolling not reached after {max_patch_lengths} patch lengths of transient steps")


def steady_force_marching(solver, h, normal_force, approach, creep, target, speed,
                          max_patch_lengths=100):
    """Steady rolling with prescribed tangential force ``target`` (N, (fx, fy)): transient steps that each match
    the force, from the creepages ``creep`` (xi, eta, phi [1/m]), until the creepages settle (change below 1e-7
    of their size over one patch length). ``h``, ``normal_force``, ``approach``, ``speed`` as in
    :meth:`KalkerSolver.solve`. Returns the steady :class:`KalkerResult` (``iterations["fallback"]`` 1)."""
    run = TransientRolling(solver)
    history = []
    res = None
    guess = creep
    for step in range(1, 10**6):
        res = run.step(h, normal_force, guess, tuple(target), approach, speed)
        guess = res.creepages
        history.append(np.array(guess[:2]))
        if step == 1:
            extent = np.flatnonzero(np.any(res.pressure > 0, axis=1))
            patch = max(int(extent[-1] - extent[0] + 1), 1)
        if step > 2 * patch:
            change = np.max(np.abs(history[-1] - history[-1 - patch]))
            if change <= 1e-7 * max(np.max(np.abs(history[-1])), 1e-12):
                break
        if step > max_patch_lengths * patch:
            raise ConvergenceError(f"steady rolling not reached after {max_patch_lengths} patch lengths")
    return KalkerResult(solver.grid, "steady", res.pressure, res.traction_x, res.traction_y, res.shift_x,
                        res.shift_y, res.state, res.approach, solver.friction, res.creepages, (0.0, 0.0),
                        solver.grid.dx, speed, {"normal": res.iterations.get("normal", 0),
                                                "tangential": res.iterations.get("tangential", 0),
                                                "steps": step, "fallback": 1})
