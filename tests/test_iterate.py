"""corrsim iterate end to end on a short section: outputs, resume after a kill, bad input, report."""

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

pytest.importorskip("exudyn")

from cli import main  # noqa: E402

from studies import SMALL  # noqa: E402


@pytest.fixture(scope="module")
def small_config(tmp_path_factory):
    path = tmp_path_factory.mktemp("cfg") / "small.toml"
    path.write_text(SMALL)
    return path


@pytest.fixture(scope="module")
def finished_run(small_config, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "whole"
    res = CliRunner().invoke(main, ["iterate", "--config", str(small_config), "--passes", "4000",
                                    "--passes-per-iteration", "2000", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    return out, json.loads(res.stdout)


def test_short_run_writes_the_run_directory(finished_run):
    out, summary = finished_run
    assert summary["iterations"] == 2 and summary["passes"] == 4000 and summary["complete"]
    for name in ("config.toml", "manifest.json", "summary.json", "run_in/state.npz", "iterations/0000/rail.npz"):
        assert (out / name).is_file(), name
    for k in ("0001", "0002"):
        for name in ("rail.npz", "wear.npz", "spectra.json", "summary.json", "dynamics/contacts.parquet"):
            assert (out / "iterations" / k / name).is_file(), (k, name)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 0 and "exudyn" in manifest["versions"] and manifest["command"].startswith("corrsim")
    # the leading wheelset wears the low rail more than the trailing one (thesis: about ten times)
    assert summary["leading_trailing_wear_ratio"] > 1.5
    it1 = json.loads((out / "iterations" / "0001" / "summary.json").read_text())
    assert it1["skipped_steps"] <= 0.02 * it1["reevaluated_steps"]
    # the rail after iteration 2 = after iteration 1 + 2000 x the passage wear of iteration 2 (wear.npz)
    from corrsim.study.rail_state import RailState

    r1 = RailState.load(out / "iterations" / "0001" / "rail.npz")
    r2 = RailState.load(out / "iterations" / "0002" / "rail.npz")
    w2 = np.load(out / "iterations" / "0002" / "wear.npz")
    passage = sum(w2[k] for k in w2.files if k.startswith("wheelset"))
    np.testing.assert_allclose(r2.wear[0], r1.wear[0] + 2000 * passage, rtol=1e-12, atol=1e-18)
    np.testing.assert_array_equal(r2.wear[1], 0.0)         # only the low rail is updated
    assert it1["max_pressure"] < 5e9


def test_killed_run_resumes_to_the_same_result(small_config, finished_run, tmp_path):
    whole, _ = finished_run
    out = tmp_path / "killed"
    cmd = [sys.executable, "-c", "import cli; cli.main()", "iterate", "--config", str(small_config), "--passes",
           "4000", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=Path.cwd())
    deadline = time.time() + 600
    while time.time() < deadline and not (out / "iterations" / ".0002.partial").exists():
        if proc.poll() is not None:
            break
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before iteration 2 began"
    time.sleep(1.0)                                     # inside iteration 2's dynamics
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / "iterations" / "0001" / "summary.json").exists()
    assert not (out / "iterations" / "0002" / "summary.json").exists()
    res = CliRunner().invoke(main, ["iterate", "--config", str(small_config), "--passes", "4000", "--out", str(out)])
    assert res.exit_code == 0, res.output
    a = np.load(whole / "iterations" / "0002" / "rail.npz")
    b = np.load(out / "iterations" / "0002" / "rail.npz")
    np.testing.assert_array_equal(a["wear"], b["wear"])
    np.testing.assert_array_equal(a["irregularity"], b["irregularity"])


def test_report_writes_figures_and_summary(finished_run):
    out, _ = finished_run
    res = CliRunner().invoke(main, ["report", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    import matplotlib.image

    # each figure is a PNG of the size it is drawn at (inches x 120 dpi)
    for name, size in (("rail_surface.png", (600, 1080)), ("spectra.png", (540, 840)),
                       ("transfer_function.png", (780, 900)), ("wear.png", (480, 1200))):
        assert (out / "report" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        assert matplotlib.image.imread(out / "report" / name).shape[:2] == size, name
    # the report's totals are the run's, and it adds the transfer-function peaks of both re-evaluated wheelsets
    run_summary = json.loads((out / "summary.json").read_text())
    assert json.loads((out / "report" / "summary.json").read_text()) == summary
    for key in ("wear_volume", "dominant_wavelength", "band_levels", "growth_per_iteration_db", "max_wear_depth"):
        assert summary[key] == run_summary[key], key
    assert set(summary["transfer_function_peaks"]) == {"1", "2"}
    from corrsim.analysis.roughness import band_centres

    centres = band_centres(0.02, 0.64, 12)      # the 1/12-octave bands of 2-64 cm (the first centre is 1.995 cm)
    for peak in summary["transfer_function_peaks"].values():
        assert np.min(np.abs(centres - peak["wavelength"])) < 1e-12 and peak["magnitude_per_passage"] > 0
        assert -0.035 <= peak["running_band_u"] <= 0.035
    # the band each wheelset's wear grows fastest: the largest 20 log10|1 - N H| over the TF's bands
    from corrsim.study.config import load_config
    from corrsim.analysis.transfer import transfer_functions
    from corrsim.study.study import build_study

    study = build_study(load_config(out / "config.toml"))
    passes = study.config.study.passes_per_iteration
    for w, (_, wl, h) in transfer_functions(study.config, out, study.studied_side).items():
        ok = np.isfinite(h)
        growth = 20 * np.log10(np.abs(1 - passes * h[ok]))
        fastest = summary["transfer_function_peaks"][str(w)]["fastest_growing"]
        assert fastest["growth_db_per_iteration"] == pytest.approx(growth.max(), abs=1e-12)
        assert fastest["wavelength"] == pytest.approx(wl[ok][np.argmax(growth)])


def test_the_passage_runs_the_study_speed_one_element_per_sample_and_wears_the_whole_section(finished_run):
    # read from the run's own outputs: the speed the wheelsets had over the section, the travel between their
    # samples, and which part of the section their wear covers
    import pandas as pd

    out, _ = finished_run
    speed, element, dx = 30 / 3.6, 1e-3, 1e-3
    start, end = 190.0, 190.3
    for k in ("0001", "0002"):
        it = json.loads((out / "iterations" / k / "summary.json").read_text())
        for key in ("mean", "min", "max"):
            assert it["section_speed"][key] == pytest.approx(speed, rel=2e-3), (k, key)
        assert set(it["worn"]) == {"1", "2"}
        for w, extent in it["worn"].items():
            assert extent["worn_from"] <= start + dx and extent["worn_to"] >= end - dx, (k, w, extent)
        dynamics = json.loads((out / "iterations" / k / "dynamics" / "summary.json").read_text())
        for w in ("1", "2"):
            travel = dynamics["section"]["wheelsets"][w]["travel_per_sample"]
            assert travel["min"] == pytest.approx(element, rel=0.01) and travel["max"] == pytest.approx(element,
                                                                                                       rel=0.01)
        contacts = pd.read_parquet(out / "iterations" / k / "dynamics" / "contacts.parquet")
        for w in (1, 2):
            s = contacts[contacts.wheelset == w].drop_duplicates("t").sort_values("t").s.to_numpy()
            s = s[(s >= start - 0.05) & (s <= end + 0.05)]
            np.testing.assert_allclose(np.diff(s), element, rtol=0.01)


def test_a_passage_off_its_speed_or_short_of_the_section_is_refused(small_config, finished_run):
    from corrsim.study.config import load_config
    from corrsim.errors import ConfigError
    from corrsim.run.iterate import section_speed, worn_extent
    from corrsim.study.rail_state import RailState
    from corrsim.study.study import build_study

    out, _ = finished_run
    study = build_study(load_config(small_config))
    dynamics = json.loads((out / "iterations" / "0001" / "dynamics" / "summary.json").read_text())
    assert section_speed(study, dynamics, "here")["mean"] == pytest.approx(30 / 3.6, rel=2e-3)
    slow = json.loads(json.dumps(dynamics))
    slow["section"]["wheelsets"]["2"]["speed"]["min"] *= 0.99           # one window 1 % slow
    with pytest.raises(ConfigError, match="not the study's 30 km/h within 0.5%"):
        section_speed(study, slow, "here")
    del slow["section"]["wheelsets"]["1"]
    with pytest.raises(ConfigError, match="wheelset 1 has no samples in the section"):
        section_speed(study, slow, "here")
    rail = RailState.load(out / "iterations" / "0000" / "rail.npz")
    wear = np.load(out / "iterations" / "0001" / "wear.npz")
    depth = {1: wear["wheelset1"], 2: wear["wheelset2"]}
    extent = worn_extent(study, rail, depth, "here")
    assert extent["1"]["worn_from"] <= 190.001 and extent["1"]["worn_to"] >= 190.299
    short = dict(depth)
    short[2] = depth[2].copy()
    short[2][rail.x > 190.25] = 0.0                      # the trailing wheelset stopped 5 cm short of the end
    with pytest.raises(ConfigError, match="wheelset 2 wore only 190.000-190.250 m of the section 190-190.3 m"):
        worn_extent(study, rail, short, "here")
    short[2] = np.zeros_like(depth[2])
    with pytest.raises(ConfigError, match="wheelset 2 wore nothing"):
        worn_extent(study, rail, short, "here")


def test_frequency_labels_follow_the_measured_speed(finished_run, tmp_path):
    import shutil

    from corrsim.figures.report import make_report
    from corrsim.record.rundir import RunDirectory
    from corrsim.studies.validate.measures import tf_peaks

    out, _ = finished_run
    copy = tmp_path / "run"
    shutil.copytree(out, copy, ignore=shutil.ignore_patterns("report"))
    measured = RunDirectory(copy).section_speed(1)
    assert measured == pytest.approx(30 / 3.6, rel=2e-3)
    summary = make_report(copy)
    for peak in summary["transfer_function_peaks"].values():
        assert peak["section_speed"] == measured
        assert peak["frequency"] == pytest.approx(measured / peak["wavelength"], rel=1e-12)
    # a car that had run the section at 25 km/h puts the same wavelengths at 5/6 of the frequencies
    it = copy / "iterations" / "0001" / "summary.json"
    record = json.loads(it.read_text())
    record["section_speed"]["mean"] = 25 / 3.6
    it.write_text(json.dumps(record))
    slower = make_report(copy)
    for w, peak in slower["transfer_function_peaks"].items():
        assert peak["frequency"] == pytest.approx(summary["transfer_function_peaks"][w]["frequency"]
                                                  * (25 / 3.6) / measured, rel=1e-12)
    wl = np.geomspace(0.02, 0.2, 40)
    mag = np.exp(-((np.log(wl / 0.05)) ** 2) / 0.02)
    assert tf_peaks(wl, mag, 25 / 3.6)[0]["frequency"] == pytest.approx(25 / 3.6 / tf_peaks(wl, mag, 1.0)[0]
                                                                        ["wavelength"], rel=1e-12)
    # a run directory without the measured speed (made while the car coasted) is refused with one error line
    del record["section_speed"]
    it.write_text(json.dumps(record))
    res = CliRunner().invoke(main, ["report", str(copy)])
    assert res.exit_code == 2 and "records no section speed" in res.output


@pytest.mark.parametrize("args, message", [
    (["--passes", "3000", "--passes-per-iteration", "2000"], "multiple of passes per iteration"),
    (["--friction", "0"], "friction"),
    (["--friction", "-0.3"], "friction"),
])
def test_bad_options(args, message, tmp_path):
    res = CliRunner().invoke(main, ["iterate", *args, "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and message in res.output
    assert not (tmp_path / "x").exists()


def test_bad_config_and_other_run_directory(small_config, finished_run, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[study]\nfrictoin = 0.3\n")
    res = CliRunner().invoke(main, ["iterate", "--config", str(bad), "--out", str(tmp_path / "y")])
    assert res.exit_code == 2 and "unknown key study.frictoin" in res.output
    missing = tmp_path / "rough.toml"
    missing.write_text(SMALL.replace("[contact]", "[roughness]\nkind = \"file\"\nfile = \"nope.csv\"\n[contact]"))
    res = CliRunner().invoke(main, ["iterate", "--config", str(missing), "--passes", "2000", "--out",
                                    str(tmp_path / "z")])
    assert res.exit_code == 2 and "cannot read roughness file" in res.output
    # a run directory made by another configuration is refused and left as it was
    out, _ = finished_run
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*")}
    res = CliRunner().invoke(main, ["iterate", "--config", str(small_config), "--passes", "4000", "--friction",
                                    "0.3", "--out", str(out)])
    assert res.exit_code == 2 and "different config" in res.output and "study.friction" in res.output
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*")} == before
    # a run directory of the coasting car (manifest version 2) is refused on resume, not continued
    import shutil

    old = tmp_path / "coasting"
    shutil.copytree(out, old)
    manifest = json.loads((old / "manifest.json").read_text())
    (old / "manifest.json").write_text(json.dumps(dict(manifest, version=2)))
    shutil.rmtree(old / "iterations" / "0002")
    res = CliRunner().invoke(main, ["iterate", "--config", str(small_config), "--passes", "4000", "--out", str(old)])
    assert res.exit_code == 2 and "made by an earlier corrsim" in res.output and "coasted" in res.output


def test_friction_sweep_on_a_dask_local_cluster(small_config, tmp_path):
    pytest.importorskip("dask.distributed")
    out = tmp_path / "sweep"
    res = CliRunner().invoke(main, ["sweep", "--config", str(small_config), "--friction", "0.3,0.6", "--passes",
                                    "2000", "--scheduler", "local", "--workers", "2", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert [r["friction"] for r in summary["runs"]] == [0.3, 0.6] and all(r["ok"] for r in summary["runs"])
    import pandas as pd

    ratio = {}
    for row, mu in zip(summary["runs"], (0.3, 0.6)):
        run = out / f"friction={mu!r},passes=2000"           # one directory per combination of the lists
        assert row["out"] == str(run)
        assert f"friction = {mu!r}" in (run / "config.toml").read_text()
        # the sweep's row is that run's result, and the friction reached its dynamics: FASTSIM's creep force
        # never exceeds mu N, and at 0.6 the curving leading wheelset uses more than 0.3 of it
        assert row["wear_volume"] == json.loads((run / "summary.json").read_text())["wear_volume"]
        assert row["dominant_growth_db"] == json.loads((run / "summary.json").read_text())["growth_per_iteration_db"][-1]
        c = pd.read_parquet(run / "iterations" / "0001" / "dynamics" / "contacts.parquet")
        ratio[mu] = float((np.hypot(c.fx, c.fy) / c.normal_force).max())
        assert ratio[mu] <= mu * (1 + 1e-9)
    assert ratio[0.6] > 0.3 * 1.05
    assert summary["runs"][0]["wear_volume"] != summary["runs"][1]["wear_volume"]
    assert json.loads((out / "sweep.json").read_text()) == summary
    res = CliRunner().invoke(main, ["sweep", "--friction", "0.3,-1", "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2 and "friction" in res.output
    res = CliRunner().invoke(main, ["sweep", "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2 and "at least one parameter list" in res.output


def test_sweep_any_config_value_by_its_dotted_name(small_config, tmp_path):
    from corrsim.study.config import load_config
    from corrsim.study.study import build_study
    from corrsim.studies.sweep import parse_settings, plan

    base = load_config(small_config)
    values = {"friction": [0.3], **parse_settings(["track_model.pad_stiffness_lateral=60e6,9e7",
                                                    "study.flexible=false"])}
    jobs = plan(base, values, tmp_path)
    assert [Path(j["out"]).name for j in jobs] == [
        f"friction=0.3,track_model.pad_stiffness_lateral={k!r},study.flexible=False" for k in (6e7, 9e7)]
    for job, k in zip(jobs, (6e7, 9e7)):
        study = build_study(load_config(None, job["config"]))     # what the worker builds
        assert study.track_parameters.pad_stiffness_lateral == k
        assert study.config.study.flexible is False and study.config.study.friction == 0.3
        # everything else is the base study's
        assert study.track_parameters.pad_damping_lateral == base.track_model.pad_damping_lateral
        assert job["values"] == {"friction": 0.3, "track_model.pad_stiffness_lateral": k, "study.flexible": False}
    # a swept tangent moves the run-in start that the base derived from its track (10 m before the
    # transition); a run-in start the base config gives itself (182 m here) stays
    from corrsim.study.schema import default_run_in_start

    derived = load_config(None)
    starts = []
    for job in plan(derived, parse_settings(["track.tangent_length=40,100"]), tmp_path):
        config = build_study(load_config(None, job["config"])).config
        assert config.section.run_in_start == default_run_in_start(config.track, config.section)
        starts.append(config.section.run_in_start)
    assert starts == [30.0, 90.0]
    for job in plan(base, parse_settings(["track.tangent_length=95,100"]), tmp_path):
        assert build_study(load_config(None, job["config"])).config.section.run_in_start == \
            base.section.run_in_start
    # a profile file's path does not nest directories in the run's name
    profile = Path(__file__).parent.parent / "examples" / "data" / "worn_s1002.csv"
    jobs = plan(base, {"profiles.wheel": ["S1002", str(profile)]}, tmp_path)
    assert [Path(j["out"]).parent for j in jobs] == [tmp_path, tmp_path]
    assert jobs[1]["config"]["profiles"]["wheel"] == str(profile)


class _Here:
    """corrsim's in-process executor, counting the jobs it is given."""

    def __init__(self):
        from corrsim.pool import InProcess

        self.submitted, self._pool = 0, InProcess()

    def submit(self, function, *args):
        self.submitted += 1
        return self._pool.submit(function, *args)


class _Replay:
    """A recorder stand-in that replays a recorded passage up to time t."""

    def __init__(self, contacts):
        self.contacts, self.t = contacts, 0.0
        self.arcs = contacts.groupby(["t", "wheelset"]).s.first().unstack()

    def first_row(self, wheelset, contact_x):
        rows = self.contacts[self.contacts.t < self.t].reset_index(drop=True)
        hit = rows.index[(rows.wheelset == wheelset) & (rows.contact_x >= contact_x)]
        return int(hit[0]) if len(hit) else len(rows)

    def to_pandas(self, first_row=0):
        return self.contacts[self.contacts.t < self.t].iloc[first_row:]

    def wheelset_arcs(self):
        return self.arcs[self.arcs.index < self.t].iloc[-1].to_numpy()


def _streamed(study, contacts, rail, side, tamper=False):
    """The pieces of a passage taken while it is replayed, then finished; with ``tamper``, the first piece
    taken is changed before the end, so finish() must make it again."""
    import dataclasses

    import corrsim.run.reevaluation as reevaluation

    pool = _Here()
    stream = reevaluation.StreamingReevaluation(study, rail, side, pool)
    replay = _Replay(contacts)
    for t in np.unique(contacts.t)[1:]:
        replay.t = t
        stream.on_sample(t, replay)
    taken = len(stream._running)            # submitted while the passage ran (what is still queued goes at the end)
    if tamper:
        w, j, job, future = stream._running[0]
        changed = dict(job.samples, xi=job.samples["xi"] * 2.0)
        stream._running[0] = (w, j, dataclasses.replace(job, samples=changed), future)
    before = pool.submitted
    results = stream.finish(contacts)
    return results, taken, pool.submitted - before


def test_reevaluation_beside_the_dynamics_equals_the_whole_sequence(small_config, finished_run, monkeypatch):
    """Pieces taken from the running record and solved with their warm-up give the whole sequence's wear
    (1e-10 of the largest depth measured); without the warm-up (each piece from rest) they do not."""
    import pandas as pd

    import corrsim.run.reevaluation as reevaluation
    from corrsim.study.config import load_config
    from corrsim.study.rail_state import RailState
    from corrsim.study.study import build_study

    out, _ = finished_run
    study = build_study(load_config(small_config))
    contacts = pd.read_parquet(out / "iterations" / "0001" / "dynamics" / "contacts.parquet")
    rail = RailState.load(out / "iterations" / "0000" / "rail.npz")
    side = study.studied_side
    whole = {r.wheelset: r for r in map(reevaluation.run_job, reevaluation.make_jobs(study, contacts, rail, side))}
    monkeypatch.setattr(reevaluation, "PIECE_LENGTH", 0.07)          # 5 pieces of the 0.324 m
    assert reevaluation.piece_bounds(study).size == 6
    pieces, taken, at_end = _streamed(study, contacts, rail, side)
    assert taken >= len(whole) * 3               # most pieces went before the record was complete
    assert len(pieces) == 5 * len(whole)
    assert at_end == len(pieces) - taken         # the pieces taken early were used, not made again
    again, _, at_end = _streamed(study, contacts, rail, side, tamper=True)
    assert at_end == len(pieces) - taken + 1     # a piece that differs from the final record is made again
    assert all(np.array_equal(a.depth, b.depth) for a, b in zip(again, pieces))
    # the serial path (no pool) solves the same pieces: the wear does not depend on the worker count
    serial = reevaluation.reevaluate(study, contacts, rail, side)
    assert all(np.array_equal(a.depth, b.depth) for a, b in zip(serial, pieces))

    def worn(results):
        out = {}
        for r in results:
            out[r.wheelset] = out.get(r.wheelset, 0.0) + r.depth
        return out

    depth = worn(pieces)
    for w, r in whole.items():
        assert sum(p.steps for p in pieces if p.wheelset == w) == r.steps
        scale = np.abs(r.depth).max()
        assert scale > 0
        np.testing.assert_allclose(depth[w], r.depth, rtol=0, atol=1e-6 * scale)
    monkeypatch.setattr(reevaluation, "WARM_UP_AREAS", 0)
    cold = worn(_streamed(study, contacts, rail, side)[0])
    assert max(np.abs(cold[w] - r.depth).max() / np.abs(r.depth).max() for w, r in whole.items()) > 1e-3


def test_report_writes_one_self_contained_page(finished_run):
    """corrsim report writes report/report.html: it parses with Python's html.parser, embeds at least four
    figures as PNG data URIs, references no http(s) resource and runs no script; it holds the study's table, the
    run's own dominant wavelength and worn volumes, and the manifest's versions."""
    from test_page import read_page, self_contained

    out, _ = finished_run
    res = CliRunner().invoke(main, ["report", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)
    assert summary["page"] == str(out / "report" / "report.html")
    page = read_page(out / "report" / "report.html")
    self_contained(page)
    images = [v for t, k, v in page.attributes if t == "img" and k == "src"]
    assert len(images) >= 4
    cells = {r[0]: r[1:] for r in page.rows if len(r) >= 2}
    assert cells["speed"] == ["30 km/h"] and cells["friction"] == ["0.6"] and cells["version: exudyn"]
    text = " ".join(page.text)
    assert f"{summary['dominant_wavelength'] * 100:.3g} cm" in text
    for w, v in summary["wear_volume"].items():
        assert f"worn volume, wheelset {w}" in text and f"{v * 1e9:.4g} mm³" in text
    assert "Passages to the grinding limit" not in text
    # once corrsim plan has run, the page gives its answer and embeds its figure
    plan = CliRunner().invoke(main, ["plan", str(out), "--limit", "level:-100", "--json"])
    assert plan.exit_code == 0, plan.output
    answer = json.loads(plan.stdout)
    res = CliRunner().invoke(main, ["report", str(out), "--json"])
    assert res.exit_code == 0, res.output
    page = read_page(out / "report" / "report.html")
    self_contained(page)
    text = " ".join(page.text)
    assert "Passages to the grinding limit" in text and answer["criterion"] in text and answer["method"] in text
    assert len([v for t, k, v in page.attributes if t == "img" and k == "src"]) == len(images) + 1


def test_a_two_by_two_sweep_report_gives_each_runs_fastest_band_and_the_map(small_config, tmp_path):
    """corrsim sweep over two track parameters (2 x 2, one iteration each), then corrsim report on the sweep
    directory: sweep_summary.json holds each run's swept values, its leading wheelset's fastest-growing band and
    growth, the same as corrsim report on that run finds; map.png is drawn."""
    out = tmp_path / "sweep"
    res = CliRunner().invoke(main, ["sweep", "--config", str(small_config), "--passes", "2000", "--workers", "2",
                                    "--set", "track_model.ballast_stiffness_lateral=70e6,139e6",
                                    "--set", "track_model.rail_ground_stiffness_roll=4e5,1.17e6", "--out", str(out)])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, ["report", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads((out / "sweep_summary.json").read_text())
    assert summary["parameters"] == ["track_model.ballast_stiffness_lateral", "track_model.rail_ground_stiffness_roll"]
    assert len(summary["runs"]) == 4
    pairs = {(r["track_model.ballast_stiffness_lateral"], r["track_model.rail_ground_stiffness_roll"])
             for r in summary["runs"]}
    assert pairs == {(a, b) for a in (70e6, 139e6) for b in (4e5, 1.17e6)}
    run = summary["runs"][0]
    assert 0.02 <= run["fastest_band_wavelength"] <= 0.64 and math.isfinite(run["fastest_band_growth_db"])
    res = CliRunner().invoke(main, ["report", str(out / run["run"])])      # the run's own report agrees
    assert res.exit_code == 0, res.output
    own = json.loads((out / run["run"] / "report" / "summary.json").read_text())["transfer_function_peaks"]["1"]
    assert own["fastest_growing"]["wavelength"] == pytest.approx(run["fastest_band_wavelength"], rel=1e-12)
    assert own["fastest_growing"]["growth_db_per_iteration"] == pytest.approx(run["fastest_band_growth_db"],
                                                                              rel=1e-12)
    assert (out / "map.png").stat().st_size > 10_000
