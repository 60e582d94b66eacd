"""The labelled truss dataset: generation (:mod:`.generators`) + FE labels, sharded on disk.

Folder layout (see :class:`trussdesign.io.store.ShardedStore`)::

    DIR/manifest.json     meta (version, seed, size, ...), finished shards, counts
    DIR/library.npz       the preliminary library every shard draws from (written atomically)
    DIR/shards/*.zarr     per truss: adjacency (27,27) bool, offsets (27,3), positions (27,3),
                          stiffness (9: C1111, C1122, C1133, C2222, C2233, C3333, C2323, C3131,
                          C1212), radius, E (3), G (3), nu (6), K_V, G_V, A_U, n_struts,
                          n_nodes, parents (2, library indices), key_hash

Generators (:data:`~trussdesign.trusses.generators.GENERATORS`): ``"paper"`` (the paper's
text, the default) or ``"authors"`` (the authors' public scripts); the choice and the starting
set are in the manifest's meta and the cache key.
Labels: :data:`trussdesign.core.homogenize.DEFAULT_OPTIONS` (relative density 0.15, E_s = 1,
nu_s = 0.3, Timoshenko beams). The per-scale cached dataset is
:func:`trussdesign.pipelines.truss_dataset`.
Randomness: the library from ``default_rng([seed, 0])`` (or chain ``k`` from
``default_rng([seed, 0, k])`` with ``library_streams="per-chain"``), shard ``s`` from
``default_rng([seed, 1, s])``: one seed fixes the dataset wherever its shards run.
Duplicates: removed within a shard while generating and across shards when loading (the first
occurrence in shard order is kept; their count is in the manifest).
"""

from __future__ import annotations

import functools
import hashlib
import time
from collections import Counter
from pathlib import Path

import numpy as np

from ..core.elasticity import (
    engineering_constants,
    orthotropic_components,
    universal_anisotropy,
    voigt_moduli,
)
from ..core.homogenize import DEFAULT_OPTIONS, MIRROR_STRUTS, homogenize
from ..io.cache import atomic_path
from ..io.parallel import build_sharded, run_shards
from ..io.store import ShardedStore
from .generators import (
    DEFAULT_GENERATOR,
    STARTING,
    build_library,
    generate,
    generator_version,
    library_size,
)
from .octant import Truss
from .octant import elementary as elementary_truss

__all__ = [
    "DATASET_VERSION",
    "dataset_version",
    "build_dataset",
    "LIBRARY_STREAMS",
    "load_dataset",
    "dataset_info",
    "finished_build",
    "trusses_of",
    "label",
]

DATASET_VERSION = "zheng2023-dataset-2/fem-1"


def dataset_version(generator: str = DEFAULT_GENERATOR) -> str:
    """The dataset format, generator and FE versions of a dataset built by ``generator``."""
    return f"{DATASET_VERSION}/{generator_version(generator)}"


def _key_hash(t: Truss) -> np.uint64:
    return np.frombuffer(hashlib.blake2b(t.key(), digest_size=8).digest(), dtype="<u8")[0]


def label(trusses, stats=None, mirror_struts: str = "merged") -> tuple[dict, np.ndarray]:
    """FE labels of a list of trusses as dataset arrays (mechanisms dropped and counted);
    ``mirror_struts``: how struts in mirror planes count (:func:`~trussdesign.core.homogenize`)."""
    res = homogenize(trusses, on_mechanism="ignore", mirror_struts=mirror_struts,
                     **DEFAULT_OPTIONS)  # fmt: skip
    keep = ~res.mechanism
    if stats is not None:
        stats["rejected_mechanism_fe"] += int((~keep).sum())
    C = res.C[keep]
    ts = [t for t, k in zip(trusses, keep, strict=True) if k]
    ec = engineering_constants(C)
    KV, GV = voigt_moduli(C)
    return {
        "adjacency": np.stack([t.adjacency for t in ts]).astype(bool),
        "offsets": np.stack([t.offsets for t in ts]),
        "positions": np.stack([t.positions for t in ts]),
        "stiffness": orthotropic_components(C),
        "radius": res.radius[keep],
        "E": ec["E"],
        "G": ec["G"],
        "nu": ec["nu"],
        "K_V": KV,
        "G_V": GV,
        "A_U": universal_anisotropy(C),
        "n_struts": np.array([t.n_struts for t in ts]),
        "n_nodes": np.array([int(t.used.sum()) for t in ts]),
        "key_hash": np.array([_key_hash(t) for t in ts], dtype=np.uint64),
    }, keep


