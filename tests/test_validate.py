"""The validation study's analysis: TF peaks and their modes, band phase and translation, per-wheel histories,
curving verdicts, Kalker against Hertz on a tread contact, and its command-line errors."""

import math

import numpy as np
import pandas as pd
import pytest

from corrsim.studies.validate.cases import case_config, CASES, reference_config
from corrsim.studies.validate.measures import band_phase, in_band, per_wheel, steady_values, tf_peaks, tie_mode
from corrsim.studies.validate.statements import curving_statements, long_term_statements
from corrsim.analysis.spectra import fastest_growth

SPEED = 30 / 3.6


def _bands():
    """1/12-octave band centres from 2 to 31.5 cm."""
    return 0.02 * 2.0 ** (np.arange(0, 48) / 12.0)


def test_tf_peaks_finds_distinct_peaks_largest_first_and_ties_them_to_modes():
    wl = _bands()
    mag = 1e-6 + 5e-5 / (1 + ((wl - 0.045) / 0.002) ** 2) + 2e-5 / (1 + ((wl - 0.07) / 0.004) ** 2)
    mine = {"track1 lateral": 0.5, "wheelset1 first antisymmetric bending (vertical)": 0.3, "bogie1 yaw": 0.2}
    modes = [{"frequency": SPEED / 0.0455, "energy": mine},               # 1 % from the 4.5 cm peak
             {"frequency": SPEED / 0.07 * 1.08, "energy": mine},          # 8 % from the 7 cm one: too far
             {"frequency": SPEED / 0.07, "energy": {"track2 lateral": 0.9, "wheelset1 y": 0.1}}]   # not its own
    peaks = tf_peaks(wl, mag, SPEED, modes)
    assert len(peaks) == 2
    first, second = peaks
    assert first["magnitude"] > second["magnitude"]
    assert abs(first["wavelength"] / 0.045 - 1) < 2 ** (1 / 24) - 1
    assert abs(second["wavelength"] / 0.07 - 1) < 2 ** (1 / 24) - 1
    assert first["frequency"] == pytest.approx(SPEED / first["wavelength"])
    assert first["coupled_mode"] == pytest.approx(SPEED / 0.0455)
    assert second["coupled_mode"] is None


def test_tf_peak_growth_follows_the_phase_of_the_wear():
    """The growth a peak reports is what the rail update R - N dZ does to that band: wear on the crests
    (phase 0) wears a band down, wear in the troughs (phase 180 deg) grows it, a quarter wavelength
    behind (-90 deg) barely changes it."""
    from corrsim.analysis.roughness import band_centres, transfer_function

    dx, length, passes = 1e-3, 10.0, 2000
    x = np.arange(0.0, length, dx)
    centres = band_centres(0.02, 0.2, 12)
    # whole wavelengths on the section (no leakage); the wear's depth per passage is a fraction c of the
    # roughness, largest at the 4 cm band, shifted by a phase
    picked = [length / round(length / c) for c in centres[::4]]
    main = min(picked, key=lambda w: abs(w - 0.04))
    for phase_deg in (0.0, 180.0, -90.0):
        rough = np.zeros_like(x)
        wear = np.zeros_like(x)
        for j, wl in enumerate(picked):
            c = 1e-4 if wl == main else 1e-5
            theta = 2 * math.pi * x / wl + 0.7 * j
            rough += 1e-6 * np.cos(theta)
            wear += c * 1e-6 * np.cos(theta + math.radians(phase_deg))
        wl12, h = transfer_function(rough, wear, dx, 0.02, 0.2, 12)
        ok = np.isfinite(h)
        peaks = tf_peaks(wl12[ok], np.abs(h[ok]), SPEED, phase=np.angle(h[ok]), passes=passes)
        first = peaks[0]
        assert abs(first["wavelength"] / main - 1) < 2 ** (1 / 24) - 1
        assert abs(np.exp(1j * first["phase"]) - np.exp(1j * math.radians(phase_deg))) < 0.02   # 1 degree
        # the band after one iteration, from the rail update itself
        after = rough - passes * wear
        k = 2 * math.pi / main
        amp = lambda z: abs(np.sum(z * np.exp(-1j * k * x))) * 2 / x.size
        measured = 20 * math.log10(amp(after) / amp(rough))
        assert first["growth_db"] == pytest.approx(measured, abs=0.05)
        expected = {0.0: 20 * math.log10(0.8), 180.0: 20 * math.log10(1.2), -90.0: 10 * math.log10(1.04)}
        assert measured == pytest.approx(expected[phase_deg], abs=0.02)
    assert tf_peaks(wl12[ok], np.abs(h[ok]), SPEED)[0].keys() == {"wavelength", "frequency", "magnitude",
                                                                  "prominence_db", "coupled_mode"}


