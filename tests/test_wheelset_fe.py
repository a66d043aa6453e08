"""FE chain of the flexible wheelset (netgen mesh -> Exudyn FEMinterface -> free-free modes), verified on a
plain steel cylinder against beam theory, and the mode labels."""

import math

import numpy as np
import pytest

pytest.importorskip("ngsolve")

from models.wheelset_fe import STEEL, cylinder_mesh, free_modes  # noqa: E402


@pytest.fixture(scope="module")
def cylinder():
    return free_modes(cylinder_mesh(2.0, 0.18, maxh=0.05), {"axle": STEEL}, 8)


def test_cylinder_mass_and_inertia(cylinder):
    rho, L, d = STEEL["density"], 2.0, 0.18
    mass = rho * math.pi * d**2 / 4 * L
    assert cylinder.mass == pytest.approx(mass, rel=1e-3)
    ixx = mass * (L**2 / 12 + d**2 / 16)
    assert cylinder.inertia[0] == pytest.approx(ixx, rel=1e-3)
    assert cylinder.inertia[1] == pytest.approx(mass * d**2 / 8, rel=2e-3)


def test_cylinder_modes_against_beam_theory(cylinder):
    E, nu, rho, L, d = STEEL["youngsModulus"], STEEL["poissonsRatio"], STEEL["density"], 2.0, 0.18
    area, inertia = math.pi * d**2 / 4, math.pi * d**4 / 64
    # free-free Euler-Bernoulli: (beta L) = 4.7300; Timoshenko shear and rotary inertia lower it by ~1-2 %
    f_bend = 4.7300**2 / (2 * math.pi * L**2) * math.sqrt(E * inertia / (rho * area))
    # free-free torsion: f = c / (2 L), c = sqrt(G / rho)
    f_tors = math.sqrt(E / (2 * (1 + nu)) / rho) / (2 * L)
    first = dict(zip(cylinder.labels, cylinder.frequencies))
    assert first["first symmetric bending (vertical)"] == pytest.approx(f_bend, rel=0.03)
    assert first["first symmetric bending (longitudinal)"] == pytest.approx(f_bend, rel=0.03)
    assert first["first antisymmetric torsion"] == pytest.approx(f_tors, rel=0.01)
    # the lowest modes come in the expected order: bending pair, antisymmetric bending pair, ...
    assert cylinder.labels[0].startswith("first symmetric bending")
    assert cylinder.labels[2].startswith("first antisymmetric bending")


@pytest.fixture(scope="module")
def wheelset():
    from models.wheelset_fe import wheelset_modes

    return wheelset_modes(n_modes=14)


def test_wheelset_matches_thesis_table_3_1(wheelset):
    from models.wheelset_fe import THESIS_TABLE_3_1 as ref

    assert wheelset.mass == pytest.approx(ref["mass"], rel=0.01)
    for value, target in zip(wheelset.inertia, ref["inertia"]):
        assert value == pytest.approx(target, rel=0.05)
    distinct = dict((lab, f) for f, lab in reversed(wheelset.distinct()))  # first occurrence of each label
    for k, (target, label) in enumerate(ref["modes"]):
        assert label in distinct, label
        tolerance = 0.05 if k < 3 else 0.15
        assert distinct[label] == pytest.approx(target, rel=tolerance), label
    # the seven shapes come in the thesis' order
    order = [lab for _, lab in wheelset.distinct()][:7]
    assert order == [lab for _, lab in ref["modes"]]


