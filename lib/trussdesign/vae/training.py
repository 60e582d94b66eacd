"""Training the truss VAE (Zheng et al. 2023) on our dataset.

* :func:`dataset_split` - the fixed, seeded train/validation/test split, stored beside the
  dataset (``split.npz``) so every model uses the same test set, never seen in training.
* :func:`vae_loss` - main-text eq. 4 with optional ``lambda_recon`` (Supplementary eq. 10) and the
  cyclical KL weight: adjacency reconstruction as the Bernoulli log-likelihood (binary cross
  entropy on the logits, summed over the 378 entries: the likelihood of 0/1 data, where the
  paper writes a squared error of the sigmoid output), node features as squared error over
  the nodes that carry a strut, weighted by ``lambda_x`` (:data:`LAMBDA_X`), the property loss
  on standardized stiffness, KL of eq. 5.
* :func:`authors_loss` - the loss of the authors' public code (``recipe="authors"``).
* :class:`VAEOptions` - every option of one training, also its cache key.
* :func:`train_vae` - a resumable training run in a given folder (:mod:`trussdesign.ml.train`);
  the per-scale cached model is :func:`trussdesign.pipelines.preset_vae`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, fields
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
from .model import TrussVAE, VAEConfig, build_vae, feature_mask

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
    "VAEOptions",
    "RECIPES",
    "authors_loss",
    "identity_scaler",
    "AUTHORS_STIFFNESS_WEIGHTS",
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


#: the VAE recipes (:class:`VAEOptions`)
RECIPES = ("ours", "authors")

#: the authors' per-component weights of the stiffness loss, in the order of
#: :func:`~trussdesign.core.elasticity.orthotropic_components` (``models/utils.py``: 80 for
#: C1122, C1133, C2233; 30 for the shears; 15 for C1111, C2222, C3333)
AUTHORS_STIFFNESS_WEIGHTS = (15.0, 80.0, 80.0, 15.0, 80.0, 15.0, 30.0, 30.0, 30.0)
#: the authors' loss weights (``fwdTrain/main.py``): node offsets, stiffness
AUTHORS_X_WEIGHT, AUTHORS_C_WEIGHT = 1e2, 1e4


@dataclass(frozen=True)
class VAEOptions:
    """Every option of one VAE training; :meth:`key` is its cache key.

    ``recipe="ours"`` (the default): :class:`~trussdesign.vae.model.TrussVAE` trained by
    :func:`vae_loss` on standardized stiffness with the cyclical KL schedule. ``recipe=
    "authors"``: the authors' public code (:class:`~trussdesign.vae.model.AuthorsTrussVAE`,
    :func:`authors_loss` on raw stiffness, KL weight 1, the learning rate halved every tenth
    of the epochs as their ``StepLR(20, 0.5)`` over 200 epochs); the loss weights of ours
    (``lambda_*``, ``beta_max``, ``sigma_x_min``, ``kl_warmup``) do not apply to it and must
    keep their defaults. Both train on the same fixed split (:func:`dataset_split`), so they
    are scored on the same test set (the authors hold out a random 3%).

    ``train_size`` trains on a seeded subset of that many training records (nested across
    sizes; learning curves); ``augment`` on the six axis permutations of the trusses.
    """

    latent: tuple = (8, 32, 8)
    epochs: int = 40
    width: float = 1.0
    seed: int = 0
    batch_size: int = 512
    lr: float = 5e-4
    recipe: str = "ours"
    lambda_recon: float = 1.0
    lambda_x: float = LAMBDA_X
    lambda_prop: float = 1.0
    beta_max: float = 1.0
    sigma_x_min: float | None = None
    kl_warmup: float = KL_WARMUP
    patience: int | None = None
    train_size: int | None = None
    augment: bool = False

    def __post_init__(self):
        latent = tuple(int(v) for v in self.latent)
        if len(latent) != 3 or min(latent) < 0 or latent[1] < 1:
            raise ValueError(f"latent must be (topo, shared, geom) with shared >= 1, got "
                             f"{self.latent!r}")  # fmt: skip
        object.__setattr__(self, "latent", latent)
        if self.recipe not in RECIPES:
            raise ValueError(f"unknown VAE recipe {self.recipe!r}; expected one of {RECIPES}")
        for name in ("epochs", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)!r}")
        if not self.lr > 0 or not self.width > 0:
            raise ValueError(f"lr and width must be positive, got {self.lr!r}, {self.width!r}")
        if self.recipe == "authors":
            ours = [f.name for f in fields(self) if f.name in _OURS_ONLY
                    and getattr(self, f.name) != f.default]  # fmt: skip
            if ours:
                raise ValueError(f"{', '.join(ours)} of recipe 'ours' do(es) not apply to "
                                 "recipe 'authors' (its loss weights are fixed)")  # fmt: skip

    def replace(self, **changes) -> VAEOptions:
        return dataclasses.replace(self, **changes)

    def key(self) -> dict:
        """The options as a JSON dict (``latent`` a list); ``recipe`` only where it is not
        ``"ours"``, so the keys of the models trained before it stay as they were."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["latent"] = list(self.latent)
        if d["recipe"] == "ours":
            del d["recipe"]
        return d

    def config(self) -> VAEConfig:
        t, s, g = self.latent
        if self.recipe == "authors":
            return VAEConfig.authors(t, s, g, self.width)
        return VAEConfig(topo=t, shared=s, geom=g, width=self.width)


