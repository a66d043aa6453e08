"""The normal contact problem of Kalker's method: complementarity p >= 0, e = h + u_n - delta >= 0, p e = 0 on
the potential contact area, with either the approach delta or the total force sum(p) dx dy prescribed, solved by
the conjugate-gradient method of Polonsky & Keer (Wear 231, 1999) with force control (compiled kernels; the
choice of candidates, dense or FFT products is :meth:`contact.kalker.solver.KalkerSolver.normal`'s)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, fastmath=True)
def normal_apply(an, nx, ny, src, val, nsrc, out):
    """out[I] = sum_J an[I - J] val[J] over the listed sources J (flat index i * ny + j)."""
    for k in range(nx * ny):
        out[k] = 0.0
    for s in range(nsrc):
        jj = src[s]
        v = val[jj]
        if v == 0.0:
            continue
        i0, j0 = jj // ny, jj % ny
        for i in range(nx):
            row = an[i - i0 + nx]
            base = i * ny
            off = ny - 1 - j0
            for j in range(ny):
                out[base + j] += row[j + off] * v


@njit(cache=True)
def normal_submatrix(idx, an, nx, ny):
    """Normal influence matrix (m, m) between the grid elements ``idx`` (flat indices, row-major (nx, ny)) from
    the Toeplitz table ``an``: A[k, l] = an[i_k - i_l + nx, j_k - j_l + ny - 1]."""
    m = idx.size
    ii = idx // ny
    jj = idx % ny
    out = np.empty((m, m))
    for a in range(m):
        di = ii[a] + nx
        dj = jj[a] + ny - 1
        for b in range(m):
            out[a, b] = an[di - ii[b], dj - jj[b]]
    return out


@njit(cache=True)
def add_symmetric_product(dense, v, out):
    """out += dense v for a symmetric matrix: the sum of the rows (contiguous) of v's nonzero entries, so a
    contact on half the grid reads half the matrix (a full matrix-vector product reads all of it)."""
    n = out.size
    for k in range(v.size):
        val = v[k]
        if val != 0.0:
            row = dense[k]
            for e in range(n):
                out[e] += row[e] * val


@njit(cache=True)
def normal_solve(h, an, nx, ny, area, force, approach, force_control, p, tol, maxit, dense):
    """Polonsky-Keer conjugate gradients. Returns (p, approach, iterations, converged).

    The products u = A p use the dense (n, n) influence matrix ``dense`` (symmetric; its rows of the loaded
    elements, :func:`add_symmetric_product`; grids below the solver's FFT_GRID_ELEMENTS); ``an`` gives the
    element's own compliance.

    force_control: total force prescribed (approach is an output); otherwise the approach is prescribed and
    h - approach is the gap to close. ``h``, ``p`` and ``dense`` may be those of a subset of the grid's
    elements (the candidates of :meth:`contact.kalker.solver.KalkerSolver.normal`); ``an``, nx and ny stay the
    whole grid's. Units: h and the approach m, p Pa, area (of an element) m^2, force N, ``an`` and ``dense``
    m/Pa.
    """
    n = h.size
    src = np.empty(n, dtype=np.int64)
    u = np.empty(n)
    r = np.empty(n)
    t = np.zeros(n)
    g = np.empty(n)
    hh = h.copy()
    if not force_control:
        for k in range(n):
            hh[k] = h[k] - approach
    # starting point: the given p if it carries load, else uniform pressure where h is smallest
    total = 0.0
    for k in range(n):
        total += p[k]
    if total <= 0.0:
        hmin = hh.min()
        span = max(hh.max() - hmin, 1e-30)
        cnt = 0
        for k in range(n):
            if hh[k] <= hmin + 0.2 * span:
                cnt += 1
        for k in range(n):
            p[k] = (1.0 if hh[k] <= hmin + 0.2 * span else 0.0)
        scale0 = (force / (area * cnt)) if force_control else 1e6
        for k in range(n):
            p[k] *= scale0
    elif force_control:
        # a warm start carries the previous step's force: scaled to this one before the first direction, as the
        # later rescalings (exact while the directions sum to zero) would otherwise put an error outside the
        # conjugate directions. Unscaled, a re-evaluation step whose warm start was 7e-5 off in force stalled at
        # a gap error of 3e-6 ... 3e-5 of the deformation for 5000 iterations.
        scale0 = force / (area * total)
        for k in range(n):
            p[k] *= scale0
    g_old = 1.0
    delta_flag = 0
    converged = False
    it = 0
    gbar = 0.0
    for it in range(1, maxit + 1):
        nsrc = 0
        for k in range(n):
            if p[k] > 0.0:
                src[nsrc] = k
                nsrc += 1
        u[:] = 0.0
        add_symmetric_product(dense, p, u)
        gbar = 0.0
        for s in range(nsrc):
            k = src[s]
            gbar += u[k] + hh[k]
        if nsrc > 0:
            gbar /= nsrc
        for k in range(n):
            g[k] = u[k] + hh[k] - (gbar if force_control else 0.0)
        G = 0.0
        for s in range(nsrc):
            G += g[src[s]] ** 2
        ratio = G / g_old if (delta_flag and g_old > 0.0) else 0.0
        for k in range(n):
            if p[k] > 0.0:
                t[k] = g[k] + ratio * t[k]
            else:
                t[k] = 0.0
        g_old = G
        r[:] = 0.0
        add_symmetric_product(dense, t, r)
        rbar = 0.0
        if force_control:
            for s in range(nsrc):
                rbar += r[src[s]]
            if nsrc > 0:
                rbar /= nsrc
        num = 0.0
        den = 0.0
        for s in range(nsrc):
            k = src[s]
            num += g[k] * t[k]
            den += (r[k] - rbar) * t[k]
        tau = num / den if den != 0.0 else 0.0
        # the overlap step -tau g needs a step length; where the contact set gives none (a single loaded
        # element has g = 0 after the force constraint), use the element's own compliance
        tau_new = tau if tau > 0.0 else 1.0 / an[nx, ny - 1]
        ptot = 0.0
        delta_flag = 1
        for k in range(n):
            pold = p[k]
            if pold > 0.0:
                pk = pold - tau * t[k]
                if pk < 0.0:
                    pk = 0.0
            else:
                pk = 0.0
                if g[k] < 0.0:
                    pk = -tau_new * g[k]
                    delta_flag = 0
            p[k] = pk
        if force_control:
            for k in range(n):
                ptot += p[k]
            if ptot <= 0.0:
                break
            scale = force / (area * ptot)
            for k in range(n):
                p[k] *= scale
        # converged when the gap on the contact set is zero to within tol times the deformation scale and
        # the contact set did not grow in this iteration
        res = 0.0
        hscale = 0.0
        for s in range(nsrc):
            k = src[s]
            res = max(res, abs(g[k]))
            hscale = max(hscale, abs(u[k]))
        if it > 1 and delta_flag and res <= tol * max(hscale, 1e-30):
            converged = True
            break
    # approach: at convergence the gap h + u - approach vanishes on the contact set, so the approach is the
    # mean of h + u there, gbar of the last iteration (its change in that iteration is within tol)
    if force_control:
        approach = gbar
    return p, approach, it, converged
