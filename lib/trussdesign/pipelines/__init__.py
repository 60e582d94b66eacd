"""Every per-scale, cached dataset and model: the only layer that knows presets and cache
keys. A notebook or command asks for "the dataset of scale S" or "the VAE of scale S" here
and gets it built once (resumably) or loaded.

* :mod:`.trusses` - the truss dataset (Zheng et al.);
* :mod:`.vae` - the truss VAE;
* :mod:`.deepdram` - the Deep-DRAM unit cells, tilings and models;
* :mod:`.scaling` - learning-curve models of both papers (notebook 11);
* :mod:`.artifacts` - where an artifact lives (the key of its parameters).
"""

from .deepdram import (
    deepdram_models,
    pipeline_models,
    size_agnostic_models,
    tiling_dataset,
    tiling_sample_dataset,
    unit_cell_dataset,
)
from .scaling import (
    CVAE_METRICS,
    FORWARD_METRICS,
    VAE_METRICS,
    balanced_test_r2,
    cvae_point,
    deepdram_root,
    forward_curves,
    forward_point,
    train_seconds_total,
    vae_curves,
    vae_point,
)
from .trusses import cached_dataset, dataset_folder, truss_dataset
from .vae import cached_vae, preset_vae, preset_vae_options

__all__ = [
    "deepdram_models",
    "pipeline_models",
    "size_agnostic_models",
    "tiling_dataset",
    "tiling_sample_dataset",
    "unit_cell_dataset",
    "cached_dataset",
    "dataset_folder",
    "truss_dataset",
    "cached_vae",
    "preset_vae",
    "preset_vae_options",
    "vae_point",
    "vae_curves",
    "deepdram_root",
    "forward_point",
    "forward_curves",
    "cvae_point",
    "balanced_test_r2",
    "train_seconds_total",
    "VAE_METRICS",
    "FORWARD_METRICS",
    "CVAE_METRICS",
]
