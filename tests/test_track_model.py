"""Moving track model: receptance physics and calibration against a receptance of known parameters."""

import math
from dataclasses import replace

import numpy as np
import pytest

from contact import InputError
from models.track_model import (CALIBRATED, TrackParameters, calibrate, damped_modes, natural_frequencies,
                                read_receptance_csv, receptance)


def test_static_receptance_is_the_static_compliance():
    p = TrackParameters()
    h0 = receptance(p, [1e-3], "vertical")[0]
    assert abs(h0.imag) / abs(h0) < 1e-4
    # rail pad in series with (ground spring + rest): at very low frequency the compliance of the springs
    from models.track_model import vertical_matrices
    _, _, K = vertical_matrices(p)
    assert h0.real == pytest.approx(np.linalg.inv(K)[0, 0], rel=1e-6)


def test_receptance_resonances_and_energy():
    p = TrackParameters()
    f = np.linspace(10, 600, 2000)
    for direction in ("vertical", "lateral"):
        h = receptance(p, f, direction)
        # a passive system dissipates: the phase of a direct receptance lies in (-180, 0] degrees
        assert np.all(h.imag <= 1e-18)
        nat = natural_frequencies(p, direction)
        assert np.all(nat > 10)


def test_calibration_recovers_known_parameters():
    true = TrackParameters()
    f = np.geomspace(50, 600, 60)
    vert, lat = receptance(true, f, "vertical"), receptance(true, f, "lateral")
    start = replace(true, **{n: getattr(true, n) * (1.4 if k % 2 else 0.7) for k, n in enumerate(CALIBRATED)})
    fitted, res = calibrate(f, vert, lat, start)
    for n in CALIBRATED:
        assert getattr(fitted, n) == pytest.approx(getattr(true, n), rel=1e-3), n


def test_read_receptance_csv(tmp_path):
    p = TrackParameters()
    f = np.array([50.0, 100.0, 200.0])
    h = receptance(p, f)
    path = tmp_path / "rec.csv"
    path.write_text("frequency,vertical_magnitude,vertical_phase\n" +
                    "\n".join(f"{a},{abs(b)},{math.degrees(np.angle(b))}" for a, b in zip(f, h)))
    ff, v, l = read_receptance_csv(path)
    np.testing.assert_allclose(v, h, rtol=1e-9)
    assert l is None
    path.write_text("frequency,vertical_magnitude\n50,1e-9\n")
    with pytest.raises(InputError, match="both"):
        read_receptance_csv(path)


def test_bad_parameters():
    with pytest.raises(InputError):
        TrackParameters(rail_mass=-1.0)
    with pytest.raises(InputError):
        receptance(TrackParameters(), [0.0])


def test_reference_track_has_the_poorly_damped_lateral_peak_near_185_hz():
    """The defaults reproduce the reference curve's lateral receptance feature (thesis fig. 3.3b, 4.3.2): the
    rails' lateral mode on their pads near 185 Hz, lightly damped, and the receptance peaking there."""
    p = TrackParameters()
    f, zeta = damped_modes(p, "lateral")
    k = int(np.argmin(np.abs(f - 185.0)))
    assert f[k] == pytest.approx(185.0, abs=3.0) and zeta[k] < 0.1
    freq = np.linspace(100, 300, 2001)
    h = np.abs(receptance(p, freq, "lateral"))
    assert freq[np.argmax(h)] == pytest.approx(185.0, abs=5.0)
    assert h.max() > 3 * h[freq <= 120].max()          # a resonance peak, not a falling receptance
