"""The truss design space: generation rules, determinism, storage, Dask, the ETH format."""

import json
from collections import Counter

import numpy as np
import pytest
import scipy.sparse

from trussdesign.cli import main
from trussdesign.core.homogenize import homogenize
from trussdesign.io.store import StoreError
from trussdesign.trusses import Truss, elementary
from trussdesign.trusses.dataset import build_dataset, finished_build, load_dataset, trusses_of
from trussdesign.trusses.design_space import (
    build_library,
    generate,
    rejection_reason,
    split_intersections,
    superpose,
)
from trussdesign.trusses.eth import ETHFormatError, read_eth, write_eth
from trussdesign.trusses.octant import NODES


@pytest.fixture(scope="module")
def library():
    return build_library(np.random.default_rng(0), 30)


def test_library_and_generated_trusses_are_valid_and_distinct(library):
    stats = Counter()
    trusses, parents = generate(np.random.default_rng(1), library, 150, stats)
    assert len(trusses) == 150 and parents.shape == (150, 2)
    for t in library + trusses:
        assert rejection_reason(t) is None, t
    assert len({t.key() for t in trusses}) == 150
    assert stats["kept"] == 150 and stats["generated"] >= 150


def test_generation_is_deterministic(library):
    a, _ = generate(np.random.default_rng(5), library, 40)
    b, _ = generate(np.random.default_rng(5), library, 40)
    assert [t.key() for t in a] == [t.key() for t in b]


def test_superposition_or_and_mean_offsets():
    a, b = elementary("bcc"), elementary("sc")
    off = np.zeros((27, 3))
    off[13] = [0.1, -0.2, 0.3]
    a2 = Truss(a.adjacency, off)
    s = superpose(a2, b)
    np.testing.assert_array_equal(s.adjacency, a.adjacency | b.adjacency)
    np.testing.assert_allclose(s.offsets[13], off[13])  # only in parent a
    both = superpose(a2, Truss(a.adjacency, -off))
    np.testing.assert_allclose(both.offsets[13], 0.0)  # shared node: mean


def test_crossing_struts_are_split_at_a_body_node():
    # two body diagonals of the octant cross at its centre, where the body node is free
    t = Truss.from_edges([(0, 26), (2, 24)])
    s = split_intersections(t)
    assert s is not None and s.used[13]
    assert {tuple(e) for e in s.edges.tolist()} == {(0, 13), (13, 26), (2, 13), (13, 24)}
    np.testing.assert_allclose(s.positions[13], [0.5, 0.5, 0.5])
    assert not len(s.crossing_pairs())
    # a crossing in a face whose face node is already an end of one strut: unresolvable
    t = Truss.from_edges([(0, 4), (1, 5), (0, 1), (4, 5)])
    assert split_intersections(t) is None


def test_dataset_labels_match_fe_and_resume(tmp_path, monkeypatch):
    folder = tmp_path / "ds"
    store = build_dataset(folder, 120, seed=2, chains=10, shard_size=40, workers=1, progress=False)
    data = load_dataset(folder)
    n = len(data["stiffness"])
    assert n == store.manifest["info"]["unique"] and n <= 120
    # the stored labels against an independent solver: the general sparse periodic FE on the
    # full mirrored cell (not the batched octant solver that labelled them), all nine
    # orthotropic components, and the positions against the stored offsets
    from trussdesign.core.elasticity import ORTHOTROPIC_COMPONENTS

    idx = [0, 5, n - 1]
    ts = trusses_of(data, idx)
    cols = list(ORTHOTROPIC_COMPONENTS.values())
    for k, t in zip(idx, ts, strict=True):
        C = homogenize(t.to_lattice()).C  # the dataset's density, the package default
        np.testing.assert_allclose(data["stiffness"][k], [C[i, j] for i, j in cols],
                                   rtol=1e-9, atol=1e-12 * np.abs(C).max())  # fmt: skip
    np.testing.assert_allclose(data["positions"][0], NODES + data["offsets"][0])
    assert finished_build(folder)["unique"] == n and finished_build(tmp_path / "none") is None
    # interrupt: drop one finished shard from the manifest, re-run, get the same data
    man = json.loads((folder / "manifest.json").read_text())
    del man["shards"]["1"]
    (folder / "manifest.json").write_text(json.dumps(man))
    assert finished_build(folder) is None  # a shard short, though the info of a build is there
    build_dataset(folder, 120, seed=2, chains=10, shard_size=40, workers=1, progress=False)
    again = load_dataset(folder)
    np.testing.assert_array_equal(again["key_hash"], data["key_hash"])
    assert finished_build(folder)["unique"] == n
    # the pipeline's look-up loads only a finished build, and never builds one
    from trussdesign.pipelines import trusses as pipeline

    monkeypatch.setattr(pipeline, "dataset_folder", lambda *a, **k: folder)
    got = pipeline.cached_dataset("paper", fields=["E"])
    assert set(got) == {"E", "key_hash", "folder", "info"} and len(got["E"]) == n
    monkeypatch.setattr(pipeline, "dataset_folder", lambda *a, **k: tmp_path / "unbuilt")
    assert pipeline.cached_dataset("paper") is None and not (tmp_path / "unbuilt").exists()


