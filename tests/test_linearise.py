"""Linearisation by the integrator's state-transition matrix, and the coupled vehicle-track modes."""

import numpy as np
import pytest

exu = pytest.importorskip("exudyn")

from models.linearise import linearise_by_flow  # noqa: E402
from models.track_exudyn import add_moving_track, track_matrices  # noqa: E402
from models.track_model import TrackParameters  # noqa: E402


def test_flow_linearisation_reproduces_a_linear_system():
    """The moving track alone is linear: its eigenvalues from the flow map equal those of its state matrix."""
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    params = TrackParameters()
    add_moving_track(mbs, params)
    mbs.Assemble()
    modes = linearise_by_flow(mbs, 0.0, 1e-4)
    M, C, K = track_matrices(params)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    exact = np.sort_complex(np.linalg.eigvals(A))
    found = np.sort_complex(modes.eigenvalues)
    # RK44 over 2 steps of 0.1 ms: local error ~ (lambda h)^5; the stiffest pair (~1.3 kHz) still within 1e-4
    np.testing.assert_allclose(found, exact, rtol=1e-4)
    np.testing.assert_allclose(modes.mass, M, rtol=1e-12)


@pytest.fixture(scope="module")
def coupled_rigid():
    from corrsim.analysis.modes import coupled_report

    from corrsim.study.study import study_from

    study = study_from(None, {"study": {"flexible": False}})
    return coupled_report(study, settle_from=175.0, settle_to=179.0, max_frequency=400.0)


def test_coupled_modes_list_p2_and_track_modes(coupled_rigid):
    modes = coupled_rigid["modes"]
    assert all(m["damping_ratio"] > 0 for m in modes)          # steady curving is stable
    # P2-like: a leading wheelset vertical/roll bouncing on the track between 40 and 80 Hz
    p2 = [m for m in modes if 40 <= m["frequency"] <= 80
          and sum(e for g, e in m["energy"].items() if g.startswith("wheelset1") and g.split()[-1] in ("z", "roll"))
          + sum(e for g, e in m["energy"].items() if g.startswith("track1")) > 0.5]
    assert p2, "no P2-like mode of the leading wheelset on the track"
    # the reference track's ballast is chosen so that P2 lies at about 50 Hz with rigid wheelsets (thesis 4.3.1)
    assert any(48.0 <= m["frequency"] <= 54.0 for m in p2)
    # the contact's receptance (leading wheelset, low rail, all patches): its own P2-like modes couple to it
    # (0.1-0.6 %), the same modes of the trailing bogie's wheelset 3 not at all; most of the receptance lies in
    # the contact resonance near 680 Hz, above the list
    p2_other = [m for m in modes if 40 <= m["frequency"] <= 80
                and sum(e for g, e in m["energy"].items() if g.startswith("wheelset3")) > 0.5]
    assert p2_other and max(m["contact_share"] for m in p2) > 1e-3
    assert max(m["contact_share"] for m in p2) > 100 * max(m["contact_share"] for m in p2_other)
    assert sum(m["contact_share"] for m in modes) < 0.5


def test_coordinate_groups_name_a_flexible_wheelsets_frame_and_modes_apart():
    # the FFRF wheelset has a reference-frame node (rigid-body motion: x, y, z, roll, spin/pitch, yaw) and a modal
    # node (its bending and torsion); each coordinate carries its own name, each mode label once per wheelset
    from corrsim.study.study import study_from
    from models.linearise import coordinate_groups

    study = study_from(None, {})
    system = study.build_system(30 / 3.6, 185.0)
    system.mbs.Assemble()
    groups = coordinate_groups(system)
    mbs = system.mbs
    flexible = [(w, ws) for w, ws in enumerate(system.vehicle.wheelsets) if ws.kind == "flexible"]
    assert len(flexible) == 2
    for w, ws in flexible:
        frame = mbs.GetNodeODE2Index(ws.node)
        assert groups[frame:frame + 6] == [f"wheelset{w + 1} {d}" for d in ("x", "y", "z", "roll", "spin/pitch",
                                                                            "yaw")]
        modal = [int(n) for n in mbs.GetObject(ws.body)["nodeNumbers"] if int(n) != int(ws.node)]
        first = mbs.GetNodeODE2Index(modal[0])
        assert groups[first:first + ws.n_modes] == [f"wheelset{w + 1} {label}" for label in ws.mode_labels]
        named = [g for g in groups if g.startswith(f"wheelset{w + 1} ")]
        assert len(named) == len(set(named)) == 6 + ws.n_modes


