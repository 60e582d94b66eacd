"""Training and evaluating the Deep-DRAM models on our FE data (Pahlavani et al. 2023).

* :class:`ForwardOptions`, :class:`CVAEOptions`, :class:`SizeAgnosticOptions` - every option
  of one training, one frozen object each; ``key()`` is the training's cache key.
* :func:`train_forward` - the unit-cell elastic properties model (MinMaxScaler on the targets).
* :func:`train_cvae` - the CVAE with the frozen forward model in its loss (paper eqs. 3-5):
  reconstruction (binary cross entropy over the 42 bits) + KL + MSE between the requested
  properties and the forward model's prediction on the (soft) reconstructed design.
* :func:`train_size_agnostic` - (design, D1, D2) -> tiling properties; :func:`predict_sizes`.
* :func:`generate` - designs for requested properties: ``z ~ N(0, I)``, decode, threshold at 0.5,
  keep valid designs; :func:`best_of` ranks candidates by the forward model.
* metrics from :mod:`trussdesign.ml.metrics` (scikit-learn); the per-scale cached models
  are in :mod:`trussdesign.pipelines`.

Splits are seeded (10% test, 10% validation); the test set is never used in training.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F
from sklearn.preprocessing import MinMaxScaler

from ..ml.data import seeded_split
from ..ml.metrics import bit_f1, regression_metrics
from ..ml.nn import kl_divergence
from ..ml.scaling import nested_subset
from ..ml.train import TrainConfig, fit
from ..networks.network import in_design_space, symmetry_indices
from ..networks.specimen import PROPERTY_NAMES, READOUTS
from .models import CVAE, OUTPUTS, forward_model, size_agnostic_model

__all__ = [
    "ForwardOptions",
    "CVAEOptions",
    "CVAE_REDUCTIONS",
    "SizeAgnosticOptions",
    "split",
    "train_forward",
    "train_cvae",
    "train_size_agnostic",
    "SymmetryAugmentedLoss",
    "cell_symmetries",
    "symmetric_scaler",
    "size_inputs",
    "predict_sizes",
    "nearest_size_lookup",
    "seen_cells",
    "predict",
    "generate",
    "best_of",
]


class _Options:
    """What the three option objects share: checks, ``replace`` and ``key``."""

    def __post_init__(self):
        for name in ("epochs", "batch_size"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be at least 1, got {getattr(self, name)!r}")
        if not self.lr > 0 or not self.width > 0:
            raise ValueError(f"lr and width must be positive, got {self.lr!r}, {self.width!r}")
        readout = getattr(self, "readout", "paper")
        if readout not in READOUTS:
            raise ValueError(f"unknown read-out {readout!r}; expected one of {tuple(READOUTS)}")
        train_size = getattr(self, "train_size", None)
        if train_size is not None and int(train_size) < 1:
            raise ValueError(f"train_size must be at least 1 or None, got {train_size!r}")

    def replace(self, **changes):
        return dataclasses.replace(self, **changes)

    def key(self) -> dict:
        """The options as a JSON dict: with the device and the data's folder, the training's
        cache key (:mod:`trussdesign.pipelines.deepdram`)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def config(self, progress: bool = False, device=None) -> TrainConfig:
        return TrainConfig(epochs=self.epochs, batch_size=self.batch_size, lr=self.lr,
                           seed=self.seed, progress=progress, device=device)  # fmt: skip


@dataclass(frozen=True)
class ForwardOptions(_Options):
    """Every option of one forward-model training (:func:`train_forward`).

    ``output``: the last layer (:data:`~trussdesign.deepdram.models.OUTPUTS`; ``"relu"`` the
    paper's). ``augment``: train on the symmetry images of the designs that the labels'
    ``readout`` keeps exact (:func:`cell_symmetries`, :class:`SymmetryAugmentedLoss`).
    ``train_size``: train on a nested subset of the training split (:func:`_train_subset`).
    The defaults are the paper's (Adam at 1e-4 for 200 epochs), bar the output layer.
    """

    epochs: int = 200
    width: float = 1.0
    seed: int = 0
    lr: float = 1e-4
    augment: bool = False
    readout: str = "paper"
    output: str = "linear"
    batch_size: int = 256
    train_size: int | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.output not in OUTPUTS:
            raise ValueError(f"unknown output layer {self.output!r}; expected one of {OUTPUTS}")


