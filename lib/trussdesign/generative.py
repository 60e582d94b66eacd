"""Training and evaluating the truss VAE (Zheng et al. 2023) on our dataset.

* :func:`dataset_split` - the fixed, seeded train/validation/test split, stored beside the
  dataset (``split.npz``) so every model uses the same test set, never seen in training.
* :func:`vae_loss` - main-text eq. 4 with optional ``lambda_recon`` (Supplementary eq. 10) and the
  cyclical KL weight: adjacency reconstruction as the Bernoulli log-likelihood (binary cross
  entropy on the logits, summed over the 378 entries: the likelihood of 0/1 data, where the
  paper writes a squared error of the sigmoid output), node features as squared error over
  the nodes that carry a strut, weighted by ``lambda_x`` (:data:`LAMBDA_X`), the property loss
  on standardized stiffness, KL of eq. 5.
* :func:`train_vae` - a cached, resumable training run (:mod:`trussdesign.train`).
* :func:`evaluate_vae` - topology accuracy (all pairs and pairs that are a strut in truth or
  reconstruction), node-position R^2 (the paper's metric; dominated by the fixed nominal
  coordinates, so also the R^2 of the free offsets alone), stiffness R^2, validity of prior
  samples (raw and after :func:`repair`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from .cache import atomic_path, content_key
from .models.vae import PropertyScaler, TrussVAE, VAEConfig, feature_mask, kl_divergence
from .train import TrainConfig, cyclical_beta, fit, load_weights
from .truss.octant import (
    FEATURE_INDEX,
    FREE,
    MAX_STRUT_LENGTH,
    NODES,
    TRIU,
    Truss,
    features_to_offsets,
)

__all__ = [
    "VAE_VERSION",
    "LAMBDA_X",
    "KL_WARMUP",
    "dataset_split",
    "tensors",
    "vae_loss",
    "train_vae",
    "load_vae",
    "decode",
    "decode_trusses",
    "repair",
    "evaluate_vae",
    "r2_score",
    "neighbourhood",
    "prior_samples",
    "preset_vae",
]

VAE_VERSION = "truss-vae-2"

#: Weight of the node-feature squared error, i.e. a Gaussian decoder of the node offsets with
#: standard deviation ``sigma_x = 1 / sqrt(2 * LAMBDA_X) = 0.041`` (natural coordinates; the
#: offsets range over [-0.5, 0.5]). The paper's eq. 4 writes unit weight, which is a decoder
#: standard deviation of 0.71, far wider than the offsets themselves (std 0.15 on used nodes):
#: under that likelihood the KL-optimal model ignores the geometry (free-offset R^2 0.00 at
#: ``default``). With sigma_x = 0.041 the geometry is encoded (R^2 0.52 on 20,000 trusses at
#: the paper's batch and learning rate, link accuracy and raw validity unchanged; 0.80 with the
#: ``default`` preset); the paper's node-position R^2 of 0.999 needs it.
LAMBDA_X = 300.0

#: Fraction of the epochs trained at KL weight 0 before the cyclical schedule starts. The paper
#: (Supplementary Note 3.1) raises beta "using a linear function after 50 epochs" of 200: we
#: read that as a quarter of the run as a plain autoencoder, then the cycles. Measured on
#: 20,000 trusses (40 epochs, batch 128): strut-pair accuracy 69.9 -> 71.1%, raw validity
#: 23 -> 29%.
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
    perm = np.random.default_rng([seed, 7]).permutation(n)
    split = {"test": np.sort(perm[:test]), "val": np.sort(perm[test : 2 * test]),
             "train": np.sort(perm[2 * test :])}  # fmt: skip
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            np.savez(fh, n=n, seed=seed, **split)
    return split


def tensors(data: dict, index, scaler: PropertyScaler) -> dict:
    """Model inputs of dataset records: ``a`` (378), ``x`` (27), ``s`` (9, scaled)."""
    A = data["adjacency"][index]
    off = data["offsets"][index]
    return {
        "a": torch.as_tensor(A[:, TRIU[0], TRIU[1]], dtype=torch.float32),
        "x": torch.as_tensor(off[:, FEATURE_INDEX[:, 0], FEATURE_INDEX[:, 1]], dtype=torch.float32),
        "s": torch.as_tensor(scaler.transform(data["stiffness"][index]), dtype=torch.float32),
    }


def vae_loss(model, batch, epoch, epochs=1, cycles=4, lambda_recon=1.0, lambda_prop=1.0,
             beta_max=1.0, lambda_x=LAMBDA_X, sigma_x_min=None, kl_warmup=KL_WARMUP):  # fmt: skip
    """Eq. 4 of the paper (Supplementary eq. 10 with ``lambda_recon``) for one batch.

    Adjacency: binary cross entropy summed over the 378 entries. Node features: squared error
    summed over the features of the nodes that carry a strut (the others are undefined; see
    :mod:`trussdesign.models.vae`), times ``lambda_x``; or, with ``sigma_x_min`` set, the negative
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


