"""Wheel-rail contact problems stated from profiles (corrsim contact solve with [geometry] wheel and rail),
beside CONTACT's Manchester benchmark output (examples/mbench_a22_left.ref_out of eve70a/CONTACT, left wheel,
case A-2.2: S1002 on UIC60, 10 kN vertical, mu 0.3, 0.2 mm elements)."""

import json

import pytest
from click.testing import CliRunner

from cli import main

# CONTACT's reference output, cases 5, 11, 21 (lateral shift mm, yaw mrad of its input; CONTACT's yaw is minus
# corrsim's, and its xi, Fx have the other sign): rail and wheel positions of the contact reference (mm, in
# corrsim's profile coordinates: + field side), contact angle (rad), FN, FX, FS (N), max pressure (MPa), elements
# in contact, the wheel's pitch rate VPITCH (rad/s) at VS = 2000 mm/s
CONTACT_A22 = {
    5: dict(shift=2.0, yaw=4.8, u=-4.027, s=8.566, angle=0.0134, fn=10040, fx=546.3, fs=-2961.0, pmax=466,
            ncon=830, vpitch=4.34591970),
    11: dict(shift=5.0, yaw=12.0, u=-2.637, s=13.114, angle=0.0088, fn=10030, fx=837.8, fs=-2889.0, pmax=553,
             ncon=692, vpitch=4.33536370),
    21: dict(shift=10.0, yaw=24.0, u=-3.435, s=22.540, angle=0.0115, fn=10020, fx=2196.0, fs=-2054.0, pmax=744,
             ncon=515, vpitch=4.24363750),
}


def case_text(profiles_dir, shift_mm, yaw_mrad, vpitch, extra=""):
    return f"""
[material]
shear_modulus = 8.2e10
poisson_ratio = 0.28
[friction]
coefficient = 0.3
[geometry]
wheel = "{profiles_dir / 'MBench_S1002_v3.prw'}"
rail = "{profiles_dir / 'MBench_UIC60_v3.prr'}"
inclination = 0.0
nominal_radius = 0.46
lateral_shift = {shift_mm * 1e-3}
yaw = {-yaw_mrad * 1e-3}
[load]
vertical_force = 10000.0
[kinematics]
speed = 2.0
angular_velocity = {vpitch}
[solver]
method = "kalker"
mode = "steady"
element_size = [0.0002, 0.0002]
{extra}"""


def solve(tmp_path, text):
    path = tmp_path / "case.toml"
    path.write_text(text)
    return CliRunner().invoke(main, ["contact", "solve", str(path), "--json"])


@pytest.mark.parametrize("number", sorted(CONTACT_A22))
def test_manchester_benchmark_beside_contact(number, profiles_dir, tmp_path):
    """Positions on rail and wheel within 0.2 mm, contact angle within 3e-4 rad, FN, FX, FS within 1 % (of
    mu N for the tangential forces), maximum pressure within 1 %, contact elements within 2 %; one patch, no
    fallback."""
    ref = CONTACT_A22[number]
    res = solve(tmp_path, case_text(profiles_dir, ref["shift"], ref["yaw"], ref["vpitch"]))
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert len(out["patches"]) == 1 and out["fallback"] == 0
    p = out["patches"][0]
    assert abs(p["rail_u"] * 1e3 - ref["u"]) <= 0.2 and abs(p["wheel_s"] * 1e3 - ref["s"]) <= 0.2
    assert p["contact_angle"] == pytest.approx(ref["angle"], abs=3e-4)
    assert p["normal_force"] == pytest.approx(ref["fn"], rel=0.01)
    mu_n = 0.3 * ref["fn"]
    assert abs(-p["fx"] - ref["fx"]) <= 0.01 * mu_n and abs(p["fs"] - ref["fs"]) <= 0.01 * mu_n
    assert p["max_pressure"] / 1e6 == pytest.approx(ref["pmax"], rel=0.01)
    assert p["n_contact"] == pytest.approx(ref["ncon"], rel=0.02)
    assert out["total_forces"]["vertical"] == pytest.approx(10000.0, rel=1e-4)


@pytest.mark.parametrize("number", [1, *sorted(CONTACT_A22)])
def test_manchester_contact_reference_location_beside_contact(number, profiles_dir, tmp_path):
    """CONTACT places a patch's contact reference at the centre of the rigid interpenetration (squared-gap
    weights); corrsim reports that point beside its pressure centre: within 0.2 mm of CONTACT's on rail and
    wheel, also for case 1 (centred), whose gap is flat to 10 um over 14 mm and whose pressure centre lies 0.4 mm
    from it."""
    ref = CONTACT_A22.get(number, dict(shift=0.0, yaw=0.0, u=-8.660, s=1.8726, vpitch=4.3481181))
    res = solve(tmp_path, case_text(profiles_dir, ref["shift"], ref["yaw"], ref["vpitch"]))
    assert res.exit_code == 0, res.output
    (p,) = json.loads(res.output)["patches"]
    centre = p["interpenetration_centre"]
    assert abs(centre["rail_u"] * 1e3 - ref["u"]) <= 0.2 and abs(centre["wheel_s"] * 1e3 - ref["s"]) <= 0.2
    if number == 1:
        assert abs(p["rail_u"] - centre["rail_u"]) > 2e-4          # the pressure centre is another point here


def test_bad_wheel_rail_cases(profiles_dir, tmp_path):
    """Profiles that do not meet, a vertical force that cannot be carried, a patch beyond the memory limit, a
    mode other than steady, an unknown key: one error line each, exit 2."""
    base = case_text(profiles_dir, 0.0, 0.0, 4.3481181)
    cases = [
        (base.replace("lateral_shift = 0.0", "lateral_shift = 0.08"), "do not meet"),
        (base.replace("vertical_force = 10000.0", "vertical_force = 1e11"), "cannot be carried"),
        (base.replace("element_size = [0.0002, 0.0002]", "element_size = [0.00002, 0.00002]"), "more than"),
        (base.replace('mode = "steady"', 'mode = "transient"'), "steady rolling"),
        (base.replace("inclination = 0.0", "inclination = 0.0\ncant = 1"), "unknown key"),
    ]
    for text, message in cases:
        res = solve(tmp_path, text)
        assert res.exit_code == 2, (message, res.output)
        assert res.output.startswith("error: ") and message in res.output, res.output
        assert len(res.output.strip().splitlines()) == 1


def test_candidates_on_separate_grids_share_consistent_gaps(profiles_dir, tmp_path, monkeypatch):
    """Candidates kept apart (merging only within 0.1 rad) at a lateral shift of -4 mm: a tread point (0.11 rad)
    and a gauge-corner point (0.26 rad, 0.11 mm above the rail in the rigid geometry) on grids of their own,
    from one wheel pose. Each grid's gap is the pose's vertical gap times its own cosine, so the gauge corner stays
    open and the tread carries the whole force (with one common offset the gauge corner started 1.3 mm inside the
    rail and the case failed)."""
    import corrsim.cases.wheel_rail_case as wrc

    monkeypatch.setattr(wrc, "MERGE_ANGLE", 0.1)
    res = solve(tmp_path, case_text(profiles_dir, -4.0, 0.0, 4.3481181))
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["total_forces"]["vertical"] == pytest.approx(10000.0, rel=1e-4)
    assert len(out["patches"]) == 1 and out["patches"][0]["contact_angle"] == pytest.approx(0.108, abs=0.005)
