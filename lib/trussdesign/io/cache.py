"""The content-keyed artifact cache and atomic writes.

An artifact (a dataset, a trained model, a table) is a folder under
``data/<scale>/<name>/<key>/``. The key is a hash of the producer's parameters, its seed and its
code version, so the same inputs load what was computed before and any change recomputes. A
folder is built under a temporary name and renamed into place only when complete, so an
interrupted run never leaves a half-written artifact that a later run would trust.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "canonical",
    "content_key",
    "code_version",
    "atomic_path",
    "atomic_write_text",
    "atomic_write_json",
    "ArtifactCache",
]


def canonical(obj: Any) -> Any:
    """JSON-able canonical form (tuples -> lists, numpy scalars -> python, sorted keys)."""
    if isinstance(obj, dict):
        return {str(k): canonical(obj[k]) for k in sorted(obj, key=str)}
    if isinstance(obj, list | tuple):
        return [canonical(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item) and getattr(obj, "ndim", 1) == 0:
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    raise TypeError(f"cannot use {type(obj).__name__} in a cache key")


def content_key(name: str, params: dict, version: str) -> str:
    """A 16-hex-digit key of ``(name, params, version)``; stable across runs and machines."""
    blob = json.dumps(
        {"name": name, "params": canonical(params), "version": version},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def code_version(*modules: str) -> str:
    """A 12-hex-digit hash of the source files of ``modules`` (dotted names), for cache keys
    that change whenever the code producing an artifact does. Modules are found without being
    imported."""
    import importlib.util

    h = hashlib.sha256()
    for name in sorted(modules):
        spec = importlib.util.find_spec(name)
        if spec is None or not spec.origin:
            raise ValueError(f"no source for module {name!r}")
        h.update(name.encode() + b"\0" + Path(spec.origin).read_bytes())
    return h.hexdigest()[:12]


def _umask() -> int:
    """The process umask, read without changing it (``/proc``; else set and restore it once)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``final``; rename it onto ``final`` on success.

    On an exception (or ``KeyboardInterrupt``) the temporary file is removed and ``final`` is
    left as it was.
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    tmp = Path(tmp)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; behave like an ordinary write
    try:
        yield tmp
        os.replace(tmp, final)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


class ArtifactCache:
    """Folders keyed by content under ``root``.

    Parameters
    ----------
    root : path
        Usually :func:`trussdesign.paths.data_dir` of the run's scale.

    Examples
    --------
    >>> cache = ArtifactCache(tmp_path)                       # doctest: +SKIP
    >>> def build(out):                                       # doctest: +SKIP
    ...     np.save(out / "x.npy", np.arange(3))
    >>> folder = cache.get_or_build("demo", {"n": 3}, "v1", build)  # doctest: +SKIP
    """

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    def path(self, name: str, params: dict, version: str) -> Path:
        return self.root / name / content_key(name, params, version)

    def exists(self, name: str, params: dict, version: str) -> bool:
        return (self.path(name, params, version) / "meta.json").is_file()

    def get_or_build(
        self,
        name: str,
        params: dict,
        version: str,
        build: Callable[[Path], Any],
    ) -> Path:
        """The artifact folder for these inputs, built by ``build(folder)`` when missing.

        ``build`` writes its files into the folder it is given (a temporary one); its return
        value, if a dict, is stored in ``meta.json`` under ``"info"``.
        """
        final = self.path(name, params, version)
        if (final / "meta.json").is_file():
            return final
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.", dir=final.parent))
        try:
            info = build(tmp)
            meta = {"name": name, "params": canonical(params), "version": version}
            if isinstance(info, dict):
                meta["info"] = canonical(info)
            atomic_write_json(tmp / "meta.json", meta)
            try:
                os.rename(tmp, final)
            except OSError:  # another process finished first: keep theirs
                if not (final / "meta.json").is_file():
                    raise
                shutil.rmtree(tmp, ignore_errors=True)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
        return final

    def meta(self, folder: str | os.PathLike) -> dict:
        return json.loads((Path(folder) / "meta.json").read_text())
