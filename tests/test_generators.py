"""The two generators of the truss design space: the paper's text and the authors' scripts
(:mod:`trussdesign.trusses.generators`); reproducible by seed, ranges, probabilities, filters."""

from collections import Counter

import numpy as np
import pytest

from trussdesign.trusses import FREE, NODES, Truss
from trussdesign.trusses import authors as au
from trussdesign.trusses import generators as gen
from trussdesign.trusses.dataset import build_dataset, load_dataset
from trussdesign.trusses.design_space import generate as paper_generate
from trussdesign.trusses.design_space import split_intersections
from trussdesign.trusses.generators import _Library
from trussdesign.trusses.octant import connected_batch, spans_cell_batch

EDGE = FREE.sum(axis=1) == 1
FACE_OR_BODY = FREE.sum(axis=1) >= 2


@pytest.fixture(scope="module")
def authors_library():
    stats = Counter()
    adj, off = au.build_library(np.random.default_rng(0), 600, stats)
    return adj, off, stats


def test_authors_library_is_connected_spanning_distinct_topologies(authors_library):
    adj, off, stats = authors_library
    assert len(adj) == stats["library"] > 50
    assert not off.any()  # topologies only: nodes at their nominal positions
    assert connected_batch(adj).all() and spans_cell_batch(adj, off).all()
    assert len(np.unique(adj.reshape(len(adj), -1), axis=0)) == len(adj)
    # no node with a single strut in the octant after the repair
    deg = adj.sum(axis=2)
    assert not (deg == 1).any()
    assert (stats["library"] + stats["library_duplicates"]
            + stats["library_rejected_disconnected_or_not_spanning"]
            + stats["library_rejected_repair_unfinished"]) == 600  # fmt: skip


def test_rewire_moves_only_listed_nodes_and_keeps_struts_short():
    rng = np.random.default_rng(3)
    for name in au.AUTHORS_STARTING:
        for _ in range(30):
            A = au.rewire(rng, name)
            if A is None:
                continue
            # every strut joins nodes within sqrt(3)/2 at nominal positions
            i, j = np.nonzero(np.triu(A, 1))
            assert (np.linalg.norm(NODES[i] - NODES[j], axis=1) <= np.sqrt(3) / 2 + 1e-9).all()
            assert not A.diagonal().any()


def test_authors_perturbation_ranges_and_probability():
    rng = np.random.default_rng(1)
    A = np.zeros((4000, 27, 27), bool)
    A[:, :, :] = True
    A[:, np.arange(27), np.arange(27)] = False
    off = au.perturb_offsets(rng, A)
    assert not off[:, ~FREE].any()
    assert np.abs(off[:, EDGE]).max() <= 0.5 and np.abs(off[:, EDGE]).max() > 0.49
    assert np.abs(off[:, FACE_OR_BODY]).max() <= 0.25 and np.abs(off[:, FACE_OR_BODY]).max() > 0.24
    moved = (off != 0).any(axis=2)[:, FREE.any(axis=1)]
    assert abs(moved.mean() - 0.5) < 0.01  # each movable node with probability 1/2
    # unused nodes never move
    assert not au.perturb_offsets(rng, np.zeros((10, 27, 27), bool)).any()


def test_authors_generate_is_reproducible_and_counts_every_candidate(authors_library):
    adj, _, _ = authors_library
    stats = Counter()
    a, pa = au.generate(np.random.default_rng(7), adj, 300, stats)
    b, pb = au.generate(np.random.default_rng(7), adj, 300)
    assert [t.key() for t in a] == [t.key() for t in b] and (pa == pb).all()
    assert len(a) == 300 == stats["kept"] and len({t.key() for t in a}) == 300
    assert stats["generated"] == (stats["kept"] + stats["duplicates"]
                                  + stats["rejected_disconnected"]
                                  + stats["rejected_not_spanning"])  # fmt: skip
    for t, (i, j) in zip(a, pa, strict=True):
        assert t.spans_cell() and t.check_connected()
        np.testing.assert_array_equal(t.adjacency, adj[i] | adj[j])  # the union of its parents
    # twenty geometries per pair: consecutive trusses share their parents in blocks
    assert len(np.unique(pa, axis=0)) <= 300 // au.PERTURBATIONS_PER_PAIR + 1


def test_authors_filters_keep_long_struts_the_paper_rejects(authors_library):
    adj, _, _ = authors_library
    ts, _ = au.generate(np.random.default_rng(2), adj, 400)
    long = [t for t in ts if any(type(p).__name__ == "StrutTooLongError" for p in t.problems())]
    assert len(long) > 100  # the scripts have no length rule (measured: most trusses)


