"""The 27-node octant representation of Zheng, Kumar & Kochmann (2023).

A truss is defined in the octant ``[0, 1]^3`` and mirrored about the planes ``x = 0``,
``y = 0``, ``z = 0`` into the unit cell ``[-1, 1]^3``, which tiles space periodically. Lengths
are in units of the octant side (the unit cell has side 2; stiffness does not depend on the
unit).

Candidate nodes (the authors' numbering, ``shared/reference/zheng2023/nodes_init.csv``):
within each z-layer ``z = 0, 0.5, 1`` the nine nodes run (0,0) (.5,0) (1,0) (1,.5) (.5,.5)
(0,.5) (0,1) (.5,1) (1,1). A node's *free directions* are the axes along which its nominal
coordinate is 0.5: 8 vertex nodes (none), 12 edge nodes (one), 6 face nodes (two), 1 body node
(node 13, three). Its position is ``0.5 + offset`` along each free direction, with the offset
in natural coordinates, ``-0.5 <= offset <= 0.5``.

* ``adjacency``: (27, 27) symmetric 0/1, zero diagonal; the encoder reads its upper triangle
  *with* the diagonal, row-major (``numpy.triu_indices(27)``): 378 values.
* ``offsets``: (27, 3), zero along fixed directions.
* node features ``x``: the 27 free offsets in node order, axes x, y, z within a node
  (12 edge + 2 x 6 face + 3 body).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..core.lattice import PeriodicLattice, strut_radius

__all__ = [
    "NODES",
    "NODE_TYPE",
    "FREE",
    "FEATURE_INDEX",
    "NODE_INDEX",
    "N_NODES",
    "N_FEATURES",
    "TRIU",
    "MAX_STRUT_LENGTH",
    "ELEMENTARY_LATTICES",
    "Truss",
    "TrussError",
    "DisconnectedTrussError",
    "DanglingNodeError",
    "StrutTooLongError",
    "OffsetRangeError",
    "CrossingStrutsError",
    "CoincidentNodesError",
    "elementary",
    "features_to_offsets",
    "segment_distance",
    "trusses_from_positions",
    "connected_batch",
    "spans_cell_batch",
    "crossing_any_batch",
    "valid_arrays_batch",
    "connectivity_problem",
    "check_trusses",
]

_LAYER = np.array(
    [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [0.5, 0.5], [0, 0.5], [0, 1], [0.5, 1], [1, 1]]
)
#: (27, 3) nominal candidate node positions in the authors' order
NODES = np.array([[x, y, z] for z in (0.0, 0.5, 1.0) for x, y in _LAYER])
NODES.setflags(write=False)
N_NODES = 27
#: (27, 3) bool: the node's free directions (nominal coordinate 0.5)
FREE = NODES == 0.5
FREE.setflags(write=False)
#: "vertex", "edge", "face" or "body" per node
NODE_TYPE = tuple(("vertex", "edge", "face", "body")[k] for k in FREE.sum(axis=1))
#: nominal position (a tuple of 0, 0.5, 1) -> candidate node index: the one node-index table
NODE_INDEX = {tuple(v): k for k, v in enumerate(NODES.tolist())}
# the same table as an array: base-3 code of the nominal position (0, 0.5, 1 -> 0, 1, 2)
_CODE_INDEX = np.empty(27, np.int64)
_CODE_INDEX[(2 * NODES).astype(int) @ np.array([9, 3, 1])] = np.arange(27)
#: (27, 2) (node, axis) of each of the 27 node features, in order
FEATURE_INDEX = np.argwhere(FREE)
N_FEATURES = len(FEATURE_INDEX)
#: row and column indices of the 378 upper-triangle (with diagonal) adjacency entries
TRIU = np.triu_indices(N_NODES)
#: longest strut allowed (Supplementary Note 1): the BCC half-diagonal of the octant
MAX_STRUT_LENGTH = np.sqrt(3.0) / 2.0

_VERTICES = [0, 2, 6, 8, 18, 20, 24, 26]
_FACES = [4, 10, 12, 14, 16, 22]

#: The elementary lattices (Supplementary Fig. 2) as octant edge lists. ``sc``, ``sc_2x2x2``,
#: ``bcc`` and ``octet`` equal the authors' ``sc_A``, ``sc_A_S``, ``bcc_A_S`` and ``fcc_A_S``;
#: ``1x1x1`` means one cubic cell over the mirrored cell [-1, 1]^3, ``2x2x2`` one per octant.
ELEMENTARY_LATTICES: dict[str, list[tuple[int, int]]] = {
    "sc": [(8, 17), (17, 26), (20, 21), (21, 26), (24, 25), (25, 26)],
    "sc_2x2x2": [
        (0, 1),
        (1, 2),
        (2, 3),
        (3, 8),
        (8, 7),
        (7, 6),
        (6, 5),
        (5, 0),
        (18, 19),
        (19, 20),
        (20, 21),
        (21, 26),
        (26, 25),
        (25, 24),
        (24, 23),
        (23, 18),
        (0, 9),
        (9, 18),
        (2, 11),
        (11, 20),
        (6, 15),
        (15, 24),
        (8, 17),
        (17, 26),
    ],
    "bcc": [(0, 13), (13, 26)],
    "bcc_2x2x2": [(13, v) for v in _VERTICES],
    "octet": [
        (2, 4),
        (4, 6),
        (2, 10),
        (10, 18),
        (2, 12),
        (12, 26),
        (6, 14),
        (14, 18),
        (6, 16),
        (16, 26),
        (18, 22),
        (22, 26),
    ],
    "octet_2x2x2": [
        (f, v)
        for f in _FACES
        for v in _VERTICES
        if np.count_nonzero(NODES[f] == NODES[v]) == 1 and np.abs(NODES[f] - NODES[v]).max() <= 0.5
    ]
    + [
        (f, g)
        for a, f in enumerate(_FACES)
        for g in _FACES[a + 1 :]
        if np.count_nonzero(NODES[f] != NODES[g]) == 2
    ],
}


class TrussError(ValueError):
    """An octant truss that violates a constraint; subclasses name which."""


class DisconnectedTrussError(TrussError):
    pass


class DanglingNodeError(TrussError):
    pass


class StrutTooLongError(TrussError):
    pass


class OffsetRangeError(TrussError):
    pass


class CrossingStrutsError(TrussError):
    pass


class CoincidentNodesError(TrussError):
    pass


def _node_name(k: int) -> str:
    return f"node {k} ({NODE_TYPE[k]} at {tuple(float(v) for v in NODES[k])})"


@dataclass(frozen=True, eq=False)
class Truss:
    """An octant truss: which candidate nodes are joined, and where the nodes sit.

    Parameters
    ----------
    adjacency : (27, 27) array of 0/1, symmetric, zero diagonal
    offsets : (27, 3) array, optional
        Natural-coordinate offsets in ``[-0.5, 0.5]`` along free directions, 0 elsewhere.
        Default: all nodes at their nominal positions.
    """

    adjacency: np.ndarray
    offsets: np.ndarray | None = None

    def __post_init__(self):
        A = np.array(self.adjacency)  # a copy: freezing must not touch the caller's array
        if A.shape != (N_NODES, N_NODES):
            raise TrussError(f"adjacency must be 27x27, got {A.shape}")
        if A.dtype != bool:
            if not ((A == 0) | (A == 1)).all():
                raise TrussError("adjacency entries must be 0 or 1")
            A = A.astype(bool)
        if not (A == A.T).all():
            raise TrussError("adjacency must be symmetric")
        if A.diagonal().any():
            k = int(np.flatnonzero(A.diagonal())[0])
            raise TrussError(f"adjacency has a self-loop at {_node_name(k)}")
        off = np.zeros((N_NODES, 3)) if self.offsets is None else np.array(self.offsets, float)
        if off.shape != (N_NODES, 3):
            raise TrussError(f"offsets must be 27x3, got {off.shape}")
        if not np.isfinite(off).all():
            raise OffsetRangeError("offsets must be finite")
        fixed = ~FREE & (off != 0)
        if fixed.any():
            k, ax = np.argwhere(fixed)[0]
            movable = ", ".join("xyz"[a] for a in np.flatnonzero(FREE[k])) or "none"
            raise OffsetRangeError(
                f"{_node_name(int(k))} has offset {off[k, ax]:g} along fixed axis "
                f"{'xyz'[ax]} (movable: {movable})"
            )
        out = np.abs(off) > 0.5 + 1e-12
        if out.any():
            k, ax = np.argwhere(out)[0]
            raise OffsetRangeError(
                f"{_node_name(int(k))} offset {off[k, ax]:g} along {'xyz'[ax]} is outside "
                "[-0.5, 0.5]"
            )
        A.setflags(write=False)
        off.setflags(write=False)
        object.__setattr__(self, "adjacency", A)
        object.__setattr__(self, "offsets", off)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def _unchecked(cls, adjacency, offsets) -> Truss:
        """A truss from arrays the caller has validated ((27, 27) bool, (27, 3) float): the
        batched builders check a whole batch at once and skip ``__post_init__``."""
        t = object.__new__(cls)
        a = np.array(adjacency, dtype=bool)
        o = np.array(offsets, dtype=float)
        a.setflags(write=False)
        o.setflags(write=False)
        object.__setattr__(t, "adjacency", a)
        object.__setattr__(t, "offsets", o)
        return t

    @classmethod
    def from_edges(cls, edges, offsets=None) -> Truss:
        """From an edge list of candidate node indices ``[(i, j), ...]``."""
        edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        if len(edges) and (edges.min() < 0 or edges.max() >= N_NODES):
            raise TrussError(f"edge references node {int(edges.max())}; nodes are 0..26")
        A = np.zeros((N_NODES, N_NODES), dtype=bool)
        A[edges[:, 0], edges[:, 1]] = True
        A[edges[:, 1], edges[:, 0]] = True
        if (edges[:, 0] == edges[:, 1]).any():
            raise TrussError("an edge joins a node to itself")
        return cls(A, offsets)

    @classmethod
    def from_positions(cls, nodes, edges) -> Truss:
        """From node positions in ``[0, 1]^3`` and an edge list into them.

        Each position is assigned to the candidate node of its type: a coordinate equal to 0 or 1
        is fixed there, any other coordinate is a free direction (offset = coordinate - 0.5).
        """
        P = np.asarray(nodes, dtype=float).reshape(-1, 3)
        tol = 1e-9
        if ((P < -tol) | (P > 1 + tol)).any():
            k = int(np.argwhere((P < -tol) | (P > 1 + tol))[0, 0])
            raise OffsetRangeError(f"node {k} at {P[k].tolist()} lies outside the octant [0,1]^3")
        P = np.clip(P, 0.0, 1.0)
        digit = np.where(np.abs(P) < tol, 0, np.where(np.abs(P - 1) < tol, 2, 1))
        cand = _CODE_INDEX[digit @ np.array([9, 3, 1])]
        counts = np.bincount(cand, minlength=N_NODES)
        if (counts > 1).any():
            c = int(np.flatnonzero(counts > 1)[0])
            who = np.flatnonzero(cand == c).tolist()
            raise TrussError(f"input nodes {who} all map to candidate {_node_name(c)}")
        offsets = np.zeros((N_NODES, 3))
        offsets[cand] = np.where(FREE[cand], P - 0.5, 0.0)
        edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        if len(edges) and (edges.min() < 0 or edges.max() >= len(P)):
            raise TrussError(f"edge references node {int(edges.max())}; there are {len(P)} nodes")
        return cls.from_edges(cand[edges], offsets)

    @classmethod
    def from_features(cls, adjacency, features) -> Truss:
        """From an adjacency and the 27-vector of node features."""
        return cls(adjacency, features_to_offsets(features))

    @classmethod
    def from_triangle(cls, triangle, offsets) -> Truss:
        """From the 378-vector adjacency upper triangle (with diagonal, 0/1; the diagonal is
        ignored) and the (27, 3) node offsets (octant units)."""
        a = np.asarray(triangle).reshape(-1)
        if a.shape != (len(TRIU[0]),):
            raise TrussError(f"adjacency triangle must have {len(TRIU[0])} entries, got {a.size}")
        A = np.zeros((N_NODES, N_NODES), dtype=np.int8)
        A[TRIU] = a != 0
        np.fill_diagonal(A, 0)
        return cls(A | A.T, offsets)

    @classmethod
    def from_vectors(cls, adjacency_vector, features, threshold: float = 0.5) -> Truss:
        """From the 378-vector adjacency upper triangle (with diagonal; probabilities allowed,
        thresholded at ``threshold``; the diagonal is ignored) and the node features."""
        a = np.asarray(adjacency_vector, dtype=float).reshape(-1)
        if a.shape != (len(TRIU[0]),):
            raise TrussError(f"adjacency vector must have {len(TRIU[0])} entries, got {a.size}")
        A = np.zeros((N_NODES, N_NODES), dtype=np.int8)
        A[TRIU] = a > threshold
        np.fill_diagonal(A, 0)
        A = A | A.T
        return cls(A, features_to_offsets(features))

    # ------------------------------------------------------------------ views
    @cached_property
    def edges(self) -> np.ndarray:
        """(M, 2) candidate node pairs ``i < j``."""
        return np.argwhere(np.triu(self.adjacency, 1))

    @property
    def n_struts(self) -> int:
        return len(self.edges)

    @cached_property
    def positions(self) -> np.ndarray:
        """(27, 3) node positions in the octant."""
        return NODES + self.offsets

    @cached_property
    def used(self) -> np.ndarray:
        """(27,) bool: nodes that carry at least one strut."""
        return self.adjacency.any(axis=1)

    @property
    def node_features(self) -> np.ndarray:
        """The 27 node features ``x`` (free offsets in node order)."""
        return self.offsets[FEATURE_INDEX[:, 0], FEATURE_INDEX[:, 1]].copy()

    @property
    def adjacency_vector(self) -> np.ndarray:
        """The 378 upper-triangle (with diagonal) entries of the adjacency, float."""
        return self.adjacency[TRIU].astype(float)

    @cached_property
    def strut_lengths(self) -> np.ndarray:
        """(M,) length of each strut in the octant (octant units)."""
        P = self.positions
        return np.linalg.norm(P[self.edges[:, 1]] - P[self.edges[:, 0]], axis=1)

    @cached_property
    def strut_weights(self) -> np.ndarray:
        """(M,) ``1 / 2^k`` where ``k`` counts the mirror planes (x, y, z = 0 or 1) that
        contain the strut: the share of the strut that belongs to this octant."""
        P = self.positions[self.edges]
        a, b = P[:, 0], P[:, 1]
        on = (np.abs(a - b) < 1e-12) & ((np.abs(a) < 1e-12) | (np.abs(a - 1) < 1e-12))
        return 0.5 ** on.sum(axis=1)

    def radius_for_density(self, relative_density: float) -> float:
        """The strut radius (octant units) at which the mirrored lattice has
        ``relative_density``: the octant's strut length, each strut weighted by its share
        :attr:`strut_weights`, fills the fraction of the unit octant
        (:func:`trussdesign.core.lattice.strut_radius`; the FE uses the same radius)."""
        length = (self.strut_weights * self.strut_lengths).sum()
        return float(strut_radius(relative_density, length))

    def key(self, decimals: int = 6) -> bytes:
        """A canonical key (adjacency bits + rounded offsets of used nodes) for de-duplication."""
        off = np.where(self.used[:, None], np.round(self.offsets, decimals), 0.0) + 0.0
        return np.packbits(self.adjacency[TRIU]).tobytes() + off.astype("<f8").tobytes()

    def to_dict(self) -> dict:
        """``{"octant": {"nodes": ..., "edges": ...}}`` of the used nodes (CLI JSON format)."""
        used = np.flatnonzero(self.used)
        remap = -np.ones(N_NODES, dtype=np.int64)
        remap[used] = np.arange(len(used))
        return {
            "octant": {
                "nodes": self.positions[used].tolist(),
                "edges": remap[self.edges].tolist(),
            }
        }

    # ------------------------------------------------------------------ mirroring
    def to_lattice(self) -> PeriodicLattice:
        """The mirrored periodic lattice: cell ``2 I`` (``[-1, 1]^3``), nodes merged across mirror
        planes and periodic faces, each strut of the infinite lattice listed once."""
        P = self.positions
        e = self.edges
        signs = np.array([[sx, sy, sz] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)])
        a = (P[e[:, 0]][None] * signs[:, None]).reshape(-1, 3)
        b = (P[e[:, 1]][None] * signs[:, None]).reshape(-1, 3)
        ends = np.concatenate([a, b])
        wrap = np.floor((ends + 1.0) / 2.0 + 1e-12).astype(np.int64)
        exact = ends - 2.0 * wrap
        # merge on a rounded key, keep the exact coordinates (rounding would move nodes)
        _, first, inv = np.unique(
            np.round(exact, 9) + 0.0, axis=0, return_index=True, return_inverse=True
        )
        nodes = exact[first]
        inv = inv.reshape(-1)
        m = len(a)
        edges = np.column_stack([inv[:m], inv[m:]])
        images = wrap[m:] - wrap[:m]
        return PeriodicLattice(2.0 * np.eye(3), nodes, edges, images).canonical()

    def mirrored(self) -> tuple[np.ndarray, np.ndarray]:
        """Nodes ``(n, 3)`` and edges ``(m, 2)`` of the mirrored unit cell on ``[-1, 1]^3`` for
        drawing (nodes on opposite cell faces kept apart; coincident mirror nodes merged)."""
        P = self.positions
        e = self.edges
        signs = np.array([[sx, sy, sz] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)])
        pts = np.round((P[None] * signs[:, None]).reshape(-1, 3), 10) + 0.0
        nodes, inv = np.unique(pts, axis=0, return_inverse=True)
        inv = inv.reshape(len(signs), N_NODES)
        edges = np.concatenate([inv[s][e] for s in range(len(signs))])
        edges = np.unique(np.sort(edges, axis=1), axis=0)
        used = np.unique(edges)
        remap = -np.ones(len(nodes), dtype=np.int64)
        remap[used] = np.arange(len(used))
        return nodes[used], remap[edges]

    def spans_cell(self) -> bool:
        """True when used nodes touch all six octant faces, the condition for the mirrored
        lattice of a connected octant truss to be one network connected in all three
        directions (otherwise it has zero stiffness in some mode: a mechanism)."""
        return bool(spans_cell_batch(self.adjacency[None], self.offsets[None])[0])

    # ------------------------------------------------------------------ validity
    def full_degrees(self) -> np.ndarray:
        """(27,) strut count at each node in the mirrored lattice (mirror images included).

        A strut from node ``k`` to ``m`` appears ``2^s`` times at ``k``, where ``s`` counts the
        mirror planes through ``k`` that do not contain ``m`` (each reflection in such a plane
        maps the strut to a distinct one through ``k``).
        """
        P = self.positions
        on = (np.abs(P) < 1e-12) | (np.abs(P - 1.0) < 1e-12)  # (27, 3) node on plane of axis
        off_plane = on[:, None, :] & (np.abs(P[:, None, :] - P[None, :, :]) > 1e-12)
        images = 2 ** off_plane.sum(axis=2)
        return (self.adjacency * images).sum(axis=1)

    def _full_degrees_from_lattice(self) -> np.ndarray:
        """Reference implementation of :meth:`full_degrees` through :meth:`to_lattice`."""
        lat = self.to_lattice()
        deg_lat = np.bincount(lat.edges.ravel(), minlength=len(lat.nodes))
        P = self.positions
        wrap = np.floor((P + 1.0) / 2.0 + 1e-12)
        canon = np.round(P - 2.0 * wrap, 9) + 0.0
        lookup = {tuple(v): k for k, v in enumerate((np.round(lat.nodes, 9) + 0.0).tolist())}
        deg = np.zeros(N_NODES, dtype=np.int64)
        for k in np.flatnonzero(self.used):
            deg[k] = deg_lat[lookup[tuple(canon[k].tolist())]]
        return deg

    def crossing_pairs(self, tol: float = 1e-6) -> np.ndarray:
        """(K, 2) strut index pairs that cross, touch or overlap away from a shared node."""
        e = self.edges
        m = len(e)
        if m < 2:
            return np.zeros((0, 2), dtype=np.int64)
        i, j = _pair_indices(m)
        bad = _bad_pairs(self.positions[e], e, i, j, tol)
        return np.column_stack([i[bad], j[bad]])

    def problems(self, check_crossings: bool = True) -> list[TrussError]:
        """Every violated constraint of Supplementary Note 1, as exceptions (not raised)."""
        out: list[TrussError] = []
        found = connectivity_problem([self])  # no struts, coincident nodes, components
        if found is not None:
            out.append(found[1])
            if not isinstance(found[1], DisconnectedTrussError) or not self.used.any():
                return out  # coincident nodes or no struts: the rest is undefined
        used = np.flatnonzero(self.used)
        L = self.strut_lengths
        long = np.flatnonzero(L > MAX_STRUT_LENGTH + 1e-9)
        if len(long):
            a, b = self.edges[long[0]]
            out.append(
                StrutTooLongError(
                    f"strut {a}-{b} has length {L[long[0]]:.4f} > sqrt(3)/2 "
                    f"({len(long)} struts too long)"
                )
            )
        deg = self.full_degrees()
        dangling = used[deg[used] < 2]
        if len(dangling):
            out.append(
                DanglingNodeError(
                    f"{_node_name(int(dangling[0]))} has {int(deg[dangling[0]])} strut in the "
                    f"mirrored lattice (needs >= 2); dangling nodes: {dangling.tolist()}"
                )
            )
        if check_crossings:
            cross = self.crossing_pairs()
            if len(cross):
                (a, b), (c, d2) = self.edges[cross[0, 0]], self.edges[cross[0, 1]]
                out.append(
                    CrossingStrutsError(
                        f"struts {a}-{b} and {c}-{d2} cross or overlap ({len(cross)} such pairs)"
                    )
                )
        return out

    def check_connected(self) -> Truss:
        """Raise :class:`DisconnectedTrussError` unless the used nodes form one component
        (:class:`CoincidentNodesError` where two used nodes coincide); return self."""
        check_trusses([self])
        return self

    def validate(self, check_crossings: bool = True) -> Truss:
        """Raise the first violated constraint (a :class:`TrussError` subclass); return self."""
        probs = self.problems(check_crossings)
        if probs:
            raise probs[0]
        return self

    @property
    def is_valid(self) -> bool:
        return not self.problems()

    def __repr__(self) -> str:
        return f"Truss({self.n_struts} struts, {int(self.used.sum())} nodes)"


@functools.lru_cache(maxsize=512)
def _pair_indices(m: int) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.triu_indices(m, 1)``, cached (the pairs of ``m`` struts)."""
    i, j = np.triu_indices(m, 1)
    i.setflags(write=False)
    j.setflags(write=False)
    return i, j


