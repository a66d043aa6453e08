"""Calibration of the moving track to model-property targets, and the linearised system with only the
track's matrices varied."""

import math
from dataclasses import replace

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")

from corrsim.errors import ConfigError  # noqa: E402
from corrsim.studies.track_calibration import (THESIS_TARGETS, EnergyRequirement, Evaluator, Target, fit,  # noqa: E402
                                       read_targets)
from models.linearise import TrackVariation, linearise_by_flow, modal_energy  # noqa: E402
from models.track_exudyn import add_moving_track  # noqa: E402
from models.track_model import COORDINATES, ENERGY_GROUPS, SETS, TrackParameters, track_matrices  # noqa: E402

GROUPS = [f"track1 {next(k for k, gs in SETS.items() if g in gs).replace('_', ' ')}"
          for i in range(len(COORDINATES)) for g, ix in ENERGY_GROUPS.items() if i in ix]


@pytest.fixture(scope="module")
def track_alone():
    """The moving track alone, linearised by the integrator's flow map, and its variation."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    params = TrackParameters()
    add_moving_track(mbs, params)
    mbs.Assemble()
    modes = linearise_by_flow(mbs, 0.0, 5e-5)
    return TrackVariation(modes, [np.arange(len(COORDINATES))], params), params


def exact(params):
    M, C, K = track_matrices(params)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    return np.sort_complex(np.linalg.eigvals(A))


def test_varying_the_track_matrices_gives_the_new_tracks_modes(track_alone):
    """A' of another track's matrices has that track's eigenvalues (here the system is the track alone, so its
    contact part is zero and the variation must be exact up to the flow map's RK44 error), and the same track
    gives back the linearisation."""
    variation, params = track_alone
    np.testing.assert_allclose(np.sort_complex(variation.modes(params).eigenvalues), exact(params), rtol=1e-4)
    other = replace(params, pad_stiffness_lateral=1.6e8, rail_ground_stiffness_roll=6e5, rail_mass=45.0)
    np.testing.assert_allclose(np.sort_complex(variation.modes(other).eigenvalues), exact(other), rtol=1e-4)
    assert not np.allclose(exact(other), exact(params), rtol=0.01)


def _rows(variation):
    def rows(params):
        modes = variation.modes(params)
        energy = modal_energy(modes, modes.mass, GROUPS, 0.0)
        return [{"frequency": float(modes.frequency[r]), "damping_ratio": float(modes.damping_ratio[r]),
                 "energy": energy[r]} for r in range(modes.eigenvalues.size) if modes.eigenvalues[r].imag > 1e-9]
    return rows


def test_the_calibration_recovers_parameters_from_targets_the_model_made(track_alone):
    """Targets made by the model itself at known parameters: the sleeper's lateral mode and the rails' roll
    mode (each by its energy), and the lateral receptance's peak with its damping bound, fitted from a start
    40 % off in the lateral ballast and the roll restraint: the known values come back, every target holds (not
    all did at the start), and the fit's Jacobian has the rank of the two parameters."""
    variation, params = track_alone
    truth = replace(params, ballast_stiffness_lateral=3e7, rail_ground_stiffness_roll=5e5)
    rows = _rows(variation)(truth)
    # the sleeper's lateral mode on the ballast (all lateral; the rails' lateral modes on their pads roll too,
    # and in phase and in antiphase both qualify as "lateral": not a target that tells them apart) and the
    # rails' roll
    sleeper = max(rows, key=lambda m: m["energy"].get("track1 lateral", 0.0))
    roll = max(rows, key=lambda m: m["energy"].get("track1 rail roll", 0.0))
    from models.track_model import receptance_peaks

    peak = receptance_peaks(truth, "lateral")[0]
    targets = [Target("sleeper lateral", "coupled_mode", sleeper["frequency"], tolerance=0.01, wheelsets="rigid",
                      energy=(EnergyRequirement(("track1 lateral",), 0.95),)),
               Target("rails roll", "coupled_mode", roll["frequency"], tolerance=0.01, wheelsets="rigid",
                      energy=(EnergyRequirement(("track1 rail roll",), 0.6),)),
               Target("lateral peak", "receptance_peak", peak["frequency"], tolerance=0.01,
                      damping_ratio_max=1.5 * peak["damping_ratio"])]
    evaluator = Evaluator(targets, {"rigid": _rows(variation)})
    names = ("ballast_stiffness_lateral", "rail_ground_stiffness_roll")
    start = replace(params, ballast_stiffness_lateral=0.6 * truth.ballast_stiffness_lateral,
                    rail_ground_stiffness_roll=1.4 * truth.rail_ground_stiffness_roll)
    result = fit(evaluator, start, names)
    for n in names:
        assert getattr(result["parameters"], n) == pytest.approx(getattr(truth, n), rel=0.01), n
    assert all(r["holds"] for r in result["after"]) and not all(r["holds"] for r in result["before"])
    assert result["sensitivity"]["rank"] == 2


