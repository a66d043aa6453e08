"""The corrsim command line: contact solve, contact geometry, bench; bad input exits with code 2."""

import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cli import main
from contact import fastsim, hertz_from_curvatures, linear_creep_forces

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "contact_case.toml"
KEYS = {"method", "normal_force", "fx", "fy", "mz", "semi_axes", "max_pressure", "approach", "n_contact",
        "n_adhesion", "n_slip"}


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


def write_case(tmp_path, text):
    path = tmp_path / "case.toml"
    path.write_text(text)
    return path


BASE = """
[material]
shear_modulus = 8.2e10
poisson_ratio = 0.28
[friction]
coefficient = 0.3
[geometry]
{geometry}
[load]
normal_force = {force}
[kinematics]
creepages = [0.0, -6.25e-4, 0.625]
[solver]
method = "{method}"
grid = [40, 40]
"""


def case_text(geometry="semi_axes = [0.008, 0.004]", force="82000.0", method="fastsim"):
    return BASE.format(geometry=geometry, force=force, method=method)


def test_contact_solve_example_json():
    res = run("contact", "solve", EXAMPLE, "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert KEYS <= set(out)
    ref = fastsim(0.008, 0.004, 82e3, (0.0, -6.25e-4, 0.625), 0.3, 8.2e10, 0.28, (40, 40))
    assert out["fy"] == pytest.approx(ref.fy) and out["mz"] == pytest.approx(ref.mz)
    assert out["n_contact"] == 1600 and out["n_adhesion"] + out["n_slip"] == 1600
    # CONTACT's FASTSIM (parabolic bound) gives Fy / (mu N) between -0.61 and -0.64 for this case
    assert -0.66 < out["fy"] / (0.3 * 82e3) < -0.60


def test_contact_solve_hertz_from_curvatures(tmp_path):
    path = write_case(tmp_path, case_text("curvatures = [1.0, 3.0]", "50000.0", "hertz"))
    out = json.loads(run("contact", "solve", path, "--json").output)
    ref = hertz_from_curvatures(1.0, 3.0, 5e4, 8.2e10, 0.28)
    assert out["semi_axes"] == pytest.approx(list(ref.semi_axes))
    assert out["max_pressure"] == pytest.approx(ref.max_pressure)
    assert out["fx"] is None and out["n_slip"] is None


def test_contact_solve_linear_and_text(tmp_path):
    path = write_case(tmp_path, case_text(method="linear"))
    out = json.loads(run("contact", "solve", path, "--json").output)
    ref = linear_creep_forces(0.008, 0.004, (0.0, -6.25e-4, 0.625), 8.2e10, 0.28)
    assert out["fy"] == pytest.approx(ref.fy)
    text = run("contact", "solve", path)
    assert text.exit_code == 0 and "Fy =" in text.output


@pytest.mark.parametrize("text, message", [
    (case_text().replace("poisson_ratio = 0.28", "poisson_ratio = 0.5"), "poisson_ratio"),
    (case_text(force="-5.0"), "normal_force must be positive"),
    (case_text().replace("coefficient = 0.3", "coefficient = -0.1"), "friction.coefficient"),
    (case_text().replace("[load]", "[load]\nspeed = 3"), "unknown key 'speed' in [load]"),
    (case_text() + "\n[extra]\na = 1\n", "unknown section [extra]"),
    (case_text().replace("[material]\nshear_modulus = 8.2e10\npoisson_ratio = 0.28\n", ""), "missing section [material]"),
    (case_text(method="kalkr"), "solver.method"),
    (case_text("semi_axes = [0.008]"), "semi_axes must be a list of 2"),
    (case_text("semi_axes = [0.008, 0.004]\ncurvatures = [1.0, 2.0]"), "exactly one of"),
    ("[material\nshear_modulus = 1", "malformed TOML"),
])
def test_contact_solve_bad_input(tmp_path, text, message):
    res = run("contact", "solve", write_case(tmp_path, text), "--json")
    assert res.exit_code == 2
    assert res.output.startswith("error: ") and message in res.output
    assert len(res.output.strip().splitlines()) == 1


@pytest.mark.parametrize("text, message", [
    (case_text(force="1" + "0" * 400), "too large"),
    (case_text().replace("grid = [40, 40]", "grid = [9223372036854775807, 1]"), "solver.grid"),
    (case_text().replace("grid = [40, 40]", "grid = [1e300, 1]"), "solver.grid"),
    (case_text().replace("grid = [40, 40]", "grid = [40.5, 40]"), "solver.grid"),
    (case_text("semi_axes = [1e-300, 1e-300]"), "semi_axes must lie"),
    (case_text("semi_axes = [1.0, 1e-9]"), "semi_axes must lie"),
    (case_text().replace("creepages = [0.0, -6.25e-4, 0.625]", "creepages = [1e308, 1e308, 1e308]"), "creepages"),
    (case_text(force="nan"), "must be finite"),
    (case_text(force="true"), "must be a number"),
])
def test_contact_solve_extreme_values(tmp_path, text, message):
    res = run("contact", "solve", write_case(tmp_path, text), "--json")
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output


def test_contact_solve_binary_file(tmp_path):
    path = tmp_path / "bin.toml"
    path.write_bytes(b"\xff\xfe x")
    res = run("contact", "solve", path)
    assert res.exit_code == 2 and "not a UTF-8 text file" in res.output


def test_contact_solve_missing_file(tmp_path):
    res = run("contact", "solve", tmp_path / "absent.toml")
    assert res.exit_code == 2 and "cannot read" in res.output


def test_geometry_json_rows():
    res = run("contact", "geometry", "--shifts", "-0.002:0.008:0.002", "--json")
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)
    assert [round(r["lateral_shift"], 6) for r in rows] == [-0.002, 0.0, 0.002, 0.004, 0.006, 0.008]
    for row in rows:
        for side in ("left", "right"):
            assert 1 <= len(row[side]) <= 2
            assert {"rail_lateral", "wheel_lateral", "rolling_radius", "contact_angle", "curvatures"} <= set(row[side][0])
    # at +8 mm the right (approaching) wheel runs on its flange
    assert rows[-1]["right"][-1]["contact_angle"] > 0.85  # about 57 deg
    assert rows[-1]["right"][-1]["wheel_lateral"] < -0.035