def test_paper_generator_counts_crossings_it_cannot_split():
    stats = Counter()
    # the two diagonals of the face z = 0 cross at its centre, but the face node is in use
    # (moved off the diagonals): rejected and counted
    off = np.zeros((27, 3))
    off[4, :2] = [0.2, -0.1]
    t = Truss.from_edges([(0, 8), (2, 6), (1, 4), (4, 3)], off)
    assert len(t.crossing_pairs())
    assert split_intersections(t, stats=stats) is None
    assert stats["rejected_crossing_node_in_use"] == 1
    # the two body diagonals cross where the body node is free: split and counted
    s = split_intersections(Truss.from_edges([(0, 26), (2, 24)]), stats=stats)
    assert s is not None and stats["crossing_split"] == 1


@pytest.mark.parametrize("generator", gen.GENERATORS)
def test_both_generators_build_resumable_datasets(tmp_path, generator):
    out = tmp_path / generator
    store = build_dataset(out, 120, seed=3, shard_size=60, progress=False, generator=generator)
    assert store.meta["generator"] == generator
    assert store.meta["starting"] == list(gen.STARTING[generator])
    data = load_dataset(out)
    assert 100 <= len(data["stiffness"]) <= 120 and np.isfinite(data["stiffness"]).all()
    again = load_dataset(build_dataset(out, 120, seed=3, shard_size=60, progress=False,
                                       generator=generator).root)  # fmt: skip
    np.testing.assert_array_equal(again["key_hash"], data["key_hash"])


def test_unknown_generator_or_starting_lattice_is_named():
    with pytest.raises(ValueError, match="unknown generator 'ours'"):
        gen.library_size("ours", 10)
    with pytest.raises(ValueError, match="unknown generator 'ours'"):
        build_dataset("unused", 10, chains=3, generator="ours")
    with pytest.raises(ValueError, match="bcc_3x3x3"):
        gen.build_library("paper", np.random.default_rng(0), 3, starting=["bcc_3x3x3"])
    with pytest.raises(ValueError, match="re-wire list"):
        gen.build_library("authors", np.random.default_rng(0), 3, starting=["bcc_2x2x2"])


def test_paper_generator_through_the_registry_equals_design_space():
    adj, off = gen.build_library("paper", np.random.default_rng(0), 10)
    a, _ = gen.generate("paper", np.random.default_rng(1), adj, off, 20)
    b, _ = paper_generate(np.random.default_rng(1), _Library(adj, off), 20)
    assert [t.key() for t in a] == [t.key() for t in b]


def test_population_statistics_and_extremes_growth(tmp_path):
    from trussdesign.report import generator_table
    from trussdesign.trusses import population

    out = tmp_path / "d"
    build_dataset(out, 150, seed=1, shard_size=150, progress=False, generator="authors")
    data = load_dataset(out)
    n = len(data["E"])
    p = population.population_summary(data, np.random.default_rng(0), geometry_sample=n)
    assert p["n"] == n and p["struts_median"] == np.median(data["n_struts"])
    assert p["min_nu21"] == data["nu"][:, 3].min() == population.extremes(data)["min_nu21"]
    assert p["max_KV_over_GV"] == (data["K_V"] / data["G_V"]).max()
    # the long-strut count, against each truss's own strut lengths
    lengths = [np.linalg.norm(np.diff(t.positions[t.edges], axis=1)[:, 0], axis=1).max()
               for t in (Truss(a, o) for a, o in zip(data["adjacency"], data["offsets"],
                                                     strict=True))]  # fmt: skip
    assert p["long_strut_fraction"] == np.mean(np.array(lengths) > np.sqrt(3) / 2 + 1e-9)
    g = population.extremes_growth(data, [10, n, 10 * n], 5, np.random.default_rng(0))
    assert g["sizes"].tolist() == [10, n]  # sizes above N are dropped
    for name, v in population.extremes(data).items():
        assert g[name]["median"][1] == g[name]["p10"][1] == g[name]["p90"][1] == v
        worse = g[name]["median"][0] <= v if name.startswith("max") else g[name]["median"][0] >= v
        assert worse  # a subset never beats the whole set
    table = generator_table({"generators": {"paper": p, "authors": p}})
    assert "| max K_V/G_V |" in table and "| 14 |" in table and f"{n:,}" in table