def _bad_pairs(ends, e, i, j, tol) -> np.ndarray:
    """(K,) True where struts ``i[k]`` and ``j[k]`` (rows of ``e``, (m, 2) node indices, with
    end positions ``ends`` (m, 2, 3)) cross, touch or overlap away from a shared node."""
    a0, a1, b0, b1 = e[i, 0], e[i, 1], e[j, 0], e[j, 1]
    shared = (a0 == b0) | (a0 == b1) | (a1 == b0) | (a1 == b1)
    bad = np.zeros(len(i), dtype=bool)
    # only struts whose bounding boxes overlap (within tol) can come closer than tol: narrowed
    # axis by axis (the same comparisons as all three at once, on fewer pairs)
    lo, hi = ends.min(axis=1), ends.max(axis=1)
    hi_tol = hi + tol
    k = np.flatnonzero(~shared)
    for ax in range(3):
        lo_a, hi_a = lo[:, ax], hi_tol[:, ax]
        ik, jk = i[k], j[k]
        k = k[(lo_a[ik] <= hi_a[jk]) & (lo_a[jk] <= hi_a[ik])]
    if len(k):
        ei, ej = ends[i[k]], ends[j[k]]
        bad[k] = segment_distance(ei[:, 0], ei[:, 1], ej[:, 0], ej[:, 1]) < tol
    # struts sharing one node overlap when they leave it in the same direction
    s = np.flatnonzero(shared)
    if len(s):
        ea, eb = e[i[s]], e[j[s]]
        pa, pb = ends[i[s]], ends[j[s]]
        a_first = (ea[:, :1] == eb).any(axis=1)  # the common node is the first end of a
        pc = np.where(a_first[:, None], pa[:, 0], pa[:, 1])
        common = np.where(a_first, ea[:, 0], ea[:, 1])
        u = np.where((ea[:, 0] == common)[:, None], pa[:, 1], pa[:, 0]) - pc
        v = np.where((eb[:, 0] == common)[:, None], pb[:, 1], pb[:, 0]) - pc
        cos = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
        bad[s] = cos > 1 - 1e-9
    return bad


