"""The FE core (numpy and scipy only): elasticity, beam elements, periodic lattices and their
homogenization, and the reference results the FE is checked against.

* :mod:`.elasticity` - Voigt stiffness, compliance, engineering constants, elastic surfaces
  (numpy or torch input, one source);
* :mod:`.beams` - 2D and 3D frame elements (Timoshenko or Euler-Bernoulli);
* :mod:`.lattice` - the general periodic beam lattice and the strut radius of a density;
* :mod:`.homogenize` - periodic homogenization (general sparse path; batched solvers of
  specific structure types register themselves, see :func:`register_solver`);
* :mod:`.validation` - the affine limit, density sweeps, power-law fits.
"""

from .beams import BEAM_THEORIES, beam_shear
from .homogenize import (
    DEFAULT_OPTIONS,
    Homogenized,
    MechanismError,
    MechanismWarning,
    homogenize,
    register_solver,
)
from .lattice import LatticeError, PeriodicLattice, cubic_lattice, strut_radius

__all__ = [
    "BEAM_THEORIES",
    "beam_shear",
    "DEFAULT_OPTIONS",
    "Homogenized",
    "MechanismError",
    "MechanismWarning",
    "homogenize",
    "register_solver",
    "LatticeError",
    "PeriodicLattice",
    "cubic_lattice",
    "strut_radius",
]