def test_fastest_growth_takes_the_phase_not_the_largest_magnitude():
    # the largest |H| wears the crests (0 deg); a smaller one in the troughs (180 deg) is what grows;
    # a growing band outside 3-20 cm does not count
    entry = {"wavelength": [0.04, 0.1, 0.3], "magnitude": [2e-4, 5e-5, 1e-3], "phase": [0.0, math.pi, math.pi]}
    g, w = fastest_growth(entry, 2000)
    assert w == 0.1 and g == pytest.approx(20 * math.log10(1.1))
    assert fastest_growth({**entry, "phase": [0.0, 0.0, math.pi]}, 2000)[0] == pytest.approx(20 * math.log10(0.9))


def test_tf_peaks_ignores_ripple_below_the_prominence():
    wl = _bands()
    mag = 1e-5 * (1 + 0.05 * np.sin(np.arange(wl.size)))        # 5 % ripple: no distinct peak
    assert tf_peaks(wl, mag, SPEED) == []


def test_tie_mode_takes_the_nearest_own_mode_within_tolerance():
    own = {"wheelset2 yaw": 0.2, "track2 vertical": 0.2}
    modes = [{"frequency": 180.0, "energy": own}, {"frequency": 190.0, "energy": own},
             {"frequency": 187.0, "energy": {"track1 lateral": 1.0}}]
    assert tie_mode(187.0, modes, wheelset=2) == 190.0
    assert tie_mode(187.0, modes, wheelset=1) == 187.0
    assert tie_mode(100.0, modes, wheelset=2) is None


def test_in_band_uses_the_band_edges():
    assert in_band(0.0398, 0.04, 0.05)          # the "4.0 cm" band reaches into 4-5 cm
    assert not in_band(0.0375, 0.04, 0.05)


def test_band_phase_recovers_a_known_shift():
    x = np.arange(0, 10, 1e-3)
    wl = 0.04
    line = 1e-5 * np.cos(2 * math.pi * x / wl - 0.3) + 1e-6 * np.cos(2 * math.pi * x / 0.1)
    shift = -0.004                              # 4 mm backwards
    moved = 1e-5 * np.cos(2 * math.pi * (x - shift) / wl - 0.3)
    d = band_phase(moved, x, wl) - band_phase(line, x, wl)
    d = (d + math.pi) % (2 * math.pi) - math.pi
    assert d * wl / (2 * math.pi) == pytest.approx(shift, abs=2e-5)


def _contacts():
    rows = []
    for t in (0.0, 0.1):
        # wheelset 1: two patches on the left rail, one on the right; creepages corrsim-signed (+ left)
        rows.append(dict(t=t, s=180.0 + t, wheelset=1, side="left", normal_force=30e3, xi=0.004, eta=0.01,
                         fx=1e3, fy=2e3, rail_u=0.004, contact_angle=0.02, lateral=-0.008, yaw=-0.014))
        rows.append(dict(t=t, s=180.0 + t, wheelset=1, side="left", normal_force=10e3, xi=0.008, eta=0.02,
                         fx=0.0, fy=1e3, rail_u=-0.016, contact_angle=0.3, lateral=-0.008, yaw=-0.014))
        rows.append(dict(t=t, s=180.0 + t, wheelset=1, side="right", normal_force=45e3, xi=-0.004, eta=0.01,
                         fx=-1e3, fy=-5e3, rail_u=-0.02, contact_angle=1.1, lateral=-0.008, yaw=-0.014))
    return pd.DataFrame(rows)


