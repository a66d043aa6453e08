"""Physical plausibility where the study is built (issue "hostile input II", point 7): a value outside its stated
physical range, a name that cannot be a directory, or a key that would be dropped is refused when the config is
loaded or the study built, with one ``error:`` line naming the key, so ``corrsim iterate --dry-run`` refuses what
the run would fail on (or compute nonsense from)."""

import pytest
from click.testing import CliRunner

from cli import main
from corrsim.study.config import load_config
from corrsim.errors import ConfigError
from corrsim.study.study import build_study
from corrsim.study.vehicle import merge_vehicle_parameters


def _refused(tmp_path, text, message, dry_run=True):
    """``corrsim iterate [--dry-run]`` on the config ``text``: exit 2, one ``error:`` line holding ``message``,
    nothing written."""
    path = tmp_path / "study.toml"
    path.write_text(text)
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["iterate", *(["--dry-run"] if dry_run else []), "--config", str(path),
                                    "--out", str(out)])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2, res.output[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output[-2000:]
    assert message in lines[0], lines[0]
    assert not out.exists()
    return lines[0]


def _accepted(tmp_path, text):
    path = tmp_path / "study.toml"
    path.write_text(text)
    res = CliRunner().invoke(main, ["iterate", "--dry-run", "--config", str(path), "--out", str(tmp_path / "run")])
    assert res.exit_code == 0, res.output[-2000:]
    assert not (tmp_path / "run").exists()


# --------------------------------------------------------------------------- 1. stiffness, mass, geometry ranges
@pytest.mark.parametrize("text, message", [
    ("[vehicle]\ncar_mass = 1e308\n", "vehicle.car_mass = 1e+308 kg is outside 1000-500000 kg"),
    ("[vehicle]\ncar_mass = 10.0\n", "vehicle.car_mass = 10 kg is outside 1000-500000 kg"),
    ("[vehicle]\nprimary_stiffness = [5e6, 1e308, 1e6, 0.0, 0.0, 0.0]\n", "vehicle.primary_stiffness[1] = 1e+308"),
    ("[vehicle]\nsecondary_damping = [-1.0, 2e4, 3e4, 0.0, 0.0, 0.0]\n", "vehicle.secondary_damping[0] = -1"),
    ("[vehicle]\nbogie_inertia = [1800.0, 1e308, 3500.0]\n", "vehicle.bogie_inertia[1] = 1e+308"),
    ("[vehicle]\naxle_box_mass = 1e308\n", "vehicle.axle_box_mass = 1e+308 kg"),
    ("[track_model]\npad_stiffness_vertical = 1e308\n", "track_model.pad_stiffness_vertical = 1e+308 N/m is outside"),
    ("[track_model]\nballast_stiffness_lateral = 1e308\n", "track_model.ballast_stiffness_lateral = 1e+308 N/m"),
    ("[track_model]\nrail_mass = 1e308\n", "track_model.rail_mass = 1e+308 kg is outside"),
    ("[track_model]\npad_damping_lateral = 1e308\n", "track_model.pad_damping_lateral = 1e+308 N s/m"),
    ("[track_model]\nrail_ground_stiffness_roll = 1e308\n", "track_model.rail_ground_stiffness_roll = 1e+308"),
    ("[track_model]\nrail_seat_width = 1e308\n", "track_model.rail_seat_width = 1e+308 m is outside"),
    ("[track_model]\nmoving = false\nsleeper_mass = 1e308\n", "track_model.sleeper_mass = 1e+308 kg"),
    ("[track]\nradius = 1e308\n", "track.radius = 1e+308 m is outside"),
    ("[track]\ntangent_length = 1e308\n", "track.tangent_length = 1e+308 m is outside"),
    ("[track]\ntransition_length = 1e308\n", "track.transition_length = 1e+308 m is outside"),
    ("[wear]\nhardness = 1e308\n", "wear.hardness = 1e+308 Pa is outside"),
    ("[profiles]\nsmoothing = 1e308\n", "profiles.smoothing = 1e+308 m^3 is outside"),
    # these overflowed into a traceback (OverflowError) or a math domain error before
    ("[contact]\nhalf_length = 1e308\n", "contact.half_length = 1e+308 m is outside"),
    ("[contact]\nhalf_width = 1e308\n", "contact.half_width = 1e+308 m is outside"),
    ("[mesh]\ndx = 1e308\n", "mesh.dx = 1e+308 m is outside"),
    ("[roughness]\nshortest = 0.0\n", "roughness.shortest = 0 m is outside"),
    ("[roughness]\nlongest = -1.0\n", "roughness.longest = -1 m is outside"),
    # the wear is ramped in and out at both ends: a section as long as its two ramps has no rail for the spectra
    ("[section]\nlength = 0.6\n[mesh]\nramp_length = 0.3\n", "leaves no rail between its two ramps"),
])
def test_values_outside_their_physical_range_are_refused_by_the_dry_run(tmp_path, text, message):
    line = _refused(tmp_path, text, message)
    assert "(" in line and line.rstrip().endswith(")")          # the range's basis, in words


def test_the_real_run_applies_the_same_checks_as_the_dry_run(tmp_path):
    for dry_run in (True, False):
        _refused(tmp_path, "[vehicle]\ncar_mass = 1e308\n", "vehicle.car_mass = 1e+308 kg", dry_run)
        _refused(tmp_path, "[track_model]\npad_stiffness_vertical = 1e308\n", "pad_stiffness_vertical", dry_run)
        _refused(tmp_path, "[wear]\ncoefficient = 1e308\n", "wear.coefficient = 1e+308", dry_run)


def test_a_traffic_class_override_is_checked_against_the_ranges(tmp_path):
    text = ('[[traffic]]\nname = "heavy"\nshare = 1.0\n[traffic.vehicle]\ncar_mass = 1e308\n')
    _refused(tmp_path, text, "vehicle.car_mass = 1e+308 kg is outside")
    text = ('[[traffic]]\nname = "spread"\nshare = 1.0\n[traffic.distribution]\nparameter = "vehicle.car_mass"\n'
            'kind = "normal"\nmean = 30000.0\nstd = 1e6\npoints = 3\n')
    _refused(tmp_path, text, "vehicle.car_mass = -1702050.8")     # the quadrature's lowest point


class _Model:
    """A model module's stand-in."""

    __name__ = "mymodel"

    def __init__(self, parameters, ranges):
        self.PARAMETERS = parameters
        self.PARAMETER_RANGES = ranges


def test_a_model_declares_its_parameter_ranges():
    model = _Model({"mass": 100.0, "k": (1.0, 2.0), "name": "x"},
                   {"mass": (10.0, 1000.0, "kg", "a trolley"), "k": (0.0, 10.0, "N/m: springs")})
    assert merge_vehicle_parameters(model, {"mass": 500.0, "k": [3.0, 4.0]})["mass"] == 500.0
    with pytest.raises(ConfigError, match=r"^vehicle.mass = 5000 kg is outside 10-1000 kg \(a trolley\)$"):
        merge_vehicle_parameters(model, {"mass": 5000.0})
    with pytest.raises(ConfigError, match=r"vehicle.k\[1\] = 11 is outside 0-10 \(N/m: springs\)"):
        merge_vehicle_parameters(model, {"k": [1.0, 11.0]})
    # the model's own defaults are checked too, and so is the declaration
    with pytest.raises(ConfigError, match="model 'mymodel': its default mass = 1 kg is outside 10-1000 kg"):
        merge_vehicle_parameters(_Model({"mass": 1.0}, {"mass": (10.0, 1000.0, "kg", "a trolley")}), {})
    for bad in ({"massx": (1.0, 2.0, "kg")}, {"mass": (2.0, 1.0, "kg")}, {"mass": (1.0,)},
                {"mass": (float("nan"), 2.0, "kg")}, {"name": (0.0, 1.0, "-")}):
        with pytest.raises(ConfigError, match="PARAMETER_RANGES"):
            merge_vehicle_parameters(_Model({"mass": 100.0, "name": "x"}, bad), {})
    # a model without ranges is taken as it is
    plain = _Model({"mass": 1e308}, {})
    del plain.PARAMETER_RANGES
    assert merge_vehicle_parameters(plain, {})["mass"] == 1e308


def test_the_reference_vehicle_declares_a_range_for_every_number():
    from models import c20

    numbers = {k for k, v in c20.PARAMETERS.items() if not isinstance(v, (bool, str))}
    assert numbers == set(c20.PARAMETER_RANGES)
    merge_vehicle_parameters(c20, {})                   # its defaults lie inside
    for key, value in c20.PARAMETERS.items():
        if key in c20.PARAMETER_RANGES:
            low, high = c20.PARAMETER_RANGES[key][:2]
            assert all((low is None or low <= v) and (high is None or v <= high)
                       for v in (value if isinstance(value, tuple) else (value,)))


def test_every_track_parameter_has_a_range_that_holds_its_default():
    from dataclasses import fields

    from corrsim.study.schema import TRACK_MODEL_RANGES
    from models.track_model import TrackParameters

    assert set(TRACK_MODEL_RANGES) == {f.name for f in fields(TrackParameters)}
    for f in fields(TrackParameters):
        assert TRACK_MODEL_RANGES[f.name].problem(f.default) is None, f.name
        assert TRACK_MODEL_RANGES[f.name].basis


def test_every_default_lies_inside_its_range_and_the_examples_still_load():
    from pathlib import Path

    build_study(load_config())
    for path in sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml")):
        if path.name in ("contact_case.toml", "wheel_rail_case.toml", "kalker_transient.toml"):
            continue                                    # case files of ``corrsim contact``, not studies
        load_config(path)


# --------------------------------------------------------------------------- 2. absurd values with results today
@pytest.mark.parametrize("text, message", [
    ("[vehicle]\ncar_height = -100.0\n", "vehicle.car_height = -100 m is outside"),
    ("[vehicle]\nhalf_wheelbase = 0.0\n", "vehicle.half_wheelbase = 0 m is outside"),
    ("[vehicle]\nbogie_half_distance = 0.9\n", "vehicle.half_wheelbase"),      # the bogies' wheelsets overlap
    ('[roughness]\nkind = "harmonic"\nwavelengths = [0.05]\namplitudes = [1e308]\n',
     "roughness.amplitudes[0] = 1e+308 m is outside"),
    ("[roughness]\nlateral_amplitude = 1e308\n", "roughness.lateral_amplitude = 1e+308 m is outside"),
    ('[roughness]\nkind = "harmonic"\nwavelengths = [1e308]\namplitudes = [1e-6]\n',
     "roughness.wavelengths[0] = 1e+308 m is outside"),
    ("[section]\nlength = 1e-6\n", "section.length"),                      # a one-node rail mesh along the rail
    ("[mesh]\nnu = 2\n", "mesh.nu = 2"),                                      # a rail mesh 1 mm wide
    ("[contact]\nwheelsets = [1, 1]\n", "contact.wheelsets lists wheelset 1 twice"),
    ("[wear]\ncoefficient = 1e308\n", "wear.coefficient = 1e+308 is outside"),
    ("[roughness]\nshortest = 0.5\nlongest = 0.1\n", "roughness.shortest (0.5 m) must be below roughness.longest"),
    ("[study]\npasses = 9007199254740992\npasses_per_iteration = 9007199254740992\n",
     "study.passes = 9007199254740992 passages is outside 1-1e+08 passages"),
    ("[study]\npasses = 9007199254740000\npasses_per_iteration = 2000\n", "study.passes = 9007199254740000"),
])
def test_absurd_values_are_refused_with_their_key_and_range(tmp_path, text, message):
    _refused(tmp_path, text, message)


def test_values_at_the_edges_of_their_ranges_still_load(tmp_path):
    _accepted(tmp_path, "[study]\npasses = 100000000\npasses_per_iteration = 100000000\n")
    _accepted(tmp_path, "[vehicle]\ncar_mass = 1000.0\nhalf_wheelbase = 1.2\n")
    _accepted(tmp_path, "[contact]\nwheelsets = [1, 2, 3, 4]\n")
    # the shortest section holds one re-evaluation grid (2.4 cm) and, with its ramps, 4 mesh spacings between them
    _accepted(tmp_path, "[section]\nlength = 0.024\n[mesh]\nramp_length = 0.0\n")
    _accepted(tmp_path, "[section]\nlength = 0.604\n")


# --------------------------------------------------------------------------- 3. names that become directories
@pytest.mark.parametrize("name, message", [
    ("a" * 250, "is 250 bytes"),               # traffic/<name>/ is fine, dynamics_<name> is not
    ("\u00e9" * 150, "is 300 bytes"),          # 150 characters, 300 bytes in UTF-8
])
def test_a_traffic_class_name_too_long_for_a_directory_is_refused(tmp_path, name, message):
    text = f'[[traffic]]\nname = "{name}"\nshare = 1.0\n'
    line = _refused(tmp_path, text, message)
    assert "traffic[1].name" in line and "255" in line


def test_a_traffic_class_name_that_fits_is_accepted_and_bad_characters_are_refused(tmp_path):
    _accepted(tmp_path, f'[[traffic]]\nname = "{"a" * 246}"\nshare = 1.0\n')
    for name, message in (("a/b", "traffic[1].name"), ("a\\u0000b", "traffic[1].name"),
                          ("a\\nb", "traffic[1].name"), ("..", "traffic[1].name")):
        _refused(tmp_path, f'[[traffic]]\nname = "{name}"\nshare = 1.0\n', message)
    # a distribution's classes are <name>-<i>: the base name leaves room for the suffix
    text = (f'[[traffic]]\nname = "{"a" * 245}"\nshare = 1.0\n[traffic.distribution]\nparameter = "speed"\n'
            'kind = "uniform"\nlow = 20.0\nhigh = 30.0\npoints = 2\n')
    _refused(tmp_path, text, "traffic[1].name")


def test_traffic_class_names_that_differ_only_in_case_are_refused(tmp_path):
    """On a case-insensitive file system (macOS, Windows) the two classes would share one directory."""
    text = '[[traffic]]\nname = "Fast"\nshare = 0.5\n[[traffic]]\nname = "fast"\nshare = 0.5\n'
    _refused(tmp_path, text, "differ only in case")


def test_a_sweep_label_too_long_for_a_directory_is_refused_before_any_run(tmp_path):
    from corrsim.studies.sweep import plan

    keys = ["pad_stiffness_vertical", "pad_stiffness_lateral", "ballast_stiffness_vertical",
            "ballast_stiffness_lateral", "rail_ground_stiffness_vertical", "rail_ground_stiffness_lateral"]
    values = {f"track_model.{k}": [6.123456789e7] for k in keys}      # one run, its label 290 bytes
    with pytest.raises(ConfigError, match="run directory name .* is 302 bytes of UTF-8, more than 255"):
        plan(load_config(), values, tmp_path / "sweep")
    assert not (tmp_path / "sweep").exists()
    assert len(plan(load_config(), dict(list(values.items())[:2]), tmp_path / "sweep")) == 1


# --------------------------------------------------------------------------- 4. flexible wheelsets per class
def test_flexible_wheelsets_of_a_traffic_class_are_honoured_and_saved(tmp_path):
    text = ('[vehicle]\nflexible_wheelsets = [1, 2]\n'
            '[[traffic]]\nname = "a"\nshare = 0.5\n'
            '[[traffic]]\nname = "b"\nshare = 0.5\n[traffic.vehicle]\nflexible_wheelsets = [4]\ncar_mass = 29000.0\n')
    path = tmp_path / "study.toml"
    path.write_text(text)
    config = load_config(path)
    study = build_study(config)
    flexible = {cls.name: s.flexible_wheelsets for cls, s in study.traffic}
    assert flexible == {"a": (True, True, False, False), "b": (False, False, False, True)}
    assert study.traffic[1][1].vehicle_parameters["car_mass"] == 29000.0
    # the run directory's config.toml keeps it: a resumed run is the same study
    (tmp_path / "saved.toml").write_text(config.to_toml())
    again = load_config(tmp_path / "saved.toml")
    assert again == config
    _accepted(tmp_path, text)


def test_bad_flexible_wheelsets_of_a_traffic_class_are_refused(tmp_path):
    base = '[[traffic]]\nname = "b"\nshare = 1.0\n'
    _refused(tmp_path, base + '[traffic.vehicle]\nflexible_wheelsets = [9]\n',
             "traffic class 'b': vehicle.flexible_wheelsets: wheelset 9 does not exist")
    _refused(tmp_path, base + '[traffic.vehicle]\nflexible_wheelsets = [0]\n', "traffic[1].vehicle.flexible_wheelsets")
    _refused(tmp_path, base + '[traffic.vehicle]\nflexible_wheelsets = ["x"]\n',
             "traffic[1].vehicle.flexible_wheelsets[0]: expected int")
    text = (base + '[traffic.distribution]\nparameter = "vehicle.flexible_wheelsets"\nkind = "table"\n'
            'values = [1.0, 2.0]\n')
    _refused(tmp_path, text, "traffic[1].distribution.parameter: vehicle.flexible_wheelsets")