_OURS_ONLY = ("lambda_x", "lambda_prop", "beta_max", "sigma_x_min", "kl_warmup")


def authors_loss(model, batch, epoch=0, lambda_recon: float = 1.0) -> tuple[torch.Tensor, dict]:
    """The authors' training loss (``fwdTrain/main.py``) for one batch, summed over it.

    ``lambda_recon (SE(a) + SE(n_struts) + 100 SE(x)) + KL + 1e4 sum_i w_i SE(S_i)``
    (``lambda_recon`` = 1 in their code; Supplementary eq. 10's weight of the reconstruction
    for the ablation of Supp. Table 2): squared errors
    (``MSELoss(reduction="sum")``) of the sigmoid adjacency, of its per-truss sum (the strut
    count: their ``torch.sum(adj, dim=1)`` of the 378-vector), of the node features and of the
    nine raw stiffness components with :data:`AUTHORS_STIFFNESS_WEIGHTS`; KL weight 1 (their
    cyclical schedule is defined, the loop passes 1.0). ``batch["s"]`` is raw stiffness (the
    identity scaler). The node features of nodes without struts are compared with zero (see
    :class:`~trussdesign.vae.model.AuthorsTrussVAE`). Parts are per truss.
    """
    out = model(batch["a"], batch["x"])
    a = batch["a"]
    p = torch.sigmoid(out["logits"])
    rec_a = ((p - a) ** 2).sum()
    count = ((p.sum(-1) - a.sum(-1)) ** 2).sum()
    rec_x = ((out["features"] - batch["x"] * feature_mask(a)) ** 2).sum()
    w = torch.as_tensor(AUTHORS_STIFFNESS_WEIGHTS, dtype=p.dtype, device=p.device)
    prop = (w * (out["properties"] - batch["s"]) ** 2).sum()
    kl = kl_divergence(out["mu"], out["logvar"]).sum()
    loss = lambda_recon * (rec_a + count + AUTHORS_X_WEIGHT * rec_x) + kl + AUTHORS_C_WEIGHT * prop
    n = len(a)
    parts = {k: float(v.detach()) / n for k, v in (("recon_a", rec_a), ("strut_count", count),
             ("recon_x", rec_x), ("property", prop), ("kl", kl))}  # fmt: skip
    return loss, parts


def identity_scaler(n: int = 9) -> StandardScaler:
    """A fitted ``StandardScaler`` that changes nothing (the authors' raw stiffness)."""
    return scaler_from_dict({"mean": [0.0] * n, "std": [1.0] * n})


