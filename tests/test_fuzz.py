"""Property-based: generated contact cases, study configs and option values never give a traceback.

Each command either succeeds (exit 0) or prints exactly one line starting with ``error:`` and exits with 2.
The inputs are what a careless or hostile user could type: wrong types, NaN, +-inf, huge and negative numbers,
empty strings and lists, nested tables. The example counts are bounded (about a minute in all; no example database is kept).
"""

import math

from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings, strategies as st

from cli import main
from test_hostile import finished_iteration, prepared_run

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -1.0, 1e300, 1e-300, -1e-300, 1e-12]),
                    st.integers(min_value=-10 ** 30, max_value=10 ** 30))
SCALARS = st.one_of(NUMBERS, st.booleans(), st.text(max_size=6))
VALUES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                       st.dictionaries(st.sampled_from(["a", "b"]), inner, max_size=2)),
                      max_leaves=4)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"


def _toml(tables: dict) -> str:
    lines = []
    for name, keys in tables.items():
        if not isinstance(keys, dict):
            lines.append(f"{name} = {_toml_value(keys)}")
            continue
        lines.append(f"[{name}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in keys.items()]
    return "\n".join(lines) + "\n"


def _clean(res):
    lines = [line for line in res.output.splitlines() if line.strip()]
    if res.exit_code == 0:
        return
    assert res.exit_code == 2, res.output[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output[-2000:]


CASE_KEYS = {"material": ["shear_modulus", "poisson_ratio"], "friction": ["coefficient"],
             "geometry": ["semi_axes", "curvatures"], "load": ["normal_force"],
             "kinematics": ["creepages"], "solver": ["method", "grid", "traction_bound"]}
GOOD_CASE = {"material": {"shear_modulus": 8.2e10, "poisson_ratio": 0.28}, "friction": {"coefficient": 0.3},
             "geometry": {"semi_axes": [0.008, 0.004]}, "load": {"normal_force": 82000.0},
             "kinematics": {"creepages": [0.0, -6.25e-4, 0.625]},
             "solver": {"method": "fastsim", "grid": [20, 20], "traction_bound": "parabolic"}}


@st.composite
def contact_cases(draw):
    case = {t: dict(v) for t, v in GOOD_CASE.items()}
    for _ in range(draw(st.integers(1, 3))):
        table = draw(st.sampled_from(sorted(CASE_KEYS)))
        key = draw(st.sampled_from(CASE_KEYS[table] + ["unknown"]))
        case[table][key] = draw(st.one_of(VALUES, st.sampled_from(["hertz", "linear", "fastsim", "elliptic"])))
    if draw(st.booleans()):
        case["solver"]["method"] = draw(st.sampled_from(["hertz", "linear", "fastsim"]))
    if draw(st.integers(0, 9)) == 0:
        case[draw(st.sampled_from(sorted(CASE_KEYS)))] = draw(VALUES)      # a table given as a value
    return case


@SETTINGS
@given(case=contact_cases())
def test_generated_contact_cases(case, tmp_path_factory):
    path = tmp_path_factory.mktemp("case") / "case.toml"
    path.write_text(_toml(case))
    _clean(CliRunner().invoke(main, ["contact", "solve", str(path), "--json"]))


STUDY_KEYS = {"study": ["passes", "passes_per_iteration", "friction", "speed", "seed", "flexible", "model"],
              "section": ["start", "length", "run_in_start", "margin"],
              "track": ["radius", "cant", "gauge", "inclination", "direction", "transition_length"],
              "profiles": ["wheel", "rail_left", "nominal_radius", "wheels", "smoothing"],
              "roughness": ["kind", "wavelengths", "amplitudes", "shortest", "longest", "lateral_amplitude"],
              "contact": ["element_size", "half_length", "wheelsets", "rail", "workers"],
              "mesh": ["dx", "du", "u_min", "nu", "ramp_length"], "wear": ["coefficient", "hardness"],
              "track_model": ["moving", "ballast_stiffness_vertical", "pad_damping_lateral"],
              "vehicle": ["flexible_wheelsets", "primary_stiffness_z"]}


@st.composite
def study_configs(draw):
    tables = {}
    for _ in range(draw(st.integers(1, 4))):
        table = draw(st.sampled_from(sorted(STUDY_KEYS)))
        key = draw(st.sampled_from(STUDY_KEYS[table] + ["unknown"]))
        tables.setdefault(table, {})[key] = draw(VALUES)
    if draw(st.integers(0, 9)) == 0:
        tables[draw(st.sampled_from(sorted(STUDY_KEYS)))] = draw(VALUES)
    return tables


@SETTINGS
@given(tables=study_configs())
def test_generated_study_configs(tables, tmp_path_factory):
    path = tmp_path_factory.mktemp("study") / "study.toml"
    path.write_text(_toml(tables))
    _clean(CliRunner().invoke(main, ["iterate", "--dry-run", "--config", str(path)]))


OPTION_TEXT = st.one_of(st.text(max_size=8), NUMBERS.map(str), st.sampled_from(["nan", "inf", "-inf", "1e400", "", "-0"]))


@SETTINGS
@given(option=st.sampled_from(["--friction", "--speed", "--passes", "--passes-per-iteration", "--seed"]),
       value=OPTION_TEXT)
def test_generated_iterate_options(option, value):
    _clean(CliRunner().invoke(main, ["iterate", "--dry-run", option, value]))


@SETTINGS
@given(option=st.sampled_from(["--shifts", "--yaw", "--gauge", "--inclination", "--nominal-radius", "--flange-back"]),
       value=OPTION_TEXT)
def test_generated_geometry_options(option, value):
    _clean(CliRunner().invoke(main, ["contact", "geometry", option, value]))


@SETTINGS
@given(option=st.sampled_from(["--length", "--dx", "--seed", "--lateral", "--wavelengths"]), value=OPTION_TEXT)
def test_generated_roughness_options(option, value, tmp_path_factory):
    out = tmp_path_factory.mktemp("r") / "r.csv"
    args = ["roughness", "generate", option, value, "--out", str(out)]
    args += ["--amplitudes", "1e-6"] if option == "--wavelengths" else ["--iso3095"]
    _clean(CliRunner().invoke(main, args))


# damaged run-directory files: what a crash, a disk or a hostile sender could leave in place of each file
RUN_FILES = ["manifest.json", "config.toml", "iterations/0001/summary.json", "iterations/0001/spectra.json",
             "iterations/0001/rail.npz", "iterations/0001/wear.npz", "iterations/0000/rail.npz"]
JSON_VALUES = st.recursive(st.one_of(st.none(), st.booleans(), NUMBERS, st.text(max_size=6)),
                           lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                   st.dictionaries(st.sampled_from(["band_u", "runs", "study", "x"]),
                                                                   inner, max_size=3)), max_leaves=6)


_PRISTINE = {}


@settings(max_examples=80, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(name=st.sampled_from(RUN_FILES), kind=st.sampled_from(["bytes", "json", "truncated"]),
       data=st.binary(max_size=64), value=JSON_VALUES, cut=st.floats(0.0, 1.0))
def test_damaged_run_directory_files_under_report_and_plan(name, kind, data, value, cut, tmp_path_factory):
    """One file of a finished two-iteration run replaced by random bytes, a random JSON value or a truncation of
    itself: report and plan either work or give one error line."""
    import json
    import shutil

    if "run" not in _PRISTINE:                 # one finished run, copied for every example
        out, _ = prepared_run(tmp_path_factory.mktemp("pristine"))
        it = finished_iteration(out)
        shutil.copytree(it, out / "iterations" / "0002")
        _PRISTINE["run"] = out
    run = tmp_path_factory.mktemp("damaged") / "run"
    shutil.copytree(_PRISTINE["run"], run)
    target = run / name
    original = target.read_bytes()
    if kind == "bytes":
        target.write_bytes(data)
    elif kind == "json":
        target.write_text(json.dumps(value, allow_nan=True))
    else:
        target.write_bytes(original[: int(cut * len(original))])
    _clean(CliRunner().invoke(main, ["report", str(run)]))
    _clean(CliRunner().invoke(main, ["plan", str(run), "--limit", "level:-10"]))
