"""The Deep-DRAM design space (Pahlavani et al. 2023): random networks on a 4x4 grid.

A unit cell is a 4x4 grid of nodes with spacing 7.5 mm (22.5 mm x 22.5 mm). Node
``k = j * 4 + i`` sits at ``(7.5 i, 7.5 j)`` mm (``i`` the column along x = direction 1, ``j`` the
row along y = direction 2). The 42 candidate struts join 8-neighbours, in this fixed order:

* 0-11: horizontal, row by row (``j = 0..3``), left to right: ``(j*4+i, j*4+i+1)``;
* 12-23: vertical, column by column (``i = 0..3``), bottom to top: ``(j*4+i, (j+1)*4+i)``;
* 24-41: diagonal, square by square (``j`` then ``i``), first ``/`` then ``\\``:
  ``(j*4+i, (j+1)*4+i+1)``, ``(j*4+i+1, (j+1)*4+i)``. The two diagonals of a square cross without
  a joint.

A design is a 42-bit vector in that order. Average connectivity ``Z_g = 2 E / N`` with ``N = 16``:
``Z_g`` in {2.5, 3, 3.5, 4, 4.5} means ``E`` in {20, 24, 28, 32, 36} struts. A design is *valid*
when all 16 nodes belong to one connected network (breadth-first search, as the paper).
"""

from __future__ import annotations

from math import comb

import numpy as np

__all__ = [
    "GRID",
    "SPACING",
    "N_NODES",
    "N_EDGES",
    "EDGES",
    "EDGE_KIND",
    "Z_GROUPS",
    "node_positions",
    "design_count",
    "is_valid",
    "validity",
    "in_design_space",
    "strut_count_in_space",
    "random_designs",
    "mirror_design",
    "transpose_design",
    "symmetry_indices",
    "Network",
    "from_design",
    "tile",
    "FLIPS",
    "FLIP",
    "tile_sources",
    "tile_candidates",
    "join_crossings",
    "design_from_edges",
]

GRID = 4
SPACING = 7.5  # mm
N_NODES = GRID * GRID
#: Z_g -> number of struts E = Z_g * N / 2
Z_GROUPS = {2.5: 20, 3.0: 24, 3.5: 28, 4.0: 32, 4.5: 36}


def _edges(n=GRID):
    h = [(j * n + i, j * n + i + 1) for j in range(n) for i in range(n - 1)]
    v = [(j * n + i, (j + 1) * n + i) for i in range(n) for j in range(n - 1)]
    d = []
    for j in range(n - 1):
        for i in range(n - 1):
            d.append((j * n + i, (j + 1) * n + i + 1))
            d.append((j * n + i + 1, (j + 1) * n + i))
    return np.array(h + v + d, dtype=np.int64)


#: (42, 2) candidate struts in the documented order
EDGES = _edges()
EDGES.setflags(write=False)
N_EDGES = len(EDGES)
#: "h", "v" or "d" per candidate strut
EDGE_KIND = tuple(["h"] * 12 + ["v"] * 12 + ["d"] * 18)


def node_positions(nx: int = GRID, ny: int = GRID, spacing: float = SPACING) -> np.ndarray:
    """(nx*ny, 2) positions in mm of node ``k = j*nx + i``."""
    j, i = np.divmod(np.arange(nx * ny), nx)
    return np.column_stack([i * spacing, j * spacing]).astype(float)


def design_count(groups=None) -> int:
    """Number of designs ``sum_E C(42, E)`` over the Z_g groups (all combinations, valid or not,
    as counted by the paper: about 9.22e11)."""
    groups = Z_GROUPS.values() if groups is None else groups
    return sum(comb(N_EDGES, e) for e in groups)


def validity(designs) -> np.ndarray:
    """(B,) bool: every one of the 16 nodes is in one connected network.

    Vectorized breadth-first search on 16-bit node sets: the set reached from node 0 grows by
    one hop per sweep (at most 15 sweeps).
    """
    d = np.atleast_2d(np.asarray(designs)).astype(bool)
    if d.shape[1] != N_EDGES:
        raise ValueError(f"designs must have {N_EDGES} bits, got shape {d.shape}")
    bit = (1 << np.arange(N_NODES)).astype(np.uint32)
    nbr = np.zeros((len(d), N_NODES), np.uint32)  # neighbour set of each node
    for e, (a, b) in enumerate(EDGES):
        nbr[:, a] |= np.where(d[:, e], bit[b], 0).astype(np.uint32)
        nbr[:, b] |= np.where(d[:, e], bit[a], 0).astype(np.uint32)
    reach = np.full(len(d), 1, np.uint32)
    for _ in range(N_NODES - 1):
        new = reach.copy()
        for k in range(N_NODES):
            new |= np.where(reach & bit[k], nbr[:, k], 0).astype(np.uint32)
        if (new == reach).all():
            break
        reach = new
    return reach == (1 << N_NODES) - 1


