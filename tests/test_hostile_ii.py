"""Hostile input, second round: no run directory chooses code, no write replaces what is not a regular file,
every name and path round-trips through a run directory, one lock for every writer, inputs that cannot block,
one checked reader for damaged run-directory files, one line (and exit 130 on Ctrl-C) at any moment."""

import json
import os
import shutil
import signal
import socket
import stat
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings, strategies as st

from cli import main
from test_hostile import ROOT, fails_cleanly, finished_iteration, holding, prepared_run
from studies import SMALL

PROFILES = ROOT.parent / "shared" / "reference" / "profiles"


def _cli(args, timeout=90):
    """``corrsim ARGS`` in a process of its own (an input that blocks must not hang the suite): the result."""
    return subprocess.run([sys.executable, "-c", "import cli; cli.main()", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def _fails_cleanly_apart(args, message, timeout=90):
    """As ``fails_cleanly``, in a process of its own, with a time limit (a read that blocks fails the test)."""
    try:
        res = _cli(args, timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"corrsim {' '.join(map(str, args))} did not end within {timeout} s (an input blocked)")
    lines = [line for line in (res.stdout + res.stderr).splitlines() if line.strip()]
    assert res.returncode == 2, res.stdout + res.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], lines
    return lines[0]


def _set_model(out: Path, model: str) -> None:
    text = (out / "config.toml").read_text()
    lines = [f"model = {json.dumps(model)}" if line.startswith("model = ") else line for line in text.splitlines()]
    (out / "config.toml").write_text("\n".join(lines) + "\n")


# ------------------------------------------------------------------------------- 1. no code from data
def test_a_model_planted_in_a_foreign_run_directory_never_runs(tmp_path, monkeypatch):
    """A run directory whose config names a model file beside it, or a module name on the path: report and the
    validation's reader take the wheelsets from the manifest and never import the model (side-effect file)."""
    out, _ = prepared_run(tmp_path)
    finished_iteration(out)
    marker = tmp_path / "ran"
    source = f"open({str(marker)!r}, 'w').close()\nPARAMETERS = {{}}\ndef build(b, p):\n    pass\n"
    (out / "evil.py").write_text(source)
    (tmp_path / "corrsim_planted_model.py").write_text(source)
    monkeypatch.syspath_prepend(str(tmp_path))
    from corrsim.study.vehicle import load_vehicle_module
    from corrsim.studies.validate.measures import transfer_function_of

    for model in (str(out / "evil.py"), "corrsim_planted_model"):
        _set_model(out, model)
        res = CliRunner().invoke(main, ["report", str(out)])
        assert not marker.exists(), f"report ran the model {model}"
        assert res.exit_code == 0, res.output
        transfer_function_of(out)
        assert not marker.exists(), f"the validation's reader ran the model {model}"
        assert (out / "report" / "summary.json").is_file()
    load_vehicle_module(str(out / "evil.py"))      # the plant is live: loading it as a model does run it
    assert marker.exists()


def test_a_study_read_from_a_run_directory_builds_no_dynamics(tmp_path):
    out, _ = prepared_run(tmp_path)
    from corrsim.errors import ConfigError
    from corrsim.record.rundir import RunDirectory

    study = RunDirectory(out).study()
    assert study.wheelset_offsets == (6.2, 4.3, -4.3, -6.2)
    assert study.flexible_wheelsets == (False,) * 4
    with pytest.raises(ConfigError, match="never runs code"):
        study.vehicle_module.build(None, {})
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["study"]["wheelset_offsets"] = "import os"
    (out / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(ConfigError, match="does not record the vehicle's wheelsets"):
        RunDirectory(out).study()


# ------------------------------------------------------------------------------- 2. writes to regular files only
def _special_files(tmp_path):
    """A FIFO, a Unix socket, a symbolic link and (as root) a character device, each with its test of kind."""
    nodes = {}
    fifo = tmp_path / "fifo.npz"
    os.mkfifo(fifo)
    nodes[fifo] = stat.S_ISFIFO
    sock_path = tmp_path / "sock.npz"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    nodes[sock_path] = stat.S_ISSOCK
    target = tmp_path / "target.npz"
    target.write_text("keep")
    link = tmp_path / "link.npz"
    link.symlink_to(target)
    nodes[link] = stat.S_ISLNK
    if os.geteuid() == 0:
        device = tmp_path / "null.npz"
        os.mknod(device, stat.S_IFCHR | 0o600, os.makedev(1, 3))
        nodes[device] = stat.S_ISCHR
    return nodes, sock, target


def test_a_fifo_a_socket_a_link_or_a_device_as_out_is_refused_and_stays(tmp_path):
    nodes, sock, target = _special_files(tmp_path)
    try:
        for node, kind in nodes.items():
            for args in (["roughness", "generate", "--wavelengths", "0.05", "--amplitudes", "1e-6", "--out", node],
                         ["contact", "solve", str(ROOT / "examples" / "kalker_transient.toml"), "--fields", node],
                         ["track", "calibrate", "--targets", "thesis", "--out", node]):
                fails_cleanly(list(map(str, args)), "give a regular file or a new path")
                assert kind(os.lstat(node).st_mode), f"{node} was replaced by {args[0]} {args[1]}"
        assert target.read_text() == "keep"
    finally:
        sock.close()


def test_the_atomic_writer_replaces_only_regular_files(tmp_path):
    from contact.errors import InputError
    from contact.files import atomic_write_text

    nodes, sock, _ = _special_files(tmp_path)
    try:
        for node, kind in nodes.items():
            with pytest.raises(InputError, match="give a regular file"):
                atomic_write_text(node, "x")
            assert kind(os.lstat(node).st_mode)
        (tmp_path / "folder").mkdir()
        with pytest.raises(InputError, match="it is a directory"):
            atomic_write_text(tmp_path / "folder", "x")
        assert atomic_write_text(tmp_path / "plain.txt", "a").read_text() == "a"
        assert atomic_write_text(tmp_path / "plain.txt", "b").read_text() == "b"
        assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    finally:
        sock.close()


# ------------------------------------------------------------------------------- 3. names and paths round-trip
def test_a_run_whose_profile_paths_hold_a_newline_del_and_x01_completes_and_stays_readable(tmp_path):
    """Rail and wheel files in a folder and under names with control characters: the run completes, and report,
    plan and resume read its directory."""
    from corrsim.study.toml_io import toml_value

    folder = tmp_path / "pro\nfiles\x7f\x01"
    folder.mkdir()
    rail = folder / "rail\n\x01\x7f.prr"
    wheel = folder / "wheel\x7f\n.prw"
    rail.write_bytes((PROFILES / "MBench_UIC60_v3.prr").read_bytes())
    wheel.write_bytes((PROFILES / "MBench_S1002_v3.prw").read_bytes())
    config = tmp_path / "study.toml"
    # the MBench UIC60 head spans -43.7 to 30.6 mm: a mesh of -30 to 30 mm
    config.write_text(SMALL.replace("[mesh]\n", "[mesh]\nu_min = -0.03\nnu = 61\n")
                      + f"[profiles]\nrail_left = {toml_value(str(rail))}\nrail_right = {toml_value(str(rail))}\n"
                      f"wheel = {toml_value(str(wheel))}\n[track_model]\nrail_section = \"60E1\"\n")
    out = tmp_path / "run\n\x01"
    args = ["iterate", "--config", str(config), "--passes", "4000", "--out", str(out)]
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    saved = tomllib.loads((out / "config.toml").read_text())
    assert saved["profiles"]["rail_left"] == str(rail) and saved["profiles"]["wheel"] == str(wheel)
    res = CliRunner().invoke(main, ["report", str(out)])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, ["plan", str(out), "--limit", "level:-10"])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, args)                 # resume: complete, nothing recomputed
    assert res.exit_code == 0, res.output
    assert len(list((out / "iterations").iterdir())) == 3


TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=40)


@settings(max_examples=300, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(strings=st.lists(TEXT, min_size=5, max_size=5))
def test_every_string_of_a_config_round_trips_through_its_toml(strings):
    """Arbitrary Unicode (control characters, DEL, quotes, backslashes, line separators) in the config's
    strings: the TOML the run directory saves reads back to the same values, and a TOML comment holding any of
    them stays a comment."""
    from dataclasses import replace

    from corrsim.study.config import load_config
    from corrsim.study.schema import TrafficClass
    from corrsim.study.toml_io import parse_toml, toml_comment, track_model_toml

    c = load_config(None, {})
    c = replace(c, study=replace(c.study, model=strings[0]),
                profiles=replace(c.profiles, rail_left=strings[1], wheels=(strings[2], strings[3])),
                traffic=(TrafficClass(name=strings[4], share=1.0, wheel=strings[0]),))
    assert parse_toml(c.to_toml()) == json.loads(json.dumps(c.to_dict()))
    for s in strings:
        assert parse_toml("\n".join(toml_comment(s)) + "\nx = 1\n") == {"x": 1}
        assert parse_toml(track_model_toml({"rail_mass": 60.0}, s)) == {"track_model": {"rail_mass": 60.0}}


def test_a_file_name_of_undecodable_bytes_is_refused_in_one_line():
    from corrsim.study.toml_io import toml_value
    from corrsim.errors import ConfigError

    with pytest.raises(ConfigError, match="not valid UTF-8"):
        toml_value(os.fsdecode(b"rail\xff.csv"))


# ------------------------------------------------------------------------------- 4. one lock for every writer
def test_simulate_report_plan_and_validate_respect_the_run_directory_lock(tmp_path):
    out, _ = prepared_run(tmp_path)
    finished_iteration(out)
    (out / "summary.json").write_text('{"final": true}')
    holder = holding(out)
    try:
        for args in (["simulate", "--rigid", "--from", "189", "--to", "189.01", "--out", str(out / "run_in")],
                     ["report", str(out)], ["plan", str(out), "--limit", "level:-10"],
                     ["validate", "--quick", "--out", str(out)]):
            fails_cleanly(args, "is in use by")
    finally:
        holder.kill()
        holder.wait()
    # a finished iterate directory is not a simulation's folder: its summary stays
    fails_cleanly(["simulate", "--rigid", "--from", "189", "--to", "189.01", "--out", str(out)],
                   "is a corrsim iterate run directory")
    assert (out / "summary.json").read_text() == '{"final": true}'
    free = tmp_path / "free"
    holder = holding(free)
    try:
        fails_cleanly(["simulate", "--rigid", "--from", "189", "--to", "189.01", "--out", str(free)], "is in use by")
    finally:
        holder.kill()
        holder.wait()


# ------------------------------------------------------------------------------- 5. inputs that cannot block
def test_fifos_and_devices_as_input_files_are_refused_at_once(tmp_path):
    fifo = tmp_path / "input.toml"
    os.mkfifo(fifo)
    fifo_npz = tmp_path / "distance.npz"
    os.mkfifo(fifo_npz)
    fifo_csv = tmp_path / "rough.csv"
    os.mkfifo(fifo_csv)
    track_file = tmp_path / "track.toml"
    track_file.write_text(f"[track_model]\nmoving = true\nfile = {json.dumps(str(fifo))}\n")
    case = tmp_path / "case.toml"
    case.write_text((ROOT / "examples" / "kalker_transient.toml").read_text().replace(
        "semi_axes = [0.005, 0.004]", f"undeformed_distance = {json.dumps(str(fifo_npz))}", 1))
    rough = tmp_path / "rough.toml"
    rough.write_text(f"[roughness]\nkind = \"file\"\nfile = {json.dumps(str(fifo_csv))}\n")
    for args in (["iterate", "--dry-run", "--config", fifo, "--out", tmp_path / "a"],
                 ["iterate", "--dry-run", "--config", "/dev/zero", "--out", tmp_path / "a"],
                 ["contact", "solve", fifo],
                 ["roughness", "generate", "--from-file", fifo_csv, "--out", tmp_path / "r.csv"],
                 ["iterate", "--dry-run", "--config", track_file, "--out", tmp_path / "a"],
                 ["iterate", "--dry-run", "--config", rough, "--out", tmp_path / "a"]):
        _fails_cleanly_apart(args, "not a regular file")
    _fails_cleanly_apart(["contact", "solve", case], "not a regular file")


def test_an_input_beyond_its_size_limit_is_refused_unread(tmp_path):
    from contact.files import INPUT_LIMITS

    big = tmp_path / "big.toml"
    with open(big, "wb") as fh:
        fh.truncate(INPUT_LIMITS["config"] + 1)           # sparse: no disk used
    fails_cleanly(["iterate", "--dry-run", "--config", str(big), "--out", str(tmp_path / "a")], "may have")


# ------------------------------------------------------------------------------- 6. tracebacks: TOML, paths, damage
def test_toml_that_python_cannot_parse_gives_one_line(tmp_path):
    digits = tmp_path / "digits.toml"
    digits.write_text("[study]\nseed = " + "1" * 5000 + "\n")
    nested = tmp_path / "nested.toml"
    nested.write_text("[study]\nseed = " + "[" * 3000 + "]" * 3000 + "\n")
    for path in (digits, nested):
        fails_cleanly(["iterate", "--dry-run", "--config", str(path), "--out", str(tmp_path / "a")], str(path))
        fails_cleanly(["contact", "solve", str(path)], "malformed TOML")


def test_paths_too_long_with_a_nul_or_a_model_without_py(tmp_path):
    long_name = tmp_path / ("a" * 300)
    fails_cleanly(["iterate", "--dry-run", "--config", str(long_name), "--out", str(tmp_path / "a")],
                   "File name too long")
    fails_cleanly(["report", str(long_name)], "too long")
    fails_cleanly(["iterate", "--dry-run", "--out", str(long_name)], "255")
    assert not os.path.exists(long_name)
    nul = tmp_path / "nul.toml"
    nul.write_text('[profiles]\nrail_left = "rail\\u0000.csv"\n')
    fails_cleanly(["iterate", "--dry-run", "--config", str(nul), "--out", str(tmp_path / "a")], "NUL")
    model = tmp_path / "model.txt"
    model.write_text("PARAMETERS = {}\ndef build(b, p):\n    pass\n")
    fails_cleanly(["iterate", "--dry-run", "--model", str(model), "--out", str(tmp_path / "a")], "ending in .py")


def test_damaged_iteration_files_under_report_plan_and_resume(tmp_path):
    out, args = prepared_run(tmp_path)
    it = finished_iteration(out)
    spectra = (it / "spectra.json").read_text()
    (it / "spectra.json").write_text(spectra[: len(spectra) // 2])
    fails_cleanly(["report", str(out)], "spectra.json")
    (it / "spectra.json").write_text("[1, 2]")
    fails_cleanly(["report", str(out)], "spectra.json")
    (it / "spectra.json").write_text(spectra.replace('"band_u": 0.0', '"band_u": NaN'))
    fails_cleanly(["report", str(out)], "band_u")
    shutil.copytree(it, out / "iterations" / "0002")          # plan needs two iterations
    fails_cleanly(["plan", str(out), "--limit", "level:-10"], "band_u")
    shutil.rmtree(out / "iterations" / "0002")
    (it / "spectra.json").write_text(spectra)
    shutil.rmtree(out / "report", ignore_errors=True)
    (out / "report").write_text("a file")
    fails_cleanly(["report", str(out)], "is not a folder")
    (out / "report").unlink()
    summary = (it / "summary.json").read_text()
    (it / "summary.json").write_text("[]")
    fails_cleanly(["report", str(out)], "summary.json")
    fails_cleanly(args, "summary.json")
    (it / "summary.json").write_text(summary)


def test_an_iteration_or_its_work_folder_that_is_a_file_is_refused_on_resume(tmp_path):
    out, args = prepared_run(tmp_path)
    (out / "iterations" / ".0001.partial").write_text("")
    fails_cleanly(args, ".0001.partial is not a folder")
    (out / "iterations" / ".0001.partial").unlink()
    (out / "iterations" / "0001").write_text("")
    fails_cleanly(args, "0001 is not a folder")


def test_a_crafted_sweep_json_under_plan_and_an_optimise_json_that_is_a_list(tmp_path):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    for text in ('{"runs": 5}', '{"runs": ["x"]}', '{"runs": [{"ok": true, "out": 7}]}', "[]", '{"runs": [{"ok"'):
        (sweep / "sweep.json").write_text(text)
        fails_cleanly(["plan", str(sweep), "--limit", "level:-10"], "sweep.json")
    opt = tmp_path / "opt"
    opt.mkdir()
    (opt / "optimise.json").write_text("[]")
    fails_cleanly(["optimise", "--vary", "study.speed=20:40", "--budget", "2", "--out", str(opt)], "optimise.json")
    (opt / "optimise.json").write_text('{"evaluations": [1, 2]}')
    fails_cleanly(["optimise", "--vary", "study.speed=20:40", "--budget", "2", "--out", str(opt)], "optimise.json")


def test_a_roughness_amplitude_beyond_any_rail_is_refused_not_written_as_nan(tmp_path):
    fails_cleanly(["roughness", "generate", "--wavelengths", "0.05", "--amplitudes", "1e308", "--out",
                    str(tmp_path / "r.csv")], "amplitudes")
    fails_cleanly(["roughness", "generate", "--wavelengths", "0.05", "--amplitudes", "1e-6", "--lateral", "1e308",
                    "--out", str(tmp_path / "r.csv")], "lateral")
    rough = tmp_path / "measured.csv"
    rough.write_text("x,z\n0,0\n1,1e300\n2,0\n3,0\n")
    fails_cleanly(["roughness", "spectrum", str(rough)], "irregularity may have")
    assert not (tmp_path / "r.csv").exists()


# ------------------------------------------------------------------------------- 8. one line means one line
def test_ctrl_c_while_the_command_starts_is_one_line_and_exit_130(tmp_path):
    # from half a second on; a signal that still finds the interpreter importing its own site module (a loaded
    # machine), before any corrsim code runs, is outside the command's reach: that try is repeated later
    for delay in (0.5, 1.0, 2.0, 4.0):
        for retry in range(4):
            proc = subprocess.Popen([sys.executable, "-c", "import cli; cli.main()", "iterate", "--dry-run", "--out",
                                     str(tmp_path / "x")], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                    text=True)
            time.sleep(delay + 0.5 * retry)
            proc.send_signal(signal.SIGINT)
            stdout, stderr = proc.communicate(timeout=120)
            if "init_import_site" not in stderr:
                break
        if proc.returncode == 0:          # it finished before the signal came
            continue
        lines = [line for line in (stdout + stderr).splitlines() if line.strip()]
        assert proc.returncode == 130, (delay, stdout + stderr)
        assert lines == ["error: interrupted"], (delay, lines)


def test_warnings_on_the_way_to_an_error_join_its_one_line():
    import warnings

    import click

    from cli import _Group
    from contact.errors import InputError

    @click.group(cls=_Group)
    def group():
        pass

    @group.command("fail")
    def fail():
        np.float64(1e308) * 10.0                        # numpy's overflow RuntimeWarning
        warnings.warn("a second warning", RuntimeWarning)
        raise InputError("the value is out of range")

    @group.command("quiet")
    def quiet():
        np.float64(1e308) * 10.0
        click.echo("done")

    res = CliRunner().invoke(group, ["fail"])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert lines[0].startswith("error: the value is out of range (after a warning: overflow"), lines
    res = CliRunner().invoke(group, ["quiet"])
    assert res.exit_code == 0 and res.output.strip() == "done", res.output


def test_bench_reference_study_has_no_quick_form():
    try:
        res = _cli(["bench", "--quick", "--skip-dynamics", "--reference-study"], timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("bench --quick --reference-study started the 40,000-passage study")
    assert res.returncode == 2 and "no quick form" in res.stderr, res.stderr
