"""The truss VAE of each scale preset, trained once (resumably) beside its dataset and loaded
afterwards."""

from __future__ import annotations

from pathlib import Path

from .. import __version__
from ..io.cache import code_version, content_key
from ..ml.train import pick_device
from ..presets import preset
from ..vae.training import KL_WARMUP, LAMBDA_X, VAE_VERSION, train_vae
from .trusses import truss_dataset

__all__ = ["vae_run_dir", "cached_vae", "preset_vae"]


#: the modules whose code a trained VAE depends on (part of its key)
_VAE_CODE = ("trussdesign.vae.model", "trussdesign.vae.training", "trussdesign.ml.train",
             "trussdesign.ml.nn", "trussdesign.ml.data")  # fmt: skip


def vae_run_dir(dataset_folder, latent, preset_name, seed, epochs, width, options,
                device=None) -> Path:  # fmt: skip
    """``<dataset>/models/vae-<key>``, the key a hash of every training option, the device it
    trains on, the package version and the training code."""
    params = {"latent": list(latent), "preset": preset_name, "seed": seed, "epochs": epochs,
              "width": width, "data": str(Path(dataset_folder).name), **options,
              "device": str(pick_device(device))}  # fmt: skip
    version = f"{VAE_VERSION}/{__version__}/{code_version(*_VAE_CODE)}"
    return Path(dataset_folder) / "models" / f"vae-{content_key('vae', params, version)}"


def cached_vae(data: dict, latent=(8, 32, 8), epochs: int = 40, width: float = 1.0,
               seed: int = 0, preset_name: str = "custom", progress: bool = True, device=None,
               lambda_recon: float = 1.0, lambda_x: float = LAMBDA_X, beta_max: float = 1.0,
               patience: int | None = None, batch_size: int = 512, lr: float = 5e-4,
               sigma_x_min: float | None = None, lambda_prop: float = 1.0,
               kl_warmup: float = KL_WARMUP, train_size: int | None = None,
               augment: bool = False) -> tuple:  # fmt: skip
    """:func:`~trussdesign.vae.training.train_vae` in the run folder its options key: a
    finished run is loaded, an interrupted one resumed. Returns ``(model, scaler, info)``.
    ``train_size``: train on a nested subset of the training split (learning curves);
    ``augment``: on the six axis permutations of the trusses."""
    options = dict(lambda_recon=lambda_recon, lambda_x=lambda_x, lambda_prop=lambda_prop,
                   beta_max=beta_max, sigma_x_min=sigma_x_min, kl_warmup=kl_warmup,
                   patience=patience, batch_size=batch_size, lr=lr,
                   train_size=train_size, augment=augment)  # fmt: skip
    run = vae_run_dir(data["folder"], latent, preset_name, seed, epochs, width, options, device)
    return train_vae(data, run, latent, epochs, width, seed, preset_name, progress, device,
                     **options)  # fmt: skip


def preset_vae(scale: str, seed: int = 0, progress: bool = False, latent=(8, 32, 8),
               data: dict | None = None, lambda_recon: float = 1.0) -> tuple:  # fmt: skip
    """The dataset of a scale preset and its VAE (the preset's epochs, width, batch size and
    learning rate), trained once and loaded afterwards: ``(data, model, scaler, info)``.
    Notebooks 03-06 and ``trussdesign design`` all use the main 8/32/8 model; notebook 03 also
    trains other ``latent`` splits and the reconstruction weight ``lambda_recon`` = 5 of
    Supplementary Table 3, passing the already loaded ``data`` of the same scale and seed so it
    is not read again."""
    P = preset(scale)
    data = truss_dataset(scale, seed, progress=progress) if data is None else data
    model, scaler, info = cached_vae(
        data, tuple(latent), P.vae_epochs, P.vae_width, seed, scale, progress=progress,
        batch_size=P.vae_batch_size, lr=P.vae_lr, lambda_recon=lambda_recon,
    )  # fmt: skip
    return data, model, scaler, info