def _run_dir(dataset_folder, latent, preset_name, seed, epochs, width, weights):
    params = {"latent": list(latent), "preset": preset_name, "seed": seed, "epochs": epochs,
              "width": width, "data": str(Path(dataset_folder).name), **weights}  # fmt: skip
    return Path(dataset_folder) / "models" / f"vae-{content_key('vae', params, VAE_VERSION)}"


def train_vae(data: dict, latent=(8, 32, 8), epochs: int = 40, width: float = 1.0,
              seed: int = 0, preset_name: str = "custom", progress: bool = True,
              device=None, lambda_recon: float = 1.0, lambda_x: float = LAMBDA_X,
              beta_max: float = 1.0, patience: int | None = None, batch_size: int = 512,
              lr: float = 5e-4, sigma_x_min: float | None = None,
              lambda_prop: float = 1.0, kl_warmup: float = KL_WARMUP):  # fmt: skip
    """Train (or load the finished, or resume the interrupted) VAE on a loaded dataset.

    ``batch_size`` and ``lr`` default to the paper's 512 and 5e-4; :func:`preset_vae` passes
    the preset's. Every option enters the cache key and the ``model.json`` beside the weights.

    Returns ``(model, scaler, info)``; ``info`` has the split, metrics and training history.
    """
    folder = Path(data["folder"])
    n = len(data["stiffness"])
    split = dataset_split(folder, n, seed)
    scaler = PropertyScaler.fit(data["stiffness"][split["train"]])
    cfg = VAEConfig(topo=latent[0], shared=latent[1], geom=latent[2], width=width)
    torch.manual_seed(seed)
    model = TrussVAE(cfg)
    loss_kw = dict(lambda_recon=lambda_recon, lambda_x=lambda_x, lambda_prop=lambda_prop,
                   beta_max=beta_max, sigma_x_min=sigma_x_min, kl_warmup=kl_warmup)  # fmt: skip
    weights = {**loss_kw, "patience": patience, "batch_size": batch_size, "lr": lr}
    run = _run_dir(folder, latent, preset_name, seed, epochs, width, weights)
    describe = {"config": cfg.to_dict(), "scaler": scaler.to_dict(), "preset": preset_name,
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

    def loss(m, b, e):
        return vae_loss(m, b, e, epochs=epochs, **loss_kw)

    res = fit(model, loss, train_t, val_t, tc, run, describe)
    return model.eval(), scaler, {"split": split, "run": run, **res, **describe}


def _sha(path):
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_vae(run_dir):
    """A trained model and its scaler from a run folder (weights loaded safely)."""
    info = json.loads((Path(run_dir) / "model.json").read_text())
    model = TrussVAE(VAEConfig.from_dict(info["config"]))
    load_weights(model, Path(run_dir) / "best.pt")
    return model.eval(), PropertyScaler.from_dict(info["scaler"])


@torch.no_grad()
def decode(model, z, threshold: float = 0.5):
    """Latent points (B, d) -> adjacency probabilities (B, 378) and node features (B, 27)."""
    z = torch.as_tensor(z, dtype=torch.float32)
    logits, feats = model.decode(z)
    return torch.sigmoid(logits).numpy(), feats.numpy()


def decode_trusses(model, z, threshold: float = 0.5) -> list[Truss]:
    """Decoded trusses (adjacency thresholded at ``threshold``; diagonal ignored)."""
    p, x = decode(model, z)
    return [Truss.from_vectors(pi, xi, threshold) for pi, xi in zip(p, x, strict=True)]


def repair(t: Truss) -> Truss | None:
    """Light post-processing: drop struts longer than ``sqrt(3)/2`` (the design space's length
    limit, broken when decoded offsets stretch a decoded strut), then keep the largest connected
    component and drop dangling struts (nodes with fewer than two struts in the mirrored
    lattice), repeatedly; None if nothing is left."""
    from scipy.sparse.csgraph import connected_components

    A = t.adjacency.astype(np.int8).copy()
    e = t.edges
    long = np.linalg.norm(t.positions[e[:, 1]] - t.positions[e[:, 0]], axis=1) > MAX_STRUT_LENGTH
    A[e[long, 0], e[long, 1]] = A[e[long, 1], e[long, 0]] = 0
    for _ in range(30):
        cur = Truss(A, t.offsets)
        used = np.flatnonzero(cur.used)
        if len(used) == 0:
            return None
        _, lab = connected_components(A[np.ix_(used, used)], directed=False)
        big = used[lab == np.bincount(lab).argmax()]
        drop = np.setdiff1d(used, big)
        deg = cur.full_degrees()
        drop = np.union1d(drop, used[deg[used] < 2])
        if len(drop) == 0:
            return cur
        A[drop, :] = 0
        A[:, drop] = 0
    return None


def r2_score(y, yhat):
    """Coefficient of determination per column: ``1 - SS_res / SS_tot``."""
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    ss_res = ((y - yhat) ** 2).sum(0)
    ss_tot = ((y - y.mean(0)) ** 2).sum(0)
    return 1.0 - ss_res / np.where(ss_tot > 0, ss_tot, 1.0)


@torch.no_grad()
def evaluate_vae(model, scaler, data, index, n_prior: int = 1000, seed: int = 0) -> dict:
    """Reconstruction, prediction and generation metrics on the records ``index``."""
    t = tensors(data, index, scaler)
    mu, _ = model.encode(t["a"], t["x"])
    logits, feats = model.decode(mu)
    a_hat = (torch.sigmoid(logits) > 0.5).numpy()
    a = t["a"].numpy() > 0.5
    off = TRIU[0] != TRIU[1]
    acc_all = float((a_hat[:, off] == a[:, off]).mean())
    union = (a | a_hat)[:, off]
    acc_union = float(((a_hat == a)[:, off] & union).sum() / max(1, union.sum()))
    # node positions of the nodes used by the true truss
    off_true = data["offsets"][index]
    off_hat = np.stack([features_to_offsets(x) for x in feats.numpy()])
    used = data["adjacency"][index].any(axis=2)
    pos_true = (NODES[None] + off_true)[used]
    pos_hat = (NODES[None] + off_hat)[used]
    r2_pos = r2_score(pos_true, pos_hat)
    # the free offsets alone (positions are dominated by the fixed nominal coordinates, so
    # their R^2 is high even for a poor model): per axis over free coordinates of used nodes
    r2_feat = []
    for axis in range(3):
        free = used & FREE[None, :, axis]
        r2_feat.append(float(r2_score(off_true[..., axis][free], off_hat[..., axis][free])))
    S_hat = scaler.inverse(model.predict(mu).numpy())
    r2_S = r2_score(data["stiffness"][index], S_hat)
    prior = prior_samples(model, n_prior, seed)
    return {
        "adjacency_accuracy_all_pairs": acc_all,
        "adjacency_accuracy_strut_pairs": acc_union,
        "r2_positions": r2_pos.tolist(),
        "r2_offsets": r2_feat,
        "r2_stiffness": r2_S.tolist(),
        "validity_raw": float(prior["valid"].mean()),
        "validity_repaired": float(prior["valid_repaired"].mean()),
        "valid_and_spanning_repaired": float(prior["spans"].mean()),
        "predicted_stiffness": S_hat,
        "reconstructed_offsets": off_hat,
        "reconstructed_adjacency": a_hat,
    }


@torch.no_grad()
def prior_samples(model, count: int, seed: int = 0) -> dict:
    """Decode ``count`` prior samples ``z ~ N(0, I)`` and check them (the validity score).

    Returns
    -------
    dict with ``z`` (count, d), ``trusses`` (as decoded), ``repaired`` (:func:`repair`, None where
    nothing is left), ``valid`` / ``valid_repaired`` (no violated constraint, before / after
    repair) and ``spans`` (valid after repair and spanning the cell), each (count,) bool
    """
    g = torch.Generator().manual_seed(seed)
    z = torch.randn(count, model.config.d, generator=g)
    trusses = decode_trusses(model, z)
    repaired = [repair(t) for t in trusses]
    valid_rep = np.array([r is not None and not r.problems() for r in repaired])
    return {
        "z": z.numpy(),
        "trusses": trusses,
        "repaired": repaired,
        "valid": np.array([not t.problems() for t in trusses]),
        "valid_repaired": valid_rep,
        "spans": np.array([v and r.spans_cell() for v, r in zip(valid_rep, repaired, strict=True)]),
    }


def preset_vae(scale: str, seed: int = 0, progress: bool = False, latent=(8, 32, 8),
               data: dict | None = None):  # fmt: skip
    """The dataset of a scale preset and its VAE (the preset's epochs, width, batch size and
    learning rate), trained once and loaded afterwards: ``(data, model, scaler, info)``.
    Notebooks 03-06 and ``trussdesign design`` all use the main 8/32/8 model; notebook 03 also
    trains other ``latent`` splits, passing the already loaded ``data`` of the same scale and
    seed so it is not read again."""
    from .presets import preset
    from .truss.dataset import truss_dataset

    P = preset(scale)
    data = truss_dataset(scale, seed, progress=progress) if data is None else data
    model, scaler, info = train_vae(
        data, tuple(latent), P.vae_epochs, P.vae_width, seed, scale, progress=progress,
        batch_size=P.vae_batch_size, lr=P.vae_lr,
    )  # fmt: skip
    return data, model, scaler, info


def neighbourhood(z0, beta: float, count: int, rng: np.random.Generator):
    """Samples ``z = z0 + beta * eps``, ``eps ~ N(0, I)`` (Supplementary eq. 11): (count, d)."""
    z0 = np.asarray(z0, float).reshape(1, -1)
    return z0 + beta * rng.standard_normal((count, z0.shape[1]))
