"""One study description drives every stage: each configuration field reaches the inputs of the dynamics and
of the re-evaluation, no stage builds its own defaults, and bad study input stops before anything is written."""

import hashlib
import math
from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from corrsim.study.config import load_config
from corrsim.study.schema import Config, ProfilesConfig, TrackConfig
from corrsim.study.rail_state import RailState
from corrsim.run.reevaluation import make_jobs
from corrsim.study.study import LEFT, RIGHT, build_study, study_from
from models.track_model import TrackParameters

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
WORN = EXAMPLES / "data" / "worn_s1002.csv"


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes())
    return h.hexdigest()


def dynamics_inputs(study, monkeypatch) -> dict:
    """What the Exudyn model builder receives from the study (captured instead of building the system)."""
    import models.runner

    seen = {}
    monkeypatch.setattr(models.runner, "build_system", lambda *args, **kwargs: seen.update(args=args, **kwargs))
    study.build_system(30 / 3.6, 180.0)
    layout = seen["args"][1]
    from models.wheel_rail import search_arrays

    # the wheel-rail geometry the force element searches: wheel and rail tables, placed
    wheel_of, wheels, wheel_meta, rails, rail_meta = search_arrays(seen["setups"])
    tables = [_digest(wheels[i], wheel_meta[i], rails, rail_meta) for i in wheel_of]
    tables.append(_digest([st.nominal_radius for st in seen["setups"]]))
    return {"layout": repr(layout), "friction": seen["args"][4], "tables": tables, "material": seen["material"],
            "parameters": repr(sorted(seen["parameters"].items())), "track": repr(seen["track_parameters"]),
            "flexible": seen["flexible_wheelsets"],
            "surface_slopes": _digest(study.rail_profile_slopes)}


def _contacts(study) -> pd.DataFrame:
    """Three synthetic samples of the leading wheelset on each rail, in the section."""
    sec = study.config.section
    rows = []
    for side in ("left", "right"):
        for k in range(3):
            rows.append({"t": k * 1e-4, "s": sec.start + 0.1 + k * 1e-3, "side": side, "wheelset": 1, "slot": 0,
                         "contact_x": sec.start + 0.1 + k * 1e-3,
                         "rail_u": 0.002, "wheel_s": 0.001, "normal_force": 5e4, "xi": 1e-3, "eta": 5e-3,
                         "phi": 0.5, "contact_angle": 0.03, "yaw": -0.01, "roll": 0.004})
    return pd.DataFrame(rows)


def reevaluation_inputs(study) -> dict:
    """What the re-evaluation's worker receives for the studied rail (the jobs of a synthetic passage)."""
    c = study.config
    m, sec = c.mesh, c.section
    # 0.8 m: longer than the two ramps of the wear (2 x 0.3 m), with rail between them
    rail = RailState(sec.start, 0.8, m.dx, m.u_min, m.du, m.nu, m.ramp_length, m.transition_length)
    jobs = make_jobs(study, _contacts(study), rail, study.studied_side)
    assert jobs, "no re-evaluation job"
    job = jobs[0]
    return {"settings": repr(job.settings), "rail": _digest(job.rail.lateral, job.rail.height),
            "wheel": _digest(job.wheel.lateral, job.wheel.height), "wear_y": _digest(job.wear_y),
            "mirror": job.mirror, "archard": (job.wear_coefficient, job.hardness),
            "inclined": _digest(study.inclined_rail(study.studied_side).points_lateral,
                                study.inclined_rail(study.studied_side).points_height)}


@pytest.fixture(scope="module")
def reference():
    return build_study(load_config())


