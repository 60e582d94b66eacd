"""Triangle meshes of beam structures and their STL files (pyvista), from plain arrays.

* :func:`solid_tubes` - one watertight solid of a 3D strut network (the boolean union of its
  cylinders and spherical joints, manifold3d): what a printer slices;
* :func:`tube_mesh` - the same cylinders and spheres as separate, overlapping closed surfaces,
  for drawing (fast, not a solid);
* :func:`network_mesh` - the 2.5D extrusion of a planar network (the union of a bar per strut
  and a round pillar per node, so joints are filled at any angle), one watertight solid;
* :func:`write_stl` - an STL file written atomically.

Compute only: the strut radius or thickness is an input (see
:meth:`trussdesign.trusses.Truss.radius_for_density`), no FE runs here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .cache import atomic_path

__all__ = ["solid_tubes", "tube_mesh", "network_mesh", "write_stl"]


def _polydata(manifold):
    """A manifold3d solid as a pyvista ``PolyData`` of triangles (a ValueError names a
    boolean that failed)."""
    import pyvista as pv

    status = str(manifold.status())
    if status != "No error":
        raise ValueError(f"the union of the solid's parts failed: {status}")
    mesh = manifold.to_mesh64()  # double precision vertices
    verts = np.asarray(mesh.vert_properties, float)[:, :3]
    tris = np.asarray(mesh.tri_verts, np.int64)
    return pv.PolyData(verts, np.column_stack([np.full(len(tris), 3), tris]).ravel())


def _frame(d) -> np.ndarray:
    """(3, 3) rotation whose third column is the unit vector ``d`` (right-handed)."""
    d = d / np.linalg.norm(d)
    a = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(a, d)
    u /= np.linalg.norm(u)
    return np.column_stack([u, np.cross(d, u), d])


def solid_tubes(nodes, edges, radius: float, n_sides: int = 16):
    """One watertight, manifold solid of a strut network: the boolean union (manifold3d) of a
    cylinder per strut and a sphere per used node, so overlaps at the joints count once and
    the surface has no inner faces.

    Parameters
    ----------
    nodes : (n, 3) array
    edges : (m, 2) int array
    radius : float
        Strut radius (same unit as ``nodes``).
    n_sides : int
        Segments of each circle.

    Returns
    -------
    pyvista.PolyData, triangles; ``.volume`` is the solid's volume (polygonal cross-sections:
    a cylinder's is ``n_sides / (2 pi) sin(2 pi / n_sides)`` of the round one's)
    """
    from manifold3d import Manifold, OpType

    nodes = np.asarray(nodes, float).reshape(-1, 3)
    edges = np.asarray(edges, int).reshape(-1, 2)
    if len(edges) == 0:
        raise ValueError("structure has no struts to export")
    if not radius > 0:
        raise ValueError(f"strut radius must be positive, got {radius}")
    parts = []
    for a, b in edges:
        p, q = nodes[a], nodes[b]
        L = float(np.linalg.norm(q - p))
        if L <= 0:
            raise ValueError(f"strut {a}-{b} has zero length")
        T = np.column_stack([_frame(q - p), p])
        parts.append(Manifold.cylinder(L, radius, quality=n_sides).transform(T))
    for k in np.unique(edges):
        parts.append(Manifold.sphere(radius, quality=n_sides).translate(tuple(nodes[k])))
    return _polydata(Manifold.batch_boolean(parts, OpType.Add))


def tube_mesh(nodes, edges, radius: float, n_sides: int = 16, joints: bool = True):
    """A tube mesh of struts (cylinders) with spherical joints, for drawing: separate closed
    surfaces that overlap at the joints (fast; :func:`solid_tubes` is the printable solid).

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
    """One watertight solid (pyvista ``PolyData``) of a planar network extruded to depth
    ``T``: the union of its bars and node pillars, so joints and overlaps count once.

    Parameters
    ----------
    nodes : (n, 2) array, mm
    edges : (m, 2) int array
    t, T : float
        In-plane strut thickness and out-of-plane depth, mm (Deep-DRAM: 1 and 10).
    """
    from manifold3d import CrossSection, Manifold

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
    ang = np.linspace(0, 2 * np.pi, n_sides, endpoint=False)
    circ = np.stack([np.cos(ang), np.sin(ang)], 1) * (t / 2)
    pillars = nodes[np.unique(edges)][:, None, :] + circ[None]  # (k, n_sides, 2), ccw
    # the union of every bar and pillar in the plane (positive fill rule), extruded to T
    section = CrossSection([*quad, *pillars])
    return _polydata(Manifold.extrude(section, T))


def write_stl(mesh, path) -> Path:
    """Write a pyvista mesh as STL to ``path`` atomically; returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        mesh.save(str(tmp.with_suffix(".stl")))
        tmp.with_suffix(".stl").replace(tmp)
    return path
