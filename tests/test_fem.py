"""Periodic homogenization: closed-form limits, invariances, path agreement, mechanisms."""

import numpy as np
import pytest

from trussdesign.core import elasticity as el
from trussdesign.core.homogenize import MechanismError, MechanismWarning, homogenize
from trussdesign.core.lattice import LatticeError, PeriodicLattice, cubic_lattice
from trussdesign.core.validation import affine_stiffness, density_scaling, fit_power_law
from trussdesign.trusses import DisconnectedTrussError, Truss, elementary, random_trusses


def test_simple_cubic_axial_stiffness_is_exact():
    for rho in (1e-3, 0.15):
        C = homogenize(elementary("sc"), relative_density=rho).C
        assert C[0, 0] == pytest.approx(rho / 3, rel=1e-12)
        assert abs(C[0, 1]) < 1e-14


def test_octet_approaches_affine_stretch_limit():
    t = elementary("octet")
    for rho, tol in ((1e-4, 2e-3), (1e-3, 2e-2)):
        res = homogenize(t, relative_density=rho)
        ref = affine_stiffness(t.to_lattice(), rho)
        np.testing.assert_allclose(res.C / rho, ref / rho, atol=tol * ref.max() / rho)
    # the affine limit itself against the closed forms, then the FE against them
    aff = affine_stiffness(t.to_lattice(), 1e-5) / 1e-5
    assert aff[0, 0] == pytest.approx(1 / 6) and aff[0, 1] == pytest.approx(1 / 12)
    assert aff[3, 3] == pytest.approx(1 / 12) and aff[0, 3] == pytest.approx(0, abs=1e-15)
    # the closed forms: C1111 = rho/6, C1122 = C2323 = rho/12
    C = homogenize(t, relative_density=1e-5).C / 1e-5
    assert C[0, 0] == pytest.approx(1 / 6, rel=1e-3) and C[0, 1] == pytest.approx(1 / 12, rel=1e-3)
    assert C[3, 3] == pytest.approx(1 / 12, rel=1e-3)


def test_bending_dominated_scalings():
    rho = np.array([1e-4, 1e-3])
    res = homogenize([elementary("bcc")] * 2 + [elementary("sc")] * 2, relative_density=1e-4)
    assert res.C.shape == (4, 6, 6)

    def slope(t, f):
        vals = [f(homogenize(t, relative_density=r).C) for r in rho]
        return np.diff(np.log(vals))[0] / np.diff(np.log(rho))[0]

    young = lambda C: el.engineering_constants(C)["E"][0]
    vals = [young(homogenize(elementary("bcc"), relative_density=r).C) for r in rho]
    assert fit_power_law(rho, vals)[0] == pytest.approx(2.0, abs=0.01)
    assert slope(elementary("bcc"), young) == pytest.approx(2.0, abs=0.01)
    assert slope(elementary("sc"), lambda C: C[3, 3]) == pytest.approx(2.0, abs=0.01)
    assert slope(elementary("octet"), young) == pytest.approx(1.0, abs=0.01)


def test_density_scaling_slopes_and_references():
    rho = np.array([1e-4, 1e-3, 0.1])
    lats = {n: elementary(n).to_lattice() for n in ("sc", "bcc", "octet")}
    series, slopes = density_scaling(lats, rho, fit_below=1e-3)
    assert list(slopes) == [f"{n}_{k}" for n in lats for k in ("C11", "C44", "E1")]
    # stretching: slope 1 (sc along its struts, the octet); bending: slope 2
    assert slopes["sc_C11"] == pytest.approx(1.0, abs=1e-6)
    assert slopes["octet_E1"] == pytest.approx(1.0, abs=0.01)
    assert slopes["sc_C44"] == pytest.approx(2.0, abs=0.01)
    assert slopes["bcc_E1"] == pytest.approx(2.0, abs=0.01)
    sc_c44, oct_c11 = series["C44"][0], series["C11"][2]
    assert sc_c44["label"] == "sc" and sc_c44["reference"] is None  # the affine shear is 0
    np.testing.assert_allclose(oct_c11["reference"], rho / 6)  # C1111 = rho / 6
    assert all(s["reference"] is None for s in series["E1"])
    with pytest.raises(ValueError, match="fit_below"):
        density_scaling(lats, rho, fit_below=1e-4)