# one changed value per field; the stages it must reach: "d" dynamics, "r" re-evaluation
CHANGES = {
    ("track", "direction"): ("right", "dr"),            # the low rail is the right one: mirrored jobs
    ("track", "tangent_length"): (120.0, "d"),
    ("track", "transition_length"): (40.0, "d"),
    ("track", "radius"): (200.0, "d"),
    ("track", "cant"): (0.05, "d"),
    ("track", "rail_distance"): (1.51, "d"),
    ("track", "gauge"): (1.44, "d"),
    ("track", "flange_back"): (1.365, "d"),
    ("track", "gauge_depth"): (0.012, "d"),
    ("track", "inclination"): (0.05, "dr"),
    ("profiles", "rail_left"): ("60E1", "dr"),           # the low (studied) rail of the left-hand curve
    ("profiles", "rail_right"): ("60E1", "d"),
    ("profiles", "wheel"): (str(WORN), "dr"),
    ("profiles", "wheels"): ([str(WORN), "S1002", "S1002", "S1002"], "dr"),
    ("profiles", "nominal_radius"): (0.42, "dr"),      # within 10 mm of the FE wheelset's rim
    ("profiles", "taping_line_offset"): (0.071, "d"),
    ("material", "shear_modulus"): (8.0e10, "dr"),
    ("material", "poisson_ratio"): (0.30, "dr"),
    ("track_model", "moving"): (False, "d"),
    ("track_model", "rail_section"): ("60E1", "d"),       # the moving track's rail: height, centroid, inertia
    ("vehicle", "car_mass"): (28000.0, "d"),
    ("vehicle", "flexible_wheelsets"): ([1], "d"),
    ("study", "friction"): (0.3, "dr"),
    ("study", "flexible"): (False, "d"),
    ("study", "model"): (str(EXAMPLES / "vehicle_stiff_bogie.py"), "d"),
    ("contact", "half_length"): (0.015, "r"),
    ("contact", "half_width"): (0.02, "r"),
    ("contact", "tolerance"): (1e-7, "r"),
    ("wear", "coefficient"): (2e-4, "r"),
    ("wear", "hardness"): (3.0e9, "r"),
}
CHANGES.update({("track_model", f.name): (f.default * 1.1, "d") for f in fields(TrackParameters)})
# a change of one rail only: the moving track keeps its (symmetric) section, named, as mixed rails need it
ALSO = {("profiles", "rail_left"): {"track_model": {"rail_section": "50E3"}},
        ("profiles", "rail_right"): {"track_model": {"rail_section": "50E3"}}}


def test_every_study_field_is_listed():
    """The table above covers every field of the study-description sections (a new field must be added)."""
    listed = {k for s, k in CHANGES if s == "track"}
    assert listed == {f.name for f in fields(TrackConfig)}
    listed = {k for s, k in CHANGES if s == "profiles"}
    # mirror_* and smoothing act on profile files: tested in test_profile_file_options_reach_the_profiles
    assert listed | {"mirror_rail_left", "mirror_rail_right", "mirror_wheel", "smoothing"} == \
        {f.name for f in fields(ProfilesConfig)}
    assert {k for s, k in CHANGES if s == "track_model"} | {"file"} == \
        {f.name for f in fields(Config().track_model)}


@pytest.mark.parametrize("section, key", sorted(CHANGES))
def test_each_field_changes_the_inputs_of_its_stages(section, key, reference, monkeypatch):
    value, stages = CHANGES[(section, key)]
    study = build_study(load_config(None, {section: {key: value}, **ALSO.get((section, key), {})}))
    base_d, new_d = dynamics_inputs(reference, monkeypatch), dynamics_inputs(study, monkeypatch)
    base_r, new_r = reevaluation_inputs(reference), reevaluation_inputs(study)
    assert (new_d != base_d) == ("d" in stages), f"{section}.{key}: dynamics inputs {'un' if 'd' in stages else ''}changed"
    assert (new_r != base_r) == ("r" in stages), f"{section}.{key}: re-evaluation inputs {'un' if 'r' in stages else ''}changed"


def test_rail_and_inclination_reach_both_stages(reference, monkeypatch):
    """Another studied rail changes the dynamics' contact table and the re-evaluation's surface; another
    inclination changes the contact geometry in both (the surface the re-evaluation sees is the inclined rail)."""
    base_d, base_r = dynamics_inputs(reference, monkeypatch), reevaluation_inputs(reference)
    for change in ({"profiles": {"rail_left": "60E1"}, "track_model": {"rail_section": "50E3"}},
                   {"track": {"inclination": 0.05}}):
        study = build_study(load_config(None, change))
        d, r = dynamics_inputs(study, monkeypatch), reevaluation_inputs(study)
        assert d["tables"][0] != base_d["tables"][0]
        assert r["inclined"] != base_r["inclined"] and r["wear_y"] != base_r["wear_y"]
    study = build_study(load_config(None, {"track": {"inclination": 0.05}}))
    assert study.reevaluation_settings(LEFT).inclination == 0.05 == study.setup(1).inclination


