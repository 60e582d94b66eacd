"""Thread limits for numeric kernels: BLAS/OpenMP through threadpoolctl, and torch's own pool
where torch is already imported (never imported here).

:func:`limit_threads` is the one mechanism behind the FE's thread policy
(:func:`trussdesign.core.linalg.fe_threads`) and the single-threaded shard tasks
(:class:`trussdesign.io.parallel.SingleThreaded`).
"""

from __future__ import annotations

import contextlib
import os
import sys
import time

__all__ = ["limit_threads", "CoreMonitor", "training_threads"]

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


def _cpu_jiffies() -> tuple[float, float] | None:
    """``(busy, total)`` seconds of all CPUs since boot (``/proc/stat``), or None elsewhere."""
    try:
        with open("/proc/stat") as f:
            fields = [float(x) for x in f.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    hz = os.sysconf("SC_CLK_TCK")
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0.0)  # idle + iowait
    return (sum(fields) - idle) / hz, sum(fields) / hz


class CoreMonitor:
    """How many cores other processes leave free, measured between two calls of
    :meth:`free`: the machine's busy CPU time (``/proc/stat``) minus this process's own
    (``time.process_time``), per second of wall time. Where ``/proc/stat`` is absent, every
    core counts as free."""

    def __init__(self):
        self.cores = os.cpu_count() or 1
        self._mark()

    def _mark(self):
        self._t, self._own, self._cpu = time.perf_counter(), time.process_time(), _cpu_jiffies()

    def free(self, wait: float = 0.0) -> float:
        """Free cores since the last call (after sleeping ``wait`` seconds first, so that a
        fresh monitor measures the others alone)."""
        if wait > 0:
            time.sleep(wait)
        before, t, own = self._cpu, self._t, self._own
        self._mark()
        dt = self._t - t
        if before is None or self._cpu is None or dt <= 0:
            return float(self.cores)
        others = (self._cpu[0] - before[0]) - (self._own - own)
        return float(min(self.cores, max(0.0, self.cores - others / dt)))


def training_threads(monitor: CoreMonitor | None = None, wait: float = 0.0) -> int | None:
    """Torch threads for a CPU training, from ``TRUSSDESIGN_TRAIN_THREADS``: unset, None
    (torch's own setting, one thread per core: the default, because a matrix product's
    rounding depends on its thread count, so a policy that follows the load would make a
    training's result depend on what else ran beside it); an integer, that many; ``auto``,
    the cores other processes left free since the ``monitor``'s last reading, rounded, at least
    one. With one of two cores busy, two threads train at half the rate of one
    (``python -m trussdesign.bench training``): a thread that shares a core with another
    process makes every other thread wait for it at each operation."""
    value = os.environ.get("TRUSSDESIGN_TRAIN_THREADS", "").strip().lower()
    if not value:
        return None
    if value != "auto":
        try:
            return max(1, int(value))
        except ValueError:
            raise ValueError(f"TRUSSDESIGN_TRAIN_THREADS must be an integer or 'auto', got "
                             f"{value!r}") from None  # fmt: skip
    monitor = monitor or CoreMonitor()
    return int(min(monitor.cores, max(1, round(monitor.free(wait)))))
