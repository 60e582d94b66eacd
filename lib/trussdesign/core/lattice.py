"""The general periodic beam lattice: a cell, nodes in it, and struts between node images.

A lattice is ``cell`` (3x3, rows are the lattice vectors a1, a2, a3), ``nodes`` (N, 3)
Cartesian positions, ``edges`` (M, 2) node indices and ``images`` (M, 3) integer cell offsets:
strut ``k`` joins node ``edges[k, 0]`` in cell (0, 0, 0) to node ``edges[k, 1]`` in cell
``images[k]``, i.e. to position ``nodes[j] + images[k] @ cell``. Each strut of the infinite
lattice is listed once: a strut and its periodic image (same nodes, same image, or reversed
with the negated image) are the same strut; :meth:`PeriodicLattice.canonical` removes such
duplicates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

__all__ = ["PeriodicLattice", "LatticeError", "cubic_lattice", "strut_radius"]


def strut_radius(relative_density, length, volume=1.0) -> np.ndarray:
    """The one strut radius at which struts of total length ``length`` fill the fraction
    ``relative_density`` of ``volume``: ``r = sqrt(rho V / (pi L))``.

    Node overlaps are ignored, as in Zheng et al. (2023); a strut shared with neighbouring
    cells counts with its share. Broadcasts over arrays (a batch of cells); lengths and
    volume in any consistent unit, the radius in that unit.
    """
    return np.sqrt(relative_density * volume / (np.pi * length))


class LatticeError(ValueError):
    """A lattice that cannot be homogenized as given (the message says why)."""


@dataclass(frozen=True)
class PeriodicLattice:
    """A periodic beam lattice. See the module docstring for the meaning of the fields.

    Attributes
    ----------
    cell : (3, 3) float array, rows a1, a2, a3 (length unit arbitrary; C does not depend on it)
    nodes : (N, 3) float array, Cartesian
    edges : (M, 2) int array
    images : (M, 3) int array
    """

    cell: np.ndarray
    nodes: np.ndarray
    edges: np.ndarray
    images: np.ndarray

    def __post_init__(self):
        # copies: freezing must not make the caller's arrays read-only
        cell = np.array(self.cell, dtype=float)
        nodes = np.array(self.nodes, dtype=float).reshape(-1, 3)
        edges = np.array(self.edges, dtype=np.int64).reshape(-1, 2)
        images = np.array(self.images, dtype=np.int64).reshape(-1, 3)
        if cell.shape != (3, 3):
            raise LatticeError(f"cell must be 3x3 (rows = lattice vectors), got {cell.shape}")
        if abs(np.linalg.det(cell)) < 1e-12 * max(np.abs(cell).max(), 1.0) ** 3:
            raise LatticeError("cell vectors are linearly dependent (zero volume)")
        if len(edges) != len(images):
            raise LatticeError(f"{len(edges)} edges but {len(images)} images")
        if len(edges) == 0:
            raise LatticeError("lattice has no struts")
        if not np.isfinite(nodes).all():
            raise LatticeError("node coordinates must be finite")
        bad = (edges < 0) | (edges >= len(nodes))
        if bad.any():
            k = int(np.argwhere(bad)[0, 0])
            raise LatticeError(
                f"strut {k} references node {int(edges[k][bad[k]][0])}, "
                f"but there are {len(nodes)} nodes (0..{len(nodes) - 1})"
            )
        for name, val in (("cell", cell), ("nodes", nodes), ("edges", edges), ("images", images)):
            val.setflags(write=False)
            object.__setattr__(self, name, val)

    # ------------------------------------------------------------------ geometry
    @property
    def volume(self) -> float:
        return float(abs(np.linalg.det(self.cell)))

    @property
    def strut_vectors(self) -> np.ndarray:
        """(M, 3): end minus start of each strut, image offset included."""
        i, j = self.edges.T
        return self.nodes[j] + self.images @ self.cell - self.nodes[i]

    @property
    def strut_lengths(self) -> np.ndarray:
        return np.linalg.norm(self.strut_vectors, axis=1)

    def radius_for_density(self, relative_density: float) -> float:
        """The strut radius giving ``sum(pi r^2 L) / V = relative_density`` (node overlaps
        ignored, as in Zheng et al.)."""
        return float(strut_radius(relative_density, self.strut_lengths.sum(), self.volume))

    # ------------------------------------------------------------------ topology
    def canonical(self, tol: float = 1e-9) -> PeriodicLattice:
        """Drop duplicate struts (periodic images of each other) and reject zero-length ones."""
        L = self.strut_lengths
        if np.any(L <= tol * max(1.0, float(np.abs(self.cell).max()))):
            k = int(np.argmin(L))
            raise LatticeError(f"strut {k} has zero length (node {self.edges[k, 0]} to itself)")
        i, j = self.edges.T
        im = self.images
        flip = (i > j) | ((i == j) & _lex_negative(im))
        a = np.where(flip, j, i)
        b = np.where(flip, i, j)
        im = np.where(flip[:, None], -im, im)
        key = np.column_stack([a, b, im])
        _, first = np.unique(key, axis=0, return_index=True)
        first = np.sort(first)
        return PeriodicLattice(self.cell, self.nodes, key[first, :2], key[first, 2:])

    def graph(self):
        """Sparse adjacency of the quotient graph (nodes of one cell)."""
        n = len(self.nodes)
        i, j = self.edges.T
        return coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n)).tocsr()

    def components(self) -> tuple[int, np.ndarray]:
        """Connected components of the strut graph among nodes that carry struts:
        ``(count, labels)``; nodes with no strut get label -1."""
        used = np.zeros(len(self.nodes), bool)
        used[self.edges.ravel()] = True
        ncomp, labels = connected_components(self.graph(), directed=False)
        labels = np.where(used, labels, -1)
        uniq = np.unique(labels[used])
        remap = {int(u): k for k, u in enumerate(uniq)}
        labels = np.array([remap.get(int(lab), -1) for lab in labels])
        return len(uniq), labels

    def periodic_rank(self) -> int:
        """Dimension spanned by the lattice's cycles: 3 for a 3D-connected lattice, 2 for
        disconnected layers, 1 for parallel rods, 0 for a finite cluster (one component)."""
        n = len(self.nodes)
        lift = np.full((n, 3), np.iinfo(np.int64).min)
        adj: list[list[tuple[int, int, int]]] = [[] for _ in range(n)]
        for k, (a, b) in enumerate(self.edges):
            adj[a].append((b, k, 1))
            adj[b].append((a, k, -1))
        cycles = []
        start = int(self.edges[0, 0])
        lift[start] = 0
        stack = [start]
        while stack:
            a = stack.pop()
            for b, k, sgn in adj[a]:
                shift = lift[a] + sgn * self.images[k]
                if lift[b, 0] == np.iinfo(np.int64).min:
                    lift[b] = shift
                    stack.append(b)
                else:
                    cycles.append(shift - lift[b])
        if not cycles:
            return 0
        return int(np.linalg.matrix_rank(np.array(cycles, dtype=float)))

    def check_connected(self) -> None:
        """Raise :class:`LatticeError` unless the struts form one connected network that
        spans all three directions."""
        ncomp, labels = self.components()
        if ncomp != 1:
            sizes = np.bincount(labels[labels >= 0])
            raise LatticeError(
                f"lattice is disconnected: {ncomp} separate strut networks "
                f"(node counts {sizes.tolist()})"
            )

    # ------------------------------------------------------------------ transforms
    def translated(self, shift) -> PeriodicLattice:
        """The same infinite lattice with every node moved by ``shift`` and wrapped into the
        cell (the image offsets are adjusted so every strut stays the same strut)."""
        frac = np.linalg.solve(self.cell.T, (self.nodes + np.asarray(shift, float)).T).T
        wrap = np.floor(frac).astype(np.int64)
        nodes = (frac - wrap) @ self.cell
        i, j = self.edges.T
        images = self.images + wrap[j] - wrap[i]
        return PeriodicLattice(self.cell, nodes, self.edges, images)

    def relabelled(self, perm) -> PeriodicLattice:
        """Node ``k`` becomes node ``perm[k]``; strut order is reversed too (a pure relabelling)."""
        perm = np.asarray(perm)
        nodes = np.empty_like(self.nodes)
        nodes[perm] = self.nodes
        return PeriodicLattice(self.cell, nodes, perm[self.edges][::-1], self.images[::-1])

    def to_dict(self) -> dict:
        """The JSON structure format of ``trussdesign homogenize``."""
        edges = [
            [int(a), int(b), im.tolist()]
            for (a, b), im in zip(self.edges, self.images, strict=True)
        ]
        return {"cell": self.cell.tolist(), "nodes": self.nodes.tolist(), "edges": edges}


def _lex_negative(v):
    """True where the integer vector's first nonzero entry is negative."""
    out = np.zeros(len(v), bool)
    decided = np.zeros(len(v), bool)
    for c in range(v.shape[1]):
        nz = (v[:, c] != 0) & ~decided
        out[nz] = v[nz, c] < 0
        decided |= nz
    return out