def _shard_task(shard, lib_adj, lib_off, seed, shard_size, size, generator=DEFAULT_GENERATOR,
                mirror_struts="merged"):  # fmt: skip
    n = min(shard_size, size - shard * shard_size)
    rng = np.random.default_rng([seed, 1, shard])
    stats = Counter()
    trusses, parents = generate(generator, rng, lib_adj, lib_off, n, stats)
    arrays, keep = label(trusses, stats, mirror_struts)
    arrays["parents"] = parents[keep]
    return arrays, {"stats": dict(stats)}


#: how the preliminary library draws its random numbers (``build_dataset(library_streams=)``)
LIBRARY_STREAMS = ("shared", "per-chain")
#: perturbation chains per task of the per-chain library stage
LIBRARY_BLOCK = 200


def _library_block(block, seed, chains, starting):
    """Task of the per-chain library stage: chains ``block * LIBRARY_BLOCK ..`` as arrays."""
    from .design_space import library_chains

    first = block * LIBRARY_BLOCK
    stats = Counter()
    ts = library_chains(seed, first, min(LIBRARY_BLOCK, chains - first), starting=starting,
                        stats=stats)  # fmt: skip
    arrays = {
        "adjacency": np.array([t.adjacency for t in ts], bool).reshape(-1, 27, 27),
        "offsets": np.array([t.offsets for t in ts], float).reshape(-1, 27, 3),
    }
    return arrays, {"stats": dict(stats)}


def _library(store: ShardedStore, seed: int, chains: int, progress: bool = False,
             generator=DEFAULT_GENERATOR, starting=None, streams="shared", scheduler=None,
             workers=None):  # fmt: skip
    path = store.root / "library.npz"
    if path.is_file():
        with np.load(path) as z:
            return z["adjacency"], z["offsets"]
    stats = Counter()
    if streams == "shared":
        rng = np.random.default_rng([seed, 0])
        adj, off = build_library(generator, rng, chains, stats, progress, starting)
    else:  # per-chain streams: blocks of chains on the workers, resumable block by block
        from .design_space import distinct_library

        starting = tuple(starting or STARTING[generator])
        blocks = ShardedStore(store.root / "library-chains",
                              {"seed": seed, "chains": chains, "starting": list(starting),
                               "block": LIBRARY_BLOCK})  # fmt: skip
        task = functools.partial(_library_block, seed=seed, chains=chains, starting=starting)
        n_blocks = -(-chains // LIBRARY_BLOCK)
        run_shards(task, range(n_blocks), blocks, scheduler, workers, progress, "library")
        chained = blocks.read(["adjacency", "offsets"])
        blocks.close()
        for s in blocks.manifest["shards"].values():
            stats.update(s.get("stats", {}))
        # the starting lattices, then every chain's kept states in chain order; de-duplicated
        lib = [elementary_truss(n) for n in starting]
        lib += [Truss._unchecked(a, o) for a, o in zip(chained["adjacency"], chained["offsets"],
                                                       strict=True)]  # fmt: skip
        unique = distinct_library(lib, stats)
        adj = np.stack([t.adjacency for t in unique])
        off = np.stack([t.offsets for t in unique])
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, adjacency=adj, offsets=off)
    store.set_info(library=dict(stats))
    return adj, off