def valid_arrays_batch(adjacency, offsets) -> np.ndarray:
    """(B,) bool: each ``(27, 27)`` adjacency and ``(27, 3)`` offsets pass the checks of
    :class:`Truss` (entries 0/1, symmetric, no self-loop, finite offsets, zero along fixed
    axes, within [-0.5, 0.5]), vectorized."""
    A = np.asarray(adjacency)
    O = np.asarray(offsets, float)
    ok = ((A == 0) | (A == 1)).all(axis=(1, 2)) if A.dtype != bool else np.ones(len(A), bool)
    Ab = A.astype(bool)
    ok &= (Ab == Ab.transpose(0, 2, 1)).all(axis=(1, 2))
    ok &= ~np.diagonal(Ab, axis1=1, axis2=2).any(axis=1)
    with np.errstate(invalid="ignore"):
        ok &= np.isfinite(O).all(axis=(1, 2))
        ok &= ~(~FREE & (O != 0)).any(axis=(1, 2))
        ok &= ~(np.abs(O) > 0.5 + 1e-12).any(axis=(1, 2))
    return ok


def crossing_any_batch(adjacency, offsets, tol: float = 1e-6) -> np.ndarray:
    """(B,) bool: each truss has a pair of struts that cross, touch or overlap away from a
    shared node (``len(Truss.crossing_pairs()) > 0`` for a batch of ``(B, 27, 27)``
    adjacencies and ``(B, 27, 3)`` offsets; the same arithmetic, so the same answer)."""
    A = np.asarray(adjacency, bool)
    B = len(A)
    b, r, c = np.nonzero(np.triu(A, 1))  # every truss's struts, in Truss.edges order
    m = np.bincount(b, minlength=B)
    start = np.cumsum(m) - m
    ii, jj, owner = [], [], []
    for t in np.flatnonzero(m >= 2):
        i, j = _pair_indices(int(m[t]))
        ii.append(i + start[t])
        jj.append(j + start[t])
        owner.append(np.full(len(i), t))
    out = np.zeros(B, dtype=bool)
    if not ii:
        return out
    i, j, owner = np.concatenate(ii), np.concatenate(jj), np.concatenate(owner)
    P = NODES + np.asarray(offsets, float)
    e = np.column_stack([r, c])
    ends = np.stack([P[b, r], P[b, c]], axis=1)
    out[np.unique(owner[_bad_pairs(ends, e, i, j, tol)])] = True
    return out


