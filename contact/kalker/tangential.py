"""The tangential problem of Kalker's method on the elements in contact: the contact set and its compact
vectors, the dense coupling of the set, the shifted displacement u' of the transient step, the block
Gauss-Seidel solver of the transient and shift problems, the strip-theory start of steady rolling and the check
of Coulomb's law on a solution.

Per time step of travelled distance dq (one element, dq = dx) the shift (slip distance) of element I is
S_I = W_I + u_I - u'_I, with W = dq (xi - phi y, eta + phi x) the rigid shift from the creepages and u' the
displacement of the same material particles one step earlier, i.e. the previous traction field seen from x + dq
(Kalker 1990, ch. 5). Coulomb friction: |q| <= mu p; where |q| < mu p the element adheres (S = 0), where S != 0
the traction lies on the bound and opposes S. Steady rolling is the limit of equal steps (u' from the current
traction, the coupling A - A(x + dx)); a shift problem (Cattaneo) has u' = 0 and no rolling. Vectors on the
contact set of m elements are stacked [x..., y...] (2m,); tractions Pa, shifts m, couplings m/Pa.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import ConvergenceError
from .normal import add_symmetric_product
from .result import ADHESION, SLIP

# sweeps combined by the transient Gauss-Seidel's Anderson mixing (tangential_gs): 3 and 5 measured on the metro
# case at 0.5 mm, 100 steps from rest: 2078 and 1869 sweeps against 3045 without (docs/kalker.md)
GS_ANDERSON_MEMORY = 5


@njit(cache=True)
def gather_contact(idx, w, uprev, q, p, mu):
    """Compact vectors on the contact set: r0 = w - u' and q stacked [x..., y...], bound mu p."""
    m = idx.size
    ny = w.shape[2]
    r0 = np.empty(2 * m)
    q0 = np.empty(2 * m)
    bound = np.empty(m)
    for a in range(m):
        k = idx[a]
        i, j = k // ny, k % ny
        r0[a] = w[0, i, j] - uprev[0, i, j]
        r0[m + a] = w[1, i, j] - uprev[1, i, j]
        q0[a] = q[0, i, j]
        q0[m + a] = q[1, i, j]
        bound[a] = mu * p[k]
    return r0, q0, bound


@njit(cache=True)
def scatter_contact(idx, qv, sv, slip, nx, ny):
    """Fields (nx, ny) from the compact solution: traction, shift, state."""
    m = idx.size
    qx = np.zeros((nx, ny))
    qy = np.zeros((nx, ny))
    sx = np.zeros((nx, ny))
    sy = np.zeros((nx, ny))
    state = np.zeros((nx, ny), dtype=np.int8)
    for a in range(m):
        k = idx[a]
        i, j = k // ny, k % ny
        qx[i, j], qy[i, j] = qv[a], qv[m + a]
        sx[i, j], sy[i, j] = sv[a], sv[m + a]
        state[i, j] = SLIP if slip[a] else ADHESION
    return qx, qy, sx, sy, state


@njit(cache=True)
def contact_list(p, nx, ny):
    """Flat indices of the elements with p > 0, ordered from the leading edge (largest i) backwards."""
    out = np.empty(nx * ny, dtype=np.int64)
    m = 0
    for i in range(nx - 1, -1, -1):
        for j in range(ny):
            k = i * ny + j
            if p[k] > 0.0:
                out[m] = k
                m += 1
    return out[:m]


@njit(cache=True, fastmath=True)
def tangential_displacement(qx, qy, axx, axy, ayy, nx, ny, shift_i, targets, ux, uy):
    """Tangential displacement at the target elements seen from x + shift_i * dx, due to traction (qx, qy)."""
    for t in range(targets.size):
        ux[targets[t]] = 0.0
        uy[targets[t]] = 0.0
    for src in range(nx * ny):
        vx, vy = qx[src], qy[src]
        if vx == 0.0 and vy == 0.0:
            continue
        i0, j0 = src // ny, src % ny
        for t in range(targets.size):
            k = targets[t]
            a = k // ny - i0 + shift_i + nx
            b = k % ny - j0 + ny - 1
            ux[k] += axx[a, b] * vx + axy[a, b] * vy
            uy[k] += axy[a, b] * vx + ayy[a, b] * vy


@njit(cache=True)
def _local_slip_direction(rx, ry, g, cxx, cyy):
    """Angle of the slip direction for the local Coulomb problem S = r + C q, q = -g e(theta), S || e."""
    th = math.atan2(ry, rx)
    d = g * (cyy - cxx)
    for _ in range(6):
        s, c = math.sin(th), math.cos(th)
        f = rx * s - ry * c + d * s * c
        fp = rx * c + ry * s + d * (c * c - s * s)
        if fp == 0.0:
            break
        step = f / fp
        th -= step
        if abs(step) < 1e-14:
            break
    return th


