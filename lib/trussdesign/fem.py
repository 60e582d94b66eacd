"""Periodic homogenization of 3D beam lattices.

Every strut is a linear-elastic 3D frame element (:func:`trussdesign.beams.frame3d_stiffness`:
12 DOF, circular section, Timoshenko with Cowper's shear coefficient or Euler-Bernoulli). One
radius per lattice is chosen so that ``sum(pi r^2 L) / V_cell = relative_density`` (node overlaps
ignored, as in Zheng et al. 2023; a strut shared by neighbouring cells counts once).

Formulation
-----------
Node displacements are ``u = eps X + w`` with a periodic fluctuation ``w`` and periodic
rotations ``theta`` (a macroscopic strain carries no rotation). Because a beam's energy is
invariant under rigid translations, strain enters a strut only through its end vector:
``d = (w_a, theta_a, w_b + eps dX, theta_b)``. With ``q`` the fluctuation DOFs the cell energy is
``1/2 [q; e]^T [[K, B], [B^T, D]] [q; e]`` and the effective stiffness (Voigt order 11, 22, 33,
23, 31, 12; engineering shear strains) is the Schur complement

    C = (D - B^T K^+ B) / V_cell.

Rigid translations (the null space of ``K`` of a connected lattice) are removed by pinning one
node's translations. A connected frame lattice whose cycles span 3D has no other zero-energy
mode, so ``C`` is positive definite; a lattice whose network does not span all three directions
(layers, rods, clusters) is a *mechanism*: it is flagged and its ``C`` (with zero eigenvalues) is
computed with a pseudo-inverse.

Two paths, equal to 1e-10 (tested)
----------------------------------
``PeriodicLattice``
    any cell, any nodes and struts: sparse assembly and a sparse LU solve per lattice.
``Truss`` (octant)
    the mirrored lattice has the three reflection symmetries, so each load case has a definite
    parity under each reflection and its fluctuation field does too. Normal strains are even
    under all three, ``gamma_23`` odd under the y- and z-reflections, etc. The problem therefore
    reduces to the octant with symmetric/antisymmetric conditions on the six mirror planes
    (``x = 0`` and ``x = 1`` are both mirror planes of the periodic lattice): one solve for the
    normal block and one for each shear modulus, with struts in a mirror plane weighted by 1/2
    per plane. ``C`` is orthotropic by construction. Many trusses are assembled at once and
    solved with batched dense Cholesky factorizations.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from .beams import frame3d_stiffness
from .lattice import LatticeError, PeriodicLattice
from .truss.octant import N_NODES, DisconnectedTrussError, Truss

__all__ = [
    "homogenize",
    "Homogenized",
    "MechanismError",
    "MechanismWarning",
    "strain_map",
    "octant_stiffness",
    "BEAM_THEORIES",
]

BEAM_THEORIES = ("timoshenko", "euler-bernoulli")
_MECH_TOL = 1e-9


class MechanismError(ValueError):
    """The lattice has a zero-energy mode under some macroscopic strain."""


class MechanismWarning(UserWarning):
    pass


@dataclass
class Homogenized:
    """Result of :func:`homogenize`.

    Attributes
    ----------
    C : (6, 6) or (B, 6, 6) array
        Effective stiffness, Voigt order 11, 22, 33, 23, 31, 12 (engineering shear), in units of
        the base modulus ``E`` given.
    radius : float or (B,) array
        Strut radius in the lattice's length unit (octant trusses: units of the octant side).
    mechanism : bool or (B,) bool array
        True where ``C`` has a zero eigenvalue (lattice not connected in all 3 directions).
    """

    C: np.ndarray
    radius: np.ndarray
    mechanism: np.ndarray

    def __len__(self):
        return 1 if np.ndim(self.radius) == 0 else len(self.radius)


def strain_map(dx):
    """``G`` with ``G @ e = eps @ dx`` for Voigt strains ``e`` (engineering shear).

    ``dx`` (m, 3) -> (m, 3, 6).
    """
    dx = np.atleast_2d(dx)
    G = np.zeros((len(dx), 3, 6))
    x, y, z = dx[:, 0], dx[:, 1], dx[:, 2]
    G[:, 0, 0], G[:, 1, 1], G[:, 2, 2] = x, y, z
    G[:, 1, 3], G[:, 2, 3] = z / 2, y / 2
    G[:, 0, 4], G[:, 2, 4] = z / 2, x / 2
    G[:, 0, 5], G[:, 1, 5] = y / 2, x / 2
    return G


def _strut_parts(dx, r, E, nu, shear, k, weight=None):
    """Element matrices K_e (m,12,12), coupling B_e (m,12,6) and D_e (m,6,6)."""
    Ke = frame3d_stiffness(dx, r, E=E, nu=nu, shear=shear, k=k)
    if weight is not None:
        Ke = Ke * weight[:, None, None]
    G = strain_map(dx)
    Be = np.einsum("mij,mjk->mik", Ke[:, :, 6:9], G)
    De = np.einsum("mji,mjk->mik", G, Be[:, 6:9, :])
    return Ke, Be, De


def _beam_flag(beam: str) -> bool:
    if beam not in BEAM_THEORIES:
        raise ValueError(f"beam must be one of {BEAM_THEORIES}, got {beam!r}")
    return beam == "timoshenko"


def homogenize(
    lattices,
    relative_density: float = 0.15,
    E: float = 1.0,
    nu: float = 0.3,
    beam: str = "timoshenko",
    shear_coefficient: float | None = None,
    on_mechanism: str = "warn",
    chunk_size: int = 256,
    progress: bool = False,
) -> Homogenized:
    """Effective stiffness of one lattice or a batch.

    Parameters
    ----------
    lattices : Truss, PeriodicLattice, or a sequence of them
        Octant trusses take the fast symmetric path; general lattices the sparse path.
    relative_density : float
        Strut volume fraction (0 < rho < 1); the radius is set per lattice to reach it.
    E, nu : float
        Base material (``E_s``, ``nu_s``); C is returned in units of ``E``.
    beam : {"timoshenko", "euler-bernoulli"}
    shear_coefficient : float, optional
        Timoshenko shear coefficient; default Cowper's ``6(1+nu)/(7+6nu)`` for circles.
    on_mechanism : {"warn", "raise", "ignore"}
        What to do besides setting the ``mechanism`` flag.
    chunk_size : int
        Octant trusses assembled and solved together.
    progress : bool
        Show a tqdm bar over chunks.

    Returns
    -------
    Homogenized
        Arrays with a leading batch axis when ``lattices`` is a sequence.

    Raises
    ------
    LatticeError, TrussError
        A disconnected lattice/truss (or malformed input).
    MechanismError
        With ``on_mechanism="raise"``, when any lattice is a mechanism.
    """
    if not 0.0 < relative_density < 1.0:
        raise ValueError(f"relative_density must be in (0, 1), got {relative_density}")
    if on_mechanism not in ("warn", "raise", "ignore"):
        raise ValueError(f"on_mechanism must be 'warn', 'raise' or 'ignore', not {on_mechanism!r}")
    shear = _beam_flag(beam)
    single = isinstance(lattices, Truss | PeriodicLattice)
    items = [lattices] if single else list(lattices)
    if not items:
        raise ValueError("no lattices given")
    C = np.empty((len(items), 6, 6))
    radius = np.empty(len(items))
    mech = np.zeros(len(items), bool)
    kinds = np.array([isinstance(x, Truss) for x in items])
    for k, x in enumerate(items):
        if not isinstance(x, Truss | PeriodicLattice):
            raise TypeError(f"item {k}: expected Truss or PeriodicLattice, got {type(x).__name__}")
    octant = np.flatnonzero(kinds)
    if len(octant):
        c, r, m = _homogenize_octants(
            [items[k] for k in octant],
            relative_density,
            E,
            nu,
            shear,
            shear_coefficient,
            chunk_size,
            progress,
        )
        C[octant], radius[octant], mech[octant] = c, r, m
    for k in np.flatnonzero(~kinds):
        C[k], radius[k], mech[k] = _homogenize_general(
            items[k], relative_density, E, nu, shear, shear_coefficient
        )
    if mech.any():
        which = np.flatnonzero(mech).tolist()
        msg = (
            f"lattice(s) {which[:10]}{'...' if len(which) > 10 else ''} are mechanisms: "
            "zero stiffness under some macroscopic strain (network not connected in all three "
            "directions)"
        )
        if on_mechanism == "raise":
            raise MechanismError(msg)
        if on_mechanism == "warn":
            warnings.warn(msg, MechanismWarning, stacklevel=2)
    if single:
        return Homogenized(C[0], float(radius[0]), bool(mech[0]))
    return Homogenized(C, radius, mech)


# ---------------------------------------------------------------------- general lattices
def _homogenize_general(lat: PeriodicLattice, rho, E, nu, shear, k):
    lat = lat.canonical()
    lat.check_connected()
    r = lat.radius_for_density(rho)
    dx = lat.strut_vectors
    Ke, Be, De = _strut_parts(dx, r, E, nu, shear, k)
    n = len(lat.nodes)
    a, b = lat.edges.T
    dof = np.concatenate([6 * a[:, None] + np.arange(6), 6 * b[:, None] + np.arange(6)], axis=1)
    rows = np.repeat(dof, 12, axis=1).ravel()
    cols = np.tile(dof, (1, 12)).ravel()
    K = scipy.sparse.coo_matrix((Ke.ravel(), (rows, cols)), shape=(6 * n, 6 * n)).tocsc()
    B = np.zeros((6 * n, 6))
    np.add.at(B, dof, Be)
    D = De.sum(axis=0)
    used = np.zeros(n, bool)
    used[lat.edges.ravel()] = True
    keep = np.repeat(used, 6)
    rank = lat.periodic_rank()
    if rank == 3:
        keep[6 * int(lat.edges[0, 0]) + np.arange(3)] = False  # pin one node's translations
        Kf = K[keep][:, keep]
        X = scipy.sparse.linalg.splu(Kf).solve(B[keep])
        mechanism = False
    else:
        if keep.sum() > 6000:
            raise MechanismError(
                f"lattice is a mechanism (periodic rank {rank}) and too large ({keep.sum()} DOF) "
                "for the dense pseudo-inverse"
            )
        X = scipy.linalg.pinvh(K[keep][:, keep].toarray(), atol=0.0, rtol=1e-12) @ B[keep]
        mechanism = True
    C = (D - B[keep].T @ X) / lat.volume
    C = 0.5 * (C + C.T)
    mechanism = mechanism or _is_singular(C[None])[0]
    return C, r, mechanism


def _is_singular(C):
    ev = np.linalg.eigvalsh(C)
    return ev[:, 0] <= _MECH_TOL * np.maximum(ev[:, -1], np.finfo(float).tiny)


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


def _homogenize_octants(trusses: Sequence[Truss], rho, E, nu, shear, k, chunk_size, progress):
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
        c, r, m = octant_stiffness(A, P, rho, E, nu, shear, k, first_index=int(idx[0]))
        C[idx], radius[idx], mech[idx] = c, r, m
    return C, radius, mech


def _closure_connected(A, used):
    """(B,) True where the used nodes of each graph form one connected component."""
    R = (A | np.eye(A.shape[1], dtype=bool)).astype(np.float32)
    for _ in range(5):  # paths of length up to 32 >= 27
        R = np.minimum(R @ R, 1.0)
    first = np.argmax(used, axis=1)
    reach = R[np.arange(len(A)), first] > 0
    return (reach | ~used).all(axis=1)


def octant_stiffness(A, P, rho=0.15, E=1.0, nu=0.3, shear=True, k=None, first_index=0):
    """The batched octant kernel behind :func:`homogenize` (vectorized over trusses).

    Parameters
    ----------
    A : (B, 27, 27) bool
        Adjacency matrices.
    P : (B, 27, 3) float
        Node positions in the octant ``[0, 1]^3``.

    Returns
    -------
    C : (B, 6, 6), radius : (B,), mechanism : (B,) bool
    """
    import torch

    nb = len(A)
    used = A.any(axis=2)
    if not used.any(axis=1).all():
        b = int(np.flatnonzero(~used.any(axis=1))[0])
        raise DisconnectedTrussError(f"truss {first_index + b} has no struts")
    conn = _closure_connected(A, used)
    if not conn.all():
        b = int(np.flatnonzero(~conn)[0])
        raise DisconnectedTrussError(
            f"truss {first_index + b} is disconnected; exactly one connected component is required"
        )
    lo = np.abs(P) < 1e-12
    hi = np.abs(P - 1.0) < 1e-12
    on_plane = lo | hi
    spans = ((lo & used[..., None]).any(axis=1) & (hi & used[..., None]).any(axis=1)).all(axis=1)

    owner, ei, ej = np.nonzero(np.triu(A, 1))
    dx = P[owner, ej] - P[owner, ei]
    L = np.linalg.norm(dx, axis=1)
    if np.any(L < 1e-9):
        b = int(owner[np.argmin(L)])
        raise LatticeError(f"truss {first_index + b} has a zero-length strut (coincident nodes)")
    same = np.abs(dx) < 1e-12
    in_plane = same & on_plane[owner, ei]
    w = 0.5 ** in_plane.sum(axis=1)  # share of the strut owned by the octant
    radius = np.sqrt(rho / (np.pi * np.bincount(owner, weights=w * L, minlength=nb)))
    Ke, Be, De = _strut_parts(dx, radius[owner], E, nu, shear, k, weight=w)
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
        pad = np.arange(n - 1)[None, :] >= nf[:, None]  # padding rows of smaller trusses
        K[pad[:, :, None] & np.eye(n - 1, dtype=bool)] = 1.0
        ns = len(strain)
        flatB = ((owner[:, None] * n + loc)[:, :, None] * ns) + np.arange(ns)
        Bv = Be[:, :, strain]
        Bc = np.bincount(flatB.ravel(), weights=Bv.ravel(), minlength=nb * n * ns)
        Bc = Bc.reshape(nb, n, ns)[:, :-1]
        Kt, Bt = torch.from_numpy(K), torch.from_numpy(Bc)
        Lc, info = torch.linalg.cholesky_ex(Kt)
        ok = (info == 0).numpy() & spans
        X = np.zeros_like(Bc)
        if ok.any():
            X[ok] = torch.cholesky_solve(Bt[ok], Lc[ok]).numpy()
        for b in np.flatnonzero(~ok):  # mechanisms: pseudo-inverse
            X[b] = scipy.linalg.pinvh(K[b], atol=0.0, rtol=1e-12) @ Bc[b]
        bad |= ~ok
        ii = np.ix_(range(nb), strain, strain)
        C[ii] = D[ii] - np.einsum("bij,bik->bjk", Bc, X)
    C = 0.5 * (C + np.swapaxes(C, 1, 2))
    return C, radius, bad | _is_singular(C)