#: how :func:`train_cvae` reduces each term of eq. 5 over one record's entries before the
#: batch mean: ``"sum"`` (the log-likelihood of all 42 bits, the KL of all latent dimensions,
#: the squared error of all four properties) or ``"mean"`` (each averaged over its entries, as
#: a framework's default binary cross-entropy and MSE losses do; the property term then
#: weighs 42 / 4 times more against the reconstruction)
CVAE_REDUCTIONS = ("sum", "mean")


@dataclass(frozen=True)
class CVAEOptions(_Options):
    """Every option of one CVAE training (:func:`train_cvae`): ``latent`` dimensions,
    ``lambda_prop`` the weight of the property term (paper eq. 5: 1), ``reduction`` how each
    of eq. 5's terms is reduced over a record's entries (:data:`CVAE_REDUCTIONS`; the paper
    does not say), ``train_size`` as in :class:`ForwardOptions`."""

    epochs: int = 200
    width: float = 1.0
    seed: int = 0
    lr: float = 1e-4
    latent: int = 8
    lambda_prop: float = 1.0
    batch_size: int = 256
    train_size: int | None = None
    reduction: str = "sum"

    def __post_init__(self):
        super().__post_init__()
        if int(self.latent) < 1 or not self.lambda_prop >= 0:
            raise ValueError(f"latent must be at least 1 and lambda_prop at least 0, got "
                             f"{self.latent!r}, {self.lambda_prop!r}")  # fmt: skip
        if self.reduction not in CVAE_REDUCTIONS:
            raise ValueError(f"unknown reduction {self.reduction!r}; expected one of "
                             f"{CVAE_REDUCTIONS}")  # fmt: skip


@dataclass(frozen=True)
class SizeAgnosticOptions(_Options):
    """Every option of one size-agnostic training (:func:`train_size_agnostic`);
    ``augment`` as in :class:`ForwardOptions` (the transpose for tilings)."""

    epochs: int = 200
    width: float = 1.0
    seed: int = 0
    lr: float = 1e-4
    augment: bool = False
    readout: str = "paper"
    batch_size: int = 256


def _options(cls, options, changes: dict):
    """``options`` (a ``cls``, or None for its defaults) with ``changes`` applied."""
    if options is None:
        return cls(**changes)
    if not isinstance(options, cls):
        raise TypeError(f"options must be a {cls.__name__}, got {type(options).__name__}")
    return options.replace(**changes) if changes else options


def split(n: int, seed: int = 0, fraction: float = 0.1) -> dict:
    """Seeded test/validation/train indices, ``fraction`` of the records each for test and
    validation (:func:`trussdesign.ml.data.seeded_split` with stream ``[seed, 11]``)."""
    k = max(1, int(round(fraction * n)))
    return seeded_split(n, k, k, [seed, 11])


def _checked_split(sp: dict, n: int) -> dict:
    """An explicit split as int arrays, checked: the three parts present, non-empty, inside
    ``range(n)`` and disjoint."""
    if set(sp) != {"train", "val", "test"}:
        raise ValueError(f"a split has the parts train, val and test, got {sorted(sp)}")
    out = {k: np.asarray(v, dtype=np.int64).ravel() for k, v in sp.items()}
    every = np.concatenate(list(out.values()))
    if any(len(v) == 0 for v in out.values()):
        raise ValueError("every part of a split needs at least one record")
    if every.min() < 0 or every.max() >= n:
        raise ValueError(f"split indices must lie in [0, {n}), got [{every.min()}, {every.max()}]")
    if len(np.unique(every)) != len(every):
        raise ValueError("the parts of a split overlap (or repeat a record)")
    return out


def _train_subset(sp: dict, train_size: int | None, seed: int) -> dict:
    """``sp`` with its training indices cut to a seeded, nested subset of ``train_size``
    (:func:`~trussdesign.ml.scaling.nested_subset`); unchanged for None."""
    if train_size is None:
        return sp
    return {**sp, "train": nested_subset(sp["train"], train_size, [seed, 13])}


def _props(data):
    return np.column_stack([data[k] for k in PROPERTY_NAMES])


def _t(a):
    return torch.as_tensor(np.asarray(a), dtype=torch.float32)


def _mse_loss(model, batch, epoch):
    loss = ((model(batch["x"]) - batch["y"]) ** 2).mean()
    return loss, {"mse": float(loss.detach())}


_SWAP_Y = [1, 0, 3, 2]  # E11 <-> E22, nu12 <-> nu21


