"""The design-space generator of Zheng et al. (2023) as the paper's text describes it
(main text "Dataset" paragraph and Supplementary Note 1); :mod:`.authors` is the authors'
public scheme, :mod:`.generators` chooses between them.

1. **Starting set** (:data:`PAPER_STARTING`): "the octet, body-centered-cubic, and simple cubic
   unit cells as 1x1x1 and 2x2x2 tessellations", six lattices (the SI speaks of five; which
   one it drops is not said).
2. **Perturbation** (:func:`perturb_chain`). Start from a starting lattice; each of 10
   iterations applies one random topology move (insert a node, connected to its nearest used
   neighbours; remove a node with its struts; add a strut; remove a strut) and re-draws the
   offsets ``lambda ~ U(-0.5, 0.5)`` of a random 30% of the nodes along their free
   directions (after 10 iterations 97% of the offsets have been drawn at least once; the text's
   "all nodes" each iteration would leave no memory of the previous geometry). A move is kept
   only when the truss stays valid; a rejected move is re-drawn (up to 10 times per iteration).
   Every kept state joins the *preliminary library*.
3. **Superposition** (:func:`superpose`). Two library trusses (repetition allowed) are merged:
   adjacency = element-wise OR; a node used by both parents takes the *mean* of their offsets
   (natural coordinates, so it stays in its range; symmetric in the parents), a node used by
   one parent keeps that parent's offset.
4. **Intersections** (:func:`split_intersections`), as the paper says where the 27-node
   representation allows it: two struts that cross are split at the crossing by the candidate
   node of the matching type (a point with two coordinates on the octant boundary is an edge
   node, one a face node, none the body node), offset exactly there, when that node is free; a
   strut whose end lies inside another splits that one at the end node; collinear overlapping
   struts are chained through their end nodes. The octant has one node per face and one body
   node, so when the matching node is already in use the crossing cannot be represented and
   the truss is rejected (counted as ``rejected_crossing_node_in_use``). **Measured**: crossings
   of superposed trusses lie on octant faces whose face node both parents use (276 of 276 at
   seed 0, library of 200 chains), so in practice every crossing superposition is rejected;
   splits happen only where a free node fits (tested on constructed cases).
5. Every kept truss passes :meth:`Truss.problems` (connected, struts <= sqrt(3)/2, no dangling
   node, no crossings). **Our addition**: it must also span the cell (touch all six octant
   faces); otherwise its mirrored lattice is not connected in all three directions and has zero
   stiffness in some mode (a mechanism), which no stiffness label can describe.
6. Duplicates (same :meth:`Truss.key`: adjacency + offsets rounded to 1e-6) are dropped.

All randomness comes from the generator passed in.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from .octant import (
    ELEMENTARY_LATTICES,
    FREE,
    MAX_STRUT_LENGTH,
    N_NODES,
    NODE_INDEX,
    NODES,
    CoincidentNodesError,
    CrossingStrutsError,
    DanglingNodeError,
    DisconnectedTrussError,
    StrutTooLongError,
    Truss,
    connected_batch,
    connectivity_problem,
    crossing_any_batch,
    elementary,
    segment_distance,
    spans_cell_batch,
)

__all__ = [
    "GENERATOR_VERSION",
    "PAPER_STARTING",
    "REJECTION_LABELS",
    "perturb_chain",
    "build_library",
    "library_chains",
    "distinct_library",
    "superpose",
    "superpose_batch",
    "split_intersections",
    "rejection_reason",
    "rejection_reasons",
    "generate",
    "Distinct",
]

GENERATOR_VERSION = "zheng2023-generator-1"
#: the paper's starting set: octet, BCC and SC as 1x1x1 and 2x2x2 tessellations
PAPER_STARTING = ("sc", "sc_2x2x2", "bcc", "bcc_2x2x2", "octet", "octet_2x2x2")
_REASONS = {
    DisconnectedTrussError: "disconnected",
    StrutTooLongError: "strut_too_long",
    DanglingNodeError: "dangling_node",
    CrossingStrutsError: "crossing_struts",
    CoincidentNodesError: "coincident_nodes",
}


#: readable names of the rejection counters (``rejected_<name>`` in a dataset's stats)
REJECTION_LABELS = {
    "dangling_node": "dangling node",
    "strut_too_long": "strut longer than sqrt(3)/2",
    "disconnected": "not one connected component",
    "coincident_nodes": "coincident nodes",
    "crossing_struts": "crossing struts",
    "crossing_node_in_use": "crossing, its node in use",
    "overlap_not_collinear": "overlap, not collinear",
    "crossing_unresolved": "crossing, unresolved",
    "mechanism_not_spanning": "does not span the cell",
    "not_spanning": "does not span the cell",
    "mechanism_fe": "mechanism (FE)",
    "invalid": "invalid",
    "duplicates": "duplicate",
}


def rejection_reason(t: Truss, check_crossings: bool = True) -> str | None:
    """The first violated constraint as a short name, or None if the truss is kept
    (``check_crossings=False``: the caller has checked crossings already).

    The checks run cheapest first: dangling node, strut length, coincident nodes and
    connectivity, crossings, spanning the cell. A truss is kept exactly when
    :meth:`Truss.problems` finds nothing and it spans the cell; the name is the first check
    it fails in this order.
    """
    deg = t.full_degrees()
    if (deg[t.used] < 2).any():
        return "dangling_node"
    if (t.strut_lengths > MAX_STRUT_LENGTH + 1e-9).any():
        return "strut_too_long"
    found = connectivity_problem([t])
    if found is not None:
        return _REASONS.get(type(found[1]), "invalid")
    if check_crossings and len(t.crossing_pairs()):
        return "crossing_struts"
    if not t.spans_cell():
        return "mechanism_not_spanning"
    return None


def rejection_reasons(adjacency, offsets, check_crossings=True) -> list[str | None]:
    """:func:`rejection_reason` for a batch of ``(B, 27, 27)`` adjacencies and ``(B, 27, 3)``
    offsets, vectorized, with the same checks in the same order (so the same answers;
    tested); ``check_crossings`` a bool or a (B,) bool array."""
    A = np.asarray(adjacency, bool)
    B = len(A)
    P = NODES + np.asarray(offsets, float)
    used = A.any(axis=2)
    # full degrees (Truss.full_degrees for the batch)
    d = P[:, :, None, :] - P[:, None, :, :]  # (B, 27, 27, 3)
    on = (np.abs(P) < 1e-12) | (np.abs(P - 1.0) < 1e-12)
    off_plane = on[:, :, None, :] & (np.abs(d) > 1e-12)
    deg = (A * 2 ** off_plane.sum(axis=3)).sum(axis=2)
    dangling = ((deg < 2) & used).any(axis=1)
    dist = np.sqrt((d * d).sum(axis=3))
    too_long = (A & (dist > MAX_STRUT_LENGTH + 1e-9)).any(axis=(1, 2))
    # connectivity_problem's checks: no struts, coincident used nodes, one component
    empty = ~used.any(axis=1)
    close = (dist < 1e-9) & used[:, :, None] & used[:, None, :] & ~np.eye(N_NODES, dtype=bool)
    coincident = close.any(axis=(1, 2))
    disconnected = ~connected_batch(A, used)
    crossing = np.zeros(B, bool)
    check = np.broadcast_to(np.asarray(check_crossings, bool), (B,))
    rest = ~(dangling | too_long | empty | coincident | disconnected) & check
    if rest.any():
        crossing[rest] = crossing_any_batch(A[rest], P[rest] - NODES)
    spans = spans_cell_batch(A, P - NODES)
    # the checks in rejection_reason's order: each truss gets the name of the first it fails
    failed = np.stack([dangling, too_long, empty, coincident, disconnected, crossing, ~spans])
    names = ("dangling_node", "strut_too_long", "disconnected", "coincident_nodes",
             "disconnected", "crossing_struts", "mechanism_not_spanning")  # fmt: skip
    first = np.argmax(failed, axis=0)
    out: list[str | None] = [names[f] if failed[f, b] else None for b, f in enumerate(first)]
    return out


def _random_offsets(rng, offsets, fraction=0.3):
    new = offsets.copy()
    redraw = rng.random(N_NODES) < fraction
    lam = rng.uniform(-0.5, 0.5, size=(N_NODES, 3))
    new[redraw] = np.where(FREE[redraw], lam[redraw], 0.0)
    return new


#: the topology moves of a perturbation step (drawn with ``rng.choice``, as from the list)
_MOVES = np.array(["insert_node", "remove_node", "add_strut", "remove_strut"])


def _move(rng, t: Truss) -> Truss:
    A = t.adjacency.astype(np.int8).copy()
    off = t.offsets
    used = np.flatnonzero(t.used)
    unused = np.flatnonzero(~t.used)
    P = t.positions
    op = rng.choice(_MOVES)
    if op == "insert_node" and len(unused):
        k = int(rng.choice(unused))
        off = off.copy()
        off[k] = np.where(FREE[k], rng.uniform(-0.5, 0.5, 3), 0.0)
        d = np.linalg.norm(P[used] - (NODES[k] + off[k]), axis=1)
        near = used[np.argsort(d)][: int(rng.integers(1, 4))]
        A[k, near] = A[near, k] = 1
    elif op == "remove_node" and len(used) > 2:
        k = int(rng.choice(used))
        A[k, :] = A[:, k] = 0
    elif op == "add_strut" and len(used) > 1:
        a, b = rng.choice(used, size=2, replace=False)
        A[a, b] = A[b, a] = 1
    elif op == "remove_strut" and t.n_struts > 1:
        a, b = t.edges[int(rng.integers(t.n_struts))]
        A[a, b] = A[b, a] = 0
    # valid by construction (symmetric edits between distinct nodes, offsets drawn in range
    # along free axes): skip the constructor's checks
    return Truss._unchecked(A, _random_offsets(rng, off))


def perturb_chain(
    rng: np.random.Generator, start: Truss, iterations: int = 10, stats=None, attempts: int = 10
):
    """The kept states of one perturbation chain (list of :class:`Truss`).

    Each iteration proposes random moves until one keeps the truss valid (at most
    ``attempts``; if none does, the chain stays where it is for that iteration).
    """
    out = []
    t = start
    for _ in range(iterations):
        for _ in range(attempts):
            cand = _move(rng, t)
            reason = rejection_reason(cand)
            if stats is not None:
                stats["perturbations"] += 1
                stats[f"perturb_rejected_{reason}" if reason else "perturb_kept"] += 1
            if reason is None:
                t = cand
                out.append(t)
                break
    return out


def build_library(rng: np.random.Generator, chains: int, iterations: int = 10, stats=None,
                  progress: bool = False, starting=PAPER_STARTING):  # fmt: skip
    """The preliminary library: ``chains`` perturbation chains, each from a random lattice of
    ``starting`` (names of :data:`ELEMENTARY_LATTICES`), plus the starting lattices themselves;
    de-duplicated, in generation order (``progress``: a tqdm bar over the chains)."""
    stats = stats if stats is not None else Counter()
    names = list(starting)
    unknown = set(names) - set(ELEMENTARY_LATTICES)
    if unknown or not names:
        raise ValueError(
            f"unknown starting lattices {sorted(unknown)}; choose from {list(ELEMENTARY_LATTICES)}"
        )
    lib = [elementary(n) for n in names]
    it = range(chains)
    if progress:
        from tqdm.auto import tqdm

        it = tqdm(it, desc="library chains", unit="chain")
    for _ in it:
        lib += perturb_chain(
            rng, elementary(names[int(rng.integers(len(names)))]), iterations, stats
        )
    return distinct_library(lib, stats)


def distinct_library(lib, stats) -> list[Truss]:
    """The library's trusses without repeats (same :meth:`Truss.key`), first occurrence kept, in
    order; counts ``library_duplicates`` and ``library`` in ``stats``."""
    seen, unique = set(), []
    for t in lib:
        key = t.key()
        if key not in seen:
            seen.add(key)
            unique.append(t)
    stats["library_duplicates"] += len(lib) - len(unique)
    stats["library"] = len(unique)
    return unique


def library_chains(seed: int, first: int, count: int, iterations: int = 10,
                   starting=PAPER_STARTING, stats=None) -> list[Truss]:  # fmt: skip
    """The kept states of perturbation chains ``first .. first + count - 1`` of the
    per-chain-stream library: chain ``k`` draws everything (its starting lattice, its moves)
    from ``numpy.random.default_rng([seed, 0, k])``, so any block of chains can run anywhere
    and the library is the same whatever the blocks and workers (the shared-stream
    :func:`build_library` must run its chains in order, in one process)."""
    names = list(starting)
    out: list[Truss] = []
    for k in range(first, first + count):
        rng = np.random.default_rng([seed, 0, k])
        out += perturb_chain(rng, elementary(names[int(rng.integers(len(names)))]), iterations,
                             stats)  # fmt: skip
    return out


def superpose(a: Truss, b: Truss) -> Truss:
    """Element-wise OR of the adjacencies; shared nodes take the mean offset."""
    A = a.adjacency | b.adjacency
    both = a.used & b.used
    off = np.where(a.used[:, None], a.offsets, b.offsets)
    off[both] = 0.5 * (a.offsets[both] + b.offsets[both])
    return Truss(A.astype(np.int8), off)


def _candidate_at(x):
    """Candidate node whose type matches point ``x`` (coordinates at 0/1 are fixed), and the
    offsets placing it exactly at ``x``."""
    x = np.where(np.abs(x) < 1e-9, 0.0, np.where(np.abs(x - 1) < 1e-9, 1.0, x))
    nominal = np.where((x == 0) | (x == 1), x, 0.5)
    k = NODE_INDEX[tuple(nominal.tolist())]
    return k, np.where(FREE[k], x - 0.5, 0.0)


def _on_segment(p, a, b, tol=1e-7):
    return segment_distance(p[None], p[None], a[None], b[None])[0] < tol


def split_intersections(t: Truss, max_rounds: int = 30, stats=None) -> Truss | None:
    """Resolve crossing/overlapping struts by inserting nodes (step 4 of the module doc).

    Returns the resolved truss, or None when a crossing cannot be represented. ``stats`` (a
    Counter) counts ``crossing_split`` (nodes inserted at crossings), ``end_node_split``,
    ``overlap_chained`` and, for a None result, ``rejected_crossing_node_in_use``,
    ``rejected_overlap_not_collinear`` or ``rejected_crossing_unresolved``.
    """
    stats = stats if stats is not None else Counter()
    for _ in range(max_rounds):
        pairs = t.crossing_pairs()
        if not len(pairs):
            return t
        A = t.adjacency.astype(np.int8).copy()
        off = t.offsets.copy()
        P = t.positions
        (a, b), (c, d) = t.edges[pairs[0, 0]], t.edges[pairs[0, 1]]
        ends = {a, b} & {c, d}
        if ends:  # collinear overlap from a shared node: chain the shorter into the longer
            s = ends.pop()
            u = b if a == s else a
            v = d if c == s else c
            if np.linalg.norm(P[u] - P[s]) > np.linalg.norm(P[v] - P[s]):
                u, v = v, u
            if not _on_segment(P[u], P[s], P[v]):
                stats["rejected_overlap_not_collinear"] += 1
                return None
            A[s, v] = A[v, s] = 0
            A[u, v] = A[v, u] = 1
            stats["overlap_chained"] += 1
        else:
            # an end node lying inside the other strut: split that strut there
            split = None
            for node, (p, q) in ((c, (a, b)), (d, (a, b)), (a, (c, d)), (b, (c, d))):
                if _on_segment(P[node], P[p], P[q]):
                    split = (node, p, q)
                    break
            if split is not None:
                node, p, q = split
                A[p, q] = A[q, p] = 0
                A[p, node] = A[node, p] = A[node, q] = A[q, node] = 1
                stats["end_node_split"] += 1
            else:
                x = _crossing_point(P[a], P[b], P[c], P[d])
                k, ok = _candidate_at(x)
                if t.used[k]:
                    stats["rejected_crossing_node_in_use"] += 1
                    return None  # the candidate node of that type is taken
                off[k] = ok
                A[a, b] = A[b, a] = A[c, d] = A[d, c] = 0
                for e in (a, b, c, d):
                    A[e, k] = A[k, e] = 1
                stats["crossing_split"] += 1
        try:
            t = Truss(A, off)
        except ValueError:
            stats["rejected_crossing_unresolved"] += 1
            return None
    stats["rejected_crossing_unresolved"] += 1
    return None


def _crossing_point(p1, q1, p2, q2):
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, b = d1 @ d1, d2 @ d2, d1 @ d2
    c, f = d1 @ r, d2 @ r
    den = a * e - b * b
    s = np.clip((b * f - c * e) / den, 0, 1) if den > 1e-14 else 0.0
    tt = np.clip((b * s + f) / e, 0, 1)
    return 0.5 * ((p1 + s * d1) + (p2 + tt * d2))


class Distinct:
    """Trusses kept in order of arrival with their parents; a truss whose :meth:`Truss.key`
    was seen before is dropped and counted in ``stats["duplicates"]``."""

    def __init__(self, stats):
        self.trusses, self.parents, self.seen, self.stats = [], [], set(), stats

    def __len__(self) -> int:
        return len(self.trusses)

    def add(self, t: Truss, parents) -> bool:
        key = t.key()
        if key in self.seen:
            self.stats["duplicates"] += 1
            return False
        self.seen.add(key)
        self.trusses.append(t)
        self.parents.append(parents)
        return True

    def result(self) -> tuple[list[Truss], np.ndarray]:
        """``(trusses, (n, 2) parents)``; adds the count to ``stats["kept"]``."""
        self.stats["kept"] += len(self.trusses)
        return self.trusses, np.array(self.parents, dtype=np.int64).reshape(-1, 2)


def _library_arrays(library) -> tuple[np.ndarray, np.ndarray]:
    """``(L, 27, 27)`` adjacency and ``(L, 27, 3)`` offsets of a library: its arrays where it
    has them (:class:`~trussdesign.trusses.generators` passes them), else stacked trusses."""
    if hasattr(library, "adjacency") and hasattr(library, "offsets"):
        return np.asarray(library.adjacency), np.asarray(library.offsets, float)
    return np.stack([t.adjacency for t in library]), np.stack([t.offsets for t in library])


def superpose_batch(adjacency, offsets, pairs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`superpose` of library entries ``pairs`` (B, 2), vectorized: ``(B, 27, 27)``
    adjacency, ``(B, 27, 3)`` offsets and (B,) ``ok``, False where a parent is not a valid
    truss (where :func:`superpose` raises). Same arithmetic, so the same arrays."""
    from .octant import valid_arrays_batch

    Aa, Ab = adjacency[pairs[:, 0]], adjacency[pairs[:, 1]]
    Oa, Ob = offsets[pairs[:, 0]], offsets[pairs[:, 1]]
    ok = valid_arrays_batch(Aa, Oa) & valid_arrays_batch(Ab, Ob)
    Aa, Ab = Aa.astype(bool), Ab.astype(bool)
    ua, ub = Aa.any(axis=2), Ab.any(axis=2)
    O = np.where(ua[..., None], Oa, Ob)
    both = ua & ub
    O[both] = 0.5 * (Oa[both] + Ob[both])
    return Aa | Ab, O, ok