def test_mode_basis_is_reproducible_and_cached(tmp_path, monkeypatch):
    """Two builds give the same mode shapes (signs and degenerate pairs fixed), so a restart state's modal
    coordinates mean the same deformation in a new process; the cached model is that model (no build), and a
    damaged cache file is rebuilt."""
    from models.wheelset import flexible_wheelset_model

    monkeypatch.setenv("CORRSIM_CACHE", str(tmp_path))
    first, _ = flexible_wheelset_model(7, 0.08)
    files = list(tmp_path.glob("wheelset-*.npz"))
    assert len(files) == 1
    fresh, _ = flexible_wheelset_model(7, 0.08, cache=False)
    a, b = np.asarray(first.fem.modeBasis["matrix"]), np.asarray(fresh.fem.modeBasis["matrix"])
    np.testing.assert_allclose(b, a, atol=1e-6 * np.abs(a).max())
    import models.wheelset as wheelset_module

    def no_build(*args, **kwargs):
        raise AssertionError("the cached model was built again")

    monkeypatch.setattr(wheelset_module, "wheelset_modes", no_build)
    assert flexible_wheelset_model(7, 0.08)[0] is first            # this process's own model
    monkeypatch.setattr(wheelset_module, "_MODELS", {})             # a new process: read from the file
    cached, _ = flexible_wheelset_model(7, 0.08)
    monkeypatch.undo()
    monkeypatch.setenv("CORRSIM_CACHE", str(tmp_path))
    np.testing.assert_array_equal(np.asarray(cached.fem.modeBasis["matrix"]), a)
    np.testing.assert_array_equal(cached.frequencies, first.frequencies)
    files[0].write_bytes(b"damaged")
    rebuilt, _ = flexible_wheelset_model(7, 0.08)
    np.testing.assert_allclose(rebuilt.frequencies, first.frequencies, rtol=1e-6)   # eigensolver tolerance


def test_a_planted_cache_file_cannot_run_code(tmp_path, monkeypatch):
    """A pickle planted under the cache's name (and one with an object array) is not unpickled: the model is
    rebuilt, and the planted code never runs."""
    import pickle

    from models.plain_data import PlainDataError, load_tree, save_tree
    from models.wheelset import flexible_wheelset_model

    monkeypatch.setenv("CORRSIM_CACHE", str(tmp_path))
    first, _ = flexible_wheelset_model(7, 0.08)
    (path,) = tmp_path.glob("wheelset-*.npz")
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    path.write_bytes(pickle.dumps(Payload()))
    again, _ = flexible_wheelset_model(7, 0.08)
    assert not marker.exists()
    np.testing.assert_allclose(again.frequencies, first.frequencies, rtol=1e-6)
    np.savez(path, __tree__=np.array('{"array": 0}'), a0=np.array([Payload()], dtype=object))
    with pytest.raises(ValueError):
        load_tree(path)
    assert not marker.exists()
    with pytest.raises(PlainDataError):
        save_tree(tmp_path / "x.npz", {"code": Payload()})
    # a cache file of another key is refused by its content, not only its name
    save_tree(path, {"key": "another", "fem": {}})
    flexible_wheelset_model(7, 0.08)
    assert load_tree(path)["key"] != "another"


def test_plain_data_round_trip(tmp_path):
    from scipy.sparse import csr_matrix

    from models.plain_data import load_tree, save_tree

    value = {"a": [1, 2.5, None, True, "s", (3, 4)], "m": csr_matrix(np.eye(3)), "x": np.arange(4.0),
             "nested": {"inf": float("inf"), "empty": []}}
    save_tree(tmp_path / "t.npz", value)
    back = load_tree(tmp_path / "t.npz")
    assert back["a"] == [1, 2.5, None, True, "s", (3, 4)] and back["nested"]["empty"] == []
    assert back["nested"]["inf"] == float("inf")
    np.testing.assert_array_equal(back["m"].toarray(), np.eye(3))
    np.testing.assert_array_equal(back["x"], np.arange(4.0))


def test_no_module_of_the_project_imports_pickle():
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    sources = [p for d in ("corrsim", "contact", "wear", "models") for p in (root / d).rglob("*.py")]
    sources += [root / "cli.py"] + list((root / "examples").glob("*.py"))
    pattern = re.compile(r"^\s*(import\s+(c?pickle|dill|shelve|marshal)\b|from\s+(c?pickle|dill|shelve|marshal)\s+import)",
                         re.M)
    offenders = [str(p.relative_to(root)) for p in sources if pattern.search(p.read_text())]
    assert len(sources) > 30 and offenders == []