def features_to_offsets(features) -> np.ndarray:
    """The (27, 3) offsets of a 27-vector of node features (clipped to [-0.5, 0.5])."""
    x = np.asarray(features, dtype=float).reshape(-1)
    if x.shape != (N_FEATURES,):
        raise TrussError(f"node features must have {N_FEATURES} entries, got {x.size}")
    off = np.zeros((N_NODES, 3))
    off[FEATURE_INDEX[:, 0], FEATURE_INDEX[:, 1]] = np.clip(x, -0.5, 0.5)
    return off


def elementary(name: str) -> Truss:
    """One of :data:`ELEMENTARY_LATTICES` as a :class:`Truss` (nodes at nominal positions)."""
    try:
        return Truss.from_edges(ELEMENTARY_LATTICES[name])
    except KeyError:
        raise ValueError(
            f"unknown elementary lattice {name!r}; choose from {list(ELEMENTARY_LATTICES)}"
        ) from None


def segment_distance(p1, q1, p2, q2) -> np.ndarray:
    """Shortest distance between segments p1q1 and p2q2 (vectorized, Ericson 2005, 5.1.9)."""
    d1 = q1 - p1
    d2 = q2 - p2
    r = p1 - p2
    a = (d1 * d1).sum(1)
    e = (d2 * d2).sum(1)
    f = (d2 * r).sum(1)
    c = (d1 * r).sum(1)
    b = (d1 * d2).sum(1)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-14 * a * e, np.clip((b * f - c * e) / denom, 0, 1), 0.0)
        t = (b * s + f) / e
        s = np.where(t < 0, np.clip(-c / a, 0, 1), np.where(t > 1, np.clip((b - c) / a, 0, 1), s))
        t = np.clip(t, 0, 1)
    diff = (p1 + d1 * s[:, None]) - (p2 + d2 * t[:, None])
    return np.linalg.norm(diff, axis=1)


