"""Random octant trusses.

:func:`random_truss` draws dataset-like trusses directly (random candidate struts, random
offsets, rejection until valid); it feeds the homogenization benchmark and the FE cross-checks.
The paper's perturbation/superposition generator of Supplementary Note 1 builds on it.
"""

from __future__ import annotations

import numpy as np

from .octant import FREE, MAX_STRUT_LENGTH, N_NODES, NODES, Truss

__all__ = ["CANDIDATE_EDGES", "random_offsets", "random_truss", "random_trusses"]

_i, _j = np.triu_indices(N_NODES, 1)
_d = np.linalg.norm(NODES[_i] - NODES[_j], axis=1)
#: candidate node pairs whose nominal distance is at most sqrt(3)/2
CANDIDATE_EDGES = np.column_stack([_i, _j])[_d <= MAX_STRUT_LENGTH + 1e-9]


def random_offsets(rng: np.random.Generator, scale: float = 0.5) -> np.ndarray:
    """(27, 3) offsets ``lambda ~ U(-scale, scale)`` along each free direction."""
    return np.where(FREE, rng.uniform(-scale, scale, size=(N_NODES, 3)), 0.0)


def random_truss(
    rng: np.random.Generator,
    n_struts: int,
    offset_scale: float = 0.35,
    max_tries: int = 10_000,
    check_crossings: bool = False,
) -> Truss:
    """A valid truss of ``n_struts`` candidate struts with random offsets.

    Offsets are drawn first; struts are then drawn uniformly from the node pairs no longer than
    sqrt(3)/2 at those offsets. A draw is kept when it is connected, spans the cell (so its
    mirrored lattice is not a mechanism) and has no dangling node (with ``check_crossings``,
    also no crossing struts).

    Parameters
    ----------
    rng : numpy.random.Generator
    n_struts : int
    offset_scale : float
        Offsets ``U(-offset_scale, offset_scale)`` (natural coordinates, at most 0.5).
    """
    for _ in range(max_tries):
        offsets = random_offsets(rng, offset_scale)
        P = NODES + offsets
        ok = np.linalg.norm(P[_i] - P[_j], axis=1) <= MAX_STRUT_LENGTH
        pool = np.column_stack([_i, _j])[ok]
        if len(pool) < n_struts:
            continue
        pick = rng.choice(len(pool), size=n_struts, replace=False)
        t = Truss.from_edges(pool[pick], offsets)
        deg = t.full_degrees()
        if (deg[t.used] < 2).any() or not t.spans_cell():  # cheap checks first
            continue
        if not t.problems(check_crossings=check_crossings):
            return t
    raise RuntimeError(f"no valid truss with {n_struts} struts in {max_tries} draws")


def random_trusses(seed: int, count: int, n_struts=(10, 60), **kw) -> list[Truss]:
    """``count`` random trusses with strut counts uniform in ``n_struts`` (inclusive), from one
    seeded generator."""
    rng = np.random.default_rng(seed)
    lo, hi = n_struts
    return [random_truss(rng, int(rng.integers(lo, hi + 1)), **kw) for _ in range(count)]
