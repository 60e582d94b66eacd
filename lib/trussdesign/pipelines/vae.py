"""The truss VAE of each scale preset, trained once (resumably) beside its dataset and loaded
afterwards."""

from __future__ import annotations

from pathlib import Path

from .. import __version__
from ..io.cache import code_version, content_key
from ..ml.train import pick_device
from ..presets import preset
from ..vae.training import VAE_VERSION, VAEOptions, train_vae
from .trusses import truss_dataset

__all__ = ["vae_run_dir", "cached_vae", "preset_vae", "preset_vae_options"]


#: the modules whose code a trained VAE depends on (part of its key)
_VAE_CODE = ("trussdesign.vae.model", "trussdesign.vae.training", "trussdesign.ml.train",
             "trussdesign.ml.nn", "trussdesign.ml.data")  # fmt: skip


def vae_run_dir(dataset_folder, options: VAEOptions, preset_name: str = "custom",
                device=None) -> Path:  # fmt: skip
    """``<dataset>/models/vae-<key>``, the key a hash of every training option
    (:meth:`VAEOptions.key`), the device it trains on, the package version and the training
    code."""
    params = {**options.key(), "preset": preset_name, "data": str(Path(dataset_folder).name),
              "device": str(pick_device(device))}  # fmt: skip
    version = f"{VAE_VERSION}/{__version__}/{code_version(*_VAE_CODE)}"
    return Path(dataset_folder) / "models" / f"vae-{content_key('vae', params, version)}"


def cached_vae(data: dict, options: VAEOptions = VAEOptions(), preset_name: str = "custom",
               progress: bool = True, device=None) -> tuple:  # fmt: skip
    """:func:`~trussdesign.vae.training.train_vae` in the run folder its options key: a
    finished run is loaded, an interrupted one resumed. Returns ``(model, scaler, info)``."""
    run = vae_run_dir(data["folder"], options, preset_name, device)
    return train_vae(data, run, options, preset_name, progress, device)


def preset_vae_options(scale: str, seed: int = 0, **changes) -> VAEOptions:
    """The training options of a scale preset's VAE (its epochs, width, batch size and learning
    rate), with ``changes`` (any :class:`VAEOptions` field) applied."""
    P = preset(scale)
    base = VAEOptions(epochs=P.vae_epochs, width=P.vae_width, seed=seed,
                      batch_size=P.vae_batch_size, lr=P.vae_lr)  # fmt: skip
    return base.replace(**changes)


def preset_vae(scale: str, seed: int = 0, progress: bool = False, data: dict | None = None,
               **changes) -> tuple:  # fmt: skip
    """The dataset of a scale preset and its VAE (:func:`preset_vae_options` with ``changes``),
    trained once and loaded afterwards: ``(data, model, scaler, info)``.
    Notebooks 03-06 and ``trussdesign design`` all use the main 8/32/8 model; notebook 03 also
    trains other ``latent`` splits, the reconstruction weight ``lambda_recon`` = 5 of
    Supplementary Table 3 and the authors' recipe, passing the already loaded ``data`` of the
    same scale and seed so it is not read again."""
    data = truss_dataset(scale, seed, progress=progress) if data is None else data
    options = preset_vae_options(scale, seed, **changes)
    model, scaler, info = cached_vae(data, options, scale, progress=progress)
    return data, model, scaler, info