def test_the_thesis_targets_file_reads_and_bad_files_are_refused(tmp_path):
    spec = read_targets(THESIS_TARGETS)
    assert {t.kind for t in spec.targets} == {"receptance_peak", "coupled_mode"}
    assert {t.frequency for t in spec.targets} == {50.0, 55.0, 125.0, 185.0}
    assert all(t.source.startswith("thesis") for t in spec.targets)
    bad = tmp_path / "bad.toml"
    for text, message in (('[[target]]\nkind = "mode"\nfrequency = 50\n', "kind must be one of"),
                          ('[[target]]\nkind = "coupled_mode"\nfrequency = -5\n', "must be positive"),
                          ('[[target]]\nkind = "coupled_mode"\nfrequency = 5\nwheelsets = "soft"\n', "rigid or"),
                          ('[calibration]\nparameters = ["pad"]\n[[target]]\nkind = "coupled_mode"\n'
                           'frequency = 5\n', "must list track parameters"),
                          ('[[target]]\nkind = "coupled_mode"\nfrequency = 5\ncolour = 1\n', "unknown keys"),
                          ('x = 1\n', "at least one [[target]]")):
        bad.write_text(text)
        with pytest.raises(ConfigError, match=message.replace("[", r"\[")):
            read_targets(bad)


def test_track_calibrate_targets_from_the_shell(tmp_path):
    """``corrsim track calibrate --targets`` with a track-alone target: the fitted parameters reach the
    target, are written as a [track_model] file a study reads, and a wrong call is one error line."""
    import json

    from click.testing import CliRunner

    from cli import main
    from corrsim.study.config import load_config

    targets = tmp_path / "targets.toml"
    targets.write_text('[calibration]\nparameters = ["pad_stiffness_lateral"]\n'
                       '[[target]]\nname = "peak"\nkind = "receptance_peak"\ndirection = "lateral"\n'
                       'frequency = 200.0\ntolerance = 0.01\n')
    out = tmp_path / "fit.toml"
    res = CliRunner().invoke(main, ["track", "calibrate", "--targets", str(targets), "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    report = json.loads(res.output)
    assert report["holds"] == [True] and abs(report["after"][0]["frequency"] - 200.0) < 2.0
    assert report["fitted"]["pad_stiffness_lateral"]["fitted"] != report["fitted"]["pad_stiffness_lateral"]["start"]
    cfg = tmp_path / "study.toml"
    cfg.write_text(f'[track_model]\nfile = "{out}"\n')
    assert load_config(cfg).track_model.pad_stiffness_lateral == pytest.approx(
        report["parameters"]["pad_stiffness_lateral"])
    for args in ([], ["measured.csv", "--targets", str(targets)]):
        res = CliRunner().invoke(main, ["track", "calibrate", *args])
        assert res.exit_code == 2 and res.output.startswith("error:") and "one of them" in res.output
    targets.write_text("[[target]]\nkind = 3\n")
    res = CliRunner().invoke(main, ["track", "calibrate", "--targets", str(targets)])
    assert res.exit_code == 2 and res.output.startswith("error:") and res.output.count("\n") == 1