def build_dataset(
    out,
    size: int,
    seed: int = 0,
    chains: int | None = None,
    shard_size: int = 1000,
    scheduler=None,
    workers=None,
    progress: bool = True,
    generator: str = DEFAULT_GENERATOR,
    starting=None,
    library_streams: str = "shared",
    mirror_struts: str = "merged",
) -> ShardedStore:
    """Generate and label ``size`` trusses into folder ``out`` (resumable).

    Parameters
    ----------
    size : int
        Trusses generated (before cross-shard de-duplication).
    chains : int, optional
        The library parameter: perturbation chains (``"paper"``) or re-wiring draws
        (``"authors"``); default :func:`~trussdesign.trusses.generators.library_size`.
    scheduler : str, optional
        Dask scheduler address (or ``"local-cluster"``); default: local process pool.
    generator : {"paper", "authors"}
        :mod:`trussdesign.trusses.generators`.
    starting : sequence of str, optional
        Starting lattices (default: the generator's own set).
    library_streams : {"shared", "per-chain"}
        ``"shared"`` (the default; every cached dataset): the library's perturbation chains
        draw from one generator, ``default_rng([seed, 0])``, in order, in one process.
        ``"per-chain"`` (``"paper"`` generator only): chain ``k`` draws from
        ``default_rng([seed, 0, k])``, so the library stage runs in blocks of
        :data:`LIBRARY_BLOCK` chains on the workers (or the cluster) like the shards, resumable
        block by block, with the same library for any number of workers. A different library
        from the same seed (a different random layout of the same generator): the choice is in
        the meta and the cache key.
    mirror_struts : {"merged", "doubled"}
        How the FE labels count the struts in mirror and cell planes
        (:func:`~trussdesign.core.homogenize.homogenize`): ``"merged"`` (the default; every
        cached dataset) or ``"doubled"`` (in the meta and the cache key). The trusses are the
        same; only their labels differ.
    """
    version = dataset_version(generator)  # names an unknown generator
    if library_streams not in LIBRARY_STREAMS:
        raise ValueError(f"library_streams must be one of {LIBRARY_STREAMS}, got "
                         f"{library_streams!r}")  # fmt: skip
    if library_streams != "shared" and generator != "paper":
        raise ValueError("library_streams='per-chain' is for the 'paper' generator (the "
                         "authors' library is one batch of re-wiring draws)")  # fmt: skip
    chains = chains or library_size(generator, size)
    starting = list(starting or STARTING[generator])
    shard_size = min(shard_size, size)
    meta = {
        "kind": "zheng2023-trusses",
        "version": version,
        "generator": generator,
        "starting": starting,
        "seed": seed,
        "size": size,
        "chains": chains,
        "shard_size": shard_size,
        **DEFAULT_OPTIONS,
    }
    if library_streams != "shared":  # absent for "shared": the stores built before it match
        meta["library_streams"] = library_streams
    if mirror_struts not in MIRROR_STRUTS:
        raise ValueError(f"mirror_struts must be one of {MIRROR_STRUTS}, got {mirror_struts!r}")
    if mirror_struts != "merged":  # absent for "merged", likewise
        meta["mirror_struts"] = mirror_struts
    n_shards = -(-size // shard_size)
    t0 = time.perf_counter()
    t_lib = 0.0

    def prepare(store):  # the library the shards draw from, under the store's lock
        nonlocal t_lib
        adj, off = _library(store, seed, chains, progress, generator, starting, library_streams,
                            scheduler, workers)  # fmt: skip
        t_lib = time.perf_counter() - t0
        return {"lib_adj": adj, "lib_off": off}

    def finish(store, ran):
        if ran:  # wall time of the runs that did work, summed over resumes (seconds)
            info = store.manifest["info"]
            store.set_info(
                build_seconds=info.get("build_seconds", 0.0) + time.perf_counter() - t0,
                library_seconds=info.get("library_seconds", 0.0) + t_lib,
            )
        if len(store.done()) == n_shards:
            hashes = store.read(["key_hash"])["key_hash"]
            _, first = np.unique(hashes, return_index=True)
            stats = Counter()
            for s in store.manifest["shards"].values():
                stats.update(s.get("stats", {}))
            store.set_info(
                stats=dict(stats),
                cross_shard_duplicates=int(len(hashes) - len(first)),
                unique=int(len(first)),
            )

    task = functools.partial(_shard_task, seed=seed, shard_size=shard_size, size=size,
                             generator=generator, mirror_struts=mirror_struts)  # fmt: skip
    return build_sharded(out, meta, task, n_shards, scheduler, workers, progress, "trusses",
                         prepare, finish)  # fmt: skip


def load_dataset(folder, fields=None, drop_duplicates: bool = True) -> dict:
    """The dataset's records as ``{field: array}`` (cross-shard duplicates removed)."""
    store = ShardedStore(Path(folder))
    names = None if fields is None else sorted(set(fields) | {"key_hash"})
    data = store.read(names)
    if drop_duplicates:
        _, first = np.unique(data["key_hash"], return_index=True)
        keep = np.sort(first)
        data = {k: v[keep] for k, v in data.items()}
    return data


def dataset_info(folder) -> dict:
    return ShardedStore(Path(folder)).summary()


def finished_build(folder) -> dict | None:
    """The build information of the dataset in ``folder`` (``build_seconds``, ``stats``,
    ``unique``, ...) when every shard of it is built, else None: no folder, no manifest, or a
    build that was stopped before its last shard. Reads only the manifest."""
    folder = Path(folder)
    if not (folder / "manifest.json").is_file():
        return None
    summary = dataset_info(folder)
    meta, info = summary["meta"], summary["info"]
    n_shards = -(-meta["size"] // meta["shard_size"])
    return info if summary["shards"] == n_shards and "unique" in info else None


def trusses_of(data: dict, index=None) -> list[Truss]:
    """:class:`Truss` objects of loaded records (all, or those at ``index``)."""
    idx = range(len(data["adjacency"])) if index is None else np.atleast_1d(index)
    return [Truss(data["adjacency"][i], data["offsets"][i]) for i in idx]
