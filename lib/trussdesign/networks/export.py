"""Export Deep-DRAM networks for 3D printing: a 2.5D STL (:func:`network_stl`)."""

from __future__ import annotations

from pathlib import Path

from ..io.mesh import network_mesh, write_stl

__all__ = ["network_stl"]


def network_stl(network, path, t: float = 1.0, T: float = 10.0, n_sides: int = 16) -> Path:
    """Write a 2.5D STL of a :class:`~trussdesign.networks.network.Network` (mm), one
    watertight solid (:func:`~trussdesign.io.mesh.network_mesh`); returns the path.
    Defaults: the Deep-DRAM specimens' ``t = 1 mm``, ``T = 10 mm``."""
    return write_stl(network_mesh(network.nodes, network.edges, t, T, n_sides), path)
