"""The tangential problem with Coulomb friction for large contacts: semismooth Newton, matrix-free.

The formulation and the Newton loop are :mod:`contact.kalker.newton`'s (Coulomb's law as the fixed point
q = P(q - rho S) of the projection P onto the discs |q_a| <= g_a, one rho per element; Alart & Curnier 1991),
for the shift S = w + K q of any linear operator K: the transient coupling A (symmetric) or the steady one
A - A(x + dx). Here K is only applied, by FFT convolution on the grid (:mod:`contact.convolution`), so memory
grows as the grid, not as the square of the contact set (:class:`MatrixFreeCoulomb`). Each Newton step
J dq = -F, J = I - D (I - rho K), is solved inexactly by GMRES (:func:`gmres_step`; forcing term 1e-2 ... 1e-1
of the residual; the loop's backtracking on |F| as in the dense method), preconditioned by the inverse of J's
2 x 2 diagonal blocks (I - D_a + rho_a D_a C_aa with C_aa the element's own compliance).

For the transient and shift problems K is symmetric positive definite and the Newton step has an SPD reduced
form (:func:`cg_step`), solved by conjugate gradients with less work per iteration than GMRES.
"""

from __future__ import annotations

from functools import partial

import numpy as np
from numba import njit
from scipy.sparse.linalg import LinearOperator, gmres

from .newton import CoulombState, NewtonStep, element_rho, semismooth_newton


def _project(z, g):
    m = g.size
    mag = np.hypot(z[:m], z[m:])
    scale = np.where(mag > g, g / np.maximum(mag, 1e-300), 1.0)
    return np.concatenate([z[:m] * scale, z[m:] * scale]), mag


class MatrixFreeCoulomb:
    """The problem of :func:`contact.kalker.newton.semismooth_newton` with K only applied.

    ``apply_k(v)``: K v (m) for v (2m,) (Pa); ``own_compliance`` (2m,): K's diagonal (m/Pa); ``w`` (2m,) the
    shift without the traction (m); ``g`` (m,) the traction bound (Pa)."""

    def __init__(self, apply_k, own_compliance, w, g):
        m = g.size
        self.apply_k, self.w, self.g = apply_k, w, g
        self.cxx, self.cyy = own_compliance[:m], own_compliance[m:]
        self.rho = element_rho(own_compliance)
        self.rho2 = np.concatenate([self.rho, self.rho])
        self.gmax = float(g.max(initial=0.0))

    def state(self, q, S) -> CoulombState:
        """The Newton point of traction q (Pa) with its shift S (m)."""
        z = q - self.rho2 * S
        P, mag = _project(z, self.g)
        F = q - P
        return CoulombState(q, S, z, F, float(np.max(np.abs(F), initial=0.0)), float(np.linalg.norm(F)), mag)

    def residual(self, q) -> CoulombState:
        return self.state(q, self.w + self.apply_k(q))

    def along(self, state: CoulombState, step: NewtonStep, lam: float) -> CoulombState:
        trial = state.q + lam * step.dq
        # the step's shift change where the linear solve accumulated it (no product), else K at the trial
        S = self.w + self.apply_k(trial) if step.k_dq is None else state.S + lam * step.k_dq
        return self.state(trial, S)

    def solution(self, state: CoulombState):
        """The final state: the traction projected onto the discs (it moves by F, within the tolerance), its
        shift, the slip mask, and the adhesion elements' shift set to zero. Returns (q, S, slip)."""
        m, g = self.g.size, self.g
        q = state.q - state.F
        S = self.w + self.apply_k(q)
        z = q - self.rho2 * S
        slip = (np.hypot(z[:m], z[m:]) > g) | (g <= 0)
        S[:m][~slip] = 0.0
        S[m:][~slip] = 0.0
        return q, S, slip


