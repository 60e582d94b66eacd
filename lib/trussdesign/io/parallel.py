"""Run shard tasks on all local cores or on a Dask cluster, writing each finished shard.

A task is a picklable callable ``task(shard_id) -> (arrays, info)``, sent to each worker once
(the pool's initializer; ``Client.scatter`` on a cluster); it must derive all of its
randomness from the shard id (e.g. ``numpy.random.default_rng([seed, shard_id])``), and it runs
with one thread (:class:`SingleThreaded`), so the result is bitwise the same wherever and in
whichever order shards run. The caller's process writes
every finished shard to the :class:`~trussdesign.io.store.ShardedStore` as it arrives, so an
interruption loses at most the shards in flight.

Scale-out: pass ``scheduler="tcp://host:port"`` (or set ``DASK_SCHEDULER_ADDRESS``) and the
same shards run on that dask.distributed cluster; ``scheduler="local-cluster"`` starts a
``LocalCluster`` (used by the tests). Otherwise a ``ProcessPoolExecutor`` over all cores runs
them (``workers=1`` runs in-process, handy for debugging).
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed

from ..threads import limit_threads
from .store import ShardedStore

__all__ = ["build_sharded", "run_shards", "default_workers", "SingleThreaded"]


class SingleThreaded:
    """Wrap a shard task so it runs with one BLAS/OpenMP/torch thread.

    Shards already run in parallel, so inner threads would only oversubscribe the cores; and a
    fixed thread count makes floating-point results bitwise identical wherever a shard runs
    (the summation order of BLAS kernels depends on the thread count).
    """

    def __init__(self, task):
        self.task = task

    def __call__(self, shard):
        with limit_threads(1):
            return self.task(shard)


# the task of this worker process, installed once by the pool's initializer: a task that
# carries large arrays (the truss library) is sent to each worker once, not with every shard
_INSTALLED: dict = {}


def _install(task) -> None:
    _INSTALLED["task"] = task


def _run_installed(shard):
    return _INSTALLED["task"](shard)


def _call(shard, task):
    return task(shard)


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        return os.cpu_count() or 1


def build_sharded(
    out,
    meta: dict,
    task: Callable,
    n_shards: int,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    desc: str = "shards",
    prepare: Callable | None = None,
    finish: Callable | None = None,
) -> ShardedStore:
    """The resumable sharded build every dataset uses: open (or create) the
    :class:`~trussdesign.io.store.ShardedStore` at ``out`` whose meta is ``meta`` (a folder
    with other meta is refused), hold its writer lock, and run ``task(shard, **kw)`` for the
    shards ``0 .. n_shards - 1`` not yet written (:func:`run_shards`).

    ``prepare(store) -> dict`` runs first under the lock (a stage the shards need, such as a
    library) and its keywords ``kw`` are bound into ``task``; ``finish(store, ran)`` runs last,
    with the number of shards this call ran (0 for a finished folder). Returns the store."""
    with ShardedStore(out, meta) as store:  # the writer lock, released on return
        kw = prepare(store) if prepare is not None else {}
        bound = functools.partial(task, **kw) if kw else task
        ran = run_shards(bound, range(n_shards), store, scheduler, workers, progress, desc)
        if finish is not None:
            finish(store, ran)
        return store


def run_shards(
    task: Callable,
    shards: Iterable[int],
    store: ShardedStore,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = True,
    desc: str = "shards",
) -> int:
    """Run ``task`` for each shard not yet in ``store``; returns the number of shards run."""
    todo = [s for s in shards if s not in store.done()]
    task = SingleThreaded(task)
    if not todo:
        return 0
    scheduler = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS")
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(todo), desc=desc, unit="shard")

    def finish(shard, result):
        arrays, info = result
        store.write_shard(shard, arrays, info)
        if bar is not None:
            bar.update(1)

    try:
        if scheduler:
            _run_dask(task, todo, scheduler, workers, finish)
        elif (workers or default_workers()) == 1 or len(todo) == 1:
            for s in todo:
                finish(s, task(s))
        else:
            with ProcessPoolExecutor(
                max_workers=workers or default_workers(), initializer=_install, initargs=(task,)
            ) as pool:
                futures = {pool.submit(_run_installed, s): s for s in todo}
                try:
                    for fut in as_completed(futures):
                        finish(futures[fut], fut.result())
                except BaseException:
                    for f in futures:
                        f.cancel()
                    raise
    finally:
        if bar is not None:
            bar.close()
    return len(todo)


def _run_dask(task, todo, scheduler, workers, finish):
    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler == "local-cluster":
        cluster = LocalCluster(
            n_workers=workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        [shared] = client.scatter([task], broadcast=True)  # once per worker
        futures = client.map(_call, todo, task=shared, pure=False)
        index = {f.key: s for f, s in zip(futures, todo, strict=True)}
        for fut in as_completed(futures):
            finish(index[fut.key], fut.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