def in_design_space(designs, between_groups: bool = True) -> np.ndarray:
    """(B,) bool: a valid network (:func:`validity`) whose strut count lies in the design space.

    The paper samples five Z_g groups (20, 24, 28, 32, 36 struts; its count ``sum_E C(42, E)``
    of :func:`design_count` is exactly theirs) and does not say whether a generated design may
    take a count between them. Our reading (``between_groups=True``, the default): the design
    space spans the connectivity range of the groups, Z_g in [2.5, 4.5], so any count from 20
    to 36 is in and sparser or denser designs (the complete 42-strut grid, say) are out;
    ``between_groups=False`` admits the five counts alone."""
    d = np.atleast_2d(np.asarray(designs)).astype(bool)
    return validity(d) & strut_count_in_space(d, between_groups)


def strut_count_in_space(designs, between_groups: bool = True) -> np.ndarray:
    """(B,) bool: the strut count condition of :func:`in_design_space` alone (cheap; no
    connectivity check)."""
    counts = np.atleast_2d(np.asarray(designs)).astype(bool).sum(axis=1)
    groups = list(Z_GROUPS.values())
    if between_groups:
        return (counts >= min(groups)) & (counts <= max(groups))
    return np.isin(counts, groups)


def is_valid(design) -> bool:
    return bool(validity(design)[0])


def random_designs(
    rng: np.random.Generator, n_edges: int, count: int, valid_only: bool = True
) -> np.ndarray:
    """``count`` random designs with exactly ``n_edges`` struts (uniform over subsets),
    rejecting loose (invalid) ones when ``valid_only``. Returns (count, 42) uint8."""
    out = []
    have = 0
    while have < count:
        m = max(64, int(1.3 * (count - have)))
        keys = rng.random((m, N_EDGES))
        kth = np.partition(keys, n_edges - 1, axis=1)[:, n_edges - 1 : n_edges]
        d = keys <= kth
        if valid_only:
            d = d[validity(d)]
        out.append(d)
        have += len(d)
    return np.concatenate(out)[:count].astype(np.uint8)


def _node_map(f):
    """Edge permutation induced by a node map f(i, j) -> (i', j')."""
    lookup = {tuple(sorted(e)): k for k, e in enumerate(EDGES.tolist())}
    perm = np.empty(N_EDGES, dtype=np.int64)
    for k, (a, b) in enumerate(EDGES):
        ja, ia = divmod(int(a), GRID)
        jb, ib = divmod(int(b), GRID)
        (ia2, ja2), (ib2, jb2) = f(ia, ja), f(ib, jb)
        perm[k] = lookup[tuple(sorted((ja2 * GRID + ia2, jb2 * GRID + ib2)))]
    return perm


_MIRROR_X = _node_map(lambda i, j: (GRID - 1 - i, j))
_MIRROR_Y = _node_map(lambda i, j: (i, GRID - 1 - j))
_TRANSPOSE = _node_map(lambda i, j: (j, i))


def mirror_design(design, axis: str) -> np.ndarray:
    """The design mirrored in x (``axis="x"``: i -> 3 - i) or in y (j -> 3 - j)."""
    perm = {"x": _MIRROR_X, "y": _MIRROR_Y}[axis]
    d = np.asarray(design)
    out = np.empty_like(d)
    out[..., perm] = d
    return out


def transpose_design(design) -> np.ndarray:
    """The design with x and y swapped (directions 1 and 2 exchange roles)."""
    d = np.asarray(design)
    out = np.empty_like(d)
    out[..., _TRANSPOSE] = d
    return out