def trusses_from_positions(nodes, counts, edges, edge_counts) -> list[Truss]:
    """:meth:`Truss.from_positions` for a batch, vectorized: the same checks (nodes inside the
    octant, one input node per candidate node, edge indices in range, no self-loops).

    Parameters
    ----------
    nodes : (sum n_b, 3) float, every truss's node positions one after the other
    counts : (B,) int, nodes per truss
    edges : (sum m_b, 2) int, every truss's edges into its own nodes
    edge_counts : (B,) int, edges per truss

    Raises
    ------
    TrussError
        The error :meth:`Truss.from_positions` raises for the first bad truss, its message
        prefixed ``"truss <b>: "``.
    """
    P = np.asarray(nodes, float).reshape(-1, 3)
    counts, edge_counts = np.asarray(counts, np.int64), np.asarray(edge_counts, np.int64)
    E = np.asarray(edges, np.int64).reshape(-1, 2)
    B = len(counts)
    tol = 1e-9
    owner = np.repeat(np.arange(B), counts)
    e_owner = np.repeat(np.arange(B), edge_counts)
    start = np.cumsum(counts) - counts
    bad = np.zeros(B, bool)
    np.logical_or.at(bad, owner, ((P < -tol) | (P > 1 + tol)).any(axis=1))
    raw, P = P, np.clip(P, 0.0, 1.0)
    digit = np.where(np.abs(P) < tol, 0, np.where(np.abs(P - 1) < tol, 2, 1))
    cand = _CODE_INDEX[digit @ np.array([9, 3, 1])]
    hits = np.bincount(owner * N_NODES + cand, minlength=B * N_NODES).reshape(B, N_NODES)
    bad |= (hits > 1).any(axis=1)
    bad |= (counts == 0) | (edge_counts == 0)
    np.logical_or.at(bad, e_owner, ((E < 0) | (E >= counts[e_owner, None])).any(axis=1))
    if bad.any():
        b = int(np.flatnonzero(bad)[0])
        lo, hi = start[b], start[b] + counts[b]
        e0 = int(edge_counts[:b].sum())
        try:
            Truss.from_positions(raw[lo:hi], E[e0 : e0 + edge_counts[b]])
        except TrussError as err:
            raise type(err)(f"truss {b}: {err}") from None
        raise TrussError(f"truss {b}: no nodes or no edges")
    ce = cand[start[e_owner, None] + E]  # (M, 2) candidate nodes of every edge
    if (ce[:, 0] == ce[:, 1]).any():
        b = int(e_owner[np.flatnonzero(ce[:, 0] == ce[:, 1])[0]])
        raise TrussError(f"truss {b}: an edge joins a node to itself")
    A = np.zeros(B * N_NODES * N_NODES, bool)
    base = e_owner * N_NODES * N_NODES
    A[base + ce[:, 0] * N_NODES + ce[:, 1]] = True
    A[base + ce[:, 1] * N_NODES + ce[:, 0]] = True
    A = A.reshape(B, N_NODES, N_NODES)
    off = np.zeros((B, N_NODES, 3))
    off[owner, cand] = np.where(FREE[cand], P - 0.5, 0.0)
    # checked above: skip __post_init__'s per-truss checks
    out = [Truss._unchecked(A[b], off[b]) for b in range(B)]
    return out


