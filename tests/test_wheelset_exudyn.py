"""Wheelsets in Exudyn: the FFRF body keeps the FE modes; flexible and rigid wheelsets expose the same markers."""

import numpy as np
import pytest

pytest.importorskip("ngsolve")
exu = pytest.importorskip("exudyn")

from models.wheelset import add_flexible_wheelset, add_rigid_wheelset, flexible_wheelset_model  # noqa: E402


@pytest.fixture(scope="module")
def model():
    return flexible_wheelset_model(n_modes=7, maxh=0.07)


def test_ffrf_body_reproduces_fe_modes_and_markers(model):
    modes, geom = model
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    flex = add_flexible_wheelset(mbs, modes, geom, [0.0, 0.0, 0.4125])
    rigid = add_rigid_wheelset(mbs, modes.mass, modes.inertia, geom, [5.0, 0.0, 0.4125])
    mbs.Assemble()
    vals, _ = mbs.ComputeODE2Eigenvalues()
    freqs = np.sort(np.sqrt(np.abs(vals)) / (2 * np.pi))
    flexible = freqs[freqs > 1.0]
    np.testing.assert_allclose(flexible, np.sort(modes.frequencies), rtol=1e-6)
    assert np.count_nonzero(freqs <= 1.0) == 12  # two free bodies: 6 rigid-body modes each
    # the same marker layout: wheels at the inner rim edge, axle boxes at the journal ends
    for handles, x0 in ((flex, 0.0), (rigid, 5.0)):
        for marker, side in zip(handles.wheel_markers, (1, -1)):  # (left, right), y to the left
            p = mbs.GetMarkerOutput(marker, exu.OutputVariableType.Position, configuration=exu.ConfigurationType.Reference)
            # the weighted ring centroid sits on the axle to the accuracy of the ring's polygon (< 0.1 mm)
            np.testing.assert_allclose(p, [x0, side * (geom.rim_centre - geom.rim_half_width), 0.4125], atol=1e-4)
        for marker, side in zip(handles.axlebox_markers, (1, -1)):
            p = mbs.GetMarkerOutput(marker, exu.OutputVariableType.Position, configuration=exu.ConfigurationType.Reference)
            np.testing.assert_allclose(p, [x0, side * geom.journal_end, 0.4125], atol=1e-4)
    assert flex.mass == rigid.mass and flex.kind == "flexible" and rigid.kind == "rigid"


def test_flexible_modes_have_the_modal_damping_ratio(model):
    """Every flexible mode of the free wheelset decays with the modal damping ratio (0.5 % of critical), whatever
    its frequency (a stiffness-proportional factor would give 2 % at 80 Hz and 10 % at 450 Hz)."""
    from models.linearise import linearise_by_flow
    from models.wheelset import DAMPING_RATIO

    modes, geom = model
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    add_flexible_wheelset(mbs, modes, geom, [0.0, 0.0, 0.4125])
    mbs.Assemble()
    lin = linearise_by_flow(mbs, 0.0, 2e-5)
    # the oscillating modes (the free body's rotation-vector coordinates add a few real eigenvalues)
    flexible = (lin.frequency > 10.0) & (np.abs(lin.eigenvalues.imag) > 1e-6)
    np.testing.assert_allclose(np.sort(lin.frequency[flexible & (lin.eigenvalues.imag > 0)]),
                               np.sort(modes.frequencies), rtol=1e-3)
    np.testing.assert_allclose(lin.damping_ratio[flexible], DAMPING_RATIO, rtol=1e-3)
