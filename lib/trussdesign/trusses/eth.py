"""The authors' public dataset format (ETH Research Collection, doi 10.3929/ethz-b-000618078).

For ``N`` structures, stacked per structure:

* ``adjacency-matrix.npz``: scipy sparse, ``27N x 27``;
* ``node-position.npz`` and ``node-offset.npz``: ``27N x 3`` (scipy sparse or a plain npz);
* ``stiffness-vec.csv``: ``N`` rows of C1111, C1122, C1133, C2222, C2233, C3333, C2323, C3131,
  C1212.

The authors' code uses two node orderings that differ by an x<->y swap, so the reader never
assumes one: it maps every row of ``node-position`` to our candidate node by its position
(coordinates at 0 or 1 are fixed, others free) and permutes the adjacency accordingly. The
writer uses our (the authors' ``nodes_init.csv``) order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.sparse

from ..io.cache import atomic_path
from .octant import FREE, N_NODES, NODE_INDEX, NODES

__all__ = ["read_eth", "write_eth", "ETHFormatError"]

FILES = ("adjacency-matrix.npz", "node-position.npz", "node-offset.npz", "stiffness-vec.csv")


class ETHFormatError(ValueError):
    pass


def _load_matrix(path: Path) -> np.ndarray:
    try:
        return np.asarray(scipy.sparse.load_npz(path).toarray())
    except (ValueError, KeyError, OSError):
        with np.load(path) as z:
            keys = list(z.keys())
            if len(keys) != 1:
                raise ETHFormatError(f"{path.name}: expected one array, found {keys}") from None
            return np.asarray(z[keys[0]])


def read_eth(folder) -> dict:
    """Read the four files into our layout.

    Returns
    -------
    dict with ``adjacency`` (N, 27, 27) bool, ``offsets`` (N, 27, 3), ``positions``
    (N, 27, 3) in our node order, ``stiffness`` (N, 9).
    """
    folder = Path(folder)
    missing = [
        f
        for f in ("adjacency-matrix.npz", "node-position.npz", "stiffness-vec.csv")
        if not (folder / f).is_file()
    ]
    if missing:
        raise ETHFormatError(f"{folder}: missing {missing}")
    A = _load_matrix(folder / "adjacency-matrix.npz")
    X = _load_matrix(folder / "node-position.npz").astype(float)
    S = np.loadtxt(folder / "stiffness-vec.csv", delimiter=",", ndmin=2)
    if A.shape[1] != N_NODES or A.shape[0] % N_NODES:
        raise ETHFormatError(f"adjacency must be 27N x 27, got {A.shape}")
    n = A.shape[0] // N_NODES
    if X.shape != (27 * n, 3) or S.shape != (n, 9):
        raise ETHFormatError(
            f"{n} adjacency blocks but node-position {X.shape} and stiffness {S.shape}"
        )
    A = A.reshape(n, N_NODES, N_NODES) != 0
    X = X.reshape(n, N_NODES, 3)
    tol = 1e-6
    nominal = np.where(np.abs(X) < tol, 0.0, np.where(np.abs(X - 1) < tol, 1.0, 0.5))
    adjacency = np.zeros_like(A)
    positions = np.empty_like(X)
    for s in range(n):
        try:
            perm = np.array([NODE_INDEX[tuple(v)] for v in nominal[s].tolist()])
        except KeyError:
            raise ETHFormatError(f"structure {s}: a node lies outside [0,1]^3") from None
        if len(set(perm.tolist())) != N_NODES:
            raise ETHFormatError(f"structure {s}: node positions do not map onto the 27 candidates")
        adjacency[s][np.ix_(perm, perm)] = A[s]
        positions[s][perm] = X[s]
    offsets = np.where(FREE[None], positions - 0.5, 0.0)
    return {"adjacency": adjacency, "offsets": offsets, "positions": positions, "stiffness": S}


def write_eth(folder, adjacency, positions, stiffness) -> None:
    """Write the four files (our node order; node offsets = position - nominal)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    A = np.asarray(adjacency).reshape(-1, N_NODES).astype(np.float64)
    X = np.asarray(positions, float).reshape(-1, 3)
    off = X - np.tile(NODES, (len(X) // N_NODES, 1))
    S = np.asarray(stiffness, float).reshape(-1, 9)
    for name, M in (
        ("adjacency-matrix.npz", A),
        ("node-position.npz", X),
        ("node-offset.npz", off),
    ):
        with atomic_path(folder / name) as tmp:
            with open(tmp, "wb") as fh:
                scipy.sparse.save_npz(fh, scipy.sparse.csr_matrix(M))
    with atomic_path(folder / "stiffness-vec.csv") as tmp:
        np.savetxt(tmp, S, delimiter=",")