def symmetry_indices() -> tuple[np.ndarray, np.ndarray]:
    """The 8 symmetries of the square grid (the dihedral group D4) as gathers on designs.

    Element ``g = t + 2 mx + 4 my`` mirrors in x if ``mx``, then in y if ``my``, then
    transposes if ``t``. The four unit-cell properties are invariant under all eight, with
    ``E11 <-> E22`` and ``nu12 <-> nu21`` exchanged by the transposing ones (both load cases
    grip whole edges, so a mirror maps each test onto itself up to a rigid shift). For
    ``D1 x D2`` tilings only elements 0 and 1 are symmetries (the transpose, with
    ``D1 <-> D2``): mirroring a cell shifts its tiling by one cell and changes the boundary cells.

    Returns
    -------
    index : (8, 42) int array, ``g(design) = design[..., index[g]]``
    transposed : (8,) bool
    """
    index, transposed = [], []
    for g in range(8):
        t, mx, my = g & 1, (g >> 1) & 1, (g >> 2) & 1
        v = np.arange(N_EDGES)
        if mx:
            v = mirror_design(v, "x")
        if my:
            v = mirror_design(v, "y")
        if t:
            v = transpose_design(v)
        index.append(v)
        transposed.append(bool(t))
    return np.array(index), np.array(transposed)


class Network:
    """A planar strut network: nodes (n, 2) in mm and edges (m, 2); optionally the grid shape
    ``(nx, ny)`` for networks on a regular grid (node ``k = j*nx + i``)."""

    def __init__(self, nodes, edges, grid=None):
        self.nodes = np.asarray(nodes, dtype=float).reshape(-1, 2)
        self.edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        self.grid = grid
        if len(self.edges) and (self.edges.min() < 0 or self.edges.max() >= len(self.nodes)):
            raise ValueError(
                f"edge references node {int(self.edges.max())}; there are {len(self.nodes)} nodes"
            )
        if (self.edges[:, 0] == self.edges[:, 1]).any():
            raise ValueError("an edge joins a node to itself")

    @property
    def width(self) -> float:
        return float(np.ptp(self.nodes[:, 0]))

    @property
    def height(self) -> float:
        return float(np.ptp(self.nodes[:, 1]))

    def __repr__(self):
        return f"Network({len(self.nodes)} nodes, {len(self.edges)} struts, grid={self.grid})"


def from_design(design, spacing: float = SPACING) -> Network:
    """The unit-cell network of a 42-bit design."""
    d = np.asarray(design).astype(bool).reshape(-1)
    if d.shape != (N_EDGES,):
        raise ValueError(f"a design has {N_EDGES} bits, got {d.size}")
    return Network(node_positions(spacing=spacing), EDGES[d], grid=(GRID, GRID))


def design_from_edges(edges) -> np.ndarray:
    """The 42-bit design of an edge list on the 4x4 grid (raises for non-candidate edges)."""
    lookup = {tuple(sorted(e)): k for k, e in enumerate(EDGES.tolist())}
    d = np.zeros(N_EDGES, dtype=np.uint8)
    for a, b in np.asarray(edges).reshape(-1, 2).tolist():
        try:
            d[lookup[(min(a, b), max(a, b))]] = 1
        except KeyError:
            raise ValueError(f"({a}, {b}) is not one of the 42 candidate struts") from None
    return d


#: how the cells of a tiling are flipped (:func:`tile`); the paper's "repeat flipping" is
#: not defined further, so the readings it may mean are all built
FLIPS = ("mirror", "swapped", "rotate", "translate")

#: the convention every tiling of the package uses unless told otherwise (:func:`tile`,
#: the tiling solver, the datasets, the models): the one whose tilings, read out as the
#: paper's Methods read them, come closest to the paper's tiling envelope at the paper's
#: sizes (``python -m trussdesign.studies readout``; docs/deepdram.md)
FLIP = "rotate"


def _flips(a, b, flip: str):
    """Whether cell ``(a, b)`` is mirrored in x and in y under the convention ``flip``."""
    odd_a, odd_b = a % 2 == 1, b % 2 == 1
    if flip == "mirror":
        return odd_a, odd_b
    if flip == "swapped":
        return odd_b, odd_a
    if flip == "rotate":  # 180 degrees: both mirrors at once, in a checkerboard
        return (a + b) % 2 == 1, (a + b) % 2 == 1
    return np.zeros_like(odd_a), np.zeros_like(odd_b)


