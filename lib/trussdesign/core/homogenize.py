"""Periodic homogenization of 3D beam lattices.

Every strut is a linear-elastic 3D frame element (:func:`trussdesign.core.beams.frame3d_stiffness`:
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

Paths
-----
``PeriodicLattice``
    any cell, any nodes and struts: sparse assembly and a sparse LU solve per lattice (here).
Registered batched solvers
    a structure type with a faster, batched solver registers it with :func:`register_solver`;
    :func:`homogenize` hands every item of that type to it. The octant trusses of
    :mod:`trussdesign.trusses` register theirs (:mod:`trussdesign.trusses.fem`: the mirror
    symmetries reduce the cell to the octant), so this module needs neither the octant
    representation nor anything above numpy and scipy.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

from .beams import beam_shear, frame3d_stiffness
from .lattice import PeriodicLattice
from .linalg import fe_threads

__all__ = [
    "DEFAULT_OPTIONS",
    "MIRROR_STRUTS",
    "homogenize",
    "Homogenized",
    "MechanismError",
    "MechanismWarning",
    "register_solver",
    "strain_map",
    "strut_parts",
    "is_singular",
]

#: The package's one set of FE options, the labels of both papers' 3D data: relative density
#: 0.15, base material E_s = 1 (stiffness in units of E_s), nu_s = 0.3, Timoshenko beams. The
#: defaults of :func:`homogenize`, of the JSON structure format and of the dataset labels.
DEFAULT_OPTIONS = {"relative_density": 0.15, "E": 1.0, "nu": 0.3, "beam": "timoshenko"}
#: how a structure defined on a symmetry-reduced cell (the octant trusses) counts the struts
#: that lie in a mirror or cell plane, where mirror images coincide (:func:`homogenize`)
MIRROR_STRUTS = ("merged", "doubled")
_MECH_TOL = 1e-9
#: structure type -> batched solver (see :func:`register_solver`)
_SOLVERS: dict[type, Callable] = {}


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


def strain_map(dx) -> np.ndarray:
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


def strut_parts(dx, r, E, nu, shear, k, weight=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per strut: element stiffness ``K_e`` (m, 12, 12), strain coupling ``B_e`` (m, 12, 6) and
    strain-strain block ``D_e`` (m, 6, 6) of the cell energy (see the module docstring).

    ``dx`` (m, 3) strut vectors, ``r`` radius (scalar or (m,)), ``weight`` (m,) optional
    share of each strut that belongs to the cell.
    """
    Ke = frame3d_stiffness(dx, r, E=E, nu=nu, shear=shear, k=k)
    if weight is not None:
        Ke = Ke * weight[:, None, None]
    G = strain_map(dx)
    Be = Ke[:, :, 6:9] @ G
    De = np.swapaxes(G, 1, 2) @ Be[:, 6:9, :]
    return Ke, Be, De


def register_solver(kind: type, solver: Callable) -> None:
    """Let :func:`homogenize` hand every item of type ``kind`` to ``solver``.

    ``solver(items, relative_density, E, nu, shear, k, chunk_size, progress)`` gets the list of
    such items and returns ``(C (B, 6, 6), radius (B,), mechanism (B,) bool)``; it raises a
    ``ValueError`` subclass naming the item for bad input.
    """
    _SOLVERS[kind] = solver


