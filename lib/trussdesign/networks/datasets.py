"""The Deep-DRAM datasets: random unit cells per Z_g group, their balanced undersample, and the
combinatorial D1 x D2 tilings (stored with :mod:`trussdesign.io.store`). The per-scale cached
datasets are in :mod:`trussdesign.pipelines`.

Randomness: every purpose has its own stream of the seed (:func:`stream`, independent
``numpy.random.SeedSequence`` spawn keys): shard ``s`` of the unit cells draws from
``stream(seed, "unit_cells", s)``, so a
(seed, size) pair gives the same dataset on one core, a process pool or a Dask cluster.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numpy as np

from ..io.parallel import build_sharded
from ..io.store import ShardedStore
from .network import FLIP, FLIPS, N_EDGES, Z_GROUPS, random_designs
from .specimen import RESULT_FIELDS, unit_cell_properties
from .tiling_solver import specimen_properties

__all__ = [
    "STREAMS",
    "stream",
    "UNIT_CELLS_VERSION",
    "TILINGS_VERSION",
    "build_unit_cells",
    "balanced_undersample",
    "build_tilings",
    "sample_tilings",
    "build_tiling_samples",
    "load",
    "even_sizes",
    "large_size_limit",
    "size_grid",
]

UNIT_CELLS_VERSION = "randomnet-unitcells-4"  # 4: the two-edge-all read-out
TILINGS_VERSION = "randomnet-tilings-4"
TILING_SAMPLES_VERSION = "randomnet-tiling-samples-4"
#: every record holds the chosen read-out as nu12/nu21 and both read-outs beside it
_FIELDS = RESULT_FIELDS
#: the independent random streams of one seed, by purpose (SeedSequence spawn keys)
STREAMS = {
    "unit_cells": 0,
    "balanced": 1,
    "tiling_sample": 2,
    "readout_study": 3,
    "size_split": 4,
    "protocol_natural": 5,
    "readout_flips": 6,
    "cells_natural": 7,
}


def stream(seed: int, purpose: str, *index: int) -> np.random.Generator:
    """The generator of ``purpose`` (a key of :data:`STREAMS`; shard ``index``) for ``seed``:
    ``SeedSequence(seed, spawn_key=(STREAMS[purpose], *index))``, so no two purposes or shards
    share a stream."""
    key = (STREAMS[purpose], *(int(i) for i in index))
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def _unit_cell_shard(
    shard: int, seed: int, shard_size: int, shards_per_group: int, groups, readout: str
):
    group = groups[shard // shards_per_group]
    rng = stream(seed, "unit_cells", shard)
    designs = random_designs(rng, Z_GROUPS[group], shard_size)
    props = unit_cell_properties(designs, readout=readout)
    arrays = {"design": designs.astype(np.uint8), "z_group": np.full(len(designs), group)}
    arrays.update({k: props[k] for k in _FIELDS})
    return arrays, {"z_group": group}


def build_unit_cells(
    out,
    per_group: int,
    seed: int = 0,
    shard_size: int = 10_000,
    scheduler=None,
    workers=None,
    progress=True,
    readout: str = "paper",
) -> ShardedStore:
    """Random valid unit cells, ``per_group`` in each Z_g group, labelled by the specimen FE
    (``nu12``/``nu21`` by ``readout``, both read-outs stored beside them).

    Resumable: re-running with the same arguments completes a partly written folder.
    """
    shard_size = min(shard_size, per_group)
    spg = -(-per_group // shard_size)
    groups = tuple(Z_GROUPS)
    meta = {
        "kind": "randomnet-unit-cells",
        "version": UNIT_CELLS_VERSION,
        "seed": seed,
        "per_group": spg * shard_size,
        "shard_size": shard_size,
        "groups": list(groups),
        "readout": readout,
    }
    task = functools.partial(_unit_cell_shard, seed=seed, shard_size=shard_size,
                             shards_per_group=spg, groups=groups, readout=readout)  # fmt: skip
    return build_sharded(out, meta, task, spg * len(groups), scheduler, workers, progress,
                         "unit cells")  # fmt: skip


def balanced_undersample(props, target: int, rng: np.random.Generator, bins: int = 8) -> np.ndarray:
    """Indices of about ``target`` records with a flattened distribution over property space.

    Each property is cut into ``bins`` equal-width bins over its range, giving cells of the 4D
    property space; every cell keeps at most ``c`` records (a random subset), with ``c`` the
    largest cap whose total does not exceed ``target``. Rare property combinations are all kept
    and the crowded middle is thinned, which is what "balanced" means here.

    Parameters
    ----------
    props : (N, P) array
    target : int
    rng : numpy.random.Generator

    Returns
    -------
    (M,) int array, sorted, M <= target
    """
    props = np.asarray(props, float)
    if target >= len(props):
        return np.arange(len(props))
    lo, hi = props.min(0), props.max(0)
    idx = np.clip(((props - lo) / np.where(hi > lo, hi - lo, 1) * bins).astype(int), 0, bins - 1)
    cell = np.ravel_multi_index(idx.T, (bins,) * props.shape[1])
    uniq, inv, counts = np.unique(cell, return_inverse=True, return_counts=True)
    lo_c, hi_c = 0, int(counts.max())
    while lo_c < hi_c:  # largest cap with sum(min(counts, cap)) <= target
        mid = (lo_c + hi_c + 1) // 2
        if np.minimum(counts, mid).sum() <= target:
            lo_c = mid
        else:
            hi_c = mid - 1
    order = rng.permutation(len(props))
    rank = np.empty(len(props), int)
    # rank of each record within its cell, in random order
    sorted_cells = inv[order]
    first = np.argsort(sorted_cells, kind="stable")
    pos = np.empty(len(props), int)
    pos[first] = np.arange(len(props))
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank[order] = pos - starts[sorted_cells]
    return np.sort(np.flatnonzero(rank < lo_c))


def even_sizes(max_size: int = 20, step: int = 2) -> list[tuple[int, int]]:
    """The paper's sizes: D1, D2 in {2, 4, ..., 20} (100 pairs)."""
    r = range(step, max_size + 1, step)
    return [(a, b) for a in r for b in r]