def test_geometry_table_text():
    res = run("contact", "geometry")
    assert res.exit_code == 0, res.output
    assert "equivalent conicity at 3 mm amplitude" in res.output
    assert len(res.output.splitlines()) == 2 + 21 + 2


def test_geometry_with_benchmark_files(profiles_dir):
    res = run("contact", "geometry", "--rail", profiles_dir / "MBench_UIC60_v3.prr", "--wheel",
              profiles_dir / "MBench_S1002_v3.prw", "--inclination", "0", "--nominal-radius", "0.46",
              "--shifts", "0.006", "--json")
    assert res.exit_code == 0, res.output
    right = json.loads(res.output)[0]["right"][0]
    assert right["track_lateral"] == pytest.approx(0.7249, abs=3e-4)


@pytest.mark.parametrize("args, message", [
    (["--shifts", "0:1"], "START:STOP:STEP"),
    (["--shifts", "0.01:0:0.001"], "STOP >= START"),
    (["--gauge", "-1"], "gauge must be positive"),
    (["--shifts", "0:1:1e-320"], "too many values"),
    (["--inclination", "-0.1"], "inclination must be"),
    (["--nominal-radius", "0.001"], "too small"),
    (["--shifts", "0.2"], "no rigid contact"),
])
def test_geometry_bad_options(args, message):
    res = run("contact", "geometry", *args)
    assert res.exit_code == 2
    assert message in res.output


@pytest.mark.parametrize("text, message", [
    # a zigzag deep in a flank: the hidden point is dropped, the rest is too coarse for the spline
    ("0,0\n2,1\n1,2\n3,3\n4,4\n", "too irregular"),
    # a zigzag on the running surface (0.5 mm below the top): disordered points, refused as such
    ("-4,0\n-2,3.5\n-3,3.7\n0,4\n3,3\n4,0\n", "not strictly monotone"),
    ("0,0\n1,0\n. .\n2,0\n3,0\n", "not two numbers"),
    ("0,0\n1,0\n1.2.3, 4\n2,0\n3,0\n", "not two numbers"),
    ("0,0\n1e12,0\n2e12,0\n3e12,0\n", "units mm"),
])
def test_geometry_bad_profile_file(tmp_path, text, message):
    bad = tmp_path / "rail.csv"
    bad.write_text(text)
    res = run("contact", "geometry", "--rail", bad)
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output


