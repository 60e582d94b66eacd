"""The batched FE of octant trusses: the fast path of :func:`trussdesign.core.homogenize`.

The mirrored lattice of an octant truss has the three reflection symmetries, so each load case
has a definite parity under each reflection and its fluctuation field does too. Normal strains
are even under all three, ``gamma_23`` odd under the y- and z-reflections, etc. The problem
therefore reduces to the octant with symmetric/antisymmetric conditions on the six mirror
planes (``x = 0`` and ``x = 1`` are both mirror planes of the periodic lattice): one solve for
the normal block and one for each shear modulus, with struts in a mirror plane weighted by 1/2
per plane. ``C`` is orthotropic by construction. Many trusses are assembled at once and solved
with batched dense Cholesky factorizations. It equals the general sparse path on the mirrored
:class:`~trussdesign.core.lattice.PeriodicLattice` to 1e-10 (tested).

Importing :mod:`trussdesign.trusses` registers :func:`homogenize_octants` for
:class:`~trussdesign.trusses.octant.Truss` with :func:`trussdesign.core.homogenize`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.linalg

from ..core.homogenize import is_singular, register_solver, strut_parts
from ..core.lattice import LatticeError, strut_radius
from ..core.linalg import cholesky_solve
from .octant import N_NODES, DisconnectedTrussError, Truss, connected_batch

__all__ = ["octant_stiffness", "homogenize_octants", "strut_weights", "octant_affine_stiffness"]


# ---------------------------------------------------------------------- octant trusses
# parity (x, y, z reflections) of the fluctuation field and the strain indices of each solve
_CASES = (((1, 1, 1), (0, 1, 2)), ((1, -1, -1), (3,)), ((-1, 1, -1), (4,)), ((-1, -1, 1), (5,)))


def _fixed_dofs(on_plane, parity):
    """(n, 6) bool: DOFs fixed by the mirror conditions of ``parity`` at nodes on planes.

    On a plane normal to axis ``a``: even parity fixes ``w_a`` and the two rotations about the
    other axes; odd parity fixes the two in-plane translations and the rotation about ``a``.
    """
    fixed = np.zeros(on_plane.shape[:-1] + (6,), bool)
    for a in range(3):
        others = [b for b in range(3) if b != a]
        on = on_plane[..., a]
        if parity[a] > 0:
            cols = [a] + [3 + b for b in others]
        else:
            cols = others + [3 + a]
        for c in cols:
            fixed[..., c] |= on
    return fixed


def homogenize_octants(
    trusses: Sequence[Truss], rho, E, nu, shear, k, chunk_size, progress, mirror_struts="merged"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The registered solver: :func:`octant_stiffness` over chunks of similar size.

    Returns ``C`` (B, 6, 6), ``radius`` (B,) and ``mechanism`` (B,) in the order given.
    """
    nused = np.array([int(t.used.sum()) for t in trusses])
    order = np.argsort(nused, kind="stable")  # similar sizes share a chunk: less padding
    C = np.zeros((len(trusses), 6, 6))
    radius = np.empty(len(trusses))
    mech = np.zeros(len(trusses), bool)
    chunks = [order[s : s + chunk_size] for s in range(0, len(order), chunk_size)]
    if progress:
        from tqdm.auto import tqdm

        chunks = tqdm(chunks, desc="homogenize", unit="chunk")
    for idx in chunks:
        A = np.stack([trusses[i].adjacency for i in idx])
        P = np.stack([trusses[i].positions for i in idx])
        c, r, m = octant_stiffness(A, P, rho, E, nu, shear, k, first_index=int(idx[0]),
                                   mirror_struts=mirror_struts)  # fmt: skip
        C[idx], radius[idx], mech[idx] = c, r, m
    return C, radius, mech