def _tiling_shard(shard: int, designs: np.ndarray, sizes, chunk: int, n_chunks: int, readout: str,
                  flip: str = FLIP):  # fmt: skip
    D1, D2 = sizes[shard // n_chunks]
    k = shard % n_chunks
    sel = np.arange(k * chunk, min(len(designs), (k + 1) * chunk))
    props = specimen_properties(designs[sel], D1, D2, readout=readout, flip=flip)
    arrays = {
        "cell": sel,
        "design": designs[sel],
        "D1": np.full(len(sel), D1),
        "D2": np.full(len(sel), D2),
    }
    arrays.update({k2: props[k2] for k2 in _FIELDS})
    return arrays, {"D1": D1, "D2": D2}


def build_tilings(
    out,
    designs,
    sizes,
    chunk: int = 64,
    scheduler=None,
    workers=None,
    progress=True,
    readout: str = "paper",
    flip: str = FLIP,
) -> ShardedStore:
    """Every design tiled at every ``(D1, D2)`` in ``sizes`` by the convention ``flip``
    (:data:`~trussdesign.networks.network.FLIPS`) and tested."""
    if flip not in FLIPS:
        raise ValueError(f"flip must be one of {FLIPS}, got {flip!r}")
    designs = np.asarray(designs, np.uint8).reshape(-1, N_EDGES)
    sizes = [tuple(map(int, s)) for s in sizes]
    n_chunks = -(-len(designs) // chunk)
    meta = {
        "kind": "randomnet-tilings",
        "version": TILINGS_VERSION,
        "designs": hashlib.sha256(designs.tobytes()).hexdigest()[:16],
        "n_designs": len(designs),
        "sizes": [list(s) for s in sizes],
        "chunk": chunk,
        "readout": readout,
        **({} if flip == "mirror" else {"flip": flip}),
    }
    task = functools.partial(_tiling_shard, designs=designs, sizes=sizes, chunk=chunk,
                             n_chunks=n_chunks, readout=readout, flip=flip)  # fmt: skip
    return build_sharded(out, meta, task, n_chunks * len(sizes), scheduler, workers, progress,
                         "tilings")  # fmt: skip


def sample_tilings(n_designs: int, sizes, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` distinct (design index, D1, D2) triples drawn uniformly without replacement from
    ``range(n_designs) x sizes``; all of them, in order, when ``n`` covers the product.

    Returns
    -------
    (n, 3) int array, sorted by size then design (specimens of one size share a shard)
    """
    sizes = np.asarray(sizes, int).reshape(-1, 2)
    total = n_designs * len(sizes)
    if n >= total:
        flat = np.arange(total)
    else:
        flat = rng.choice(total, size=n, replace=False)
    s, d = np.divmod(np.sort(flat), n_designs)
    return np.column_stack([d, sizes[s]])


class _Triples:
    """Rows of (design, D1, D2), stored explicitly, or, for the full product of designs and
    sizes (the paper's 8.2 million), computed from the row index so that shard tasks stay small
    to pickle."""

    def __init__(self, triples, n_designs: int, sizes):
        sizes = np.asarray(sizes, int).reshape(-1, 2)
        full = sample_tilings(n_designs, sizes, n_designs * len(sizes), None)
        self.n = len(triples)
        if self.n == len(full) and np.array_equal(triples, full):
            self.rows, self.n_designs, self.sizes = None, n_designs, sizes
        else:
            self.rows = triples

    def __getitem__(self, sl: slice) -> np.ndarray:
        if self.rows is not None:
            return self.rows[sl]
        r = np.arange(self.n)[sl]
        s, d = np.divmod(r, self.n_designs)
        return np.column_stack([d, self.sizes[s]])


def _sample_shard(shard: int, designs: np.ndarray, triples: _Triples, chunk: int, readout: str,
                  flip: str = FLIP):  # fmt: skip
    t = triples[slice(shard * chunk, (shard + 1) * chunk)]
    out = {k: np.empty(len(t)) for k in _FIELDS}
    sizes, inv = np.unique(t[:, 1:], axis=0, return_inverse=True)
    for g, (D1, D2) in enumerate(sizes):
        idx = np.flatnonzero(inv.ravel() == g)
        props = specimen_properties(designs[t[idx, 0]], int(D1), int(D2), readout=readout,
                                    flip=flip)  # fmt: skip
        for k in _FIELDS:
            out[k][idx] = props[k]
    arrays = {"cell": t[:, 0], "design": designs[t[:, 0]], "D1": t[:, 1], "D2": t[:, 2], **out}
    return arrays, {"first": int(shard * chunk)}


def build_tiling_samples(
    out,
    designs,
    triples,
    sizes,
    chunk: int = 64,
    scheduler=None,
    workers=None,
    progress=True,
    readout: str = "paper",
    flip: str = FLIP,
) -> ShardedStore:
    """FE of the tilings ``(designs[i], D1, D2)`` for every row ``(i, D1, D2)`` of ``triples``
    (drawn by :func:`sample_tilings` from ``sizes``), tiled by the convention ``flip``
    (:data:`~trussdesign.networks.network.FLIPS`); resumable shard by shard."""
    if flip not in FLIPS:
        raise ValueError(f"flip must be one of {FLIPS}, got {flip!r}")
    designs = np.asarray(designs, np.uint8).reshape(-1, N_EDGES)
    triples = np.asarray(triples, int).reshape(-1, 3)
    if len(triples) == 0:
        raise ValueError("no tilings requested")
    meta = {
        "kind": "randomnet-tiling-samples",
        "version": TILING_SAMPLES_VERSION,
        "designs": hashlib.sha256(designs.tobytes()).hexdigest()[:16],
        "triples": hashlib.sha256(triples.tobytes()).hexdigest()[:16],
        "n": len(triples),
        "chunk": chunk,
        "readout": readout,
        **({} if flip == "mirror" else {"flip": flip}),
    }
    rows = _Triples(triples, len(designs), sizes)
    task = functools.partial(_sample_shard, designs=designs, triples=rows, chunk=chunk,
                             readout=readout, flip=flip)  # fmt: skip
    return build_sharded(out, meta, task, -(-len(triples) // chunk), scheduler, workers,
                         progress, "tilings")  # fmt: skip


def large_size_limit(sizes, values, min_size: int = 6) -> float:
    """Large-size limit of a property along ``D1 = D2 = D``: least-squares fit of
    ``p(D) = p_inf + c / D`` over ``D >= min_size`` (edge effects decay like the
    perimeter-to-area ratio, ``1/D``); the largest size's value if fewer than two sizes qualify.
    """
    sizes = np.asarray(sizes, float)
    values = np.asarray(values, float)
    use = sizes >= min_size
    if use.sum() < 2:
        return float(values[np.argmax(sizes)])
    A = np.column_stack([np.ones(use.sum()), 1.0 / sizes[use]])
    return float(np.linalg.lstsq(A, values[use], rcond=None)[0][0])


def size_grid(tilings: dict, cell, names) -> tuple[np.ndarray, dict]:
    """One cell's properties over its tiling sizes (Fig. 4a).

    Parameters
    ----------
    tilings : a tiling dataset (``cell``, ``D1``, ``D2`` and the properties, (n,) each)
    cell : the cell's index in ``tilings["cell"]``
    names : the properties to grid

    Returns
    -------
    ``(sizes, grids)``: the sorted sizes ``D1`` of the cell's tilings (K,) and per property a
    (K, K) array, row ``D2``, column ``D1``, NaN where that tiling is missing
    """
    first = np.asarray(tilings["cell"]) == cell
    if not first.any():
        raise ValueError(f"no tiling of cell {cell}")
    D1, D2 = np.asarray(tilings["D1"])[first], np.asarray(tilings["D2"])[first]
    sizes = np.unique(D1)
    grids = {}
    for k in names:
        grid = np.full((len(sizes), len(sizes)), np.nan)
        for a, b, v in zip(D1, D2, np.asarray(tilings[k])[first], strict=True):
            grid[np.searchsorted(sizes, b), np.searchsorted(sizes, a)] = v
        grids[k] = grid
    return sizes, grids


def load(folder) -> dict:
    """All records of a dataset folder as ``{field: array}``."""
    return ShardedStore(Path(folder)).read()