def homogenize(
    lattices,
    relative_density: float = DEFAULT_OPTIONS["relative_density"],
    E: float = DEFAULT_OPTIONS["E"],
    nu: float = DEFAULT_OPTIONS["nu"],
    beam: str = DEFAULT_OPTIONS["beam"],
    shear_coefficient: float | None = None,
    on_mechanism: str = "warn",
    chunk_size: int = 64,
    progress: bool = False,
    mirror_struts: str = "merged",
) -> Homogenized:
    """Effective stiffness of one lattice or a batch.

    Parameters
    ----------
    lattices : PeriodicLattice, a registered type (``trussdesign.trusses.Truss``), or a
        sequence of them
        Registered types take their batched solver; general lattices the sparse path.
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
        Items a batched solver assembles and solves together (default 64: measured on 2,000
        random octant trusses, 3,232 trusses/s against 2,490 at 256, the earlier default, and
        2,756 at 128; the arrays of a smaller chunk stay in cache; results agree to 1e-16).
    progress : bool
        Show a tqdm bar over chunks.
    mirror_struts : {"merged", "doubled"}
        For structures defined by mirror symmetry (the octant trusses), how a strut that lies
        in a mirror or cell plane is counted where its mirror images coincide: ``"merged"``
        (the default) once, as one beam; ``"doubled"`` once per image, as if the mirrored
        cell were written out strut by strut without merging (a strut in k planes is then
        2^k coincident beams, at full length in the radius). A :class:`PeriodicLattice` lists
        its own struts: it takes ``"merged"`` only.

    Returns
    -------
    Homogenized
        Arrays with a leading batch axis when ``lattices`` is a sequence.

    Raises
    ------
    LatticeError, TrussError
        A disconnected lattice/truss (or malformed input); a ``ValueError`` subclass.
    MechanismError
        With ``on_mechanism="raise"``, when any lattice is a mechanism.
    """
    if not 0.0 < relative_density < 1.0:
        raise ValueError(f"relative_density must be in (0, 1), got {relative_density}")
    if mirror_struts not in MIRROR_STRUTS:
        raise ValueError(f"mirror_struts must be one of {MIRROR_STRUTS}, not {mirror_struts!r}")
    if on_mechanism not in ("warn", "raise", "ignore"):
        raise ValueError(f"on_mechanism must be 'warn', 'raise' or 'ignore', not {on_mechanism!r}")
    shear = beam_shear(beam)
    known = (PeriodicLattice, *_SOLVERS)
    single = isinstance(lattices, known)
    items = [lattices] if single else list(lattices)
    if not items:
        raise ValueError("no lattices given")
    C = np.empty((len(items), 6, 6))
    radius = np.empty(len(items))
    mech = np.zeros(len(items), bool)
    for k, x in enumerate(items):
        if not isinstance(x, known):
            names = " or ".join(t.__name__ for t in known)
            raise TypeError(f"item {k}: expected {names}, got {type(x).__name__}")
    with fe_threads():
        _solve_all(items, C, radius, mech, relative_density, E, nu, shear, shear_coefficient,
                   chunk_size, progress, mirror_struts)  # fmt: skip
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
    Ke, Be, De = strut_parts(dx, r, E, nu, shear, k)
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
    mechanism = mechanism or is_singular(C[None])[0]
    return C, r, mechanism


def is_singular(C) -> np.ndarray:
    """(B,) True where a stiffness (B, 6, 6) has an eigenvalue below 1e-9 of its largest
    (a mechanism: zero stiffness under some macroscopic strain)."""
    ev = np.linalg.eigvalsh(C)
    return ev[:, 0] <= _MECH_TOL * np.maximum(ev[:, -1], np.finfo(float).tiny)


def _solve_all(items, C, radius, mech, rho, E, nu, shear, k, chunk_size, progress,
               mirror_struts="merged") -> None:  # fmt: skip
    """Fill ``C``, ``radius``, ``mech`` in place: registered solvers, then the sparse path."""
    general = np.ones(len(items), bool)
    for kind, solver in _SOLVERS.items():
        idx = np.flatnonzero([isinstance(x, kind) for x in items])
        if len(idx):
            c, r, m = solver([items[k] for k in idx], rho, E, nu, shear, k, chunk_size, progress,
                             mirror_struts=mirror_struts)  # fmt: skip
            C[idx], radius[idx], mech[idx] = c, r, m
            general[idx] = False
    if mirror_struts != "merged" and general.any():
        j = int(np.flatnonzero(general)[0])
        raise ValueError(f"item {j}: mirror_struts={mirror_struts!r} is for structures defined "
                         "by mirror symmetry (octant trusses); a PeriodicLattice lists its own "
                         "struts")  # fmt: skip
    for j in np.flatnonzero(general):
        C[j], radius[j], mech[j] = _homogenize_general(items[j], rho, E, nu, shear, k)
