"""The batched tiling solver (networks.tiling_solver) against the general specimen solver."""

import warnings

import numpy as np
import pytest

from trussdesign.networks import (
    EDGES,
    RESULT_FIELDS,
    SPACING,
    Z_GROUPS,
    SpecimenError,
    SpecimenWarning,
    random_designs,
    specimen_properties,
    specimen_test,
    tile,
    tile_candidates,
    validity,
)
from trussdesign.networks.network import FLIPS, tile_sources
from trussdesign.networks.tiling_solver import TilingSolver, tiling_solver


@pytest.fixture(scope="module")
def designs():
    rng = np.random.default_rng(11)
    return np.concatenate([random_designs(rng, e, 2) for e in Z_GROUPS.values()])


def _placed_unique(design, D1, D2):
    """The tiling's struts by the definition (every cell's struts placed, duplicates merged)."""
    from trussdesign.networks.network import _place

    e = _place(EDGES[np.asarray(design, bool)], D1, D2)
    n = (3 * D1 + 1) * (3 * D2 + 1)
    return np.column_stack(np.divmod(np.unique(e[:, 0] * n + e[:, 1]), n))


def test_tile_is_the_candidates_of_its_cell_struts(designs):
    for D1, D2 in ((1, 1), (2, 3), (5, 4), (20, 20)):
        cand, source = tile_candidates(D1, D2)
        assert cand.shape == (len(source), 2) and source.min() == 0 and source.max() == 41
        for d in designs[:4]:
            np.testing.assert_array_equal(tile(d, D1, D2, flip="mirror").edges,
                                          _placed_unique(d, D1, D2))  # fmt: skip
        # a strut of the full tiling shared by two cells is counted once
        assert len(cand) < 42 * D1 * D2 or D1 * D2 == 1


@pytest.mark.parametrize("method", TilingSolver.METHODS)
def test_batched_tilings_equal_the_general_solver(designs, method):
    """Every read-out and peak stress of even, odd and mixed sizes, strips of one and many
    rows, to 1e-10 of specimen_test (whose own mirror reduction is tested against the full
    solve in test_randomnet)."""
    for (D1, D2), rows in (((2, 2), slice(0, 4)), ((3, 2), slice(4, 7)), ((2, 5), slice(7, 10)),
                           ((3, 3), slice(0, 3)), ((1, 4), slice(3, 6)), ((6, 1), slice(6, 9)),
                           ((4, 6), slice(0, 2)), ((7, 4), slice(2, 4))):  # fmt: skip
        got = TilingSolver(D1, D2, method).properties(designs[rows])
        if D1 > D2:  # solved as the transposed tiling; and as it is
            wide = TilingSolver(D1, D2, method, orient=False).properties(designs[rows])
            for k in RESULT_FIELDS:
                np.testing.assert_allclose(wide[k], got[k], rtol=1e-10, atol=1e-13)
        for b, d in enumerate(designs[rows]):
            ref = specimen_test(tile(d, D1, D2))
            for k in RESULT_FIELDS:
                assert got[k][b] == pytest.approx(getattr(ref, k), rel=1e-10, abs=1e-13), (
                    D1, D2, k)  # fmt: skip


@pytest.mark.parametrize("flip", [f for f in FLIPS if f != "mirror"])
def test_other_tiling_conventions_equal_the_general_solver(designs, flip):
    """Swapped, rotated and translated tilings (no mirror reduction; their neighbours share
    struts that come from two different cell struts) by both methods, even, odd and wide
    sizes (a wide one solved as the transposed tiling), to 1e-10 of specimen_test."""
    for (D1, D2), rows in (((2, 2), slice(0, 3)), ((3, 2), slice(3, 5)), ((2, 5), slice(5, 7)),
                           ((4, 4), slice(7, 9)), ((6, 3), slice(0, 2))):  # fmt: skip
        for method in TilingSolver.METHODS:
            got = TilingSolver(D1, D2, method, flip=flip).properties(designs[rows])
            for b, d in enumerate(designs[rows]):
                ref = specimen_test(tile(d, D1, D2, flip=flip))
                for k in RESULT_FIELDS:
                    assert got[k][b] == pytest.approx(getattr(ref, k), rel=1e-10, abs=1e-13), (
                        flip, method, D1, D2, k)  # fmt: skip
    # the conventions differ (a shared strut from two cell struts), and the entry point routes
    cand, _ = tile_candidates(4, 4)
    src = tile_sources(4, 4, flip)
    assert src.shape == (len(cand), 2) and (src[:, 0] != src[:, 1]).any()
    assert (tile_sources(4, 4, "mirror")[:, 0] == tile_sources(4, 4, "mirror")[:, 1]).all()
    got = specimen_properties(designs[:2], 4, 2, flip=flip)
    ref = specimen_test(tile(designs[1], 4, 2, flip=flip))
    assert got["nu12"][1] == pytest.approx(ref.nu12, rel=1e-10)
    with pytest.raises(ValueError, match="flip must be one of"):
        TilingSolver(2, 2, flip="shifted")


