"""Kalker's variational method on one grid (:class:`KalkerSolver`): the normal problem, and the tangential
problem by the solver that suits the contact's size and kind, with the step interface of transient rolling.

Which solver (Kalker 1990, ch. 2 and 5; the package docstring): the normal problem on the candidate elements,
on the whole grid with dense products, or by FFT (:mod:`contact.kalker.normal`, :mod:`contact.convolution`);
the tangential problem of the transient and shift problems by block Gauss-Seidel on the dense coupling
(:func:`contact.kalker.tangential.tangential_gs`), of steady rolling by the semismooth Newton method with dense
steps (:func:`contact.kalker.newton.steady_newton`), and of large contacts by that Newton method matrix-free
(:mod:`contact.kalker.krylov`). The thresholds below (FFT_GRID_ELEMENTS, DENSE_*, CANDIDATE_*,
STEADY_NEWTON_ITERATIONS) are read from this module at every call, so a study or a test sets them here;
SPIN_OFFSET, MAX_CONTACT_ELEMENTS and MEMORY_LIMIT are the solver's defaults. All quantities are SI.
"""

from __future__ import annotations

import math

import numpy as np

from ..convolution import GridConvolution, normal_solve_fft
from ..errors import ContactGridError, ConvergenceError, InputError
from ..friction import friction_problem
from .force import check_tangential_force, creep_stiffness, match_force, shift_stiffness
from .grid import Grid
from .influence import Influence
from .krylov import coulomb_newton_cg, coulomb_newton_krylov
from .newton import steady_newton
from .normal import normal_solve, normal_submatrix
from .result import KalkerResult
from .tangential import (check_coulomb, contact_list, coupling_blocks, gather_contact, scatter_contact,
                         strip_theory_start, tangential_displacement, tangential_gs)
from .transient import TransientRolling, steady_by_marching, steady_force_marching

# the largest contact solved (elements in contact): large contacts take their products by FFT, with memory
# O(grid) (KalkerSolver.tangential_memory: about 0.5 kB per grid element and 1 kB per contact element, within
# 10 % of a measured peak), checked against the limit MEMORY_LIMIT; with the grid cap
# (contact.kalker.grid.MAX_GRID_ELEMENTS), the default limit binds only where a caller lowers it
MAX_CONTACT_ELEMENTS = 100_000
MEMORY_LIMIT = 2 * 1024**3          # bytes
# the spin term's lateral offset as a fraction of the rolling step (CONTACT's FACPHI; see docs/kalker.md for the
# grid convergence of both choices that fixes this default)
SPIN_OFFSET = 0.0
STEADY_NEWTON_ITERATIONS = 60       # semismooth Newton iterations of a steady solve (8-12 on the metro case)
# grids of at least this many elements take their influence products by FFT (contact.convolution); below it the
# dense products over the loaded elements are faster (measured crossover, docs/kalker.md)
FFT_GRID_ELEMENTS = 1000
# contacts of more elements solve their tangential problem matrix-free (contact.kalker.krylov) instead of
# with the dense coupling (32 (2m)^2 bytes); measured crossovers on the metro case (docs/kalker.md)
DENSE_STEADY_ELEMENTS = 400
DENSE_TRANSIENT_ELEMENTS = 700
# the normal problem on its candidate elements (KalkerSolver.normal): with a prescribed force, the warm
# start's guess of the approach is raised by this fraction of its depth below the lowest h (a retry's by the
# second); the candidates are used while they are at most this fraction of the grid and at most this many (their
# dense matrix, 8 m^2 bytes)
CANDIDATE_MARGIN = 1.25
CANDIDATE_RETRY_MARGIN = 0.1
CANDIDATE_FRACTION = 0.5
CANDIDATE_DENSE_ELEMENTS = 2000


