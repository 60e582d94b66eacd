"""Training and evaluating the Deep-DRAM models on our FE data (Pahlavani et al. 2023).

* :func:`train_forward` - the unit-cell elastic properties model (MinMaxScaler on the targets).
* :func:`train_cvae` - the CVAE with the frozen forward model in its loss (paper eqs. 3-5):
  reconstruction (binary cross entropy over the 42 bits) + KL + MSE between the requested
  properties and the forward model's prediction on the (soft) reconstructed design.
* :func:`train_size_agnostic` - (design, D1, D2) -> tiling properties; :func:`predict_sizes`.
* :func:`generate` - designs for requested properties: ``z ~ N(0, I)``, decode, threshold at 0.5,
  keep valid designs; :func:`best_of` ranks candidates by the forward model.
* :func:`regression_metrics`, :func:`f1_score`.

Splits are seeded (10% test, 10% validation); the test set is never used in training.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from sklearn.preprocessing import MinMaxScaler

from ..models.deepdram import CVAE, forward_model, size_agnostic_model
from ..models.vae import kl_divergence
from ..train import TrainConfig, fit
from .network import validity
from .specimen import PROPERTY_NAMES

__all__ = [
    "split",
    "regression_metrics",
    "f1_score",
    "train_forward",
    "train_cvae",
    "train_size_agnostic",
    "SymmetryAugmentedLoss",
    "symmetric_scaler",
    "size_inputs",
    "predict_sizes",
    "size_agnostic_models",
    "predict",
    "generate",
    "best_of",
    "deepdram_models",
]


def split(n: int, seed: int = 0, fraction: float = 0.1) -> dict:
    perm = np.random.default_rng([seed, 11]).permutation(n)
    k = max(1, int(round(fraction * n)))
    return {
        "test": np.sort(perm[:k]),
        "val": np.sort(perm[k : 2 * k]),
        "train": np.sort(perm[2 * k :]),
    }


def regression_metrics(y, yhat) -> dict:
    """Per-property and overall R^2, MAE and MSE."""
    y, yhat = np.asarray(y, float), np.asarray(yhat, float)
    res = ((y - yhat) ** 2).sum(0)
    tot = ((y - y.mean(0)) ** 2).sum(0)
    return {
        "r2": (1 - res / np.where(tot > 0, tot, 1)).tolist(),
        "r2_overall": float(1 - res.sum() / tot.sum()),
        "mae": np.abs(y - yhat).mean(0).tolist(),
        "mse": ((y - yhat) ** 2).mean(0).tolist(),
    }


def f1_score(bits, bits_hat) -> float:
    bits, bits_hat = np.asarray(bits, bool), np.asarray(bits_hat, bool)
    tp = (bits & bits_hat).sum()
    return float(2 * tp / max(1, 2 * tp + (bits ^ bits_hat).sum()))


def _props(data):
    return np.column_stack([data[k] for k in PROPERTY_NAMES])


def _t(a):
    return torch.as_tensor(np.asarray(a), dtype=torch.float32)


def _mse_loss(model, batch, epoch):
    loss = ((model(batch["x"]) - batch["y"]) ** 2).mean()
    return loss, {"mse": float(loss.detach())}


_SWAP_Y = [1, 0, 3, 2]  # E11 <-> E22, nu12 <-> nu21


class SymmetryAugmentedLoss:
    """MSE on training batches whose designs are mapped by a random symmetry per record.

    Unit cells (``batch["cell"]`` True, or every record when there is no such key) draw from
    all 8 elements of D4, tilings from {identity, transpose} only
    (:func:`~trussdesign.randomnet.network.symmetry_indices`); a transposing element also swaps
    the property pairs and ``D1 <-> D2``. The FE labels are exactly invariant under these maps,
    so this is data, not regularisation: 8x (cells) or 2x (tilings) the designs at no FE cost.
    The draws come from a generator seeded by ``(seed, epoch)``, so a resumed run repeats them.
    Validation batches are left alone. Needs scalers that treat each swapped pair alike
    (:func:`symmetric_scaler`) and unscaled design bits.
    """

    def __init__(self, seed: int = 0):
        from .network import symmetry_indices

        idx, tr = symmetry_indices()
        self.index = torch.as_tensor(idx)
        self.transposed = torch.as_tensor(tr)
        self.seed = seed
        self._epoch, self._gen = None, None

    def __call__(self, model, batch, epoch):
        x, y = batch["x"], batch["y"]
        if model.training:
            if epoch != self._epoch:
                self._epoch = epoch
                self._gen = torch.Generator().manual_seed(self.seed * 100_003 + epoch)
            g = torch.randint(0, 8, (len(x),), generator=self._gen).to(x.device)
            if "cell" in batch:
                g = torch.where(batch["cell"], g, g & 1)
            t = self.transposed.to(x.device)[g][:, None]
            bits = torch.gather(x[:, :42], 1, self.index.to(x.device)[g])
            rest = x[:, 42:]
            if rest.shape[1]:
                rest = torch.where(t, rest[:, [1, 0]], rest)
            x = torch.cat([bits, rest], dim=1)
            y = torch.where(t, y[:, _SWAP_Y], y)
        loss = ((model(x) - y) ** 2).mean()
        return loss, {"mse": float(loss.detach())}


def symmetric_scaler(Y, swap) -> MinMaxScaler:
    """MinMaxScaler fitted on ``Y`` and its column-swapped copy ``Y[:, swap]``, so swapped
    columns share one scale (and swapping commutes with scaling)."""
    Y = np.asarray(Y)
    return MinMaxScaler().fit(np.concatenate([Y, Y[:, swap]]))


def train_forward(
    data: dict, run_dir, epochs=200, width=1.0, seed=0, progress=False, lr=1e-4, augment=False
):
    """Forward model on unit-cell records (``design`` + the four properties).

    ``augment``: train on the D4 images of the designs (:class:`SymmetryAugmentedLoss`); the
    target scaler is then symmetric in the swapped pairs.

    Returns ``(model, scaler, info)`` with test metrics in original units.
    """
    X = data["design"].astype(np.float32)
    Y = _props(data)
    sp = split(len(X), seed)
    if augment:
        scaler = symmetric_scaler(Y[sp["train"]], _SWAP_Y)
    else:
        scaler = MinMaxScaler().fit(Y[sp["train"]])
    Ys = scaler.transform(Y)
    torch.manual_seed(seed)
    model = forward_model(width)
    tr = {"x": _t(X[sp["train"]]), "y": _t(Ys[sp["train"]])}
    va = {"x": _t(X[sp["val"]]), "y": _t(Ys[sp["val"]])}
    cfg = TrainConfig(epochs=epochs, batch_size=256, lr=lr, seed=seed, progress=progress)
    loss = SymmetryAugmentedLoss(seed) if augment else _mse_loss
    describe = {"model": "forward", "seed": seed, "augment": bool(augment)}
    res = fit(model, loss, tr, va, cfg, Path(run_dir), describe)
    model.eval()
    model.symmetric = bool(augment)
    pred = predict(model, scaler, X[sp["test"]])
    return model, scaler, {"split": sp, **res, "test": regression_metrics(Y[sp["test"]], pred)}


@torch.no_grad()
def predict(model, scaler, X) -> np.ndarray:
    """Properties (original units) of designs (B, 42).

    A model trained with ``augment=True`` (``model.symmetric``) predicts the mean over the
    8 symmetry images of each design, so its prediction is exactly invariant, as the FE is.
    """
    X = np.asarray(X, np.float32)
    if not getattr(model, "symmetric", False):
        return scaler.inverse_transform(model(_t(X)).numpy())
    from .network import symmetry_indices

    idx, tr = symmetry_indices()
    out = np.zeros((len(X), 4))
    for g in range(8):
        p = scaler.inverse_transform(model(_t(X[:, idx[g]])).numpy())
        out += p[:, _SWAP_Y] if tr[g] else p
    return out / 8


def train_cvae(
    data: dict,
    forward,
    scaler,
    run_dir,
    epochs=200,
    width=1.0,
    seed=0,
    progress=False,
    lr=1e-4,
    latent=8,
    lambda_prop=1.0,
):
    """The CVAE conditioned on the scaled properties, with the frozen forward model."""
    X = data["design"].astype(np.float32)
    Ys = scaler.transform(_props(data))
    sp = split(len(X), seed)
    for p in forward.parameters():
        p.requires_grad_(False)
    torch.manual_seed(seed)
    model = CVAE(latent=latent, width=width)

    def loss_fn(m, b, epoch):
        out = m(b["x"], b["y"])
        rec = F.binary_cross_entropy_with_logits(out["logits"], b["x"], reduction="none")
        rec = rec.sum(-1).mean()
        kl = kl_divergence(out["mu"], out["logvar"]).mean()
        prop = ((forward(torch.sigmoid(out["logits"])) - b["y"]) ** 2).sum(-1).mean()
        loss = rec + kl + lambda_prop * prop
        return loss, {
            "recon": float(rec.detach()),
            "kl": float(kl.detach()),
            "property": float(prop.detach()),
        }

    tr = {"x": _t(X[sp["train"]]), "y": _t(Ys[sp["train"]])}
    va = {"x": _t(X[sp["val"]]), "y": _t(Ys[sp["val"]])}
    cfg = TrainConfig(epochs=epochs, batch_size=256, lr=lr, seed=seed, progress=progress)
    res = fit(model, loss_fn, tr, va, cfg, Path(run_dir), {"model": "cvae", "seed": seed})
    model.eval()
    with torch.no_grad():
        mu, _ = model.encode(_t(X[sp["test"]]), _t(Ys[sp["test"]]))
        bits = (torch.sigmoid(model.decode(mu, _t(Ys[sp["test"]]))) > 0.5).numpy()
    return model, {"split": sp, **res, "reconstruction_f1": f1_score(X[sp["test"]], bits)}


@torch.no_grad()
def generate(cvae, scaler, targets, per_target: int, seed: int = 0):
    """Candidate designs for each target property vector.

    Returns
    -------
    designs : (T, per_target, 42) uint8
    valid : (T, per_target) bool
    """
    y = _t(scaler.transform(np.atleast_2d(targets)))
    T = len(y)
    g = torch.Generator().manual_seed(seed)
    z = torch.randn(T * per_target, cvae.latent, generator=g)
    yy = y.repeat_interleave(per_target, dim=0)
    bits = (torch.sigmoid(cvae.decode(z, yy)) > 0.5).numpy().astype(np.uint8)
    ok = validity(bits)
    return bits.reshape(T, per_target, 42), ok.reshape(T, per_target)


def best_of(forward, scaler, targets, designs, valid):
    """Per target, the valid candidate whose forward-model prediction is closest (MSE in the
    scaled space) to the target. Returns ``(best designs (T, 42), predictions (T, 4), mse (T,))``;
    targets without a valid candidate get NaN."""
    T, n, _ = designs.shape
    pred = predict(forward, scaler, designs.reshape(-1, 42)).reshape(T, n, 4)
    ts = scaler.transform(np.atleast_2d(targets))
    ps = scaler.transform(pred.reshape(-1, 4)).reshape(T, n, 4)
    mse = ((ps - ts[:, None]) ** 2).mean(-1)
    mse = np.where(valid, mse, np.inf)
    k = mse.argmin(1)
    best = designs[np.arange(T), k]
    out_pred = pred[np.arange(T), k]
    m = mse[np.arange(T), k]
    bad = ~np.isfinite(m)
    out_pred[bad] = np.nan
    m[bad] = np.nan
    return best, out_pred, m


def deepdram_models(scale: str, seed: int = 0, progress: bool = False) -> dict:
    """The forward model and CVAE of a scale preset, trained once under
    ``data/<scale>/deepdram/`` (resumed or loaded afterwards).

    The forward model trains on *all* unit cells of the preset (at our scales the balanced
    undersample is ~10x smaller than the paper's 81,569 and too small for the Poisson's ratios),
    with learning rate 1e-3 (the paper's 1e-4 needs its 200 epochs), on the D4 symmetry images
    of the cells (:class:`SymmetryAugmentedLoss`; measured at ``default``: test R^2 of the
    Poisson's ratios 0.74-0.75 without, 0.83 with augmentation and symmetric prediction). The
    CVAE also trains on all cells (the paper: on its 81,569 balanced cells; ours are 10,000,
    and on them the CVAE reached best-of-100 R^2 0.57 against 0.72 when trained on all cells
    for a third of the epochs, measured on the same held-out balanced targets). It is evaluated
    on the balanced cells in its test split (``cvae_info["eval_index"]``), so the targets keep
    the flattened distribution of the paper's test set.
    """
    from ..cache import content_key
    from ..paths import data_dir
    from ..presets import preset
    from .datasets import unit_cell_dataset

    P = preset(scale)
    ds = unit_cell_dataset(scale, seed, progress=progress)
    key = content_key(
        "deepdram",
        {"seed": seed, "e": P.deepdram_epochs, "c": P.cvae_epochs, "folder": ds["folder"].name},
        "deepdram-3",
    )
    root = data_dir(scale) / "deepdram" / key
    fwd, scaler, finfo = train_forward(
        ds["all"],
        root / "forward",
        P.deepdram_epochs,
        seed=seed,
        progress=progress,
        lr=1e-3,
        augment=True,
    )
    cvae, cinfo = train_cvae(
        ds["all"], fwd, scaler, root / "cvae", P.cvae_epochs, seed=seed, progress=progress
    )
    # evaluation targets: balanced cells (the paper's flattened property distribution) whose
    # records are in the CVAE's test split; indices into ds["balanced"]
    cinfo["eval_index"] = np.flatnonzero(np.isin(ds["balanced_index"], cinfo["split"]["test"]))
    return {
        "forward": fwd,
        "scaler": scaler,
        "cvae": cvae,
        "forward_info": finfo,
        "cvae_info": cinfo,
        "data": ds,
    }


def size_inputs(designs, D1, D2) -> np.ndarray:
    """The size-agnostic model's raw input: ``[42 bits, D1, D2]`` per row, (B, 44) float32;
    ``D1``, ``D2`` scalars or (B,) arrays."""
    designs = np.atleast_2d(np.asarray(designs, np.float32))
    B = len(designs)
    d1 = np.broadcast_to(np.asarray(D1, np.float32), (B,))
    d2 = np.broadcast_to(np.asarray(D2, np.float32), (B,))
    return np.column_stack([designs, d1, d2])


def train_size_agnostic(
    tilings: dict,
    run_dir,
    epochs=200,
    width=1.0,
    seed=0,
    progress=False,
    lr=1e-4,
    cells: dict | None = None,
    augment: bool = False,
):
    """(design, D1, D2) -> tiling properties; inputs and targets MinMax-scaled.

    Parameters
    ----------
    tilings : dict
        Records with ``design`` (N, 42), ``D1``, ``D2`` (N,) and the four properties.
    cells : dict, optional
        Unit-cell records, added to the training and validation sets as the 1 x 1 member of
        the family (``D1 = D2 = 1``). The paper trains on all 100 sizes of all 81,569 cells;
        with our far fewer tilings the plentiful unit cells teach the design -> property map
        and the tilings its size dependence. The test set holds tilings only.
    augment : bool
        Train on symmetry images (:class:`SymmetryAugmentedLoss`: D4 for the unit cells, the
        transpose for tilings); the scalers are then symmetric in the swapped pairs.

    Returns
    -------
    model, (input scaler, target scaler), info
        ``info["test"]`` has the regression metrics on the test tilings, ``info["split"]`` the
        tiling indices per split.
    """
    X = size_inputs(tilings["design"], tilings["D1"], tilings["D2"])
    Y = _props(tilings)
    sp = split(len(X), seed)
    Xtr, Ytr, Xva, Yva = X[sp["train"]], Y[sp["train"]], X[sp["val"]], Y[sp["val"]]
    if cells is not None:
        Xc, Yc = size_inputs(cells["design"], 1, 1), _props(cells)
        cs = split(len(Xc), seed)
        Xtr, Ytr = np.concatenate([Xtr, Xc[cs["train"]]]), np.concatenate([Ytr, Yc[cs["train"]]])
        Xva, Yva = np.concatenate([Xva, Xc[cs["val"]]]), np.concatenate([Yva, Yc[cs["val"]]])
    if augment:
        xs = symmetric_scaler(Xtr, [*range(42), 43, 42])
        ys = symmetric_scaler(Ytr, _SWAP_Y)
        if not (np.allclose(xs.data_min_[:42], 0) and np.allclose(xs.data_max_[:42], 1)):
            raise ValueError("every design bit must take both values in the training set")
    else:
        xs = MinMaxScaler().fit(Xtr)
        ys = MinMaxScaler().fit(Ytr)
    torch.manual_seed(seed)
    model = size_agnostic_model(width)
    is_cell = (Xtr[:, 42] == 1) & (Xtr[:, 43] == 1)
    tr = {"x": _t(xs.transform(Xtr)), "y": _t(ys.transform(Ytr)), "cell": torch.from_numpy(is_cell)}
    va = {"x": _t(xs.transform(Xva)), "y": _t(ys.transform(Yva))}
    cfg = TrainConfig(epochs=epochs, batch_size=256, lr=lr, seed=seed, progress=progress)
    loss = SymmetryAugmentedLoss(seed) if augment else _mse_loss
    describe = {"model": "size-agnostic", "augment": bool(augment)}
    res = fit(model, loss, tr, va, cfg, Path(run_dir), describe)
    model.eval()
    model.symmetric = bool(augment)
    te = sp["test"]
    pred = predict_sizes(
        model, (xs, ys), tilings["design"][te], tilings["D1"][te], tilings["D2"][te]
    )
    return model, (xs, ys), {"split": sp, **res, "test": regression_metrics(Y[sp["test"]], pred)}


@torch.no_grad()
def predict_sizes(model, scalers, designs, D1, D2, batch: int = 65_536) -> np.ndarray:
    """Size-agnostic prediction of the four properties (original units), (B, 4), batched.

    A model trained with ``augment=True`` averages the prediction of each tiling and of its
    transpose (the transposed cell at ``D2 x D1``, properties swapped back): exact invariance.
    """
    xs, ys = scalers
    X = size_inputs(designs, D1, D2)
    views = [(X, False)]
    if getattr(model, "symmetric", False):
        from .network import symmetry_indices

        idx, _ = symmetry_indices()
        views.append((np.column_stack([X[:, idx[1]], X[:, 43], X[:, 42]]), True))
    out = np.zeros((len(X), 4))
    for V, swapped in views:
        for i in range(0, len(V), batch):
            xb = xs.transform(V[i : i + batch]).astype(np.float32)
            p = ys.inverse_transform(model(torch.from_numpy(xb)).numpy())
            out[i : i + batch] += p[:, _SWAP_Y] if swapped else p
    return out / len(views)


def size_agnostic_models(scale: str, seed: int = 0, progress: bool = False) -> dict:
    """The size-agnostic model of a scale preset, trained once under ``data/<scale>/deepdram/``
    on the preset's tiling samples plus all its unit cells (see :func:`train_size_agnostic`),
    with their symmetry images (D4 for cells, the transpose for tilings), learning rate 1e-3
    for the shorter training (paper: 1e-4, 200 epochs)."""
    from ..cache import content_key
    from ..paths import data_dir
    from ..presets import preset
    from .datasets import tiling_sample_dataset, unit_cell_dataset

    P = preset(scale)
    cells = unit_cell_dataset(scale, seed, progress=progress)["all"]
    tl = tiling_sample_dataset(scale, seed, progress=progress)
    key = content_key(
        "size-agnostic",
        {"seed": seed, "e": P.deepdram_epochs, "folder": tl["folder"].name},
        "size-agnostic-2",
    )
    root = data_dir(scale) / "deepdram" / key
    model, scalers, info = train_size_agnostic(
        tl,
        root,
        P.deepdram_epochs,
        seed=seed,
        progress=progress,
        lr=1e-3,
        cells=cells,
        augment=True,
    )
    return {"model": model, "scalers": scalers, "info": info, "tilings": tl}
