"""The truss design space of Zheng, Kumar & Kochmann (2023).

* :mod:`.octant` - the 27-node octant representation (:class:`Truss`), its checks and the
  elementary lattices;
* :mod:`.fem` - the batched octant FE, registered with :func:`trussdesign.core.homogenize`
  when this package is imported;
* :mod:`.generate` - random trusses (benchmarks, FE cross-checks);
* :mod:`.design_space` - the perturbation/superposition generator of Supplementary Note 1 as
  the paper's text describes it; :mod:`.authors` - the authors' public scripts' scheme;
  :mod:`.generators` - the choice between them;
* :mod:`.population` - population statistics and extremes of a dataset, the paper's numbers;
* :mod:`.dataset` - the labelled, sharded dataset (generation + FE labels);
* :mod:`.eth` - the authors' public file format;
* :mod:`.structures` - the JSON structure format of ``trussdesign homogenize``;
* :mod:`.export` - STL and JSON export;
* :mod:`.symmetry` - the six axis permutations of the octant (exact symmetries of the labels).
"""

from . import fem as _fem  # noqa: F401  (registers the octant solver)
from .generate import *  # noqa: F403
from .generate import __all__ as _generate_all
from .octant import *  # noqa: F403
from .octant import __all__ as _octant_all

__all__ = [*_octant_all, *_generate_all]
