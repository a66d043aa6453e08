"""The semismooth Newton method for Coulomb's law: one loop (:func:`semismooth_newton`) for every Newton
solver of the tangential problem, the linear solve of each step a strategy.

For the shift S = w + K q of a linear operator K on the m elements in contact (the steady coupling
A - A(x + dx), or the transient and shift problems' symmetric A; vectors stacked [x..., y...], tractions Pa,
shifts m, K m/Pa), Coulomb's law (|q| <= g; S = 0 where |q| < g; q = -g S/|S| where S != 0) is the fixed point
q = P(q - rho S) of the projection P onto the discs |q_a| <= g_a, for any positive scalar rho per element (one
rho for both directions: with different rho in x and y the fixed point no longer has q opposite to S); here
rho_a = 1/C_aa with C_aa the element's own compliance (2 / (C_xx + C_yy) of K's diagonal block; 1/2 and 2 times
this took more iterations, docs/kalker.md). Newton's method on F(q) = q - P(q - rho S(q)) with the generalised
Jacobian J = I - D (I - rho K), D = dP/dz (identity inside the disc, g/|z| (I - n n^T) outside), and a
backtracking line search on |F| (on max |F| the metro case took 12 iterations at 0.5 mm, on |F| 10; the
convergence test stays max |F| <= tol max g) (Alart & Curnier 1991, Comput. Methods Appl. Mech. Engrg 92, for
the formulation; Vollebregt 2014, JOTA 162, on why a Gauss-Seidel sweep fails for the steady operator: its
strong upwind coupling equals the diagonal).

The loop takes two parts:

* the problem: how F is evaluated at a point and along a step, and the final state. :class:`DenseCoulomb`
  (the contact set's dense coupling matrix, compiled kernels, here) or
  :class:`contact.kalker.krylov.MatrixFreeCoulomb` (K only applied, by FFT);
* the linear solve of J dq = -F: :func:`direct_step` (the reduced system, solved densely, here; for
  :class:`DenseCoulomb`), :func:`contact.kalker.krylov.gmres_step` (GMRES on J) or
  :func:`contact.kalker.krylov.cg_step` (conjugate gradients on the SPD reduced form of a symmetric K).

:func:`steady_newton` (dense, steady rolling), :func:`contact.kalker.krylov.coulomb_newton_krylov` and
:func:`contact.kalker.krylov.coulomb_newton_cg` are those combinations.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# the backtracking line search (halving): the step lam dq is taken once |F| falls below (1 - ARMIJO lam) times its
# value (Armijo's sufficient decrease), or once lam is below MIN_STEP (taken as it is: the next Jacobian differs)
ARMIJO = 1e-4
MIN_STEP = 1e-3


class CoulombState:
    """One point of the Newton iteration: traction q (Pa), its shift S = w + K q (m), z = q - rho S (Pa), the
    residual F = q - P(z) (Pa), max |F| and |F| (Pa); ``mag`` = |z_a| (Pa) where the problem keeps it."""

    __slots__ = ("q", "S", "z", "F", "worst", "norm", "mag")

    def __init__(self, q, S, z, F, worst, norm, mag=None):
        self.q, self.S, self.z, self.F, self.worst, self.norm, self.mag = q, S, z, F, worst, norm, mag


class NewtonStep:
    """A Newton direction dq (Pa, 2m), its shift change K dq (m) where the linear solve has it at no cost (else
    None: the problem applies K at the trial point), and the linear solve's inner iterations."""

    __slots__ = ("dq", "k_dq", "inner")

    def __init__(self, dq, k_dq=None, inner=0):
        self.dq, self.k_dq, self.inner = dq, k_dq, inner


def element_rho(own_compliance):
    """rho_a = 2 / (C_xx + C_yy) (Pa/m) per element from K's diagonal ``own_compliance`` (2m,) (m/Pa)."""
    m = own_compliance.size // 2
    return 2.0 / (own_compliance[:m] + own_compliance[m:])


def semismooth_newton(problem, solve_step, q, tol: float, maxit: int):
    """Coulomb's law for the shift S = w + K q by the semismooth Newton method (module docstring).

    ``problem`` evaluates the residual: ``residual(q)`` and ``along(state, step, lam)`` (at q + lam dq) give a
    :class:`CoulombState`, ``solution(state)`` the final (q, S, slip mask); it has ``gmax``, the largest bound
    (Pa). ``solve_step(problem, state, limit)`` solves J dq = -F at ``state`` (to a tolerance of its own,
    ``limit`` the final one) and gives a :class:`NewtonStep`. ``q`` (2m,) is the start (Pa); converged when
    max |F| <= tol * max g. Returns (q, S, slip mask, Newton iterations, inner iterations, converged).
    """
    limit = tol * max(problem.gmax, 1e-300)
    state = problem.residual(q)
    inner = 0
    converged = False
    it = 0
    for it in range(1, maxit + 1):
        if state.worst <= limit:
            converged = True
            break
        step = solve_step(problem, state, limit)
        inner += step.inner
        lam = 1.0
        while True:
            trial = problem.along(state, step, lam)
            if trial.norm < (1.0 - ARMIJO * lam) * state.norm or lam < MIN_STEP:
                break
            lam *= 0.5
        state = trial
    if not converged and state.worst <= limit:      # the last step reached the tolerance
        converged = True
    q, S, slip = problem.solution(state)
    return q, S, slip, it, inner, converged


