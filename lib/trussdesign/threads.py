"""Thread limits for numeric kernels: BLAS/OpenMP through threadpoolctl, and torch's own pool
where torch is already imported (never imported here).

:func:`limit_threads` is the one mechanism behind the FE's thread policy
(:func:`trussdesign.core.linalg.fe_threads`) and the single-threaded shard tasks
(:class:`trussdesign.io.parallel.SingleThreaded`).
"""

from __future__ import annotations

import contextlib
import sys

__all__ = ["limit_threads"]

_STATE = {"depth": 0, "controller": None, "modules": -1}


def _controller():
    """threadpoolctl's view of the loaded BLAS/OpenMP libraries, rebuilt only after new
    modules were imported (building it costs about 2 ms)."""
    from threadpoolctl import ThreadpoolController

    if _STATE["controller"] is None or _STATE["modules"] != len(sys.modules):
        _STATE["controller"], _STATE["modules"] = ThreadpoolController(), len(sys.modules)
    return _STATE["controller"]


@contextlib.contextmanager
def limit_threads(threads: int):
    """Run the enclosed block with ``threads`` BLAS/OpenMP threads and torch threads (where
    torch is loaded); restore the previous settings on exit. Inside an active limit a nested
    one does nothing (and costs nothing); ``threads <= 0`` does nothing."""
    if threads <= 0 or _STATE["depth"]:
        yield
        return
    torch = sys.modules.get("torch")
    before = torch.get_num_threads() if torch is not None else None
    _STATE["depth"] += 1
    try:
        if torch is not None:
            torch.set_num_threads(threads)
        with _controller().limit(limits=threads):
            yield
    finally:
        _STATE["depth"] -= 1
        if torch is not None:
            torch.set_num_threads(before)
