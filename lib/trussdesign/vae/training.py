"""Training the truss VAE (Zheng et al. 2023) on our dataset.

* :func:`dataset_split` - the fixed, seeded train/validation/test split, stored beside the
  dataset (``split.npz``) so every model uses the same test set, never seen in training.
* :func:`vae_loss` - main-text eq. 4 with optional ``lambda_recon`` (Supplementary eq. 10) and the
  cyclical KL weight: adjacency reconstruction as the Bernoulli log-likelihood (binary cross
  entropy on the logits, summed over the 378 entries: the likelihood of 0/1 data, where the
  paper writes a squared error of the sigmoid output), node features as squared error over
  the nodes that carry a strut, weighted by ``lambda_x`` (:data:`LAMBDA_X`), the property loss
  on standardized stiffness, KL of eq. 5.
* :func:`train_vae` - a resumable training run in a given folder (:mod:`trussdesign.ml.train`);
  the per-scale cached model is :func:`trussdesign.pipelines.preset_vae`.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from sklearn.preprocessing import StandardScaler

from ..io.cache import atomic_path
from ..ml.data import fit_standard_scaler, scaler_from_dict, scaler_to_dict, seeded_split
from ..ml.nn import kl_divergence
from ..ml.scaling import nested_subset
from ..ml.train import TrainConfig, cyclical_beta, fit, load_weights
from ..trusses.octant import FEATURE_INDEX, TRIU
from ..trusses.symmetry import PERMUTATIONS, gather_tables, permute_stiffness
from .model import TrussVAE, VAEConfig, feature_mask

__all__ = [
    "VAE_VERSION",
    "LAMBDA_X",
    "KL_WARMUP",
    "dataset_split",
    "tensors",
    "vae_loss",
    "train_vae",
    "load_vae",
    "VAELoss",
]

VAE_VERSION = "truss-vae-3"  # 3: the KL schedule per batch

#: Weight of the node-feature squared error, i.e. a Gaussian decoder of the node offsets with
#: standard deviation ``sigma_x = 1 / sqrt(2 * LAMBDA_X) = 0.041`` (natural coordinates; the
#: offsets range over [-0.5, 0.5]). The paper's eq. 4 writes unit weight, which is a decoder
#: standard deviation of 0.71, far wider than the offsets themselves (std 0.15 on used nodes):
#: under that likelihood the KL-optimal model ignores the geometry. With sigma_x = 0.041 the
#: geometry is encoded, which the paper's node-position R^2 of 0.999 needs (the README gives
#: the measured effect).
LAMBDA_X = 300.0

#: Fraction of the epochs trained at KL weight 0 before the cyclical schedule starts. The paper
#: (Supplementary Note 3.1) raises beta "using a linear function after 50 epochs" of 200: we
#: read that as a quarter of the run as a plain autoencoder, then the cycles (the README gives
#: the measured effect).
KL_WARMUP = 0.25


def dataset_split(folder, n: int, seed: int = 0, test: int | None = None) -> dict:
    """Train/validation/test indices of an ``n``-record dataset, fixed once per folder.

    Test and validation sets each take ``min(2000, 10%)`` of the records (the paper's test set
    has 2,000 structures).
    """
    path = Path(folder) / "split.npz"
    if path.is_file():
        with np.load(path) as z:
            if int(z["n"]) == n and int(z["seed"]) == seed:
                return {k: z[k] for k in ("train", "val", "test")}
    test = test or max(1, min(2000, n // 10))
    split = seeded_split(n, test, test, [seed, 7])
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, n=n, seed=seed, **split)
    return split


def tensors(data: dict, index, scaler) -> dict:
    """Model inputs of dataset records ``index``: ``a`` (B, 378), ``x`` (B, 27), ``s`` (B, 9)
    stiffness standardized by ``scaler`` (a fitted ``StandardScaler``); float32 tensors."""
    A = data["adjacency"][index]
    off = data["offsets"][index]
    return {
        "a": torch.as_tensor(A[:, TRIU[0], TRIU[1]], dtype=torch.float32),
        "x": torch.as_tensor(off[:, FEATURE_INDEX[:, 0], FEATURE_INDEX[:, 1]], dtype=torch.float32),
        "s": torch.as_tensor(scaler.transform(data["stiffness"][index]), dtype=torch.float32),
    }


def vae_loss(
    model, batch, epoch, epochs=1, cycles=4, lambda_recon=1.0, lambda_prop=1.0, beta_max=1.0,
    lambda_x=LAMBDA_X, sigma_x_min=None, kl_warmup=KL_WARMUP,
) -> tuple[torch.Tensor, dict]:  # fmt: skip
    """Eq. 4 of the paper (Supplementary eq. 10 with ``lambda_recon``) for one batch.

    Adjacency: binary cross entropy summed over the 378 entries. Node features: squared error
    summed over the features of the nodes that carry a strut (the others are undefined; see
    :mod:`trussdesign.vae.model`), times ``lambda_x``; or, with ``sigma_x_min`` set, the negative
    log-likelihood of a *calibrated* Gaussian decoder (Rybkin et al. 2021): per feature the
    variance is the batch's mean squared error, floored at ``sigma_x_min**2``, i.e.
    ``0.5 * err**2 / sigma**2 + log(sigma)``. With a fixed unit-scale squared error, encoding
    the node offsets (std ~0.2 of the half cell) costs about as much KL as it saves; the
    calibrated decoder weighs them by how well they are already reconstructed. An option for
    experiments: at ``default`` scale it did not by itself make the geometry learned.
    """
    out = model(batch["a"], batch["x"])
    rec_a = F.binary_cross_entropy_with_logits(out["logits"], batch["a"], reduction="none")
    rec_a = rec_a.sum(-1).mean()
    mask = feature_mask(batch["a"])
    err2 = (out["features"] - batch["x"]) ** 2 * mask
    if sigma_x_min is None:
        rec_x = err2.sum(-1).mean()
    else:
        var = (err2.detach().sum(0) / mask.sum(0).clamp_min(1.0)).clamp_min(sigma_x_min**2)
        rec_x = ((0.5 * err2 / var + 0.5 * torch.log(var)) * mask).sum(-1).mean()
    prop = ((out["properties"] - batch["s"]) ** 2).sum(-1).mean()
    kl = kl_divergence(out["mu"], out["logvar"]).mean()
    beta = beta_max * cyclical_beta(epoch, epochs, cycles, warmup=kl_warmup)
    beta = beta if model.training else beta_max
    loss = lambda_recon * (rec_a + lambda_x * rec_x) + lambda_prop * prop + beta * kl
    parts = {
        k: float(v.detach())
        for k, v in (("recon_a", rec_a), ("recon_x", rec_x), ("property", prop), ("kl", kl))
    }
    parts["beta"] = beta  # fmt: skip
    return loss, parts


def train_vae(data: dict, run_dir, latent=(8, 32, 8), epochs: int = 40, width: float = 1.0,
              seed: int = 0, preset_name: str = "custom", progress: bool = True,
              device=None, lambda_recon: float = 1.0, lambda_x: float = LAMBDA_X,
              beta_max: float = 1.0, patience: int | None = None, batch_size: int = 512,
              lr: float = 5e-4, sigma_x_min: float | None = None,
              lambda_prop: float = 1.0, kl_warmup: float = KL_WARMUP,
              train_size: int | None = None, augment: bool = False) -> tuple:  # fmt: skip
    """Train (or load the finished, or resume the interrupted) VAE in ``run_dir``.

    ``data`` is a loaded dataset with its ``folder`` (where the split is kept). ``batch_size``
    and ``lr`` default to the paper's 512 and 5e-4; :func:`trussdesign.pipelines.preset_vae`
    passes the preset's and keys ``run_dir`` by every option
    (:func:`trussdesign.pipelines.vae.vae_run_dir`).
    The ``model.json`` beside the weights records every option. ``train_size`` trains on a
    seeded subset of that many training records (:func:`~trussdesign.ml.scaling.nested_subset`,
    nested across sizes; validation and test sets unchanged), for learning curves.
    ``augment``: train on the six axis permutations of the trusses (:class:`VAELoss`), with a
    stiffness scaler fitted on all six images so that permuting commutes with scaling. The KL
    schedule is evaluated per batch (:class:`VAELoss`).

    Returns ``(model, scaler, info)``; ``info`` has the split, metrics and training history.
    """
    folder = Path(data["folder"])
    n = len(data["stiffness"])
    split = dataset_split(folder, n, seed)
    if train_size is not None:
        split = {**split, "train": nested_subset(split["train"], train_size, [seed, 13])}
    S_train = data["stiffness"][split["train"]]
    if augment:  # one mean and spread per orbit of components (C11/C22/C33, ...)
        S_train = np.concatenate([permute_stiffness(S_train, p) for p in PERMUTATIONS])
    scaler = fit_standard_scaler(S_train)
    cfg = VAEConfig(topo=latent[0], shared=latent[1], geom=latent[2], width=width)
    torch.manual_seed(seed)
    model = TrussVAE(cfg)
    loss_kw = dict(lambda_recon=lambda_recon, lambda_x=lambda_x, lambda_prop=lambda_prop,
                   beta_max=beta_max, sigma_x_min=sigma_x_min, kl_warmup=kl_warmup)  # fmt: skip
    weights = {**loss_kw, "patience": patience, "batch_size": batch_size, "lr": lr,
               "train_size": train_size, "augment": augment}  # fmt: skip
    run = Path(run_dir)
    describe = {"config": cfg.to_dict(), "scaler": scaler_to_dict(scaler), "preset": preset_name,
                "seed": seed, "version": VAE_VERSION, "dataset": str(folder), **weights,
                "dataset_manifest_sha256": _sha(folder / "manifest.json")}  # fmt: skip
    done = run / "model.json"
    if done.is_file() and (run / "best.pt").is_file():
        load_weights(model, run / "best.pt")
        info = json.loads(done.read_text())
        hist = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
        return model.eval(), scaler, {"split": split, "run": run, "history": hist, **info}
    train_t = tensors(data, split["train"], scaler)
    val_t = tensors(data, split["val"], scaler)
    tc = TrainConfig(epochs=epochs, batch_size=batch_size, lr=lr, seed=seed, device=device,
                     progress=progress, patience=patience)  # fmt: skip

    n_batches = math.ceil(len(split["train"]) / batch_size)
    loss = VAELoss(n_batches, seed, augment, epochs=epochs, **loss_kw)

    res = fit(model, loss, train_t, val_t, tc, run, describe)
    return model.eval(), scaler, {"split": split, "run": run, **res, **describe}


class VAELoss:
    """:func:`vae_loss` per training batch, with the KL schedule evaluated at the batch's
    fractional epoch (``epoch + b / n_batches``; :func:`~trussdesign.ml.train.cyclical_beta`),
    so that short trainings anneal as long ones do.

    With ``augment``, each training record is mapped by a random axis permutation
    (:mod:`trussdesign.trusses.symmetry`): adjacency, node features and standardized stiffness
    gathered alike. The FE labels are exactly invariant under these maps, so this is data (up
    to six trusses per record), not regularization; it needs a stiffness scaler fitted on all
    six images. The draws come from a generator seeded by ``(seed, epoch)``, so a resumed run
    repeats them. Validation batches are left alone (and scored at the full KL weight).
    """

    def __init__(self, n_batches: int, seed: int = 0, augment: bool = False, **loss_kw):
        self.n_batches, self.seed, self.augment, self.loss_kw = n_batches, seed, augment, loss_kw
        self.tables = {k: torch.as_tensor(v) for k, v in gather_tables().items()} if augment else {}
        self._epoch, self._count, self._gen = None, 0, None

    def __call__(self, model, batch, epoch):
        progress = epoch
        if model.training:
            if epoch != self._epoch:
                self._epoch, self._count = epoch, 0
                self._gen = torch.Generator().manual_seed(self.seed * 100_003 + epoch)
            progress = epoch + self._count / self.n_batches
            self._count += 1
            if self.augment:
                g = torch.randint(0, len(PERMUTATIONS), (len(batch["a"]),), generator=self._gen)
                batch = {k: torch.gather(v, 1, self.tables[k][g].to(v.device))
                         if k in self.tables else v for k, v in batch.items()}  # fmt: skip
        return vae_loss(model, batch, progress, **self.loss_kw)


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_vae(run_dir) -> tuple[TrussVAE, StandardScaler]:
    """A trained model and its scaler from a run folder (weights loaded safely)."""
    info = json.loads((Path(run_dir) / "model.json").read_text())
    model = TrussVAE(VAEConfig.from_dict(info["config"]))
    load_weights(model, Path(run_dir) / "best.pt")
    return model.eval(), scaler_from_dict(info["scaler"])
