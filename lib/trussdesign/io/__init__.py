"""Input and output shared by both papers' code: the content-keyed artifact cache and atomic
writes (:mod:`.cache`), the sharded Zarr store (:mod:`.store`), the local-pool / Dask shard
runner (:mod:`.parallel`) and STL meshes (:mod:`.mesh`, needs pyvista)."""

from .cache import ArtifactCache, atomic_path, atomic_write_json, atomic_write_text, content_key
from .parallel import SingleThreaded, default_workers, run_shards
from .store import ShardedStore, StoreError, array_checksum

__all__ = [
    "ArtifactCache",
    "atomic_path",
    "atomic_write_json",
    "atomic_write_text",
    "content_key",
    "SingleThreaded",
    "default_workers",
    "run_shards",
    "ShardedStore",
    "StoreError",
    "array_checksum",
]