# ------------------------------------------------------------------------ the dense coupling matrix
@njit(cache=True, fastmath=True)
def coulomb_residual(K, w, g, rho, q, S, z, F):
    """S = w + K q; z = q - rho S; F = q - P(z) with P the projection onto the discs |q_a| <= g_a (S, z, F
    filled). Returns (max |F|, |F|) (Pa)."""
    m = g.size
    n2 = 2 * m
    for a_ in range(n2):
        acc = w[a_]
        row = K[a_]
        for b_ in range(n2):
            acc += row[b_] * q[b_]
        S[a_] = acc
    worst = 0.0
    norm2 = 0.0
    for a_ in range(m):
        zx = q[a_] - rho[a_] * S[a_]
        zy = q[m + a_] - rho[a_] * S[m + a_]
        z[a_], z[m + a_] = zx, zy
        mag = math.sqrt(zx * zx + zy * zy)
        if mag > g[a_]:
            sc = g[a_] / mag
            zx *= sc
            zy *= sc
        fx, fy = q[a_] - zx, q[m + a_] - zy
        F[a_], F[m + a_] = fx, fy
        worst = max(worst, abs(fx), abs(fy))
        norm2 += fx * fx + fy * fy
    return worst, math.sqrt(norm2)


@njit(cache=True, fastmath=True)
def _coulomb_residual_along(K, w, g, rho, q, step, lam, qt, St, zt, Ft):
    """:func:`coulomb_residual` at qt = q + lam step (qt, St, zt, Ft filled). Returns (max |F|, |F|) (Pa)."""
    for b_ in range(q.size):
        qt[b_] = q[b_] + lam * step[b_]
    return coulomb_residual(K, w, g, rho, qt, St, zt, Ft)


@njit(cache=True, fastmath=True)
def _dense_solution(K, w, g, rho, q, F, S, z, slip):
    """The final state: the traction projected onto the discs (|q| <= g exactly; it moves by F, within the
    tolerance), slip where it is on the bound, adhesion elements' shift exactly zero (q, S, z, slip in place)."""
    m = g.size
    for b_ in range(2 * m):
        q[b_] -= F[b_]
    coulomb_residual(K, w, g, rho, q, S, z, F)
    for a_ in range(m):
        zx, zy = z[a_], z[m + a_]
        if zx * zx + zy * zy > g[a_] * g[a_] or g[a_] <= 0.0:
            slip[a_] = True
        else:
            slip[a_] = False
            S[a_] = 0.0
            S[m + a_] = 0.0


class DenseCoulomb:
    """The problem of :func:`semismooth_newton` with the dense coupling K (2m, 2m) (m/Pa) of the contact set,
    the shift without traction w (2m,) (m) and the bound g (m,) (Pa); compiled residuals."""

    def __init__(self, K, w, g):
        self.K, self.w, self.g = K, w, g
        self.rho = element_rho(np.diagonal(K))
        self.gmax = float(g.max(initial=0.0))

    def residual(self, q) -> CoulombState:
        S, z, F = np.empty(q.size), np.empty(q.size), np.empty(q.size)
        worst, norm = coulomb_residual(self.K, self.w, self.g, self.rho, q, S, z, F)
        return CoulombState(q, S, z, F, worst, norm)

    def along(self, state: CoulombState, step: NewtonStep, lam: float) -> CoulombState:
        n2 = state.q.size
        qt, S, z, F = np.empty(n2), np.empty(n2), np.empty(n2), np.empty(n2)
        worst, norm = _coulomb_residual_along(self.K, self.w, self.g, self.rho, state.q, step.dq, lam, qt, S, z, F)
        return CoulombState(qt, S, z, F, worst, norm)

    def solution(self, state: CoulombState):
        slip = np.empty(self.g.size, dtype=np.bool_)
        _dense_solution(self.K, self.w, self.g, self.rho, state.q, state.F, state.S, state.z, slip)
        return state.q, state.S, slip


