"""Hostile values in otherwise well-formed input: non-physical materials, loads, curvatures, profile points,
unit factors and smoothing, a wheel given as a rail, a negated 'canted' marker, non-numeric or too few measured
receptance rows and a calibration that leaves the physical ranges, non-finite or non-positive option values.
Each gives one ``error:`` line and exit code 2, never a traceback nor a silently absurd result."""

import math
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cli import main

ROOT = Path(__file__).resolve().parents[1]
PROFILES = ROOT.parent / "shared" / "reference" / "profiles"
CASE = (ROOT / "examples" / "contact_case.toml").read_text()
WHEEL_RAIL_CASE = (ROOT / "examples" / "wheel_rail_case.toml").read_text()
needs_profiles = pytest.mark.skipif(not PROFILES.is_dir(), reason="reference profiles not present")


def _fails_cleanly(args, message):
    """The command exits 2 with exactly one line, starting with 'error:' and holding ``message``."""
    res = CliRunner().invoke(main, [str(a) for a in args])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2, res.output[-3000:]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output[-3000:]
    assert message in lines[0], lines[0]
    assert "Traceback" not in res.output
    return lines[0]


def _case(tmp_path, text, name="c.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _profile_csv(path, profile, every=1):
    """A profile as a two-column CSV in mm (the module's conventions)."""
    y, z = profile.points_lateral[::every], profile.points_height[::every]
    path.write_text("lateral_mm,height_mm\n" + "\n".join(f"{a * 1e3:.6f},{b * 1e3:.6f}" for a, b in zip(y, z)))
    return path


# ---------------------------------------------------------------- 1: material
@pytest.mark.parametrize("value", ["1e308", "1e13", "1e-300", "5e8"])
def test_a_contact_case_with_a_non_physical_shear_modulus_is_refused(tmp_path, value):
    path = _case(tmp_path, CASE.replace("shear_modulus = 8.2e10", f"shear_modulus = {value}"))
    _fails_cleanly(["contact", "solve", path, "--json"], "material.shear_modulus must lie between 1 GPa and 1000 GPa")


def test_a_wheel_rail_case_with_a_non_physical_shear_modulus_is_refused(tmp_path):
    path = _case(tmp_path, WHEEL_RAIL_CASE.replace("shear_modulus = 8.2e10", "shear_modulus = 1e308"))
    _fails_cleanly(["contact", "solve", path, "--json"], "material.shear_modulus must lie between 1 GPa and 1000 GPa")


def test_a_poisson_ratio_outside_0_to_half_is_refused(tmp_path):
    for value in ("-0.1", "0.5", "0.7"):
        path = _case(tmp_path, CASE.replace("poisson_ratio = 0.28", f"poisson_ratio = {value}"))
        _fails_cleanly(["contact", "solve", path, "--json"], "poisson_ratio must satisfy 0 <= nu < 0.5")


# ---------------------------------------------------------------- 2: load and curvatures
@pytest.mark.parametrize("value", ["1e35", "2e7", "0.5"])
def test_a_normal_force_outside_its_physical_range_is_refused(tmp_path, value):
    path = _case(tmp_path, CASE.replace("normal_force = 82000.0", f"normal_force = {value}"))
    _fails_cleanly(["contact", "solve", path, "--json"], "load.normal_force must lie between 1 N and 10 MN")


def test_extreme_curvatures_cannot_get_round_the_semi_axis_ratio_limit(tmp_path):
    hertz = CASE.replace('method = "fastsim"', 'method = "hertz"')
    path = _case(tmp_path, hertz.replace("semi_axes = [0.008, 0.004]", "curvatures = [1e-3, 1e7]"))
    _fails_cleanly(["contact", "solve", path, "--json"], "geometry.curvatures must lie between 0.01 and 10000 1/m")
    # curvatures each in range whose Hertz ellipse is not a wheel-rail contact patch
    path = _case(tmp_path, hertz.replace("semi_axes = [0.008, 0.004]", "curvatures = [0.01, 1e4]")
                 .replace("normal_force = 82000.0", "normal_force = 1e7")
                 .replace("shear_modulus = 8.2e10", "shear_modulus = 1e9"))
    _fails_cleanly(["contact", "solve", path, "--json"], "Hertz semi-axes")
    # and an ordinary case still solves
    path = _case(tmp_path, hertz.replace("semi_axes = [0.008, 0.004]", "curvatures = [0.8464, 2.406]"))
    assert CliRunner().invoke(main, ["contact", "solve", str(path), "--json"]).exit_code == 0


# ---------------------------------------------------------------- 3: profile points, unit factors, smoothing
def _prr_with(tmp_path, name, edit):
    text = (PROFILES / "MBench_UIC60_v3.prr").read_text()
    lines = text.splitlines()
    start = next(k for k, line in enumerate(lines) if line.strip() == "point.begin")
    points = [k for k in range(start + 1, len(lines)) if lines[k].strip() and lines[k].strip()[0] in "-+0123456789"]
    path = tmp_path / name
    path.write_text("\n".join(edit(lines, points)) + "\n")
    return path


@needs_profiles
def test_a_profile_point_far_beyond_a_profile_is_refused(tmp_path):
    def far(lines, points):
        lines = list(lines)
        y, z = lines[points[200]].split()[:2]
        lines[points[200]] = f"{y} 1e308"
        return lines

    _fails_cleanly(["contact", "geometry", "--rail", _prr_with(tmp_path, "far.prr", far)], "beyond 1 m")

    def far_lateral(lines, points):
        lines = list(lines)
        y, z = lines[points[200]].split()[:2]
        lines[points[200]] = f"1e308 {z}"
        return lines

    _fails_cleanly(["contact", "geometry", "--rail", _prr_with(tmp_path, "wide.prr", far_lateral)], "beyond 1 m")
    (tmp_path / "far.csv").write_text("0,0\n10,-1\n20,-2\n1e308,-3\n40,-4\n")
    _fails_cleanly(["contact", "geometry", "--rail", tmp_path / "far.csv"], "beyond 1 m")


@needs_profiles
def test_an_absurd_unit_factor_is_refused(tmp_path):
    def factor(lines, points):
        return [line.replace("+1.000000000000000e+03", "1e-300") if "units.len.f" in line else line for line in lines]

    _fails_cleanly(["contact", "geometry", "--rail", _prr_with(tmp_path, "unit.prr", factor)], "beyond 1 m")


@needs_profiles
def test_smoothing_outside_its_range_is_refused(tmp_path):
    from contact import ProfileError, read_profile

    for value in (1e300, 1e-3, -1e-9, math.inf):
        with pytest.raises(ProfileError, match=r"smoothing must lie between 0 and 0.0001 m\^3"):
            read_profile(PROFILES / "MBench_UIC60_v3.ban", smoothing=value)
    assert read_profile(PROFILES / "MBench_UIC60_v3.ban", smoothing=1e-9).smoothing == 1e-9
    cfg = tmp_path / "study.toml"
    cfg.write_text(f'[profiles]\nsmoothing = 1e300\nrail_left = "{PROFILES / "MBench_UIC60_v3.ban"}"\n')
    _fails_cleanly(["iterate", "--dry-run", "--config", cfg, "--out", tmp_path / "run"], "smoothing")


# ---------------------------------------------------------------- 4: a wheel file as a rail, a rail as a wheel
def test_a_wheel_profile_given_as_the_rail_is_refused(tmp_path):
    from contact import wheel_s1002

    wheel = _profile_csv(tmp_path / "wheel.csv", wheel_s1002(), every=5)
    _fails_cleanly(["contact", "geometry", "--rail", wheel, "--shifts", "0"], "is it a wheel profile?")
    case = WHEEL_RAIL_CASE.replace('rail = "50E3"', f'rail = "{wheel}"')
    _fails_cleanly(["contact", "solve", _case(tmp_path, case), "--json"], "is it a wheel profile?")


def test_a_rail_profile_given_as_the_wheel_is_refused(tmp_path):
    from contact import rail_50e3

    rail = _profile_csv(tmp_path / "rail.csv", rail_50e3(), every=5)
    _fails_cleanly(["contact", "geometry", "--wheel", rail, "--shifts", "0"], "a rail profile?")
    # also with its crown moved to where a wheel's flange would be (another origin of the lateral axis)
    r = rail_50e3()
    shifted = tmp_path / "shifted_rail.csv"
    shifted.write_text("\n".join(f"{(a - 0.045) * 1e3:.6f},{b * 1e3:.6f}"
                                 for a, b in zip(r.points_lateral[::5], r.points_height[::5])))
    _fails_cleanly(["contact", "geometry", "--wheel", shifted, "--shifts", "0"], "a rail profile?")
    case = WHEEL_RAIL_CASE.replace('wheel = "S1002"', f'wheel = "{shifted}"')
    _fails_cleanly(["contact", "solve", _case(tmp_path, case), "--json"], "a rail profile?")


def test_every_reference_and_built_in_profile_passes_the_shape_check(tmp_path):
    """No real wheel or rail is refused: the built-ins, the Manchester benchmark files (as read and mirrored
    twice), the example's worn wheel and the S1002 cut short at its flange (test_profiles' round trip)."""
    from contact import TrackSetup, rail_50e3, read_profile, wheel_s1002
    from contact.geometry import check_profile_orientation
    from contact.profiles import rail_60e1

    wheels = [wheel_s1002(), read_profile(ROOT / "examples" / "data" / "worn_s1002.csv", kind="wheel")]
    s = np.linspace(-0.06, 0.05, 600)
    (tmp_path / "cut.csv").write_text("\n".join(f"{a * 1e3:.6f},{b * 1e3:.6f}"
                                                for a, b in zip(s, wheel_s1002().height(s))))
    wheels.append(read_profile(tmp_path / "cut.csv", kind="wheel"))
    rails = [rail_50e3(), rail_60e1()]
    if PROFILES.is_dir():
        wheels.append(read_profile(PROFILES / "MBench_S1002_v3.prw"))
        rails += [read_profile(PROFILES / "MBench_UIC60_v3.prr"), read_profile(PROFILES / "MBench_UIC60_v3.ban"),
                  read_profile(PROFILES / "MBench_UIC60_v3.ban").transformed(mirror=True).transformed(mirror=True)]
    for wheel in wheels:
        for rail in rails:
            check_profile_orientation(TrackSetup(wheel=wheel, rail=rail, inclination=0.0))


# ---------------------------------------------------------------- 5: the canted marker
@needs_profiles
@pytest.mark.parametrize("comment, canted", [
    ("UIC60 rail profile v3 for Manchester Contact Benchmark - already canted; reference point not SIMPACK "
     "standard", True),
    ("UIC60 - pre-canted 1:40", True),
    ("UIC60, already inclined", True),
    ("UIC60 rail profile - not already canted", False),
    ("UIC60 rail profile - not  already canted", False),
    ("UIC60 rail profile, never already canted", False),
    ("UIC60 rail profile: neither already canted nor inclined", False),
    ("UIC60 rail profile, not-already canted", False),
    ("UIC60 rail profile, no pre-canting; already canted: no", False),
    ("upright UIC60 (canted in the track model)", False),
])
def test_the_canted_marker_is_read_exactly(tmp_path, comment, canted):
    from contact import read_profile

    def comment_of(lines, points):
        return [f"    comment        = '{comment}'   ! Comment" if line.strip().startswith("comment") else line
                for line in lines]

    assert read_profile(_prr_with(tmp_path, "c.prr", comment_of)).canted is canted


# ---------------------------------------------------------------- 6: measured receptance
def _receptance_csv(path, rows, magnitude, direction="vertical"):
    f = np.geomspace(50.0, 600.0, max(rows, 1))[:rows]
    path.write_text(f"frequency,{direction}_magnitude,{direction}_phase\n"
                    + "".join(f"{a:.3f},{magnitude},{-10.0 - a / 20.0:.2f}\n" for a in f))
    return path


def test_measured_receptance_magnitudes_written_as_booleans_are_refused(tmp_path):
    _fails_cleanly(["track", "calibrate", _receptance_csv(tmp_path / "m.csv", 12, "True")], "not numbers")


@pytest.mark.parametrize("rows", [0, 1, 2, 3])
def test_too_few_measured_rows_are_refused(tmp_path, rows):
    _fails_cleanly(["track", "calibrate", _receptance_csv(tmp_path / "m.csv", rows, "1e-9")],
                   "at least 4 frequencies")


def test_a_calibration_leaving_the_physical_ranges_is_refused_not_reported_as_a_fit(tmp_path):
    # a receptance of 1 m/N at every frequency: no track; the unbounded fit ends at a rail of 1e-33 kg
    _fails_cleanly(["track", "calibrate", _receptance_csv(tmp_path / "m.csv", 12, "1.0")],
                   "outside its physical range")


def test_the_range_check_of_the_fitted_parameters():
    from dataclasses import replace

    from contact.errors import InputError
    from corrsim.study.schema import TRACK_MODEL_RANGES
    from corrsim.studies.track_calibration import check_fitted_ranges
    from models.track_model import CALIBRATED, TrackParameters

    assert set(CALIBRATED) <= set(TRACK_MODEL_RANGES)
    check_fitted_ranges(TrackParameters(), CALIBRATED)                  # the reference track lies inside
    with pytest.raises(InputError, match="rail_mass = 5e-32 kg is outside its physical range"):
        check_fitted_ranges(replace(TrackParameters(), rail_mass=5e-32), CALIBRATED)
    with pytest.raises(InputError, match="pad_stiffness_vertical"):
        check_fitted_ranges(replace(TrackParameters(), pad_stiffness_vertical=1e13), ["pad_stiffness_vertical"])
    check_fitted_ranges(replace(TrackParameters(), pad_stiffness_vertical=1e13), ["rail_mass"])   # not fitted


# ---------------------------------------------------------------- 7: option values
@pytest.mark.parametrize("value", ["nan", "-1", "0", "inf"])
def test_a_non_finite_or_non_positive_max_frequency_is_refused(value):
    _fails_cleanly(["modes", "coupled", "--rigid", "--max-frequency", value], "--max-frequency")


def test_workers_below_one_are_refused_by_every_command(tmp_path):
    _fails_cleanly(["optimise", "--vary", "study.speed=25:35", "--budget", "2", "--workers", "0",
                    "--out", tmp_path / "o"], "--workers")
    _fails_cleanly(["sweep", "--friction", "0.3", "--workers", "0", "--out", tmp_path / "s"], "--workers")
    _fails_cleanly(["validate", "--quick", "--workers", "0", "--out", tmp_path / "v"], "--workers")
    _fails_cleanly(["optimise", "--vary", "study.speed=25:35", "--workers", "-3", "--out", tmp_path / "o"],
                   "--workers")
    for path in ("o", "s", "v"):
        assert not (tmp_path / path).exists()
