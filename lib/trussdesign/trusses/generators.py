"""Which generator builds the truss design space: the paper's text or the authors' scripts.

``"paper"`` (:mod:`.design_space`, the default at every scale)
    The scheme of the paper's main text and Supplementary Note 1: six starting lattices,
    10-step perturbation chains of insert/remove node/strut moves with offsets re-drawn over
    the full natural range, superposition with mean offsets, crossings split where a free node
    can sit there, and the paper's filters (connected, struts <= sqrt(3)/2, no dangling node,
    no crossings; we add "spans the cell").
``"authors"`` (:mod:`.authors`)
    The authors' public data-generation scripts: four starting lattices, one re-wiring step,
    topologies only in the library, 20 independent geometries per superposed pair (probability
    1/2 per node; edge nodes anywhere on their edge, face and body nodes within the central
    half), and only the connectivity and six-face filters.
``"authors-scripts"``
    The same with the scripts' neighbour pick, which may return the node itself (the node then
    gets no strut): fewer distinct topologies in the library. The scripts' 16 forked workers
    also share one random state (so their library repeats draws); that is a flaw of the
    scripts, not copied: each draw here is independent.

Why ``"paper"`` is the default: the project reproduces the paper's own definitions where its
Methods give one (here the constraints of Supplementary Note 1, which the scripts do not
enforce: most of their trusses have struts longer than sqrt(3)/2, a third have crossing
struts). Notebook 02 measures both against the paper's stated numbers; the README gives which
one comes closer.

Each generator is two functions over plain arrays, so that a shard task can run anywhere:
:func:`build_library` (``(L, 27, 27)`` adjacency, ``(L, 27, 3)`` offsets) and
:func:`generate` (a shard's trusses and their parents' library indices).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from . import authors, design_space
from .octant import Truss

__all__ = [
    "GENERATORS",
    "DEFAULT_GENERATOR",
    "STARTING",
    "generator_version",
    "library_size",
    "build_library",
    "generate",
]

GENERATORS = ("paper", "authors", "authors-scripts")
DEFAULT_GENERATOR = "paper"
#: the starting set of each generator (either may be overridden by ``starting=``)
STARTING = {"paper": design_space.PAPER_STARTING, "authors": authors.AUTHORS_STARTING,
            "authors-scripts": authors.AUTHORS_STARTING}  # fmt: skip
_VERSION = {"paper": design_space.GENERATOR_VERSION, "authors": "authors-public-1",
            "authors-scripts": "authors-scripts-1"}  # fmt: skip


def _check(generator: str) -> str:
    if generator not in GENERATORS:
        raise ValueError(f"unknown generator {generator!r}; choose from {GENERATORS}")
    return generator


def generator_version(generator: str) -> str:
    """The version string of a generator's code (part of every dataset's cache key)."""
    return _VERSION[_check(generator)]


def library_size(generator: str, size: int) -> int:
    """The default library parameter for a dataset of ``size`` trusses: perturbation chains
    for ``"paper"`` (``max(20, size // 50)``), re-wiring draws for the authors' generators
    (``min(20000, max(400, size // 5))``; the authors' scripts draw 20,000)."""
    if _check(generator) == "paper":
        return max(20, size // 50)
    return min(20_000, max(400, size // 5))


def build_library(
    generator: str,
    rng: np.random.Generator,
    n: int,
    stats=None,
    progress: bool = False,
    starting=None,
) -> tuple[np.ndarray, np.ndarray]:
    """The preliminary library as arrays: ``(L, 27, 27)`` bool adjacency, ``(L, 27, 3)``
    offsets. ``n``: chains (``"paper"``) or draws (``"authors"``), see :func:`library_size`."""
    stats = stats if stats is not None else Counter()
    starting = tuple(starting or STARTING[_check(generator)])
    if generator in ("authors", "authors-scripts"):
        return authors.build_library(rng, n, stats, progress, starting,
                                     self_pick=generator == "authors-scripts")  # fmt: skip
    lib = design_space.build_library(rng, n, stats=stats, progress=progress, starting=starting)
    return np.stack([t.adjacency for t in lib]), np.stack([t.offsets for t in lib])


class _Library:
    """The library as a sequence of :class:`Truss`, built on first use of each entry: a shard
    draws a few thousand parents, so its cost does not grow with the library (building all
    ~190,000 trusses of the paper-size library took 6 s per shard)."""

    def __init__(self, adjacency, offsets):
        self.adjacency, self.offsets, self._built = adjacency, offsets, {}

    def __len__(self) -> int:
        return len(self.adjacency)

    def __getitem__(self, i: int) -> Truss:
        t = self._built.get(i)
        if t is None:
            t = self._built[i] = Truss(self.adjacency[i], self.offsets[i])
        return t


def generate(generator: str, rng: np.random.Generator, lib_adjacency, lib_offsets, count: int,
             stats=None) -> tuple[list[Truss], np.ndarray]:  # fmt: skip
    """``count`` distinct valid trusses of one shard and their ``(n, 2)`` parent indices."""
    if _check(generator) in ("authors", "authors-scripts"):
        return authors.generate(rng, np.asarray(lib_adjacency, bool), count, stats)
    return design_space.generate(rng, _Library(lib_adjacency, lib_offsets), count, stats)
