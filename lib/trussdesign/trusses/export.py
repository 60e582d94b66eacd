"""Export octant trusses for 3D printing and for other tools.

* :func:`truss_stl` - one watertight solid (the union of cylinders and spherical joints,
  :func:`~trussdesign.io.mesh.solid_tubes`) of a truss's mirrored unit cell, optionally
  tessellated ``n x n x n``, strut radius from the relative density
  (:meth:`~trussdesign.trusses.Truss.radius_for_density`), scaled so the unit cell has side
  ``cell_size`` (mm);
* :func:`truss_json` - the structure format of ``trussdesign homogenize``
  (:mod:`trussdesign.trusses.structures`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..core.homogenize import DEFAULT_OPTIONS
from ..io.cache import atomic_path
from ..io.mesh import solid_tubes, write_stl

__all__ = ["truss_stl", "truss_json"]


def truss_stl(
    truss,
    path,
    n: int = 1,
    relative_density: float = DEFAULT_OPTIONS["relative_density"],
    cell_size: float = 20.0,
    n_sides: int = 16,
) -> Path:
    """Write an STL of ``truss``; returns the path. Units: mm (unit cell side ``cell_size``)."""
    if n < 1:
        raise ValueError(f"tessellation n must be >= 1, got {n}")
    radius = truss.radius_for_density(relative_density)
    nodes, edges = truss.mirrored()  # in [-1, 1]^3, side 2
    shifts = np.array([[i, j, k] for i in range(n) for j in range(n) for k in range(n)]) * 2.0
    all_nodes = np.concatenate([nodes + s for s in shifts])
    all_edges = np.concatenate([edges + len(nodes) * m for m in range(len(shifts))])
    # merge coincident nodes across neighbouring cells and drop duplicate struts
    _, first, inv = np.unique(
        np.round(all_nodes, 9), axis=0, return_index=True, return_inverse=True
    )
    all_edges = np.unique(np.sort(inv.reshape(-1)[all_edges], axis=1), axis=0)
    scale = cell_size / 2.0
    mesh = solid_tubes(all_nodes[first] * scale, all_edges, radius * scale, n_sides=n_sides)
    return write_stl(mesh, path)


def truss_json(truss, path=None, **options) -> dict:
    """The ``{"octant": {...}}`` structure (plus options) of a truss; written to ``path`` if
    given."""
    obj = {**truss.to_dict(), **options}
    if path is not None:
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps(obj, indent=1) + "\n")
    return obj