def test_other_parameters_and_readouts_reach_the_solver(designs):
    kw = {"readout": "two-edge", "beam": "euler-bernoulli", "strain": 0.02, "t": 1.5}
    got = specimen_properties(designs[:3], 4, 2, **kw)
    for b, d in enumerate(designs[:3]):
        ref = specimen_test(tile(d, 4, 2), **kw)
        assert got["nu12"][b] == pytest.approx(ref.nu12_two_edge, rel=1e-10)
        assert got["E22_rel"][b] == pytest.approx(ref.E22_rel, rel=1e-10)
    sparse = specimen_properties(designs[:3], 4, 2, method="sparse", **kw)
    np.testing.assert_allclose(sparse["nu21"], got["nu21"], rtol=1e-10)
    with pytest.raises(ValueError, match="method must be one of"):
        TilingSolver(2, 2, method="dense")
    with pytest.raises(TypeError, match="unknown parameter"):
        TilingSolver(2, 2, stiffness=3)
    with pytest.raises(ValueError, match="a design has 42 bits"):
        tiling_solver(2, 2).properties(np.ones((2, 41)))
    assert tiling_solver(2, 2) is tiling_solver(2, 2)


def test_square_grid_closed_form():
    """Horizontal and vertical struts only: the horizontal lines carry the load alone (every
    column of nodes moves as one), so E11 / E_b = (3 D2 + 1) t / (3 D2 s) and nu = 0."""
    grid = np.zeros(42, bool)
    grid[:24] = True
    for D1, D2 in ((4, 4), (3, 5), (2, 1)):
        r = tiling_solver(D1, D2).properties(grid[None])
        assert r["E11_rel"][0] == pytest.approx((3 * D2 + 1) * 1.0 / (3 * D2 * SPACING), rel=1e-12)
        assert r["E22_rel"][0] == pytest.approx((3 * D1 + 1) * 1.0 / (3 * D1 * SPACING), rel=1e-12)
        assert abs(r["nu12"][0]) < 1e-12 and abs(r["nu21"][0]) < 1e-12


def test_invalid_designs_go_through_the_general_solver(designs):
    """A design that leaves a node out is not on the fast path: it gets specimen_test's result
    (and its warnings and errors)."""
    full = np.ones(42, bool)
    holed = full & ~(EDGES == 5).any(axis=1)  # node 5 = (1, 1) left out, the rest connected
    assert not validity(holed[None])[0] and validity(full[None])[0]
    ref = specimen_test(tile(holed, 2, 3))
    assert not ref.errors
    got = specimen_properties(np.stack([full, holed, designs[0]]), 2, 3)
    for k in RESULT_FIELDS:
        assert got[k][1] == pytest.approx(getattr(ref, k), rel=1e-12, abs=1e-15), k
    assert got["E11_rel"][2] == pytest.approx(specimen_test(tile(designs[0], 2, 3)).E11_rel,
                                              rel=1e-10)  # fmt: skip
    # a floating piece (strut 5-6 inside a ring of boundary struts) warns as in specimen_test
    ring = np.zeros(42, bool)
    ring[[0, 1, 2, 9, 10, 11, 12, 13, 14, 21, 22, 23, 4]] = True
    with pytest.warns(SpecimenWarning, match="not connected to a gripped edge were dropped"):
        r = specimen_properties(ring[None], 2, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert r["E11_rel"][0] == pytest.approx(specimen_test(tile(ring, 2, 2)).E11_rel,
                                                rel=1e-12)  # fmt: skip
    bad = np.zeros((1, 42), bool)
    bad[0, :3] = True  # one row of horizontal struts: no strut reaches the top or bottom
    with pytest.raises(SpecimenError, match="design 0 at 2x2"):
        specimen_properties(bad, 2, 2, flip="mirror")


@pytest.mark.parametrize("D1,D2", [(2, 2), (4, 2), (2, 6)])
def test_two_edge_all_keeps_the_free_share_of_a_tiling_edge(designs, D1, D2):
    """On a tiling edge of D cells, 3D - 1 of the 3D + 1 nodes are free (the two corners are
    gripped): the two-edge reading over all nodes is (3D - 1) / (3D + 1) of the two-edge one
    (D along the edge the strain is read on: D1 for nu12's top edge, D2 for nu21's)."""
    got = specimen_properties(designs[:4], D1, D2)
    for nu, D in (("nu12", D1), ("nu21", D2)):
        np.testing.assert_allclose(got[f"{nu}_two_edge_all"],
                                   (3 * D - 1) / (3 * D + 1) * got[f"{nu}_two_edge"],
                                   rtol=1e-10, atol=1e-14)  # fmt: skip


def test_other_tiling_conventions_go_through_specimen_test():
    """``specimen_properties(flip=...)``: a convention other than the mirror equals
    ``specimen_test`` of ``tile(..., flip=...)``; a tiling that is not mirror-symmetric is not
    halved by the one-edge reading, so its ``paper`` and ``two-edge`` values differ by more
    than the mirror's factor."""
    from trussdesign.networks import FLIPS, random_designs, specimen_test, tile
    from trussdesign.networks.tiling_solver import specimen_properties

    d = random_designs(np.random.default_rng(2), 24, 3)
    for flip in FLIPS[1:]:
        got = specimen_properties(d, 2, 4, flip=flip)
        for k, one in enumerate(d):
            want = specimen_test(tile(one, 2, 4, flip=flip)).to_record()
            for f in ("E11_rel", "nu12", "nu21_two_edge"):
                assert got[f][k] == pytest.approx(want[f], rel=1e-12, abs=1e-14)
    mirror = specimen_properties(d, 2, 2, flip="mirror")
    np.testing.assert_allclose(mirror["nu12_paper_free"], 0.5 * mirror["nu12_two_edge"],
                               rtol=1e-9)  # fmt: skip
    turned = specimen_properties(d, 2, 2, flip="translate")
    assert not np.allclose(turned["nu12_paper_free"], 0.5 * turned["nu12_two_edge"], rtol=1e-3)