def tile(design, D1: int, D2: int, spacing: float = SPACING, shared: str = "merge",
         flip: str = FLIP) -> Network:  # fmt: skip
    """The D1 x D2 "repeat flipping" tiling of a unit cell (Pahlavani et al., Fig. 1).

    ``flip`` (:data:`FLIPS`; default :data:`FLIP`) says how the copies are flipped; cell
    ``(a, b)`` (``a`` along x, ``b`` along y) is the unit cell

    - ``"mirror"``: mirrored in x when ``a`` is odd and in y when ``b`` is odd, so
      neighbours are mirror images across every shared edge (the tiling is mirror-symmetric
      about its mid-lines for even sizes);
    - ``"swapped"``: mirrored in y when ``a`` is odd and in x when ``b`` is odd (the flips
      exchanged between the two directions);
    - ``"rotate"`` (:data:`FLIP`): turned by 180 degrees when ``a + b`` is odd (a
      checkerboard);
    - ``"translate"``: never flipped (plain periodic repetition).

    Neighbouring cells share their boundary nodes. The result lives on a
    ``(3*D1 + 1) x (3*D2 + 1)`` grid.

    The paper does not say how the boundary struts of two neighbours combine. ``shared``:
    ``"merge"`` (default; the physically sound reading: two struts of thickness ``t`` on the same
    line print as one strut of thickness ``t``) keeps coinciding struts once; ``"double"`` keeps
    both (twice the stiffness on shared boundaries: an upper bound on what the choice can do,
    measured in notebook 07).
    """
    if shared not in ("merge", "double"):
        raise ValueError(f"shared must be 'merge' or 'double', got {shared!r}")
    if flip not in FLIPS:
        raise ValueError(f"flip must be one of {FLIPS}, got {flip!r}")
    d = np.asarray(design).astype(bool).reshape(-1)
    if d.shape != (N_EDGES,):
        raise ValueError(f"a design has {N_EDGES} bits, got {d.size}")
    if D1 < 1 or D2 < 1:
        raise ValueError(f"tiling sizes must be >= 1, got {D1} x {D2}")
    nx, ny = 3 * D1 + 1, 3 * D2 + 1
    if shared == "merge":  # the size's candidate struts, coinciding copies once, in order
        cand, _ = tile_candidates(D1, D2)
        src = tile_sources(D1, D2, flip)
        edges = cand[d[src[:, 0]] | d[src[:, 1]]]
    else:  # both copies of a shared strut
        edges = _place(EDGES[d], D1, D2, flip)
    return Network(node_positions(nx, ny, spacing), edges, grid=(nx, ny))


def _place(e, D1, D2, flip: str = "mirror") -> np.ndarray:
    """(D1 D2 len(e), 2) tiling node indices of the cell struts ``e`` in every cell, sorted per
    row (cell ``(a, b)`` flipped as ``flip`` says, :func:`tile`)."""
    nx = 3 * D1 + 1
    ja, ia = np.divmod(e[:, 0], GRID)
    jb, ib = np.divmod(e[:, 1], GRID)
    a, b = np.meshgrid(np.arange(D1), np.arange(D2), indexing="ij")
    a, b = a.ravel()[:, None], b.ravel()[:, None]
    mx, my = _flips(a, b, flip)

    def place(i, j):
        i2 = np.where(mx, GRID - 1 - i, i) + 3 * a
        j2 = np.where(my, GRID - 1 - j, j) + 3 * b
        return j2 * nx + i2

    ka, kb = place(ia[None], ja[None]), place(ib[None], jb[None])
    return np.sort(np.column_stack([ka.ravel(), kb.ravel()]), axis=1)


_CANDIDATES: dict = {}


def tile_candidates(D1: int, D2: int) -> tuple[np.ndarray, np.ndarray]:
    """The candidate struts of a D1 x D2 tiling (``shared="merge"``) and their cell strut.

    Returns
    -------
    edges : (m, 2) int array
        Every strut a D1 x D2 tiling can have, without duplicates, sorted by
        ``edges[:, 0] * (nx ny) + edges[:, 1]`` (the order :func:`tile` returns).
    source : (m,) int array
        The index (0..41) of the cell strut it comes from. A strut on the boundary of two
        mirrored neighbours comes from the same cell strut in both, so the tiling of ``design``
        has exactly the struts ``edges[design[source]]``.

    Cached per size (read-only arrays).
    """
    key = (int(D1), int(D2))
    if key not in _CANDIDATES:
        nx, ny = 3 * D1 + 1, 3 * D2 + 1
        e = _place(EDGES, D1, D2)
        src = np.tile(np.arange(N_EDGES), D1 * D2)
        code, first = np.unique(e[:, 0] * (nx * ny) + e[:, 1], return_index=True)
        edges, source = np.column_stack(np.divmod(code, nx * ny)), src[first]
        # the claim of the docstring: every copy of a merged strut has the same source
        inv = np.searchsorted(code, e[:, 0] * (nx * ny) + e[:, 1])
        if not np.array_equal(source[inv], src):
            raise AssertionError("a merged tiling strut comes from two different cell struts")
        for arr in (edges, source):
            arr.setflags(write=False)
        _CANDIDATES[key] = (edges, source)
    return _CANDIDATES[key]