def test_doubled_mirror_struts_relabel_the_same_trusses(tmp_path):
    """build_dataset(mirror_struts="doubled"): the same trusses, labels of the doubled count
    (the meta says so; a store of the other count is refused)"""
    kw = dict(size=60, seed=2, chains=8, shard_size=30, workers=1, progress=False)
    build_dataset(tmp_path / "m", **kw)
    store = build_dataset(tmp_path / "d", mirror_struts="doubled", **kw)
    assert store.manifest["meta"]["mirror_struts"] == "doubled"
    m, d = load_dataset(tmp_path / "m"), load_dataset(tmp_path / "d")
    np.testing.assert_array_equal(m["key_hash"], d["key_hash"])
    C = homogenize(trusses_of(d, [0, 7]), mirror_struts="doubled").C
    np.testing.assert_allclose(d["stiffness"][[0, 7], 0], C[:, 0, 0], rtol=1e-12)
    assert not np.allclose(m["radius"], d["radius"])  # some strut lies in a mirror plane
    with pytest.raises(StoreError, match="different dataset"):
        build_dataset(tmp_path / "m", mirror_struts="doubled", **kw)


def test_dask_local_cluster_gives_the_same_dataset(tmp_path):
    kw = dict(size=60, seed=4, chains=8, shard_size=20, progress=False)
    pool = load_dataset(build_dataset(tmp_path / "pool", workers=2, **kw).root)
    dask = load_dataset(
        build_dataset(tmp_path / "dask", scheduler="local-cluster", workers=2, **kw).root
    )
    for k in pool:
        np.testing.assert_array_equal(pool[k], dask[k])


def test_eth_round_trip_and_swapped_order(tmp_path):
    trusses, _ = generate(np.random.default_rng(3), [elementary("octet"), elementary("bcc")], 3)
    A = np.stack([t.adjacency for t in trusses])
    X = np.stack([t.positions for t in trusses])
    S = np.arange(27, dtype=float).reshape(3, 9)
    write_eth(tmp_path / "ours", A, X, S)
    back = read_eth(tmp_path / "ours")
    np.testing.assert_array_equal(back["adjacency"], A)
    np.testing.assert_allclose(back["positions"], X)
    np.testing.assert_allclose(back["stiffness"], S)
    # hand-made file in the authors' other ordering: x and y swapped in every layer
    from trussdesign.trusses.octant import NODES

    swapped = {tuple(NODES[k][[1, 0, 2]].tolist()): k for k in range(27)}
    perm = np.array([swapped[tuple(v)] for v in NODES.tolist()])  # their row r = our node perm[r]
    folder = tmp_path / "theirs"
    folder.mkdir()
    A_their = np.concatenate([a[np.ix_(perm, perm)] for a in A]).astype(float)
    X_their = np.concatenate([x[perm] for x in X])
    scipy.sparse.save_npz(folder / "adjacency-matrix.npz", scipy.sparse.csr_matrix(A_their))
    np.savez(folder / "node-position.npz", X_their)  # a plain npz also reads
    np.savetxt(folder / "stiffness-vec.csv", S, delimiter=",")
    theirs = read_eth(folder)
    np.testing.assert_array_equal(theirs["adjacency"], A)
    np.testing.assert_allclose(theirs["positions"], X)
    (folder / "stiffness-vec.csv").write_text("1,2,3\n")
    with pytest.raises(ETHFormatError, match="stiffness"):
        read_eth(folder)


def test_dataset_cli(tmp_path, capsys):
    out = tmp_path / "cli"
    args = [
        "dataset",
        "build",
        "--size",
        "30",
        "--seed",
        "1",
        "--out",
        str(out),
        "--chains",
        "5",
        "--workers",
        "1",
    ]
    assert main(args) == 0
    capsys.readouterr()
    assert main(["dataset", "info", str(out)]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["meta"]["size"] == 30 and info["records"] <= 30
    assert main(["dataset", "build", "--size", "30", "--seed", "2", "--out", str(out)]) == 2
    assert "different dataset" in capsys.readouterr().err