@pytest.fixture(scope="module")
def coupled_flexible():
    from corrsim.analysis.modes import coupled_report
    from corrsim.study.study import study_from

    return coupled_report(study_from(None, {}), settle_from=175.0, settle_to=179.0, max_frequency=400.0)


def test_energy_shares_add_up_and_p2_moves_the_flexible_wheelset_as_a_body(coupled_rigid, coupled_flexible):
    # every mode's kinetic energy is split over its coordinate groups without loss; with flexible wheelsets P2
    # (the leading wheelset bouncing on the track near 50 Hz) is still mostly the wheelset's rigid motion: its
    # rigid-body share was 0 % in every flexible mode while the frame's coordinates carried the mode labels
    for report in (coupled_rigid, coupled_flexible):
        for m in report["modes"]:
            full = sum(m["energy"].values())
            assert full <= 1.0 + 1e-9 and full > 0.5           # the listing keeps groups of at least 1 %
    rigid_parts = ("x", "y", "z", "roll", "spin/pitch", "yaw")

    def body(m):
        return sum(e for g, e in m["energy"].items() if g.startswith("wheelset1 ") and g.split(" ", 1)[1]
                   in rigid_parts)

    def bending(m):
        return sum(e for g, e in m["energy"].items() if g.startswith("wheelset1 ") and "bending" in g)

    p2 = [m for m in coupled_flexible["modes"] if 40 <= m["frequency"] <= 60
          and body(m) + sum(e for g, e in m["energy"].items() if g.startswith("track1 vertical")) > 0.5]
    assert p2, "no P2 of the flexible leading wheelset"
    assert max(body(m) for m in p2) > 0.2
    # and a mode dominated by the first symmetric bending exists (thesis fig. 4.7b: about 125 Hz)
    assert any(bending(m) > 0.3 for m in coupled_flexible["modes"] if 90 <= m["frequency"] <= 150)


def test_mode_shapes_give_the_parts_phase_and_amplitude_against_the_largest():
    from models.linearise import LinearModes, mode_shapes, phase_difference

    groups = ["wheelset1 x", "wheelset1 y", "wheelset1 z"] + [f"track1 {k}" for k in
                                                              ("vertical", "vertical", "vertical", "vertical",
                                                               "lateral", "lateral", "lateral", "rail roll",
                                                               "rail roll")]
    n = len(groups)
    q = np.zeros(n, complex)
    heading = np.radians(30.0)
    lateral = 0.5 * np.exp(1j * np.radians(170.0))      # the wheelset's lateral motion, track axes
    q[0], q[1] = -np.sin(heading) * lateral, np.cos(heading) * lateral
    q[2] = 2.0 * np.exp(1j * np.radians(40.0))          # the largest part: the reference
    q[3], q[4], q[5] = 1.0 * np.exp(1j * np.radians(10.0)), 0.4, -1.0   # rails and sleeper vertical
    q[9] = 0.2j                                         # sleeper lateral
    vectors = np.concatenate([q, 1j * q])[:, None]
    modes = LinearModes(np.array([-1.0 + 300j]), vectors, np.zeros(1), n, np.eye(n))
    shape = mode_shapes(modes, groups, heading)[0]
    assert shape["wheelset z"] == pytest.approx((1.0, 0.0))
    assert shape["rail left z"] == pytest.approx((0.5, -30.0))
    assert shape["rail right z"] == pytest.approx((0.2, -40.0))
    assert shape["sleeper z"] == pytest.approx((0.5, 140.0))
    assert shape["wheelset y"] == pytest.approx((0.25, 130.0))
    assert shape["sleeper y"] == pytest.approx((0.1, 50.0))
    assert phase_difference(170.0, -170.0) == pytest.approx(-20.0) and phase_difference(-90.0, 90.0) == 180.0


