"""Kalker's variational method: Hertz, Cattaneo-Mindlin, Carter, linear theory, transient rolling, bad input.

Reference values: ../shared/reference/hertz_and_fastsim.md and Kalker's table E.3 (contact.creep).
"""

import math

import numpy as np
import pytest

from contact import InputError, hertz_from_curvatures, hertz_from_semi_axes, linear_creep_forces
from contact.kalker import ADHESION, SLIP, Grid, KalkerSolver, hertz_undeformed_distance

G, NU = 82e9, 0.28


def hertz_case(A, B, force, g=G, nu=NU, n=19, margin=1.1, friction=0.3, **kw):
    hz = hertz_from_curvatures(A, B, force, g, nu)
    a, b = hz.semi_axes
    grid = Grid.covering(-margin * a, margin * a, -margin * b, margin * b, 2 * margin * a / n, 2 * margin * b / n)
    return hz, grid, KalkerSolver(grid, g, nu, friction, **kw), hertz_undeformed_distance(grid, A, B)


@pytest.mark.parametrize("A, B, force, g, nu", [(1.0, 3.0, 50e3, G, NU), (10.0, 10.0, 9.1954, 200e6, 0.42)])
def test_hertz_limit_on_19x19_grid(A, B, force, g, nu):
    hz, grid, solver, h = hertz_case(A, B, force, g, nu)
    assert (grid.nx, grid.ny) == (19, 19)
    res = solver.solve(h, force, mode="normal")
    assert res.max_pressure == pytest.approx(hz.max_pressure, rel=0.01)
    assert res.approach == pytest.approx(hz.approach, rel=0.01)
    # force control reaches the prescribed force
    assert abs(res.normal_force - force) / force < 1e-6


def test_approach_control_matches_force_control():
    hz, grid, solver, h = hertz_case(1.0, 3.0, 50e3)
    by_force = solver.solve(h, 50e3, mode="normal")
    by_approach = solver.solve(h, mode="normal", approach=by_force.approach)
    assert by_approach.normal_force == pytest.approx(50e3, rel=1e-6)
    np.testing.assert_allclose(by_approach.pressure, by_force.pressure, rtol=1e-5, atol=1e-6 * hz.max_pressure)


def record_normal_solve_sizes(monkeypatch):
    """The list that records the number of elements of every dense normal solve from now on."""
    import contact.kalker.solver as kalker

    sizes = []
    original = kalker.normal_solve

    def spy(h_solved, *args):
        sizes.append(h_solved.size)
        return original(h_solved, *args)

    monkeypatch.setattr(kalker, "normal_solve", spy)
    return sizes


