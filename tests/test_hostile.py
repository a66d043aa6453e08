"""Hostile and damaged input: one ``error:`` line and exit code 2, never a traceback; nothing computed is lost; a
run directory has one owner; pool workers end with their parent; data never runs code."""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from cli import main

ROOT = Path(__file__).resolve().parents[1]
PROFILES = ROOT.parent / "shared" / "reference" / "profiles"


def fails_cleanly(args, message):
    """The command exits 2 with exactly one line, starting with 'error:' and holding ``message``."""
    res = CliRunner().invoke(main, args)
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2, res.output
    assert len(lines) == 1 and lines[0].startswith("error: "), res.output
    assert message in lines[0], lines[0]
    assert "Traceback" not in res.output
    return lines[0]


def test_sweep_set_bad_names_and_values(tmp_path):
    out = ["--out", str(tmp_path / "s")]
    fails_cleanly(["sweep", "--set", "track_model.pad_stiffnes=1e6", *out], "cannot sweep 'track_model.pad_stiffnes'")
    fails_cleanly(["sweep", "--set", "track_model.rail_mass=60,abc", *out], "takes numbers, got 'abc'")
    fails_cleanly(["sweep", "--set", "track_model.rail_mass=-60", *out], "rail_mass must be positive")
    fails_cleanly(["sweep", "--set", "study.passes=2.5", *out], "takes whole numbers")
    fails_cleanly(["sweep", "--set", "rail_mass=60", *out], "SECTION.KEY=V1,V2")
    fails_cleanly(["sweep", "--friction", "0.3", "--set", "study.friction=0.6", *out], "swept twice")
    fails_cleanly(["sweep", "--set", "contact.workers=1,2", *out], "one process")
    fails_cleanly(["sweep", "--set", "track_model.rail_mass=60,60.0", *out], "lists a value twice")
    fails_cleanly(["sweep", "--set", "track.cant=0,-0", *out], "lists a value twice")        # -0 is 0
    fails_cleanly(["sweep", "--set", "track_model.file=a.toml", *out], "sweep the parameters themselves")
    fails_cleanly(["sweep", "--set", "vehicle.primary_stiffness=1e6", *out], "[vehicle] table")
    assert not (tmp_path / "s").exists()


def test_a_negative_axle_box_mass_is_refused_before_anything_runs(tmp_path):
    (tmp_path / "c.toml").write_text("[vehicle]\naxle_box_mass = -50.0\n")
    fails_cleanly(["iterate", "--config", str(tmp_path / "c.toml"), "--out", str(tmp_path / "run")],
                   "axle_box_mass must be a mass of at least 0 kg")
    assert not (tmp_path / "run").exists()
    fails_cleanly(["modes", "wheelset", "--axle-box-mass", "-1"], "axle_box_mass must be a mass of at least 0 kg")


def test_negative_seed_and_unwritable_out_for_roughness(tmp_path):
    fails_cleanly(["roughness", "generate", "--iso3095", "--seed", "-1", "--out", str(tmp_path / "r.csv")],
                   "--seed must be a non-negative integer")
    blocker = tmp_path / "file"
    blocker.write_text("x")
    fails_cleanly(["roughness", "generate", "--iso3095", "--out", str(blocker / "r.csv")], "cannot write")
    fails_cleanly(["roughness", "generate", "--iso3095", "--out", "/proc/r.csv"], "cannot write")


def test_a_contact_case_with_an_absurd_modulus_is_refused_not_written_as_infinity(tmp_path):
    case = (ROOT / "examples" / "contact_case.toml").read_text().replace("shear_modulus = 8.2e10",
                                                                          "shear_modulus = 1e-300")
    (tmp_path / "c.toml").write_text(case)
    # refused by the physical range of the modulus (1-1000 GPa) before anything is solved
    fails_cleanly(["contact", "solve", str(tmp_path / "c.toml"), "--json"],
                   "material.shear_modulus must lie between 1 GPa and 1000 GPa")


