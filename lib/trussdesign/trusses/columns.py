"""The stiffest octant trusses along one axis: straight columns joined by the lightest comb.

By the stretch-only stiffness (:func:`~trussdesign.trusses.fem.octant_affine_stiffness`) a
truss's Young's modulus along an axis is at most about ``rho E_s`` times the share of its
strut volume aligned with that axis, so the stiffest designs of the 27-node design space put
as much of the material as they can into straight columns along the axis and as little as
keeps them one connected truss that spans the cell. Columns run through the nine lines of
candidate nodes along the axis (nominal coordinates 0, 0.5, 1 in the other two); struts
perpendicular to the axis in one layer of candidate nodes (nominal 0, 0.5 or 1 along it) join
them. Perpendicular struts carry no axial force under a strain along the axis, so such a
truss reaches the estimate exactly (tested): its modulus is ``rho E_s`` times the columns'
share of the volume, the struts weighted as the mirror planes count them (a strut in a cell
plane weighs less under the merged count, none does under the doubled one).

:func:`column_truss` builds one; :func:`stiffest_columns` searches every column set and every
comb for each number of columns. These trusses are a lower bound on the stiffest design the
space holds, not a proof that none is stiffer.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from .fem import strut_weights
from .octant import NODE_INDEX, NODES, Truss

__all__ = ["column_truss", "stiffest_columns"]

_GRID = (0.0, 0.5, 1.0)
# the nine (a, b) positions of a layer, a row-major 3 x 3 grid, and its 12 neighbour pairs
_CELLS = [(a, b) for a in _GRID for b in _GRID]
_PAIRS = [
    (p, q)
    for p, q in itertools.combinations(range(9), 2)
    if abs(_CELLS[p][0] - _CELLS[q][0]) + abs(_CELLS[p][1] - _CELLS[q][1]) == 0.5
]


def _node(axis: int, along: float, a: float, b: float) -> int:
    others = [k for k in range(3) if k != axis]
    x = [0.0, 0.0, 0.0]
    x[axis], x[others[0]], x[others[1]] = along, a, b
    return NODE_INDEX[tuple(x)]


def column_truss(columns, joints, axis: int = 1, layer: float = 0.5) -> Truss:
    """An octant truss of straight columns along ``axis`` and perpendicular joints.

    Parameters
    ----------
    columns : sequence of ``(a, b)`` positions in the other two axes (in increasing axis
        order), each coordinate 0, 0.5 or 1: a column of two struts through the candidate
        nodes at 0, 0.5 and 1 along ``axis``
    joints : sequence of pairs of ``(a, b)`` positions half an octant side apart: struts in the
        layer at ``layer`` along ``axis``
    axis : 0, 1 or 2 (x, y, z)
    layer : 0, 0.5 or 1

    Raises
    ------
    ValueError
        A position off the grid, a joint that is not between neighbours, or no struts.
    """
    if axis not in (0, 1, 2):
        raise ValueError(f"axis must be 0, 1 or 2, got {axis!r}")
    if layer not in _GRID:
        raise ValueError(f"layer must be 0, 0.5 or 1, got {layer!r}")
    edges = []
    for a, b in columns:
        if a not in _GRID or b not in _GRID:
            raise ValueError(f"column positions are 0, 0.5 or 1, got {(a, b)}")
        edges += [(_node(axis, 0.0, a, b), _node(axis, 0.5, a, b)),
                  (_node(axis, 0.5, a, b), _node(axis, 1.0, a, b))]  # fmt: skip
    for p, q in joints:
        p, q = tuple(map(float, p)), tuple(map(float, q))
        if p not in _CELLS or q not in _CELLS or abs(p[0] - q[0]) + abs(p[1] - q[1]) != 0.5:
            raise ValueError(f"a joint links neighbouring layer positions, got {p} - {q}")
        edges.append((_node(axis, layer, *p), _node(axis, layer, *q)))
    if not edges:
        raise ValueError("a column truss needs at least one column or joint")
    return Truss.from_edges(edges)


def _pair_weights(axis: int, mirror_struts: str, layer: float) -> np.ndarray:
    """(12,) weighted length of each layer joint (weight by :func:`strut_weights`)."""
    A = np.zeros((len(_PAIRS), 27, 27), bool)
    for k, (p, q) in enumerate(_PAIRS):
        i, j = _node(axis, layer, *_CELLS[p]), _node(axis, layer, *_CELLS[q])
        A[k, i, j] = A[k, j, i] = True
    owner, _, _, dx, w = strut_weights(A, np.broadcast_to(NODES, (len(A), 27, 3)), mirror_struts)
    out = np.empty(len(_PAIRS))
    out[owner] = w * np.linalg.norm(dx, axis=1)
    return out


def _column_weights(axis: int, mirror_struts: str) -> np.ndarray:
    """(9,) weighted length of a column at each layer position."""
    out = np.empty(9)
    for c in range(9):
        t = column_truss([_CELLS[c]], [], axis)
        _, _, _, dx, w = strut_weights(t.adjacency[None], t.positions[None], mirror_struts)
        out[c] = np.sum(w * np.linalg.norm(dx, axis=1))
    return out


def stiffest_columns(axis: int = 1, mirror_struts: str = "merged") -> list[dict]:
    """The column truss of the largest aligned volume share for each number of columns.

    Every set of columns and, in the middle layer and in the layer at 0 along ``axis`` (a
    cell plane; the layer at 1 is its mirror image), every set of nodes that joins them is
    tried: the joints are the lightest spanning tree of the layer's grid on those nodes, which
    must touch the four octant faces parallel to ``axis`` (so that the truss spans the cell).
    Candidates
    are ranked by the stretch estimate (the columns' share of the weighted volume) and the
    best of each count is built and checked (:meth:`Truss.problems`).

    Returns
    -------
    list of dicts ``{"columns": int, "positions": [(a, b), ...], "joints": [((a, b), (a, b)),
    ...], "layer": float, "share": float, "truss": Truss}``, one per column count 1..9 that
    admits a truss
    """
    col_w = _column_weights(axis, mirror_struts)
    sides = [[c for c in range(9) if _CELLS[c][k] == v] for k in (0, 1) for v in (0.0, 1.0)]
    weights = {layer: _pair_weights(axis, mirror_struts, layer) for layer in (0.5, 0.0)}
    best: dict[int, tuple] = {}
    for layer, nodes_mask in itertools.product((0.5, 0.0), range(1, 512)):
        pair_w = weights[layer]
        nodes = [c for c in range(9) if nodes_mask >> c & 1]
        if not all(set(nodes) & set(s) for s in sides):
            continue
        inside = [k for k, (p, q) in enumerate(_PAIRS) if p in nodes and q in nodes]
        rows = [_PAIRS[k][0] for k in inside]
        cols = [_PAIRS[k][1] for k in inside]
        # scipy reads a zero weight as no edge: every joint has a positive weighted length
        G = csr_matrix((pair_w[inside], (rows, cols)), shape=(9, 9))
        sub = G[nodes][:, nodes]
        if len(nodes) > 1 and connected_components(sub, directed=False)[0] != 1:
            continue
        tree = minimum_spanning_tree(sub).tocoo()
        joints = [(nodes[i], nodes[j]) for i, j in zip(tree.row, tree.col, strict=True)]
        joint_volume = float(tree.data.sum())
        for n in range(1, len(nodes) + 1):  # the heaviest columns of the layer are worth most
            for chosen in itertools.combinations(nodes, n):
                aligned = float(col_w[list(chosen)].sum())
                share = aligned / (aligned + joint_volume)
                if n in best and share <= best[n][0] + 1e-12:
                    continue
                t = _build(axis, chosen, joints, layer)
                if t is not None:
                    best[n] = (share, chosen, joints, layer, t)
    out = []
    for n in sorted(best):
        share, chosen, joints, layer, t = best[n]
        out.append({"columns": n, "positions": [_CELLS[c] for c in chosen],
                    "joints": [(_CELLS[p], _CELLS[q]) for p, q in joints], "layer": layer,
                    "share": share, "truss": t})  # fmt: skip
    return out


def _build(axis, chosen, joints, layer) -> Truss | None:
    from .design_space import rejection_reason

    try:
        t = column_truss([_CELLS[c] for c in chosen],
                         [(_CELLS[p], _CELLS[q]) for p, q in joints], axis, layer)  # fmt: skip
    except ValueError:
        return None
    return t if rejection_reason(t) is None else None
