"""Learning curves of the truss VAE and of the Deep-DRAM forward model and CVAE (notebook 11).

Each point is one model, trained once (cached and resumable like every model of the project)
and evaluated on the same held-out records as at every other point, with its evaluation kept
beside its weights (``scaling*.json``), so a finished curve is read back in seconds.

Truss VAE (:func:`vae_point`): the preset's model (width, batch, learning rate, loss weights)
on a nested subset of the preset's training split (:func:`~trussdesign.ml.scaling.
nested_subset`) for a fixed number of optimizer steps, so that the data and the optimization
are varied one at a time. The number of epochs is what makes that many steps
(:func:`~trussdesign.ml.scaling.epochs_for_steps`); the cyclical KL schedule is laid over
those epochs, as in every training.

Deep-DRAM (:func:`forward_point`, :func:`cvae_point`): the forward model of notebook 08 (the
D4-symmetric augmentation, learning rate 1e-3) on a nested subset of the unit cells' training
split. A longer training of the same size continues the shorter one (the forward model's loss
has no epoch-dependent schedule, and a resumed run equals an uninterrupted one), so the
epoch curve costs one training of its largest epoch count. The CVAE of each size is trained
with the forward model of that size and judged on held-out balanced cells: the best of 100
designs per target by the forward model (the paper's metric) and by FE.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..io.cache import atomic_write_json
from ..ml.metrics import regression_metrics
from ..ml.scaling import epochs_for_steps
from ..presets import preset
from .artifacts import artifact_folder
from .deepdram import _version as _model_version
from .vae import cached_vae, preset_vae_options

__all__ = [
    "SCALING_VERSION",
    "VAE_METRICS",
    "FORWARD_METRICS",
    "CVAE_METRICS",
    "vae_point",
    "vae_curves",
    "deepdram_root",
    "forward_point",
    "ForwardCurves",
    "forward_curves",
    "cvae_point",
    "balanced_test_r2",
    "train_seconds_total",
]

SCALING_VERSION = "scaling-1"

#: the learning curves' metrics: key of a point's row -> (label, key of the paper's value in
#: :data:`trussdesign.ledger.PAPER` or None where the paper has none)
VAE_METRICS = {
    "r2_stiffness_min": ("stiffness $R^2$ (smallest of 9)", "zheng2023.r2_stiffness_min"),
    "link_accuracy": ("link accuracy (strut pairs)", None),
    "r2_offsets": ("free-offset $R^2$", None),
    "validity_connected": ("prior validity (one component)", "zheng2023.validity"),
    "validity_raw": ("prior validity (every constraint)", None),
}
FORWARD_METRICS = {
    "r2_moduli": ("forward $R^2$, moduli", "pahlavani2023.forward_r2_moduli"),
    "r2_poisson": ("forward $R^2$, Poisson's ratios", "pahlavani2023.forward_r2_poisson"),
    "r2_overall": ("forward $R^2$, overall", "pahlavani2023.forward_r2_overall"),
}
CVAE_METRICS = {
    "r2_best_of_100": ("CVAE best of 100 $R^2$", "pahlavani2023.cvae_r2_best_of_100"),
    "r2_best_of_100_fe": ("CVAE best of 100, by FE", "pahlavani2023.cvae_r2_best_of_100"),
}


def _cached(path: Path, compute) -> dict:
    if path.is_file():
        return json.loads(path.read_text())
    row = compute()
    atomic_write_json(path, row)
    return row


def vae_point(data: dict, n_train: int, steps: int, scale: str, seed: int = 0,
              progress: bool = False, augment: bool = False) -> dict:  # fmt: skip
    """The preset's 8/32/8 VAE trained on ``n_train`` records of the training split for at
    least ``steps`` optimizer steps, evaluated on the test split
    (:func:`~trussdesign.vae.evaluate.evaluate_vae`, ``scaling_vae_prior`` prior samples);
    ``augment``: on the six axis permutations of the trusses (the same steps, so the same
    cost; :class:`~trussdesign.vae.training.VAELoss`).

    Returns a dict: ``n_train``, ``steps`` (made), ``epochs``, ``r2_stiffness`` (mean of the
    nine), ``r2_stiffness_min``, ``link_accuracy`` (over strut pairs), ``link_accuracy_all``,
    ``r2_offsets`` (mean of the three axes), ``validity_connected`` (the paper's measure),
    ``validity_raw``, ``validity_repaired``,
    ``train_seconds``.
    """
    from ..vae.evaluate import evaluate_vae

    P = preset(scale)
    epochs = epochs_for_steps(steps, n_train, P.vae_batch_size)
    options = preset_vae_options(scale, seed, epochs=epochs, train_size=n_train, augment=augment)
    model, scaler, info = cached_vae(data, options, f"{scale}-scaling", progress=progress)

    def evaluate():
        ev = evaluate_vae(model, scaler, data, info["split"]["test"], P.scaling_vae_prior, seed,
                          train_index=info["split"]["train"])  # fmt: skip
        return {
            "n_train": int(n_train),
            "augment": bool(augment),
            "steps": int(epochs * math.ceil(n_train / P.vae_batch_size)),
            "epochs": int(epochs),
            "r2_stiffness": float(np.mean(ev["r2_stiffness"])),
            "r2_stiffness_min": float(np.min(ev["r2_stiffness"])),
            "link_accuracy": ev["adjacency_accuracy_strut_pairs"],
            "link_accuracy_all": ev["adjacency_accuracy_all_pairs"],
            "r2_offsets": float(np.mean(ev["r2_offsets"])),
            "validity_connected": ev["validity_connected"],
            "validity_raw": ev["validity_raw"],
            "validity_repaired": ev["validity_repaired"],
            "train_seconds": info["metrics"]["wall_seconds"],
        }

    return _cached(Path(info["run"]) / f"scaling-{SCALING_VERSION}.json", evaluate)


def vae_curves(data: dict, scale: str, seed: int = 0) -> tuple[list, list, list, int]:
    """The truss VAE's learning curves of a preset: ``(by_size, by_steps, augmented,
    n_full)``.

    ``by_size``: :func:`vae_point` on nested subsets of the training split of sizes
    ``scaling_vae_sizes`` at ``scaling_vae_steps``; ``by_steps``: on the whole split
    (``n_full`` records) at each of ``scaling_vae_step_list``; ``augmented``: the sizes
    ``scaling_vae_augment_sizes`` with the six axis permutations at ``scaling_vae_steps``. A
    size beyond the split is the whole split (the same model as the step curve's point at
    those steps: trained once).
    """
    from ..vae.training import dataset_split

    P = preset(scale)
    n_full = len(dataset_split(data["folder"], len(data["stiffness"]), seed)["train"])

    def sizes(ns):
        return sorted({min(n, n_full) for n in ns})

    by_size = [vae_point(data, n, P.scaling_vae_steps, scale, seed)
               for n in sizes(P.scaling_vae_sizes)]  # fmt: skip
    by_steps = [vae_point(data, n_full, s, scale, seed) for s in P.scaling_vae_step_list]
    augmented = [vae_point(data, n, P.scaling_vae_steps, scale, seed, augment=True)
                 for n in sizes(P.scaling_vae_augment_sizes)]  # fmt: skip
    return by_size, by_steps, augmented, n_full


def deepdram_root(scale: str, cells: dict, seed: int = 0, readout: str = "paper") -> Path:
    """Where the Deep-DRAM learning-curve models of a preset's unit cells live
    (``data/<scale>/scaling/``, keyed by the cells' folder, the seed, the read-out, the
    preset's CVAE learning rate and the models' code)."""
    params = {"cells": Path(cells["folder"]).name, "seed": seed, "readout": readout,
              "cvae_lr": preset(scale).cvae_lr}  # fmt: skip
    return artifact_folder(scale, "scaling", "deepdram", params, _model_version(SCALING_VERSION))


def forward_point(cells: dict, n_train: int, epochs: int, root, seed: int = 0,
                  readout: str = "paper", progress: bool = False) -> tuple:  # fmt: skip
    """The forward model on ``n_train`` training cells after ``epochs`` epochs, in
    ``root/forward-<n_train>``: a later call with more epochs continues the same training, so
    call a size's epochs in ascending order. The model selected at ``epochs`` (best validation
    loss so far) is kept as ``best-e<epochs>.pt`` and its evaluation beside it, so both come
    back unchanged after the training has gone further.

    Returns ``(row, model, scaler)``; ``row``: ``n_train``, ``epochs``, ``best_epoch``, ``r2``
    (E11, E22, nu12, nu21 on the test split of all cells), ``r2_overall``, ``r2_moduli`` and
    ``r2_poisson`` (means of the pairs), ``train_seconds``.

    Raises
    ------
    RuntimeError
        the training has gone past ``epochs`` without keeping that epoch's model (epochs
        asked out of order, or the files deleted): the folder must be deleted to retrain.
    """
    from ..deepdram.training import train_forward
    from ..ml.train import load_weights, save_weights

    run = Path(root) / f"forward-{n_train}"
    cache, snapshot = run / f"scaling-e{epochs}.json", run / f"best-e{epochs}.pt"
    log = run / "metrics.jsonl"
    done = len(log.read_text().splitlines()) if log.is_file() else 0
    if done > epochs and not (cache.is_file() and snapshot.is_file()):
        raise RuntimeError(f"{run} has trained {done} epochs and kept no model at epoch "
                           f"{epochs} (ask a size's epochs in ascending order); delete the "
                           "folder to retrain")  # fmt: skip
    model, scaler, info = train_forward(
        cells["all"], run, epochs=epochs, seed=seed, lr=1e-3, augment=True, readout=readout,
        progress=progress, train_size=n_train,
    )  # fmt: skip
    if snapshot.is_file():
        load_weights(model, snapshot)
    else:  # the training stands at ``epochs`` now
        save_weights(model, snapshot)

    def evaluate():
        r2 = info["test"]["r2"]
        return {
            "n_train": int(n_train),
            "epochs": int(epochs),
            "best_epoch": int(info["metrics"]["best_epoch"]),
            "r2": [float(v) for v in r2],
            "r2_overall": float(info["test"]["r2_overall"]),
            "r2_moduli": float(np.mean(r2[:2])),
            "r2_poisson": float(np.mean(r2[2:])),
            "train_seconds": info["metrics"]["wall_seconds"],
        }

    return _cached(cache, evaluate), model, scaler


@dataclass
class ForwardCurves:
    """The forward model's learning curves (:func:`forward_curves`).

    Attributes
    ----------
    by_size : list of dict
        :func:`forward_point` rows of each ``scaling_cells`` size at ``scaling_forward_epochs``.
    by_epochs : list of dict
        The largest size's rows at each of ``scaling_epoch_list``.
    models : dict
        size -> ``(model, scaler)`` at ``scaling_forward_epochs`` (the CVAE's forward model).
    at_epochs : dict
        epochs -> ``(row, model, scaler)`` of the largest size, along its one training.
    """

    by_size: list
    by_epochs: list
    models: dict
    at_epochs: dict

    @property
    def n_max(self) -> int:
        """The largest training-set size (the epoch curve's)."""
        return max(r["n_train"] for r in self.by_size)


def forward_curves(cells: dict, root, scale: str, seed: int = 0) -> ForwardCurves:
    """The forward model on nested subsets of the training cells (``scaling_cells``) at
    ``scaling_forward_epochs``, and the largest subset along ``scaling_epoch_list``: one
    training of that size, continued through the epoch counts in ascending order."""
    P = preset(scale)
    n_max = max(P.scaling_cells)
    chain = sorted({*P.scaling_epoch_list, P.scaling_forward_epochs})
    at_epochs = {e: forward_point(cells, n_max, e, root, seed) for e in chain}
    by_size, models = [], {}
    for n in P.scaling_cells:
        if n == n_max:
            row, *model = at_epochs[P.scaling_forward_epochs]
        else:
            row, *model = forward_point(cells, n, P.scaling_forward_epochs, root, seed)
        by_size.append(row)
        models[n] = tuple(model)
    by_epochs = [at_epochs[e][0] for e in P.scaling_epoch_list]
    return ForwardCurves(by_size, by_epochs, models, at_epochs)


def cvae_point(cells: dict, forward, scaler, n_train: int, epochs: int, root, scale: str,
               seed: int = 0, progress: bool = False) -> dict:  # fmt: skip
    """The CVAE on ``n_train`` training cells with the frozen ``forward`` model of the same
    size, in ``root/cvae-<n_train>-e<epochs>``, judged on the first ``scaling_cvae_targets``
    balanced cells of the test split: 100 designs per target, the best by the forward model.

    Returns a dict: ``n_train``, ``epochs``, ``r2_best_of_100`` (target against the forward
    model's prediction of the chosen design, the paper's metric), ``r2_best_of_100_fe``
    (target against the chosen design's FE; both None when fewer than two targets got a
    valid design), ``targets_with_design``, ``valid_fraction``, ``targets``,
    ``train_seconds``.
    """
    from ..deepdram.training import best_of, generate, train_cvae
    from ..networks.specimen import PROPERTY_NAMES, unit_cell_properties

    P = preset(scale)
    run = Path(root) / f"cvae-{n_train}-e{epochs}"
    cvae, info = train_cvae(cells["all"], forward, scaler, run, epochs=epochs, seed=seed,
                            lr=P.cvae_lr, progress=progress, train_size=n_train)  # fmt: skip

    def evaluate():
        test = np.isin(cells["balanced_index"], info["split"]["test"])
        index = np.flatnonzero(test)[: P.scaling_cvae_targets]
        bal = cells["balanced"]
        targets = np.column_stack([bal[k][index] for k in PROPERTY_NAMES])
        designs, valid = generate(cvae, scaler, targets, 100, seed=seed)
        best, pred, mse = best_of(forward, scaler, targets, designs, valid)
        ok = np.isfinite(mse)
        r2 = r2_fe = None  # no valid design for any target: undefined, not zero
        if ok.sum() >= 2:
            fe = unit_cell_properties(best[ok])
            fe = np.column_stack([fe[k] for k in PROPERTY_NAMES])
            r2 = float(regression_metrics(targets[ok], pred[ok])["r2_overall"])
            r2_fe = float(regression_metrics(targets[ok], fe)["r2_overall"])
        return {
            "n_train": int(n_train),
            "epochs": int(epochs),
            "r2_best_of_100": r2,
            "r2_best_of_100_fe": r2_fe,
            "targets_with_design": int(ok.sum()),
            "valid_fraction": float(valid.mean()),
            "targets": int(len(targets)),
            "train_seconds": info["metrics"]["wall_seconds"],
        }

    return _cached(run / f"scaling-{SCALING_VERSION}.json", evaluate)


def balanced_test_r2(cells: dict, model, scaler, seed: int = 0) -> tuple[np.ndarray, int]:
    """The forward model's R^2 (E11, E22, nu12, nu21) on the balanced cells in the test
    split of all cells (the paper's test set is drawn from its balanced, flattened
    distribution): ``(r2 (4,), number of those cells)``."""
    from ..deepdram.training import predict
    from ..deepdram.training import split as forward_split
    from ..networks.specimen import PROPERTY_NAMES

    test = forward_split(len(cells["all"]["design"]), seed)["test"]
    index = cells["balanced_index"][np.isin(cells["balanced_index"], test)]
    truth = np.column_stack([cells["all"][k][index] for k in PROPERTY_NAMES])
    pred = predict(model, scaler, cells["all"]["design"][index])
    return regression_metrics(truth, pred)["r2"], int(len(index))


def train_seconds_total(vae_rows, forward: ForwardCurves, cvae_rows) -> float:
    """What the learning curves cost to train (s): each distinct VAE point once (a size
    capped at the split is the step curve's point), the forward models
    (:meth:`ForwardCurves.train_seconds`) and the CVAEs; each point keeps its own wall time,
    so a rerun that loads them reports the same total."""
    vae = {(r["n_train"], r["steps"], r["augment"]): r for r in vae_rows}
    smaller = [r for r in forward.by_size if r["n_train"] != forward.n_max]
    chain = forward.at_epochs[max(forward.at_epochs)][0]["train_seconds"]
    return float(sum(r["train_seconds"] for r in [*vae.values(), *smaller, *cvae_rows]) + chain)