def cell_symmetries(readout: str = "paper") -> int:
    """How many elements of D4 (in the order of
    :func:`~trussdesign.networks.network.symmetry_indices`) are exact symmetries of a unit
    cell's four properties under a read-out: all 8 for the two-edge read-outs (``"two-edge"``,
    ``"two-edge-all"``: top minus bottom is unchanged by a mirror); for the one-edge
    read-outs (``"paper"``, ``"paper-free"``) only the identity and the transpose (2), since
    mirroring in y swaps the top edge, where nu12 is read, with the bottom one (and mirroring in
    x the right edge of nu21 with the left one). Tilings have 2 under every read-out."""
    if readout not in READOUTS:
        raise ValueError(f"readout must be one of {READOUTS}, got {readout!r}")
    return 8 if readout in ("two-edge", "two-edge-all") else 2


class SymmetryAugmentedLoss:
    """MSE on training batches whose designs are mapped by a random symmetry per record.

    Unit cells (``batch["cell"]`` True, or every record when there is no such key) draw from
    the first ``cell_group`` elements of D4 (all 8 under the two-edge read-out, identity and
    transpose under the paper's, :func:`cell_symmetries`), tilings from {identity, transpose}
    only (:func:`~trussdesign.networks.network.symmetry_indices`); a transposing element also
    swaps the property pairs and ``D1 <-> D2``. The FE labels are exactly invariant under these
    maps, so this is data, not regularisation: up to 8x (cells) or 2x (tilings) the designs at
    no FE cost.
    The draws come from a generator seeded by ``(seed, epoch)``, so a resumed run repeats them.
    Validation batches are left alone. Needs scalers that treat each swapped pair alike
    (:func:`symmetric_scaler`) and unscaled design bits.
    """

    def __init__(self, seed: int = 0, cell_group: int = 8):
        if cell_group not in (1, 2, 8):
            raise ValueError(f"cell_group must be 1, 2 or 8, got {cell_group}")
        self.cell_group = cell_group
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
            g = g % self.cell_group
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
    data: dict,
    run_dir,
    options: ForwardOptions | None = None,
    *,
    progress: bool = False,
    device=None,
    split_index: dict | None = None,
    **changes,
) -> tuple:
    """Forward model on unit-cell records (``design`` + the four properties), trained (or
    loaded, or resumed) in ``run_dir`` by ``options`` (:class:`ForwardOptions`, with
    ``changes``: any of its fields) on ``device`` (:func:`trussdesign.ml.pick_device`).

    With ``augment`` the target scaler is symmetric in the swapped pairs. ``split_index``:
    explicit ``{"train", "val", "test"}`` index arrays into ``data``'s records in place of
    the seeded :func:`split` (a test set shared by trainings on different records); which
    records they are is then part of the caller's key for ``run_dir``.

    Returns ``(model, scaler, info)`` with test metrics in original units.
    """
    o = _options(ForwardOptions, options, changes)
    seed, augment, readout = o.seed, o.augment, o.readout
    X = data["design"].astype(np.float32)
    Y = _props(data)
    sp = split(len(X), seed) if split_index is None else _checked_split(split_index, len(X))
    sp = _train_subset(sp, o.train_size, seed)
    if augment:
        scaler = symmetric_scaler(Y[sp["train"]], _SWAP_Y)
    else:
        scaler = MinMaxScaler().fit(Y[sp["train"]])
    Ys = scaler.transform(Y)
    torch.manual_seed(seed)
    model = forward_model(o.width, o.output)
    tr = {"x": _t(X[sp["train"]]), "y": _t(Ys[sp["train"]])}
    va = {"x": _t(X[sp["val"]]), "y": _t(Ys[sp["val"]])}
    group = cell_symmetries(readout) if augment else 1
    loss = SymmetryAugmentedLoss(seed, group) if augment else _mse_loss
    describe = {"model": "forward", "options": o.key()}
    res = fit(model, loss, tr, va, o.config(progress, device), Path(run_dir), describe)
    model.eval()
    model.symmetric = bool(augment)
    model.cell_group = group
    pred = predict(model, scaler, X[sp["test"]])
    return model, scaler, {"split": sp, **res, "test": regression_metrics(Y[sp["test"]], pred)}


