"""trussdesign: homogenize, generate and inverse-design truss and beam-network metamaterials.

Companion to Zheng, Kumar & Kochmann (2023) and Pahlavani et al. (2023, Deep-DRAM).

Conventions, stated once for the whole package
----------------------------------------------
* Voigt order ``11, 22, 33, 23, 31, 12`` with *engineering* shear strains
  (``gamma_23 = 2 eps_23``), so ``sigma = C @ eps`` with ``C`` a symmetric 6x6 matrix.
* Stiffness is relative to the base material: ``E_s = 1`` and ``nu_s = 0.3`` unless given.
* Poisson's ratios ``nu_ij = -eps_j / eps_i`` under uniaxial stress along ``i``.
* Randomness is explicit: functions take ``seed`` or a ``numpy.random.Generator``.

Layout (each layer imports only the layers below it; ``tests/test_layers.py`` checks it)::

    cli, bench, notebooks           applications
    pipelines                       per-scale cached datasets and models (cache keys)
    vae, deepdram                   each paper's models
    ml, plot                        shared torch pieces; drawing only
    trusses, networks               each paper's design space and FE
    core, io                        FE core (numpy/scipy); cache, store, runners, meshes
    paths, presets
"""

from . import paths, presets
from .presets import SCALES, preset, preset_table

__version__ = "0.1.0"

__all__ = ["__version__", "paths", "presets", "preset", "preset_table", "SCALES"]
