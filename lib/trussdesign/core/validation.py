"""Reference results the FE is checked against: the affine (stretch-only) limit, density sweeps
and power-law fits of stiffness versus relative density."""

from __future__ import annotations

import numpy as np

from .homogenize import homogenize
from .lattice import PeriodicLattice

__all__ = ["affine_stiffness", "density_sweep", "fit_power_law"]


def affine_stiffness(
    lattice: PeriodicLattice, relative_density: float, E: float = 1.0
) -> np.ndarray:
    """Stretch-only stiffness ``C_ijkl = (1/V) sum E A L n_i n_j n_k n_l`` (Voigt, 6x6).

    The exact low-density limit of lattices whose affine deformation is in equilibrium
    (e.g. the octet truss); an upper (Voigt-type) bound for pin-jointed behaviour in general.
    """
    lat = lattice.canonical()
    r = lat.radius_for_density(relative_density)
    dx = lat.strut_vectors
    L = np.linalg.norm(dx, axis=1)
    n = dx / L[:, None]
    v = np.stack(
        [
            n[:, 0] ** 2,
            n[:, 1] ** 2,
            n[:, 2] ** 2,
            n[:, 1] * n[:, 2],
            n[:, 2] * n[:, 0],
            n[:, 0] * n[:, 1],
        ],
        axis=1,
    )
    return np.einsum("m,mi,mj->ij", E * np.pi * r**2 * L, v, v) / lat.volume


def density_sweep(lattice, densities, **kw) -> np.ndarray:
    """``C`` (len(densities), 6, 6) of one lattice at each relative density."""
    return np.stack([homogenize(lattice, relative_density=float(r), **kw).C for r in densities])


def fit_power_law(x, y) -> tuple[float, float]:
    """Least-squares fit ``y = a x^b`` in log-log; returns ``(b, a)``."""
    b, loga = np.polyfit(np.log(np.asarray(x)), np.log(np.asarray(y)), 1)
    return float(b), float(np.exp(loga))
