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


def test_authors_scripts_neighbour_pick_may_return_the_node_itself():
    """The "authors-scripts" generator: the re-wire draws from the candidates within sqrt(3)/2
    including the node (a node that draws itself gets no strut), so the same draws give fewer
    distinct topologies; without it ("authors") nothing changes (the module fixture's
    library)."""
    for k in range(27):
        assert set(au.NEIGHBOURS_AND_SELF[k]) == set(au.NEIGHBOURS[k]) | {k}
    counts = {}
    for self_pick in (False, True):
        stats = Counter()
        adj, _ = au.build_library(np.random.default_rng(0), 3000, stats, self_pick=self_pick)
        assert connected_batch(adj).all() and not adj.diagonal(axis1=1, axis2=2).any()
        counts[self_pick] = len(adj)
    assert counts[True] < counts[False]
    a, _ = gen.build_library("authors", np.random.default_rng(0), 600)
    np.testing.assert_array_equal(a, au.build_library(np.random.default_rng(0), 600)[0])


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
    # drawn: per extreme, the band, the medians, the whole set's square and the paper's star
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from trussdesign.plot import charts

    stated = {"size": 965_736, "max_E22": 0.1, "min_nu21": -1.0, "max_KV_over_GV": 50.0}
    fig = charts.extremes_growth({"authors": g}, stated, {"authors": p}, labels={"authors": "A"})
    axes = fig.axes
    assert len(axes) == 3
    for ax, name in zip(axes, population.EXTREMES, strict=True):
        median, square, star = ax.get_lines()
        np.testing.assert_allclose(median.get_ydata(), g[name]["median"])
        assert square.get_xdata()[0] == n and square.get_ydata()[0] == p[name]
        assert star.get_ydata()[0] == stated[name]
    assert "A generator: all" in axes[0].get_legend().get_texts()[1].get_text()
    plt.close(fig)
    vals = data["E"][:20]
    fig = charts.property_cloud([(vals, ["a", "b", "c"])], data["K_V"][:20], 5.0,
                                [np.zeros((4, 4, 3))] * 3, ["1", "2", "3"])  # fmt: skip
    ringed = [t for t in fig.axes[1].texts]
    assert [t.get_text() for t in ringed] == ["1", "2", "3"]
    assert ringed[1].xy == (vals[np.argmax(vals[:, 1]), 0], vals[:, 1].max())
    assert [ax.get_title() for ax in fig.axes[-3:]] == ["1", "2", "3"]
    plt.close(fig)


def _one_at_a_time(rng, library, count, stats):
    """The paper generator's loop one try at a time (the definition that the batched
    design_space.generate must reproduce exactly)."""
    from trussdesign.trusses.design_space import Distinct, rejection_reason, superpose

    kept, tries = Distinct(stats), 0
    while len(kept) < count and tries < 50 * count:
        tries += 1
        i, j = (int(v) for v in rng.integers(len(library), size=2))
        stats["generated"] += 1
        try:
            t = superpose(library[i], library[j])
        except ValueError:
            stats["rejected_invalid"] += 1
            continue
        crossed = bool(len(t.crossing_pairs()))
        if crossed:
            stats["had_intersections"] += 1
            t = split_intersections(t, stats=stats)
            if t is None:
                continue
        reason = rejection_reason(t, check_crossings=crossed)
        if reason is not None:
            stats[f"rejected_{reason}"] += 1
            continue
        kept.add(t, (i, j))
    return kept.result()


def test_batched_paper_generation_is_the_one_at_a_time_loop():
    """Same trusses (bitwise), parents, counters (in order) and final generator state, for
    counts below, at and above one batch, and with a corrupt library entry."""
    adj, off = gen.build_library("paper", np.random.default_rng([5, 0]), 30)
    off = off.copy()
    off[3, 0] = 0.9  # an entry out of range: its superpositions are rejected as invalid
    for count, batch in ((7, 512), (300, 64), (300, 512)):
        r1, r2 = np.random.default_rng([9, count]), np.random.default_rng([9, count])
        s1, s2 = Counter(), Counter()
        a, pa = _one_at_a_time(r1, _Library(adj, off), count, s1)
        b, pb = paper_generate(r2, _Library(adj, off), count, s2, batch=batch)
        assert len(a) == len(b) == count
        for x, y in zip(a, b, strict=True):
            assert np.array_equal(x.adjacency, y.adjacency)
            assert np.array_equal(x.offsets, y.offsets)
        np.testing.assert_array_equal(pa, pb)
        assert list(s1.items()) == list(s2.items())
        if count > 100:
            assert s2["rejected_invalid"] > 0 and s2["had_intersections"] > 0
        assert r1.integers(1 << 62) == r2.integers(1 << 62)


