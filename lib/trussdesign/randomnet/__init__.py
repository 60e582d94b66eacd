"""Deep-DRAM random networks: the design space (:mod:`.network`) and the 2D specimen FE
(:mod:`.specimen`)."""

from .network import *  # noqa: F403
from .network import __all__ as _network_all
from .specimen import *  # noqa: F403
from .specimen import __all__ as _specimen_all

__all__ = [*_network_all, *_specimen_all]
