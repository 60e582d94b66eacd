"""The six axis permutations of the octant: exact symmetries of the truss design space.

The mirrored octant cell is built on the 27-node grid ``{0, 0.5, 1}^3``, which every
permutation ``sigma`` of the axes maps onto itself. The permuted truss has the node positions
``x'_i = x_{sigma(i)}``: node ``k`` becomes node ``pi(k)`` (:func:`node_permutation`), its
offsets ``offsets'[pi(k), i] = offsets[k, sigma(i)]``, and its stiffness is the rotated
tensor ``C'_{ijkl} = C_{sigma(i) sigma(j) sigma(k) sigma(l)}`` (:func:`permute_stiffness`);
the FE labels obey this exactly (tested against the FE). For learning, every truss of the
dataset thereby stands for up to six at no FE cost; :func:`gather_tables` gives the index
tables that apply the maps to the VAE's flat inputs (the 378 upper-triangle entries, the 27
node features and the nine orthotropic stiffness components).

Conventions: Voigt order 11, 22, 33, 23, 31, 12 (:mod:`trussdesign.core.elasticity`);
``PERMUTATIONS[0]`` is the identity.
"""

from __future__ import annotations

import itertools

import numpy as np

from ..core.elasticity import ORTHOTROPIC_COMPONENTS
from .octant import FEATURE_INDEX, NODE_INDEX, NODES, TRIU

__all__ = [
    "PERMUTATIONS",
    "node_permutation",
    "permute_trusses",
    "permute_stiffness",
    "gather_tables",
]

#: the six permutations of the axes (0, 1, 2), the identity first
PERMUTATIONS: tuple[tuple[int, int, int], ...] = tuple(itertools.permutations(range(3)))

# Voigt index of each unordered axis pair (normal i -> i; shear {1,2} -> 3, {0,2} -> 4, {0,1} -> 5)
_VOIGT = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (1, 2): 3, (0, 2): 4, (0, 1): 5}
_PAIR = {v: k for k, v in _VOIGT.items()}
_NINE = list(ORTHOTROPIC_COMPONENTS.values())


def _check(sigma) -> tuple[int, int, int]:
    sigma = tuple(int(s) for s in sigma)
    if sorted(sigma) != [0, 1, 2]:
        raise ValueError(f"not a permutation of the axes (0, 1, 2): {sigma}")
    return sigma


def node_permutation(sigma) -> np.ndarray:
    """(27,) int: the index ``pi(k)`` of node ``k`` after the axes are permuted by ``sigma``
    (the node at ``NODES[k][list(sigma)]``)."""
    sigma = _check(sigma)
    return np.array([NODE_INDEX[tuple(p[list(sigma)].tolist())] for p in NODES])


def permute_trusses(adjacency, offsets, sigma) -> tuple[np.ndarray, np.ndarray]:
    """The trusses with their axes permuted.

    Parameters
    ----------
    adjacency : (..., 27, 27) array
    offsets : (..., 27, 3) array (natural coordinates)
    sigma : permutation of (0, 1, 2)

    Returns
    -------
    (adjacency', offsets') of the same shapes
    """
    sigma = _check(sigma)
    pi = node_permutation(sigma)
    inv = np.argsort(pi)  # new node m is old node inv[m]
    A = np.asarray(adjacency)[..., inv[:, None], inv[None, :]]
    off = np.asarray(offsets)[..., inv, :][..., list(sigma)]
    return A, off


def _voigt_image(v: int, sigma) -> int:
    a, b = _PAIR[v]
    return _VOIGT[tuple(sorted((sigma[a], sigma[b])))]


def _stiffness_source(sigma) -> np.ndarray:
    """(9,) int: new component m takes old component ``src[m]``."""
    src = []
    for a, b in _NINE:
        ia, ib = sorted((_voigt_image(a, sigma), _voigt_image(b, sigma)))
        src.append(_NINE.index((ia, ib)))
    return np.array(src)


def permute_stiffness(S9, sigma) -> np.ndarray:
    """(..., 9) orthotropic components (order of
    :data:`~trussdesign.core.elasticity.ORTHOTROPIC_COMPONENTS`) of the lattice with its axes
    permuted by ``sigma``."""
    return np.asarray(S9)[..., _stiffness_source(_check(sigma))]


def gather_tables() -> dict[str, np.ndarray]:
    """Index tables that apply each of :data:`PERMUTATIONS` to the VAE's flat inputs by a
    gather, ``new = old[..., table[g]]``: ``"a"`` (6, 378) for the upper triangle of the
    adjacency (``TRIU``, diagonal included), ``"x"`` (6, 27) for the node features
    (``FEATURE_INDEX``) and ``"s"`` (6, 9) for the stiffness components."""
    triu = {(int(i), int(j)): e for e, (i, j) in enumerate(zip(*TRIU, strict=True))}
    feature = {(int(k), int(c)): f for f, (k, c) in enumerate(FEATURE_INDEX)}
    out = {"a": [], "x": [], "s": []}
    for sigma in PERMUTATIONS:
        pi = node_permutation(sigma)
        inv_sigma = np.argsort(sigma)
        a = np.empty(len(triu), np.int64)
        for (i, j), e in triu.items():
            a[triu[tuple(sorted((int(pi[i]), int(pi[j]))))]] = e
        x = np.empty(len(feature), np.int64)
        for (k, c), f in feature.items():
            x[feature[(int(pi[k]), int(inv_sigma[c]))]] = f
        out["a"].append(a)
        out["x"].append(x)
        out["s"].append(_stiffness_source(sigma))
    return {k: np.stack(v) for k, v in out.items()}
