"""The truss dataset of each scale preset (Zheng et al. 2023), built once (resumably) under
``data/<scale>/zheng2023-trusses/`` and loaded."""

from __future__ import annotations

from pathlib import Path

from ..presets import preset
from ..trusses.dataset import build_dataset, dataset_version, finished_build, load_dataset
from .artifacts import artifact_folder

__all__ = ["dataset_folder", "truss_dataset", "cached_dataset"]


def dataset_folder(scale: str, seed: int = 0, generator: str | None = None,
                   mirror_struts: str | None = None) -> Path:  # fmt: skip
    """Where the dataset of a scale preset (built by ``generator``, default the preset's
    :attr:`~trussdesign.presets.Preset.dataset_generator`, labelled with ``mirror_struts``,
    default the preset's :attr:`~trussdesign.presets.Preset.dataset_mirror_struts`) lives."""
    generator = generator or preset(scale).dataset_generator
    mirror_struts = mirror_struts or preset(scale).dataset_mirror_struts
    params = {"size": preset(scale).dataset_size, "seed": seed, "generator": generator}
    streams = _library_streams(scale, generator)
    if streams != "shared":  # absent for "shared": the folders cached before it keep their key
        params["library_streams"] = streams
    if mirror_struts != "merged":  # likewise
        params["mirror_struts"] = mirror_struts
    return artifact_folder(scale, "zheng2023-trusses", "d", params, dataset_version(generator))


def _library_streams(scale: str, generator: str) -> str:
    """The preset's library streams for the paper generator; the authors' have one kind."""
    return preset(scale).library_streams if generator == "paper" else "shared"


def truss_dataset(scale: str, seed: int = 0, progress: bool = True, generator: str | None = None,
                  mirror_struts: str | None = None, **kw) -> dict:  # fmt: skip
    """The labelled dataset of a scale preset, built once (resumably) and loaded:
    ``{field: array}`` plus ``"folder"``; ``kw`` go to
    :func:`~trussdesign.trusses.dataset.build_dataset` (scheduler, workers)."""
    generator = generator or preset(scale).dataset_generator
    mirror_struts = mirror_struts or preset(scale).dataset_mirror_struts
    folder = dataset_folder(scale, seed, generator, mirror_struts)
    kw["mirror_struts"] = mirror_struts
    kw.setdefault("library_streams", _library_streams(scale, generator))
    build_dataset(
        folder, preset(scale).dataset_size, seed=seed, progress=progress, generator=generator, **kw
    )
    return {**load_dataset(folder), "folder": folder}


def cached_dataset(scale: str, seed: int = 0, generator: str | None = None,
                   mirror_struts: str | None = None, fields=None) -> dict | None:  # fmt: skip
    """The dataset :func:`truss_dataset` would return, with only ``fields`` loaded, when a
    finished build of it is in the cache, else None; never builds (a 965,736-truss build of the
    ``paper`` preset takes minutes). Returns ``{field: array}`` plus ``"folder"`` and
    ``"info"`` (the build's :func:`~trussdesign.trusses.dataset.finished_build`)."""
    folder = dataset_folder(scale, seed, generator, mirror_struts)
    info = finished_build(folder)
    if info is None:
        return None
    return {**load_dataset(folder, fields=fields), "folder": folder, "info": info}