def train_vae(data: dict, run_dir, options: VAEOptions = VAEOptions(), preset_name: str = "custom",
              progress: bool = True, device=None) -> tuple:  # fmt: skip
    """Train (or load the finished, or resume the interrupted) VAE of ``options`` in
    ``run_dir``.

    ``data`` is a loaded dataset with its ``folder`` (where the split is kept);
    :func:`trussdesign.pipelines.cached_vae` keys ``run_dir`` by the options
    (:meth:`VAEOptions.key`), the device and the code. The ``model.json`` beside the weights
    records every option. With ``augment`` the stiffness scaler is fitted on all six images so
    that permuting commutes with scaling. The KL schedule is evaluated per batch
    (:class:`VAELoss`).

    Returns ``(model, scaler, info)``; ``info`` has the split, metrics and training history.
    """
    o = options
    folder = Path(data["folder"])
    n = len(data["stiffness"])
    split = dataset_split(folder, n, o.seed)
    if o.train_size is not None:
        split = {**split, "train": nested_subset(split["train"], o.train_size, [o.seed, 13])}
    S_train = data["stiffness"][split["train"]]
    if o.augment:  # one mean and spread per orbit of components (C11/C22/C33, ...)
        S_train = np.concatenate([permute_stiffness(S_train, p) for p in PERMUTATIONS])
    scaler = identity_scaler() if o.recipe == "authors" else fit_standard_scaler(S_train)
    cfg = o.config()
    torch.manual_seed(o.seed)
    model = build_vae(cfg)
    run = Path(run_dir)
    describe = {"config": cfg.to_dict(), "scaler": scaler_to_dict(scaler), "preset": preset_name,
                "version": VAE_VERSION, "dataset": str(folder), **o.key(), "recipe": o.recipe,
                "dataset_manifest_sha256": _sha(folder / "manifest.json")}  # fmt: skip
    done = run / "model.json"
    if done.is_file() and (run / "best.pt").is_file():
        load_weights(model, run / "best.pt")
        info = json.loads(done.read_text())
        hist = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines()]
        return model.eval(), scaler, {"split": split, "run": run, "history": hist, **info}
    train_t = tensors(data, split["train"], scaler)
    val_t = tensors(data, split["val"], scaler)
    tc = TrainConfig(epochs=o.epochs, batch_size=o.batch_size, lr=o.lr, seed=o.seed,
                     device=device, progress=progress, patience=o.patience,
                     lr_step=max(1, o.epochs // 10) if o.recipe == "authors" else None)  # fmt: skip
    n_batches = math.ceil(len(split["train"]) / o.batch_size)
    if o.recipe == "authors":
        loss = VAELoss(n_batches, o.seed, o.augment, loss=authors_loss,
                       lambda_recon=o.lambda_recon)  # fmt: skip
    else:
        loss = VAELoss(n_batches, o.seed, o.augment, epochs=o.epochs, lambda_recon=o.lambda_recon,
                       **{k: getattr(o, k) for k in _OURS_ONLY})  # fmt: skip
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

    def __init__(self, n_batches: int, seed: int = 0, augment: bool = False, loss=None,
                 **loss_kw):  # fmt: skip
        self.n_batches, self.seed, self.augment, self.loss_kw = n_batches, seed, augment, loss_kw
        self.loss = vae_loss if loss is None else loss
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
        return self.loss(model, batch, progress, **self.loss_kw)


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_vae(run_dir) -> tuple[TrussVAE, StandardScaler]:
    """A trained model and its scaler from a run folder (weights loaded safely)."""
    info = json.loads((Path(run_dir) / "model.json").read_text())
    model = build_vae(VAEConfig.from_dict(info["config"]))
    load_weights(model, Path(run_dir) / "best.pt")
    return model.eval(), scaler_from_dict(info["scaler"])
