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
    from corrsim.modes import coupled_report

    from corrsim.study import study_from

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