class KalkerSolver:
    """Kalker's variational method on one grid (influence coefficients computed once and reused).

    Parameters: ``grid`` (:class:`Grid`), shear modulus G (Pa), Poisson ratio nu, friction coefficient mu,
    ``tol`` relative tolerance of the iterations.
    """

    def __init__(self, grid: Grid, shear_modulus: float, poisson_ratio: float, friction: float,
                 tol: float = 1e-8, max_iterations: int = 5000, spin_offset: float = SPIN_OFFSET,
                 max_contact_elements: int = MAX_CONTACT_ELEMENTS, memory_limit: int = MEMORY_LIMIT):
        problem = friction_problem(friction)            # 0: a normal problem, no traction
        if problem:
            raise InputError(problem)
        if not (math.isfinite(spin_offset) and -1.0 <= spin_offset <= 1.0):
            raise InputError(f"spin_offset must lie between -1 and 1 (a fraction of the element), got {spin_offset}")
        self.spin_offset = float(spin_offset)
        # the dense tangential solvers need 32 (2m)^2 bytes for m contact elements: a study may lift the cap
        self.max_contact_elements = int(max_contact_elements)
        self.memory_limit = int(memory_limit)
        self.grid = grid
        self.influence = Influence(grid, shear_modulus, poisson_ratio)
        self.friction = float(friction)
        self.tol = tol
        self.max_iterations = max_iterations
        self._block_cache = None
        self._candidate_cache = None      # (candidate elements, their dense normal matrix) of the last solve
        self._mesh = grid.mesh()
        # steady solves whose Newton method did not converge and fell back to marching transient steps
        # (counted and reported, never hidden; none on any case so far)
        self.fallbacks = 0

    def _normal_matrix(self):
        """The dense normal influence matrix (n, n) of a grid below FFT_GRID_ELEMENTS (at most 8 MB): its
        products read its contiguous rows, several times faster than the loop over the Toeplitz table."""
        if getattr(self, "_dense_normal", None) is None:
            g = self.grid
            i, j = np.divmod(np.arange(g.nx * g.ny), g.ny)
            self._dense_normal = np.ascontiguousarray(
                self.influence.normal[i[:, None] - i[None, :] + g.nx, j[:, None] - j[None, :] + g.ny - 1])
        return self._dense_normal

    def tangential_memory(self, n_contact: int) -> int:
        """Bytes a tangential solve of ``n_contact`` elements needs beyond the grid's own tables: the dense
        couplings (up to three (2m)^2 matrices cached, and the Newton matrix) for small contacts, else the FFT
        spectra and work arrays of the grid and the GMRES basis (61 vectors of 2m)."""
        m = int(n_contact)
        if m <= max(DENSE_STEADY_ELEMENTS, DENSE_TRANSIENT_ELEMENTS):
            return 4 * 8 * (2 * m) ** 2
        n = self.grid.nx * self.grid.ny
        return 9 * n * (4 * 16 // 2 + 3 * 8) + 70 * 2 * m * 8

    def _convolution(self, shift: int = 0):
        """The FFT convolutions of this grid's influence tables (built on first use)."""
        key = f"_conv{shift}"
        if getattr(self, key, None) is None:
            inf = self.influence
            setattr(self, key, GridConvolution({"normal": inf.normal, "xx": inf.xx, "xy": inf.xy, "yy": inf.yy},
                                               self.grid.nx, self.grid.ny, shift))
        return getattr(self, key)

    def clear_cache(self) -> None:
        """Forget the cached coupling of the last contact set and the normal matrix of the last candidates (e.g.
        to time a solve from scratch)."""
        self._block_cache = None
        self._candidate_cache = None

    def _candidate_matrix(self, idx):
        """The dense normal influence matrix between the candidate elements ``idx``: the last one again where
        the candidates are the same (the grid moves with the contact, so from one rolling step to the next they
        mostly are: 0.12 of 1.25 ms per re-evaluation step went to building it anew)."""
        cached = self._candidate_cache
        if cached is not None and np.array_equal(cached[0], idx):
            return cached[1]
        g = self.grid
        dense = normal_submatrix(idx, self.influence.normal, g.nx, g.ny)
        self._candidate_cache = (idx, dense)
        return dense

    # ---------------------------------------------------------------- normal problem
    def _check_h(self, h):
        if np.iscomplexobj(h):
            raise InputError("undeformed distance must be real")
        h = np.asarray(h, dtype=float)
        g = self.grid
        if h.shape != (g.nx, g.ny):
            raise InputError(f"undeformed distance has shape {h.shape}, the grid needs ({g.nx}, {g.ny})")
        if not np.all(np.isfinite(h)):
            raise InputError("undeformed distance contains NaN or infinite values")
        return np.ascontiguousarray(h)

    def normal(self, h, normal_force: float | None = None, approach: float | None = None, warm=None):
        """Pressure (Pa, (nx, ny)), approach (m) and iteration count for the undeformed distance h (m).

        Exactly one of ``normal_force`` (N) and ``approach`` (m) is prescribed; ``warm`` is an optional
        starting pressure (a previous step's).
        """
        h = self._check_h(h)
        if (normal_force is None) == (approach is None):
            raise InputError("prescribe exactly one of normal_force and approach")
        if normal_force is not None and not (math.isfinite(normal_force) and normal_force > 0):
            raise InputError(f"normal_force must be positive, got {normal_force}")
        if approach is not None and not math.isfinite(approach):
            raise InputError(f"approach must be finite, got {approach}")
        g = self.grid
        p = np.zeros(g.nx * g.ny) if warm is None else np.maximum(np.array(warm, dtype=float).ravel(), 0.0)
        if p.size != g.nx * g.ny or not np.all(np.isfinite(p)):
            p = np.zeros(g.nx * g.ny)
        force_control = normal_force is not None
        solved = self._normal_on_candidates(h, normal_force, approach, p)
        if solved is not None:
            p, delta, its, ok = solved
        else:
            # on the whole grid: refuse an oversized contact before the solve (the candidates are few by design);
            # with a prescribed force, a warm start's contact (the previous step's) scaled as a Hertz area with
            # the force, F^(2/3), is the estimate where it has one (the curvature estimate costs 0.1 ms a step)
            warm_contact = np.count_nonzero(p > 0) if force_control else 0
            if warm_contact:
                warm_force = float(p.sum()) * g.area
                estimate = warm_contact * max(1.0, normal_force / warm_force) ** (2.0 / 3.0)
            else:
                estimate = self.estimated_contact_elements(h, normal_force, approach)
            if estimate > 2 * self.max_contact_elements:
                raise ContactGridError(f"the contact would cover about {estimate:.0f} elements, more than twice "
                                       f"the solver's limit of {self.max_contact_elements}; use larger elements")
            force, gap = (normal_force, 0.0) if force_control else (0.0, approach)
            if g.nx * g.ny >= FFT_GRID_ELEMENTS:
                p, delta, its, ok = normal_solve_fft(h, self._convolution(), self.influence.normal[g.nx, g.ny - 1],
                                                     g.area, force, gap, force_control, p.reshape(g.nx, g.ny),
                                                     self.tol, self.max_iterations)
            else:
                p, delta, its, ok = normal_solve(h.ravel(), self.influence.normal, g.nx, g.ny, g.area, force, gap,
                                                 force_control, p, self.tol, self.max_iterations,
                                                 self._normal_matrix())
        if not ok:
            raise ConvergenceError(f"normal problem did not converge in {its} iterations")
        p = p.reshape(g.nx, g.ny)
        if not force_control and not np.any(p > 0):
            raise InputError("no contact: the approach does not close the undeformed distance")
        self._check_covered(p)
        n_contact = int(np.count_nonzero(p > 0))
        if n_contact < 3:
            raise ContactGridError(f"the contact covers only {n_contact} element(s); use smaller elements")
        if n_contact > self.max_contact_elements:
            raise InputError(f"the contact covers {n_contact} elements, more than the solver's limit of "
                             f"{self.max_contact_elements}; use larger elements")
        need = self.tangential_memory(n_contact)
        if need > self.memory_limit:
            raise InputError(f"the tangential problem of {n_contact} contact elements on a {g.nx} x {g.ny} grid "
                             f"would need about {need / 1e9:.2f} GB, more than the limit of "
                             f"{self.memory_limit / 1e9:.2f} GB; use larger elements or a smaller potential area")
        return p, float(delta), int(its)

    def _normal_on_candidates(self, h, normal_force, approach, p):
        """The normal problem on the elements that can carry pressure, or None to solve on the whole grid.

        An element with h >= approach cannot be in contact: its gap h + u - approach is never negative, as the
        displacements u of compressive pressures are positive. So with a prescribed approach the candidates
        {h < approach} give the whole grid's solution. With a prescribed force the approach is guessed from the
        warm start (at least the largest h of its contact set, where h + u = approach) and the solve repeated
        on more elements until no element outside reaches below the approach found: again the exact solution.
        Worth it where the potential area is much larger than the contact (the re-evaluation's 24 x 36 mm
        grid around a 60-element patch: 2.8 of 3 ms per step were dense products over all 864 elements)."""
        g = self.grid
        hf = h.ravel()
        n = hf.size
        force_control = normal_force is not None
        if force_control:
            loaded = p > 0
            if not loaded.any():
                return None
            # h + u = approach on the contact set, and at its edge u is about half the approach (Hertz): the
            # warm contact's highest h lies about halfway up, so the guess doubles its depth, and a bit more
            guess = float(hf[loaded].max())
            threshold = guess + CANDIDATE_MARGIN * (guess - float(hf.min()))
        else:
            threshold = float(approach)
        for _ in range(4):
            idx = np.flatnonzero(hf < threshold)
            if idx.size == 0 and not force_control:
                return np.zeros(n), float(approach), 0, True      # no element closes: the caller reports it
            if (idx.size > CANDIDATE_FRACTION * n or idx.size > min(CANDIDATE_DENSE_ELEMENTS, self.max_contact_elements)
                    or idx.size < 3):
                return None
            dense = self._candidate_matrix(idx)
            sub, delta, its, ok = normal_solve(hf[idx].copy(), self.influence.normal, g.nx, g.ny, g.area,
                                               normal_force if force_control else 0.0,
                                               0.0 if force_control else approach, force_control, p[idx].copy(),
                                               self.tol, self.max_iterations, dense)
            if not ok:
                return None                  # the whole grid's solve decides (and reports) convergence
            if not force_control or delta < threshold:
                full = np.zeros(n)
                full[idx] = sub
                return full, delta, its, ok
            threshold = delta + CANDIDATE_RETRY_MARGIN * (delta - float(hf.min()))
            p = np.zeros(n)
            p[idx] = sub
        return None

    def estimated_contact_elements(self, h, normal_force=None, approach=None) -> float:
        """A rough count of the contact elements before the solve, so that an oversized problem is refused
        at once: with a prescribed approach, half the elements the rigid surfaces interpenetrate (exact for
        Hertz: the contact area is half the interpenetration area); with a prescribed force, the Hertz ellipse
        of the curvatures of h at its minimum (second differences), in elements. 0 where h has no convex
        minimum inside the grid (no estimate); never more than the grid's elements (a larger patch meets the grid's
        edge, which the solve reports as such)."""
        g = self.grid
        if approach is not None:
            return 0.5 * float(np.count_nonzero(h < approach))    # the solver's interpenetration: h < approach
        i, j = np.unravel_index(int(np.argmin(h)), h.shape)
        if not (0 < i < g.nx - 1 and 0 < j < g.ny - 1):
            return 0.0
        curv_a = (h[i + 1, j] + h[i - 1, j] - 2 * h[i, j]) / (2 * g.dx ** 2)
        curv_b = (h[i, j + 1] + h[i, j - 1] - 2 * h[i, j]) / (2 * g.dy ** 2)
        if not (curv_a > 0 and curv_b > 0):
            return 0.0
        from ..hertz import hertz_from_curvatures

        try:
            hz = hertz_from_curvatures(curv_a, curv_b, normal_force, self.influence.shear_modulus,
                                       self.influence.poisson_ratio)
        except InputError:                 # curvatures Hertz cannot take (extreme ratio): no estimate
            return 0.0
        return min(math.pi * hz.a * hz.b / g.area, float(g.nx * g.ny))    # a patch beyond the grid: its edge

    def _check_covered(self, p):
        if p[0].max() > 0 or p[-1].max() > 0 or p[:, 0].max() > 0 or p[:, -1].max() > 0:
            edge = np.zeros_like(p, dtype=bool)
            edge[[0, -1], :] = True
            edge[:, [0, -1]] = True
            i, j = np.argwhere((p > 0) & edge)[0]
            raise ContactGridError(f"the grid does not cover the contact: pressure on the grid edge at "
                             f"x = {self.grid.x[i] * 1e3:.3f} mm, y = {self.grid.y[j] * 1e3:.3f} mm")

    # ---------------------------------------------------------------- tangential problem
    # The step interface (TransientRolling's, and any caller's that marches its own steps): rigid_shift_field,
    # shifted_displacement and tangential after normal (a prescribed force: contact.kalker.force). Fields are
    # arrays (nx, ny) on the grid, or (2, nx, ny) for x and y.
    def coupling(self, idx, steady):
        """Dense coupling K (2m, 2m) (m/Pa) of the contact set ``idx`` (flat element indices, m of them), as
        [[xx, xy], [yx, yy]]: transient and shift A (``steady`` False), steady A - A(x + dx) (True), or
        ``steady="shift"`` the coupling seen one element further on, A(x + dx). Cached while the set stays the
        same (transient runs)."""
        key = (steady, idx.tobytes())
        cache = self._block_cache if isinstance(self._block_cache, dict) else {}
        if key in cache:
            return cache[key]
        if steady == "shift":
            K = self.coupling(idx, False) - self.coupling(idx, True)
        else:
            inf = self.influence
            K = coupling_blocks(idx, inf.xx, inf.xy, inf.yy, self.grid.nx, self.grid.ny, steady)
        cache = {k: v for k, v in cache.items() if k[1] == key[1]}   # keep only this contact set
        cache[key] = K
        self._block_cache = cache
        return K

    def tangential(self, p, w, uprev, steady, q, allow_marching=True):
        """The tangential problem on the elements with p > 0 for one step: Coulomb's law |q| <= mu p for the
        shift S = w + u(q) - u' (m) (steady: u - u(x + dx)).

        ``p`` pressure (Pa, (nx, ny)); ``w`` the rigid shift of the step (m, (2, nx, ny),
        :meth:`rigid_shift_field`); ``uprev`` u' (m, (2, nx, ny), :meth:`shifted_displacement`; zero for steady
        rolling and the shift problem); ``steady`` picks steady rolling's coupling; ``q`` the start traction (Pa,
        (2, nx, ny); where it is all zero in steady rolling, the strip-theory start instead). A steady solve
        that fails falls back to transient marching (counted in :attr:`fallbacks`) where ``allow_marching``.
        Returns (qx, qy, sx, sy, state, iterations): traction (Pa) and shift (m) fields, the element states
        (:data:`contact.kalker.result.ADHESION`, :data:`~contact.kalker.result.SLIP`), and the Newton iterations
        or Gauss-Seidel sweeps."""
        g = self.grid
        pf = p.ravel()
        idx = contact_list(pf, g.nx, g.ny)
        start = q
        if steady and not np.any(q):
            start = np.zeros((2, g.nx, g.ny))
            strip_theory_start(p, np.ascontiguousarray(w), self.friction, g.dx, self.influence.shear_modulus,
                               start)
        r0, q0, bound = gather_contact(idx, w, uprev, start, pf, self.friction)
        newton = True
        if idx.size > (DENSE_STEADY_ELEMENTS if steady else DENSE_TRANSIENT_ELEMENTS):
            # a large contact: matrix-free semismooth Newton with FFT products (memory as the grid)
            apply_k, own = self.fft_coupling(idx, steady)
            newton_method = coulomb_newton_krylov if steady else coulomb_newton_cg
            qv, sv, slip, its, _, ok = newton_method(apply_k, own, r0, bound, q0, self.tol)
        elif steady:
            qv = q0.copy()
            sv, slip, its, ok = steady_newton(self.coupling(idx, True), r0, bound, qv, self.tol,
                                              STEADY_NEWTON_ITERATIONS)
        else:
            newton = False
            qv = q0.copy()
            sv, slip, its, ok = tangential_gs(self.coupling(idx, False), r0, bound, qv, self.tol,
                                              self.max_iterations)
        if ok and newton:
            try:
                check_coulomb(qv, sv, slip, bound)
            except ConvergenceError:
                ok = False
        if not ok:
            if steady and allow_marching:
                # not seen on any case so far; the steady state is then found as the limit of transient steps
                # (counted: never silent)
                self.fallbacks += 1
                return steady_by_marching(self, p, w, q)
            raise ConvergenceError(f"tangential problem did not converge in {its} "
                                   f"{'Newton iterations' if newton else 'sweeps'}")
        qx, qy, sx, sy, state = scatter_contact(idx, qv, sv, slip, g.nx, g.ny)
        return qx, qy, sx, sy, state, int(its)

    def _box_convolution(self, bx: int, by: int):
        """The tangential FFT convolutions of a box of bx x by elements inside the grid (the contact's bounding
        box): the influence tables cut to the box's offsets, cached per box size (a few sizes per run)."""
        cache = getattr(self, "_box_conv", None)
        if cache is None or len(cache) > 8:
            cache = self._box_conv = {}
        if (bx, by) not in cache:
            g, inf = self.grid, self.influence
            rows = slice(g.nx - bx, g.nx + bx + 1)
            cols = slice(g.ny - by, g.ny + by - 1)
            cache[(bx, by)] = GridConvolution({name: np.ascontiguousarray(getattr(inf, name)[rows, cols])
                                               for name in ("xx", "xy", "yy")}, bx, by)
        return cache[(bx, by)]

    def fft_coupling(self, idx, steady):
        """K v on the contact set ``idx`` by FFT (transient and shift: A; steady: A - A(x + dx)) and K's
        diagonal: ``(apply_k, own)``, apply_k(v) K v (m) for a traction v (Pa, (2m,)), own (2m,) (m/Pa). The
        products run on the contact's bounding box, not the whole potential area: the Hertz patch of the metro
        case at 0.25 mm fills a 40 x 32 box of the 49 x 40 grid, and its FFTs are 81 x 64 instead of 100 x 80."""
        g = self.grid
        m = idx.size
        ii, jj = np.divmod(idx, g.ny)
        i0, j0 = int(ii.min()), int(jj.min())
        bx, by = int(ii.max()) - i0 + 1, int(jj.max()) - j0 + 1
        conv = self._box_convolution(bx, by)
        rows, cols = np.ascontiguousarray(ii - i0), np.ascontiguousarray(jj - j0)
        steady = bool(steady)

        def apply_k(v):
            return conv.tangential_at(np.ascontiguousarray(v, dtype=float), rows, cols, steady)

        inf = self.influence
        cxx, cyy = inf.xx[g.nx, g.ny - 1], inf.yy[g.nx, g.ny - 1]
        if steady:
            cxx, cyy = cxx - inf.xx[g.nx + 1, g.ny - 1], cyy - inf.yy[g.nx + 1, g.ny - 1]
        return apply_k, np.concatenate([np.full(m, cxx), np.full(m, cyy)])

    def rigid_shift_field(self, creepages, step):
        """The rigid shift W (m, (2, nx, ny)) of every element over a rolling step of ``step`` metres, for the
        creepages (xi, eta, phi [1/m]):
        W_x = step (xi - phi y), W_y = step (eta + phi (x + spin_offset step)). The spin's lateral term is taken
        at the element centre (``spin_offset`` 0) or a fraction of the step further on, as CONTACT's FACPHI
        (1/6 there by default; Vollebregt, CONTACT user guide, the CHI, DQ, VELOC, FACPHI input)."""
        xi, eta, phi = creepages
        X, Y = self._mesh
        out = np.empty((2,) + X.shape)
        np.multiply(Y, -phi * step, out=out[0])
        out[0] += step * xi
        np.multiply(X, phi * step, out=out[1])
        out[1] += step * (eta + phi * self.spin_offset * step)
        return out

    def shifted_displacement(self, q_prev, p, p_prev=None):
        """u' (m, (2, nx, ny)) at the elements in contact (p > 0; zero elsewhere): the displacement of the
        previous step's traction ``q_prev`` (Pa, (2, nx, ny)) seen one element further on (Kalker 1990, ch. 5).
        ``p_prev``, the previous step's pressure, lets a step on the same contact set reuse its dense coupling."""
        g = self.grid
        inf = self.influence
        targets = contact_list(p.ravel(), g.nx, g.ny)
        if g.nx * g.ny >= FFT_GRID_ELEMENTS:          # a large grid: both products at once by FFT
            conv = self._convolution(0)
            shifted = conv.window(conv.tangential_full(q_prev), 1).reshape(2, -1)
            out = np.zeros((2, g.nx * g.ny))
            out[:, targets] = shifted[:, targets]
            return out.reshape(2, g.nx, g.ny)
        if p_prev is not None and np.array_equal(p_prev > 0, p > 0):
            # same contact set as the previous step: one dense product with the cached shifted coupling
            m = targets.size
            qv = np.concatenate([q_prev[0].ravel()[targets], q_prev[1].ravel()[targets]])
            uv = self.coupling(targets, "shift") @ qv
            out = np.zeros((2, g.nx * g.ny))
            out[0, targets], out[1, targets] = uv[:m], uv[m:]
            return out.reshape(2, g.nx, g.ny)
        ux = np.zeros(g.nx * g.ny)
        uy = np.zeros(g.nx * g.ny)
        tangential_displacement(np.ascontiguousarray(q_prev[0].ravel()), np.ascontiguousarray(q_prev[1].ravel()),
                                inf.xx, inf.xy, inf.yy, g.nx, g.ny, 1, targets, ux, uy)
        return np.stack([ux.reshape(g.nx, g.ny), uy.reshape(g.nx, g.ny)])

    def solve(self, h, normal_force: float | None = None, mode: str = "steady", creepages=(0.0, 0.0, 0.0),
              tangential_force=None, rigid_shift=None, approach: float | None = None,
              speed: float | None = None) -> KalkerResult:
        """Solve a normal, shift or steady rolling problem on the undeformed distance ``h`` (m, (nx, ny)).

        Rolling ("steady"): ``creepages`` (xi, eta, phi [1/m]) or ``tangential_force`` (fx, fy) (N, the
        longitudinal and lateral creepages are then found, phi kept). Shift ("shift", Cattaneo): a
        ``rigid_shift`` (m, 2-vector) or ``tangential_force``. Transient problems: :meth:`transient`.
        """
        if mode not in ("normal", "shift", "steady"):
            raise InputError(f"mode must be 'normal', 'shift' or 'steady' here (transient: use transient()), "
                             f"got {mode!r}")
        p, delta, its = self.normal(h, normal_force, approach)
        g = self.grid
        zero = np.zeros((2, g.nx, g.ny))
        iterations = {"normal": its}
        force_n = float(p.sum() * g.area)
        if mode == "normal":
            return KalkerResult(g, mode, p, zero[0], zero[1], zero[0], zero[1], np.zeros(p.shape, np.int8),
                                delta, self.friction, iterations=iterations, speed=speed)
        creep = tuple(float(c) for c in creepages)
        if len(creep) != 3 or not all(math.isfinite(c) for c in creep):
            raise InputError(f"creepages must be three finite numbers, got {creepages}")
        steady = mode == "steady"
        step = g.dx if steady else 0.0
        state_q = [zero.copy()]

        def run(w, label_creep, label_shift):
            before = self.fallbacks
            qx, qy, sx, sy, state, sweeps = self.tangential(p, w, zero, steady, state_q[0])
            state_q[0] = np.stack([qx, qy])
            iterations["tangential"] = iterations.get("tangential", 0) + sweeps
            if steady:
                iterations["fallback"] = iterations.get("fallback", 0) + self.fallbacks - before
            return KalkerResult(g, mode, p, qx, qy, sx, sy, state, delta, self.friction, label_creep,
                                label_shift, step, speed, iterations)

        if steady:
            if tangential_force is None:
                c = creep
                return run(self.rigid_shift_field(c, step), c, (0.0, 0.0))
            target = check_tangential_force(tangential_force, force_n, self.friction)

            def solve_for(x):
                c = (x[0], x[1], creep[2])
                qx, qy, sx, sy, state, its = self.tangential(p, self.rigid_shift_field(c, step), zero, True,
                                                             state_q[0], allow_marching=False)
                state_q[0] = np.stack([qx, qy])
                iterations["tangential"] = iterations.get("tangential", 0) + its
                return KalkerResult(g, mode, p, qx, qy, sx, sy, state, delta, self.friction, c, (0.0, 0.0),
                                    step, speed, iterations)
            try:
                res, _ = match_force(solve_for, target, creep[:2],
                                     creep_stiffness(p, g.area, self.influence.shear_modulus),
                                     1e-9 * self.friction * force_n)
                return res
            except ConvergenceError:
                # partial slip: march transient steps, each matching the force, to the steady creepages
                self.fallbacks += 1
                return steady_force_marching(self, h, normal_force, approach, creep, target, speed)
        # shift problem
        def solve_shift(x):
            w = np.stack([np.full((g.nx, g.ny), x[0]), np.full((g.nx, g.ny), x[1])])
            return run(w, (0.0, 0.0, 0.0), (float(x[0]), float(x[1])))
        if tangential_force is None:
            rs = (0.0, 0.0) if rigid_shift is None else tuple(float(v) for v in rigid_shift)
            return solve_shift(np.array(rs))
        target = check_tangential_force(tangential_force, force_n, self.friction)
        res, _ = match_force(solve_shift, target, (0.0, 0.0),
                             shift_stiffness(p, g.area, self.influence.shear_modulus, self.influence.poisson_ratio),
                             1e-9 * self.friction * force_n)
        return res

    def transient(self) -> "TransientRolling":
        """A transient rolling run on this grid starting from rest (no tangential traction)."""
        return TransientRolling(self)