def test_batched_checks_equal_the_per_truss_checks():
    """rejection_reasons and crossing_any_batch against rejection_reason and crossing_pairs
    on superpositions and on constructed trusses failing each check."""
    from trussdesign.trusses import elementary
    from trussdesign.trusses.design_space import rejection_reason, rejection_reasons, superpose
    from trussdesign.trusses.octant import crossing_any_batch

    adj, off = gen.build_library("paper", np.random.default_rng([6, 0]), 20)
    lib = _Library(adj, off)
    rng = np.random.default_rng(2)
    ts = [superpose(lib[i], lib[j]) for i, j in rng.integers(len(adj), size=(150, 2))]
    sc = elementary("sc")
    A = sc.adjacency.copy()
    A[0, 13] = A[13, 0] = True  # the cell diagonal: longer than sqrt(3)/2
    too_long = Truss(A, sc.offsets)
    one_strut = Truss.from_edges([(0, 1)])  # dangling ends
    half = Truss.from_edges([(0, 1), (1, 4), (4, 3), (3, 0)])  # a square in one face
    ts += [too_long, one_strut, half, elementary("octet"), elementary("bcc")]
    As = np.stack([t.adjacency for t in ts])
    Os = np.stack([t.offsets for t in ts])
    crossed = np.array([len(t.crossing_pairs()) > 0 for t in ts])
    np.testing.assert_array_equal(crossing_any_batch(As, Os), crossed)
    for check in (True, False):
        want = [rejection_reason(t, check_crossings=check) for t in ts]
        assert rejection_reasons(As, Os, check) == want
    want = [rejection_reason(t) for t in ts]
    assert {"strut_too_long", "dangling_node", None} <= set(want)
    assert crossed.any() and not crossed.all()


def test_paper_library_and_generation_are_pinned():
    """A small library and 60 trusses of the paper generator, pinned by their bytes: a change
    of the generator's output (its draws, checks or arithmetic) fails here and needs a new
    GENERATOR_VERSION (cached datasets are keyed by it). Pinned on the one-try-at-a-time code
    (commit 5c430a0), which the batched generation reproduces."""
    import hashlib

    adj, off = gen.build_library("paper", np.random.default_rng([3, 0]), 8)
    trusses, parents = gen.generate("paper", np.random.default_rng([3, 1]), adj, off, 60,
                                    Counter())  # fmt: skip
    h = hashlib.sha256()
    for a in (adj, off, np.stack([t.adjacency for t in trusses]),
              np.stack([t.offsets for t in trusses]), parents):  # fmt: skip
        h.update(np.ascontiguousarray(a).tobytes())
    assert len(adj) == 61
    assert h.hexdigest() == "a082aa9e81059c263a339664761aeba886dbbaedcdcf7b583c1783ab599df62b"


def test_per_chain_library_runs_in_blocks_anywhere_with_the_same_result(tmp_path, monkeypatch):
    """library_streams="per-chain": chain k draws from default_rng([seed, 0, k]), so blocks of
    chains on any number of workers give the same library and dataset; the choice is in the
    meta (absent for the default, so earlier stores still match); it names bad input."""
    from trussdesign.trusses import dataset as ds

    monkeypatch.setattr(ds, "LIBRARY_BLOCK", 7)  # 25 chains: four blocks, the last short
    kw = dict(seed=4, chains=25, shard_size=40, progress=False, library_streams="per-chain")
    one = build_dataset(tmp_path / "one", 80, workers=1, **kw)
    two = build_dataset(tmp_path / "two", 80, workers=2, **kw)
    shared = build_dataset(tmp_path / "shared", 80, seed=4, chains=25, shard_size=40,
                           progress=False, workers=1)  # fmt: skip
    libs = {k: np.load(tmp_path / k / "library.npz") for k in ("one", "two", "shared")}
    np.testing.assert_array_equal(libs["one"]["adjacency"], libs["two"]["adjacency"])
    np.testing.assert_array_equal(libs["one"]["offsets"], libs["two"]["offsets"])
    a, b = load_dataset(tmp_path / "one"), load_dataset(tmp_path / "two")
    np.testing.assert_array_equal(a["stiffness"], b["stiffness"])
    assert len(ds.ShardedStore(tmp_path / "one" / "library-chains").done()) == 4
    assert one.meta["library_streams"] == "per-chain" == two.meta["library_streams"]
    assert "library_streams" not in shared.meta
    assert not np.array_equal(libs["one"]["offsets"][:50], libs["shared"]["offsets"][:50])
    # the library's first entries are the starting lattices, then the chains' states
    from trussdesign.trusses import elementary
    from trussdesign.trusses.design_space import PAPER_STARTING

    first = Truss(libs["one"]["adjacency"][0], libs["one"]["offsets"][0])
    assert first.key() == elementary(PAPER_STARTING[0]).key()
    with pytest.raises(ValueError, match="library_streams must be one of"):
        build_dataset(tmp_path / "bad", 10, library_streams="parallel")
    with pytest.raises(ValueError, match="for the 'paper' generator"):
        build_dataset(tmp_path / "bad2", 10, generator="authors", library_streams="per-chain")