def cubic_lattice(kind: str, a: float = 1.0) -> PeriodicLattice:
    """Textbook cubic lattices with a cubic cell of side ``a``: ``"sc"`` (1 node, 3 struts),
    ``"bcc"`` (2 nodes, 8 struts), ``"octet"`` (FCC nearest neighbours: 4 nodes, 24 struts)."""
    cell = a * np.eye(3)
    if kind == "sc":
        return PeriodicLattice(cell, [[0, 0, 0]], [[0, 0]] * 3, np.eye(3, dtype=int))
    if kind == "bcc":
        ims = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        return PeriodicLattice(cell, [[0, 0, 0], [a / 2] * 3], [[1, 0]] * 8, ims)
    if kind == "octet":
        nodes = a * np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
        edges, images = [], []
        for i in range(4):
            for j in range(4):
                for im in np.ndindex(3, 3, 3):
                    im = np.array(im) - 1
                    d = nodes[j] + im * a - nodes[i]
                    if abs(np.linalg.norm(d) - a / np.sqrt(2)) < 1e-9:
                        edges.append([i, j])
                        images.append(im)
        return PeriodicLattice(cell, nodes, edges, images).canonical()
    raise ValueError(f"unknown cubic lattice {kind!r}; expected 'sc', 'bcc' or 'octet'")
