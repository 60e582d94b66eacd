"""Octant trusses (:mod:`.octant`) and their generation (:mod:`.generate`)."""

from .generate import *  # noqa: F403
from .generate import __all__ as _generate_all
from .octant import *  # noqa: F403
from .octant import __all__ as _octant_all
from .octant import features_to_offsets

__all__ = [*_octant_all, *_generate_all, "features_to_offsets"]
