"""Mixed traffic: [[traffic]] classes, each with its own run-in, continuation and re-evaluation on the same rail;
the rail update is the share-weighted sum of their wear."""

import json

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("exudyn")

from cli import main  # noqa: E402
from corrsim.study.rail_state import LEFT, RailState  # noqa: E402
from corrsim.analysis.roughness import third_octave_levels  # noqa: E402
from corrsim.analysis.spectra import kept, rail_line  # noqa: E402

from studies import SMALL  # noqa: E402
TWO = '\n[[traffic]]\nname = "{a}"\nshare = 0.5\nspeed = {sa}\n[[traffic]]\nname = "{b}"\nshare = 0.5\nspeed = {sb}\n'


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("traffic")
    configs = {"v30": SMALL, "v20": SMALL.replace("flexible = false", "flexible = false\nspeed = 20.0"),
               "same": SMALL + TWO.format(a="x", sa=30.0, b="y", sb=30.0),
               "mix": SMALL + TWO.format(a="fast", sa=30.0, b="slow", sb=20.0),
               # the same two classes in parallel, one per worker of the process pool
               "pool": SMALL.replace("workers = 1", "workers = 2") + TWO.format(a="x", sa=30.0, b="y", sb=30.0)}
    configs["dask"] = configs["pool"]         # the same on a local Dask cluster of two worker processes
    out = {}
    for name, text in configs.items():
        (root / f"{name}.toml").write_text(text)
        res = CliRunner().invoke(main, ["iterate", "--config", str(root / f"{name}.toml"), "--passes", "2000",
                                        "--out", str(root / name)] + (["--scheduler", "local"] if name == "dask"
                                                                      else []))
        assert res.exit_code == 0, res.output
        out[name] = root / name
    return out


def _rail(run, k=1):
    return RailState.load(run / "iterations" / f"{k:04d}" / "rail.npz")


def test_two_identical_classes_give_the_rail_of_one(runs):
    one, two, pooled = _rail(runs["v30"]), _rail(runs["same"]), _rail(runs["pool"])
    assert np.max(np.abs(one.wear)) > 0
    np.testing.assert_allclose(two.wear, one.wear, rtol=0, atol=1e-12 * np.max(np.abs(one.wear)))
    np.testing.assert_array_equal(pooled.wear, two.wear)         # the classes in parallel: the same rail
    np.testing.assert_array_equal(_rail(runs["dask"]).wear, two.wear)   # and on Dask
    summary = json.loads((runs["same"] / "summary.json").read_text())
    assert set(summary["classes"]) == {"x", "y"}
    assert (runs["same"] / "traffic" / "x" / "run_in" / "state.npz").is_file()


def test_two_speeds_give_the_rail_of_their_mean_wear(runs):
    """The mix's wear is the mean of the two single-speed runs' wear. A band's roughness energy is a quadratic
    form of the rail line (mean removal, window and DFT are linear), so the parallelogram law holds per
    1/3-octave band exactly: E_mix = (E_30 + E_20) / 2 - E(line_30 - line_20) / 4. So the mix's level never
    exceeds the louder run's, but it can fall below the quieter run's where the two speeds wear a band out of
    phase. An earlier version of this test asked for 'between the two'. That held by a margin, until the
    track's lateral lever changed the dynamics and one band came out 0.002 dB below."""
    band = json.loads((runs["v30"] / "iterations" / "0001" / "spectra.json").read_text())["band_u"]
    fast, slow, mix = (_rail(runs[k]) for k in ("v30", "v20", "mix"))
    line = {k: rail_line(r, LEFT, band)[kept(r)] for k, r in (("v30", fast), ("v20", slow), ("mix", mix))}

    def energy(z):
        return 10.0 ** (third_octave_levels(z, fast.dx, 0.02, 0.64)[1] / 10.0)

    e = {k: energy(z) for k, z in line.items()}
    difference = energy(line["v30"] - line["v20"])
    ok = np.isfinite(e["v30"])
    assert ok.sum() >= 5 and np.all(difference[ok] > 0)     # the two speeds wear differently in every band
    expected = 0.5 * (e["v30"] + e["v20"]) - 0.25 * difference
    np.testing.assert_allclose(e["mix"][ok], expected[ok], rtol=1e-6)
    assert np.all(e["mix"][ok] <= np.maximum(e["v30"], e["v20"])[ok] * (1 + 1e-9))
    np.testing.assert_allclose(mix.wear[LEFT], 0.5 * (fast.wear[LEFT] + slow.wear[LEFT]), rtol=0,
                               atol=1e-12 * np.abs(fast.wear[LEFT]).max())


@pytest.mark.parametrize("traffic, message", [
    ('[[traffic]]\nshare = 0.6\n[[traffic]]\nshare = 0.6\n', "shares sum to 1.2"),
    ('[[traffic]]\nshare = -0.5\n[[traffic]]\nshare = 1.5\n', "share must be positive"),
    ('[[traffic]]\nshare = 1.0\nmodel = "no_such_model"\n', "traffic class 'class1'"),
    ('[[traffic]]\nshare = 1.0\nwheel = "missing.csv"\n', "traffic class 'class1'"),
    ('[[traffic]]\nshare = 1.0\nsped = 20.0\n', "unknown key traffic[1].sped"),
    ('[[traffic]]\nname = "a"\nshare = 0.5\n[[traffic]]\nname = "a"\nshare = 0.5\n', "names must differ"),
    ('traffic = 3\n', "traffic must be one or more"),
])
def test_bad_traffic(traffic, message, tmp_path):
    path = tmp_path / "mix.toml"
    path.write_text(traffic + SMALL)
    res = CliRunner().invoke(main, ["iterate", "--dry-run", "--config", str(path)])
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1


