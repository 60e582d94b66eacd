"""Triangle meshes of beam structures and their STL files (pyvista), from plain arrays.

* :func:`tube_mesh` - cylinders with spherical joints for a 3D strut network;
* :func:`network_mesh` - the 2.5D extrusion of a planar network (a bar per strut and a round
  pillar per node, so joints are filled at any angle);
* :func:`write_stl` - an STL file written atomically.

Compute only: the strut radius or thickness is an input (see
:meth:`trussdesign.trusses.Truss.radius_for_density`), no FE runs here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .cache import atomic_path

__all__ = ["tube_mesh", "network_mesh", "write_stl"]


def tube_mesh(nodes, edges, radius: float, n_sides: int = 16, joints: bool = True):
    """A watertight-looking tube mesh of struts (cylinders) with spherical joints.

    Parameters
    ----------
    nodes : (n, 3) array
    edges : (m, 2) int array
    radius : float
        Strut radius (same unit as ``nodes``).
    """
    import pyvista as pv

    nodes = np.asarray(nodes, float)
    edges = np.asarray(edges, int)
    parts = []
    for a, b in edges:
        p, q = nodes[a], nodes[b]
        L = np.linalg.norm(q - p)
        parts.append(
            pv.Cylinder(
                center=(p + q) / 2,
                direction=q - p,
                radius=radius,
                height=L,
                resolution=n_sides,
                capping=True,
            ).triangulate()
        )
    if joints:
        for k in np.unique(edges):
            parts.append(
                pv.Sphere(
                    radius=radius,
                    center=nodes[k],
                    theta_resolution=n_sides,
                    phi_resolution=max(8, n_sides // 2),
                )
            )
    return pv.merge(parts) if parts else pv.PolyData()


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


def write_stl(mesh, path) -> Path:
    """Write a pyvista mesh as STL to ``path`` atomically; returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        mesh.save(str(tmp.with_suffix(".stl")))
        tmp.with_suffix(".stl").replace(tmp)
    return path
