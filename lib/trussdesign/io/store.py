"""Sharded, resumable datasets on disk.

Layout of a dataset folder::

    DIR/manifest.json          what the dataset is and which shards are finished
    DIR/shards/00042.zarr/     one Zarr v3 group per shard, one array per field

Why Zarr: the fields are N-d arrays of fixed shape per record (a 27 x 27 adjacency, 27 x 3
offsets, a 9-vector of stiffness), which Zarr stores natively, chunked and compressed, readable
field by field and from any language implementing the Zarr v3 spec; Parquet is tabular and
would flatten them into nested lists.

Atomicity and resume: a shard is written into a temporary folder and renamed into place, then
the manifest (written atomically too) records it with its record count and a SHA-256 of its
arrays. An interrupted run leaves only finished shards (and maybe a stray temporary folder,
removed on the next open); re-running with the same parameters skips them. Opening a folder
that holds a dataset with different parameters is an error, never a silent mix.

One writer at a time: a store opened for writing (with ``meta``) holds an exclusive lock on
``DIR/.lock`` until :meth:`ShardedStore.close` (or the end of a ``with`` block, or of the
process). A second process that opens the same folder for writing (two notebooks started
together on a fresh clone, say) says that it waits, waits, then reads the manifest the first
one left and finds the finished shards done.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from .cache import atomic_write_json, canonical

__all__ = ["ShardedStore", "StoreError", "array_checksum"]


class StoreError(RuntimeError):
    pass


def _writer_lock(root: Path):
    """An exclusive POSIX record lock (``lockf``) on ``root/.lock``: taken at once, or after
    saying on stderr that another process is building this folder and waiting for it. A
    record lock belongs to its process: the workers a build forks do not inherit it."""
    fh = open(root / ".lock", "a")  # noqa: SIM115 (held open: the lock lives with the file)
    try:
        fcntl.lockf(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        print(f"waiting: another process is building {root}", file=sys.stderr, flush=True)
        fcntl.lockf(fh, fcntl.LOCK_EX)
    return fh


def array_checksum(arrays: dict) -> str:
    """SHA-256 over the fields (sorted by name) of a shard: names, dtypes, shapes and bytes."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}|{a.dtype.str}|{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


class ShardedStore:
    """A dataset folder of shards with a manifest.

    Parameters
    ----------
    root : path
    meta : dict, optional
        What defines the dataset (kind, generator version, seed, sizes, ...). When the folder
        exists, its manifest must carry the same ``meta`` (else :class:`StoreError`); when it
        does not, it is created. Without ``meta`` the folder must exist (read-only use).
    """

    def __init__(self, root, meta: dict | None = None):
        self.root = Path(root)
        self.manifest_path = self.root / "manifest.json"
        self._lock = None
        if meta is not None:
            self.root.mkdir(parents=True, exist_ok=True)
            self._lock = _writer_lock(self.root)
        try:
            self._open(meta)
        except BaseException:
            self.close()
            raise

    def _open(self, meta):
        if self.manifest_path.is_file():
            self.manifest = json.loads(self.manifest_path.read_text())
            if meta is not None and self.manifest["meta"] != canonical(meta):
                raise StoreError(
                    f"{self.root} holds a different dataset (manifest meta "
                    f"{self.manifest['meta']} != requested {canonical(meta)}); "
                    "use another folder or delete it"
                )
        elif meta is None:
            raise StoreError(f"{self.root}: no dataset here (manifest.json missing)")
        else:
            self.root.mkdir(parents=True, exist_ok=True)
            self.manifest = {"meta": canonical(meta), "shards": {}, "info": {}}
            self._save()
        (self.root / "shards").mkdir(exist_ok=True)
        if self._lock is not None:  # a stray is ours to remove only while no one else writes
            for stray in (self.root / "shards").glob(".tmp-*"):
                shutil.rmtree(stray, ignore_errors=True)

    def close(self) -> None:
        """Release the writer lock (a no-op for a read-only store)."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def __enter__(self) -> ShardedStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ manifest
    def _save(self):
        atomic_write_json(self.manifest_path, self.manifest)

    @property
    def meta(self) -> dict:
        return self.manifest["meta"]

    def done(self) -> set[int]:
        return {int(k) for k in self.manifest["shards"]}

    def shard_path(self, shard: int) -> Path:
        return self.root / "shards" / f"{shard:05d}.zarr"

    def set_info(self, **info):
        """Record dataset-level information (counts, timings) in the manifest."""
        self.manifest["info"].update(canonical(info))
        self._save()

    # ------------------------------------------------------------------ writing
    def write_shard(self, shard: int, arrays: dict, info: dict | None = None) -> None:
        """Write one shard atomically and record it. All arrays share their first dimension."""
        import zarr

        lengths = {len(a) for a in arrays.values()}
        if len(lengths) != 1:
            raise StoreError(f"shard {shard}: fields have different lengths {lengths}")
        final = self.shard_path(shard)
        if final.exists():
            shutil.rmtree(final)  # not in the manifest: an unrecorded leftover
        tmp = Path(tempfile.mkdtemp(prefix=f".tmp-{shard:05d}-", dir=self.root / "shards"))
        try:
            group = zarr.open_group(store=str(tmp), mode="w")
            for name, a in arrays.items():
                a = np.asarray(a)
                chunks = (max(1, min(len(a), 4096)),) + a.shape[1:]
                arr = group.create_array(name, shape=a.shape, dtype=a.dtype, chunks=chunks)
                if a.size:
                    arr[...] = a
            try:
                os.rename(tmp, final)
            except OSError as err:
                if err.errno not in (errno.ENOTEMPTY, errno.EEXIST) or not final.is_dir():
                    raise
                # another build of this folder wrote the same shard since the check above (two
                # notebooks building one dataset at once): keep theirs if it holds our data
                shutil.rmtree(tmp, ignore_errors=True)
                if array_checksum(self.read_shard(shard)) != array_checksum(arrays):
                    msg = (f"shard {shard} of {self.root} was written at the same time by "
                           "another build, with different data")  # fmt: skip
                    raise StoreError(msg) from err
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        self.manifest["shards"][str(shard)] = {
            "count": int(lengths.pop()),
            "sha256": array_checksum(arrays),
            **canonical(info or {}),
        }
        self._save()

    # ------------------------------------------------------------------ reading
    def count(self) -> int:
        return sum(s["count"] for s in self.manifest["shards"].values())

    def read_shard(self, shard: int, fields=None, verify: bool = False) -> dict:
        import zarr

        group = zarr.open_group(store=str(self.shard_path(shard)), mode="r")
        names = list(fields) if fields is not None else sorted(group.array_keys())
        out = {n: group[n][...] for n in names}
        if verify:
            full = out if fields is None else self.read_shard(shard)
            if array_checksum(full) != self.manifest["shards"][str(shard)]["sha256"]:
                raise StoreError(f"shard {shard} of {self.root} is corrupt (checksum mismatch)")
        return out

    def read(self, fields=None, verify: bool = False) -> dict:
        """All finished shards concatenated in shard order: ``{field: array}``."""
        shards = sorted(self.done())
        if not shards:
            raise StoreError(f"{self.root}: no finished shards")
        parts = [self.read_shard(s, fields, verify) for s in shards]
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    def summary(self) -> dict:
        return {
            "root": str(self.root),
            "meta": self.meta,
            "shards": len(self.done()),
            "records": self.count(),
            "info": self.manifest["info"],
        }
