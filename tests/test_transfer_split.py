"""The split of H = dZ / R into the dynamics' and the contact's parts, on signals whose parts are known."""

import math

import numpy as np
import pandas as pd
import pytest

from corrsim.analysis.transfer_split import contact_lines, split, split_table


def _case(lag_of_force: float, wear_behind: float, dx: float = 1e-3, length: float = 9.4):
    """R of sines at 4, 6.3 and 10 cm; N follows R with a phase lag ``lag_of_force`` (rad) at every wavelength;
    the creepages are steady, so the frictional work per unit travel is proportional to N; the wear depth is that
    work put ``wear_behind`` (m) behind the contact point."""
    x = 195.3 + dx * np.arange(int(round(length / dx)) + 1)
    wavelengths = (0.04, 0.063, 0.1)
    rng = np.random.default_rng(3)
    phases = rng.uniform(0, 2 * np.pi, len(wavelengths))

    def roughness(at):
        return sum(1e-5 * np.sin(2 * np.pi * at / w + p) for w, p in zip(wavelengths, phases))

    def force(at):
        return 5e4 + 2e9 * sum(1e-5 * np.sin(2 * np.pi * at / w + p - lag_of_force)
                               for w, p in zip(wavelengths, phases))

    # samples every 1 mm of travel, the contact 0.4 mm ahead of the node grid, two patches on the rail
    s = x + 0.4e-3
    n = force(s)
    rows = []
    for patch, share in ((0, 0.7), (1, 0.3)):
        rows.append(pd.DataFrame({"t": s / 8.33, "wheelset": 1, "side": "left", "slot": patch, "contact_x": s,
                                  "normal_force": share * n, "xi": -1e-3, "eta": 2e-3, "fx": 0.3 * share * n,
                                  "fy": -0.2 * share * n, "semi_axis_a": 6e-3}))
    rows.append(rows[0].assign(side="right"))
    contacts = pd.concat(rows, ignore_index=True)
    depth = 1e-9 * force(x + wear_behind) / 5e4
    return x, roughness(x), depth, contacts


@pytest.mark.parametrize("lag, behind", [(0.0, 0.0), (math.radians(60.0), 0.0), (math.radians(-30.0), 4e-3)])
def test_split_recovers_the_force_lag_and_the_wear_shift(lag, behind):
    x, r, depth, contacts = _case(lag, behind)
    lines = contact_lines(contacts, 1, "left", x)
    assert lines["covered"][1:-1].all() and lines["semi_axis_a"] == pytest.approx(6e-3)
    np.testing.assert_allclose(lines["xi"], -1e-3)
    parts = split(r, depth, lines, 1e-3)
    rows = {round(100 * row["wavelength"], 1): row for row in split_table(parts, 0.03, 0.2)}
    for cm in (4.0, 6.3, 10.0):
        row = rows[cm]
        k = 2 * np.pi / (cm / 100)
        # the normal force lags R by ``lag``: each sample is placed at its own contact position, 0.4 mm off the
        # nodes, so the offset adds nothing
        assert row["normal_force"]["phase_deg"] == pytest.approx(np.degrees(-lag), abs=1.0)
        assert row["normal_force"]["magnitude"] == pytest.approx(2e9, rel=0.02)
        # the steady wear follows N; the contact adds the shift of the wear behind the contact point
        assert row["contact_shift_mm"] == pytest.approx(1e3 * behind, abs=0.1)
        assert row["contact"]["magnitude"] == pytest.approx(1.0, rel=0.02)
        h = row["h"]
        assert h["phase_deg"] == pytest.approx(np.degrees(-lag + k * behind), abs=1.0)
        assert row["steady"]["phase_deg"] + row["contact"]["phase_deg"] == pytest.approx(h["phase_deg"], abs=1e-6)


def test_contact_lines_refuse_a_wheelset_without_contacts():
    x, _, _, contacts = _case(0.0, 0.0)
    with pytest.raises(ValueError, match="no contacts of wheelset 2"):
        contact_lines(contacts, 2, "left", x)