@pytest.mark.skipif(not PROFILES.is_dir(), reason="reference profiles not present")
def test_damaged_profile_files(tmp_path):
    prr = (PROFILES / "MBench_UIC60_v3.prr").read_text()
    (tmp_path / "rot.prr").write_text(prr.replace("rotate         = +0.000000000000000e+00", "rotate = 1e400"))
    fails_cleanly(["contact", "geometry", "--rail", str(tmp_path / "rot.prr")], "not a finite number")
    cut = prr[: prr.index("point.end")].rsplit("\n", 5)[0]
    (tmp_path / "cut.prr").write_text(cut)
    fails_cleanly(["contact", "geometry", "--rail", str(tmp_path / "cut.prr")], "no point.end")
    ban = (PROFILES / "MBench_UIC60_v3.ban").read_text().splitlines()
    rows = [k for k, line in enumerate(ban) if "=" not in line and line.strip()]
    nan = list(ban)
    nan[rows[10]] = "nan,nan"
    (tmp_path / "nan.ban").write_text("\n".join(nan))
    fails_cleanly(["contact", "geometry", "--rail", str(tmp_path / "nan.ban")], "is not an X,Y point")
    short = [line for k, line in enumerate(ban) if k != rows[10]]
    (tmp_path / "short.ban").write_text("\n".join(short))
    fails_cleanly(["contact", "geometry", "--rail", str(tmp_path / "short.ban")], "declares 495 points")


def test_sweep_duplicates_and_a_dead_scheduler(tmp_path):
    fails_cleanly(["sweep", "--friction", "0.3,0.30", "--out", str(tmp_path / "s")], "lists 0.3 twice")
    t0 = time.perf_counter()
    fails_cleanly(["sweep", "--friction", "0.3", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "s")],
                   "cannot connect to the Dask scheduler")
    assert time.perf_counter() - t0 < 40


def test_a_distance_beyond_the_layout_is_refused_at_once(tmp_path):
    t0 = time.perf_counter()
    fails_cleanly(["simulate", "--rigid", "--from", "180", "--to", "1e12", "--out", str(tmp_path / "far")],
                   "beyond the track layout")
    assert time.perf_counter() - t0 < 20 and not (tmp_path / "far").exists()


def prepared_run(tmp_path, config_text=""):
    """An initialised run directory of the default study (no dynamics): config, manifest, run-in marker and
    the initial rail."""
    from corrsim.study.config import load_config
    from corrsim.run.iterate import initial_rail, run_positions
    from corrsim.record.rundir import RunDirectory
    from corrsim.study.study import build_study

    study = build_study(load_config(None, {"study": {"flexible": False}, "contact": {"workers": 1}}))
    out = tmp_path / "run"
    run = RunDirectory(out)
    run.prepare(study, "test", run_positions(study))
    (out / "run_in").mkdir()
    (out / "run_in" / "summary.json").write_text("{}")
    run.iteration(0).mkdir(parents=True)
    initial_rail(study).save(run.iteration(0) / "rail.npz")
    return out, ["iterate", "--rigid", "--out", str(out)]


