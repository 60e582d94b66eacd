"""The truss VAE of each scale preset, trained once (resumably) beside its dataset and loaded
afterwards."""

from __future__ import annotations

from pathlib import Path

from .. import __version__
from ..io.cache import code_version, content_key
from ..ml.train import pick_device
from ..presets import preset
from ..vae.training import VAE_VERSION, VAEOptions, train_vae
from .trusses import dataset_folder, truss_dataset

__all__ = [
    "vae_run_dir",
    "cached_vae",
    "preset_vae",
    "preset_vae_options",
    "recipe_study",
    "STUDY_DATA",
]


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


def cached_vae(data: dict, options: VAEOptions | None = None, preset_name: str = "custom",
               progress: bool = True, device=None) -> tuple:  # fmt: skip
    """:func:`~trussdesign.vae.training.train_vae` in the run folder its options key: a
    finished run is loaded, an interrupted one resumed (``options`` default
    :class:`VAEOptions`). Returns ``(model, scaler, info)``."""
    options = VAEOptions() if options is None else options
    run = vae_run_dir(data["folder"], options, preset_name, device)
    return train_vae(data, run, options, preset_name, progress, device)


def preset_vae_options(scale: str, seed: int = 0, **changes) -> VAEOptions:
    """The training options of a scale preset's VAE (its epochs, width, batch size, learning
    rate and recipe), with ``changes`` (any :class:`VAEOptions` field) applied."""
    P = preset(scale)
    base = VAEOptions(epochs=P.vae_epochs, width=P.vae_width, seed=seed,
                      batch_size=P.vae_batch_size, lr=P.vae_lr, recipe=P.vae_recipe)  # fmt: skip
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


#: the data of the recipe study (:func:`recipe_study`): name -> (generator, mirror_struts)
STUDY_DATA = {"paper-text, merged": ("paper", "merged"), "authors, doubled": ("authors", "doubled")}


#: the inverse-design targets of the recipe study (Fig. 4)
STUDY_TARGETS = ("maximize-E22", "minimize-nu21", "maximize-KV/GV")


def recipe_study(scale: str, seed: int = 0, progress: bool = False, data: dict | None = None,
                 n_prior: int | None = None, design: bool = False,
                 design_seeds=None) -> list[dict]:  # fmt: skip
    """The four combinations of data (:data:`STUDY_DATA`: our paper-text generator with the
    merged strut count, the authors' scheme with the doubled count) and recipe (ours, the
    authors'), each trained at the preset's size (cached) and scored on its own test split
    with the paper's metrics: links correct (all pairs), node-position and stiffness R^2,
    validity by the paper's measure (one connected component) and ours, and the training
    extremes of its data (:func:`~trussdesign.trusses.population.extremes`). ``data`` may be
    an already loaded dataset of the scale and seed: it is used for the combination it
    belongs to (by its folder) instead of being read again.

    With ``design``, each model also runs the inverse design of Fig. 4 for
    :data:`STUDY_TARGETS` at the preset's settings (:func:`~trussdesign.vae.inverse.
    inverse_design`: gradient search, FE check, FE-guided refinement), once per search seed of
    ``design_seeds`` (default: ``seed`` alone): one search's best design varies with its seed
    (the designs study), so several seeds score a model's designs, not one search's luck.

    Returns one dict per combination: ``data``, ``recipe``, ``n_train``, ``metrics`` (the
    scalar outputs of :func:`~trussdesign.vae.evaluate.evaluate_vae`), ``extremes``,
    ``train_seconds`` and, with ``design``, ``design`` (target -> the first seed's best
    design: its FE value, its percent beyond the training extreme, the training extreme; None
    where no valid design), ``design_seeds`` and ``design_by_seed`` (target -> the best FE
    value of each seed's search, None where it found no valid design).
    """
    from ..trusses.population import extremes
    from ..vae.decode import data_conventions
    from ..vae.evaluate import evaluate_vae
    from ..vae.inverse import inverse_design

    P = preset(scale)
    n_prior = P.vae_prior_samples if n_prior is None else n_prior
    rows = []
    for name, (generator, mirror_struts) in STUDY_DATA.items():
        folder = dataset_folder(scale, seed, generator, mirror_struts)
        if data is not None and Path(data["folder"]) == folder:
            d = data
        else:
            d = truss_dataset(scale, seed, progress, generator, mirror_struts)
        for recipe in ("ours", "authors"):
            _, model, scaler, info = preset_vae(scale, seed, progress, data=d, recipe=recipe)
            split = info["split"]
            ev = evaluate_vae(model, scaler, d, split["test"], n_prior, seed,
                              train_index=split["train"])  # fmt: skip
            row = {
                "data": name, "recipe": recipe, "n_train": int(len(split["train"])),
                "metrics": {k: v for k, v in ev.items() if not hasattr(v, "shape")},
                "extremes": extremes(d, split["train"]),
                "train_seconds": float(info["metrics"]["wall_seconds"]),
                # the rules and strut count the samples and designs are judged by: the data's
                "conventions": data_conventions(d),
            }  # fmt: skip
            if design:
                seeds = [seed] if design_seeds is None else [int(x) for x in design_seeds]
                row["design"], row["design_seeds"], row["design_by_seed"] = {}, seeds, {}
                for target in STUDY_TARGETS:
                    best = []
                    for s_ in seeds:
                        res = inverse_design(
                            model, scaler, d, target, split["train"], n_init=P.design_init,
                            steps=P.design_steps, refine_rounds=P.design_refine_rounds, seed=s_,
                        )  # fmt: skip
                        s = res.summary()
                        best.append(s["best_fe"])
                        if s_ == seeds[0]:
                            keep = ("best_fe", "best_improvement_percent", "training_extreme")
                            row["design"][target] = {k: s[k] for k in keep}
                    row["design_by_seed"][target] = best
            rows.append(row)
    return rows