def strut_weights(A, P, mirror_struts: str = "merged", first_index: int = 0) -> tuple:
    """The struts of a batch of octant trusses and the share of each the octant owns.

    Parameters
    ----------
    A : (B, 27, 27) bool adjacency; P : (B, 27, 3) node positions in the octant ``[0, 1]^3``
    mirror_struts : {"merged", "doubled"}
        A strut in k mirror/cell planes is owned with weight ``2^-k`` (``"merged"``: its
        coinciding mirror images are one beam) or 1 (``"doubled"``: ``2^k`` beams).

    Returns
    -------
    owner, i, j : (S,) int the truss and end nodes of each strut; dx : (S, 3) its vector
    ``P[j] - P[i]``; w : (S,) its weight

    Raises
    ------
    LatticeError
        A zero-length strut (coincident nodes).
    """
    if mirror_struts not in ("merged", "doubled"):
        raise ValueError(f"mirror_struts must be 'merged' or 'doubled', got {mirror_struts!r}")
    A, P = np.asarray(A, bool), np.asarray(P, float)
    on_plane = (np.abs(P) < 1e-12) | (np.abs(P - 1.0) < 1e-12)
    owner, ei, ej = np.nonzero(np.triu(A, 1))
    dx = P[owner, ej] - P[owner, ei]
    L = np.linalg.norm(dx, axis=1)
    if np.any(L < 1e-9):
        b = int(owner[np.argmin(L)])
        raise LatticeError(f"truss {first_index + b} has a zero-length strut (coincident nodes)")
    in_plane = (np.abs(dx) < 1e-12) & on_plane[owner, ei]
    w = 0.5 ** in_plane.sum(axis=1)  # share of the strut owned by the octant
    if mirror_struts == "doubled":  # every mirror image its own beam: 8 copies per 8 octants
        w = np.ones_like(w)
    return owner, ei, ej, dx, w


def octant_affine_stiffness(trusses, relative_density: float = 0.15, E: float = 1.0,
                      mirror_struts: str = "merged") -> np.ndarray:  # fmt: skip
    """The stretch-only (affine, pin-jointed Voigt) stiffness of octant trusses, batched.

    :func:`trussdesign.core.validation.affine_stiffness` of the mirrored cell (equal to it
    under the merged count; tested) without building the cell, and under either strut count:
    ``C_ijkl = rho E sum_s v_s n_i n_j n_k n_l`` with ``v_s`` the strut's share of the strut
    volume and ``n_s`` its direction, summed over the mirrored cell (the three reflections
    cancel every term odd in an axis, so ``C`` is orthotropic): ``C_ii = rho E sum v n_i^4``,
    ``C_ij = C_kk (shear, k != i, j) = rho E sum v n_i^2 n_j^2``. For a pin-jointed truss it
    bounds the stiffness from above; a beam network adds its struts' bending, by which the
    FE's ``C`` may exceed it (on random octant trusses at ``rho`` 0.15, by well under a
    percent of ``max |C|``; tested). A truss whose struts either lie along an axis or are
    unstrained by a stretch along it reaches ``C_ii``: the share of its material aligned with
    the axis sets its modulus (:mod:`trussdesign.trusses.columns`).

    Parameters
    ----------
    trusses : a :class:`~trussdesign.trusses.octant.Truss` or a sequence of them
    relative_density, E : the strut volume fraction and the base material's modulus
    mirror_struts : how struts in mirror planes count (:func:`strut_weights`)

    Returns
    -------
    C : (6, 6), or (B, 6, 6) for a sequence, in units of ``E`` (Voigt 11, 22, 33, 23, 31, 12)
    """
    single = isinstance(trusses, Truss)
    batch = [trusses] if single else list(trusses)
    if not batch:
        return np.zeros((0, 6, 6))
    A = np.stack([t.adjacency for t in batch])
    P = np.stack([t.positions for t in batch])
    owner, _, _, dx, w = strut_weights(A, P, mirror_struts)
    L = np.linalg.norm(dx, axis=1)
    n2 = (dx / L[:, None]) ** 2
    vol = np.bincount(owner, weights=w * L, minlength=len(batch))
    v = w * L / vol[owner]
    C = np.zeros((len(batch), 6, 6))
    for i in range(3):
        for j in range(3):
            C[:, i, j] = np.bincount(owner, weights=v * n2[:, i] * n2[:, j], minlength=len(batch))
    for a, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        C[:, 3 + a, 3 + a] = C[:, i, j]
    C *= relative_density * E
    return C[0] if single else C