@njit(cache=True, fastmath=True)
def _gs_sweep(K, S, g, q, slip):
    """One block Gauss-Seidel sweep over the m contact elements with the exact local Coulomb problem: q and
    S = r0 + K q updated in place, slip mask set. Returns the largest traction change (Pa)."""
    m = g.size
    maxdq = 0.0
    for a_ in range(m):
        cxx, cyy = K[a_, a_], K[m + a_, m + a_]
        ga = g[a_]
        rx = S[a_] - cxx * q[a_]
        ry = S[m + a_] - cyy * q[m + a_]
        tx = -rx / cxx
        ty = -ry / cyy
        if tx * tx + ty * ty <= ga * ga:
            nqx, nqy = tx, ty
            slip[a_] = False
        else:
            th = _local_slip_direction(rx, ry, ga, cxx, cyy)
            nqx, nqy = -ga * math.cos(th), -ga * math.sin(th)
            slip[a_] = True
        dqx, dqy = nqx - q[a_], nqy - q[m + a_]
        if dqx != 0.0 or dqy != 0.0:
            maxdq = max(maxdq, abs(dqx), abs(dqy))
            rowx = K[a_]
            rowy = K[m + a_]
            for b_ in range(2 * m):
                S[b_] += rowx[b_] * dqx + rowy[b_] * dqy
            q[a_], q[m + a_] = nqx, nqy
    return maxdq


@njit(cache=True, fastmath=True)
def tangential_gs(K, r0, g, q, tol, maxit):
    """Block Gauss-Seidel with the exact local Coulomb problem, on the m elements in contact, accelerated by
    Anderson mixing of the last sweeps.

    K (2m, 2m) symmetric coupling [[xx, xy], [yx, yy]] of the contact set (transient and shift problems),
    r0 (2m,) the shift without the unknown traction (w - u'), g (m,) the traction bound mu p, q (2m,) the
    traction, updated in place (warm start on entry). Shift S = r0 + K q. Returns (S, slip mask, sweeps,
    converged).

    Converged when one plain sweep changes no traction by more than tol * max g: the fixed point of the sweep
    is Coulomb's law. Between sweeps, the traction is replaced by the combination of the last
    GS_ANDERSON_MEMORY + 1 sweep outputs (GS_ANDERSON_MEMORY differences) whose sweep changes (residuals)
    combine to the least norm (Anderson 1965, J. ACM 12; as a quasi-Newton method: Walker & Ni 2011, SIAM J.
    Numer. Anal. 49). S is linear in q, so the combined traction's shift is the same combination of the stored
    shifts (no product with K); the returned shift is computed afresh. On the metro case at 0.5 mm, 100 steps
    from rest took 3045 sweeps without mixing and 1869 with it (docs/kalker.md). A residual that grows over a
    sweep clears the history (the contact state changed). GS_ANDERSON_MEMORY is compiled into the cached
    kernel: changing it at run time has no effect.
    """
    m = g.size
    n2 = 2 * m
    S = r0.copy()
    add_symmetric_product(K, q, S)
    gmax = 0.0
    for a_ in range(m):
        gmax = max(gmax, g[a_])
    slip = np.zeros(m, dtype=np.bool_)
    depth = GS_ANDERSON_MEMORY
    ring = depth + 1
    q_hist = np.empty((ring, n2))
    s_hist = np.empty((ring, n2))
    f_hist = np.empty((ring, n2))
    dF = np.empty((depth, n2))
    gram = np.empty((depth, depth))
    rhs = np.empty(depth)
    q_in = np.empty(n2)
    stored = 0
    head = 0
    previous = np.inf
    mixed = False
    converged = False
    sweep = 0
    for sweep in range(1, maxit + 1):
        q_in[:] = q
        maxdq = _gs_sweep(K, S, g, q, slip)
        if maxdq <= tol * max(gmax, 1e-300):
            converged = True
            break
        slot = head % ring
        norm2 = 0.0
        for e in range(n2):
            f = q[e] - q_in[e]
            f_hist[slot, e] = f
            q_hist[slot, e] = q[e]
            s_hist[slot, e] = S[e]
            norm2 += f * f
        if norm2 > 4.0 * previous:
            stored = 0
        previous = norm2
        head += 1
        stored = min(stored + 1, ring)
        k = stored - 1
        if k == 0:
            continue
        for c in range(k):
            new, old = (head - 1 - c) % ring, (head - 2 - c) % ring
            for e in range(n2):
                dF[c, e] = f_hist[new, e] - f_hist[old, e]
        trace = 0.0
        for c in range(k):
            acc = 0.0
            for e in range(n2):
                acc += dF[c, e] * f_hist[slot, e]
            rhs[c] = acc
            for d in range(c, k):
                acc = 0.0
                for e in range(n2):
                    acc += dF[c, e] * dF[d, e]
                gram[c, d] = acc
                gram[d, c] = acc
            trace += gram[c, c]
        if not trace > 0.0:                    # no change between the stored sweeps: nothing to combine
            continue
        for c in range(k):
            gram[c, c] += 1e-10 * trace / k    # Tikhonov: nearly dependent differences stay solvable
        gamma = np.linalg.solve(gram[:k, :k], rhs[:k])
        mixed = True
        for c in range(k):
            new, old = (head - 1 - c) % ring, (head - 2 - c) % ring
            gc = gamma[c]
            for e in range(n2):
                q[e] -= gc * (q_hist[new, e] - q_hist[old, e])
                S[e] -= gc * (s_hist[new, e] - s_hist[old, e])
    if mixed:
        # the mixed shifts carry the combination's round-off: the returned shift is computed afresh
        S[:] = r0
        add_symmetric_product(K, q, S)
    for a_ in range(m):
        if not slip[a_]:
            S[a_] = 0.0
            S[m + a_] = 0.0
    return S, slip, sweep, converged