def test_profile_file_options_reach_the_profiles(tmp_path):
    """mirror_* flips a file's lateral axis (a mirrored file read mirrored is the original); smoothing acts on
    a file's spline; neither applies to a built-in profile."""
    rows = [line for line in WORN.read_text().splitlines() if line and line[0] in "-0123456789"]
    flipped = tmp_path / "mirrored_wheel.csv"
    flipped.write_text("\n".join(f"{-float(a):.2f},{b}" for a, b in (r.split(",") for r in rows)) + "\n")
    plain = study_from(None, {"profiles": {"wheel": str(WORN)}})
    mirrored = study_from(None, {"profiles": {"wheel": str(flipped), "mirror_wheel": True}})
    np.testing.assert_allclose(mirrored.wheels[0].height(np.array([-0.03, 0.0, 0.03])),
                               plain.wheels[0].height(np.array([-0.03, 0.0, 0.03])), atol=1e-12)
    smooth = study_from(None, {"profiles": {"wheel": str(WORN), "smoothing": 1e-9}})
    assert smooth.wheels[0].smoothing == 1e-9
    assert not np.allclose(smooth.wheels[0].curvature(np.array([0.0])), plain.wheels[0].curvature(np.array([0.0])),
                           rtol=1e-6)
    from corrsim.errors import ConfigError

    with pytest.raises(ConfigError, match="mirroring applies to profile files"):
        study_from(None, {"profiles": {"mirror_rail_left": True}})


def test_track_model_file_from_calibrate(tmp_path):
    """``corrsim track calibrate --out`` writes a file a study reads; keys given in the config override it."""
    from dataclasses import replace

    from cli import main
    from models.track_model import receptance

    true = replace(TrackParameters(), pad_stiffness_lateral=73e6, pad_damping_lateral=7e3)
    f = np.geomspace(50, 600, 40)
    hv, hl = receptance(true, f, "vertical"), receptance(true, f, "lateral")
    measured = tmp_path / "measured.csv"
    measured.write_text("frequency,vertical_magnitude,vertical_phase,lateral_magnitude,lateral_phase\n" + "\n".join(
        f"{a},{abs(v)},{math.degrees(np.angle(v))},{abs(w)},{math.degrees(np.angle(w))}" for a, v, w in zip(f, hv, hl)))
    fitted_file = tmp_path / "track.toml"
    res = CliRunner().invoke(main, ["track", "calibrate", str(measured), "--out", str(fitted_file)])
    assert res.exit_code == 0, res.output
    cfg = tmp_path / "study.toml"
    cfg.write_text('[track_model]\nfile = "track.toml"\n')
    study = study_from(cfg)
    assert study.track_parameters.pad_stiffness_lateral == pytest.approx(73e6, rel=1e-3)
    assert study.track_parameters.pad_damping_lateral == pytest.approx(7e3, rel=1e-3)
    cfg.write_text('[track_model]\nfile = "track.toml"\nrail_mass = 70.0\n')
    study = study_from(cfg)
    assert study.track_parameters.rail_mass == 70.0
    assert study.track_parameters.pad_stiffness_lateral == pytest.approx(73e6, rel=1e-3)
    assert study.input_hashes()["track_model.file"]["path"] == str(fitted_file.resolve())


def test_default_study_is_the_reference_case(reference):
    assert reference.layout.radius == 120.0 and reference.layout.left
    assert [r.name for r in reference.rails] == ["50E3", "50E3"] and reference.inclinations == (0.025, 0.025)
    assert {w.name for w in reference.wheels} == {"S1002"}
    assert reference.material == (8.2e10, 0.28)
    assert reference.flexible_wheelsets == (True, True, False, False)
    assert reference.track_parameters == TrackParameters()
    assert reference.studied_side == LEFT
    s = reference.reevaluation_settings(LEFT)
    assert (s.half_length, s.half_width, s.inclination, s.nominal_radius) == (0.012, 0.018, 0.025, 0.4125)