def test_per_wheel_sums_forces_and_weights_creepages_in_the_thesis_signs():
    w = per_wheel(_contacts())
    left = w[(w.side == "left")].iloc[0]
    assert left.normal_force == pytest.approx(40e3)
    assert left.xi == pytest.approx((0.004 * 30 + 0.008 * 10) / 40)
    assert left.eta == pytest.approx((0.01 * 30 + 0.02 * 10) / 40)          # left rail: + left is field side
    assert left.tangential_force == pytest.approx(math.hypot(1e3, 3e3))
    assert left.patches == 2 and left.max_angle == pytest.approx(0.3)
    right = w[(w.side == "right")].iloc[0]
    assert right.eta == pytest.approx(-0.01)                                 # right rail: field side is - left


class _StudyStub:
    """The two things the verdicts read of a study: which rail is low, which way the curve turns."""

    low_side = 0

    class config:
        class track:
            direction = "left"


def _history(lateral1, yaw1, xi1, eta1, yaw2=-0.001):
    """A per-wheel history of two wheelsets on a left-hand curve (low rail left) over the steady range."""
    rows = []
    for s in np.arange(176.0, 186.0, 0.5):
        for w, lat, yaw, xi, eta, u in ((1, lateral1, yaw1, xi1, eta1, 0.005), (2, 0.004, yaw2, 0.001, 0.001, -0.015)):
            rows.append(dict(s=s, wheelset=w, side="left", normal_force=35e3, tangential_force=5e3, xi=xi, eta=eta,
                             u=u, max_angle=0.05, lateral=lat, yaw=yaw))
            rows.append(dict(s=s, wheelset=w, side="right", normal_force=38e3, tangential_force=9e3, xi=-xi,
                             eta=0.0, u=-0.02, max_angle=1.1 if w == 1 else 0.05, lateral=lat, yaw=yaw))
    return pd.DataFrame(rows)


def test_steady_values_and_curving_verdicts_follow_the_signs():
    study = _StudyStub()
    lo = steady_values(_history(-0.008, -0.017, 0.001, 0.016), study, {"bogie1": {"yaw": -0.0088}})
    hi = steady_values(_history(-0.009, -0.0145, 0.005, 0.013), study, {"bogie1": {"yaw": -0.0076}})
    assert hi[1]["lateral_to_high"] == pytest.approx(0.009)             # high rail is right: - left
    assert hi[1]["under_steering_yaw"] == pytest.approx(0.0145)        # left curve: clockwise yaw is under-steering
    rows = curving_statements({0.2: lo, 0.6: hi}, {0.2: 112.0, 0.6: 110.0})

    def verdict(prefix):
        (row,) = [r for r in rows if r["statement"].startswith(prefix)]
        return row["holds"]

    assert verdict("higher friction displaces") is True
    assert verdict("higher friction reduces") is False              # xi rises with mu in this history
    assert verdict("higher friction increases") is False            # eta falls with mu
    assert verdict("the bogie frame has about half") is True
    assert verdict("lower friction increases the yaw") is True
    assert verdict("the leading wheelset develops a flange") is True
    assert verdict("the leading wheelset's low-rail contact lies on the rail crown") is True   # |u| 5 mm


def test_case_configs_are_the_reference_but_for_wheelsets_friction_and_one_iteration():
    base = reference_config()
    assert len(CASES) == 8 and len({c.key for c in CASES}) == 8
    for case in CASES:
        c = case_config(base, case)
        assert c.study.friction == case.friction and c.study.flexible == case.flexible
        assert c.iterations == 1 and c.contact.workers == 1
        assert c.section.run_in_start == (0.0 if case.full_length else 90.0)
        assert c.roughness == base.roughness and c.track == base.track and c.vehicle == base.vehicle


