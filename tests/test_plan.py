"""corrsim plan: passages to a grinding limit, recovered from synthetic runs of known exponential growth."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from cli import main
from corrsim.study.config import load_config
from corrsim.analysis.plan import Criterion, band_peak_to_peak, plan_run
from corrsim.study.rail_state import LEFT, RailState
from corrsim.analysis.roughness import third_octave_levels
from corrsim.analysis.spectra import kept, rail_line, spectra
from corrsim.store import atomic_write_json

WAVELENGTH = 0.04          # m, the growing corrugation
GROWTH = 1.5e-4            # 1/passage: amplitude x exp(GROWTH n)
PER_ITERATION = 2000


def _synthetic_run(path, iterations=6, growth=GROWTH, amplitude=1e-6):
    """A run directory whose rail is a 4 cm sine of amplitude a0 exp(growth n) on a faint broad-band floor."""
    config = load_config(None, {"study": {"passes": iterations * PER_ITERATION, "passes_per_iteration": PER_ITERATION},
                                "section": {"length": 4.0}})
    path.mkdir()
    (path / "config.toml").write_text(config.to_toml())
    m, sec = config.mesh, config.section
    rng = np.random.default_rng(1)
    floor = None
    for k in range(iterations + 1):
        rail = RailState(sec.start, sec.length, m.dx, m.u_min, m.du, m.nu, m.ramp_length, m.transition_length)
        if floor is None:
            floor = 1e-9 * rng.standard_normal(rail.x.size)
        z = amplitude * math.exp(growth * k * PER_ITERATION) * np.sin(2 * np.pi * rail.x / WAVELENGTH) + floor
        rail.set_irregularity(LEFT, z)
        d = path / "iterations" / f"{k:04d}"
        d.mkdir(parents=True)
        rail.save(d / "rail.npz")
        if k:
            atomic_write_json(d / "spectra.json", spectra(rail, LEFT, 0.0, 0.02, 0.64))
            atomic_write_json(d / "summary.json", {"iteration": k, "side": "left"})
    return config


def _level_at(run, k):
    rail = RailState.load(run / "iterations" / f"{k:04d}" / "rail.npz")
    c, lev = third_octave_levels(rail_line(rail, LEFT, 0.0)[kept(rail)], rail.dx, 0.02, 0.64)
    return c, lev


def test_extrapolated_level_crossing_recovers_the_exponential_growth(tmp_path):
    run = tmp_path / "run"
    _synthetic_run(run)
    c, lev0 = _level_at(run, 0)
    j = int(np.argmax(lev0))
    assert abs(c[j] / WAVELENGTH - 1) < 0.15
    target = lev0[j] + 20.0                   # 20 dB above the start: beyond the 12,000 simulated passages
    expected = 20.0 / (20 / math.log(10) * GROWTH)
    p = plan_run(run, Criterion.parse(f"level:{target}", (0.02, 0.64)), fit_last=4, passages_per_day=100.0)
    assert p.method == "extrapolated" and p.simulated_passages == 12000
    assert p.passages == pytest.approx(expected, rel=0.02)
    assert p.days == pytest.approx(p.passages / 100.0)
    assert p.wavelength == pytest.approx(c[j])
    lo, hi = p.passages_range
    assert lo <= p.passages <= hi and hi - lo < 0.01 * p.passages      # an exact exponential: a tight fit


def test_a_crossing_within_the_run_is_interpolated_not_extrapolated(tmp_path):
    run = tmp_path / "run"
    _synthetic_run(run)
    c, lev0 = _level_at(run, 0)
    target = float(np.max(lev0)) + 6.0
    p = plan_run(run, Criterion.parse(f"level:{target}", (0.02, 0.64)))
    assert p.method == "within the simulation"
    assert p.passages == pytest.approx(6.0 / (20 / math.log(10) * GROWTH), rel=0.02)
    assert p.passages_range[0] <= p.passages <= p.passages_range[1]


def test_depth_criterion(tmp_path):
    run = tmp_path / "run"
    _synthetic_run(run)
    p = plan_run(run, Criterion.parse("depth:2e-5", (0.03, 0.06)))
    # peak to peak of the sine is 2 a0 exp(growth n): 20 um at n = ln(10) / growth
    assert p.method == "extrapolated"
    assert p.passages == pytest.approx(math.log(10) / GROWTH, rel=0.02)
    # the band-passed depth of a 4 cm sine beside a 50 cm one: the end tapers and the soft band edges leave
    # 0.5-2 % (measured on 2 and 3.7 m records); without them the filter's ringing gave 10-15 %
    for length in (2.0, 3.7):
        x = np.arange(0, length, 1e-3)
        depth = band_peak_to_peak(np.sin(2 * np.pi * x / 0.04) + np.sin(2 * np.pi * x / 0.5), 1e-3, 0.03, 0.06)
        assert depth == pytest.approx(2.0, rel=0.02)


def test_plan_on_a_sweep_directory_and_its_outputs(tmp_path):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    rows = []
    for mu, growth in ((0.3, GROWTH / 2), (0.6, GROWTH)):
        out = sweep / f"friction={mu!r}"
        _synthetic_run(out, growth=growth)
        rows.append({"out": str(out), "friction": mu, "track_model.pad_damping_lateral": 7e3 * mu, "ok": True})
    (sweep / "sweep.json").write_text(json.dumps({"runs": rows}))
    res = CliRunner().invoke(main, ["plan", str(sweep), "--limit", "iso3095+25", "--bands", "0.03:0.06", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    slow, fast = out["rows"]
    assert slow["friction"] == 0.3 and fast["friction"] == 0.6
    assert fast["track_model.pad_damping_lateral"] == 7e3 * 0.6      # a value swept with --set stays on its row
    assert slow["passages"] == pytest.approx(2 * fast["passages"], rel=0.02)   # half the growth rate
    assert (sweep / "plan.png").stat().st_size > 10_000 and (sweep / "plan.json").is_file()


@pytest.mark.parametrize("args, message", [
    (["--limit", "iso3095+x"], "--limit must be"),
    (["--limit", "depth:-1"], "must be finite and positive"),
    (["--limit", "level:10", "--bands", "0.5:0.1"], "--bands must be"),
    (["--limit", "level:10", "--fit-last", "1"], "--fit-last must be at least 2"),
])
def test_bad_plans(args, message, tmp_path):
    run = tmp_path / "run"
    _synthetic_run(run, iterations=3, growth=1e-6)
    res = CliRunner().invoke(main, ["plan", str(run), *args])
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1


def test_a_limit_not_reached_within_the_horizon_is_an_answer(tmp_path):
    """A limit no band reaches within 10 times the simulated passages is not bad input: exit 0, "reached": false,
    the horizon in passages and the band nearest to its limit, the figure drawn (it was exit 2 and an error)."""
    run = tmp_path / "run"
    _synthetic_run(run, iterations=3, growth=1e-6)
    res = CliRunner().invoke(main, ["plan", str(run), "--limit", "level:200", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["reached"] is False and out["passages"] is None and out["days"] is None
    assert out["horizon_passages"] == 10 * out["simulated_passages"] and out["method"].startswith("not reached")
    assert out["wavelength"] > 0 and out["history"]["target"] == 200.0
    assert json.loads((run / "plan.json").read_text()) == out and (run / "plan.png").stat().st_size > 10_000
    # a limit it does reach is still planned, and says so
    reached = json.loads(CliRunner().invoke(main, ["plan", str(run), "--limit", "level:-100", "--json"]).stdout)
    assert reached["reached"] is True and reached["passages"] == 0.0