@torch.no_grad()
def predict(model, scaler, X) -> np.ndarray:
    """Properties (original units) of designs (B, 42).

    A model trained with ``augment=True`` (``model.symmetric``) predicts the mean over the
    symmetry images it was trained on (``model.cell_group``: 8 or 2), so its prediction is
    exactly invariant under them, as the FE is.
    """
    X = np.asarray(X, np.float32)
    if not getattr(model, "symmetric", False):
        return scaler.inverse_transform(model(_t(X)).numpy())
    idx, tr = symmetry_indices()
    group = getattr(model, "cell_group", 8)
    out = np.zeros((len(X), 4))
    for g in range(group):
        p = scaler.inverse_transform(model(_t(X[:, idx[g]])).numpy())
        out += p[:, _SWAP_Y] if tr[g] else p
    return out / group


def train_cvae(
    data: dict,
    forward,
    scaler,
    run_dir,
    options: CVAEOptions | None = None,
    *,
    progress: bool = False,
    device=None,
    **changes,
) -> tuple:
    """The CVAE conditioned on the scaled properties, with the frozen forward model (moved to
    the training device for the loss and back to the CPU after it, like every trained model),
    trained in ``run_dir`` by ``options`` (:class:`CVAEOptions`, with ``changes``) on
    ``device`` (:func:`trussdesign.ml.pick_device`)."""
    o = _options(CVAEOptions, options, changes)
    seed, lambda_prop = o.seed, o.lambda_prop
    X = data["design"].astype(np.float32)
    Ys = scaler.transform(_props(data))
    sp = _train_subset(split(len(X), seed), o.train_size, seed)
    for p in forward.parameters():
        p.requires_grad_(False)
    torch.manual_seed(seed)
    model = CVAE(latent=o.latent, width=o.width)

    def loss_fn(m, b, epoch):
        out = m(b["x"], b["y"])
        rec = F.binary_cross_entropy_with_logits(out["logits"], b["x"], reduction="none")
        fwd = forward.to(b["x"].device)  # a no-op once it is there
        sq = (fwd(torch.sigmoid(out["logits"])) - b["y"]) ** 2
        if o.reduction == "sum":
            rec = rec.sum(-1).mean()
            kl = kl_divergence(out["mu"], out["logvar"]).mean()
            prop = sq.sum(-1).mean()
        else:  # each term's mean over its entries
            rec = rec.mean()
            kl = kl_divergence(out["mu"], out["logvar"]).mean() / o.latent
            prop = sq.mean()
        loss = rec + kl + lambda_prop * prop
        return loss, {
            "recon": float(rec.detach()),
            "kl": float(kl.detach()),
            "property": float(prop.detach()),
        }

    tr = {"x": _t(X[sp["train"]]), "y": _t(Ys[sp["train"]])}
    va = {"x": _t(X[sp["val"]]), "y": _t(Ys[sp["val"]])}
    describe = {"model": "cvae", "options": o.key()}
    try:
        res = fit(model, loss_fn, tr, va, o.config(progress, device), Path(run_dir), describe)
    finally:
        forward.to("cpu")
    model.eval()
    with torch.no_grad():
        mu, _ = model.encode(_t(X[sp["test"]]), _t(Ys[sp["test"]]))
        bits = (torch.sigmoid(model.decode(mu, _t(Ys[sp["test"]]))) > 0.5).numpy()
    return model, {"split": sp, **res, "reconstruction_f1": bit_f1(X[sp["test"]], bits)}


