"""Printable exports: one watertight, manifold solid per structure (the boolean union of its
parts), for 3D trusses and 2.5D Deep-DRAM networks, with volumes from closed forms."""

import numpy as np
import pytest

pv = pytest.importorskip("pyvista")
pytest.importorskip("manifold3d")

from trussdesign.io.mesh import network_mesh, solid_tubes, tube_mesh  # noqa: E402


def _watertight(mesh) -> bool:
    """Every edge shared by exactly two triangles, and one connected body."""
    edges = mesh.extract_feature_edges(boundary_edges=True, non_manifold_edges=True,
                                       feature_edges=False, manifold_edges=False)  # fmt: skip
    return edges.n_cells == 0 and mesh.is_manifold and mesh.connectivity().n_points > 0


def test_one_strut_is_a_capsule():
    """A strut with its two joints: a cylinder plus two hemispheres, pi r^2 L + 4/3 pi r^3,
    short by the polygons' area (64 sides: 0.16%)."""
    r, L = 0.1, 1.0
    m = solid_tubes([[0, 0, 0], [0, 0, L]], [[0, 1]], r, n_sides=64)
    assert _watertight(m)
    assert m.volume == pytest.approx(np.pi * r**2 * L + 4 / 3 * np.pi * r**3, rel=5e-3)
    assert m.volume < np.pi * r**2 * L + 4 / 3 * np.pi * r**3


def test_overlaps_count_once():
    """Four struts meeting at a node: the union is one body whose volume is below the sum of
    the four capsules (each strut with its joints) by their overlaps."""
    nodes = [[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, 0]]
    edges = [[0, 4], [4, 1], [2, 4], [4, 3]]
    solid = solid_tubes(nodes, edges, 0.1, n_sides=32)
    capsules = [solid_tubes(nodes, [e], 0.1, n_sides=32).volume for e in edges]
    assert _watertight(solid) and solid.connectivity("largest").n_cells == solid.n_cells
    assert max(capsules) < solid.volume < sum(capsules)
    assert tube_mesh(nodes, edges, 0.1).n_cells > 0  # the drawing mesh: parts, not a solid
    with pytest.raises(ValueError, match="no struts"):
        solid_tubes(nodes, np.zeros((0, 2), int), 0.1)
    with pytest.raises(ValueError, match="radius must be positive"):
        solid_tubes(nodes, edges, 0.0)


def test_a_tessellated_truss_prints_as_one_solid(tmp_path):
    """bcc, 2 x 2 x 2 cells, as the STL holds it: watertight, one body, and its volume
    fraction just below the relative density of the beam model (which counts the joint
    overlaps of its struts twice; bcc has no struts on the block's faces)."""
    from trussdesign.trusses import elementary
    from trussdesign.trusses.export import truss_stl

    path = truss_stl(elementary("bcc"), tmp_path / "bcc.stl", n=2, cell_size=10.0)
    mesh = pv.read(str(path))
    assert _watertight(mesh)
    assert mesh.connectivity("largest").n_cells == mesh.n_cells
    fraction = mesh.volume / 20.0**3
    assert 0.8 * 0.15 < fraction < 0.15


def test_a_network_prints_as_one_solid_of_its_section_times_depth():
    """A bar between two octagonal pillars: the pillars' inner halves lie in the bar, so the
    solid is (bar + one octagon) x T exactly; a tiling is one watertight solid too."""
    m = network_mesh([[0, 0], [10, 0]], [[0, 1]], t=1.0, T=10.0, n_sides=8)
    octagon = 0.5 * 8 * 0.5**2 * np.sin(2 * np.pi / 8)
    assert m.volume == pytest.approx((10 * 1 + octagon) * 10, rel=1e-9)
    assert _watertight(m)
    from trussdesign.networks import random_designs, tile

    net = tile(random_designs(np.random.default_rng(0), 20, 1)[0], 2, 2)
    solid = network_mesh(net.nodes, net.edges)
    assert _watertight(solid)
    assert solid.volume < len(net.edges) * 10.0 * 1.0 * 10.0  # overlaps at joints once