def octant_stiffness(
    A, P, rho=0.15, E=1.0, nu=0.3, shear=True, k=None, first_index=0, mirror_struts="merged"
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The batched octant kernel behind :func:`homogenize` (vectorized over trusses).

    Parameters
    ----------
    A : (B, 27, 27) bool
        Adjacency matrices.
    P : (B, 27, 3) float
        Node positions in the octant ``[0, 1]^3``.
    mirror_struts : {"merged", "doubled"}
        A strut in k mirror/cell planes is owned by the octant with weight ``2^-k``
        (``"merged"``: the coinciding mirror images are one beam) or 1 (``"doubled"``: they
        are ``2^k`` beams, each at full length in the radius).

    Returns
    -------
    C : (B, 6, 6), radius : (B,), mechanism : (B,) bool
    """
    nb = len(A)
    used = A.any(axis=2)
    if not used.any(axis=1).all():
        b = int(np.flatnonzero(~used.any(axis=1))[0])
        raise DisconnectedTrussError(f"truss {first_index + b} has no struts")
    conn = connected_batch(A, used)
    if not conn.all():
        b = int(np.flatnonzero(~conn)[0])
        raise DisconnectedTrussError(
            f"truss {first_index + b} is disconnected; exactly one connected component is required"
        )
    lo = np.abs(P) < 1e-12
    hi = np.abs(P - 1.0) < 1e-12
    on_plane = lo | hi
    spans = ((lo & used[..., None]).any(axis=1) & (hi & used[..., None]).any(axis=1)).all(axis=1)

    owner, ei, ej, dx, w = strut_weights(A, P, mirror_struts, first_index)
    L = np.linalg.norm(dx, axis=1)
    radius = strut_radius(rho, np.bincount(owner, weights=w * L, minlength=nb))
    Ke, Be, De = strut_parts(dx, radius[owner], E, nu, shear, k, weight=w)
    D = np.zeros((nb, 6, 6))
    np.add.at(D, owner, De)
    dof = np.concatenate([6 * ei[:, None] + np.arange(6), 6 * ej[:, None] + np.arange(6)], axis=1)

    C = np.zeros((nb, 6, 6))
    bad = ~spans
    for parity, strain in _CASES:
        free = (~_fixed_dofs(on_plane, parity) & used[..., None]).reshape(nb, 6 * N_NODES)
        nf = free.sum(axis=1)
        n = int(nf.max()) + 1  # last slot collects the fixed DOFs and is dropped
        cidx = np.where(free, np.cumsum(free, axis=1) - 1, n - 1)
        loc = cidx[owner[:, None], dof]  # (S, 12) compressed DOF of each element DOF
        flat = (owner[:, None, None] * n + loc[:, :, None]) * n + loc[:, None, :]
        K = np.bincount(flat.ravel(), weights=Ke.ravel(), minlength=nb * n * n)
        K = K.reshape(nb, n, n)[:, :-1, :-1]
        pad_b, pad_i = np.nonzero(np.arange(n - 1)[None, :] >= nf[:, None])
        K[pad_b, pad_i, pad_i] = 1.0  # padding rows of smaller trusses
        ns = len(strain)
        flatB = ((owner[:, None] * n + loc)[:, :, None] * ns) + np.arange(ns)
        Bv = Be[:, :, strain]
        Bc = np.bincount(flatB.ravel(), weights=Bv.ravel(), minlength=nb * n * ns)
        Bc = Bc.reshape(nb, n, ns)[:, :-1]
        X, ok = cholesky_solve(K, Bc)
        ok &= spans
        for b in np.flatnonzero(~ok):  # mechanisms: pseudo-inverse
            X[b] = scipy.linalg.pinvh(K[b], atol=0.0, rtol=1e-12) @ Bc[b]
        bad |= ~ok
        ii = np.ix_(range(nb), strain, strain)
        C[ii] = D[ii] - np.swapaxes(Bc, 1, 2) @ X
    C = 0.5 * (C + np.swapaxes(C, 1, 2))
    return C, radius, bad | is_singular(C)


register_solver(Truss, homogenize_octants)
