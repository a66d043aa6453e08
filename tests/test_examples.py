"""The examples run and show what they claim."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_reference_geometry_example(tmp_path):
    res = load("reference_geometry").main(tmp_path)
    assert (tmp_path / "reference_geometry.png").stat().st_size > 10_000
    # the flange jump of the approaching wheel: several mm of dr within 0.1 mm of shift, beyond 6 mm
    assert res["dr_jump"] > 5e-3 and abs(res["largest_dr_jump_at_shift"]) > 0.006


def test_creep_curves_example(tmp_path):
    res = load("creep_curves").main(tmp_path)
    assert (tmp_path / "creep_curves.png").exists()
    for bound in ("parabolic", "elliptic"):
        f = res[bound]
        assert np.all(np.diff(f) > -1e-12)          # monotone in creepage
        assert f[0] == pytest.approx(res["linear"][0], rel=0.02)  # linear theory at small creepage
        assert f[-1] >= 0.98                        # saturation at mu N


def test_transient_rolling_example(tmp_path):
    res = load("transient_rolling").main(tmp_path)
    assert (tmp_path / "transient_rolling.png").exists()
    assert res["settled_patch_lengths"] <= 2.5  # within 0.5 % of steady after about two patch lengths


def test_corrugated_rail_contact_example(tmp_path):
    res = load("corrugated_rail_contact").main(tmp_path, wavelengths=1.0)
    assert (tmp_path / "corrugated_rail_contact.png").exists()
    assert res["max_shift"] == pytest.approx(res["geometric_shift"], rel=0.1)
    lo, hi = res["pressure_range"]
    assert lo < res["hertz_pressure"] < hi


def test_spin_convergence_example_matches_contact(tmp_path):
    """Steady rolling beside CONTACT on the same grids, both spin discretisations: Fx, Fy within 0.02 %, Mz
    within 0.002 N m (CONTACT prints 4-5 digits) at 1 and 0.5 mm on the metro case, Fy / (mu N) within 2e-4 on
    Kalker's 8 x 4 mm case; errors against the fine-grid limit fall with the element size; no fallback."""
    module = load("spin_convergence")
    res = module.main(tmp_path)
    ref = module.REFERENCE
    for dx in (1e-3, 0.5e-3):
        for off, r in res["metro"][dx].items():
            fx, fy, mz = ref["metro"][dx][off]
            assert (r["fx"], r["fy"]) == (pytest.approx(fx, rel=2e-4), pytest.approx(fy, rel=2e-4))
            assert abs(r["mz"] - mz) <= 2e-3
    for off, r in res["kalker_8x4"][0.4e-3].items():
        assert r["fy_per_mu_n"] == pytest.approx(ref["kalker_8x4_fy_per_mu_n"][0.4e-3][off], abs=2e-4)
    for off in module.SPIN_OFFSETS.values():
        errors = [abs(res["metro"][dx][off]["error_against_limit"][0]) for dx in (1e-3, 0.5e-3, 0.25e-3)]
        assert errors[0] > errors[1] > errors[2]
    assert all(r["fallback"] == 0 for by in res["metro"].values() for r in by.values())
    assert (tmp_path / "spin_convergence.md").is_file()