def test_cache_files_others_can_write_are_not_trusted(tmp_path):
    """A cache file (or folder) that another user could have written is not used."""
    import os

    from models.wheelset import trusted_cache_file

    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    path = folder / "wheelset-x.npz"
    path.write_bytes(b"x")
    os.chmod(path, 0o600)
    assert trusted_cache_file(path)
    os.chmod(path, 0o666)
    assert not trusted_cache_file(path)
    os.chmod(path, 0o600)
    os.chmod(folder, 0o777)
    assert not trusted_cache_file(path)
    os.chmod(folder, 0o700)
    link = folder / "wheelset-y.npz"
    link.symlink_to(path)
    assert not trusted_cache_file(link) and not trusted_cache_file(folder / "missing.npz")


def test_ring_masses_shift_the_modes_as_rayleighs_quotient_predicts(cylinder):
    """Masses lumped on the end rings (the axle boxes' option): the mass grows by exactly what was added, and
    each mode's frequency is the Rayleigh quotient of the unloaded mode shape with the loaded mass matrix,
    omega^2 = phi^T K phi / phi^T (M + dM) phi, to within the error of the shape (second order)."""
    box = 2.0                                     # kg per end, 0.5 % of the cylinder's 400 kg
    loaded = free_modes(cylinder_mesh(2.0, 0.18, maxh=0.05), {"axle": STEEL}, 8, lumped=[(1.0, 0.09, box),
                                                                                          (-1.0, 0.09, box)])
    assert loaded.mass - cylinder.mass == pytest.approx(2 * box, rel=1e-9)
    # x (and z) inertia about the centre: the ring's points at |y| = 1 m and radius 0.09 m
    assert loaded.inertia[0] - cylinder.inertia[0] == pytest.approx(2 * box * (1.0 + 0.09**2 / 2), rel=1e-3)
    assert loaded.inertia[1] - cylinder.inertia[1] == pytest.approx(2 * box * 0.09**2, rel=1e-6)   # spin axis
    np.testing.assert_array_equal(loaded.fem.GetNodePositionsAsArray(), cylinder.fem.GetNodePositionsAsArray())
    m0, m1 = cylinder.fem.massMatrix, loaded.fem.massMatrix       # the same mesh, node for node
    dm = m1 - m0
    assert dm.nnz > 0 and abs(dm.sum() - 3 * 2 * box) < 1e-9     # x, y and z of every ring node
    phi = np.asarray(cylinder.fem.modeBasis["matrix"])
    ratio = np.einsum("ij,ij->j", phi, dm @ phi) / np.einsum("ij,ij->j", phi, m0 @ phi)
    predicted = cylinder.frequencies / np.sqrt(1.0 + ratio)
    shift = cylinder.frequencies - loaded.frequencies
    assert np.all(shift[ratio > 1e-4] > 0)        # added mass only lowers the modes that move the ends
    # 2 kg at each end lower the first bending pair by 1.9 %; the change of the shapes leaves at most 5 % of
    # each mode's shift unexplained (2e-4 of the frequency for the first pair, 6e-4 for the third bending)
    np.testing.assert_allclose(loaded.frequencies, predicted, rtol=1e-3)
    moved = ratio > 1e-4
    error = np.abs(loaded.frequencies / predicted - 1)[moved]
    assert np.all(error < 0.05 * (shift / cylinder.frequencies)[moved])
    # and the bending modes, whose ends swing most, move by more than 0.3 %
    bending = [k for k, label in enumerate(cylinder.labels) if "bending" in label]
    assert min(shift[bending] / cylinder.frequencies[bending]) > 3e-3