def test_kalker_matches_hertz_on_a_tread_contact():
    """A non-conformal tread contact (S1002 on 50E3 at 1:40, wheelset 3 mm to the left: the gap is within 12 %
    of the Hertz parabola 4.5 mm either side of the point; centred, it is nearly conformal towards the field
    side): Kalker's method on the true surfaces, rolled to steady state, carries the normal force and gives the
    Hertz line load within the 1 mm grid's resolution; with small creepages the wear lies in the slip area at
    the trailing edge."""
    from contact.geometry import ContactGeometry
    from contact.hertz import hertz_from_curvatures

    from corrsim.study.study import study_from
    from corrsim.studies.validate.measures import kalker_against_hertz

    study = study_from(None, {"study": {"friction": 0.3}})
    p = ContactGeometry(study.setup(2)).solve(-0.003).left[0]
    n = 40e3
    h = hertz_from_curvatures(*p.curvatures, n, *study.material)
    row = dict(t=0.0, s=100.0, wheelset=2, side="left", slot=0, contact_x=100.0, rail_u=p.rail_lateral,
               wheel_s=p.wheel_lateral, normal_force=n, xi=-1.5e-3, eta=1e-3, phi=0.0, contact_angle=p.contact_angle,
               yaw=0.0, roll=0.0, semi_axis_a=h.a, semi_axis_b=h.b)
    r = kalker_against_hertz(study, pd.DataFrame([row]), 100.0)
    du = np.diff(r["u"]).mean()
    assert r["q_kalker"].sum() * du == pytest.approx(n * math.cos(p.contact_angle), rel=0.02)
    assert r["q_hertz"].sum() * du == pytest.approx(n * math.cos(p.contact_angle), rel=0.05)
    # 1 mm elements on a patch of semi-axes 5.5 x 2.9 mm (6 columns): the line loads agree within 6 % (L1;
    # 2.8 % measured), the peak pressures within 3 % (0.9 %)
    assert r["pressure_difference"] < 0.06
    assert r["max_pressure"] == pytest.approx(r["hertz_max_pressure"], rel=0.03)
    assert r["slip_wear_share"] == pytest.approx(1.0)       # adhesion elements do not slip, so do not wear
    assert r["trailing_wear_share"] > 0.8


def test_cli_refuses_bad_reference_runs(tmp_path):
    from click.testing import CliRunner

    from cli import main

    runner = CliRunner()
    res = runner.invoke(main, ["validate", "--out", str(tmp_path / "v"), "--reference-run", str(tmp_path)])
    assert res.exit_code == 2 and "not a corrsim iterate run directory" in res.output
    res = runner.invoke(main, ["validate", "--out", str(tmp_path / "v"), "--quick", "--reference-run", str(tmp_path)])
    assert res.exit_code == 2 and "--reference-run is for the full validation" in res.output
    blocker = tmp_path / "file"
    blocker.write_text("x")
    res = runner.invoke(main, ["validate", "--out", str(blocker / "v"), "--quick"])
    assert res.exit_code == 2 and res.output.startswith("error: cannot create the validation directory")