def gmres_step(problem: MatrixFreeCoulomb, state: CoulombState, limit: float) -> NewtonStep:
    """The Newton step J dq = -F by GMRES, preconditioned by J's 2 x 2 diagonal blocks (module docstring)."""
    g, rho, rho2, apply_k = problem.g, problem.rho, problem.rho2, problem.apply_k
    cxx, cyy = problem.cxx, problem.cyy
    m = g.size
    n2 = 2 * m
    z, mag, F = state.z, state.mag, state.F
    out = mag > g
    f = np.where(out, g / np.maximum(mag, 1e-300), 1.0)
    nx_ = np.where(out, z[:m] / np.maximum(mag, 1e-300), 0.0)
    ny_ = np.where(out, z[m:] / np.maximum(mag, 1e-300), 0.0)
    dxx = np.where(out, f * (1 - nx_ * nx_), 1.0)
    dxy = np.where(out, -f * nx_ * ny_, 0.0)
    dyy = np.where(out, f * (1 - ny_ * ny_), 1.0)

    def jac(v):
        b = v - rho2 * apply_k(v)                   # (I - rho K) v
        return v - np.concatenate([dxx * b[:m] + dxy * b[m:], dxy * b[:m] + dyy * b[m:]])

    # 2 x 2 diagonal blocks of J: I - D + rho D C (C = diag(cxx, cyy)), inverted per element
    j11 = 1 - dxx + rho * dxx * cxx
    j12 = -dxy + rho * dxy * cyy
    j21 = -dxy + rho * dxy * cxx
    j22 = 1 - dyy + rho * dyy * cyy
    det = j11 * j22 - j12 * j21

    def precondition(v):
        a, b = v[:m], v[m:]
        return np.concatenate([(j22 * a - j12 * b) / det, (-j21 * a + j11 * b) / det])

    counter = [0]

    def count(_):
        counter[0] += 1

    forcing = min(0.1, max(1e-2, np.sqrt(state.worst / max(float(g.max()), 1e-300))))
    step, _ = gmres(LinearOperator((n2, n2), matvec=jac, dtype=float), -F,
                    M=LinearOperator((n2, n2), matvec=precondition, dtype=float), rtol=forcing,
                    atol=0.0, restart=60, maxiter=20, callback=count, callback_type="pr_norm")
    return NewtonStep(step, None, counter[0])


def coulomb_newton_krylov(apply_k, own_compliance, w, g, q, tol: float, maxit: int = 60):
    """Solve S = w + K q with Coulomb friction for q (2m,), stacked [x..., y...], by the semismooth Newton
    method with GMRES steps (:func:`gmres_step`).

    ``apply_k(v)``: K v for v (2m,); ``own_compliance`` (2m,): K's diagonal (m/Pa); ``w`` (2m,) the shift
    without the traction (m); ``g`` (m,) the traction bound (Pa); ``q`` (2m,) the start. ``tol``: max |F| below
    tol * max g. Returns (q, S, slip mask, Newton iterations, GMRES iterations, converged)."""
    return semismooth_newton(MatrixFreeCoulomb(apply_k, own_compliance, w, g), gmres_step,
                             np.array(q, dtype=float), tol, maxit)


@njit(cache=True)
def _embed(v, adh, tx, ty, out):
    """out = P v: the reduced unknowns (x, y at adhesion elements; t-component at slip elements) as a traction
    change (2m,)."""
    m = adh.size
    for a in range(m):
        if adh[a]:
            out[a] = v[a]
            out[m + a] = v[m + a]
        else:
            b = v[2 * m + a]
            out[a] = b * tx[a]
            out[m + a] = b * ty[a]


@njit(cache=True)
def _reduce(kv, v, adh, tx, ty, d_slip, out):
    """out = P^T (K P v) + D v from kv = K P v: the reduced system's product."""
    m = adh.size
    for a in range(m):
        if adh[a]:
            out[a] = kv[a]
            out[m + a] = kv[m + a]
            out[2 * m + a] = 0.0
        else:
            out[a] = 0.0
            out[m + a] = 0.0
            out[2 * m + a] = kv[a] * tx[a] + kv[m + a] * ty[a] + d_slip[a] * v[2 * m + a]


@njit(cache=True)
def _cg_update(alpha, d, ad, kd, x, kpx, r, diag, z):
    """x += alpha d, K P x += alpha K P d, r -= alpha A d, z = r / diag. Returns (|r|, r . z)."""
    rr = 0.0
    rz = 0.0
    for e in range(x.size):
        x[e] += alpha * d[e]
        r[e] -= alpha * ad[e]
        z[e] = r[e] / diag[e]
        rr += r[e] * r[e]
        rz += r[e] * z[e]
    for e in range(kpx.size):
        kpx[e] += alpha * kd[e]
    return np.sqrt(rr), rz


