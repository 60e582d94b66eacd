"""The axis permutations of the octant are exact symmetries of the FE labels."""

import numpy as np
import pytest

from trussdesign.core import homogenize
from trussdesign.core.elasticity import orthotropic_components
from trussdesign.trusses import Truss, random_trusses
from trussdesign.trusses.octant import FEATURE_INDEX, TRIU
from trussdesign.trusses.symmetry import (
    PERMUTATIONS,
    gather_tables,
    node_permutation,
    permute_stiffness,
    permute_trusses,
)


def test_permutations_are_the_six_and_map_nodes_onto_nodes():
    assert len(set(PERMUTATIONS)) == 6 and PERMUTATIONS[0] == (0, 1, 2)
    for sigma in PERMUTATIONS:
        assert sorted(node_permutation(sigma)) == list(range(27))
    assert (node_permutation((0, 1, 2)) == np.arange(27)).all()
    with pytest.raises(ValueError, match="not a permutation"):
        node_permutation((0, 0, 1))


def test_permuted_truss_has_the_permuted_fe_stiffness():
    """FE of the permuted truss = the permuted FE stiffness (a non-symmetric truss with
    offsets, so that every component differs)"""
    trusses = random_trusses(seed=3, count=4)
    for t in trusses:
        S = orthotropic_components(homogenize(t).C)
        for sigma in PERMUTATIONS[1:]:
            A, off = permute_trusses(t.adjacency, t.offsets, sigma)
            S_perm = orthotropic_components(homogenize(Truss(A, off)).C)
            np.testing.assert_allclose(S_perm, permute_stiffness(S, sigma), rtol=1e-9,
                                       atol=1e-12 * np.abs(S).max())  # fmt: skip
    # the test can fail: a wrong component map (the identity) is caught
    t = trusses[0]
    S = orthotropic_components(homogenize(t).C)
    A, off = permute_trusses(t.adjacency, t.offsets, (1, 2, 0))
    S_perm = orthotropic_components(homogenize(Truss(A, off)).C)
    assert not np.allclose(S_perm, S, rtol=1e-6)


def test_gather_tables_apply_the_same_maps_to_flat_inputs():
    t = random_trusses(seed=5, count=1)[0]
    a = t.adjacency[TRIU].astype(float)
    x = t.offsets[FEATURE_INDEX[:, 0], FEATURE_INDEX[:, 1]]
    s = np.arange(9.0)
    tab = gather_tables()
    assert {k: v.shape for k, v in tab.items()} == {"a": (6, 378), "x": (6, 27), "s": (6, 9)}
    for g, sigma in enumerate(PERMUTATIONS):
        A, off = permute_trusses(t.adjacency, t.offsets, sigma)
        np.testing.assert_array_equal(a[tab["a"][g]], A[TRIU])
        np.testing.assert_array_equal(x[tab["x"][g]], off[FEATURE_INDEX[:, 0], FEATURE_INDEX[:, 1]])
        np.testing.assert_array_equal(s[tab["s"][g]], permute_stiffness(s, sigma))
