"""The octant representation: numbering, elementary lattices, conversions, validity, mirroring."""

from pathlib import Path

import numpy as np
import pytest

from trussdesign.trusses import (
    ELEMENTARY_LATTICES,
    FEATURE_INDEX,
    NODE_TYPE,
    NODES,
    CoincidentNodesError,
    CrossingStrutsError,
    DanglingNodeError,
    DisconnectedTrussError,
    OffsetRangeError,
    StrutTooLongError,
    Truss,
    elementary,
    random_truss,
)

REF = Path(__file__).parent / "reference" / "zheng2023"  # copied from shared/ (MIT licence)


def test_node_numbering_matches_the_authors():
    ref = np.loadtxt(REF / "nodes_init.csv", delimiter=",")
    np.testing.assert_array_equal(NODES, ref)
    counts = {t: NODE_TYPE.count(t) for t in ("vertex", "edge", "face", "body")}
    assert counts == {"vertex": 8, "edge": 12, "face": 6, "body": 1}
    assert NODE_TYPE[13] == "body" and len(FEATURE_INDEX) == 27


@pytest.mark.parametrize(
    "ours,theirs",
    [("sc", "sc_A"), ("sc_2x2x2", "sc_A_S"), ("bcc", "bcc_A_S"), ("octet", "fcc_A_S")],
)
def test_elementary_lattices_equal_reference_adjacency(ours, theirs):
    ref = np.loadtxt(REF / "base_lattices" / f"{theirs}.csv", delimiter=",")
    np.testing.assert_array_equal(elementary(ours).adjacency.astype(int), ref.astype(int))


def test_all_elementary_lattices_are_valid_and_span():
    counts = {"sc": 6, "sc_2x2x2": 24, "bcc": 2, "bcc_2x2x2": 8, "octet": 12, "octet_2x2x2": 36}
    for name, n in counts.items():
        t = elementary(name)
        assert t.n_struts == n and t.is_valid and t.spans_cell(), name
    assert set(counts) == set(ELEMENTARY_LATTICES)


def test_mirrored_lattice_counts_each_strut_once():
    # octet: 6 face diagonals (12 half struts) in the octant -> 48 half struts in [-1,1]^3
    for name, struts in {"sc": 12, "bcc": 16, "octet": 48, "octet_2x2x2": 192}.items():
        t = elementary(name)
        lat = t.to_lattice()
        assert len(lat.edges) == struts
        P = t.positions[t.edges]
        L = np.linalg.norm(P[:, 1] - P[:, 0], axis=1)
        assert lat.strut_lengths.sum() == pytest.approx(8 * (t.strut_weights * L).sum())
        assert lat.periodic_rank() == 3


def test_conversions_round_trip():
    rng = np.random.default_rng(3)
    t = random_truss(rng, 25)
    t2 = Truss.from_vectors(t.adjacency_vector, t.node_features)
    np.testing.assert_array_equal(t2.adjacency, t.adjacency)
    np.testing.assert_allclose(t2.offsets, t.offsets)
    assert t.adjacency_vector.shape == (378,)
    d = t.to_dict()["octant"]
    t3 = Truss.from_positions(d["nodes"], d["edges"])
    np.testing.assert_array_equal(t3.adjacency, t.adjacency)
    np.testing.assert_allclose(t3.positions[t.used], t.positions[t.used])
    assert t.key() == t3.key()


def test_from_positions_assigns_node_types():
    t = Truss.from_positions([[0, 0, 0], [0.3, 0, 0], [0.2, 0.7, 0.4]], [[0, 1], [1, 2], [2, 0]])
    assert t.used[[0, 1, 13]].all() and t.offsets[1, 0] == pytest.approx(-0.2)
    assert t.offsets[13] == pytest.approx([-0.3, 0.2, -0.1])


def test_validity_errors_name_the_problem():
    with pytest.raises(DisconnectedTrussError, match="2 connected components"):
        Truss.from_edges([(0, 13), (13, 26), (2, 4), (4, 6)]).validate()
    with pytest.raises(StrutTooLongError, match="sqrt"):
        Truss.from_edges([(0, 13), (13, 26), (0, 26)]).validate()
    with pytest.raises(DanglingNodeError, match="node 13"):
        Truss.from_edges([(0, 1), (1, 2), (13, 2)]).validate()
    with pytest.raises(OffsetRangeError, match="outside"):
        Truss.from_edges([(0, 13)], np.where(NODES == 0.5, 0.7, 0.0))
    with pytest.raises(OffsetRangeError, match="fixed axis"):
        off = np.zeros((27, 3))
        off[0, 0] = 0.1
        Truss.from_edges([(0, 13)], off)
    off = np.zeros((27, 3))
    off[1, 0] = -0.5  # edge node 1 pushed onto vertex 0
    with pytest.raises(CoincidentNodesError, match="coincide"):
        Truss.from_edges([(0, 1), (1, 2), (0, 5)], off).validate()
    # (0,0,0)-(.5,.5,0) and (.5,0,0)-(0,.5,0) cross at (.25,.25,0)
    probs = Truss.from_edges([(0, 4), (1, 5), (0, 1), (4, 5)]).problems()
    cross = [p for p in probs if isinstance(p, CrossingStrutsError)]
    assert cross and "struts 0-4 and 1-5 cross" in str(cross[0])
    probs = Truss.from_edges([(0, 1), (0, 2), (1, 2)]).problems()
    assert any(isinstance(p, CrossingStrutsError) for p in probs)  # collinear overlap


def test_dangling_counts_mirror_images():
    # node 8 has one strut in the octant, but its mirror image continues it through z = 0
    t = elementary("sc")
    assert t.adjacency[8].sum() == 1 and t.full_degrees()[8] == 2


def test_bad_arrays_are_errors():
    with pytest.raises(ValueError, match="27x27"):
        Truss(np.zeros((5, 5)))
    with pytest.raises(ValueError, match="symmetric"):
        A = np.zeros((27, 27), int)
        A[0, 1] = 1
        Truss(A)
    with pytest.raises(ValueError, match="nodes are 0..26"):
        Truss.from_edges([(0, 27)])


def test_full_degree_formula_matches_mirrored_lattice():
    from trussdesign.trusses import ELEMENTARY_LATTICES, random_trusses

    trusses = [elementary(n) for n in ELEMENTARY_LATTICES] + random_trusses(seed=4, count=20)
    for t in trusses:
        np.testing.assert_array_equal(t.full_degrees(), t._full_degrees_from_lattice())
