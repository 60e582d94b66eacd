"""Datasets on disk: :mod:`.store` (sharded Zarr, manifest, resume) and :mod:`.parallel`
(local process pool or dask.distributed)."""

from .eth import ETHFormatError, read_eth, write_eth
from .parallel import default_workers, run_shards
from .store import ShardedStore, StoreError, array_checksum

__all__ = [
    "ShardedStore",
    "StoreError",
    "array_checksum",
    "run_shards",
    "default_workers",
    "read_eth",
    "write_eth",
    "ETHFormatError",
]
