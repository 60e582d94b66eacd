"""The authors' public generator of the truss design space, re-implemented from its description.

Zheng et al. published their data-generation scripts (``li-zhengz/UnifyingTrussDesignSpace``,
``dataGeneration/``, MIT). This module implements, in this package's terms, the scheme those
scripts follow; it differs from the paper's text (:mod:`.design_space`) in every stage:

1. **Starting set**: four lattices, :data:`AUTHORS_STARTING` (``sc``, ``sc_2x2x2``, ``bcc``,
   ``octet``, the authors' ``sc_A``, ``sc_A_S``, ``bcc_A_S``, ``fcc_A_S``), drawn uniformly.
2. **Topology perturbation** (:func:`rewire`, one step, no chain): each node of the starting
   lattice's re-wire list (:data:`REWIRE`, fixed per lattice by the authors) is, with
   probability 1/2, cut from all its struts and joined to one node drawn uniformly from the
   other candidate nodes within ``sqrt(3)/2`` of its nominal position. Then, repeatedly, every
   node with exactly one strut in the octant either gains a strut to a random such neighbour or
   loses its strut (probability 1/2 each), until no such node is left.
3. **Library filter**: one connected component touching all six octant faces; nodes stay at
   their nominal positions; duplicate topologies are dropped.
4. **Superposition + geometry** (:func:`generate`): a pair of library entries (repetition
   allowed) is merged by element-wise OR, and :data:`PERTURBATIONS_PER_PAIR` = 20 independent
   geometries are drawn for it: each used movable node moves with probability 1/2, by
   ``U(-0.5, 0.5)`` in natural coordinates along each free direction, mapped so that an edge
   node may sit anywhere on its edge (offset in [-0.5, 0.5]) and a face or body node within the
   central half of its face or of the cell (offset in [-0.25, 0.25]).
5. **Filters**: one connected component and all six faces touched. There is *no* strut-length,
   dangling-node (in the mirrored sense) or crossing check, so long and crossing struts stay
   (the paper's text forbids both). FE mechanisms are dropped when labelling
   (:func:`trussdesign.trusses.dataset.label`), and exact duplicates by :meth:`Truss.key`.

Choices where the description is silent, each stated here once: a node is never joined to
itself when re-wired (the scripts may draw the node itself: ``self_pick=True``, the
``"authors-scripts"`` generator, draws from the candidates within ``sqrt(3)/2`` *including*
the node, and a node that draws itself gets no strut); the dangling-node repair gives up
after :data:`MAX_REPAIR_PASSES` passes and the draw is rejected (counted); library pairs are
drawn independently per shard (a pair may recur in another shard, with other geometries).
All randomness comes from the generator passed in.
"""

from __future__ import annotations

import functools
from collections import Counter

import numpy as np

from .design_space import Distinct
from .octant import (
    FREE,
    N_NODES,
    NODES,
    Truss,
    connected_batch,
    elementary,
    spans_cell_batch,
)

__all__ = [
    "AUTHORS_STARTING",
    "REWIRE",
    "NEIGHBOURS",
    "NEIGHBOURS_AND_SELF",
    "PERTURBATIONS_PER_PAIR",
    "MAX_REPAIR_PASSES",
    "rewire",
    "build_library",
    "perturb_offsets",
    "generate",
]

#: the authors' four starting lattices (their ``sc_A``, ``sc_A_S``, ``bcc_A_S``, ``fcc_A_S``)
AUTHORS_STARTING = ("sc", "sc_2x2x2", "bcc", "octet")
_EDGE_NODES = [int(k) for k in np.flatnonzero(FREE.sum(axis=1) == 1)]
_FACE_NODES = [int(k) for k in np.flatnonzero(FREE.sum(axis=1) == 2)]
#: nodes the authors re-wire, per starting lattice (``moveTop`` of their ``generation.py``)
REWIRE: dict[str, tuple[int, ...]] = {
    "sc": tuple(_EDGE_NODES),
    "sc_2x2x2": (17, 21, 25),
    "bcc": (17,),
    "octet": tuple(_FACE_NODES),
}
_d = np.linalg.norm(NODES[:, None] - NODES[None], axis=-1)
#: per node, the other candidate nodes within sqrt(3)/2 of its nominal position
NEIGHBOURS = tuple(np.flatnonzero((_d[k] <= np.sqrt(3) / 2 + 1e-6) & (_d[k] > 0)) for k in
                   range(N_NODES))  # fmt: skip
#: the same with the node itself, as the scripts' distance filter leaves it (distance 0)
NEIGHBOURS_AND_SELF = tuple(np.flatnonzero(_d[k] <= np.sqrt(3) / 2 + 1e-6) for k in
                            range(N_NODES))  # fmt: skip
PERTURBATIONS_PER_PAIR = 20
MAX_REPAIR_PASSES = 200
#: half-width of the natural-coordinate offset of each node's free directions: edge nodes the
#: whole edge, face and body nodes the central half (the scripts' bilinear/trilinear maps)
_HALF_WIDTH = np.where(FREE.sum(axis=1) == 1, 0.5, 0.25)[:, None] * FREE
_MOVABLE = FREE.any(axis=1)


@functools.cache
def _starting_adjacency(name: str) -> np.ndarray:
    return elementary(name).adjacency