@njit(cache=True, fastmath=True)
def reduced_newton_step(K, g, rho, z, F, col, tx, ty, alpha):
    """The Newton step dq of a :class:`DenseCoulomb` problem: J dq = -F with J = I - D (I - rho K), solved in
    reduced form. At a slip element (|z| > g; n = z/|z|, t its normal, f = g/|z|) D kills n, so J's n-row reads
    n . dq = -n . F (known), and its t-row (1 - f) t . dq + f rho t . (K dq) = -t . F; at an adhesion element
    D = I and J's rows are rho (K dq) = -F. Unknowns: dq at adhesion elements (2 each) and t . dq at slip
    elements (1 each): a dense system of 2 n_adhesion + n_slip instead of 2 m equations."""
    m = g.size
    n2 = 2 * m
    nr = 0
    for a_ in range(m):
        zx, zy = z[a_], z[m + a_]
        mag = math.sqrt(zx * zx + zy * zy)
        if mag > g[a_]:
            col[a_] = -1 - nr                     # slip: one unknown (t . dq)
            tx[a_], ty[a_] = -zy / mag, zx / mag
            fn = -(F[a_] * zx + F[m + a_] * zy) / mag
            alpha[a_], alpha[m + a_] = fn * zx / mag, fn * zy / mag      # the known part (n . dq) n
            nr += 1
        else:
            col[a_] = nr                          # adhesion: two unknowns (dq_x, dq_y)
            alpha[a_], alpha[m + a_] = 0.0, 0.0
            nr += 2
    R = np.zeros((nr, nr))
    rhs = np.empty(nr)
    Ka = np.empty(n2)                             # K alpha: the known part's shift
    for i_ in range(n2):
        acc = 0.0
        row = K[i_]
        for b_ in range(n2):
            acc += row[b_] * alpha[b_]
        Ka[i_] = acc
    for a_ in range(m):
        rowx = K[a_]
        rowy = K[m + a_]
        c = col[a_]
        if c >= 0:                                # adhesion rows: (K dq)_a = -F_a / rho_a
            r = c
            rhs[r] = -F[a_] / rho[a_] - Ka[a_]
            rhs[r + 1] = -F[m + a_] / rho[a_] - Ka[m + a_]
            for b_ in range(m):
                cb = col[b_]
                if cb >= 0:
                    R[r, cb] = rowx[b_]
                    R[r, cb + 1] = rowx[m + b_]
                    R[r + 1, cb] = rowy[b_]
                    R[r + 1, cb + 1] = rowy[m + b_]
                else:
                    k = -1 - cb
                    R[r, k] = rowx[b_] * tx[b_] + rowx[m + b_] * ty[b_]
                    R[r + 1, k] = rowy[b_] * tx[b_] + rowy[m + b_] * ty[b_]
        else:                                     # slip row: (1 - f) t.dq + f rho t.(K dq) = -t.F
            r = -1 - c
            zx, zy = z[a_], z[m + a_]
            f = g[a_] / math.sqrt(zx * zx + zy * zy)
            ta, tb = tx[a_], ty[a_]
            fr = f * rho[a_]
            rhs[r] = -(F[a_] * ta + F[m + a_] * tb) - fr * (ta * Ka[a_] + tb * Ka[m + a_])
            for b_ in range(m):
                cb = col[b_]
                kx_x = ta * rowx[b_] + tb * rowy[b_]           # t . K[:, b_x]
                kx_y = ta * rowx[m + b_] + tb * rowy[m + b_]   # t . K[:, b_y]
                if cb >= 0:
                    R[r, cb] = fr * kx_x
                    R[r, cb + 1] = fr * kx_y
                else:
                    k = -1 - cb
                    R[r, k] = fr * (kx_x * tx[b_] + kx_y * ty[b_])
            R[r, r] += 1.0 - f
    sol = np.linalg.solve(R, rhs)
    step = np.empty(n2)
    for a_ in range(m):
        c = col[a_]
        if c >= 0:
            step[a_], step[m + a_] = sol[c], sol[c + 1]
        else:
            beta = sol[-1 - c]
            step[a_] = alpha[a_] + beta * tx[a_]
            step[m + a_] = alpha[m + a_] + beta * ty[a_]
    return step


def direct_step(problem: DenseCoulomb, state: CoulombState, limit: float) -> NewtonStep:
    """The Newton step of a :class:`DenseCoulomb` problem by :func:`reduced_newton_step` (exact: no inner
    iterations; ``limit`` is not needed)."""
    m = problem.g.size
    dq = reduced_newton_step(problem.K, problem.g, problem.rho, state.z, state.F, np.empty(m, dtype=np.int64),
                             np.empty(m), np.empty(m), np.empty(2 * m))
    return NewtonStep(dq)


def steady_newton(K, w, g, q, tol, maxit):
    """Steady rolling's tangential problem S = w + K q with Coulomb friction by the semismooth Newton method
    (:func:`semismooth_newton`), each step solved densely in reduced form (:func:`direct_step`).

    K (2m, 2m) is the non-symmetric steady coupling A - A(x + dx) of the contact set (m/Pa), w (2m,) the rigid
    shift (m), g (m,) the traction bound mu p (Pa), q (2m,) the traction (Pa; start on entry, solution on exit).
    ``tol``: max |F| below tol * max g; at most ``maxit`` Newton iterations. Returns (S, slip mask, iterations,
    converged).
    """
    q_out, S, slip, it, _, converged = semismooth_newton(DenseCoulomb(K, w, g), direct_step, q, tol, maxit)
    q[:] = q_out
    return S, slip, it, converged