@pytest.mark.parametrize("shift, solves", [(0.0, 2), (2e-3, 1)])
def test_candidate_elements_give_the_whole_grids_normal_solution(monkeypatch, shift, solves):
    """A small Hertz patch (a = 5, b = 4 mm, 50 kN) on a large potential area (24 x 36 mm at 1 mm, as the
    re-evaluation's), solved on its candidate elements, equals the solve on all 864 elements: with a prescribed
    approach (h < approach) and with a prescribed force from a warm start at 40 kN, in place (its guess of the
    approach falls short: one widened retry) or 2 mm away (one solve)."""
    import contact.kalker.solver as kalker

    hz = hertz_from_semi_axes(0.005, 0.004, 5e4, G, NU)
    grid = Grid.covering(-12e-3, 12e-3, -18e-3, 18e-3, 1e-3)
    assert grid.nx * grid.ny == 864
    solver = KalkerSolver(grid, G, NU, 0.3)
    h = hertz_undeformed_distance(grid, *hz.curvatures)
    X, Y = grid.mesh()
    warm = solver.normal(hz.curvatures[0] * (X - shift) ** 2 + hz.curvatures[1] * Y ** 2, 4e4)[0]
    sizes = record_normal_solve_sizes(monkeypatch)
    p_force, delta, _ = solver.normal(h, 5e4, warm=warm)
    p_approach, _, _ = solver.normal(h, approach=delta)
    assert len(sizes) == solves + 1 and max(sizes) < 864 / 2
    monkeypatch.setattr(kalker, "CANDIDATE_FRACTION", 0.0)        # the whole grid
    full_force, full_delta, _ = solver.normal(h, 5e4, warm=warm)
    full_approach, _, _ = solver.normal(h, approach=delta)
    assert sizes[-2:] == [864, 864]
    scale = full_force.max()
    assert delta == pytest.approx(full_delta, rel=1e-6)
    np.testing.assert_allclose(p_force, full_force, rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(p_approach, full_approach, rtol=0, atol=1e-5 * scale)
    assert p_force.max() == pytest.approx(hz.max_pressure, rel=0.02)


@pytest.mark.parametrize("element", [1e-3, 0.5e-3])
@pytest.mark.parametrize("change", [1e-6, 7e-5, 1e-3])
@pytest.mark.parametrize("path", ["candidates", "dense", "fft"])
def test_warm_start_of_another_force_converges_to_the_cold_solution(monkeypatch, element, change, path):
    """The previous step's converged pressure as the start of a slightly different force (a re-evaluation
    step's): the solve converges, in fewer iterations than from rest, to the cold solution, on the candidate
    elements, on the whole grid with dense products and with FFT products. Before the warm start was scaled to
    the new force, every dense case stalled for 5000 iterations (3 of 3000 samples of a reference
    re-evaluation were skipped so)."""
    import contact.kalker.solver as kalker

    if path == "candidates":
        # the re-evaluation's potential area around the metro patch: the candidates are a small part of it
        hz = hertz_from_semi_axes(0.005, 0.004, 5e4, G, NU)
        grid = Grid.covering(-12e-3, 12e-3, -18e-3, 18e-3, element)
        solver = KalkerSolver(grid, G, NU, 0.6)
        h = hertz_undeformed_distance(grid, *hz.curvatures)
    else:
        monkeypatch.setattr(kalker, "CANDIDATE_FRACTION", 0.0)
        if path == "fft":
            monkeypatch.setattr(kalker, "FFT_GRID_ELEMENTS", 1)
        grid, solver, h = metro_case(element)
    warm, _, _ = solver.normal(h, 5e4)
    force = 5e4 * (1 + change)
    sizes = record_normal_solve_sizes(monkeypatch)
    p_warm, delta_warm, its_warm = solver.normal(h, force, warm=warm)
    if path == "candidates":
        assert sizes and max(sizes) < grid.nx * grid.ny / 2        # solved on the candidates only
    elif path == "dense":
        assert sizes == [grid.nx * grid.ny]
    else:
        assert sizes == []                                         # the FFT solve
    p_cold, delta_cold, its_cold = solver.normal(h, force)
    assert its_warm < its_cold
    assert delta_warm == pytest.approx(delta_cold, rel=1e-7)
    np.testing.assert_allclose(p_warm, p_cold, rtol=0, atol=1e-6 * p_cold.max())
    assert p_warm.sum() * grid.area == pytest.approx(force, rel=1e-12)


@pytest.mark.parametrize("creep", [(-0.002, 0.005, 0.5), (-0.0005, 0.0, 0.0), (0.0, 0.0, 3.0)])
def test_strip_theory_start_changes_the_steady_solution_only_within_the_tolerance(monkeypatch, creep):
    """Steady rolling from the strip-theory start and from zero traction: the same forces (to 1e-8 of mu N)
    and moment, in fewer Newton iterations from the start (metro case, 0.5 mm)."""
    import contact.kalker.solver as kalker

    grid, solver, h = metro_case(0.5e-3)
    started = solver.solve(h, 5e4, "steady", creep)
    monkeypatch.setattr(kalker, "strip_theory_start", lambda *args: None)
    solver.clear_cache()
    from_zero = solver.solve(h, 5e4, "steady", creep)
    assert started.iterations["tangential"] < from_zero.iterations["tangential"]
    scale = 0.6 * 5e4
    assert abs(started.fx - from_zero.fx) < 1e-8 * scale and abs(started.fy - from_zero.fy) < 1e-8 * scale
    assert abs(started.mz - from_zero.mz) < 1e-8 * scale * 5e-3


def test_cattaneo_mindlin_shift_and_adhesion_radius():
    # sphere R = 50 mm, G = 200 MPa, nu = 0.42, N = 9.1954 N (a = 1 mm), mu = 0.4, Q = 0.875 mu N:
    # c = a (1 - Q/(mu N))^(1/3) = 0.5 a, shift = 3 mu N (2 - nu) / (8 G a) [1 - (1 - Q/(mu N))^(2/3)]
    mu, force = 0.4, 9.1954
    hz, grid, solver, h = hertz_case(10.0, 10.0, force, 200e6, 0.42, n=40, margin=1.08, friction=mu)
    q = 0.875 * mu * force
    res = solver.solve(h, force, mode="shift", tangential_force=(q, 0.0))
    assert res.fx == pytest.approx(q, rel=1e-6)
    radius = math.sqrt(res.n_adhesion * grid.area / math.pi)
    assert radius / hz.a == pytest.approx(0.5, rel=0.03)
    shift = 3 * mu * force * (2 - 0.42) / (8 * 200e6 * hz.a) * (1 - (1 - 0.875) ** (2 / 3))
    assert abs(res.rigid_shift[0]) == pytest.approx(shift, rel=0.03)
    assert res.rigid_shift[0] < 0  # the rigid shift opposes the traction on the upper body
    # adhesion in the centre, slip in an annulus at the edge
    X, Y = grid.mesh()
    r = np.hypot(X, Y)
    assert np.all(r[res.state == ADHESION] < 0.6 * hz.a)
    assert np.all(r[res.state == SLIP] > 0.4 * hz.a)


def test_carter_long_contact_steady_rolling():
    # b = 20 a, steady rolling with kappa = |xi| R / (mu a) = 0.4 on the central strip:
    # |Fx'| / (mu P') = 1 - (1 - kappa)^2 = 0.64 and adhesion length 2 a (1 - kappa) (Carter 1926).
    # With 2D Hertz R = E* a / (2 p0), kappa = |xi| E* / (2 mu p0).
    mu, a, b = 0.3, 1e-3, 20e-3
    hz = hertz_from_semi_axes(a, b, 100e3, G, NU)
    grid = Grid.covering(-1.1 * a, 1.1 * a, -1.12 * b, 1.12 * b, 2.2 * a / 40, 2.24 * b / 15)
    solver = KalkerSolver(grid, G, NU, mu)
    estar = G / (1 - NU)
    kappa = 0.4
    xi = -kappa * 2 * mu * hz.max_pressure / estar
    res = solver.solve(hertz_undeformed_distance(grid, *hz.curvatures), hz.normal_force, "steady", (xi, 0, 0))
    j0 = grid.ny // 2
    assert grid.y[j0] == pytest.approx(0.0, abs=1e-12)
    strip_p = res.pressure[:, j0].sum() * grid.dx
    strip_fx = res.traction_x[:, j0].sum() * grid.dx
    assert abs(strip_fx) / (mu * strip_p) == pytest.approx(1 - (1 - kappa) ** 2, rel=0.02)
    adhesion = np.count_nonzero(res.state[:, j0] == ADHESION) * grid.dx
    assert adhesion == pytest.approx(2 * a * (1 - kappa), rel=0.02)
    # the adhesion zone lies at the leading edge (+x)
    x_adh = grid.x[res.state[:, j0] == ADHESION]
    x_slip = grid.x[res.state[:, j0] == SLIP]
    assert x_adh.min() > x_slip.max()


@pytest.mark.parametrize("a, b, n", [(0.005, 0.005, 50), (0.003, 0.006, 50), (0.006, 0.003, 64)])
def test_steady_linear_theory(a, b, n):
    # n x n elements over 1.06 a x 1.06 b: the discrete contact area exceeds pi a b by about 1 %, which
    # raises the creep forces by 1.3 ... 1.9 %; a/b = 2 needs 64 elements for C22 (2.3 % at 50)
    hz = hertz_from_semi_axes(a, b, 5e4, G, NU)
    grid = Grid.covering(-1.06 * a, 1.06 * a, -1.06 * b, 1.06 * b, 2.12 * a / n, 2.12 * b / n)
    solver = KalkerSolver(grid, G, NU, 0.3)
    h = hertz_undeformed_distance(grid, *hz.curvatures)
    p, _, _ = solver.normal(h, 5e4)
    phi = 1e-7 / math.sqrt(a * b)
    for creep, attr in (((1e-7, 0, 0), "fx"), ((0, 1e-7, 0), "fy"), ((0, 0, phi), "fy")):
        res = solver.solve(h, 5e4, "steady", creep)
        lin = linear_creep_forces(a, b, creep, G, NU)
        assert getattr(res, attr) == pytest.approx(getattr(lin, attr), rel=0.02), (creep, attr)
        assert res.n_slip == 0


def metro_case(dx=1e-3, friction=0.6, **kw):
    """CONTACT's metro case: a = 5, b = 4 mm, N = 50 kN, potential area [-7.5, 7.5] x [-6.5, 6.5] mm."""
    hz = hertz_from_semi_axes(0.005, 0.004, 5e4, G, NU)
    grid = Grid.covering(-7.5e-3, 7.5e-3, -6.5e-3, 6.5e-3, dx)
    return grid, KalkerSolver(grid, G, NU, friction, **kw), hertz_undeformed_distance(grid, *hz.curvatures)


def test_transient_converges_to_steady_state():
    grid, solver, h = metro_case()
    creep = (-0.002, 0.005, 0.5)
    steady = solver.solve(h, 5e4, "steady", creep)
    run = solver.transient()
    history = [run.step(h, 5e4, creep) for _ in range(60)]
    fx = np.array([r.fx for r in history])
    fy = np.array([r.fy for r in history])
    # from rest: the force builds up and reaches the steady value
    assert abs(fx[0]) < 0.25 * abs(steady.fx)
    assert fx[-1] == pytest.approx(steady.fx, rel=1e-3) and fy[-1] == pytest.approx(steady.fy, rel=1e-3)
    patch = 10  # elements along the 10 mm patch
    within = np.flatnonzero((np.abs(fx / steady.fx - 1) > 5e-3) | (np.abs(fy / steady.fy - 1) > 5e-3))
    assert within[-1] + 1 <= 2.5 * patch  # within 0.5 % after about two patch lengths


def test_prescribed_tangential_force_rolling():
    grid, solver, h = metro_case()
    free = solver.solve(h, 5e4, "steady", (-0.001, 0.002, 0.0))
    back = solver.solve(h, 5e4, "steady", (0.0, 0.0, 0.0), tangential_force=(free.fx, free.fy))
    assert back.creepages[0] == pytest.approx(-0.001, rel=1e-4)
    assert back.creepages[1] == pytest.approx(0.002, rel=1e-4)


def test_full_sliding():
    grid, solver, h = metro_case()
    res = solver.solve(h, 5e4, "steady", (0.05, 0.0, 0.0))
    # every element on the bound; the slip directions differ slightly (Poisson coupling), so |F| < mu N
    magnitude = np.hypot(res.traction_x, res.traction_y).sum() * grid.area
    assert magnitude == pytest.approx(0.6 * 5e4, rel=1e-9)
    assert 0.999 * 0.6 * 5e4 < math.hypot(res.fx, res.fy) <= 0.6 * 5e4
    assert res.n_adhesion == 0


def test_frictional_power_and_fields():
    grid, solver, h = metro_case()
    res = solver.solve(h, 5e4, "steady", (-0.002, 0.005, 0.5), speed=8.33)
    assert res.frictional_power > 0
    # dissipation: traction opposes slip element by element
    dot = res.traction_x * res.shift_x + res.traction_y * res.shift_y
    assert np.all(dot[res.state == SLIP] < 0)
    assert np.all(res.shift_x[res.state == ADHESION] == 0)
    df = res.to_pandas()
    assert len(df) == grid.nx * grid.ny and {"pressure", "traction_x", "shift_y", "state"} <= set(df.columns)


@pytest.mark.parametrize("call, message", [
    (lambda s, h: s.solve(h[:-1], 5e4), "shape"),
    (lambda s, h: s.solve(np.where(h > 0, h, np.nan), 5e4), "NaN"),
    (lambda s, h: s.solve(h, -1.0), "normal_force"),
    (lambda s, h: s.solve(h, 5e4, "steady", tangential_force=(0.7 * 5e4, 0)), "not below mu N"),
    (lambda s, h: s.solve(h, 5e4, "rolling"), "mode"),
])
def test_bad_input(call, message):
    grid, solver, h = metro_case()
    with pytest.raises(InputError, match=message):
        call(solver, h)


def test_grid_not_covering_contact():
    hz = hertz_from_semi_axes(0.005, 0.004, 5e4, G, NU)
    grid = Grid.covering(-4e-3, 4e-3, -6e-3, 6e-3, 1e-3)
    solver = KalkerSolver(grid, G, NU, 0.3)
    with pytest.raises(InputError, match="does not cover"):
        solver.solve(hertz_undeformed_distance(grid, *hz.curvatures), 5e4, "normal")
    with pytest.raises(InputError, match="positive"):
        Grid.covering(-1, 1, -1, 1, -1e-3)


def assert_coulomb(res, mu):
    """Coulomb's law element by element: |q| <= mu p; slip elements on the bound with q opposite to S."""
    mag = np.hypot(res.traction_x, res.traction_y)
    bound = mu * res.pressure
    assert np.all(mag <= bound * (1 + 1e-6) + 1e-9 * bound.max())
    slip = res.state == SLIP
    smag = np.hypot(res.shift_x, res.shift_y)
    moving = slip & (smag > 0)
    cos = (res.traction_x * res.shift_x + res.traction_y * res.shift_y)[moving] / (mag * smag)[moving]
    assert np.all(cos < -0.999)
    np.testing.assert_allclose(mag[moving], bound[moving], rtol=1e-6)
    assert np.all(res.shift_x[res.state == ADHESION] == 0)


def test_partial_slip_steady_and_transient_obey_coulomb():
    grid, solver, h = metro_case()
    steady = solver.solve(h, 5e4, "steady", (-0.002, 0.005, 0.5))
    assert 0 < steady.n_slip < steady.n_contact
    assert_coulomb(steady, 0.6)
    run = solver.transient()
    for _ in range(5):
        res = run.step(h, 5e4, (-0.002, 0.005, 0.5))
    assert_coulomb(res, 0.6)


def test_active_set_steady_equals_the_limit_of_transient_steps():
    # full adhesion: the active-set solution of the steady equations and the limit of transient marching are
    # computed independently and must agree
    grid, solver, h = metro_case()
    creep = (-1e-5, 2e-5, 0.01)
    direct = solver.solve(h, 5e4, "steady", creep)
    assert direct.n_slip == 0
    run = solver.transient()
    for _ in range(150):
        res = run.step(h, 5e4, creep)
    assert res.fx == pytest.approx(direct.fx, rel=2e-4)
    assert res.fy == pytest.approx(direct.fy, rel=2e-4)


def test_prescribed_force_in_partial_slip():
    grid, solver, h = metro_case()
    res = solver.solve(h, 5e4, "steady", (0.0, 0.0, 0.0), tangential_force=(5000.0, 0.0))
    assert res.fx == pytest.approx(5000.0, rel=1e-6) and abs(res.fy) < 1e-3
    assert res.creepages[0] < 0 and 0 < res.n_slip < res.n_contact


def test_single_element_asperity_converges():
    grid, solver, h = metro_case()
    h = h.copy()
    h[7, 6] -= 50e-6  # one element 50 um proud: at first it alone carries the load
    res = solver.solve(h, 5e4, "normal")
    assert res.normal_force == pytest.approx(5e4, rel=1e-6)
    assert res.pressure[7, 6] == res.max_pressure and res.n_contact > 10


def test_zero_friction_is_all_slip():
    grid, solver, h = metro_case(friction=0.0)
    res = solver.solve(h, 5e4, "steady", (-0.002, 0.005, 0.5))
    assert res.fx == 0.0 and res.fy == 0.0 and res.n_slip == res.n_contact


def test_too_small_grids_refused():
    with pytest.raises(InputError, match="3 x 3"):
        Grid.covering(-1e-3, 1e-3, -1e-3, 1e-3, 1e-3)
    hz = hertz_from_semi_axes(0.005, 0.004, 5e4, G, NU)
    grid = Grid.covering(-7.5e-3, 7.5e-3, -7.5e-3, 7.5e-3, 5e-3)  # 3 x 3: only the centre element touches
    solver = KalkerSolver(grid, G, NU, 0.3)
    with pytest.raises(InputError, match="smaller elements|does not cover"):
        solver.solve(hertz_undeformed_distance(grid, *hz.curvatures), 5e4, "normal")


def test_steady_fallback_to_marching_is_counted(monkeypatch):
    """The steady solver converges directly on the metro case (no fallback); a steady solve that had to fall
    back to transient marching would say so (issue 12: never silent): counted in the result's iterations and on
    the solver. Transient steps never count one."""
    import contact.kalker.solver as kalker

    grid = Grid.covering(-0.009, 0.009, -0.008, 0.008, 1e-3)
    h = hertz_undeformed_distance(grid, 1.5496431198, 2.1660669487)
    solver = KalkerSolver(grid, 8.2e10, 0.28, 0.6)
    run = solver.transient()
    for _ in range(3):
        run.step(h, 50e3, (-0.002, 0.005, 0.5))
    assert solver.fallbacks == 0
    first = solver.solve(h, 50e3, "steady", (-0.002, 0.005, 0.5))
    assert first.iterations["fallback"] == solver.fallbacks == 0
    assert first.iterations["tangential"] <= 15                   # Newton iterations

    newton = kalker.steady_newton

    def stalling(K, w, g, q, tol, maxit):
        S, slip, its, ok = newton(K, w, g, q, tol, 1)
        return S, slip, its, False

    monkeypatch.setattr(kalker, "steady_newton", stalling)
    before = solver.fallbacks
    marched = solver.solve(h, 50e3, "steady", (-0.002, 0.005, 0.5))
    assert marched.iterations["fallback"] == 1 and solver.fallbacks == before + 1
    assert marched.fx == pytest.approx(first.fx, rel=1e-4)        # the same steady state either way


def test_fft_products_equal_the_dense_ones():
    """The FFT convolutions (contact.convolution) give the dense influence products to round-off: normal, and
    tangential seen one element further on (the transient's u')."""
    from contact.convolution import GridConvolution
    from contact.kalker import Influence
    from contact.kalker.normal import normal_apply
    from contact.kalker.tangential import tangential_displacement

    rng = np.random.default_rng(3)
    grid = Grid.covering(-0.02, 0.02, -0.015, 0.015, 1e-3)
    inf = Influence(grid, G, NU)
    p = rng.random((grid.nx, grid.ny))
    p[p < 0.4] = 0.0
    src = np.flatnonzero(p.ravel() > 0).astype(np.int64)
    dense = np.empty(grid.nx * grid.ny)
    normal_apply(inf.normal, grid.nx, grid.ny, src, p.ravel(), src.size, dense)
    conv = GridConvolution({"normal": inf.normal, "xx": inf.xx, "xy": inf.xy, "yy": inf.yy}, grid.nx, grid.ny)
    np.testing.assert_allclose(conv.apply("normal", conv.spectrum(p)).ravel(), dense, rtol=0,
                               atol=1e-12 * np.abs(dense).max())
    qx, qy = rng.standard_normal((2, grid.nx, grid.ny))
    targets = np.arange(grid.nx * grid.ny, dtype=np.int64)
    ux, uy = np.zeros(targets.size), np.zeros(targets.size)
    tangential_displacement(qx.ravel().copy(), qy.ravel().copy(), inf.xx, inf.xy, inf.yy, grid.nx, grid.ny, 1,
                            targets, ux, uy)
    fx, fy = conv.window(conv.tangential_full(np.stack([qx, qy])), 1).reshape(2, -1)
    scale = max(np.abs(ux).max(), np.abs(uy).max())
    np.testing.assert_allclose(fx, ux, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(fy, uy, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("steady", [False, True])
def test_bounding_box_products_equal_the_dense_coupling(steady):
    """The matrix-free coupling of a contact set (FFT on its bounding box, compiled scatter and gather) equals
    the dense coupling matrix's product to round-off, transient (A) and steady (A - A(x + dx)), for an irregular
    set that touches neither grid edge and one that spans the whole grid."""
    rng = np.random.default_rng(5)
    grid = Grid.covering(-0.012, 0.012, -0.009, 0.009, 1e-3)
    solver = KalkerSolver(grid, G, NU, 0.3)
    X, Y = grid.mesh()
    for inside in ((X / 0.008) ** 2 + (Y / 0.005) ** 2 < 1) & (rng.random(X.shape) > 0.2), np.ones(X.shape, bool):
        p = np.where(inside, 1.0, 0.0)
        from contact.kalker.tangential import contact_list
        idx = contact_list(p.ravel(), grid.nx, grid.ny)
        # a second set with the same bounding box (the cached box convolution and its buffer reused), each
        # product twice with different tractions
        fewer = idx[np.r_[0, 2:idx.size - 2, idx.size - 1]]
        for contact_set in (idx, fewer):
            apply_k, own = solver.fft_coupling(contact_set, steady)
            K = solver.coupling(contact_set, steady)
            for _ in range(2):
                v = rng.standard_normal(2 * contact_set.size)
                expected = K @ v
                np.testing.assert_allclose(apply_k(v), expected, rtol=0, atol=1e-12 * np.abs(expected).max())
            np.testing.assert_allclose(own, np.diagonal(K), rtol=1e-14)


def test_matrix_free_solvers_equal_the_dense_ones(monkeypatch):
    """Metro case at 0.5 mm (CONTACT's grid, 256 contact elements): the FFT normal solve, the matrix-free Newton
    steady solve and 20 matrix-free transient steps give the dense solvers' forces to 1e-8, and their spin moments
    to 1e-8 of |F| times the semi-axis (Mz is a small difference of large moments)."""
    import contact.kalker.solver as kalker

    grid = Grid.covering(-6.25e-3, 6.25e-3, -5e-3, 5e-3, 0.5e-3)
    h = hertz_undeformed_distance(grid, 1.5496431198, 2.1660669487)
    out = []
    for small in (10**9, 10):
        monkeypatch.setattr(kalker, "FFT_GRID_ELEMENTS", small)
        monkeypatch.setattr(kalker, "DENSE_STEADY_ELEMENTS", small)
        monkeypatch.setattr(kalker, "DENSE_TRANSIENT_ELEMENTS", small)
        solver = KalkerSolver(grid, 8.2e10, 0.28, 0.6)
        steady = solver.solve(h, 5e4, "steady", (-0.002, 0.005, 0.5))
        run = solver.transient()
        steps = [run.step(h, 5e4, (-0.002, 0.005, 0.5)) for _ in range(20)]
        out.append([steady.fx, steady.fy, steady.mz, steps[-1].fx, steps[-1].fy, steps[-1].mz, steady.approach])
    dense, free = np.array(out[0]), np.array(out[1])
    forces = [0, 1, 3, 4, 6]
    np.testing.assert_allclose(free[forces], dense[forces], rtol=1e-8)
    np.testing.assert_allclose(free[[2, 5]], dense[[2, 5]], rtol=0, atol=1e-8 * 26e3 * 5e-3)
    # CONTACT on the same grid (spin offset 0): 9159, -25811 N, -0.897 N m
    assert out[0][:3] == [pytest.approx(9159, rel=2e-4), pytest.approx(-25811, rel=2e-4), pytest.approx(-0.897, abs=2e-3)]


def test_fine_grid_beyond_the_dense_limit_matches_contact():
    """Metro case at 0.125 mm, 4040 contact elements (beyond the old dense cap of 3000): steady rolling by
    FFT products and matrix-free Newton equals CONTACT on the same 97 x 80 grid (Fx 9080, Fy -25730 N,
    Mz -0.1430 N m for spin offset 0; 9072, -25760, -0.1574 for 1/6), with no fallback."""
    grid = Grid.covering(-6.0625e-3, 6.0625e-3, -5e-3, 5e-3, 0.125e-3)
    h = hertz_undeformed_distance(grid, 1.5496431198, 2.1660669487)
    for offset, (fx, fy, mz) in ((0.0, (9080, -25730, -0.1430)), (1 / 6, (9072, -25760, -0.1574))):
        res = KalkerSolver(grid, 8.2e10, 0.28, 0.6, spin_offset=offset).solve(h, 5e4, "steady", (-0.002, 0.005, 0.5))
        assert res.n_contact == 4040 and res.iterations["fallback"] == 0
        assert (res.fx, res.fy) == (pytest.approx(fx, rel=2e-4), pytest.approx(fy, rel=2e-4))
        assert res.mz == pytest.approx(mz, abs=5e-4)


def test_a_contact_beyond_the_memory_limit_is_refused_with_its_size():
    grid = Grid.covering(-6.0625e-3, 6.0625e-3, -5e-3, 5e-3, 0.125e-3)
    h = hertz_undeformed_distance(grid, 1.5496431198, 2.1660669487)
    solver = KalkerSolver(grid, 8.2e10, 0.28, 0.6, memory_limit=10**6)
    with pytest.raises(InputError, match=r"4040 contact elements on a 97 x 80 grid would need about .* GB, more "
                                         r"than the limit of 0.00 GB"):
        solver.solve(h, 5e4, "steady", (-0.002, 0.005, 0.5))


def test_grid_centres_are_computed_once_and_read_only():
    grid = Grid.covering(-12e-3, 12e-3, -18e-3, 18e-3, 1e-3)
    X, Y = grid.mesh()
    assert grid.mesh()[0] is X and grid.x is grid.x
    np.testing.assert_array_equal(X[:, 0], grid.x)
    np.testing.assert_array_equal(Y[0], grid.y)
    np.testing.assert_allclose(grid.x, -11.5e-3 + 1e-3 * np.arange(24), atol=1e-15)
    for a in (grid.x, grid.y, X, Y):
        with pytest.raises(ValueError):
            a[0] = 1.0
    assert grid == Grid.covering(-12e-3, 12e-3, -18e-3, 18e-3, 1e-3)     # equality by the grid's fields only