def test_report_of_a_traffic_mix_shows_each_class(runs):
    res = CliRunner().invoke(main, ["report", str(runs["mix"])])
    assert res.exit_code == 0, res.output
    summary = json.loads((runs["mix"] / "report" / "summary.json").read_text())
    assert {"fast:1", "slow:1"} <= set(summary["transfer_function_peaks_by_class"])
    assert set(summary["classes"]) == {"fast", "slow"}
    spread = summary["class_spread"]
    assert 0 < spread["wear_volume_per_passage_min"] <= spread["wear_volume_per_passage_mean"] \
        <= spread["wear_volume_per_passage_max"]
    assert (runs["mix"] / "report" / "transfer_function_classes.png").stat().st_size > 10_000
    # the growth spread: the mix's growth at its dominant band lies within the classes' range
    dom = spread["growth"]["dominant_band"]
    assert dom["min_db_per_iteration"] - 1e-3 <= dom["mix_db_per_iteration"] <= dom["max_db_per_iteration"] + 1e-3
    assert dom["min_db_per_iteration"] <= dom["mean_db_per_iteration"] <= dom["max_db_per_iteration"]
    assert dom["max_db_per_iteration"] > dom["min_db_per_iteration"]          # the two speeds differ
    assert (runs["mix"] / "report" / "growth_classes.png").stat().st_size > 10_000


def test_identical_classes_each_grow_as_the_mix(runs):
    """Two identical classes: each alone grows every band exactly as the mix does, and the spread is nil."""
    summary = json.loads((runs["same"] / "summary.json").read_text())
    growth = summary["class_spread"]["growth"]
    mix = np.array([np.nan if g is None else g for g in growth["mix_db_per_iteration"]])
    for values in growth["classes_db_per_iteration"].values():
        np.testing.assert_allclose([np.nan if g is None else g for g in values], mix, rtol=0, atol=1e-9)
    assert growth["dominant_band"]["std_db_per_iteration"] < 1e-9


def test_distributions_become_weighted_classes(tmp_path):
    """Gauss-Hermite with 3 points: mean -/+ sqrt(3) std with weights 1/6, 2/3, 1/6; Gauss-Legendre with 2
    points: the midpoint -/+ half the range / sqrt(3), weights 1/2; a table as given; seeded sampling repeats."""
    from corrsim.study.config import load_config

    path = tmp_path / "dist.toml"
    path.write_text(SMALL + '[[traffic]]\nname = "v"\nshare = 0.6\n[traffic.distribution]\nparameter = "speed"\n'
                    'mean = 30.0\nstd = 2.0\npoints = 3\n[[traffic]]\nname = "m"\nshare = 0.4\n'
                    '[traffic.distribution]\nparameter = "vehicle.car_mass"\nkind = "uniform"\nlow = 20000.0\n'
                    'high = 30000.0\npoints = 2\n')
    c = load_config(path)
    speeds = [(t.name, t.share, t.speed) for t in c.traffic[:3]]
    assert [s[0] for s in speeds] == ["v-1", "v-2", "v-3"]
    assert [s[1] for s in speeds] == pytest.approx([0.1, 0.4, 0.1])
    assert [s[2] for s in speeds] == pytest.approx([30 - 2 * 3 ** 0.5, 30.0, 30 + 2 * 3 ** 0.5])
    masses = [dict(t.vehicle)["car_mass"] for t in c.traffic[3:]]
    assert masses == pytest.approx([25000 - 5000 / 3 ** 0.5, 25000 + 5000 / 3 ** 0.5])
    assert [t.share for t in c.traffic[3:]] == pytest.approx([0.2, 0.2])
    assert load_config(None, c.to_dict()).traffic == c.traffic            # the saved config holds the classes
    res = CliRunner().invoke(main, ["iterate", "--dry-run", "--config", str(path)])
    assert res.exit_code == 0, res.output
    sampled = SMALL + ('[[traffic]]\nshare = 1.0\n[traffic.distribution]\nparameter = "friction"\nmethod = "sampling"\n'
                       'mean = 0.4\nstd = 0.05\npoints = 4\nseed = 7\n')
    path.write_text(sampled)
    first = [t.friction for t in load_config(path).traffic]
    assert first == [t.friction for t in load_config(path).traffic] and len(set(first)) == 4


@pytest.mark.parametrize("distribution, message", [
    ('parameter = "speed"\nmean = 30.0\nstd = 0.0\n', "std must be positive"),
    ('parameter = "speed"\nkind = "uniform"\nlow = 30.0\nhigh = 20.0\n', "high must exceed low"),
    ('parameter = "wheel"\nmean = 1.0\nstd = 1.0\n', "parameter must be speed, friction or vehicle"),
    ('parameter = "speed"\nkind = "table"\nvalues = [20.0, 30.0]\nweights = [1.0]\n', "one weight per value"),
    ('parameter = "speed"\nkind = "lognormal"\n', "kind must be normal, uniform or table"),
    ('parameter = "speed"\nmean = 30.0\nstd = 2.0\npoints = 50\n', "points must lie between 1 and 20"),
])
def test_bad_distributions(distribution, message, tmp_path):
    path = tmp_path / "dist.toml"
    path.write_text(SMALL + "[[traffic]]\nshare = 1.0\n[traffic.distribution]\n" + distribution)
    res = CliRunner().invoke(main, ["iterate", "--dry-run", "--config", str(path)])
    assert res.exit_code == 2 and res.output.startswith("error: ") and message in res.output, res.output