def rewire(rng: np.random.Generator, name: str, stats=None,
           self_pick: bool = False) -> np.ndarray | None:  # fmt: skip
    """One topology perturbation of starting lattice ``name`` (step 2 of the module doc);
    ``self_pick``: a node may draw itself as its new neighbour (then it gets no strut), as in
    the authors' scripts.

    Returns
    -------
    (27, 27) bool adjacency, or None when the dangling-node repair did not finish.
    """
    A = _starting_adjacency(name).copy()
    nodes = REWIRE[name]
    near = NEIGHBOURS_AND_SELF if self_pick else NEIGHBOURS
    cuts, picks = rng.random(len(nodes)) < 0.5, rng.random(len(nodes))
    for k, cut, pick in zip(nodes, cuts, picks, strict=True):
        if cut:
            s = near[k][int(pick * len(near[k]))]
            A[k, :] = A[:, k] = False
            A[k, s] = A[s, k] = s != k
    for _ in range(MAX_REPAIR_PASSES):
        single = np.flatnonzero(A.sum(axis=0) == 1)
        if not len(single):
            return A
        adds, picks = rng.random(len(single)) < 0.5, rng.random(len(single))
        for j, add, pick in zip(single, adds, picks, strict=True):
            if add:
                s = near[j][int(pick * len(near[j]))]
                A[j, s] = A[s, j] = s != j
            else:
                A[j, :] = A[:, j] = False
    if stats is not None:
        stats["library_rejected_repair_unfinished"] += 1
    return None


def build_library(rng: np.random.Generator, draws: int, stats=None, progress: bool = False,
                  starting=AUTHORS_STARTING,
                  self_pick: bool = False) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The authors' preliminary library from ``draws`` re-wired starting lattices (steps 1-3;
    ``self_pick``: :func:`rewire`'s).

    Returns
    -------
    adjacency : (L, 27, 27) bool, distinct connected topologies touching all six faces, in
        order of first appearance
    offsets : (L, 27, 3) zeros (library nodes sit at their nominal positions)
    """
    stats = stats if stats is not None else Counter()
    unknown = set(starting) - set(REWIRE)
    if unknown:
        raise ValueError(f"no re-wire list for starting lattices {sorted(unknown)}")
    it = range(draws)
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, desc="library draws", unit="draw")
    out = []
    for _ in it:
        A = rewire(rng, starting[int(rng.integers(len(starting)))], stats, self_pick)
        if A is not None:
            out.append(A)
    A = np.stack(out) if out else np.zeros((0, N_NODES, N_NODES), bool)
    zero = np.zeros((len(A), N_NODES, 3))
    ok = connected_batch(A) & spans_cell_batch(A, zero)
    stats["library_draws"] += draws
    stats["library_rejected_disconnected_or_not_spanning"] += int(len(A) - ok.sum())
    A = A[ok]
    _, first = np.unique(np.packbits(A.reshape(len(A), -1), axis=1), axis=0, return_index=True)
    first = np.sort(first)
    stats["library_duplicates"] += int(len(A) - len(first))
    stats["library"] = int(len(first))
    return A[first], np.zeros((len(first), N_NODES, 3))


def perturb_offsets(rng: np.random.Generator, adjacency) -> np.ndarray:
    """(B, 27, 3) offsets of step 4: each used movable node moves with probability 1/2 by a
    uniform draw over its allowed range (edge nodes [-0.5, 0.5], face and body nodes
    [-0.25, 0.25] along each free direction)."""
    A = np.asarray(adjacency, bool)
    B = len(A)
    move = A.any(axis=2) & _MOVABLE & (rng.random((B, N_NODES)) < 0.5)
    lam = rng.uniform(-1.0, 1.0, size=(B, N_NODES, 3)) * _HALF_WIDTH
    return np.where(move[..., None], lam, 0.0)


def generate(rng: np.random.Generator, lib_adjacency, count: int, stats=None,
             per_pair: int = PERTURBATIONS_PER_PAIR):  # fmt: skip
    """``count`` superposed, perturbed, distinct trusses (step 4-5), vectorized per batch.

    Returns
    -------
    trusses : list of Truss (at most ``count``: fewer only if the library cannot supply more)
    parents : (n, 2) int array of library indices
    """
    stats = stats if stats is not None else Counter()
    L = len(lib_adjacency)
    if L == 0:
        raise ValueError("the library is empty")
    kept = Distinct(stats)
    for _ in range(50):
        need = count - len(kept)
        if need <= 0:
            break
        n_pairs = -(-need // per_pair)
        ij = np.sort(rng.integers(L, size=(n_pairs, 2)), axis=1)
        A = lib_adjacency[ij[:, 0]] | lib_adjacency[ij[:, 1]]
        A = np.repeat(A, per_pair, axis=0)
        pij = np.repeat(ij, per_pair, axis=0)
        off = perturb_offsets(rng, A)
        A, off, pij = A[:need], off[:need], pij[:need]  # every candidate drawn is counted
        stats["generated"] += len(A)
        conn = connected_batch(A)
        span = spans_cell_batch(A, off)
        stats["rejected_disconnected"] += int((~conn).sum())
        stats["rejected_not_spanning"] += int((conn & ~span).sum())
        for b in np.flatnonzero(conn & span):
            kept.add(Truss(A[b], off[b]), pij[b])
    return kept.result()
