"""Finite-specimen tests of 2D beam networks (Pahlavani et al. 2023, "Computational Models").

Every strut is a 2D frame element (:func:`trussdesign.core.beams.frame2d_local`: ``u_x, u_y,
theta`` per node) with a rectangular section: in-plane thickness ``t = 1 mm``, out-of-plane
depth ``T = 10 mm``, ``E_b = 0.6 MPa``, ``nu_b = 0.3``, Timoshenko shear with ``k = 5/6``. The exact
two-node Timoshenko element replaces the paper's three-node quadratic elements (for straight,
end-loaded struts both are exact).

Load case 1: left-edge nodes clamped, right-edge nodes ``u_x = 0.05 W``, ``u_y = theta = 0``.
Load case 2: bottom nodes clamped, top nodes ``u_y = 0.05 H``, ``u_x = theta = 0``.

Read-outs (choices where the paper is loose, documented here and tested):

* ``E11 = (sum of the x reactions on the right-edge nodes) / (H T) / 0.05``, reported as
  ``E11 / E_b``; likewise ``E22``. The paper writes "mean nodal force"; the total force is the
  stress resultant and gives the paper's range ``E/E_b`` in (0, 0.25).
* Poisson's ratios ``nu12 = -eps22 / eps11`` (load case 1) and ``nu21 = -eps11 / eps22``
  (load case 2), with the transverse strain read in one of four ways (``readout``):

  ``"paper"`` (the default): the paper's Methods formula read literally, from ONE edge,
  ``eps22 = (sum over the n_T top nodes of delta_y_i) / (H n_T)`` in load case 1 and
  ``eps11 = (sum over the n_R right nodes of delta_x_i) / (W n_R)`` in load case 2, where the
  ``n_T`` (``n_R``) nodes are *all* the nodes on that edge, the two corners included. The
  corners belong to the gripped edges (transverse displacement zero), so they dilute the
  mean: for a 4 x 4 cell (2 free of 4 top nodes) this is half the free-node value, for a tiling
  edge of D cells ``(3 D - 1) / (3 D + 1)`` of it. It is the reading that reproduces the
  paper's published cell envelope, nu in (-1.5, 1.2) (measured in notebook 07; README);

  ``"paper-free"``: the same one-edge formula over the edge's *free* nodes only (corners
  excluded): the unbiased one-edge transverse strain;

  ``"two-edge"``: ``eps22 = (mean delta_y of the free top nodes - mean delta_y of the free
  bottom nodes) / H``, likewise with the right and left nodes. Both grips fix the transverse
  displacement, so there is no rigid shift to remove: for a specimen mirror-symmetric about its
  mid-plane the ``"paper-free"`` reading is exactly half of this one;

  ``"two-edge-all"``: top minus bottom as in ``"two-edge"``, each edge's mean taken over *all*
  its ``n_T`` nodes, the gripped corners included (the paper's ``n_T`` read on both edges):
  a 4 x 4 cell's value is half its ``"two-edge"`` one, a tiling edge of D cells keeps
  ``(3 D - 1) / (3 D + 1)`` of it.

  All four are always computed and reported as ``nu12_paper``, ``nu12_paper_free``,
  ``nu12_two_edge``, ``nu12_two_edge_all`` (and the same for ``nu21``); ``nu12``, ``nu21`` are
  the chosen reading.
* von Mises stress at both ends of every strut from the axial, bending and shear stresses,
  ``sqrt((|N|/A + |M| t / (2 I))^2 + 3 (1.5 |V| / A)^2)`` (outer-fibre normal stress combined with
  the peak shear: conservative), and its peak over the specimen per load case. Units: MPa.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
from scipy.sparse.csgraph import connected_components

from ..core.beams import beam_shear, frame2d_local
from ..core.linalg import cholesky_solve, fe_threads
from .network import EDGES, GRID, N_EDGES, N_NODES, SPACING, Network, from_design, validity

__all__ = [
    "SpecimenError",
    "SpecimenWarning",
    "SpecimenResult",
    "MATERIAL",
    "specimen_test",
    "unit_cell_properties",
    "PROPERTY_NAMES",
    "READOUTS",
    "READOUT_FIELDS",
    "RESULT_FIELDS",
    "PROPERTY_LABELS",
]

#: defaults of the paper: strain, E_b (MPa), nu_b, t (mm), T (mm), k
MATERIAL = {"strain": 0.05, "E": 0.6, "nu": 0.3, "t": 1.0, "T": 10.0, "k": 5.0 / 6.0}
PROPERTY_NAMES = ("E11_rel", "E22_rel", "nu12", "nu21")
#: the transverse-strain read-outs (module docstring)
READOUTS = ("paper", "paper-free", "two-edge", "two-edge-all")
#: every read-out of both Poisson's ratios, reported beside the chosen ``nu12``, ``nu21``
READOUT_FIELDS = tuple(f"{nu}_{r.replace('-', '_')}" for r in READOUTS for nu in ("nu12", "nu21"))
#: every scalar a specimen test reports, in the order of the datasets' fields
RESULT_FIELDS = (*PROPERTY_NAMES, "max_von_mises_1", "max_von_mises_2", *READOUT_FIELDS)
#: axis labels (matplotlib mathtext) of the four properties
PROPERTY_LABELS = {
    "E11_rel": r"$E_{11}/E_b$",
    "E22_rel": r"$E_{22}/E_b$",
    "nu12": r"$\nu_{12}$",
    "nu21": r"$\nu_{21}$",
}
_TOL = 1e-9


class SpecimenError(ValueError):
    """A specimen that cannot be tested (e.g. its gripped edges are not connected)."""


class SpecimenWarning(UserWarning):
    pass


@dataclass
class SpecimenResult:
    """Properties of one specimen; ``None`` where a load case is undefined (see ``errors``).

    ``nu12``, ``nu21`` are the chosen read-out (``readout``), ``nu12_paper`` ...
    ``nu21_two_edge`` every read-out (:data:`READOUT_FIELDS`). ``displacement[lc]`` is (n, 3)
    (u_x, u_y, theta) per node in mm/rad, ``von_mises[lc]`` (m,) per strut in MPa, for ``lc``
    0 (load case 1) and 1 (load case 2).
    """

    E11_rel: float | None
    E22_rel: float | None
    nu12: float | None
    nu21: float | None
    max_von_mises_1: float | None
    max_von_mises_2: float | None
    network: Network
    errors: dict = field(default_factory=dict)
    displacement: list = field(default_factory=lambda: [None, None])
    von_mises: list = field(default_factory=lambda: [None, None])
    nu12_paper: float | None = None
    nu21_paper: float | None = None
    nu12_paper_free: float | None = None
    nu21_paper_free: float | None = None
    nu12_two_edge: float | None = None
    nu21_two_edge: float | None = None
    nu12_two_edge_all: float | None = None
    nu21_two_edge_all: float | None = None
    readout: str = "paper"

    def to_record(self) -> dict:
        rec = {k: getattr(self, k) for k in RESULT_FIELDS}
        rec["readout"] = self.readout
        if self.errors:
            rec["error"] = "; ".join(f"load case {k}: {v}" for k, v in sorted(self.errors.items()))
        return rec


def _params(kw):
    unknown = set(kw) - set(MATERIAL) - {"beam", "readout", "symmetry"}
    if unknown:
        raise TypeError(f"unknown parameter(s) {sorted(unknown)}")
    p = {**MATERIAL, **{k: v for k, v in kw.items() if k not in ("beam", "readout", "symmetry")}}
    p["symmetry"] = bool(kw.get("symmetry", True))
    p["shear"] = beam_shear(kw.get("beam", "timoshenko"))
    p["readout"] = kw.get("readout", "paper")
    if p["readout"] not in READOUTS:
        raise ValueError(f"readout must be one of {READOUTS}, got {p['readout']!r}")
    return p


def _element_parts(nodes, edges, p):
    dx = nodes[edges[:, 1]] - nodes[edges[:, 0]]
    # grid networks have a handful of distinct strut vectors: compute each once
    k = np.round(dx / max(float(np.abs(dx).max()), 1e-300) * 1e6).astype(np.int64) + 2**21
    uniq, first, inv = np.unique(k[:, 0] * 2**22 + k[:, 1], return_index=True, return_inverse=True)
    if len(uniq) < len(dx) // 4:
        Ku, Fu = _element_parts_direct(dx[first], p)
        return Ku[inv.ravel()], Fu[inv.ravel()]
    return _element_parts_direct(dx, p)


def _element_parts_direct(dx, p):
    Kl, T = frame2d_local(dx, p["t"], p["T"], p["E"], p["nu"], p["shear"], p["k"])
    KlT = Kl @ T
    Ke = T.transpose(0, 2, 1) @ KlT
    return Ke, KlT  # global stiffness, global-displacement -> local end forces


def _von_mises(f_local, p):
    """(..., 6) local end forces -> (...,) peak von Mises over both ends."""
    A = p["t"] * p["T"]
    I = p["T"] * p["t"] ** 3 / 12.0
    N = np.abs(f_local[..., 0])
    V = np.abs(f_local[..., 1])
    M = np.maximum(np.abs(f_local[..., 2]), np.abs(f_local[..., 5]))
    sigma = N / A + M * (p["t"] / 2.0) / I
    tau = 1.5 * V / A
    return np.sqrt(sigma**2 + 3.0 * tau**2)


def specimen_test(network: Network, **params) -> SpecimenResult:
    """Both load cases on one network (sparse solver; any size).

    A specimen that is mirror-symmetric about its mid-planes (every even D1 x D2 tiling) is
    solved on its symmetric fields, a half or a quarter of the unknowns
    (:func:`_mirror_reduction`; equal to the full solve to 1e-10, tested). Runs under the FE
    thread policy (:func:`~trussdesign.core.linalg.fe_threads`).

    Parameters
    ----------
    network : Network
        Nodes in mm; the specimen spans the nodes' bounding box.
    **params
        ``strain``, ``E`` (MPa), ``nu``, ``t``, ``T`` (mm), ``k``, ``beam``; defaults
        :data:`MATERIAL`; ``readout`` one of :data:`READOUTS` (default ``"paper"``);
        ``symmetry`` (default True; False: always the full solve).

    Raises
    ------
    SpecimenError
        When neither load case is defined (e.g. a network without struts).
    """
    with fe_threads():
        return _specimen_test(network, **params)


def _specimen_test(network: Network, **params) -> SpecimenResult:
    p = _params(params)
    nodes, edges = network.nodes, network.edges
    if len(edges) == 0:
        raise SpecimenError("network has no struts")
    Ke, F = _element_parts(nodes, edges, p)
    n = len(nodes)
    dof = np.concatenate([3 * edges[:, :1] + np.arange(3), 3 * edges[:, 1:] + np.arange(3)], 1)
    lo, hi = nodes.min(axis=0), nodes.max(axis=0)
    sym = _mirror_reduction(nodes, edges, lo, hi - lo) if p["symmetry"] else None
    if sym is None:
        K = _assemble(Ke, dof, 3 * n)
    else:  # T^T K T assembled from the elements: each full DOF is +-1 reduced DOF or zero
        Tr = sym.T.tocsr()
        rmap = np.full(3 * n, -1)
        sign = np.zeros(3 * n)
        has = np.diff(Tr.indptr) > 0
        rmap[has], sign[has] = Tr.indices, Tr.data
        w = sym.element_weight
        r = np.flatnonzero(w)
        sg = sign[dof[r]] * np.sqrt(w[r])[:, None]
        K = _assemble(Ke[r] * sg[:, :, None] * sg[:, None, :], rmap[dof[r]], sym.T.shape[1])
    used = np.zeros(n, bool)
    used[edges.ravel()] = True
    ncomp, labels = connected_components(
        scipy.sparse.coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), (n, n)),
        directed=False,
    )
    size = hi - lo
    out = {k: [None, None] for k in ("E", "vm", *READOUTS)}
    errors: dict[int, str] = {}
    disp: list = [None, None]
    vms: list = [None, None]
    for lc, axis in ((1, 0), (2, 1)):
        try:
            u, E_rel, nu, vm = _load_case(
                K, F, edges, nodes, used, labels, lo, size, axis, p, sym, (Ke, dof)
            )
        except SpecimenError as err:
            errors[lc] = str(err)
            continue
        out["E"][axis], out["vm"][axis] = E_rel, float(vm.max())
        for r in READOUTS:
            out[r][axis] = nu[r]
        disp[axis], vms[axis] = u.reshape(n, 3), vm
        if nu["paper-free"] is None:
            errors[lc] = "no free edge nodes to measure the transverse strain"
    fatal = [v for v in errors.values() if v.startswith("gripped") or "no strut" in v]
    if len(fatal) == 2:
        raise SpecimenError("; ".join(f"load case {k}: {v}" for k, v in errors.items()))
    chosen = out[p["readout"]]
    return SpecimenResult(
        out["E"][0],
        out["E"][1],
        chosen[0],
        chosen[1],
        out["vm"][0],
        out["vm"][1],
        network,
        errors,
        disp,
        vms,
        **{
            f"{nu}_{r.replace('-', '_')}": out[r][i]
            for r in READOUTS
            for i, nu in enumerate(("nu12", "nu21"))
        },  # fmt: skip
        readout=p["readout"],
    )


def _load_case(K, F, edges, nodes, used, labels, lo, size, axis, p, sym=None, elements=None):
    """One load case. ``K`` is the full stiffness, or with ``sym`` (a :class:`_Mirror` of
    :func:`_mirror_reduction`) the reduced one, whose reactions come from the element end
    forces of ``elements = (Ke, dof)``."""
    other = 1 - axis
    x = nodes[:, axis]
    grip_lo = used & (np.abs(x - lo[axis]) < _TOL * max(1.0, size[axis]))
    grip_hi = used & (np.abs(x - lo[axis] - size[axis]) < _TOL * max(1.0, size[axis]))
    names = ("left", "right") if axis == 0 else ("bottom", "top")
    if not grip_lo.any() or not grip_hi.any():
        missing = names[0] if not grip_lo.any() else names[1]
        raise SpecimenError(f"no strut reaches the {missing} edge")
    if not set(labels[grip_lo]) & set(labels[grip_hi]):
        raise SpecimenError(
            f"gripped edges are not connected: no strut path from the {names[0]} to the "
            f"{names[1]} edge"
        )
    keep = used & np.isin(labels, np.unique(labels[grip_lo | grip_hi]))
    dropped = used & ~keep
    if dropped.any():
        warnings.warn(
            f"{int(dropped.sum())} node(s) in pieces not connected to a gripped edge were dropped",
            SpecimenWarning,
            stacklevel=3,
        )
    n = len(nodes)
    u = np.zeros(3 * n)
    prescribed = np.zeros(3 * n, bool)
    for g in (grip_lo, grip_hi):
        prescribed[(3 * np.flatnonzero(g)[:, None] + np.arange(3)).ravel()] = True
    u[3 * np.flatnonzero(grip_hi) + axis] = p["strain"] * size[axis]
    free = np.repeat(keep, 3) & ~prescribed
    if free.any():
        if sym is None:
            u[free] = _spd_solve(K[free][:, free], -(K[free][:, prescribed] @ u[prescribed]))
        else:
            # the symmetric part of the problem: a rigid shift by half the grip displacement
            # makes the load odd about the mid-plane normal to the load (zero forces: K s = 0)
            shift = np.zeros(3 * n)
            shift[axis::3] = 0.5 * p["strain"] * size[axis]
            cols = sym.reduced_dofs
            f_red, p_red = free[cols], prescribed[cols]
            ur = np.zeros(sym.T.shape[1])
            ur[p_red] = (u - shift)[cols[p_red]]
            ur[f_red] = _spd_solve(K[f_red][:, f_red], -(K[f_red][:, p_red] @ ur[p_red]))
            u = sym.T @ ur + shift * np.repeat(keep, 3)
    if sym is None:
        reaction = K[3 * np.flatnonzero(grip_hi) + axis] @ u
    else:  # nodal forces from the element end forces (the full K is never assembled)
        Ke, dof = elements
        fe = np.einsum("eij,ej->ei", Ke, u[dof])
        nodal = np.bincount(dof.ravel(), weights=fe.ravel(), minlength=3 * n)
        reaction = nodal[3 * np.flatnonzero(grip_hi) + axis]
    E_rel = float(reaction.sum() / (size[other] * p["T"]) / p["strain"] / p["E"])
    y = nodes[:, other]
    edge_tol = _TOL * max(1.0, size[other])
    on_top = keep & (np.abs(y - lo[other] - size[other]) < edge_tol)
    on_bottom = keep & (np.abs(y - lo[other]) < edge_tol)
    free_edge = keep & ~grip_lo & ~grip_hi
    top, bottom = on_top & free_edge, on_bottom & free_edge
    # transverse displacements of the far (top / right) and near (bottom / left) edges
    far = u[3 * np.flatnonzero(top) + other].mean() if top.any() else None
    near = u[3 * np.flatnonzero(bottom) + other].mean() if bottom.any() else None
    scale = -1.0 / size[other] / p["strain"]
    nu = {r: None for r in READOUTS}
    if far is not None:
        nu["paper-free"] = float(far * scale)
        # all nodes of the far edge, the gripped corners (zero transverse displacement) too
        nu["paper"] = float(u[3 * np.flatnonzero(on_top) + other].mean() * scale)
    if far is not None and near is not None:
        nu["two-edge"] = float((far - near) * scale)
        # both edges over all their nodes, the gripped corners too
        every = [u[3 * np.flatnonzero(e) + other].mean() for e in (on_top, on_bottom)]
        nu["two-edge-all"] = float((every[0] - every[1]) * scale)
    d = u[(3 * edges[:, :, None] + np.arange(3)).reshape(len(edges), 6)]
    vm = _von_mises((F @ d[:, :, None])[..., 0], p)
    return u, E_rel, nu, vm


def _assemble(Ke, dof, size):
    """Sparse CSR of element matrices ``Ke`` (m, 6, 6) at DOFs ``dof`` (m, 6); entries at a
    negative DOF are dropped."""
    rows = np.repeat(dof, 6, axis=1).ravel()
    cols = np.tile(dof, (1, 6)).ravel()
    keep = (rows >= 0) & (cols >= 0)
    vals = Ke.ravel()
    if not keep.all():
        rows, cols, vals = rows[keep], cols[keep], vals[keep]
    return scipy.sparse.coo_matrix((vals, (rows, cols)), shape=(size, size)).tocsr()


def _spd_solve(A, b) -> np.ndarray:
    """Solve with a sparse SPD matrix: SuperLU with a symmetric ordering on A^T + A and no
    pivoting (about 2x faster than the default COLAMD ordering for the large tilings, and half
    the fill)."""
    try:
        lu = scipy.sparse.linalg.splu(
            A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
            options={"SymmetricMode": True},
        )  # fmt: skip
    except RuntimeError as err:  # singular: should not happen for a connected frame
        raise SpecimenError(f"singular stiffness ({err})") from None
    return lu.solve(b)


def _mirror_map(nodes, axis, lo, size) -> np.ndarray | None:
    """(n,) image of every node under the reflection about the specimen's mid-plane normal to
    ``axis``; None when some image is not a node (coordinates matched to 1e-6 of the size)."""
    x = nodes.copy()
    x[:, axis] = 2 * lo[axis] + size[axis] - x[:, axis]
    scale = 1e6 / max(1.0, float(size.max()))
    a = np.round((nodes - lo) * scale).astype(np.int64)
    b = np.round((x - lo) * scale).astype(np.int64)
    span = int(max(a.max(), b.max())) + 2
    ka, kb = a[:, 0] * span + a[:, 1], b[:, 0] * span + b[:, 1]
    order = np.argsort(ka, kind="stable")
    pos = np.minimum(np.searchsorted(ka[order], kb), len(ka) - 1)
    m = order[pos]
    return m if np.array_equal(ka[m], kb) else None


class _Mirror(NamedTuple):
    """The symmetric-field reduction of a specimen (:func:`_mirror_reduction`)."""

    #: (3n, r) sparse, ``u = T u_r``
    T: scipy.sparse.csc_matrix
    #: (r,) the full DOF of each reduced unknown's representative
    reduced_dofs: np.ndarray
    #: (m,) orbit size for one strut per orbit, 0 for the others
    element_weight: np.ndarray


def _mirror_reduction(nodes, edges, lo, size, axes=(0, 1)) -> _Mirror | None:
    """The symmetric-field map ``T`` (3n, r) sparse, ``u = T u_r``, over the mirror planes of
    the specimen (its mid-planes whose reflection maps the strut set onto itself), or None
    when there is none.

    Both load cases are symmetric under these reflections (after a rigid shift), so the
    solution is too: under the reflection normal to axis ``a`` the displacement component
    along ``a`` and the rotation change sign, the other component does not. The reduced
    unknowns are those of one representative node per orbit (a half or a quarter of the
    specimen); DOFs that the symmetry forces to zero (odd components on a plane) are dropped.
    ``T^T K T`` is the energy of symmetric fields; every image of a strut adds the same
    ``T^T K_e T``, so it is assembled from one strut per orbit weighted by the orbit's size
    (``element_weight``; a strut in a mirror plane is its own image). Every even D1 x D2
    tiling has both planes: the solve is 4x smaller, its sparse factorization about 8x cheaper.
    ``axes`` limits the planes tried.
    """
    maps = []
    key = np.sort(edges, axis=1)
    flat = key[:, 0] * len(nodes) + key[:, 1]
    for axis in axes:
        m = _mirror_map(nodes, axis, lo, size)
        if m is None:
            continue
        img = np.sort(m[edges], axis=1)
        if np.array_equal(np.sort(flat), np.sort(img[:, 0] * len(nodes) + img[:, 1])):
            maps.append((axis, m))
    if not maps:
        return None
    n = len(nodes)
    k = np.arange(n)
    # group elements: identity, each mirror, and their product
    elems = [(k, np.ones(3))]
    for axis, m in maps:
        sign = np.ones(3)
        sign[axis] = sign[2] = -1.0  # normal component and rotation are odd
        elems += [(m[g], s * sign) for g, s in elems]
    images = np.stack([g for g, _ in elems])  # (G, n)
    rep = images.min(axis=0)
    reps = np.unique(rep)
    rows, cols, vals = [], [], []
    for g, sgn in elems:
        for c in range(3):
            rows.append(3 * g[reps] + c)
            cols.append(3 * reps + c)
            vals.append(np.full(len(reps), sgn[c]))
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    # a DOF reached with both signs (a node on a plane, odd component) is zero
    pair = rows * (3 * n) + cols
    order = np.lexsort((vals, pair))
    pair, vals, rows, cols = pair[order], vals[order], rows[order], cols[order]
    first = np.r_[True, pair[1:] != pair[:-1]]
    last = np.r_[pair[1:] != pair[:-1], True]
    ok = vals[first] == vals[last]
    rows, cols, vals = rows[first][ok], cols[first][ok], vals[first][ok]
    # ... and so is every image of it: drop the representative's column where its own DOF is
    own = rows == cols
    cols_kept = np.unique(cols[own])
    keep = np.isin(cols, cols_kept)
    rows, cols, vals = rows[keep], cols[keep], vals[keep]
    used_cols, col_index = np.unique(cols, return_inverse=True)
    T = scipy.sparse.csc_matrix((vals, (rows, col_index.ravel())), shape=(3 * n, len(used_cols)))
    # every image of a strut adds the same T^T K_e T: assemble one strut per orbit, weighted
    # by the orbit's size (a strut in a mirror plane is its own image)
    keys = np.stack([np.sort(g[edges], axis=1) @ np.array([n, 1]) for g, _ in elems])
    srt = np.sort(keys, axis=0)
    weight = np.where(keys[0] == srt[0], 1 + (srt[1:] != srt[:-1]).sum(axis=0), 0.0)
    return _Mirror(T, used_cols, weight)


# ---------------------------------------------------------------------- batched unit cells
_CACHE: dict = {}


def _unit_cell_operators(p):
    """Per candidate strut, the blocks of the partitioned unit-cell problem of both load cases."""
    key = tuple(sorted((k, v) for k, v in p.items()))
    if key in _CACHE:
        return _CACHE[key]
    nodes = from_design(np.ones(N_EDGES)).nodes
    Ke, F = _element_parts(nodes, EDGES, p)
    dof = np.concatenate([3 * EDGES[:, :1] + np.arange(3), 3 * EDGES[:, 1:] + np.arange(3)], 1)
    full = np.zeros((N_EDGES, 3 * N_NODES, 3 * N_NODES))
    for e in range(N_EDGES):
        full[e][np.ix_(dof[e], dof[e])] = Ke[e]
    j, i = np.divmod(np.arange(N_NODES), GRID)
    ops = []
    for axis in (0, 1):
        c = i if axis == 0 else j  # coordinate index along the load
        o = j if axis == 0 else i
        lo_n, hi_n = c == 0, c == GRID - 1
        prescribed = np.repeat(lo_n | hi_n, 3)
        up = np.zeros(3 * N_NODES)
        up[3 * np.flatnonzero(hi_n) + axis] = p["strain"] * SPACING * (GRID - 1)
        fr = ~prescribed
        r = 3 * np.flatnonzero(hi_n) + axis
        Kff = full[:, fr][:, :, fr]
        g = full[:, fr][:, :, prescribed] @ up[prescribed]
        h = full[:, r][:, :, fr].sum(axis=1)
        c0 = (full[:, r][:, :, prescribed] @ up[prescribed]).sum(axis=1)
        free_edge = ~(lo_n | hi_n)
        top = np.flatnonzero(free_edge & (o == GRID - 1))
        bot = np.flatnonzero(free_edge & (o == 0))
        top_all = np.flatnonzero(o == GRID - 1)
        bot_all = np.flatnonzero(o == 0)
        ops.append(
            dict(
                Kff=Kff.reshape(N_EDGES, -1),
                g=g,
                h=h,
                c0=c0,
                free=fr,
                up=up,
                top=top,
                top_all=top_all,
                bot=bot,
                bot_all=bot_all,
                other=1 - axis,
            )
        )
    # nodal displacements (48) -> local end forces of every candidate strut (42 x 6)
    M = np.zeros((3 * N_NODES, N_EDGES, 6))
    for e in range(N_EDGES):
        M[dof[e], e, :] = F[e].T
    _CACHE[key] = (ops, M.reshape(3 * N_NODES, -1), dof)
    return _CACHE[key]


def unit_cell_properties(designs, return_fields: bool = False, **params) -> dict:
    """Both load cases for a batch of valid 42-bit unit-cell designs; see
    :func:`_unit_cell_properties`. Runs under the FE thread policy."""
    with fe_threads():
        return _unit_cell_properties(designs, return_fields, **params)


def _unit_cell_properties(designs, return_fields: bool = False, **params) -> dict:
    """Both load cases for a batch of valid 42-bit unit-cell designs (dense, vectorized).

    Parameters
    ----------
    designs : (B, 42) array of 0/1
        Valid designs (all 16 nodes connected); invalid ones raise ``SpecimenError``.
    return_fields : bool
        Also return ``displacement`` (2, B, 16, 3) and ``von_mises`` (2, B, 42).

    Returns
    -------
    dict of (B,) arrays
        :data:`RESULT_FIELDS`: ``E11_rel``, ``E22_rel``, ``nu12``, ``nu21`` (the chosen
        ``readout``), ``max_von_mises_1``, ``max_von_mises_2`` and both read-outs.
    """
    p = _params(params)
    D = np.atleast_2d(np.asarray(designs, dtype=float))
    if D.shape[1] != N_EDGES:
        raise ValueError(f"designs must have {N_EDGES} bits, got shape {D.shape}")
    ok = validity(D)
    if not ok.all():
        bad = np.flatnonzero(~ok)
        raise SpecimenError(
            f"{len(bad)} design(s) are not connected networks of all 16 nodes (first: index "
            f"{int(bad[0])}); test them with specimen_test(from_design(d)) instead"
        )
    ops, force_map, dof = _unit_cell_operators(p)
    B = len(D)
    size = SPACING * (GRID - 1)
    res: dict = {}
    fields_u, fields_vm = [], []
    for axis, op in enumerate(ops):
        nf = int(op["free"].sum())
        Kff = (D @ op["Kff"]).reshape(B, nf, nf)
        rhs = -(D @ op["g"])[..., None]
        uf, solved = cholesky_solve(Kff, rhs)
        if not solved.all():  # cannot happen for connected frames; keep it loud
            bad = int(np.flatnonzero(~solved)[0])
            raise SpecimenError(f"singular unit-cell stiffness for design {bad}")
        uf = uf[..., 0]
        reaction = ((D @ op["h"]) * uf).sum(axis=1) + D @ op["c0"]
        E_rel = reaction / (size * p["T"]) / p["strain"] / p["E"]
        u = np.broadcast_to(op["up"], (B, 3 * N_NODES)).copy()
        u[:, op["free"]] = uf
        o = op["other"]
        far, near = u[:, 3 * op["top"] + o].mean(1), u[:, 3 * op["bot"] + o].mean(1)
        forces = (u @ force_map).reshape(B, N_EDGES, 6)
        vm = _von_mises(forces, p) * D
        name = ("E11_rel", "E22_rel")[axis]
        nu = ("nu12", "nu21")[axis]
        res[name] = E_rel
        res[f"{nu}_paper"] = -u[:, 3 * op["top_all"] + o].mean(1) / size / p["strain"]
        res[f"{nu}_paper_free"] = -far / size / p["strain"]
        res[f"{nu}_two_edge"] = -(far - near) / size / p["strain"]
        every = [u[:, 3 * op[k] + o].mean(1) for k in ("top_all", "bot_all")]
        res[f"{nu}_two_edge_all"] = -(every[0] - every[1]) / size / p["strain"]
        res[nu] = res[f"{nu}_{p['readout'].replace('-', '_')}"]
        res[f"max_von_mises_{axis + 1}"] = vm.max(axis=1)
        fields_u.append(u.reshape(B, N_NODES, 3))
        fields_vm.append(vm)
    if return_fields:
        res["displacement"] = np.stack(fields_u)
        res["von_mises"] = np.stack(fields_vm)
    return res