_SOURCES: dict = {}


def tile_sources(D1: int, D2: int, flip: str = FLIP) -> np.ndarray:
    """(m, 2) the cell struts each candidate strut of a D1 x D2 tiling comes from under ``flip``.

    Row ``k`` belongs to ``tile_candidates(D1, D2)[0][k]`` (every convention's tiling is a
    subset of the same candidates: the cell's 42 struts are mapped onto themselves by every
    flip). A strut inside a cell comes from one cell strut (both columns the same); a strut on
    the edge two neighbours share comes from one strut of each, which under ``"mirror"`` are
    the same one and under the other conventions need not be. The tiling of ``design`` has
    the struts ``edges[design[s[:, 0]] | design[s[:, 1]]]`` (``shared="merge"``).

    Cached per size and convention (read-only).
    """
    if flip not in FLIPS:
        raise ValueError(f"flip must be one of {FLIPS}, got {flip!r}")
    key = (int(D1), int(D2), flip)
    if key not in _SOURCES:
        nx, ny = 3 * D1 + 1, 3 * D2 + 1
        cand, _ = tile_candidates(D1, D2)
        e = _place(EDGES, D1, D2, flip)
        src = np.tile(np.arange(N_EDGES), D1 * D2)
        code = cand[:, 0] * (nx * ny) + cand[:, 1]
        at = np.searchsorted(code, e[:, 0] * (nx * ny) + e[:, 1])
        if not np.array_equal(code[np.minimum(at, len(code) - 1)], e[:, 0] * (nx * ny) + e[:, 1]):
            raise AssertionError(f"a {flip} tiling strut is not a candidate of the size")
        out = np.full((len(cand), 2), -1)
        order = np.argsort(at, kind="stable")
        at, src = at[order], src[order]
        first = np.r_[True, at[1:] != at[:-1]]
        count = np.bincount(at, minlength=len(cand))
        if count.min() < 1 or count.max() > 2:
            raise AssertionError(f"a candidate strut has {count.min()}..{count.max()} copies")
        out[at[first], 0] = src[first]
        out[at[~first], 1] = src[~first]
        one = out[:, 1] < 0
        out[one, 1] = out[one, 0]
        out.setflags(write=False)
        _SOURCES[key] = out
    return _SOURCES[key]


def join_crossings(network: Network) -> Network:
    """The network with a joint where two diagonals of one grid square cross.

    The two diagonals of a square cross at its centre. The paper's beam model (and ours by
    default) leaves them unconnected there, as two beams passing each other; a printed specimen
    fuses them. This joins them: a node at each such centre, each diagonal split into two
    half-struts (same section). Needs a grid network (``network.grid`` set); the centre nodes
    are appended after the grid nodes, so edge and grip nodes keep their indices.

    Returns
    -------
    Network with ``len(nodes) + c`` nodes and ``len(edges) + 2 c`` struts for ``c`` crossings
    (``grid`` kept, since the first ``nx * ny`` nodes are still the grid).
    """
    if network.grid is None:
        raise ValueError("join_crossings needs a grid network (network.grid is None)")
    nx, _ = network.grid
    e = np.sort(network.edges, axis=1)
    j0, i0 = np.divmod(e[:, 0], nx)
    j1, i1 = np.divmod(e[:, 1], nx)
    diag = (np.abs(i1 - i0) == 1) & (j1 - j0 == 1)
    # the square of a diagonal: its lower-left grid node; "/" rises to the right, "\" falls
    square = np.where(diag, j0 * nx + np.minimum(i0, i1), -1)
    rising = diag & (i1 > i0)
    both = np.intersect1d(square[rising], square[diag & ~rising])
    if len(both) == 0:
        return Network(network.nodes, network.edges, grid=network.grid)
    centre = len(network.nodes) + np.arange(len(both))
    js, is_ = np.divmod(both, nx)
    spacing = network.nodes[1, 0] - network.nodes[0, 0]
    origin = network.nodes[0]
    centres = origin + (np.column_stack([is_, js]) + 0.5) * spacing
    split = diag & np.isin(square, both)
    c = centre[np.searchsorted(both, square[split])]
    halves = np.concatenate([np.column_stack([e[split, 0], c]), np.column_stack([c, e[split, 1]])])
    return Network(np.vstack([network.nodes, centres]), np.vstack([e[~split], halves]),
                   grid=network.grid)  # fmt: skip