@torch.no_grad()
def generate(
    cvae, scaler, targets, per_target: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate designs for each target property vector: ``z ~ N(0, I)``, decoded,
    thresholded at 0.5.

    Returns
    -------
    designs : (T, per_target, 42) uint8
    valid : (T, per_target) bool, a connected network inside the design space (strut count of
        a Z_g group, :func:`~trussdesign.networks.network.in_design_space`)
    """
    y = _t(scaler.transform(np.atleast_2d(targets)))
    T = len(y)
    g = torch.Generator().manual_seed(seed)
    z = torch.randn(T * per_target, cvae.latent, generator=g)
    yy = y.repeat_interleave(per_target, dim=0)
    bits = (torch.sigmoid(cvae.decode(z, yy)) > 0.5).numpy().astype(np.uint8)
    ok = in_design_space(bits)
    return bits.reshape(T, per_target, 42), ok.reshape(T, per_target)


def best_of(forward, scaler, targets, designs, valid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    options: SizeAgnosticOptions | None = None,
    *,
    cells: dict | None = None,
    progress: bool = False,
    device=None,
    **changes,
) -> tuple:
    """(design, D1, D2) -> tiling properties; inputs and targets MinMax-scaled.

    Parameters
    ----------
    tilings : dict
        Records with ``design`` (N, 42), ``D1``, ``D2`` (N,) and the four properties.
    options : SizeAgnosticOptions, optional
        The training's options (defaults: :class:`SizeAgnosticOptions`), with ``changes``
        (any of its fields) applied; ``device``: :func:`trussdesign.ml.pick_device`.
    cells : dict, optional
        Unit-cell records, added to the training and validation sets as the 1 x 1 member of
        the family (``D1 = D2 = 1``). The paper trains on all 100 sizes of all 81,569 cells;
        with our far fewer tilings the plentiful unit cells teach the design -> property map
        and the tilings its size dependence. The test set holds tilings only.
    With ``options.augment`` it trains on symmetry images (:class:`SymmetryAugmentedLoss`: for
    the unit cells those the ``readout`` keeps exact, :func:`cell_symmetries`; the transpose
    for tilings); the scalers are then symmetric in the swapped pairs.

    Returns
    -------
    model, (input scaler, target scaler), info
        ``info["test"]`` has the regression metrics on the test tilings, ``info["split"]`` the
        tiling indices per split.
    """
    o = _options(SizeAgnosticOptions, options, changes)
    seed, augment, readout = o.seed, o.augment, o.readout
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
    model = size_agnostic_model(o.width)
    is_cell = (Xtr[:, 42] == 1) & (Xtr[:, 43] == 1)
    tr = {"x": _t(xs.transform(Xtr)), "y": _t(ys.transform(Ytr)), "cell": torch.from_numpy(is_cell)}
    va = {"x": _t(xs.transform(Xva)), "y": _t(ys.transform(Yva))}
    loss = SymmetryAugmentedLoss(seed, cell_symmetries(readout)) if augment else _mse_loss
    describe = {"model": "size-agnostic", "options": o.key(), "cells": cells is not None}
    res = fit(model, loss, tr, va, o.config(progress, device), Path(run_dir), describe)
    model.eval()
    model.symmetric = bool(augment)
    te = sp["test"]
    pred = predict_sizes(
        model, (xs, ys), tilings["design"][te], tilings["D1"][te], tilings["D2"][te]
    )
    return model, (xs, ys), {"split": sp, **res, "test": regression_metrics(Y[sp["test"]], pred)}


def nearest_size_lookup(tilings: dict, train, test) -> np.ndarray:
    """The no-learning predictor of a tiling: the same cell's training tiling at the nearest
    size (least ``(D1 - D1')^2 + (D2 - D2')^2``; the first on a tie), (len(test), 4) in the
    properties' units, NaN rows where the cell has no training tiling.

    Under the paper's split (every cell seen at most sizes) this look-up sets the bar a
    size-agnostic model must clear to show it learned more than a table.
    """
    train, test = np.asarray(train, int), np.asarray(test, int)
    Y = _props(tilings)
    D = np.column_stack([tilings["D1"], tilings["D2"]]).astype(float)
    keys = np.packbits(np.asarray(tilings["design"], np.uint8), axis=1)
    by_cell: dict[bytes, list[int]] = {}
    for i in train:
        by_cell.setdefault(keys[i].tobytes(), []).append(int(i))
    out = np.full((len(test), Y.shape[1]), np.nan)
    for k, i in enumerate(test):
        rows = by_cell.get(keys[i].tobytes())
        if rows:
            rows = np.asarray(rows)
            out[k] = Y[rows[np.argmin(((D[rows] - D[i]) ** 2).sum(1))]]
    return out


def seen_cells(designs, train, test) -> np.ndarray:
    """(len(test),) bool: the test record's cell (42 bits) is also a training record's."""
    keys = np.packbits(np.asarray(designs, np.uint8), axis=1)
    known = {keys[i].tobytes() for i in np.asarray(train, int)}
    return np.array([keys[i].tobytes() in known for i in np.asarray(test, int)], bool)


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
        idx, _ = symmetry_indices()
        views.append((np.column_stack([X[:, idx[1]], X[:, 43], X[:, 42]]), True))
    out = np.zeros((len(X), 4))
    for V, swapped in views:
        for i in range(0, len(V), batch):
            xb = xs.transform(V[i : i + batch]).astype(np.float32)
            p = ys.inverse_transform(model(torch.from_numpy(xb)).numpy())
            out[i : i + batch] += p[:, _SWAP_Y] if swapped else p
    return out / len(views)