@pytest.mark.parametrize("name", ["sc", "bcc", "octet", "sc_2x2x2", "bcc_2x2x2", "octet_2x2x2"])
def test_cubic_symmetry_and_tessellation_invariance(name):
    C = homogenize(elementary(name)).C
    d = np.diag(C)
    np.testing.assert_allclose(d[:3], d[0], rtol=1e-12)
    np.testing.assert_allclose(d[3:], d[3], rtol=1e-12)
    np.testing.assert_allclose([C[0, 1], C[0, 2], C[1, 2]], C[0, 1], rtol=1e-12)
    base = name.split("_")[0]
    np.testing.assert_allclose(C, homogenize(elementary(base)).C, rtol=1e-10, atol=1e-14)


def test_textbook_cubic_lattices_match_octant_versions():
    for name in ("sc", "bcc", "octet"):
        a = homogenize(cubic_lattice(name)).C
        b = homogenize(elementary(name)).C
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-13 * np.abs(b).max())


def test_octant_path_equals_general_path_and_batch_equals_single():
    trusses = random_trusses(seed=11, count=12)
    batch = homogenize(trusses)
    for k, t in enumerate(trusses):
        general = homogenize(t.to_lattice())
        single = homogenize(t)
        scale = np.abs(general.C).max()
        np.testing.assert_allclose(batch.C[k], general.C, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(batch.C[k], single.C, rtol=0, atol=1e-12 * scale)
        assert batch.radius[k] == pytest.approx(general.radius, rel=1e-12)
    C = batch.C
    np.testing.assert_allclose(C, np.swapaxes(C, 1, 2), atol=1e-16)
    assert (np.linalg.eigvalsh(C)[:, 0] > 0).all() and not batch.mechanism.any()
    # orthotropic: the octant reduction cannot couple normal and shear strains
    assert np.abs(C[:, :3, 3:]).max() == 0 and np.abs(C[:, 3, 4:]).max() == 0


def test_general_path_invariances():
    rng = np.random.default_rng(5)
    lat = random_trusses(seed=2, count=1)[0].to_lattice()
    C = homogenize(lat).C
    scale = np.abs(C).max()
    shifted = lat.translated(rng.normal(size=3))
    np.testing.assert_allclose(homogenize(shifted).C, C, atol=1e-10 * scale)
    perm = rng.permutation(len(lat.nodes))
    np.testing.assert_allclose(homogenize(lat.relabelled(perm)).C, C, atol=1e-10 * scale)
    # non-orthogonal cell description of the same simple cubic lattice
    sc = cubic_lattice("sc")
    skew = PeriodicLattice(
        [[1, 0, 0], [1, 1, 0], [0, 0, 1]],
        [[0, 0, 0]],
        [[0, 0], [0, 0], [0, 0]],
        [[1, 0, 0], [-1, 1, 0], [0, 0, 1]],
    )
    np.testing.assert_allclose(homogenize(skew).C, homogenize(sc).C, atol=1e-14)


def test_splitting_a_strut_changes_nothing():
    sc = cubic_lattice("sc")
    split = PeriodicLattice(
        np.eye(3),
        [[0, 0, 0], [0.37, 0, 0]],
        [[0, 1], [1, 0], [0, 0], [0, 0]],
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
    )
    for beam in ("timoshenko", "euler-bernoulli"):
        a, b = homogenize(sc, beam=beam), homogenize(split, beam=beam)
        np.testing.assert_allclose(a.C, b.C, rtol=1e-12, atol=1e-15)
        assert a.radius == pytest.approx(b.radius)


def test_duplicate_periodic_images_count_once():
    sc = cubic_lattice("sc")
    images = [[1, 0, 0], [0, 1, 0], [0, 0, 1], [-1, 0, 0]]
    dup = PeriodicLattice(sc.cell, sc.nodes, [[0, 0]] * 4, images)
    np.testing.assert_allclose(homogenize(dup).C, homogenize(sc).C)


def test_timoshenko_approaches_euler_bernoulli_for_slender_struts():
    t = elementary("bcc")
    for rho, lo, hi in ((1e-4, 0.0, 1e-3), (0.15, 0.02, 0.5)):
        ti = homogenize(t, relative_density=rho).C
        eb = homogenize(t, relative_density=rho, beam="euler-bernoulli").C
        e_ti, e_eb = (el.engineering_constants(c)["E"][0] for c in (ti, eb))
        assert lo <= (e_eb - e_ti) / e_eb <= hi  # shear makes struts softer


def test_mechanisms_are_flagged_never_silent():
    ring = Truss.from_edges([(0, 1), (1, 2), (2, 3), (3, 8), (8, 7), (7, 6), (6, 5), (5, 0)])
    assert not ring.spans_cell()  # a layer in z = 0: no stiffness along z
    with pytest.warns(MechanismWarning):
        res = homogenize(ring)
    assert res.mechanism and abs(res.C[2, 2]) < 1e-12 and res.C[0, 0] > 1e-3
    with pytest.raises(MechanismError):
        homogenize(ring, on_mechanism="raise")
    rods = PeriodicLattice(np.eye(3), [[0, 0, 0]], [[0, 0]], [[0, 0, 1]])
    with pytest.warns(MechanismWarning):
        res = homogenize(rods)
    assert res.mechanism and res.C[2, 2] == pytest.approx(0.15, rel=1e-9)
    mixed = homogenize([elementary("sc"), ring], on_mechanism="ignore")
    assert mixed.mechanism.tolist() == [False, True]


def test_disconnected_inputs_are_errors():
    with pytest.raises(DisconnectedTrussError, match="disconnected"):
        homogenize(Truss.from_edges([(0, 13), (13, 26), (2, 4), (4, 6)]))
    two = PeriodicLattice(
        np.eye(3), [[0, 0, 0], [0.5, 0.5, 0.5]], [[0, 0], [1, 1]], [[1, 0, 0], [0, 1, 0]]
    )
    with pytest.raises(LatticeError, match="disconnected"):
        homogenize(two)
    with pytest.raises(LatticeError, match="node 5"):
        PeriodicLattice(np.eye(3), [[0, 0, 0]], [[0, 5]], [[0, 0, 0]])
    with pytest.raises(ValueError, match="relative_density"):
        homogenize(elementary("sc"), relative_density=1.5)


def test_one_strut_radius_for_every_caller():
    """The radius of a density is one formula: r = sqrt(rho V / (pi L)); the FE, the octant
    truss (plots, STL) and the general lattice all give it."""
    from trussdesign.core.lattice import strut_radius

    assert strut_radius(0.1, 2.0, 3.0) == pytest.approx(np.sqrt(0.1 * 3.0 / (np.pi * 2.0)))
    for t in [elementary(n) for n in ("sc", "bcc", "octet_2x2x2")] + random_trusses(4, 5):
        r = homogenize(t, relative_density=0.12).radius
        assert t.radius_for_density(0.12) == pytest.approx(r, rel=1e-14)
        assert t.to_lattice().radius_for_density(0.12) == pytest.approx(r, rel=1e-12)


def test_batched_solves_agree_across_backends(monkeypatch):
    """LAPACK, numpy and torch (when installed) give the same stiffness; a non-SPD matrix is
    flagged by each; the thread policy restores the caller's settings."""
    from threadpoolctl import threadpool_info

    from trussdesign.core.linalg import cholesky_solve, fe_threads

    trusses = random_trusses(seed=7, count=12)
    backends = ["lapack", "numpy", "auto"]
    try:
        import torch  # noqa: F401

        backends.append("torch")
    except ImportError:
        pass
    C = {}
    for backend in backends:
        monkeypatch.setenv("TRUSSDESIGN_LINALG", backend)
        C[backend] = homogenize(trusses).C
    # a lone body diagonal (the octant of bcc): its shear systems have no free DOF at all
    diag = Truss.from_positions([[0, 0, 0], [1, 1, 1]], [[0, 1]])
    general = homogenize(diag.to_lattice()).C
    for backend in backends:
        monkeypatch.setenv("TRUSSDESIGN_LINALG", backend)
        r = homogenize(diag)
        assert not r.mechanism
        np.testing.assert_allclose(r.C, general, rtol=1e-10, atol=1e-14)
    for backend in backends:
        np.testing.assert_allclose(C[backend], C["lapack"], rtol=1e-12,
                                   atol=1e-15 * np.abs(C["lapack"]).max())  # fmt: skip
    K = np.stack([np.eye(3) * 2, -np.eye(3), np.diag([1.0, 2.0, 3.0])])
    B = np.ones((3, 3, 1))
    before = [p["num_threads"] for p in threadpool_info()]
    with fe_threads(1):
        assert all(p["num_threads"] == 1 for p in threadpool_info())
    assert [p["num_threads"] for p in threadpool_info()] == before
    for backend in backends:
        X, ok = cholesky_solve(K, B, backend)
        assert ok.tolist() == [True, False, True]
        np.testing.assert_allclose(X[2, :, 0], [1, 0.5, 1 / 3])
        assert (X[1] == 0).all()
    with pytest.raises(ValueError, match="backend"):
        cholesky_solve(K, B, "cuda-magic")


def test_inputs_stay_the_callers_own():
    """Constructing a lattice or truss does not make the caller's arrays read-only."""
    nodes = np.zeros((1, 3))
    cell = np.eye(3)
    PeriodicLattice(cell, nodes, [[0, 0]] * 3, np.eye(3, dtype=int))
    assert nodes.flags.writeable and cell.flags.writeable
    t = elementary("bcc")
    off = np.zeros((27, 3))
    A = t.adjacency.astype(np.int8)
    Truss(A, off)
    assert off.flags.writeable and A.flags.writeable


def test_unknown_structures_and_beam_names_are_errors():
    with pytest.raises(TypeError, match="expected PeriodicLattice or Truss"):
        homogenize([elementary("sc"), "not a lattice"])
    with pytest.raises(ValueError, match="beam must be one of"):
        homogenize(elementary("sc"), beam="rubber")


def test_doubled_mirror_struts_closed_forms():
    """mirror_struts="doubled": a strut in k mirror/cell planes counts as 2^k coincident beams
    at full length. Simple cubic (every strut in two planes) keeps E11 = rho/3 exactly at half
    the radius; BCC (no strut in a plane) is unchanged; the octet (every strut in one plane) is
    twice the merged lattice at half the density (C is linear in the strut count at a fixed
    radius); a mixed lattice gets the radius of its full strut length."""
    rho = 0.15
    sc = elementary("sc")
    m, d = (homogenize(sc, rho, mirror_struts=s) for s in ("merged", "doubled"))
    assert m.C[0, 0] == pytest.approx(rho / 3, rel=1e-12)
    assert d.C[0, 0] == pytest.approx(rho / 3, rel=1e-12)
    assert d.radius == pytest.approx(m.radius / 2, rel=1e-12)
    assert d.C[3, 3] < m.C[3, 3]  # thinner struts bend less stiffly
    bcc = elementary("bcc")
    np.testing.assert_allclose(homogenize(bcc, rho, mirror_struts="doubled").C,
                               homogenize(bcc, rho).C, rtol=1e-12, atol=1e-15)  # fmt: skip
    octet = elementary("octet")
    assert set(octet.strut_weights) == {0.5}
    doubled = homogenize(octet, rho, mirror_struts="doubled").C
    np.testing.assert_allclose(doubled, 2 * homogenize(octet, rho / 2).C, rtol=1e-10, atol=1e-15)
    mixed = elementary("octet_2x2x2")
    L, w = mixed.strut_lengths, mixed.strut_weights
    assert set(w) == {0.5, 1.0}
    for mode, length in (("merged", (w * L).sum()), ("doubled", L.sum())):
        r = homogenize(mixed, rho, mirror_struts=mode).radius
        assert r == pytest.approx(np.sqrt(rho / (np.pi * length)), rel=1e-12)


def test_doubled_mirror_struts_need_a_mirrored_structure():
    with pytest.raises(ValueError, match="PeriodicLattice lists its own struts"):
        homogenize(cubic_lattice("sc"), mirror_struts="doubled")
    with pytest.raises(ValueError, match="mirror_struts must be one of"):
        homogenize(elementary("sc"), mirror_struts="twice")


def test_octant_affine_stiffness_is_the_cells_and_caps_the_fe():
    """the batched octant form equals the mirrored cell's stretch-only stiffness (merged
    count), pins the elementary lattices' closed forms, and the beam FE stays below it up to
    its bending (both strut counts)"""
    from trussdesign.trusses.fem import octant_affine_stiffness

    rho = 0.15
    ts = random_trusses(3, 200)
    B = octant_affine_stiffness(ts, rho)
    for t, b in zip(ts[:20], B[:20], strict=True):
        np.testing.assert_allclose(b, affine_stiffness(t.to_lattice(), rho), atol=1e-12)
    for name, (c11, c12, c44) in {"sc": (1 / 3, 0, 0), "octet": (1 / 6, 1 / 12, 1 / 12),
                                  "bcc": (1 / 9, 1 / 9, 1 / 9)}.items():  # fmt: skip
        b = octant_affine_stiffness(elementary(name), rho) / rho
        assert b[0, 0] == pytest.approx(c11) and b[0, 1] == pytest.approx(c12, abs=1e-15)
        assert b[3, 3] == pytest.approx(c44, abs=1e-15) and b[0, 3] == 0
    for ms in ("merged", "doubled"):
        B = octant_affine_stiffness(ts, rho, mirror_struts=ms)
        C = homogenize(ts, relative_density=rho, mirror_struts=ms, on_mechanism="ignore").C
        excess = np.linalg.eigvalsh(C - B)[:, -1] / np.abs(B).max(axis=(1, 2))
        assert excess.max() < 5e-3  # bending adds at most this much
        E22 = 1 / np.linalg.inv(C)[:, 1, 1]
        assert (E22 <= B[:, 1, 1] * (1 + 5e-3)).all()
    with pytest.raises(ValueError, match="mirror_struts"):
        octant_affine_stiffness(ts[:1], rho, mirror_struts="once")


def test_column_trusses_reach_their_aligned_share():
    """a column truss's E22 by FE is rho times its columns' share of the weighted strut
    volume; the stiffest by hand: 5 columns on an L joined by 4 struts of half length under
    the doubled count (5 / (5 + 2)); under the merged count 8 columns (3 on cell edges at
    1/4, 4 in a face at 1/2, the body's at 1: 3.75) joined in the cell plane y = 0 (6 edge
    joints of 1/8, one face joint of 1/4: 1.0), 15/19"""
    from trussdesign.trusses.columns import column_truss, stiffest_columns
    from trussdesign.trusses.fem import octant_affine_stiffness

    rho = 0.15
    best = {}
    for ms in ("merged", "doubled"):
        rows = stiffest_columns(axis=1, mirror_struts=ms)
        assert [r["columns"] for r in rows] == list(range(1, 10))
        ts = [r["truss"] for r in rows]
        h = homogenize(ts, relative_density=rho, mirror_struts=ms, on_mechanism="raise")
        E22 = 1 / np.linalg.inv(h.C)[:, 1, 1]
        share = np.array([r["share"] for r in rows])
        np.testing.assert_allclose(E22, rho * share, rtol=1e-9)
        B = octant_affine_stiffness(ts, rho, mirror_struts=ms)
        np.testing.assert_allclose(B[:, 1, 1], rho * share, rtol=1e-12)
        best[ms] = rows[int(np.argmax(share))]
    assert best["doubled"]["columns"] == 5 and best["doubled"]["share"] == pytest.approx(5 / 7)
    assert best["merged"]["columns"] == 8 and best["merged"]["share"] == pytest.approx(15 / 19)
    assert best["merged"]["layer"] == 0.0
    # along x, the same by symmetry
    x = stiffest_columns(axis=0, mirror_struts="doubled")
    assert max(r["share"] for r in x) == pytest.approx(5 / 7)
    with pytest.raises(ValueError, match="neighbouring"):
        column_truss([(0, 0)], [((0, 0), (1, 0))])
    with pytest.raises(ValueError, match="0, 0.5 or 1"):
        column_truss([(0.25, 0)], [])
