"""Batched specimen tests of D1 x D2 tilings: what depends only on the size is computed once.

Every D1 x D2 tiling of a valid design has the same nodes (the whole ``(3 D1 + 1) x (3 D2 +
1)`` grid: a valid cell uses all 16 nodes), the same grips and a subset of the same candidate
struts (:func:`~trussdesign.networks.network.tile_candidates`). :class:`TilingSolver` builds, once
per size, everything that does not depend on the design: the strut stiffness matrices, the
mirror-symmetric reduction of :func:`~trussdesign.networks.specimen.specimen_test` (a quarter of
the unknowns for even sizes), sparse operators that scatter the present struts of a batch of
tilings into their reduced systems (one sparse product for the batch), and the read-out
operators (reactions, edge displacements, von Mises stresses). Per tiling and load case:

``method="strips"`` (the default; :class:`_Strips`)
    the reduced tiling's cell rows are identical strips between grid lines (two kinds, the
    cell and its y-mirror), so each kind's interior is condensed onto its two interface
    lines once per tiling, and the interfaces are solved by block Cholesky: dense LAPACK on
    blocks of ``3 (3 D1 / 2 + 1)`` unknowns, no sparse ordering or fill. A wide tiling is
    solved as the tall tiling of the transposed cell (the strips' cost grows with the cube of
    their width).
``method="sparse"``
    one SuperLU factorization of the reduced system (what ``specimen_test`` does, without its
    per-tiling set-up).

The other tiling conventions (``flip``, :data:`~trussdesign.networks.network.FLIPS`: swapped,
rotated, translated cells) have no mirror planes, so their solver keeps every unknown; their
cell rows still alternate between two kinds (each convention flips by parity), which is all
the strips need (checked per size), and a strut two neighbours share is present when either
cell has it (:func:`~trussdesign.networks.network.tile_sources`).

Both solve the same problem as :func:`~trussdesign.networks.specimen.specimen_test` (equal to
1e-10, tested, under every convention); an invalid design (nodes left out, or pieces not
connected to the grips) goes through ``specimen_test`` and gets its warnings and errors.

The peak von Mises stress is taken over one strut per symmetry orbit: under a mirror the
symmetric field maps a strut's local end forces to its image's with the shear and the moments
negated (and the ends swapped where the mirror reverses the strut), which leaves
``|N|``, ``|V|`` and ``max(|M_1|, |M_2|)`` unchanged (tested against the full field).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse
from scipy.linalg.blas import dsyrk as _syrk
from scipy.linalg.blas import dtrsm as _trsm
from scipy.linalg.lapack import dpotrf as _potrf

from ..core.linalg import fe_threads
from .network import (
    FLIP,
    FLIPS,
    N_EDGES,
    SPACING,
    node_positions,
    tile,
    tile_candidates,
    tile_sources,
    transpose_design,
    validity,
)
from .specimen import (
    _TOL,
    READOUTS,
    RESULT_FIELDS,
    SpecimenError,
    _element_parts,
    _mirror_reduction,
    _params,
    _spd_solve,
    _von_mises,
    specimen_test,
    unit_cell_properties,
)

__all__ = ["TilingSolver", "tiling_solver", "specimen_properties"]


@dataclass(frozen=True)
class _Structure:
    """The size-only arrays of one D1 x D2 tiling (no design yet): its nodes and their bounds,
    every candidate strut, the symmetry reduction ``T`` (full DOFs -> reduced unknowns; the
    identity without one) with ``cols`` (the full DOF each unknown stands for), ``rmap`` and
    ``sign`` (each full DOF's unknown and sign, -1 where it has none), the element stiffness
    ``Ke`` and end-force operators ``F`` of every candidate, ``dof`` (m, 6), the representative
    struts ``rep`` (one per orbit) with their reduced stiffness ``Kr`` and unknowns ``rd``,
    and ``axes`` (the mirror planes reduced)."""

    nodes: np.ndarray
    lo: np.ndarray
    size: np.ndarray
    cand: np.ndarray
    T: scipy.sparse.spmatrix
    cols: np.ndarray
    rmap: np.ndarray
    sign: np.ndarray
    Ke: np.ndarray
    F: np.ndarray
    dof: np.ndarray
    rep: np.ndarray
    Kr: np.ndarray
    rd: np.ndarray
    axes: tuple


def _structure(D1: int, D2: int, flip: str, p: dict) -> _Structure:
    """The :class:`_Structure` of a D1 x D2 tiling by ``flip`` with the material ``p``.

    The mirror planes every tiling of this size has are reduced: even mirrored sizes only (an
    odd tiling, or another convention's, is symmetric only for a symmetric cell, which the
    general solver finds by itself)."""
    nodes = node_positions(3 * D1 + 1, 3 * D2 + 1, SPACING)
    cand, _ = tile_candidates(D1, D2)
    n = len(nodes)
    lo = nodes.min(axis=0)
    size = nodes.max(axis=0) - lo
    axes = ()
    if p["symmetry"] and flip == "mirror":
        axes = tuple(a for a, D in ((0, D1), (1, D2)) if D % 2 == 0)
    sym = _mirror_reduction(nodes, cand, lo, size, axes) if axes else None
    if sym is None:
        T = scipy.sparse.identity(3 * n, format="csc")
        cols, weight = np.arange(3 * n), np.ones(len(cand))
    else:
        T, cols, weight = sym
    Tr = T.tocsr()
    rmap = np.full(3 * n, -1)
    sign = np.zeros(3 * n)
    has = np.diff(Tr.indptr) > 0
    rmap[has], sign[has] = Tr.indices, Tr.data
    Ke, F = _element_parts(nodes, cand, p)
    dof = np.concatenate([3 * cand[:, :1] + np.arange(3), 3 * cand[:, 1:] + np.arange(3)], 1)
    rep = np.flatnonzero(weight)
    sg = sign[dof[rep]] * np.sqrt(weight[rep])[:, None]
    Kr = Ke[rep] * sg[:, :, None] * sg[:, None, :]
    return _Structure(nodes, lo, size, cand, T, cols, rmap, sign, Ke, F, dof, rep, Kr,
                      rmap[dof[rep]], axes)  # fmt: skip


class _LoadCase:
    """The size-only parts of one load case (``axis`` 0: load case 1, 1: load case 2)."""

    def __init__(self, axis: int, st: _Structure, p: dict, sparse: bool = True):
        nodes, lo, size, T, cols = st.nodes, st.lo, st.size, st.T, st.cols
        rd, Kr, Ke_full, dof, rep = st.rd, st.Kr, st.Ke, st.dof, st.rep
        F_rep = st.F[rep]
        n3, r = T.shape
        other = 1 - axis
        x, y = nodes[:, axis], nodes[:, other]
        on_lo = np.abs(x - lo[axis]) < _TOL * max(1.0, size[axis])
        on_hi = np.abs(x - lo[axis] - size[axis]) < _TOL * max(1.0, size[axis])
        edge_tol = _TOL * max(1.0, size[other])
        on_far = np.abs(y - lo[other] - size[other]) < edge_tol
        on_near = np.abs(y - lo[other]) < edge_tol
        prescribed = np.repeat(on_lo | on_hi, 3)
        u = np.zeros(n3)
        u[3 * np.flatnonzero(on_hi) + axis] = p["strain"] * size[axis]
        # the symmetric part of the problem, as in specimen._load_case: a rigid shift by half
        # the grip displacement makes the load odd about the mid-plane normal to it
        self.shift = np.zeros(n3)
        self.shift[axis::3] = 0.5 * p["strain"] * size[axis]
        self.full_free = ~prescribed
        self.full_value = u - self.shift
        P = prescribed[cols]
        self.free = ~P
        nF = int(self.free.sum())
        self.nF = nF
        self.ur0 = np.zeros(r)
        self.ur0[P] = (u - self.shift)[cols[P]]
        if sparse:
            self._sparse_system(r, nF, rd, Kr)
        Tr = T.tocsr()
        # reaction: the axis forces of the struts at the far grip on its nodes
        hi_el = np.flatnonzero(on_hi[dof[:, [0, 3]] // 3].any(axis=1))
        dh = dof[hi_el]
        mask = np.zeros((len(hi_el), 6))
        mask[on_hi[dh // 3] & (dh % 3 == axis)] = 1.0
        w = np.einsum("ek,ekj->ej", mask, Ke_full[hi_el])  # (h, 6) rows summed
        Wsp = scipy.sparse.csr_matrix(
            (w.ravel(), (np.repeat(np.arange(len(hi_el)), 6), dh.ravel())),
            shape=(len(hi_el), n3),
        )
        self.hi_el = hi_el
        self.reaction_op = (Wsp @ Tr).tocsr()
        self.reaction_shift = Wsp @ self.shift
        self.area = size[other] * p["T"]
        # transverse displacement of the far (top / right) and near edges
        free_edge = ~on_lo & ~on_hi
        sel = {"far": on_far & free_edge, "near": on_near & free_edge, "all": on_far,
               "all_near": on_near}  # fmt: skip
        # (4, r): the mean transverse displacement of each node set
        self.edge_op = np.vstack(
            [np.asarray(Tr[3 * np.flatnonzero(s) + other].mean(axis=0)).ravel()
             for s in sel.values()]
        )  # fmt: skip
        self.scale = -1.0 / size[other] / p["strain"]
        # local end forces of the representative struts: f = FT @ ur + F @ shift
        R = len(rep)
        D = dof[rep]
        FT = scipy.sparse.csr_matrix(
            (F_rep.reshape(R * 6, 6).ravel(),
             (np.repeat(np.arange(R * 6), 6), np.repeat(D, 6, axis=0).ravel())),
            shape=(R * 6, n3),
        )  # fmt: skip
        self.force_op = (FT @ Tr).tocsr()
        self.force_shift = FT @ self.shift
        self.R = R

    def _sparse_system(self, r, nF, rd, Kr):
        """The operators of ``method="sparse"``: the pattern of the reduced K_FF in CSC order,
        ``M_ff`` (its data from a batch's present struts), ``M_has`` (which entries a tiling
        has) and ``M_fp`` (the right-hand side of the prescribed DOFs)."""
        fidx = np.full(r, -1)
        fidx[self.free] = np.arange(nF)
        R = len(rd)
        rows = np.broadcast_to(rd[:, :, None], (R, 6, 6))
        colsr = np.broadcast_to(rd[:, None, :], (R, 6, 6))
        elem = np.broadcast_to(np.arange(R)[:, None, None], (R, 6, 6))
        ok = (rows >= 0) & (colsr >= 0)
        fi = np.where(ok, fidx[np.maximum(rows, 0)], -1)
        fj = np.where(ok, fidx[np.maximum(colsr, 0)], -1)
        ff = (fi >= 0) & (fj >= 0)
        # the pattern in CSC order (column, then row), with the whole diagonal
        code = np.concatenate([fj[ff] * nF + fi[ff], np.arange(nF) * (nF + 1)])
        ucode, inv = np.unique(code, return_inverse=True)
        inv = inv.ravel()[: int(ff.sum())]
        self.indices = (ucode % nF).astype(np.int32)
        self.column = (ucode // nF).astype(np.int64)
        self.indptr = np.searchsorted(self.column, np.arange(nF + 1)).astype(np.int32)
        # data of the reduced K_FF = M_ff @ present_reps; rhs = -(K_FP u_P) = M_fp @ present
        self.M_ff = scipy.sparse.csr_matrix((Kr[ff], (inv, elem[ff])), shape=(len(ucode), R))
        # which pattern entries a tiling has: those of its struts (exact zeros of a strut's
        # matrix kept, as the general solver's assembly does: they shape the fill-reducing
        # ordering); every free DOF of a valid tiling has a strut, so the diagonal is there too
        self.M_has = scipy.sparse.csr_matrix(
            (np.ones(int(ff.sum())), (inv, elem[ff])), shape=(len(ucode), R)
        )
        self.M_has.sum_duplicates()
        self.M_has.data[:] = 1.0
        fp = (fi >= 0) & (colsr >= 0) & ~self.free[np.maximum(colsr, 0)] & ok
        self.M_fp = scipy.sparse.csr_matrix(
            (-Kr[fp] * self.ur0[colsr[fp]], (fi[fp], elem[fp])), shape=(nF, R)
        )


def _check_row_period(cand, sources, nx):
    """The strips solver condenses two kinds of cell row (rows 0 and 1) and copies them: check
    that every cell row's struts come from the same cell struts as row 0's or row 1's (true of
    every convention of :data:`~trussdesign.networks.network.FLIPS`: each flips by parity)."""
    j = cand // nx
    i = cand % nx
    inner = ~((j[:, 0] == j[:, 1]) & (j[:, 0] % 3 == 0))  # not on a grid line between rows
    row = np.minimum(j[:, 0], j[:, 1]) // 3
    key = {}
    for e in np.flatnonzero(inner):
        k = int(row[e])
        shape = (k % 2, int(i[e, 0]), int(i[e, 1]), int(j[e, 0] - 3 * k), int(j[e, 1] - 3 * k))
        got = tuple(sorted(sources[e]))
        if key.setdefault(shape, got) != got:
            raise AssertionError(f"cell row {k} is not a copy of row {k % 2}")


def _chol(A):
    """Lower Cholesky factor (LAPACK potrf); a clear error for a matrix that is not SPD."""
    c, info = _potrf(A, lower=1, clean=0, overwrite_a=0)
    if info != 0:
        raise SpecimenError(f"singular stiffness (a strip or interface block is not positive "
                            f"definite, LAPACK potrf info {info})")  # fmt: skip
    return c


class _Strips:
    """The tiling's reduced problem as rows of identical strips between grid lines.

    Cell row ``k`` of the (reduced) tiling occupies grid lines ``3k .. 3k + 3``; every strut
    joins 8-neighbours, so the nodes of its two inner lines (the strip's interior) couple only
    to each other and to the lines ``3k`` and ``3k + 3`` (the interfaces). Cell rows alternate
    between the cell and its y-mirror, so there are two kinds of strip, each a copy of row 0
    or row 1: their stiffness, condensed onto the two interfaces (a Schur complement of the
    interior), is computed once per tiling and kind, not once per row. The interfaces then form
    a block-tridiagonal system solved by block Cholesky (one dense factorization of an
    interface block per grid line), and every strip's interior follows from its interfaces
    in one product per kind. All constraints (grips, the symmetry planes' zero components) act
    on the same DOFs of every strip, and on the interfaces where they vary (the bottom and top
    lines). Dense LAPACK on blocks of ``3 (3 D1 / 2 + 1)`` (interfaces) and twice that
    (interiors): no sparse ordering or fill, and the strips' work does not grow with ``D2``.

    The unknowns are "quarter DOFs": the three DOFs of every representative node (the nodes of
    the reduced domain), the reduced problem's eliminated components constrained to zero.
    """

    def __init__(self, nx, imax, jmax, rep_edges, Kr):
        """``nx``: nodes per grid line of the tiling; ``imax``, ``jmax``: the largest column and
        row of the reduced domain; ``rep_edges`` (R, 2) the representative struts and ``Kr``
        (R, 6, 6) their weighted stiffness (the reduced problem's, on their own DOFs)."""
        R = len(rep_edges)
        self.nxq = nxq = imax + 1
        self.nS = nS = jmax // 3
        self.nI = nS + 1
        self.g = g = 3 * nxq
        self.ns = ns = 2 * g
        self.m = m = ns + 2 * g
        self.nq = 3 * nxq * (jmax + 1)
        i = rep_edges % nx
        j = rep_edges // nx
        if i.max() > imax or j.max() > jmax:
            raise AssertionError("a representative strut leaves the reduced domain")
        line_owned = (j[:, 0] == j[:, 1]) & (j[:, 0] % 3 == 0)
        strip = np.minimum(j[:, 0], j[:, 1]) // 3
        rows, vals, elems = [], [], []
        a = np.arange(6)
        node_of = a // 3  # local DOF -> end (0 or 1)
        comp = a % 3
        for e_sel, kind in ((~line_owned & (strip == 0), 0), (~line_owned & (strip == 1), 1)):
            es = np.flatnonzero(e_sel)
            if not len(es):
                continue
            k = kind
            jj = j[es][:, node_of]  # (E, 6)
            ii = i[es][:, node_of]
            loc = np.where(
                (jj == 3 * k + 1) | (jj == 3 * k + 2),
                ((jj - 3 * k - 1) * nxq + ii) * 3 + comp,
                np.where(jj == 3 * k, ns + ii * 3 + comp, ns + g + ii * 3 + comp),
            )
            off = kind * m * m
            rows.append((off + loc[:, :, None] * m + loc[:, None, :]).ravel())
            elems.append(np.repeat(es, 36))
            vals.append(Kr[es].ravel())
        es = np.flatnonzero(line_owned)
        if len(es):
            kk = j[es, 0] // 3
            loc = i[es][:, node_of] * 3 + comp
            off = 2 * m * m + kk[:, None, None] * g * g
            rows.append((off + loc[:, :, None] * g + loc[:, None, :]).ravel())
            elems.append(np.repeat(es, 36))
            vals.append(Kr[es].ravel())
        self.nbuf = 2 * m * m + self.nI * g * g
        self.M = scipy.sparse.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(elems))),
            shape=(self.nbuf, R),
        )
        self.nx = nx