def test_mode_verdicts_read_the_energy_groups_by_shape_name():
    from corrsim.studies.validate.statements import mode_statements

    def mode(f, share, **energy):
        return {"frequency": f, "damping_ratio": 0.05, "contact_share": share,
                "energy": {k.replace("__", " ").replace("_", " "): v for k, v in energy.items()}}

    def shape(**phases):
        return {k.replace("_", " "): [1.0, v] for k, v in phases.items()}

    in_phase = shape(wheelset_z=20.0, rail_left_z=0.0, rail_right_z=50.0, sleeper_z=-10.0)
    rigid = [dict(mode(50.8, 0.2, track1__vertical=0.6, wheelset1__z=0.3), shape=in_phase),
             dict(mode(70.0, 0.05, wheelset1__y=0.4, track1__lateral=0.3),
                  shape=shape(wheelset_y=0.0, sleeper_y=-150.0)),
             mode(184.8, 0.1, track1__lateral=0.7)]
    sym = "wheelset1 first symmetric bending (vertical)"
    anti = "wheelset1 first antisymmetric bending (vertical)"
    flexible = [dict(mode(56.0, 0.2, track1__vertical=0.5), energy={"track1 vertical": 0.5, sym: 0.2}),
                dict(mode(125.0, 0.01), energy={sym: 0.5, "track1 lateral": 0.3}),
                # an antisymmetric mode must not count as symmetric bending
                dict(mode(130.0, 0.02), energy={anti: 0.9}),
                dict(mode(192.0, 0.1), energy={"track1 lateral": 0.5, anti: 0.3})]
    rows = {r["figure"]: r["holds"] for r in mode_statements(rigid, flexible)}
    assert rows == {"4.6": True, "4.6a": True, "4.6b-d": True, "4.7a": True, "4.7b": True, "4.7c-e": True}
    assert all(r["criterion"] and r["added_after_runs"] is (r["figure"] in ("4.6", "4.6a"))
               for r in mode_statements(rigid, flexible))
    # P2 "in phase": every vertical part within 45 deg of the wheelset's (a rail at 66 deg from it fails, and so
    # does a shape not recorded); 4.6a "in opposite directions": the sleeper within 45 deg of opposite
    rigid[0]["shape"] = shape(wheelset_z=20.0, rail_left_z=0.0, rail_right_z=86.0, sleeper_z=-10.0)
    rigid[1]["shape"] = shape(wheelset_y=0.0, sleeper_y=-120.0)
    rows = {r["figure"]: r["holds"] for r in mode_statements(rigid, flexible)}
    assert (rows["4.6"], rows["4.6a"]) == (False, False)
    rigid[0].pop("shape")
    rigid[1]["shape"] = shape(wheelset_y=170.0, sleeper_y=-40.0)        # 150 deg apart across the wrap
    rows = {r["figure"]: r["holds"] for r in mode_statements(rigid, flexible)}
    assert (rows["4.6"], rows["4.6a"]) == (False, True)
    rigid[0]["shape"] = in_phase
    flexible[1]["energy"] = {anti: 0.9}
    assert {r["figure"]: r["holds"] for r in mode_statements(rigid, flexible)}["4.7b"] is False
    # "about 185 Hz" is 185 +/- 10 %: 209 Hz (the mode the calibration could not lower) no longer passes, nor
    # does a mode 11 % above 125 Hz or 11 % below 55 Hz
    flexible[3]["frequency"] = 209.0
    flexible[1] = dict(mode(139.0, 0.01), energy={sym: 0.5})
    flexible[0]["frequency"] = 48.9
    rows = {r["figure"]: r["holds"] for r in mode_statements(rigid, flexible)}
    assert (rows["4.7c-e"], rows["4.7b"], rows["4.7a"]) == (False, False, False)


def test_long_term_rows_compare_the_dominant_band_with_the_thesis_and_the_field():
    def holds(dom):
        rows = long_term_statements({"dominant_wavelength": dom, "growth_per_iteration_db": [1.0, 2.0]}, [-1e-4], dom)
        return [r["holds"] for r in rows[:2]]

    # 1/3-octave band centres: 4 cm is the thesis' result, 5 and 10 cm the field's (8-10 cm, 4.5-5 cm); the
    # field row takes the 1/3-octave band's edges
    assert holds(0.0398) == [True, False]
    assert holds(0.1) == [False, True]
    assert holds(0.0501) == [False, True]
    assert holds(0.0631) == [False, False]
    assert holds(0.0794) == [False, True]           # its 1/3-octave band (7.1-8.9 cm) reaches into 8-10 cm
    assert holds(0.0398)[1] is False                # 3.5-4.5 cm stops short of 4.5 cm