def connected_batch(adjacency, used=None) -> np.ndarray:
    """(B,) True where the used nodes of each (27, 27) adjacency form one connected component
    (vectorized: the reachability closure by five boolean matrix squarings, paths of length up
    to 32 >= 27). A graph without struts is not connected."""
    A = np.asarray(adjacency, bool)
    used = A.any(axis=2) if used is None else used
    R = (A | np.eye(A.shape[1], dtype=bool)).astype(np.float32)
    for _ in range(5):
        R = np.minimum(R @ R, 1.0)
    first = np.argmax(used, axis=1)
    reach = R[np.arange(len(A)), first] > 0
    return (reach | ~used).all(axis=1) & used.any(axis=1)


def spans_cell_batch(adjacency, offsets) -> np.ndarray:
    """(B,) bool: the used nodes of each truss touch all six octant faces
    (:meth:`Truss.spans_cell` for a batch of ``(B, 27, 27)`` adjacencies and ``(B, 27, 3)``
    offsets)."""
    A = np.asarray(adjacency, bool)
    P = NODES + np.asarray(offsets, float)
    used = A.any(axis=2)[..., None]
    lo = ((np.abs(P) < 1e-12) & used).any(axis=1)
    hi = ((np.abs(P - 1) < 1e-12) & used).any(axis=1)
    return lo.all(axis=1) & hi.all(axis=1)