@njit(cache=True)
def strip_theory_start(p, w, mu, dx, shear_modulus, out):
    """A start for the steady tangential problem from strip theory: each grid row (fixed y) is marched from
    the leading edge (high x index, where material enters) with a local compliance L per element, adhesion
    while |q| <= mu p (q_i = q_(i+1) - w_i / L) and the trial traction scaled to the bound where it exceeds it
    (FASTSIM's rule on the actual pressure). L = 8 a / (3 C G) is Kalker's simplified-theory flexibility with
    a the row's half-length in contact and C = 3.8, the mean of C11 and C22 for a circle (Kalker 1990, table
    E.3; 4.1 and 3.5 at nu 0.28). Only a start: Newton's result does not depend on it, but on the metro case
    it cuts Newton's iterations at 0.5 mm from 10 to 6 (at 1 mm from 7 to 4; C = 2 or 6 still give 7-8)."""
    nx, ny = p.shape
    for j in range(ny):
        first, last, count = -1, -1, 0
        for i in range(nx):
            if p[i, j] > 0.0:
                count += 1
                last = i
                if first < 0:
                    first = i
        if count == 0:
            continue
        flexibility = 8.0 * 0.5 * count * dx / (3.0 * 3.8 * shear_modulus)
        qx, qy = 0.0, 0.0
        for i in range(last, first - 1, -1):
            if p[i, j] <= 0.0:
                qx, qy = 0.0, 0.0
                continue
            qx -= w[0, i, j] / flexibility
            qy -= w[1, i, j] / flexibility
            bound = mu * p[i, j]
            mag = math.sqrt(qx * qx + qy * qy)
            if mag > bound:
                qx *= bound / mag
                qy *= bound / mag
            out[0, i, j] = qx
            out[1, i, j] = qy


@njit(cache=True, fastmath=True)
def coupling_blocks(idx, axx, axy, ayy, nx, ny, steady):
    """Dense coupling of the listed elements: K[t, s] = influence of source s on target t, as one
    (2m, 2m) matrix [[xx, xy], [yx, yy]] (steady: A - A(x + dx))."""
    m = idx.size
    out = np.empty((2 * m, 2 * m))
    ci = ny - 1
    for b_ in range(m):
        src = idx[b_]
        i0, j0 = src // ny, src % ny
        for a_ in range(m):
            k = idx[a_]
            di = k // ny - i0 + nx
            dj = k % ny - j0 + ci
            vxx, vxy, vyy = axx[di, dj], axy[di, dj], ayy[di, dj]
            if steady:
                vxx -= axx[di + 1, dj]
                vxy -= axy[di + 1, dj]
                vyy -= ayy[di + 1, dj]
            out[a_, b_] = vxx
            out[a_, m + b_] = vxy
            out[m + a_, b_] = vxy
            out[m + a_, m + b_] = vyy
    return out


def check_coulomb(q, S, slip, g, tol=1e-6):
    """Raise ConvergenceError unless (q, S) obeys Coulomb's law: |q| <= g everywhere and, in slip, |q| = g with q
    opposite to S (adhesion elements have S = 0 by construction)."""
    m = g.size
    qx, qy, sx, sy = q[:m], q[m:], S[:m], S[m:]
    mag = np.hypot(qx, qy)
    smag = np.hypot(sx, sy)
    scale = max(g.max(initial=0.0), 1e-300)
    if np.any(mag > g + tol * scale):
        raise ConvergenceError("tangential solution exceeds the traction bound")
    moving = slip & (smag > 0) & (g > 0)
    cos = (qx[moving] * sx[moving] + qy[moving] * sy[moving]) / (mag[moving] * smag[moving] + 1e-300)
    if np.any(cos > -1 + 1e-3) or np.any(np.abs(mag[moving] - g[moving]) > tol * scale):
        raise ConvergenceError("tangential solution breaks Coulomb's law in the slip area")