def test_tf_figure_draws_the_phase_panel_when_every_curve_has_a_phase(tmp_path):
    import struct

    from corrsim.figures.report import tf_figure

    wl = _bands()
    entry = {"wavelength": wl, "magnitude": 1e-5 * (1 + wl), "phase": np.linspace(-3, 3, wl.size),
             "peaks": [{"wavelength": 0.04, "frequency": 208.0, "magnitude": 1.4e-5, "coupled_mode": 210.0}]}
    plain = {k: v for k, v in entry.items() if k != "phase"}

    def height(path):
        with open(path, "rb") as f:
            head = f.read(24)
        assert head[:8] == b"\x89PNG\r\n\x1a\n"
        return struct.unpack(">II", head[16:24])[1]

    both = tf_figure(tmp_path / "both.png", [("a", entry, "C0-")], "t", annotate=True)
    one = tf_figure(tmp_path / "one.png", [("a", entry, "C0-"), ("b", plain, "C1-")], "t")
    assert height(both) > 1.3 * height(one)        # 6.5 against 4.5 inches: the phase panel is there


def test_steady_onset_is_where_yaw_and_creepages_stay_within_five_percent():
    from corrsim.studies.validate.measures import steady_onset

    study = _StudyStub()
    s = np.arange(100.0, 190.0, 0.05)
    approach = np.exp(-(s - 150.0).clip(0) / 6.0)          # 5 % left 6 ln 20 = 18 m into the circle
    rows = []
    for si, a in zip(s, approach):
        for side in ("left", "right"):
            rows.append(dict(s=si, wheelset=1, side=side, yaw=-0.014 * (1 - 0.5 * a), xi=-0.009 * (1 + a),
                             eta=0.013 * (1 - 0.8 * a), normal_force=40e3))
    onset = steady_onset(pd.DataFrame(rows), study)
    # xi (100 % of the approach) is the slowest: within 5 % of its steady value (the mean approach over
    # 175-186 m is a_ss) where a <= a_ss + 0.05 (1 + a_ss); the onset is that position's 0.5 m bin
    a_ss = float(approach[(s >= 175.0) & (s <= 186.0)].mean())
    expected = 150.0 + 6.0 * math.log(1.0 / (a_ss + 0.05 * (1 + a_ss)))
    assert expected - 0.5 <= onset <= expected, (onset, expected)
    # a car still creeping at 186 m has no steady onset before its steady span ends
    assert steady_onset(pd.DataFrame(rows), study, tolerance=1e-4) is None or \
        steady_onset(pd.DataFrame(rows), study, tolerance=1e-4) > 175.0


def _tf_entry(wl, mag, speed=SPEED):
    return {"wavelength": wl, "magnitude": mag, "phase": np.full(wl.size, math.pi), "speed": speed,
            "peaks": tf_peaks(wl, mag, speed, phase=np.full(wl.size, math.pi), passes=2000)}


def _tfs(rigid_mag, flexible_mag, friction_scale=lambda mu: 1.0):
    wl = _bands()
    out = {}
    for mu in (0.2, 0.3, 0.4, 0.6):
        out[f"flexible_mu{mu:g}"] = {1: _tf_entry(wl, flexible_mag * friction_scale(mu)),
                                     2: _tf_entry(wl, 0.1 * flexible_mag * friction_scale(mu))}
    out["rigid_mu0.6"] = {1: _tf_entry(wl, rigid_mag), 2: _tf_entry(wl, 0.1 * rigid_mag)}
    return out


def _peaked(wl, centres, heights, width=0.03):
    mag = np.full(wl.size, 1e-7)
    for c, h in zip(centres, heights):
        mag += h / (1 + (np.log(wl / c) / width) ** 2)
    return mag