class _StripCase:
    """The constraints of one load case on the strips and interfaces (quarter DOFs)."""

    def __init__(self, st: _Strips, rmap, r, full_free, full_value):
        """``rmap`` (3n,) the reduced unknown of each full DOF (-1: eliminated), ``r`` their
        number; ``full_free``, ``full_value`` (3n,) the load case's free DOFs and the values of
        the others (shifted, as the reduced problem's)."""
        nxq, g, ns, nq = st.nxq, st.g, st.ns, st.nq
        # quarter DOF -> full DOF of the same node and component
        q = np.arange(nq)
        n_, c = np.divmod(q, 3)
        jq, iq = np.divmod(n_, nxq)
        full = (jq * st.nx + iq) * 3 + c
        red = rmap[full]  # reduced unknown, -1: eliminated (zero)
        free_q = (red >= 0) & full_free[full]
        value_q = np.where(red >= 0, full_value[full], 0.0)
        # strip interiors (quarter DOFs of the two inner lines of each cell row): the same
        # constraints in every strip (checked)
        inner = [np.flatnonzero((jq == 3 * k + 1) | (jq == 3 * k + 2)) for k in range(st.nS)]
        interior = []
        for k, sel in enumerate(inner):
            interior.append((free_q[sel], value_q[sel]))
            same = np.array_equal(interior[k][0], interior[0][0]) and np.allclose(
                interior[k][1], interior[0][1], rtol=0, atol=1e-14
            )
            if not same:
                raise AssertionError(f"strip {k} is constrained unlike strip 0")
        f_int, v_int = interior[0]
        self.fi = np.flatnonzero(f_int)
        self.pi = np.flatnonzero(~f_int)
        self.v_pi = v_int[self.pi]
        self.G = np.arange(ns, ns + 2 * g)
        # interfaces: constraints per line
        self.line_free, self.line_value = [], []
        for k in range(st.nI):
            sel = jq == 3 * k
            self.line_free.append(np.flatnonzero(free_q[sel]))
            self.line_value.append(np.where(free_q[sel], 0.0, value_q[sel]))
        # where the solution goes: quarter DOFs of the strip interiors and the lines
        self.q_interior = [sel[self.fi] for sel in inner]
        self.q_line = [np.flatnonzero(jq == 3 * k) for k in range(st.nI)]
        # flat gathers of the free blocks (faster than np.ix_ per tiling)
        gg = 2 * g
        self.ff_flat = [(f[:, None] * g + f[None, :]).ravel() for f in self.line_free]
        self.off_flat = [
            (self.line_free[k][:, None] * gg + g + self.line_free[k + 1][None, :]).ravel()
            for k in range(st.nS)
        ]
        self.has_value = [bool(np.any(v)) for v in self.line_value]
        self.q_constrained = [sel[self.pi] for sel in inner]
        # the reduced unknowns are the non-eliminated quarter DOFs: check the maps agree
        has = red >= 0
        if not np.array_equal(np.sort(red[has]), np.arange(r)):
            raise AssertionError("reduced unknowns and quarter DOFs do not match")
        self.q_of_red = np.empty(r, dtype=np.int64)
        self.q_of_red[red[has]] = q[has]

    def solve(self, st: _Strips, buf) -> np.ndarray:
        """(r,) reduced displacements of one tiling from its block buffer (``st.M @ present``).

        Strip kind ``t`` (interior ``i``, interfaces ``G``): ``A = L L^T``, ``Y = L^-1 [K_iG |
        l]`` with ``l`` the load of the constrained interior DOFs; the condensed stiffness on its
        interfaces is ``K_GG - Y_G^T Y_G`` and its load ``-Y_G^T y_l - K_Gp v_p``. Interfaces:
        block Cholesky, ``W_k = D_k - Y_k^T Y_k`` with ``Y_k = L_(k-1)^-1 O_(k-1)``.
        """
        m, g = st.m, st.g
        fi, pi, G = self.fi, self.pi, self.G
        S, gl, Lc, Yi = [None, None], [None, None], [None, None], [None, None]
        for t in range(min(2, st.nS)):
            Ks = buf[t * m * m : (t + 1) * m * m].reshape(m, m)
            Kfi = Ks[fi]
            rhs = np.empty((len(fi), 2 * g + 1), order="F")
            rhs[:, : 2 * g] = Kfi[:, G]
            rhs[:, 2 * g] = -(Kfi[:, pi] @ self.v_pi)
            Lc[t] = _chol(Kfi[:, fi])
            Y = _trsm(1.0, Lc[t], rhs, lower=1, overwrite_b=1)
            YG = Y[:, : 2 * g]
            S[t] = Ks[np.ix_(G, G)] - YG.T @ YG
            gl[t] = -(YG.T @ Y[:, 2 * g]) - Ks[np.ix_(G, pi)] @ self.v_pi
            Yi[t] = Y
        lines = buf[2 * m * m :].reshape(st.nI, g, g)
        Lo, Up = slice(0, g), slice(g, 2 * g)
        free, value = self.line_free, self.line_value
        Lk, Yk, zk = [None] * st.nI, [None] * st.nI, [None] * st.nI
        for k in range(st.nI):
            D = lines[k].copy()
            load = np.zeros(g)
            if k >= 1:
                t = (k - 1) % 2
                D += S[t][Up, Up]
                load += gl[t][Up]
            if k < st.nS:
                t = k % 2
                D += S[t][Lo, Lo]
                load += gl[t][Lo]
            f = free[k]
            b = load  # the constrained DOFs' values go to the right-hand side
            if self.has_value[k]:
                b -= D @ value[k]
            if k >= 1 and self.has_value[k - 1]:
                b -= S[(k - 1) % 2][Up, Lo] @ value[k - 1]
            if k < st.nS and self.has_value[k + 1]:
                b -= S[k % 2][Lo, Up] @ value[k + 1]
            if not len(f):
                continue
            b = b[f]
            Dff = D.ravel()[self.ff_flat[k]].reshape(len(f), len(f)).T  # Fortran order
            if k >= 1 and Lk[k - 1] is not None:
                O = S[(k - 1) % 2].ravel()[self.off_flat[k - 1]].reshape(len(free[k - 1]), len(f))
                Y = _trsm(1.0, Lk[k - 1], O, lower=1)
                Dff = _syrk(-1.0, Y, beta=1.0, c=Dff, trans=1, lower=1, overwrite_c=1)
                b = b - Y.T @ zk[k - 1]
                Yk[k] = Y
            Lk[k] = _chol(Dff)
            zk[k] = _trsm(1.0, Lk[k], b[:, None], lower=1)[:, 0]
        u_lines = [None] * st.nI
        for k in range(st.nI - 1, -1, -1):
            u = value[k].copy()
            if Lk[k] is not None:
                r = zk[k]
                if k + 1 < st.nI and Yk[k + 1] is not None:
                    r = r - Yk[k + 1] @ u_lines[k + 1][free[k + 1]]
                u[free[k]] = _trsm(1.0, Lk[k], r[:, None], lower=1, trans_a=1)[:, 0]
            u_lines[k] = u
        uq = np.zeros(st.nq)
        for k in range(st.nI):
            uq[self.q_line[k]] = u_lines[k]
        for t in range(min(2, st.nS)):  # interiors: L^T u_i = y_l - Y_G u_G, all strips of a kind
            ks = np.arange(t, st.nS, 2)
            UG = np.stack([np.concatenate([u_lines[k], u_lines[k + 1]]) for k in ks], axis=1)
            Ui = _trsm(1.0, Lc[t], Yi[t][:, 2 * g : 2 * g + 1] - Yi[t][:, : 2 * g] @ UG,
                       lower=1, trans_a=1)  # fmt: skip
            for c, k in enumerate(ks):
                uq[self.q_interior[k]] = Ui[:, c]
                uq[self.q_constrained[k]] = self.v_pi
        return uq[self.q_of_red]