def cg_step(problem: MatrixFreeCoulomb, state: CoulombState, limit: float, max_cg: int = 500) -> NewtonStep:
    """The Newton step of a symmetric positive definite K by conjugate gradients in its reduced form.

    The Newton step of F(q) = q - P(q - rho S) (the generalised Jacobian of
    :func:`contact.kalker.newton.reduced_newton_step`): at an adhesion element (|z| <= g) its rows read
    rho (K dq)_a = -F_a; at a slip element (n = z/|z|, t normal to n, f = g/|z| < 1) its n-row fixes
    n . dq = -n . F, and its t-row, divided by f rho, reads t . (K dq)_a + (1 - f)/(f rho) t . dq_a =
    -t . F_a / (f rho). With dq = P x + alpha (x: both components at adhesion elements and the t-component at
    slip elements; alpha the known n-part), the system for x is (P^T K P + D) x = b with
    D = diag((1 - f)/(f rho)) >= 0 on the slip rows: symmetric positive definite, so conjugate gradients apply
    (Jacobi-preconditioned by its diagonal; at most ``max_cg`` iterations; tolerance: the larger of
    0.3 tol max g / max|F| and min(0.1, max|F| / max g), reaching the final tolerance ``limit`` (Pa) in one step
    once the contact state has settled). K P x accumulates with the iterations, so the step's shift change
    comes with it and a line-search trial costs no product."""
    g, rho, apply_k = problem.g, problem.rho, problem.apply_k
    cxx, cyy = problem.cxx, problem.cyy
    m = g.size
    gmax = max(problem.gmax, 1e-300)
    F, mag, worst = state.F, state.mag, state.worst
    zx, zy = state.z[:m], state.z[m:]
    slip = mag > g
    adh = ~slip
    inv = 1.0 / np.maximum(mag, 1e-300)
    nx_ = np.where(slip, zx * inv, 0.0)
    ny_ = np.where(slip, zy * inv, 0.0)
    tx, ty = -ny_, nx_
    f = np.where(slip, g * inv, 1.0)
    fn = -(F[:m] * nx_ + F[m:] * ny_)
    alpha = np.concatenate([fn * nx_, fn * ny_])
    k_alpha = apply_k(alpha) if np.any(alpha) else np.zeros(2 * m)
    d_slip = np.where(slip, (1.0 - f) / (f * rho), 0.0)
    # right-hand side and Jacobi diagonal of the reduced system, as (x, y, t) parts of m each
    bx = np.where(adh, -F[:m] / rho - k_alpha[:m], 0.0)
    by = np.where(adh, -F[m:] / rho - k_alpha[m:], 0.0)
    bt = np.where(slip, -(F[:m] * tx + F[m:] * ty) / (f * rho) - (k_alpha[:m] * tx + k_alpha[m:] * ty), 0.0)
    r = np.concatenate([bx, by, bt])
    diag = np.concatenate([np.where(adh, cxx, 1.0), np.where(adh, cyy, 1.0),
                           np.where(slip, cxx * tx * tx + cyy * ty * ty + d_slip, 1.0)])
    tx, ty = np.ascontiguousarray(tx), np.ascontiguousarray(ty)
    eta = max(0.3 * limit / worst, min(0.1, worst / gmax))
    target = eta * float(np.linalg.norm(r))
    x = np.zeros(3 * m)
    kpx = np.zeros(2 * m)                    # K P x
    pd = np.empty(2 * m)
    ad = np.empty(3 * m)
    z = r / diag
    d = z.copy()
    rz = float(r @ z)
    inner = 0
    for _ in range(max_cg):
        _embed(d, adh, tx, ty, pd)
        kd = apply_k(pd)
        _reduce(kd, d, adh, tx, ty, d_slip, ad)
        inner += 1
        dad = float(d @ ad)
        if dad <= 0.0:
            break
        rnorm, rz_new = _cg_update(rz / dad, d, ad, kd, x, kpx, r, diag, z)
        if rnorm <= target:
            break
        d *= rz_new / rz
        d += z
        rz = rz_new
    _embed(x, adh, tx, ty, pd)
    return NewtonStep(pd + alpha, kpx + k_alpha, inner)


def coulomb_newton_cg(apply_k, own_compliance, w, g, q, tol: float, maxit: int = 60, max_cg: int = 500):
    """:func:`coulomb_newton_krylov` for a symmetric positive definite K (transient and shift problems), with
    each Newton step solved by conjugate gradients in its reduced form (:func:`cg_step`, at most ``max_cg``
    iterations).

    Same arguments and returns as :func:`coulomb_newton_krylov` (the GMRES count is the CG count here)."""
    return semismooth_newton(MatrixFreeCoulomb(apply_k, own_compliance, w, g), partial(cg_step, max_cg=max_cg),
                             np.array(q, dtype=float), tol, maxit)