def test_the_70_hz_search_sees_every_local_maximum_and_peaks_are_not_capped():
    from corrsim.studies.validate.tf_statements import tf_statements

    wl = _bands()
    # seven larger peaks elsewhere, a small one at 66 Hz (12.6 cm) and one at 185 Hz
    centres = [0.022, 0.028, 0.033, 0.06, 0.09, 0.18, 0.25]
    rigid = _peaked(wl, centres + [SPEED / 66.0, SPEED / 185.0], [5e-5] * 7 + [1e-5, 2e-5])
    flexible = _peaked(wl, [0.045, 0.07], [5e-5, 3e-5], width=0.02)
    assert len(tf_peaks(wl, rigid, SPEED)) == 9                     # every distinct peak, no cap of 6
    rows = tf_statements(_tfs(rigid, flexible), {"flexible_mu0.6": 10.0}, {"flexible_mu0.6": 1.0})
    (row,) = [r for r in rows if r["figure"] == "4.13"]
    assert row["holds"] is True and "66 Hz" not in row["criterion"]
    assert all("criterion" in r and r["criterion"] for r in rows)
    # without the 66 Hz maximum the row fails: the nearest local maximum (59 Hz) lies beyond 10 %
    rigid = _peaked(wl, centres + [SPEED / 59.0, SPEED / 185.0], [5e-5] * 7 + [1e-5, 2e-5])
    (row,) = [r for r in tf_statements(_tfs(rigid, flexible), {"flexible_mu0.6": 10.0}, {"flexible_mu0.6": 1.0})
              if r["figure"] == "4.13"]
    assert row["holds"] is False


def test_more_distinct_peaks_means_sharper_not_more():
    from corrsim.studies.validate.tf_statements import tf_statements

    wl = _bands()
    flexible = _peaked(wl, [0.045, 0.07], [8e-5, 5e-5], width=0.02)      # two sharp peaks
    broad = _peaked(wl, [0.035, 0.05, 0.08, 0.12], [2e-5] * 4, width=0.12)  # four broad, low ones
    rows = tf_statements(_tfs(broad, flexible), {"flexible_mu0.6": 10.0}, {"flexible_mu0.6": 1.0})
    (row,) = [r for r in rows if r["figure"] == "4.12"]
    assert row["holds"] is True
    rows = tf_statements(_tfs(flexible * 3, broad), {"flexible_mu0.6": 10.0}, {"flexible_mu0.6": 1.0})
    (row,) = [r for r in rows if r["figure"] == "4.12"]
    assert row["holds"] is False


def test_a_non_linear_friction_effect_is_told_from_a_linear_one():
    from corrsim.studies.validate.tf_statements import nonlinear_friction_effect, tf_statements

    wl = _bands()
    mag = _peaked(wl, [0.045, 0.07], [5e-5, 3e-5], width=0.02)
    linear = {mu: _tf_entry(wl, mag * (0.2 + mu)) for mu in (0.2, 0.3, 0.4, 0.6)}
    departure, change = nonlinear_friction_effect(linear, [0.045, 0.07])
    assert departure == pytest.approx(0.0, abs=1e-9) and change == pytest.approx(0.8 / 0.4 - 1, rel=1e-9)
    saturating = {mu: _tf_entry(wl, mag * min(mu, 0.3)) for mu in (0.2, 0.3, 0.4, 0.6)}
    departure, _ = nonlinear_friction_effect(saturating, [0.045, 0.07])
    # the line from 0.2 to 0.3 (x 1.5) at mu 0.3 is 0.2 + 0.1 * 0.25 = 0.225: 0.3 lies 33 % above it
    assert departure == pytest.approx(0.3 / 0.225 - 1, rel=1e-6)
    for scale, holds in ((lambda mu: 0.2 + mu, False), (lambda mu: min(mu, 0.3), True)):
        rows = tf_statements(_tfs(mag, mag, scale), {"flexible_mu0.6": 10.0}, {"flexible_mu0.6": 1.0})
        verdicts = [r["holds"] for r in rows if r["statement"].startswith("friction has a significant non-linear")]
        assert verdicts == [holds, holds]


