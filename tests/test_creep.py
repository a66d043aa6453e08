"""Kalker's creep coefficients and linear theory."""

import csv

import pytest

from contact import InputError, kalker_coefficients, linear_creep_forces
from contact.creep import COEFFICIENT_TABLE as _TABLE


def _reference_rows(reference_dir):
    with open(reference_dir / "kalker_coefficients.csv") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def test_embedded_table_equals_reference_csv(reference_dir):
    rows = _reference_rows(reference_dir)
    assert len(rows) == 20
    for row in rows:
        case = 0 if row["case"] == "a_lt_b" else 1
        i = int(round(float(row["g"]) * 10)) - 1
        for k, name in enumerate(("C11", "C22", "C23")):
            for n, nu in enumerate(("0", "025", "05")):
                assert _TABLE[case, k, i, n] == float(row[f"{name}_nu{nu}"])


@pytest.mark.parametrize("nu, col", [(0.0, 0), (0.25, 1), (0.5 - 1e-12, 2)])
def test_table_nodes_reproduced(nu, col):
    for case, ratio in ((0, 0.3), (1, 1 / 0.3)):
        c = kalker_coefficients(ratio, nu)
        assert c.c11 == pytest.approx(_TABLE[case, 0, 2, col], rel=1e-9)
        assert c.c22 == pytest.approx(_TABLE[case, 1, 2, col], rel=1e-9)
        assert c.c23 == pytest.approx(_TABLE[case, 2, 2, col], rel=1e-9)


def test_circle_values_and_interpolation():
    # a = b, nu = 0.25: C11 4.12, C22 3.67, C23 1.47 (Kalker table E.3)
    c = kalker_coefficients(1.0, 0.25)
    assert (c.c11, c.c22, c.c23) == pytest.approx((4.12, 3.67, 1.47))
    # nu = 0.28 lies between the nu = 0.25 and nu = 0.5 columns
    c28 = kalker_coefficients(1.0, 0.28)
    assert 4.12 < c28.c11 < 5.20 and 3.67 < c28.c22 < 3.98 and 1.47 < c28.c23 < 1.63
    # linear in g between rows
    mid = kalker_coefficients(0.55, 0.25)
    assert mid.c11 == pytest.approx(0.5 * (3.62 + 3.72), rel=1e-9)


def test_asymptotes_join_table_at_g_0p1():
    # Kalker's small-g asymptotes are approximations; they must land near the g = 0.1 row
    for ratio in (0.0999, 1 / 0.0999):
        below = kalker_coefficients(ratio, 0.25)
        at = kalker_coefficients(0.1 if ratio < 1 else 10.0, 0.25)
        for name in ("c11", "c22", "c23"):
            assert getattr(below, name) == pytest.approx(getattr(at, name), rel=0.06)


def test_linear_theory_circle_values():
    # a = b = 5 mm, nu = 0.25, G = 82 GPa: Kalker's C11 = 4.12, C22 = 3.67, C23 = 1.47, C33 = 1.19
    a = b = 0.005
    g = 8.2e10
    lin = linear_creep_forces(a, b, (1e-4, 0.0, 0.0), g, 0.25)
    assert lin.fx == pytest.approx(-8.2e10 * 25e-6 * 4.12 * 1e-4, rel=1e-9)  # -844.6 N
    lin = linear_creep_forces(a, b, (0.0, 1e-4, 0.0), g, 0.25)
    assert lin.fy == pytest.approx(-752.35, rel=1e-4)
    assert lin.mz == pytest.approx(8.2e10 * 1.25e-7 * 1.47 * 1e-4, rel=1e-9)  # spin moment from eta
    lin = linear_creep_forces(a, b, (0.0, 0.0, 0.1), g, 0.25)
    assert lin.fy == pytest.approx(-8.2e10 * 1.25e-7 * 1.47 * 0.1, rel=1e-9)
    assert lin.mz == pytest.approx(-8.2e10 * 6.25e-10 * 1.19 * 0.1, rel=1e-9)


def test_bad_input():
    with pytest.raises(InputError):
        kalker_coefficients(-1.0, 0.28)
    with pytest.raises(InputError):
        kalker_coefficients(1.0, 0.5)
    with pytest.raises(InputError):
        linear_creep_forces(0.0, 0.004, (0, 0, 0), 8.2e10, 0.28)