class TilingSolver:
    """Both load cases of D1 x D2 tilings of valid designs, with the size's structure built once.

    Parameters
    ----------
    D1, D2 : int
        Tiling size (cells along x and y).
    **params
        As :func:`~trussdesign.networks.specimen.specimen_test` (material, ``beam``,
        ``readout``, ``symmetry``).

    Examples
    --------
    >>> solver = TilingSolver(20, 20)                       # doctest: +SKIP
    >>> props = solver.properties(designs, progress=True)   # dict of (B,) arrays
    """

    METHODS = ("strips", "sparse")

    def __init__(self, D1: int, D2: int, method: str = "strips", orient: bool = True,
                 flip: str = FLIP, **params):  # fmt: skip
        D1, D2 = int(D1), int(D2)
        if method not in self.METHODS:
            raise ValueError(f"method must be one of {self.METHODS}, got {method!r}")
        if flip not in FLIPS:
            raise ValueError(f"flip must be one of {FLIPS}, got {flip!r}")
        self.method, self.flip = method, flip
        if D1 < 1 or D2 < 1:
            raise ValueError(f"tiling sizes must be >= 1, got {D1} x {D2}")
        self.D1, self.D2, self.params = D1, D2, dict(params)
        p = self._p = _params(params)
        # the strips run along x and their cost grows with the cube of the interface (x) length:
        # a wide tiling is solved as the tall tiling of the transposed cell (x and y, load
        # cases 1 and 2 exchanged)
        self._inner = None
        if orient and D1 > D2:
            self._inner = TilingSolver(D2, D1, method, orient=False, flip=flip, **params)
            self.sources, self.reduced = self._inner.sources, self._inner.reduced
            return
        # (m, 2) the cell struts of each candidate (two where neighbours share it)
        self.sources = tile_sources(D1, D2, flip)
        st = _structure(D1, D2, flip, p)
        self.rep, self.reduced = st.rep, st.T.shape[1]
        self.cases = [_LoadCase(axis, st, p, sparse=method == "sparse") for axis in (0, 1)]
        if method == "strips":
            self._strips, self._strip_cases = self._strip_solver(st)

    def _strip_solver(self, st: _Structure):
        """The strips of ``method="strips"`` and each load case's solver over them."""
        if not np.isin(st.sign[st.dof[st.rep]], (0.0, 1.0)).all():
            raise AssertionError("a representative node's own DOF has a negative sign")
        nx = 3 * self.D1 + 1
        _check_row_period(st.cand, self.sources, nx)
        imax = 3 * self.D1 // 2 if 0 in st.axes else 3 * self.D1
        jmax = 3 * self.D2 // 2 if 1 in st.axes else 3 * self.D2
        strips = _Strips(nx, imax, jmax, st.cand[st.rep], st.Kr)
        cases = [_StripCase(strips, st.rmap, self.reduced, lc.full_free, lc.full_value)
                 for lc in self.cases]  # fmt: skip
        return strips, cases

    def __repr__(self):
        return (f"TilingSolver({self.D1} x {self.D2}, {self.flip}: {len(self.sources)} "
                f"candidate struts, "
                f"{self.reduced} reduced unknowns)")  # fmt: skip

    def properties(self, designs, progress: bool = False, batch: int = 32) -> dict:
        """Properties of the tilings of ``designs`` (B, 42): dict of (B,) arrays with the keys
        :data:`~trussdesign.networks.specimen.RESULT_FIELDS`.

        Raises
        ------
        SpecimenError
            For a design whose tiling has an undefined load case (as ``specimen_test``).
        """
        D = np.atleast_2d(np.asarray(designs)).astype(bool)
        if D.shape[1] != N_EDGES:
            raise ValueError(f"a design has {N_EDGES} bits, got {D.shape[1]}")
        out = {k: np.full(len(D), np.nan) for k in RESULT_FIELDS}
        valid = validity(D)
        bar = None
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=len(D), desc=f"tilings {self.D1}x{self.D2}", unit="tiling")
        with fe_threads():
            for b in np.flatnonzero(~valid):  # the general solver, with its warnings and errors
                r = specimen_test(tile(D[b], self.D1, self.D2, flip=self.flip), **self.params)
                if r.errors:
                    raise SpecimenError(f"design {b} at {self.D1}x{self.D2}: "
                                        f"{r.to_record()['error']}")  # fmt: skip
                for k in RESULT_FIELDS:
                    out[k][b] = getattr(r, k)
                if bar is not None:
                    bar.update(1)
            ok = np.flatnonzero(valid)
            solver, Dv, res = self, D, out
            if self._inner is not None:
                solver, Dv = self._inner, transpose_design(D)
                res = {k: np.full(len(D), np.nan) for k in RESULT_FIELDS}
            if solver.method == "strips":  # the batch's dense blocks: at most ~32 MB
                batch = max(1, min(batch, 4_000_000 // solver._strips.nbuf))
            for s in range(0, len(ok), batch):
                idx = ok[s : s + batch]
                solver._solve_batch(Dv[idx], idx, res)
                if bar is not None:
                    bar.update(len(idx))
            if self._inner is not None:
                for k in RESULT_FIELDS:
                    out[k][ok] = res[_TRANSPOSED[k]][ok]
        if bar is not None:
            bar.close()
        return out

    def _solve_batch(self, D, idx, out):
        on_all = D[:, self.sources[:, 0]] | D[:, self.sources[:, 1]]  # (B, m) the tilings' struts
        present = on_all[:, self.rep].T.astype(float)  # (R, B) representative struts
        chosen = self._p["readout"]
        strips = self.method == "strips"
        if strips:
            buf = self._strips.M @ present  # (nbuf, B) the strips' and lines' dense blocks
        for axis, lc in enumerate(self.cases):
            if not strips:
                data = lc.M_ff @ present  # (nnz, B)
                has = lc.M_has @ present > 0
                rhs = lc.M_fp @ present  # (nF, B)
            for j, b in enumerate(idx):
                if strips:
                    ur = self._strip_cases[axis].solve(self._strips, buf[:, j])
                else:
                    d = data[:, j]
                    nz = has[:, j]
                    indptr = np.concatenate(
                        [[0], np.cumsum(np.bincount(lc.column[nz], minlength=lc.nF))]
                    )  # fmt: skip
                    A = scipy.sparse.csc_matrix((d[nz], lc.indices[nz], indptr), shape=(lc.nF,) * 2)
                    ur = lc.ur0.copy()
                    ur[lc.free] = _spd_solve(A, rhs[:, j])
                reaction_el = lc.reaction_op @ ur + lc.reaction_shift
                on = on_all[j, lc.hi_el]
                E_rel = float(reaction_el[on].sum() / lc.area / self._p["strain"] / self._p["E"])
                far, near, every, every_near = lc.edge_op @ ur
                nu = {"paper": every * lc.scale, "paper-free": far * lc.scale,
                      "two-edge": (far - near) * lc.scale,
                      "two-edge-all": (every - every_near) * lc.scale}  # fmt: skip
                f = (lc.force_op @ ur + lc.force_shift).reshape(lc.R, 6)
                vm = _von_mises(f[present[:, j] > 0], self._p)
                name = ("E11_rel", "E22_rel")[axis]
                out[name][b] = E_rel
                out[f"max_von_mises_{axis + 1}"][b] = float(vm.max())
                nu_name = ("nu12", "nu21")[axis]
                for r in READOUTS:
                    out[f"{nu_name}_{r.replace('-', '_')}"][b] = float(nu[r])
                out[nu_name][b] = float(nu[chosen])


#: each result field's counterpart under the exchange of x and y
_TRANSPOSED = {
    "E11_rel": "E22_rel",
    "E22_rel": "E11_rel",
    "max_von_mises_1": "max_von_mises_2",
    "max_von_mises_2": "max_von_mises_1",
}
for _r in ("", *(f"_{r.replace('-', '_')}" for r in READOUTS)):
    _TRANSPOSED.update({f"nu12{_r}": f"nu21{_r}", f"nu21{_r}": f"nu12{_r}"})
assert set(_TRANSPOSED) == set(RESULT_FIELDS)

_SOLVERS: dict = {}


def tiling_solver(D1: int, D2: int, method: str = "strips", flip: str = FLIP,
                  **params) -> TilingSolver:  # fmt: skip
    """The :class:`TilingSolver` of one size, convention and parameter set, built once per
    process (a few of the largest, 20 x 20, take about a second and some tens of MB)."""
    key = (int(D1), int(D2), method, flip, tuple(sorted(params.items())))
    if key not in _SOLVERS:
        if len(_SOLVERS) >= 24:
            _SOLVERS.pop(next(iter(_SOLVERS)))
        _SOLVERS[key] = TilingSolver(D1, D2, method, flip=flip, **params)
    return _SOLVERS[key]


def specimen_properties(
    designs, D1: int = 1, D2: int = 1, progress: bool = False, flip: str = FLIP, **params
) -> dict:
    """Properties of the D1 x D2 tilings of a batch of designs: dict of (B,) arrays with the
    keys :data:`~trussdesign.networks.specimen.RESULT_FIELDS`.

    1 x 1: the vectorized unit-cell path
    (:func:`~trussdesign.networks.specimen.unit_cell_properties`). Larger tilings: the
    batched :class:`TilingSolver` of the size (built once
    per process; ``method="strips"``, the default, or ``"sparse"``), which sends an invalid
    design to :func:`~trussdesign.networks.specimen.specimen_test`. Both equal
    ``specimen_test`` to 1e-10 (tested).

    ``flip``: the tiling convention (:data:`~trussdesign.networks.network.FLIPS`); other
    than ``"mirror"``, the solver has no mirror reduction (the whole tiling's unknowns; its
    cell rows are still two kinds of strip).

    Raises
    ------
    SpecimenError
        For a design with an undefined load case.
    """
    D = np.atleast_2d(np.asarray(designs))
    if (D1, D2) == (1, 1):
        params.pop("method", None)
        return unit_cell_properties(D, **params)
    return tiling_solver(D1, D2, flip=flip, **params).properties(D, progress=progress)