def test_damaged_run_directories_on_resume(tmp_path):
    out, args = prepared_run(tmp_path)
    manifest = (out / "manifest.json").read_text()
    # an edited manifest: another end position would silently change the result
    edited = json.loads(manifest)
    edited["end"] += 1.0
    (out / "manifest.json").write_text(json.dumps(edited))
    fails_cleanly(args, "manifest.json's end")
    (out / "manifest.json").write_text(manifest[: len(manifest) // 2])
    fails_cleanly(args, "cannot read manifest.json")
    (out / "manifest.json").unlink()
    fails_cleanly(args, "cannot read manifest.json")
    (out / "manifest.json").write_text(manifest)
    # a truncated rail state, and an object array in it
    rail = out / "iterations" / "0000" / "rail.npz"
    data = rail.read_bytes()
    rail.write_bytes(data[: len(data) // 3])
    fails_cleanly(args, "cannot read rail state")
    np.savez(rail, meta=np.array([object()], dtype=object))
    fails_cleanly(args, "cannot read rail state")


def test_damaged_files_of_a_finished_run(tmp_path):
    """A finished run's iteration summary and wear file truncated: resume and report give an error line."""
    out, args = prepared_run(tmp_path)
    it = out / "iterations" / "0001"
    it.mkdir()
    (it / "summary.json").write_text('{"iteration": 1, "pas')
    fails_cleanly(args, "cannot read iterations/0001/summary.json")
    fails_cleanly(["report", str(out)], "cannot read iterations/0001/summary.json")


def finished_iteration(out: Path):
    """A complete-looking first iteration in the prepared run ``out`` (no dynamics): the rail, spectra, summary
    (with the section speed) and wear files as ``corrsim iterate`` writes them; returns its folder."""
    from corrsim.study.config import load_config
    from corrsim.record.results import IterationResult
    from corrsim.study.rail_state import RailState
    from corrsim.analysis.spectra import spectra
    from corrsim.store import atomic_write_json

    config = load_config(out / "config.toml")
    rail = RailState.load(out / "iterations" / "0000" / "rail.npz")
    it = out / "iterations" / "0001"
    it.mkdir()
    rail.save(it / "rail.npz")
    atomic_write_json(it / "spectra.json", spectra(rail, 0, 0.0, config.roughness.shortest, config.roughness.longest))
    result = IterationResult(1, 2000, "left", {"1": 1e-10}, 1e-10, 1e-6, 0.0, 10, 0, 0, 0, 1e9,
                             {"dynamics_s": 1.0, "reevaluation_s": 1.0})
    atomic_write_json(it / "summary.json", dict(result.to_dict(), section_speed={"mean": 30 / 3.6}))
    np.savez(it / "wear.npz", wheelset1=np.zeros((rail.x.size, rail.u.size)), u=rail.u, x=rail.x)
    return it


def test_a_damaged_wear_file_under_report(tmp_path):
    """A complete-looking iteration whose wear.npz is truncated: corrsim report gives an error line."""
    out, _ = prepared_run(tmp_path)
    it = finished_iteration(out)
    data = (it / "wear.npz").read_bytes()
    (it / "wear.npz").write_bytes(data[: len(data) // 2])
    fails_cleanly(["report", str(out)], "cannot read wear file")


def holding(path: Path):
    """A process of its own that holds the run-directory lock of ``path`` (for 120 s, or until killed)."""
    code = ("import sys, time\nsys.path.insert(0, %r)\nfrom corrsim.record.rundir import RunDirectory\n"
            "with RunDirectory(%r).locked():\n    print('held', flush=True)\n    time.sleep(120)\n") % (str(ROOT), str(path))
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    return holder


def test_a_second_run_on_one_directory_is_refused_and_a_dead_holder_does_not_block(tmp_path):
    out, args = prepared_run(tmp_path)
    holder = holding(out)
    try:
        line = fails_cleanly(args, "is in use by")
        assert f"process {holder.pid}" in line
    finally:
        holder.kill()
        holder.wait()
    from corrsim.record.rundir import RunDirectory

    with RunDirectory(out).locked():          # the killed holder's lock is gone with it
        pass


def test_pool_workers_end_with_their_parent(tmp_path):
    code = ("import sys, time, os\nsys.path.insert(0, %r)\nfrom corrsim.pool import process_pool\n"
            "pool = process_pool(2)\n"
            "futures = [pool.submit(time.sleep, 0.5) for _ in range(4)]\n"
            "[f.result() for f in futures]\n"
            "print(' '.join(str(p) for p in pool._processes), flush=True)\n"
            "pool.submit(time.sleep, 300); pool.submit(time.sleep, 300)\n"
            "time.sleep(300)\n") % str(ROOT)
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    workers = [int(p) for p in parent.stdout.readline().split()]
    assert len(workers) == 2
    os.kill(parent.pid, signal.SIGKILL)
    parent.wait()
    deadline = time.time() + 5.0
    alive = workers
    while alive and time.time() < deadline:
        time.sleep(0.1)
        alive = [p for p in workers if _alive(p)]
    assert alive == []


def test_pool_workers_use_one_blas_thread(monkeypatch):
    """Each worker does one core's work: its BLAS (OpenBLAS reads the variable when numpy loads it) keeps to one
    thread, as OpenBLAS threads spin while they wait and oversubscribe the cores; a user's own setting of any
    of the thread variables is left as it is."""
    from corrsim.pool import process_pool

    names = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")

    def seen_by_a_worker():
        pool = process_pool(1)
        try:
            return [pool.submit(os.getenv, name).result() for name in names]
        finally:
            pool.shutdown()

    for name in names:
        monkeypatch.delenv(name, raising=False)
    assert seen_by_a_worker() == ["1", "1", "1"]
    for name in names:
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")
    assert seen_by_a_worker() == [None, "3", None]


def _alive(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "State:\tZ" not in status


def test_a_state_of_another_model_is_refused(tmp_path):
    """A state saved by the stiff-bogie example has the c20 model's coordinate layout, but not its identity."""
    pytest.importorskip("exudyn")
    stiff = ROOT / "examples" / "vehicle_stiff_bogie.py"
    first = tmp_path / "stiff"
    res = CliRunner().invoke(main, ["simulate", "--rigid", "--model", str(stiff), "--from", "180", "--to", "180.02",
                                    "--restart-at", "180.01", "--out", str(first)])
    assert res.exit_code == 0, res.output
    fails_cleanly(["simulate", "--rigid", "--from", "180", "--to", "180.04", "--from-state", str(first),
                    "--out", str(tmp_path / "c20")], "another vehicle model")
    fails_cleanly(["modes", "coupled", "--rigid", "--from-state", str(first)], "simulated with another study")


def test_an_oversized_kalker_contact_is_refused_before_the_solve():
    """8 x 4 mm Hertz patch on 0.1 mm elements: about 10,000 contact elements. A solver capped at 3000 refuses it
    by the estimate within a second instead of after the normal solve; the default solver (FFT products, cap
    100,000) solves it. On 1 mm elements the estimate is within 15 % of the solved contact set."""
    from contact import hertz_from_semi_axes
    from contact.kalker import Grid, KalkerSolver, hertz_undeformed_distance
    from contact.errors import InputError

    h = hertz_from_semi_axes(0.008, 0.004, 82e3, 8.2e10, 0.28)
    grid = Grid.covering(-0.010, 0.010, -0.005, 0.005, 1e-4)
    solver = KalkerSolver(grid, 8.2e10, 0.28, 0.3, max_contact_elements=3000)
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="would cover about"):
        solver.normal(hertz_undeformed_distance(grid, *h.curvatures), 82e3)
    assert time.perf_counter() - t0 < 1.0
    p, _, _ = KalkerSolver(grid, 8.2e10, 0.28, 0.3).normal(hertz_undeformed_distance(grid, *h.curvatures), 82e3)
    assert np.count_nonzero(p > 0) == pytest.approx(math.pi * 8 * 4 / 0.01, rel=0.02)
    coarse = Grid.covering(-0.010, 0.010, -0.005, 0.005, 1e-3)
    solver = KalkerSolver(coarse, 8.2e10, 0.28, 0.3)
    hh = hertz_undeformed_distance(coarse, *h.curvatures)
    p, _, _ = solver.normal(hh, 82e3)
    assert solver.estimated_contact_elements(hh, 82e3) == pytest.approx(np.count_nonzero(p > 0), rel=0.15)


@pytest.mark.parametrize("config, message", [
    ('[contact]\nwheelsets = ["a"]\n', "contact.wheelsets[0]: expected int"),
    ('[roughness]\nkind = "harmonic"\nwavelengths = ["a"]\namplitudes = [1e-6]\n', "roughness.wavelengths[0]"),
    ("study = [1, 2]\n", "[study] must be a table"),
    ("[study]\nseed = -1\n", "study.seed must be a non-negative integer"),
    ("[mesh]\nnu = 1000000000\n", "more than 5e7"),
    ("[section]\nlength = 1e5\n", "more than 5e7"),
])
def test_bad_study_configs_fail_before_any_work(config, message, tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(config)
    fails_cleanly(["iterate", "--config", str(path), "--out", str(tmp_path / "run")], message)
    assert not (tmp_path / "run").exists()


def test_bad_options_and_outputs_of_the_run_commands(tmp_path):
    fails_cleanly(["iterate", "--seed", "-1", "--out", str(tmp_path / "a")], "study.seed must be a non-negative")
    assert not (tmp_path / "a").exists()
    blocker = tmp_path / "file"
    blocker.write_text("x")
    fails_cleanly(["iterate", "--rigid", "--out", str(blocker / "run")], "cannot create the run directory")
    fails_cleanly(["simulate", "--rigid", "--from", "180", "--to", "180.01", "--out", str(blocker / "run")],
                   "cannot create the run directory")


@pytest.mark.parametrize("source, message", [
    ("PARAMETERS = {}\ndef build(b, p):\n    raise RuntimeError('boom')\n", "build() failed: boom"),
    ("PARAMETERS = [1]\ndef build(b, p):\n    pass\n", "a PARAMETERS dict"),
    ("import sys\nPARAMETERS = {}\ndef build(b, p):\n    sys.exit(0)\n", "build() failed"),
    ("import sys\nsys.exit(0)\n", "failed to load"),
])
def test_broken_vehicle_models(source, message, tmp_path):
    model = tmp_path / "model.py"
    model.write_text(source)
    fails_cleanly(["simulate", "--model", str(model), "--from", "180", "--to", "180.01", "--out",
                    str(tmp_path / "run")], message)
    assert not (tmp_path / "run").exists()


def test_a_crafted_run_directory_never_chooses_code(tmp_path):
    """modes coupled --from-state with a run.json naming a model file: the file is never run (the model is the
    study's), the state refused."""
    marker = tmp_path / "ran"
    evil = tmp_path / "evil.py"
    evil.write_text(f"open({str(marker)!r}, 'w').close()\nPARAMETERS = {{}}\ndef build(b, p):\n    pass\n")
    state = tmp_path / "state"
    state.mkdir()
    from corrsim.study.config import load_config

    config = json.loads(json.dumps(load_config(None, {}).to_dict()))
    config["study"]["model"] = str(evil)
    (state / "run.json").write_text(json.dumps({"start": 180.0, "config": config}))
    np.savez(state / "state.npz", version=2)
    fails_cleanly(["modes", "coupled", "--rigid", "--from-state", str(state)], "simulated with another study")
    assert not marker.exists()


def test_integers_beyond_float_range(tmp_path):
    huge = "1" + "0" * 400
    fails_cleanly(["iterate", "--passes", huge, "--out", str(tmp_path / "a")], "too large")
    fails_cleanly(["sweep", "--friction", "0.3", "--passes", huge, "--out", str(tmp_path / "b")], "too large")
    assert not (tmp_path / "a").exists()


def test_a_steady_start_where_the_curvature_changes_and_a_comparison_without_its_study(tmp_path):
    """simulate --steady-start in the transition, and bench --compare-accurate without --reference-study: one
    line each, nothing run."""
    fails_cleanly(["simulate", "--from", "120", "--to", "130", "--steady-start", "--out", str(tmp_path / "s")],
                   "a steady-curving start needs the same curvature under the whole car")
    assert not (tmp_path / "s").exists()
    fails_cleanly(["bench", "--compare-accurate"], "--compare-accurate needs --reference-study")
    config = tmp_path / "bad.toml"
    config.write_text('[section]\nrun_in = "quick"\n')
    fails_cleanly(["iterate", "--config", str(config), "--dry-run", "--out", str(tmp_path / "i")],
                   "section.run_in must be")
