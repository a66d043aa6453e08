"""corrsim network: a line's curves as studies. The rows' cells reach their studies, a bad curves file is one
error line, one bad or failing curve stops nothing, and running again recomputes nothing that is finished."""

import csv
import hashlib
import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from corrsim.errors import ConfigError
from corrsim.study.config import load_config
from corrsim.studies.network import SCREENING_PASSES, Curve, curve_config, read_curves

from studies import SMALL  # noqa: E402

HEADER = "name,radius,direction,cant,transition_length,speed,friction"


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, message", [
    ("", "empty"),
    ("name,radius,direction,cant,transition_length,speed\nA,120,left,0.09,50,30\n", "lacks the column(s) friction"),
    (HEADER + ",colour\nA,120,left,0.09,50,30,0.6,red\n", "unknown column(s) colour"),
    (HEADER + "\nA,120,left,0.09,50,30,0.6\nA,150,left,0.09,50,30,0.6\n", "named twice (also on line 2)"),
    (HEADER + "\n../up,120,left,0.09,50,30,0.6\n", "the curve's name"),
    (HEADER + "\nA,120,left,0.09,50,30\n", "6 cells, the header has 7"),
    (HEADER + "\n", "no curves"),
])
def test_a_bad_curves_file_is_one_error_line(tmp_path, text, message):
    from cli import main

    curves = _write(tmp_path / "curves.csv", text)
    res = CliRunner().invoke(main, ["network", str(curves), "--out", str(tmp_path / "net")])
    assert res.exit_code == 2, res.output
    assert res.output.startswith("error: ") and message in res.output and res.output.count("\n") == 1, res.output
    assert not (tmp_path / "net" / "network.csv").exists()


def test_each_cell_reaches_its_curves_study(tmp_path):
    """A cell overrides the base config's value, an empty one keeps it; the section keeps the base's distance into
    the circle (a longer transition moves it), a given run-in start keeps its distance before the section; the
    screening is SCREENING_PASSES passages with velocity Verlet at its stable step; an overlay TOML is read
    relative to the CSV; the rail column sets both rails."""
    base = load_config(None, {"section": {"run_in_start": 182.0, "start": 190.0}})
    _write(tmp_path / "wet.toml", "[study]\nfriction = 0.25\n[wear]\ncoefficient = 2e-4\n")
    row = Curve("A", {"radius": "300", "direction": "right", "cant": "", "transition_length": "80", "speed": "45",
                      "friction": "", "rail": "60E1", "inclination": "0.05", "config": "wet.toml"}, 2)
    data, config, per_day = curve_config(base, row, tmp_path, None)
    assert (config.track.radius, config.track.direction, config.track.cant) == (300.0, "right", base.track.cant)
    assert config.track.transition_length == 80.0 and config.track.inclination == 0.05
    assert config.study.speed == 45.0
    assert config.study.friction == 0.25 and config.wear.coefficient == 2e-4      # the overlay's
    assert config.profiles.rail_left == config.profiles.rail_right == "60E1"
    from models.track_model import RAIL_SECTION_FIELDS, section_parameters

    sixty = section_parameters("60E1")
    assert all(getattr(config.track_model, name) == sixty[name] for name in RAIL_SECTION_FIELDS)   # its section
    assert config.section.start == pytest.approx(100.0 + 80.0 + 40.0)
    assert config.section.run_in_start == pytest.approx(182.0 + 30.0)
    assert config.study.passes == SCREENING_PASSES and config.dynamics.integrator == "verlet"
    assert config.dynamics.step_at(45.0) == pytest.approx(6e-5)
    assert config.contact.workers == 1 and per_day is None
    assert load_config(None, data) == config                  # the job's plain data is the study
    _, full, _ = curve_config(base, Curve("B", {"friction": "0.4"}, 3), tmp_path, 40000)
    assert (full.study.passes, full.dynamics.integrator, full.study.friction) == (40000, "rk44", 0.4)
    assert full.track.radius == base.track.radius


@pytest.mark.parametrize("cells, message", [
    ({"radius": "5"}, "radius"),
    ({"radius": "wide"}, "radius must be a number"),
    ({"rail": "61E9"}, "61E9"),
    ({"friction": "0"}, "friction"),
    ({"passages_per_day": "-3"}, "passages_per_day must be positive"),
])
def test_a_bad_row_is_its_own_error(tmp_path, cells, message):
    with pytest.raises(ConfigError, match=message):
        curve_config(load_config(), Curve("X", cells, 2), tmp_path, None)


