"""The Deep-DRAM design space of Pahlavani et al. (2023): 2D random networks.

* :mod:`.network` - 42-bit designs on the 4x4 grid, validity, symmetries, D1 x D2 tilings;
* :mod:`.specimen` - the finite-specimen FE (both load cases, moduli, Poisson's ratios, von
  Mises stresses), batched for unit cells;
* :mod:`.tiling_solver` - the same for batches of D1 x D2 tilings, with each size's
  structure built once and the rows of identical strips condensed once per tiling, and
  ``specimen_properties`` (cells or tilings of any size, batched);
* :mod:`.datasets` - the sharded unit-cell and tiling datasets and the balanced undersample;
* :mod:`.features` - the analysis of Figs. 6-7 (peak-stress extremes, stiffness zones, strut
  probability maps, dominant structures);
* :mod:`.envelope` - property envelopes under each Poisson read-out against the paper's;
* :mod:`.export` - 2.5D STL export.
"""

from .network import *  # noqa: F403
from .network import __all__ as _network_all
from .specimen import *  # noqa: F403
from .specimen import __all__ as _specimen_all
from .tiling_solver import *  # noqa: F403
from .tiling_solver import __all__ as _tiling_all

__all__ = [*_network_all, *_specimen_all, *_tiling_all]
