"""Export designs for 3D printing and for other tools.

* :func:`truss_stl` - a tube mesh (cylinders with spherical joints) of a truss's mirrored unit
  cell, optionally tessellated ``n x n x n``, strut radius from the relative density, scaled so
  the unit cell has side ``cell_size`` (mm).
* :func:`truss_json` - the structure format of ``trussdesign homogenize``.
* :func:`network_stl` - a 2.5D extrusion (depth ``T``) of a planar beam network (Deep-DRAM
  specimens): one rectangular bar of in-plane thickness ``t`` per strut and a round pillar of
  diameter ``t`` at every node, so joints are filled at any angle.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .cache import atomic_path

__all__ = ["truss_stl", "truss_json", "network_mesh", "network_stl"]


def truss_stl(
    truss,
    path,
    n: int = 1,
    relative_density: float = 0.15,
    cell_size: float = 20.0,
    n_sides: int = 16,
) -> Path:
    """Write an STL of ``truss``; returns the path. Units: mm (unit cell side ``cell_size``)."""
    from .fem import homogenize
    from .plot.render import tube_mesh

    if n < 1:
        raise ValueError(f"tessellation n must be >= 1, got {n}")
    radius = float(homogenize(truss, relative_density, on_mechanism="ignore").radius)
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
    mesh = tube_mesh(all_nodes[first] * scale, all_edges, radius * scale, n_sides=n_sides)
    path = Path(path)
    with atomic_path(path) as tmp:
        mesh.save(str(tmp.with_suffix(".stl")))
        tmp.with_suffix(".stl").replace(tmp)
    return path


def truss_json(truss, path=None, **options) -> dict:
    """The ``{"octant": {...}}`` structure (plus options) of a truss; written to ``path`` if
    given."""
    obj = {**truss.to_dict(), **options}
    if path is not None:
        with atomic_path(path) as tmp:
            tmp.write_text(json.dumps(obj, indent=1) + "\n")
    return obj


def network_mesh(nodes, edges, t: float = 1.0, T: float = 10.0, n_sides: int = 16):
    """Closed triangle mesh (pyvista ``PolyData``) of a planar network extruded to depth ``T``.

    Parameters
    ----------
    nodes : (n, 2) array, mm
    edges : (m, 2) int array
    t, T : float
        In-plane strut thickness and out-of-plane depth, mm (Deep-DRAM: 1 and 10).
    """
    import pyvista as pv

    nodes = np.asarray(nodes, float).reshape(-1, 2)
    edges = np.asarray(edges, int).reshape(-1, 2)
    if len(edges) == 0:
        raise ValueError("network has no struts to export")
    a, b = nodes[edges[:, 0]], nodes[edges[:, 1]]
    d = b - a
    L = np.linalg.norm(d, axis=1, keepdims=True)
    if (L[:, 0] <= 0).any():
        raise ValueError("network has a zero-length strut")
    nrm = np.column_stack([-d[:, 1], d[:, 0]]) / L * (t / 2)
    quad = np.stack([a - nrm, b - nrm, b + nrm, a + nrm], axis=1)  # (m, 4, 2), counter-clockwise
    used = np.unique(edges)
    ang = np.linspace(0, 2 * np.pi, n_sides, endpoint=False)
    circ = np.stack([np.cos(ang), np.sin(ang)], 1) * (t / 2)
    pillars = nodes[used][:, None, :] + circ[None]  # (k, n_sides, 2)
    pts, faces = [], []
    offset = 0
    for poly in (quad, pillars):
        P, k = poly.shape[0], poly.shape[1]
        bottom = np.concatenate([poly, np.zeros((P, k, 1))], axis=2)
        top = np.concatenate([poly, np.full((P, k, 1), T)], axis=2)
        pts.append(np.concatenate([bottom, top], axis=1).reshape(-1, 3))
        base = offset + 2 * k * np.arange(P)[:, None]
        i = np.arange(k)
        j = (i + 1) % k
        # caps as triangle fans (convex polygons), bottom facing -z, top facing +z
        fan = np.arange(1, k - 1)
        bot = np.stack([np.zeros_like(fan), fan + 1, fan], 1)
        topc = np.stack([np.zeros_like(fan), fan, fan + 1], 1) + k
        side = np.concatenate([np.stack([i, j, j + k], 1), np.stack([i, j + k, i + k], 1)])
        tri = np.concatenate([bot, topc, side])[None] + base[:, :, None]
        faces.append(tri.reshape(-1, 3))
        offset += 2 * k * P
    tri = np.concatenate(faces)
    cells = np.column_stack([np.full(len(tri), 3), tri]).ravel()
    return pv.PolyData(np.concatenate(pts), cells)


def network_stl(network, path, t: float = 1.0, T: float = 10.0, n_sides: int = 16) -> Path:
    """Write a 2.5D STL of a :class:`~trussdesign.randomnet.network.Network` (mm); returns the
    path. Defaults: the Deep-DRAM specimens' ``t = 1 mm``, ``T = 10 mm``."""
    mesh = network_mesh(network.nodes, network.edges, t, T, n_sides)
    path = Path(path)
    with atomic_path(path) as tmp:
        mesh.save(str(tmp.with_suffix(".stl")))
        tmp.with_suffix(".stl").replace(tmp)
    return path