def connectivity_problem(trusses) -> tuple[int, TrussError] | None:
    """The first truss of a batch whose used nodes coincide (:class:`CoincidentNodesError`)
    or do not form one component (:class:`DisconnectedTrussError`), as ``(index, error)``;
    None when all pass. Vectorized over the batch."""
    if not len(trusses):
        return None
    A = np.stack([t.adjacency for t in trusses])
    P = np.stack([t.positions for t in trusses])
    used = A.any(axis=2)
    empty = ~used.any(axis=1)
    d = np.linalg.norm(P[:, :, None] - P[:, None], axis=-1)
    close = (d < 1e-9) & used[:, :, None] & used[:, None, :] & ~np.eye(N_NODES, dtype=bool)
    bad = np.flatnonzero(empty | close.any(axis=(1, 2)) | ~connected_batch(A, used))
    if not len(bad):
        return None
    b = int(bad[0])
    if empty[b]:
        return b, DisconnectedTrussError("truss has no struts")
    if close[b].any():
        i, j = np.argwhere(close[b])[0]
        return b, CoincidentNodesError(f"{_node_name(i)} and {_node_name(j)} coincide")
    from scipy.sparse.csgraph import connected_components

    u = np.flatnonzero(used[b])
    ncomp, labels = connected_components(A[b][np.ix_(u, u)], directed=False)
    return b, DisconnectedTrussError(
        f"truss has {ncomp} connected components (node counts {np.bincount(labels).tolist()}); "
        "exactly one is required"
    )


def check_trusses(trusses, first_index: int = 0, where: str = "truss") -> None:
    """Raise :func:`connectivity_problem`'s error, prefixed ``f"{where} {first_index + b}: "``
    when the batch holds more than one truss."""
    found = connectivity_problem(trusses)
    if found is None:
        return
    b, err = found
    if len(trusses) > 1:
        raise type(err)(f"{where} {first_index + b}: {err}")
    raise err
