"""corrsim optimise: a budget of evaluations over config values, each a normal run directory; resumes after a kill."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

pytest.importorskip("exudyn")

from cli import main  # noqa: E402
from studies import SMALL  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _design_speeds(n, low=25.0, high=35.0, seed=0):
    from scipy.stats import qmc

    return sorted(low + (high - low) * qmc.LatinHypercube(1, seed=seed).random(n)[:, 0])


def test_optimise_with_a_budget_of_three_resumes_after_a_kill(tmp_path):
    config = tmp_path / "small.toml"
    config.write_text(SMALL.replace("flexible = false", "flexible = false\npasses = 2000"))
    out = tmp_path / "opt"
    args = ["optimise", "--config", str(config), "--vary", "study.speed=25:35", "--budget", "3", "--workers", "1",
            "--out", str(out), "--json"]
    proc = subprocess.Popen([sys.executable, str(ROOT / "cli.py"), *args], cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and not list(out.glob("evaluations/*/summary.json")):
        time.sleep(0.5)
    os.kill(proc.pid, signal.SIGKILL)            # after the first evaluation, during the second
    proc.wait()
    finished = {p.parent.name for p in out.glob("evaluations/*/summary.json")}
    assert 1 <= len(finished) < 3
    res = CliRunner().invoke(main, args)
    assert res.exit_code == 0, res.output
    result = json.loads(res.stdout)
    assert len(result["evaluations"]) == 3 and all(e["ok"] for e in result["evaluations"])
    speeds = sorted(e["values"]["study.speed"] for e in result["evaluations"])
    assert speeds == pytest.approx(_design_speeds(3))                 # the design, whatever the interruption
    assert result["best"]["objective_value"] == min(e["objective_value"] for e in result["evaluations"])
    for e in result["evaluations"]:                                   # every evaluation is a normal run
        assert (Path(e["out"]) / "config.toml").is_file() and (Path(e["out"]) / "summary.json").is_file()
    again = CliRunner().invoke(main, args)                           # all done: read back, nothing run
    assert again.exit_code == 0 and json.loads(again.stdout)["best"] == result["best"]


@pytest.mark.parametrize("args, message", [
    (["--vary", "study.sped=20:40"], "the config has no key study.sped"),
    (["--vary", "study.model=1:2"], "is not a number"),
    (["--vary", "study.speed=40:20"], "needs finite LOW < HIGH"),
    (["--vary", "speed"], "--vary must be SECTION.KEY=LOW:HIGH"),
    (["--vary", "study.speed=20:40", "--objective", "fun"], "--objective must be one of"),
    (["--vary", "study.speed=20:40", "--objective", "passages-to-limit"], "needs --limit"),
    (["--vary", "study.speed=20:40", "--budget", "0"], "--budget must lie between"),
    (["--vary", "study.speed=0.5:40"], "speed must lie between 1 and 200"),
])
def test_bad_optimisations(args, message, tmp_path):
    res = CliRunner().invoke(main, ["optimise", *args, "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1


def test_the_search_spends_its_budget_and_finds_a_minimum(tmp_path, monkeypatch):
    """The optimiser itself, on an analytic objective (no runs): design plus Nelder-Mead use exactly the budget
    and end near the minimum of (speed - 31)^2 + (friction - 0.42)^2 scaled."""
    import corrsim.studies.optimise as opt
    from corrsim.study.config import load_config

    def fake(job):
        v = job["values"]
        value = ((v["study.speed"] - 31.0) / 10) ** 2 + ((v["study.friction"] - 0.42) / 0.4) ** 2
        return {**job, "ok": True, "objective_value": value, "seconds": 0.0}

    monkeypatch.setattr(opt, "_evaluate", fake)
    base = load_config(None, {})
    vary = opt.parse_vary(["study.speed=20:40", "study.friction=0.2:0.6"], base)
    result = opt.optimise(base, vary, "growth", 30, tmp_path / "o", workers=1)
    assert len(result["evaluations"]) <= 30
    best = result["best"]["values"]
    assert best["study.speed"] == pytest.approx(31.0, abs=0.5)
    assert best["study.friction"] == pytest.approx(0.42, abs=0.02)


def test_optimise_on_a_local_dask_cluster(tmp_path):
    pytest.importorskip("dask.distributed")
    config = tmp_path / "small.toml"
    config.write_text(SMALL.replace("flexible = false", "flexible = false\npasses = 2000"))
    res = CliRunner().invoke(main, ["optimise", "--config", str(config), "--vary", "study.speed=25:35", "--budget", "1",
                                    "--workers", "1", "--scheduler", "local", "--out", str(tmp_path / "opt"), "--json"])
    assert res.exit_code == 0, res.output
    result = json.loads(res.stdout)
    assert len(result["evaluations"]) == 1 and result["best"]["ok"]
    assert (Path(result["best"]["out"]) / "summary.json").is_file()


def test_parallel_search_chains_repeat_and_share_the_budget(tmp_path, monkeypatch):
    """With two workers the rest of the budget after the design goes to two Nelder-Mead chains in parallel
    (from the two best design points, half the budget each): the budget holds, the minimum is found, and a
    second run gives the same evaluations."""
    import corrsim.studies.optimise as opt
    from corrsim.study.config import load_config

    class Here:                      # the shared pool, in this process: the fake objective needs no workers
        def submit(self, fn, job):
            from concurrent.futures import Future

            f = Future()
            f.set_result(fn(job))
            return f

        def shutdown(self):
            pass

    def fake(job):
        v = job["values"]
        value = ((v["study.speed"] - 31.0) / 10) ** 2 + ((v["study.friction"] - 0.42) / 0.4) ** 2
        return {**job, "ok": True, "objective_value": value, "seconds": 0.0}

    monkeypatch.setattr(opt, "_evaluate", fake)
    monkeypatch.setattr("corrsim.pool.executor", lambda workers, scheduler=None: Here())
    monkeypatch.setattr("corrsim.pool.map_jobs", lambda fn, jobs, workers=1, scheduler=None: [fn(j) for j in jobs])
    base = load_config(None, {})
    vary = opt.parse_vary(["study.speed=20:40", "study.friction=0.2:0.6"], base)
    runs = [opt.optimise(base, vary, "growth", 40, tmp_path / f"o{k}", workers=2) for k in range(2)]
    assert len(runs[0]["evaluations"]) <= 40
    assert sorted(e["key"] for e in runs[0]["evaluations"]) == sorted(e["key"] for e in runs[1]["evaluations"])
    best = runs[0]["best"]["values"]
    assert best["study.speed"] == pytest.approx(31.0, abs=0.5)
    assert best["study.friction"] == pytest.approx(0.42, abs=0.02)


def test_a_variant_keeps_the_default_run_in_start_default():
    """A varied section start or tangent moves a default run-in start with it (10 m before the transition, or 0);
    a run-in start the study gives stays."""
    from corrsim.study.config import load_config
    from corrsim.studies.optimise import variant

    base = load_config(None, {})
    assert variant(base, [("section", "start", 60.0, 120.0)], [80.0]).section.run_in_start == 0.0
    assert variant(base, [("track", "tangent_length", 40.0, 120.0)], [50.0]).section.run_in_start == 40.0
    given = load_config(None, {"section": {"run_in_start": 5.0}})
    assert variant(given, [("track", "tangent_length", 40.0, 120.0)], [50.0]).section.run_in_start == 5.0
