"""Reference results the FE is checked against: the affine (stretch-only) limit, density sweeps
and power-law fits of stiffness versus relative density."""

from __future__ import annotations

import numpy as np

from . import elasticity as el
from .homogenize import homogenize
from .lattice import PeriodicLattice

__all__ = ["affine_stiffness", "density_scaling", "density_sweep", "fit_power_law"]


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


def density_scaling(lattices: dict, densities, fit_below: float = 0.01, **kw):
    """Each lattice's ``C11``, ``C44`` and Young's modulus ``E1`` (units of the strut modulus)
    against relative density, with the slope of the power law fitted at low density.

    Parameters
    ----------
    lattices : dict
        ``{name: PeriodicLattice}``
    densities : (n,) array
        Relative densities.
    fit_below : float
        The slopes are fitted to the densities ``<= fit_below``.
    **kw
        Passed to :func:`~trussdesign.core.homogenize.homogenize`.

    Returns
    -------
    series : dict
        ``{"C11" | "C44" | "E1": [{"y": (n,), "label": name, "reference": (n,) or None,
        "slope": float}, ...]}``, one entry per lattice (the form
        :func:`trussdesign.plot.charts.loglog_scaling` draws); the reference is the affine
        stretch-only limit (:func:`affine_stiffness`), None for ``E1`` and where that limit
        vanishes (e.g. the simple cubic's shear).
    slopes : dict
        ``{f"{name}_{key}": slope}``.
    """
    rho = np.asarray(densities, dtype=float)
    low = rho <= fit_below
    if low.sum() < 2:
        raise ValueError(f"fit_below={fit_below} leaves {int(low.sum())} of the densities "
                         "to fit a power law to; it needs at least 2")  # fmt: skip
    series, slopes = {"C11": [], "C44": [], "E1": []}, {}
    for name, lattice in lattices.items():
        C = density_sweep(lattice, rho, **kw)
        aff = np.stack([affine_stiffness(lattice, r) for r in rho])
        ref44 = aff[:, 3, 3] if np.all(aff[:, 3, 3] > 0) else None
        E1 = el.engineering_constants(C)["E"][:, 0]
        for key, y, ref in (("C11", C[:, 0, 0], aff[:, 0, 0]), ("C44", C[:, 3, 3], ref44),
                            ("E1", E1, None)):  # fmt: skip
            b, _ = fit_power_law(rho[low], y[low])
            slopes[f"{name}_{key}"] = b
            series[key].append({"y": y, "label": name, "reference": ref, "slope": b})
    return series, slopes