def test_geometry_rail_file_as_wheel_refused(profiles_dir):
    res = run("contact", "geometry", "--wheel", profiles_dir / "MBench_UIC60_v3.ban", "--shifts", "0")
    assert res.exit_code == 2 and "no flange" in res.output


def test_usage_errors_are_one_line():
    for args in (["contact", "geometry", "--inclination", "abc"], ["contact", "solve"], ["nosuch"]):
        res = run(*args)
        assert res.exit_code == 2, args
        assert res.output.startswith("error: ") and len(res.output.strip().splitlines()) == 1


def test_bench_quick_json():
    res = run("bench", "--quick", "--skip-dynamics", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    timings = ("fastsim_solves_per_s", "fastsim_solves_per_s_40x40", "fastsim_single_call_us",
               "geometry_table_build_s", "kalker_transient_steps_per_s")
    assert all(math.isfinite(out[k]) and out[k] > 0 for k in timings)
    assert "continuation_190_205_wall_s" not in out and "full_run_0_205_wall_s" not in out   # --skip-dynamics
    # the Kalker scaling cases: the metro case's grids at 1 and 0.5 mm (CONTACT's), their memory and the time split
    one, half = out["kalker_scaling"]
    assert (one["element_size"], one["grid"], half["element_size"], half["grid"]) == (0.001, [13, 10], 0.0005, [25, 20])
    # the influence coefficients of a regular grid are stored per element offset: memory grows as the number
    # of elements (4 times for half the element size), not as its square
    assert 3.5 < half["influence_bytes"] / one["influence_bytes"] < 4.5
    for case in (one, half):
        assert case["normal_ms_per_step"] + case["tangential_ms_per_step"] <= case["ms_per_step"] * 1.0001
        assert case["normal_ms_per_step"] + case["tangential_ms_per_step"] >= 0.5 * case["ms_per_step"]
        assert case["tolerance"] == 1e-8 and case["steady_ms_per_case"] > 0
        assert case["fallback_count"] == 0                  # the steady solver converges directly
    assert out["fallback_count"] == 0 and out["wheel_rail_case_s"] > 0 and out["wheel_rail"]["contact_elements"] > 1000
    # CONTACT's steady forces of the metro case on the same grid (spin offset 0): 9271, -25755 N at 1 mm
    assert one["steady_forces"][:2] == pytest.approx([9271, -25755], rel=2e-4)


def test_the_fast_and_careful_studies_are_compared_band_by_band():
    """bench --compare-accurate's comparison: the largest final-band difference over the bands both runs have,
    each wheelset's worn volume relative to the careful run's, both dominant wavelengths."""
    from corrsim.studies.bench import compare_studies

    careful = {"band_levels": [{"wavelength": 0.1, "final_db": 6.5}, {"wavelength": 0.04, "final_db": -7.9},
                               {"wavelength": 0.02, "final_db": -20.0}],
               "wear_volume": {"1": 2.0e-6, "2": 1.0e-6}, "dominant_wavelength": 0.1}
    fast = {"band_levels": [{"wavelength": 0.1, "final_db": 6.6}, {"wavelength": 0.04, "final_db": -7.6}],
            "wear_volume": {"1": 2.002e-6, "2": 0.99e-6}, "dominant_wavelength": 0.04}
    out = compare_studies(fast, careful)
    assert out["max_band_difference_db"] == pytest.approx(0.3) and out["bands"] == 2
    assert out["worn_volume_difference"] == pytest.approx({"1": 1e-3, "2": -1e-2})
    assert out["dominant_wavelength"] == {"fast": 0.04, "accurate": 0.1}


def test_console_script_installed():
    exe = shutil.which("corrsim") or str(Path(sys.executable).parent / "corrsim")
    proc = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "contact" in proc.stdout


KALKER = """
[material]
shear_modulus = 8.2e10
poisson_ratio = 0.28
[friction]
coefficient = 0.6
[geometry]
semi_axes = [0.005, 0.004]
[load]
normal_force = 50000.0
{load}
[kinematics]
creepages = [-0.002, 0.005, 0.5]
speed = 8.333
{steps}
[solver]
method = "kalker"
mode = "{mode}"
element_size = [0.001, 0.001]
potential_area = [-0.0075, 0.0075, -0.0065, 0.0065]
"""


@pytest.mark.parametrize("mode", ["normal", "steady", "transient"])
def test_contact_solve_kalker_modes(tmp_path, mode):
    path = write_case(tmp_path, KALKER.format(load="", mode=mode, steps="steps = 25" if mode == "transient" else ""))
    fields = tmp_path / "fields.npz"
    res = run("contact", "solve", path, "--json", "--fields", fields)
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["mode"] == mode and out["grid"] == [15, 13]
    assert out["normal_force"] == pytest.approx(5e4)
    assert out["max_pressure"] == pytest.approx(3 * 5e4 / (2 * math.pi * 0.005 * 0.004), rel=0.05)
    with np.load(fields) as z:
        assert z["pressure"].shape == (15, 13)
        assert z["pressure"].sum() * 1e-6 == pytest.approx(5e4, rel=1e-6)
    if mode == "transient":
        assert len(out["history"]) == 25 and out["history"][-1]["fx"] == pytest.approx(out["fx"])
    if mode != "normal":
        assert out["fx"] > 0 and out["fy"] < 0 and out["frictional_power"] > 0


def test_contact_solve_kalker_shift_with_force(tmp_path):
    text = KALKER.format(load="tangential_force = [10000.0, 0.0]", mode="shift", steps="").replace(
        "creepages = [-0.002, 0.005, 0.5]\n", "")
    out = json.loads(run("contact", "solve", write_case(tmp_path, text), "--json").output)
    assert out["fx"] == pytest.approx(1e4, rel=1e-6)
    assert out["shift"][0] < 0 and len(out["shift"]) == 2


def test_contact_solve_kalker_npz_geometry(tmp_path):
    x = (np.arange(15) - 7) * 1e-3
    y = (np.arange(13) - 6) * 1e-3
    h = 1.5496 * x[:, None] ** 2 + 2.166 * y[None, :] ** 2
    np.savez(tmp_path / "h.npz", x=x, y=y, h=h)
    text = KALKER.format(load="", mode="normal", steps="").replace("semi_axes = [0.005, 0.004]",
                                                         'undeformed_distance = "h.npz"')
    out = json.loads(run("contact", "solve", write_case(tmp_path, text), "--json").output)
    assert out["semi_axes"] is None and out["n_contact"] > 50
    np.savez(tmp_path / "h.npz", x=x, y=y, h=h[:-1])
    res = run("contact", "solve", write_case(tmp_path, text), "--json")
    assert res.exit_code == 2 and "shape" in res.output


@pytest.mark.parametrize("change, message", [
    (("element_size = [0.001, 0.001]", "element_size = [-0.001, 0.001]"), "element_size"),
    (("potential_area = [-0.0075, 0.0075, -0.0065, 0.0065]", "potential_area = [-0.003, 0.003, -0.0065, 0.0065]"),
     "does not cover"),
    (('mode = "normal"', 'mode = "rolling"'), "solver.mode"),
    (("[load]\nnormal_force = 50000.0\n", "[load]\nnormal_force = 50000.0\ntangential_force = [40000.0, 0.0]\n"),
     "not below mu N"),
])
def test_contact_solve_kalker_bad_input(tmp_path, change, message):
    text = KALKER.format(load="", mode="normal", steps="").replace(*change)
    if "tangential_force" in change[1]:
        text = text.replace('mode = "normal"', 'mode = "steady"')
    res = run("contact", "solve", write_case(tmp_path, text), "--json")
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output


def test_kalker_example_case():
    res = run("contact", "solve", EXAMPLE.parent / "kalker_transient.toml", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert out["mode"] == "transient" and len(out["history"]) == 30


def test_track_receptance_and_calibrate(tmp_path):
    res = run("track", "receptance", "--json")
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)["receptance"]
    assert rows[0]["frequency"] == pytest.approx(10.0) and rows[-1]["frequency"] == pytest.approx(600.0)
    assert all(r["cross_magnitude"] > 0 for r in rows)
    # a study's own track: without the lever the cross receptance vanishes; rigid rails are refused
    flat = tmp_path / "flat.toml"
    flat.write_text("[track_model]\nrail_height = 0.0\nrail_centroid_height = 0.0\nsleeper_seat_height = 0.0\n"
                    "pad_stiffness_lateral = 9e7\n")
    out = json.loads(run("track", "receptance", "--config", flat, "--json").output)
    assert out["parameters"]["pad_stiffness_lateral"] == 9e7
    assert all(r["cross_magnitude"] == 0 for r in out["receptance"])
    rigid = tmp_path / "rigid.toml"
    rigid.write_text("[track_model]\nmoving = false\n")
    res = run("track", "receptance", "--config", rigid)
    assert res.exit_code == 2 and res.output.startswith("error:") and "rigid rails" in res.output
    path = tmp_path / "measured.csv"
    path.write_text("frequency,vertical_magnitude,vertical_phase\n" + "\n".join(
        f"{r['frequency']},{r['vertical_magnitude']},{r['vertical_phase']}" for r in rows if r["frequency"] >= 50))
    out = json.loads(run("track", "calibrate", path, "--json").output)
    assert out["parameters"]["pad_stiffness_vertical"] == pytest.approx(65e6, rel=1e-3)
    assert out["rms_log_error"] < 1e-6
    # --config: start from the study's track and keep its geometry (here without the lateral lever)
    from dataclasses import replace

    from models.track_model import TrackParameters, receptance

    truth = replace(TrackParameters(), rail_height=0.0, rail_centroid_height=0.0, sleeper_seat_height=0.0,
                    pad_stiffness_vertical=8e7)
    f = np.geomspace(50, 600, 40)
    h = receptance(truth, f, "vertical")
    path.write_text("frequency,vertical_magnitude,vertical_phase\n" + "\n".join(
        f"{float(a)!r},{float(abs(b))!r},{float(np.degrees(np.angle(b)))!r}" for a, b in zip(f, h)))
    out = json.loads(run("track", "calibrate", path, "--config", flat, "--out", tmp_path / "fit.toml", "--json").output)
    assert out["parameters"]["rail_height"] == 0.0 and out["parameters"]["sleeper_seat_height"] == 0.0
    assert out["parameters"]["pad_stiffness_vertical"] == pytest.approx(8e7, rel=1e-3)
    assert out["rms_log_error"] < 1e-6
    res = run("track", "calibrate", path, "--config", rigid)
    assert res.exit_code == 2 and res.output.startswith("error:")
    words = tmp_path / "words.csv"
    words.write_text("frequency,vertical_magnitude,vertical_phase\n50,one,-10\n")
    res = run("track", "calibrate", words)
    assert res.exit_code == 2 and res.output.startswith("error:") and "not numbers" in res.output
    bad = tmp_path / "bad.csv"
    bad.write_text("f,x\n1,2\n")
    res = run("track", "calibrate", bad)
    assert res.exit_code == 2 and "frequency" in res.output


def test_modes_wheelset_json():
    res = run("modes", "wheelset", "--modes", "8", "--json")
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert {"mass", "inertia", "modes"} <= set(out) and len(out["inertia"]) == 3
    assert len(out["modes"]) == 8 and out["modes"][0]["label"] == "first antisymmetric torsion"
    assert run("modes", "wheelset", "--modes", "0").exit_code == 2


def test_simulate_short_passage_and_continuation(tmp_path):
    import pandas as pd

    first = tmp_path / "run1"
    res = run("simulate", "--rigid", "--from", "175", "--to", "175.05", "--restart-at", "175.03", "--out", first, "--json")
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    assert len(summary["wheelsets"]) == 4 and {"left", "right"} <= set(summary["wheelsets"][0])
    for name in ("contacts.parquet", "summary.json", "state.npz", "run.json"):
        assert (first / name).is_file()
    df = pd.read_parquet(first / "contacts.parquet")
    # one sample per millimetre of the 50 mm travelled, eight wheels in contact each time after the first
    # sample (the placed car, its wheels just touching the rails, carries no load yet: no rows at t = 0)
    assert abs(df.t.nunique() - 50) <= 2 and df.t.min() == pytest.approx(1e-3 / (30 / 3.6), rel=1e-9)
    assert (df.normal_force > 0).all() and df[df.t > 0].groupby("t").size().min() >= 8
    second = tmp_path / "run2"
    res = run("simulate", "--rigid", "--from", "175", "--to", "175.05", "--from-state", first, "--out", second, "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["start"] == pytest.approx(175.03, abs=1e-6)
    # a run that writes its restart state only at the end (no split inside the run)
    whole = tmp_path / "run3"
    assert run("simulate", "--rigid", "--from", "175", "--to", "175.05", "--restart-at", "175.05",
               "--out", whole).exit_code == 0
    keys = ["sample", "wheelset", "side", "slot"]

    def read(path):
        d = pd.read_parquet(path)
        d["sample"] = np.round(d.t * 1e6).astype(int)        # microseconds: exact sample times differ by ulps
        return d.sort_values(keys).reset_index(drop=True)

    one = read(whole / "contacts.parquet")
    split = read(first / "contacts.parquet")
    # relative 1e-9 of each force and of the wheel load (50 kN): a patch being born starts from zero force, and
    # the ulps the sample times differ by move a 716 N newborn by 1e-6 N (relative 1.4e-9)
    np.testing.assert_allclose(split.normal_force, one.normal_force, rtol=1e-9, atol=1e-9 * 5e4)
    # the continuation equals the uninterrupted run on the contact forces (relative 1e-6)
    cont = read(second / "contacts.parquet")
    merged = cont.merge(one, on=keys, suffixes=("_cont", "_one"))
    assert len(merged) == len(cont) and cont.t.min() >= (0.03 - 1e-9) / (30 / 3.6)
    for col in ("normal_force", "fx", "fy"):
        np.testing.assert_allclose(merged[f"{col}_cont"], merged[f"{col}_one"], rtol=1e-6, atol=1e-6 * 5e4)


@pytest.mark.parametrize("args, message", [
    (["--rail-surface", "missing.npz"], "cannot read rail surface"),
    (["--model", "no.such.model"], "unknown vehicle model"),
    (["--from", "180", "--to", "179"], "must lie beyond"),
    (["--friction", "-1"], "friction"),
])
def test_simulate_bad_input(tmp_path, args, message):
    res = run("simulate", "--rigid", *args, "--out", tmp_path / "run")
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output


def test_simulate_with_the_second_vehicle_model(tmp_path):
    model = Path(__file__).resolve().parents[1] / "examples" / "vehicle_stiff_bogie.py"
    res = run("simulate", "--model", model, "--from", "175", "--to", "175.03", "--out", tmp_path / "run")
    assert res.exit_code == 0, res.output
    run_info = json.loads((tmp_path / "run" / "run.json").read_text())
    assert run_info["parameters"]["half_wheelbase"] == 1.10
    bad = tmp_path / "broken.py"
    bad.write_text("PARAMETERS = {}\n")
    res = run("simulate", "--model", bad, "--out", tmp_path / "run2")
    assert res.exit_code == 2 and "lacks build" in res.output


def test_a_study_that_derails_ends_with_exit_1_and_one_line(tmp_path):
    """200 km/h on the reference curve's 120 m circle (25 m/s^2 of uncompensated lateral acceleration): the
    leading wheelset leaves the high rail within 0.1 s. The study was valid input and ran; the vehicle did
    not stay on the track: exit 1 (not 2, bad input), one line naming the wheelset, the time and the position,
    and no restart state left behind."""
    out = tmp_path / "derail"
    res = subprocess.run([sys.executable, "-c", "import cli; cli.main()", "simulate", "--speed", "200", "--from",
                          "150", "--to", "175", "--out", str(out)], capture_output=True, text=True, timeout=600)
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert res.returncode == 1, res.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: the dynamics failed: "), res.stderr[-2000:]
    assert "wheelset 1" in lines[0] and "derailed at t = " in lines[0] and "track position" in lines[0]
    assert not (out / "state.npz").exists() and not (out / "contacts.parquet").exists()


def test_a_derailment_while_settling_for_the_modes_is_one_line():
    """`modes coupled` settles the car in the curve before it linearises: at 200 km/h it derails there. That was
    a traceback; it is the same exit 1 and one line as a derailing passage."""
    res = subprocess.run([sys.executable, "-c", "import cli; cli.main()", "modes", "coupled", "--rigid", "--speed",
                          "200"], capture_output=True, text=True, timeout=600)
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert res.returncode == 1, res.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: the dynamics failed: wheel "), res.stderr[-2000:]
    assert "derailed at t = " in lines[0] and "track position" in lines[0]