def generate(rng: np.random.Generator, library, count: int, stats=None, max_tries=None,
             batch: int = 512):  # fmt: skip
    """``count`` valid, distinct superposed trusses (fewer if ``max_tries`` runs out).

    One try draws two parents (``rng.integers(len(library), size=2)``) and superposes them;
    a superposition with crossing struts goes through :func:`split_intersections`; the result
    is kept when :func:`rejection_reason` finds nothing and it is not a duplicate. Tries run in
    batches of up to ``batch``, their superpositions, crossing tests and rejection checks
    vectorized over the batch, then walked in order as one at a time, so the trusses, their
    order, the counters and the generator's final state are those of the one-at-a-time loop
    (the draws past the last try are undone; tested).

    Returns
    -------
    trusses : list of Truss
    parents : (n, 2) int array of library indices
    """
    stats = stats if stats is not None else Counter()
    max_tries = max_tries or 50 * count
    adj, off = _library_arrays(library)
    L = len(adj)
    kept = Distinct(stats)
    tries = 0
    while len(kept) < count and tries < max_tries:
        B = int(min(batch, max_tries - tries, max(16, 2 * (count - len(kept)))))
        state = rng.bit_generator.state
        pairs = np.array([rng.integers(L, size=2) for _ in range(B)], dtype=np.int64)
        A, O, ok = superpose_batch(adj, off, pairs)
        crossed = np.zeros(B, bool)
        crossed[ok] = crossing_any_batch(A[ok], O[ok])
        plain = np.flatnonzero(ok & ~crossed)
        reasons: list = [None] * B
        for k, r in zip(plain, rejection_reasons(A[plain], O[plain], False), strict=True):
            reasons[k] = r
        used = B
        for k in range(B):
            tries += 1
            stats["generated"] += 1
            if not ok[k]:
                stats["rejected_invalid"] += 1
                continue
            if crossed[k]:
                stats["had_intersections"] += 1
                t = split_intersections(Truss._unchecked(A[k], O[k]), stats=stats)
                if t is None:
                    continue
                # the split result is crossing-free by construction, checked again anyway
                reason = rejection_reason(t, check_crossings=True)
            else:
                t, reason = None, reasons[k]
            if reason is not None:
                stats[f"rejected_{reason}"] += 1
                continue
            kept.add(t if t is not None else Truss._unchecked(A[k], O[k]),
                     (int(pairs[k, 0]), int(pairs[k, 1])))  # fmt: skip
            if len(kept) >= count:
                used = k + 1
                break
        if used < B:  # undo the draws past the last try
            rng.bit_generator.state = state
            for _ in range(used):
                rng.integers(L, size=2)
    return kept.result()
