"""One training loop for every model: epochs, validation, early stopping, checkpoints, resume,
a per-epoch metrics log, tqdm progress, safe saving and loading.

A run folder holds::

    last.pt          state to resume from (model, optimizer, epoch, best, RNG states)
    best.pt          weights of the best validation epoch (``torch.load(weights_only=True)``)
    metrics.jsonl    one JSON line per epoch
    model.json       what the weights are: config, preset, data checksum, seed, code version,
                     final metrics

All files are written atomically, so an interrupted run resumes from its last finished epoch.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from ..io.cache import atomic_path, atomic_write_json
from ..threads import CoreMonitor, training_threads

__all__ = ["TrainConfig", "fit", "adam", "ADAM_IMPLEMENTATIONS", "pick_device", "save_weights",
           "load_weights", "cyclical_beta"]  # fmt: skip

#: torch's three implementations of one Adam update (:func:`adam`)
ADAM_IMPLEMENTATIONS = ("fused", "foreach", "for-loop")


def pick_device(device: str | None = None) -> torch.device:
    """``device`` if given, else the ``TRUSSDESIGN_DEVICE`` environment variable (``cpu``,
    ``cuda``, ``cuda:1``, ...), else CUDA when available, else CPU. Every training path
    (:func:`fit`) and so every notebook, preset and CLI honours it."""
    device = device or os.environ.get("TRUSSDESIGN_DEVICE") or None
    if device:
        return torch.device(device)
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def adam(params, lr: float, implementation: str = "fused") -> torch.optim.Adam:
    """Adam (torch's defaults: betas 0.9, 0.999, eps 1e-8, no weight decay) as every training
    of this package runs it: ``"fused"``, one kernel per step over all parameters (CPU and
    CUDA); ``"foreach"``, grouped tensor operations; ``"for-loop"``, a few elementwise
    operations per parameter tensor (torch's CPU default). The same update, rounded
    differently. On 2 cores the fused update trains the ``default`` VAE (1.5 million
    parameters, batch 128) about 1.3x as fast as the for-loop one
    (``python -m trussdesign.bench training --adam fused for-loop``)."""
    if implementation not in ADAM_IMPLEMENTATIONS:
        raise ValueError(f"Adam implementation must be one of {ADAM_IMPLEMENTATIONS}, got "
                         f"{implementation!r}")  # fmt: skip
    kw = {"fused": {"fused": True}, "foreach": {"foreach": True}}.get(
        implementation, {"foreach": False}
    )
    return torch.optim.Adam(params, lr=lr, **kw)


def cyclical_beta(
    epoch: float, epochs: int, cycles: int = 4, ratio: float = 0.5, warmup: float = 0.0
) -> float:
    """Cyclical KL annealing (Fu et al. 2019; Supplementary Fig. 3): training is split into
    ``cycles``; within each, beta rises linearly from 0 to 1 over the first ``ratio`` of the
    cycle and stays at 1 for the rest. With ``warmup > 0`` the first ``warmup`` fraction of the
    epochs runs at beta = 0 (a plain autoencoder) and the cycles share the rest.

    ``epoch`` is the training progress in epochs and may be fractional (the VAE evaluates the
    schedule per batch, :class:`trussdesign.vae.training.VAELoss`): a schedule sampled once
    per epoch aliases when a cycle lasts about an epoch (a 6-epoch training sampled at whole
    epochs never leaves beta = 0)."""
    w = warmup * epochs
    if epoch < w:
        return 0.0
    period = (epochs - w) / cycles
    t = ((epoch - w) % period) / period
    return float(min(1.0, t / ratio))


@dataclass
class TrainConfig:
    epochs: int = 200
    batch_size: int = 512
    lr: float = 5e-4
    patience: int | None = None  # early stopping on validation loss; None: no stopping
    seed: int = 0
    device: str | None = None
    progress: bool = True
    #: step decay of the learning rate: ``lr * lr_gamma ** (epoch // lr_step)`` (torch's
    #: ``StepLR``, evaluated from the epoch so a resumed run continues it); None: constant
    lr_step: int | None = None
    lr_gamma: float = 0.5
    extra: dict = field(default_factory=dict)

    def lr_at(self, epoch: int) -> float:
        """The learning rate of (0-based) ``epoch``."""
        if self.lr_step is None:
            return self.lr
        return self.lr * self.lr_gamma ** (epoch // self.lr_step)


def save_weights(model: torch.nn.Module, path) -> None:
    with atomic_path(path) as tmp:
        torch.save(model.state_dict(), tmp)


def load_weights(model: torch.nn.Module, path) -> torch.nn.Module:
    state = torch.load(path, map_location="cpu", weights_only=True)
    model.load_state_dict(state)
    return model


def _global_rng() -> dict:
    """The global torch RNG states a loss may draw from (the VAE's and CVAE's
    reparameterization noise): CPU, and every CUDA device when present."""
    out = {"cpu": torch.get_rng_state()}
    if torch.cuda.is_available():
        out["cuda"] = torch.cuda.get_rng_state_all()
    return out


def _set_global_rng(state: dict | None) -> None:
    if not state:
        return
    torch.set_rng_state(state["cpu"])
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])


def _batches(n, batch_size, generator):
    perm = torch.randperm(n, generator=generator)
    return [perm[i : i + batch_size] for i in range(0, n, batch_size)]


@dataclass
class _Progress:
    """Where a training stands: the next epoch, the best validation loss and its epoch, the
    per-epoch log, the seconds trained and whether early stopping ended it."""

    start: int = 0
    best: float = np.inf
    best_epoch: int = -1
    history: list = field(default_factory=list)
    wall: float = 0.0
    stopped: bool = False


def _resume(run_dir: Path, model, opt, gen) -> _Progress:
    """Restore ``run_dir/last.pt`` into the model, optimizer and generators (a fresh
    :class:`_Progress` when there is none)."""
    last = run_dir / "last.pt"
    if not last.is_file():
        return _Progress()
    state = torch.load(last, map_location="cpu", weights_only=True)
    model.load_state_dict(state["model"])
    opt.load_state_dict(state["optimizer"])
    gen.set_state(state["generator"])
    _set_global_rng(state.get("global_rng"))
    start = int(state["epoch"])
    log = run_dir / "metrics.jsonl"
    history = [json.loads(x) for x in log.read_text().splitlines()] if log.is_file() else []
    return _Progress(start, float(state["best"]), int(state["best_epoch"]), history[:start],
                     float(state["wall"]), bool(state.get("stopped", False)))  # fmt: skip


def _train_epoch(model, loss_fn, train: dict, n: int, cfg: TrainConfig, opt, gen,
                 epoch: int) -> dict:  # fmt: skip
    """One pass over ``train`` in the generator's batch order; the loss parts summed over
    the samples."""
    for group in opt.param_groups:
        group["lr"] = cfg.lr_at(epoch)
    model.train()
    sums: dict[str, float] = {}
    for idx in _batches(n, cfg.batch_size, gen):
        batch = {k: v[idx] for k, v in train.items()}
        loss, parts = loss_fn(model, batch, epoch)
        opt.zero_grad()
        loss.backward()
        opt.step()
        for k, v in parts.items():
            sums[k] = sums.get(k, 0.0) + v * len(idx)
    return sums


def _checkpoint(run_dir: Path, model, opt, gen, p: _Progress, epoch: int) -> None:
    """Write the log and ``last.pt`` after ``epoch`` (0-based), each atomically."""
    with atomic_path(run_dir / "metrics.jsonl") as tmp:
        tmp.write_text("".join(json.dumps(h) + "\n" for h in p.history))
    state = {"model": model.state_dict(), "optimizer": opt.state_dict(),
             "generator": gen.get_state(), "global_rng": _global_rng(),
             "epoch": epoch + 1, "best": p.best, "best_epoch": p.best_epoch, "wall": p.wall,
             "stopped": p.stopped}  # fmt: skip
    with atomic_path(run_dir / "last.pt") as tmp:
        torch.save(state, tmp)


def fit(
    model: torch.nn.Module,
    loss_fn: Callable,
    train: dict,
    val: dict,
    cfg: TrainConfig,
    run_dir,
    describe: dict | None = None,
) -> dict:
    """Train ``model`` on tensors ``train`` (dict of equal-length tensors) with
    ``loss_fn(model, batch, epoch) -> (loss, {name: float})``; validate on ``val``.

    Resumes from ``run_dir/last.pt`` when present, exactly: the checkpoint holds the model,
    the optimizer, the batch-order generator and the global torch RNG (CPU and CUDA), so a
    resumed run equals the uninterrupted one; after early stopping a second call trains no
    further. Returns the final metrics dict (best epoch, best validation loss, samples/s, wall
    seconds).
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    device = pick_device(cfg.device)
    model.to(device)
    opt = adam(model.parameters(), cfg.lr)
    gen = torch.Generator().manual_seed(cfg.seed)
    p = _resume(run_dir, model, opt, gen)
    train = {k: v.to(device) for k, v in train.items()}
    val = {k: v.to(device) for k, v in val.items()}
    n = len(next(iter(train.values())))
    bar = None
    if cfg.progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=cfg.epochs, initial=p.start, desc="train", unit="epoch")
    monitor = CoreMonitor() if device.type == "cpu" else None
    threads_before = torch.get_num_threads()
    try:
        for epoch in range(p.start, cfg.epochs if not p.stopped else p.start):
            threads = training_threads(monitor, wait=0.1 if epoch == p.start else 0.0)
            if monitor is not None and threads is not None:
                torch.set_num_threads(threads)
            t0 = time.perf_counter()
            sums = _train_epoch(model, loss_fn, train, n, cfg, opt, gen, epoch)
            model.eval()
            with torch.no_grad():
                vloss, vparts = loss_fn(model, val, epoch)
            dt = time.perf_counter() - t0
            p.wall += dt
            p.history.append(
                {"epoch": epoch + 1, **{f"train_{k}": v / n for k, v in sums.items()},
                 **{f"val_{k}": v for k, v in vparts.items()}, "val_loss": float(vloss),
                 "samples_per_s": n / dt, "lr": cfg.lr_at(epoch),
                 "threads": torch.get_num_threads() if monitor is not None else None}
            )  # fmt: skip
            if float(vloss) < p.best:
                p.best, p.best_epoch = float(vloss), epoch + 1
                save_weights(model, run_dir / "best.pt")
            p.stopped = cfg.patience is not None and epoch + 1 - p.best_epoch >= cfg.patience
            _checkpoint(run_dir, model, opt, gen, p, epoch)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(val_loss=f"{float(vloss):.4g}")
            if p.stopped:
                break
    finally:
        torch.set_num_threads(threads_before)
        if bar is not None:
            bar.close()
    load_weights(model, run_dir / "best.pt")
    model.to("cpu")
    h = p.history
    metrics = {
        "best_epoch": p.best_epoch,
        "best_val_loss": p.best,
        "epochs_run": len(h),
        "wall_seconds": p.wall,
        "samples_per_s": float(np.mean([r["samples_per_s"] for r in h])) if h else 0,
        "device": str(device),
    }
    atomic_write_json(run_dir / "model.json", {**(describe or {}), "metrics": metrics})
    return {"metrics": metrics, "history": h}