def _digests(folder: Path) -> dict:
    return {str(p.relative_to(folder)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file() and True}


def test_one_bad_curve_stops_nothing_and_a_second_run_recomputes_nothing(tmp_path):
    """Four curves of the short test study, one with a radius of 5 m: three run to the end, the fourth is its
    error line, the table has four rows and the exit code is 1. The same command again recomputes nothing (every
    file of the complete curves is unchanged, to the byte and the modification time). A row whose values changed
    is refused with the way out in its line; with --rerun-changed it runs again and the old run is set aside."""
    from cli import main

    base = _write(tmp_path / "small.toml", SMALL)
    rows = ["A,120,left,0.09,50,30,0.6", "B,150,left,0.09,50,30,0.5", "C,5,left,0.09,50,30,0.6",
            "D,200,right,0.09,50,30,0.6"]
    curves = _write(tmp_path / "line.csv", HEADER + "\n" + "\n".join(rows) + "\n")
    out = tmp_path / "net"
    args = ["network", str(curves), "--out", str(out), "--config", str(base), "--passes", "2000", "--workers", "2"]
    res = CliRunner().invoke(main, args + ["--json"])
    assert res.exit_code == 1, res.output
    result = json.loads(res.stdout)
    with open(out / "network.csv") as fh:
        table = list(csv.DictReader(fh))
    assert [r["name"] for r in table] == ["A", "B", "C", "D"]
    status = {r["name"]: r["status"] for r in table}
    assert status == {"A": "complete", "B": "complete", "C": "bad input", "D": "complete"}
    bad = next(r for r in table if r["name"] == "C")
    assert "track.radius" in bad["error"] and "5" in bad["error"]
    assert not (out / "curves" / "C").exists()
    for r in result["curves"]:
        if r["status"] == "complete":
            summary = json.loads((out / "curves" / r["name"] / "summary.json").read_text())
            assert summary["complete"] and r["iterations"] == 1
            assert r["growth_db_per_1000"] is not None and r["leading_wear_volume"] > 0
            assert r["integrator"] == "rk44" and r["passes"] == 2000
    assert sorted(result["ranking"]) == ["A", "B", "D"]
    assert (out / "network.png").stat().st_size > 10000
    before = {name: _digests(out / "curves" / name) for name in "ABD"}

    again = CliRunner().invoke(main, args + ["--json"])
    assert again.exit_code == 1, again.output
    assert {name: _digests(out / "curves" / name) for name in "ABD"} == before
    assert json.loads(again.stdout)["curves"] == result["curves"]

    rows[0] = "A,120,left,0.09,50,30,0.4"
    _write(curves, HEADER + "\n" + "\n".join(rows[:2]) + "\n")
    changed = CliRunner().invoke(main, args + ["--json"])
    assert changed.exit_code == 1
    row = json.loads(changed.stdout)["curves"][0]
    assert row["status"] == "bad input" and "study.friction" in row["error"] and "--rerun-changed" in row["error"]
    assert _digests(out / "curves" / "A") == before["A"]
    rerun = CliRunner().invoke(main, args + ["--json", "--rerun-changed"])
    assert rerun.exit_code == 0, rerun.output
    assert [r["status"] for r in json.loads(rerun.stdout)["curves"]] == ["complete", "complete"]
    assert load_config(out / "curves" / "A" / "config.toml").study.friction == 0.4
    assert _digests(out / "replaced" / "A-1") == before["A"]


def test_the_example_line_is_a_valid_network():
    """examples/network_line.csv: every curve builds its study (R 120-1000 m, the speeds and cants of a metro
    line, every section in its circle)."""
    from corrsim.study.track import constant_curvature
    from corrsim.study.study import build_study

    path = Path(__file__).resolve().parents[1] / "examples" / "network_line.csv"
    curves = read_curves(path)
    assert 6 <= len(curves) <= 10
    radii = []
    for curve in curves:
        _, config, per_day = curve_config(load_config(), curve, path.parent, None)
        study = build_study(config)
        sec = config.section
        assert constant_curvature(study.layout, sec.start - 10.0, sec.start + sec.length + 10.0)
        radii.append(config.track.radius)
        assert per_day > 0
    assert min(radii) == 120.0 and max(radii) == 1000.0


def test_a_dask_cluster_gives_the_numbers_of_the_process_pool(tmp_path):
    """--scheduler local (one Dask task per curve) and --workers 2 (a process pool) give the same run
    directories, array for array, and the same table."""
    import numpy as np

    from cli import main

    base = _write(tmp_path / "small.toml", SMALL)
    curves = _write(tmp_path / "two.csv", HEADER + "\nA,120,left,0.09,50,30,0.6\nB,200,right,0.08,50,30,0.5\n")
    results = {}
    for how in (["--workers", "2"], ["--workers", "2", "--scheduler", "local"]):
        out = tmp_path / how[-1]
        res = CliRunner().invoke(main, ["network", str(curves), "--out", str(out), "--config", str(base),
                                        "--passes", "2000", "--json", *how])
        assert res.exit_code == 0, res.output
        results[how[-1]] = (out, json.loads(res.stdout))
    (pool, a), (dask, b) = results["2"], results["local"]
    keys = ("status", "growth_db_per_1000", "fastest_band_wavelength", "dominant_wavelength", "leading_wear_volume",
            "trailing_wear_volume")
    assert [[r[k] for k in keys] for r in a["curves"]] == [[r[k] for k in keys] for r in b["curves"]]
    arrays = sorted(p.relative_to(pool) for p in pool.rglob("*.npz"))
    assert len(arrays) >= 6
    for name in arrays:
        with np.load(pool / name) as x, np.load(dask / name) as y:
            assert x.files == y.files and all(np.array_equal(x[k], y[k]) for k in x.files), name