def test_canted_profile_file_is_used_without_inclination(profiles_dir):
    """The Manchester benchmark's UIC60 says it is already canted: the study applies no inclination to it; its
    vertical gauge face, which a further inclination makes overhang, no longer stops the geometry."""
    study = study_from(None, {"profiles": {"rail_left": str(profiles_dir / "MBench_UIC60_v3.prr"),
                                           "rail_right": str(profiles_dir / "MBench_UIC60_v3.prr")},
                              "track_model": {"rail_section": "60E1"},
                              "mesh": {"nu": 66}})           # the file's field side ends at u = 30.6 mm
    assert study.inclinations == (0.0, 0.0) and study.rails[0].canted
    assert study.reevaluation_settings(LEFT).inclination == 0.0
    table = study.contact_tables()[0]
    assert np.all(np.isfinite(table.vertical))


@pytest.mark.parametrize("toml, message", [
    ('[profiles]\nrail_left = "UIC99"\n', "neither a built-in profile"),
    ('[profiles]\nwheel = "nosuch.prw"\n', "neither a built-in profile"),
    ('[profiles]\nwheel = "60E1"\n', "is a rail profile"),
    ('[vehicle]\ncar_mas = 3e4\n', "has no such parameter"),
    ('[vehicle]\ncar_mass = [1, 2]\n', "does not match the model's default"),
    ('[vehicle]\nflexible_wheelsets = [9]\n', "wheelset 9 does not exist"),
    ('[track]\nradius = 0.0\n', "track.radius must be positive"),
    ('[track]\nradius = -50.0\n', "track.radius must be positive"),
    ('[track]\ncant = 0.3\n', "track.cant must be between 0 and 0.2"),
    ('[track]\ngauge = 1.2\n', "the wheelset cannot fit"),
    ('[track]\ngauge = 1.50\n', "wheel-rail geometry"),
    ('[track]\ndirection = "up"\n', "track.direction"),
    ('[profiles]\nwheels = ["S1002"]\n', "the vehicle has 4 wheelsets"),
    ('[material]\npoisson_ratio = 0.6\n', "poisson_ratio"),
    ('[track_model]\nfile = "none.toml"\n', "cannot read track model file"),
    ('[track_model]\nrail_mass = -1.0\n', "track_model.rail_mass must be positive"),
    ('[track_model]\nsleeper_seat_height = -0.1\n', "track_model.sleeper_seat_height must be at least 0"),
    ('[contact]\nelement_size = 5e-5\n[mesh]\ndx = 1e-4\n', "more than 200000"),
    ('[mesh]\nnu = 90\n', "reaches beyond profiles.rail_left"),
    ('[profiles]\nnominal_radius = 0.46\n', "flexible (FE) wheelset"),
    ('[roughness]\nkind = "file"\nfile = "bad.csv"\n', "bad.csv"),
    ('[dynamics]\nintegrator = "euler"\n', "dynamics.integrator must be one of verlet, rk44"),
    ('[dynamics]\ntime_step = 1e-6\n', "dynamics.time_step must be 0"),
])
def test_bad_study_input_writes_nothing(tmp_path, toml, message):
    from cli import main

    cfg = tmp_path / "bad.toml"
    bad_file = tmp_path / "bad.csv"
    bad_file.write_text("0,0\n")
    cfg.write_text(toml)
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["iterate", "--config", str(cfg), "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert res.output.startswith("error: ") and message in res.output and res.output.count("\n") == 1, res.output
    assert not out.exists()


def test_unreadable_profile_file_is_one_error_line(tmp_path):
    from cli import main

    bad = tmp_path / "rail.csv"
    bad.write_text("0,0\n1,1\n")
    cfg = tmp_path / "c.toml"
    cfg.write_text(f'[profiles]\nrail_left = "{bad}"\n')
    res = CliRunner().invoke(main, ["iterate", "--config", str(cfg), "--out", str(tmp_path / "run")])
    assert res.exit_code == 2 and res.output.startswith("error: profiles.rail_left: ") and "4 points" in res.output
    assert not (tmp_path / "run").exists()


def test_other_curve_example_runs_short(tmp_path):
    """examples/other_curve.toml (R = 300 m right-hand curve, 60E1 at 1:20, a worn wheel from a file, 50 km/h)
    on a short section with rigid wheelsets: the run directory describes that study, the low rail is the right
    one and only it wears."""
    import json
    import tomllib

    from cli import main

    data = tomllib.loads((EXAMPLES / "other_curve.toml").read_text())
    data["profiles"]["wheel"] = str(EXAMPLES / data["profiles"]["wheel"])
    data["study"]["flexible"] = False
    data["section"].update(start=215.0, length=0.3, run_in_start=207.0, margin=0.2)
    data["mesh"] = {"ramp_length": 0.05, "transition_length": 0.5}
    data["contact"] = {"workers": 1}
    cfg = tmp_path / "short.toml"
    cfg.write_text(load_config(None, data).to_toml())
    out = tmp_path / "run"
    res = CliRunner().invoke(main, ["iterate", "--config", str(cfg), "--passes", "2000", "--out", str(out)])
    assert res.exit_code == 0, res.output
    saved = load_config(out / "config.toml")
    assert saved.track.radius == 300.0 and saved.track.direction == "right" and saved.study.speed == 50.0
    assert saved.profiles.rail_left == saved.profiles.rail_right == "60E1"
    assert saved.profiles.wheel == str(WORN) and saved.track.inclination == 0.05
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["inputs"]["profiles.wheel"]["sha256"] == hashlib.sha256(WORN.read_bytes()).hexdigest()
    assert manifest["study"]["curve"] == "right" and manifest["study"]["rail_inclinations"] == [0.05, 0.05]
    rail = RailState.load(out / "iterations" / "0001" / "rail.npz")
    assert rail.wear[RIGHT].max() > 0 and rail.wear[LEFT].max() == 0
    summary = json.loads((out / "iterations" / "0001" / "summary.json").read_text())
    assert summary["side"] == "right" and summary["reevaluated_steps"] > 500
    # skipped steps are counted by kind; here the normal solver gives up on a few conformal samples (worn
    # hollow tread on the 1:20 crown: 5 of 647 when written)
    assert summary["skipped_steps"] == summary["skipped_grid"] + summary["skipped_convergence"]
    assert summary["skipped_steps"] <= 0.02 * summary["reevaluated_steps"]
    run = json.loads((out / "iterations" / "0001" / "dynamics" / "run.json").read_text())
    assert run["config"]["track"]["radius"] == 300.0 and run["study"]["wheels"][0] == "worn_s1002"


def test_simulate_and_modes_coupled_take_the_study_config(tmp_path):
    """``corrsim simulate --config`` runs the file's study; ``modes coupled --from-state`` refuses a state
    simulated with another study (the model and the track come from the command line, never from a run)."""
    import json

    from cli import main

    cfg = tmp_path / "study.toml"
    cfg.write_text('[study]\nflexible = false\n[track]\nradius = 200.0\n[profiles]\nrail_left = "60E1"\n'
                   '[track_model]\nmoving = false\n')
    out = tmp_path / "sim"
    res = CliRunner().invoke(main, ["simulate", "--config", str(cfg), "--from", "175", "--to", "175.05",
                                    "--restart-at", "175.04", "--out", str(out)])
    assert res.exit_code == 0, res.output
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["track"]["radius"] == 200.0 and run["study"]["rails"] == ["60E1", "50E3"]
    assert run["study"]["moving_track"] is False and run["study"]["flexible_wheelsets"] == []
    res = CliRunner().invoke(main, ["modes", "coupled", "--rigid", "--from-state", str(out)])
    assert res.exit_code == 2 and "simulated with another study" in res.output and "track.radius" in res.output
    res = CliRunner().invoke(main, ["modes", "coupled", "--config", str(cfg), "--from-state", str(out),
                                    "--max-frequency", "100", "--json"])
    assert res.exit_code == 0, res.output
    modes = json.loads(res.output)
    assert modes["wheelsets"] == "rigid" and modes["position"] == pytest.approx(175.04, abs=0.01) and modes["modes"]


def test_the_run_in_starts_before_the_transition_unless_told():
    """Not given, the run-in starts 10 m before the transition curve (90 m on the reference curve), or at 0 where
    the tangent is shorter or the section lies near the start; a given start (also 0) is kept."""
    assert load_config(None, {}).section.run_in_start == 90.0
    assert load_config(None, {"track": {"tangent_length": 40.0}}).section.run_in_start == 30.0
    assert load_config(None, {"track": {"tangent_length": 5.0}}).section.run_in_start == 0.0
    assert load_config(None, {"section": {"start": 110.0}}).section.run_in_start == 0.0
    assert load_config(None, {"section": {"run_in_start": 0.0}}).section.run_in_start == 0.0
    saved = load_config(None, {}).to_dict()
    assert saved["section"]["run_in_start"] == 90.0          # the resolved value goes into a run's config


def test_the_moving_track_takes_its_rail_section_from_the_study_rails(tmp_path, profiles_dir):
    """The rail's height, centroid, seat width, area and polar moment come from the study's rails (60E1: 172 mm
    high), from ``rail_section``, or from the values given; mixed or file rails without a section are refused
    with one line (after the profiles' own errors); the study keeps the resolved values, which is what a run
    directory's config.toml saves."""
    from corrsim.study.config import load_config
    from corrsim.errors import ConfigError
    from models.track_model import section_parameters

    assert study_from(None).track_parameters.rail_height == pytest.approx(0.155)
    uic = study_from(None, {"profiles": {"rail_left": "60E1", "rail_right": "60E1"}})
    assert uic.track_parameters.rail_height == pytest.approx(0.172)
    assert uic.config.track_model.rail_centroid_height == pytest.approx(
        section_parameters("60E1")["rail_centroid_height"])
    named = study_from(None, {"track_model": {"rail_section": "60e1", "rail_height": 0.18}}).track_parameters
    assert (named.rail_height, named.rail_seat_width) == (0.18, pytest.approx(0.150))
    for change, message in (({"profiles": {"rail_left": "60E1"}}, "not one built-in rail"),
                            ({"profiles": {"rail_left": str(profiles_dir / "MBench_UIC60_v3.prr"),
                                           "rail_right": str(profiles_dir / "MBench_UIC60_v3.prr")},
                              "mesh": {"nu": 66}}, "give track_model.rail_section"),
                            ({"track_model": {"rail_section": "UIC99"}}, "rail_section must be one of")):
        with pytest.raises(ConfigError, match=message):
            study_from(None, change)
    rigid = study_from(None, {"profiles": {"rail_left": "60E1"}, "track_model": {"moving": False}})
    assert rigid.track_parameters is None
    path = tmp_path / "config.toml"
    path.write_text(text := uic.config.to_toml())
    assert "rail_height = 0.172" in text and load_config(path).track_model == uic.config.track_model


def test_the_time_step_follows_the_integrator_and_the_speed():
    """Not given, the step is the integrator's stable one at the run's speed: it scales with the speed, as the
    creep damping that bounds it falls as 1 / V (test_wheel_rail.test_each_integrator_is_steady_below_its_step);
    a traffic class at another speed takes its own; a step given is kept; the time step of a config.toml written
    before [dynamics] (under [study]) was RK44's and stays with it."""
    from corrsim.study.config import class_config
    from corrsim.study.schema import TrafficClass

    config = load_config()
    assert config.dynamics.integrator == "rk44" and config.dynamics.time_step == 0
    assert config.dynamics.step_at(30.0) == pytest.approx(6e-5, rel=1e-12)
    assert config.dynamics.step_at(15.0) == pytest.approx(3e-5, rel=1e-12)
    assert load_config(None, {"dynamics": {"integrator": "verlet"}}).dynamics.step_at(30.0) == pytest.approx(4e-5)
    assert load_config(None, {"dynamics": {"time_step": 3e-5}}).dynamics.step_at(15.0) == 3e-5
    slow = class_config(config, TrafficClass(name="slow", share=0.5, speed=15.0))
    assert slow.dynamics.step_at(slow.study.speed) == pytest.approx(3e-5, rel=1e-12)
    legacy = load_config(None, {"study": {"time_step": 6e-5}})
    assert (legacy.dynamics.integrator, legacy.dynamics.time_step) == ("rk44", 6e-5)