def test_p2_moves_wheelset_rails_and_sleeper_in_phase(coupled_rigid):
    """At P2 (about 50 Hz, far below the rail-on-pad resonance near 160-220 Hz) rails and sleeper ride on the
    ballast with the wheelset: their vertical displacements are within 45 deg of the wheelset's (a damped mode's
    parts are complex); the rail-on-pad mode above it moves the sleeper most."""
    from corrsim.studies.validate.statements import vertical_in_phase

    p2 = max((m for m in coupled_rigid["modes"] if 45.0 <= m["frequency"] <= 55.0),
             key=lambda m: m["energy"].get("wheelset1 z", 0.0) + m["energy"].get("track1 vertical", 0.0))
    worst, in_phase = vertical_in_phase(p2)
    assert in_phase, (p2["frequency"], p2["shape"])
    assert p2["shape"]["wheelset z"][0] > 0.5 and p2["shape"]["sleeper z"][0] > 0.2


def test_the_drawn_axle_line_of_a_bending_mode_is_its_eigenvector(coupled_flexible, tmp_path):
    """The flexible wheelset's first symmetric bending in the coupled system: its axle centre line (from the FE
    mode basis and the eigenvector's modal coordinates) is symmetric about the axle's middle with one node (zero
    crossing) between the middle and each wheel; the figure draws exactly that line (the drawn deformation is the
    eigenvector's real part, scaled), so the drawn axle crosses zero where the mode shape does."""
    from corrsim.figures.modes import axle_line, mode_file_name, mode_shape_figure, write_mode_shapes

    def share(m):
        return sum(e for g, e in m["energy"].items() if g.startswith("wheelset1 first symmetric bending"))

    mode = max(coupled_flexible["modes"], key=share)
    assert share(mode) > 0.3, (mode["frequency"], mode["label"])
    y, vertical, longitudinal = axle_line(mode)
    # the bending lies in the plane where the line moves most
    part, panel = (vertical, 0) if np.abs(vertical).max() >= np.abs(longitudinal).max() else (longitudinal, 1)
    line = np.real(part)
    inner = np.abs(y) <= 0.745                         # between the wheels
    crossings = y[inner][:-1][np.diff(np.sign(line[inner])) != 0]
    assert len(crossings) == 2 and crossings[0] < 0 < crossings[1], (y[inner], line[inner])
    assert abs(crossings[0] + crossings[1]) <= 0.11 and 0.15 <= crossings[1] <= 0.7      # symmetric, inboard
    fig = mode_shape_figure(mode)
    drawn = next(ln for ln in fig.axes[panel].get_lines() if ln.get_label() == "axle, the mode")
    drawn_y = np.asarray(drawn.get_xdata())
    drawn_z = np.asarray(drawn.get_ydata())
    if panel == 0:                                     # the cross-section also shifts the line by the lateral motion
        drawn_y = drawn_y - (drawn_y[0] - y[0])
    np.testing.assert_allclose(drawn_y, y, atol=1e-12)
    scale = np.abs(drawn_z).max() / np.abs(line).max()
    np.testing.assert_allclose(drawn_z, scale * line, atol=1e-9 * np.abs(drawn_z).max())
    paths = write_mode_shapes({"modes": [mode]}, tmp_path / "shapes")
    assert [p.rsplit("/", 1)[1] for p in paths] == [mode_file_name(1, mode)]
    assert f"{mode['frequency']:.1f}Hz" in paths[0]
