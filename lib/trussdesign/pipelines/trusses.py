"""The truss dataset of each scale preset (Zheng et al. 2023), built once (resumably) under
``data/<scale>/zheng2023-trusses/`` and loaded."""

from __future__ import annotations

from pathlib import Path

from ..presets import preset
from ..trusses.dataset import DATASET_VERSION, build_dataset, load_dataset
from .artifacts import artifact_folder

__all__ = ["dataset_folder", "truss_dataset"]


def dataset_folder(scale: str, seed: int = 0) -> Path:
    """Where the dataset of a scale preset lives."""
    params = {"size": preset(scale).dataset_size, "seed": seed}
    return artifact_folder(scale, "zheng2023-trusses", "d", params, DATASET_VERSION)


def truss_dataset(scale: str, seed: int = 0, progress: bool = True, **kw) -> dict:
    """The labelled dataset of a scale preset, built once (resumably) and loaded:
    ``{field: array}`` plus ``"folder"``; ``kw`` go to
    :func:`~trussdesign.trusses.dataset.build_dataset` (scheduler, workers)."""
    folder = dataset_folder(scale, seed)
    build_dataset(folder, preset(scale).dataset_size, seed=seed, progress=progress, **kw)
    return {**load_dataset(folder), "folder": folder}