def test_saturation_row_compares_the_growth_per_iteration_at_the_start_and_the_end():
    history = list(np.cumsum([1.0] * 10 + [0.3] * 10))
    (row,) = [r for r in long_term_statements({"dominant_wavelength": 0.1, "growth_per_iteration_db": history},
                                              [-1e-4], 0.1) if "saturation" in r["statement"]]
    assert row["holds"] is True
    history = list(np.cumsum([0.3] * 10 + [1.0] * 10))
    (row,) = [r for r in long_term_statements({"dominant_wavelength": 0.1, "growth_per_iteration_db": history},
                                              [-1e-4], 0.1) if "saturation" in r["statement"]]
    assert row["holds"] is False
    rows = long_term_statements({"dominant_wavelength": 0.1, "growth_per_iteration_db": history}, [-1e-4], 0.1)
    assert [r["added_after_runs"] for r in rows] == [False, True, False, False]


def test_loaded_width_and_the_conformal_row():
    from corrsim.studies.validate.statements import loaded_width

    u = np.linspace(-0.03, 0.03, 601)
    hertz = np.clip(1 - (u / 0.006) ** 2, 0, None) ** 0.5
    flat = np.clip(1 - (u / 0.012) ** 4, 0, None)
    assert loaded_width(u, hertz) == pytest.approx(0.012, abs=3e-4)        # two grid steps of 0.1 mm
    assert loaded_width(u, flat) == pytest.approx(0.024, abs=3e-4)


def test_kalker_rows_carry_their_criteria_and_the_conformal_row_reads_the_widths():
    from corrsim.studies.validate.statements import kalker_statements

    u = np.linspace(-0.03, 0.03, 601)

    def result(position, kalker_half_width, difference):
        q_hertz = np.clip(1 - (u / 0.006) ** 2, 0, None) ** 0.5
        q_kalker = np.clip(1 - (u / kalker_half_width) ** 4, 0, None)
        return {"position": position, "u": u, "q_kalker": q_kalker, "q_hertz": q_hertz,
                "wear_volume_per_length": 1e-12 if position == 80.0 else 1e-10, "slip_wear_share": 0.9,
                "trailing_wear_share": 0.8, "pressure_difference": difference, "max_pressure": 1e9,
                "hertz_max_pressure": 1.1e9, "patches": 1, "rail_u": 0.0}

    conformal = {80.0: result(80.0, 0.006, 0.05), 125.0: result(125.0, 0.006, 0.05), 180.0: result(180.0, 0.012, 0.3)}
    rows = kalker_statements(conformal)
    (row,) = [r for r in rows if r["statement"].startswith("180 m: the trailing")]
    assert row["holds"] is True and all(r["criterion"] for r in rows)
    conformal[180.0] = result(180.0, 0.0065, 0.3)            # about Hertz's width: not conformal
    (row,) = [r for r in kalker_statements(conformal) if r["statement"].startswith("180 m: the trailing")]
    assert row["holds"] is False


def test_similar_and_significantly_different_leave_a_gap_between_them():
    from corrsim.studies.validate.statements import kalker_statements

    u = np.linspace(-0.03, 0.03, 601)
    q = np.clip(1 - (u / 0.006) ** 2, 0, None) ** 0.5

    def result(position, difference):
        return {"position": position, "u": u, "q_kalker": q, "q_hertz": q, "wear_volume_per_length": 1e-10,
                "slip_wear_share": 0.9, "trailing_wear_share": 0.8, "pressure_difference": difference,
                "max_pressure": 1e9, "hertz_max_pressure": 1e9, "patches": 1, "rail_u": 0.0}

    def verdicts(d80, d125, d180):
        rows = kalker_statements({80.0: result(80.0, d80), 125.0: result(125.0, d125), 180.0: result(180.0, d180)})
        return [r["holds"] for r in rows if "Kalker and Hertz" in r["statement"]]

    assert verdicts(0.05, 0.08, 0.25) == [True, True, True]
    # 15 % is neither similar nor significantly different: each of the three cases fails on its own
    assert verdicts(0.15, 0.08, 0.25) == [False, True, True]
    assert verdicts(0.05, 0.15, 0.25) == [True, False, True]
    assert verdicts(0.05, 0.08, 0.15) == [True, True, False]
