"""Where each cached artifact of a scale lives: the one place that turns parameters into
cache keys (:func:`trussdesign.io.cache.content_key`)."""

from __future__ import annotations

from pathlib import Path

from ..io.cache import content_key
from ..paths import data_dir

__all__ = ["artifact_folder"]


def artifact_folder(scale: str, kind: str, name: str, params: dict, version: str) -> Path:
    """``data/<scale>/<kind>/<key>``, the key a hash of ``name``, ``params`` and ``version``.

    Parameters
    ----------
    scale : the preset's scale (``ci``, ``default``, ``paper``)
    kind : the folder of this kind of artifact (``zheng2023-trusses``, ``deepdram``, ...)
    name : the key's namespace within the kind (artifacts of one kind may differ in it)
    params : everything that changes the artifact's content
    version : the producing code's version string
    """
    return data_dir(scale) / kind / content_key(name, params, version)
