"""Initial rail roughness and spectra: ISO 3095 realisation, harmonic and measured signals, transfer function."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from cli import main
from corrsim.errors import ConfigError
from corrsim.analysis.roughness import (harmonic_irregularity, iso3095_bands, iso3095_realisation, lateral_irregularity,
                               read_irregularity, third_octave_levels, transfer_function)


@pytest.mark.parametrize("seed", [0, 7])
def test_iso3095_realisation_matches_the_limit_in_every_band(seed):
    centres, limit, extrapolated = iso3095_bands(0.02, 0.64)
    assert centres[0] == pytest.approx(0.631, rel=1e-3) and centres[-1] == pytest.approx(0.01995, rel=1e-3)
    assert list(extrapolated[:2]) == [True, True] and not extrapolated[2:].any()   # table ends at 40 cm
    irr = iso3095_realisation(10.0, 1e-3, seed=seed)
    for window in ("hann", "none"):
        c, levels = third_octave_levels(irr.z, irr.dx, 0.02, 0.64, window=window)
        np.testing.assert_allclose(c, centres)
        assert np.max(np.abs(levels - limit)) < 1.0          # requirement: +-1 dB
        assert np.max(np.abs(levels - limit)) < 1e-3         # what the construction gives
    # the reference table's own values where it has them (4 cm band: -3.2 dB, 10 cm: 4.9 dB)
    assert limit[np.argmin(abs(centres - 0.04))] == pytest.approx(-3.2, abs=0.05)
    assert limit[np.argmin(abs(centres - 0.10))] == pytest.approx(4.9, abs=0.05)
    other = iso3095_realisation(10.0, 1e-3, seed=seed + 1)
    assert not np.allclose(other.z, irr.z)                    # phases depend on the seed
    np.testing.assert_array_equal(iso3095_realisation(10.0, 1e-3, seed=seed).z, irr.z)


def test_single_sinusoid_level():
    irr = harmonic_irregularity([0.05], [10e-6], length=10.0, dx=1e-3)
    c, levels = third_octave_levels(irr.z, irr.dx, window="none")
    band = np.argmin(abs(c - 0.05))
    assert levels[band] == pytest.approx(20 * math.log10(10 / math.sqrt(2)), abs=1e-9)   # rms A / sqrt 2
    assert np.nanmax(np.delete(levels, band)) < levels[band] - 100


def test_measured_signal_is_resampled(tmp_path):
    x = np.linspace(0.0, 2.0, 801)                   # 2.5 mm spacing
    z = 1e-5 * np.sin(2 * np.pi * x / 0.2)
    path = tmp_path / "m.csv"
    path.write_text("x,z\n" + "\n".join(f"{a},{b}" for a, b in zip(x, z)))
    irr = read_irregularity(path, dx=1e-3)
    assert irr.dx == pytest.approx(1e-3) and irr.x[-1] == pytest.approx(2.0)
    np.testing.assert_allclose(irr.z, 1e-5 * np.sin(2 * np.pi * irr.x / 0.2), atol=1e-5 * 0.004)
    for text, message in (("x,z\n0,1\n0,2\n1,3\n2,4\n", "increase"), ("a,b\n1,2\n", "columns x,z"),
                          ("x,z\n0,1\n1,nan\n2,3\n3,3\n", "NaN")):
        path.write_text(text)
        with pytest.raises(ConfigError, match=message):
            read_irregularity(path)


def test_lateral_irregularity_is_smooth_and_seeded():
    x = np.arange(0, 10, 1e-3)
    y = lateral_irregularity(x, 2e-3, seed=3)
    assert np.max(np.abs(y)) == pytest.approx(2e-3)
    assert np.max(np.abs(np.diff(y, 2))) / 1e-6 < 2e-3 * (2 * np.pi / 3.0) ** 2 * 1.01   # curvature of 3 m waves
    np.testing.assert_array_equal(y, lateral_irregularity(x, 2e-3, seed=3))


def test_transfer_function_of_a_known_filter():
    irr = iso3095_realisation(10.0, 1e-3, seed=1)
    # output = -0.5 * input delayed by 3 mm: H = -0.5 exp(-2 pi i * 0.003 / lambda)
    shifted = -0.5 * np.roll(irr.z, 3)
    c, h = transfer_function(irr.z, shifted, irr.dx, fraction=12, window="none")
    ok = np.isfinite(h)
    assert ok.sum() > 40
    expected = -0.5 * np.exp(-2j * np.pi * 0.003 / c[ok])
    # |H| = 0.5 up to the spread of the delay's phase over the bins of a band (averaging lowers it slightly)
    assert np.all(np.abs(h[ok]) <= 0.5 + 1e-12) and np.all(np.abs(h[ok]) > 0.5 * (1 - 1e-3))
    assert np.max(np.abs(h[ok] - expected)) < 0.5 * 2 * np.pi * 0.003 / 0.02 * 0.1   # band-averaged phase


def test_cli_generate_and_spectrum(tmp_path):
    runner = CliRunner()
    out = tmp_path / "iso.csv"
    res = runner.invoke(main, ["roughness", "generate", "--iso3095", "--seed", "2", "--out",
                               str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_text().startswith("x,z\n")
    res = runner.invoke(main, ["roughness", "spectrum", str(out), "--json"])
    assert res.exit_code == 0, res.output
    rows = json.loads(res.output)
    centres, limit, _ = iso3095_bands()
    assert len(rows) == centres.size
    assert max(abs(r["level_db"] - lv) for r, lv in zip(rows, limit)) < 1.0
    for args, message in ((["generate", "--out", str(out)], "exactly one"),
                          (["generate", "--wavelengths", "0.05", "--out", str(out)], "needs --amplitudes"),
                          (["generate", "--wavelengths", "a", "--amplitudes", "1e-6", "--out", str(out)], "numbers"),
                          (["generate", "--iso3095", "--dx", "0.02", "--out", str(out)], "cannot resolve"),
                          (["spectrum", str(tmp_path / "none.csv")], "cannot read")):
        res = runner.invoke(main, ["roughness", *args])
        assert res.exit_code == 2, (args, res.output)
        assert message in res.output
