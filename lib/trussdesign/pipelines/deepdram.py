"""The Deep-DRAM datasets and models of each scale preset, built once and cached under
``data/<scale>/`` (resumable), then loaded."""

from __future__ import annotations

import hashlib

import numpy as np

from .. import __version__
from ..deepdram.design import DeepDRAMModels
from ..deepdram.training import (
    CVAEOptions,
    ForwardOptions,
    SizeAgnosticOptions,
    nearest_size_lookup,
    predict,
    predict_sizes,
    split,
    train_cvae,
    train_forward,
    train_size_agnostic,
)
from ..io.cache import code_version
from ..ledger import PAPER
from ..ml.metrics import mean_baseline_r2, regression_metrics
from ..ml.scaling import nested_subset
from ..ml.train import pick_device
from ..networks.datasets import (
    TILING_SAMPLES_VERSION,
    TILINGS_VERSION,
    UNIT_CELLS_VERSION,
    balanced_undersample,
    build_tiling_samples,
    build_tilings,
    build_unit_cells,
    even_sizes,
    sample_tilings,
    stream,
)
from ..networks.network import FLIP
from ..networks.specimen import PROPERTY_NAMES
from ..presets import preset
from .artifacts import artifact_folder

__all__ = [
    "deepdram_params",
    "deepdram_options",
    "PAPER_FORWARD",
    "unit_cell_dataset",
    "tiling_sample_dataset",
    "tiling_dataset",
    "deepdram_models",
    "forward_trainings_record",
    "size_agnostic_models",
    "size_agnostic_record",
    "PAPER_SIZE_AGNOSTIC",
    "size_agnostic_paper_split",
    "paper_split_record",
    "pipeline_models",
    "protocol_study",
    "CVAE_LOSS_VARIANTS",
    "cvae_loss_study",
    "CELL_COUNT_FACTORS",
    "CELL_COUNT_PAPER_R2",
    "cell_count_study",
]


def unit_cell_dataset(
    scale: str, seed: int = 0, progress: bool = True, readout: str = "paper", **kw
) -> dict:
    """The unit-cell dataset of a scale preset, built once under ``data/<scale>/`` (resumable)
    and loaded, with its balanced undersample (by the ``readout``'s properties): ``{"all":
    {...}, "balanced": {...}, "balanced_index": (M,) int, "folder": Path}``."""
    P = preset(scale)
    params = {"per_group": P.randomnet_per_group, "seed": seed, "readout": readout}
    folder = artifact_folder(scale, "randomnet-unitcells", "u", params, UNIT_CELLS_VERSION)
    shard = min(10_000, P.randomnet_per_group)
    store = build_unit_cells(
        folder, P.randomnet_per_group, seed, shard, progress=progress, readout=readout, **kw
    )
    data = store.read()
    props = np.column_stack([data[k] for k in PROPERTY_NAMES])
    idx = balanced_undersample(props, P.randomnet_balanced, stream(seed, "balanced"))
    return {
        "all": data,
        "balanced": {k: v[idx] for k, v in data.items()},
        "balanced_index": idx,
        "folder": folder,
    }


def tiling_sample_dataset(
    scale: str, seed: int = 0, progress: bool = True, readout: str = "paper", **kw
) -> dict:
    """The size-agnostic model's tilings of a scale preset: ``tiling_samples`` (design, size)
    pairs of the balanced unit cells at the even sizes up to ``tiling_max``, built once under
    ``data/<scale>/`` (resumable). Returns ``{field: array}`` plus ``"folder"``."""
    P = preset(scale)
    cells = unit_cell_dataset(scale, seed, progress=progress, readout=readout)
    designs = cells["balanced"]["design"]
    sizes = even_sizes(P.tiling_max)
    triples = sample_tilings(len(designs), sizes, P.tiling_samples, stream(seed, "tiling_sample"))
    params = {
        "designs": hashlib.sha256(designs.tobytes()).hexdigest(),
        "triples": hashlib.sha256(triples.tobytes()).hexdigest(),
        "readout": readout,
        "flip": FLIP,
    }
    folder = artifact_folder(scale, "randomnet-tilings", "s", params, TILING_SAMPLES_VERSION)
    store = build_tiling_samples(
        folder, designs, triples, sizes, progress=progress, readout=readout, flip=FLIP, **kw
    )
    return {**store.read(), "folder": folder}


def tiling_dataset(
    scale: str, designs, progress: bool = True, readout: str = "paper", flip: str = FLIP, **kw
) -> dict:
    """The combinatorial dataset of ``designs`` at the scale's sizes, tiled by ``flip``
    (:data:`~trussdesign.networks.network.FLIPS`), cached like :func:`unit_cell_dataset`.
    Returns ``{field: array}`` plus ``"folder"``."""
    P = preset(scale)
    designs = np.asarray(designs, np.uint8)
    params = {
        "designs": hashlib.sha256(designs.tobytes()).hexdigest(),
        "max": P.tiling_max,
        "readout": readout,
        "flip": flip,
    }
    folder = artifact_folder(scale, "randomnet-tilings", "t", params, TILINGS_VERSION)
    chunk = max(1, min(64, len(designs)))
    store = build_tilings(folder, designs, even_sizes(P.tiling_max), chunk, progress=progress,
                          readout=readout, flip=flip, **kw)  # fmt: skip
    return {**store.read(), "folder": folder}


#: the modules whose code a trained Deep-DRAM model depends on (part of every model's key)
_MODEL_CODE = ("trussdesign.deepdram.training", "trussdesign.deepdram.models",
               "trussdesign.ml.train", "trussdesign.ml.nn", "trussdesign.ml.data")  # fmt: skip


def _version(name: str) -> str:
    return f"{name}/{__version__}/{code_version(*_MODEL_CODE)}"


def _regression_options(seed: int, readout: str) -> ForwardOptions:
    """Our forward model's options (learning rate 1e-3 for the shorter training, symmetry
    images, full width, linear output); the preset sets the epochs."""
    return ForwardOptions(seed=seed, lr=1e-3, augment=True, readout=readout, width=1.0)


def _device() -> str:
    return str(pick_device())


#: the paper's training of the forward model (Results, Table S5; the learning rate of its
#: Experimental Section), as changes to :class:`~trussdesign.deepdram.training.ForwardOptions`:
#: on the balanced undersample, Adam at 1e-4, ReLU output on MinMax-scaled targets, no symmetry
#: images (epochs: the preset's ``forward_paper_epochs``)
PAPER_FORWARD = {"lr": 1e-4, "output": "relu", "augment": False}


def deepdram_options(P, seed: int, readout: str) -> dict:
    """The option objects of :func:`deepdram_models`' four trainings for preset ``P``:
    ``forward`` (ours, on all cells), ``forward_paper`` (:data:`PAPER_FORWARD` on the balanced
    cells), ``cvae`` (ours, with the forward model of ours) and ``cvae_paper`` (the paper's
    protocol: 1e-4 for ``forward_paper_epochs``, eq. 5's unit weights)."""
    ours = _regression_options(seed, readout)
    return {
        "forward": ours.replace(epochs=P.deepdram_epochs),
        "forward_paper": ours.replace(epochs=P.forward_paper_epochs, **PAPER_FORWARD),
        "cvae": CVAEOptions(epochs=P.cvae_epochs, seed=seed, lr=P.cvae_lr),
        "cvae_paper": CVAEOptions(
            epochs=P.forward_paper_epochs, seed=seed, lr=PAPER_FORWARD["lr"]
        ),  # fmt: skip
    }


def deepdram_params(P, seed: int, readout: str, cells_folder: str) -> tuple[dict, dict]:
    """The cache-key parameters of :func:`deepdram_models` (every option of its trainings,
    :func:`deepdram_options`, with the training device and the cells' folder) and the option
    objects."""
    options = deepdram_options(P, seed, readout)
    params = {k: o.key() for k, o in options.items()}
    params.update(device=_device(), folder=cells_folder)
    return params, options


def deepdram_models(
    scale: str, seed: int = 0, progress: bool = False, readout: str = "paper"
) -> DeepDRAMModels:
    """The forward model and CVAE of a scale preset, trained once under
    ``data/<scale>/deepdram/`` (resumed or loaded afterwards).

    The forward model trains on *all* unit cells of the preset (at our scales the balanced
    undersample is ~10x smaller than the paper's 81,569 and too small for the Poisson's ratios),
    with learning rate 1e-3 (the paper's 1e-4 needs its 200 epochs), on the D4 symmetry images
    of the cells (:class:`~trussdesign.deepdram.training.SymmetryAugmentedLoss`, with symmetric
    prediction). The CVAE also trains on all cells (the paper: on its 81,569 balanced cells;
    ours are 10,000, too few; the README gives both measurements). It is evaluated
    on the balanced cells in its test split (``cvae_info["eval_index"]``), so the targets keep
    the flattened distribution of the paper's test set. The paper's own training
    (:data:`PAPER_FORWARD`: the balanced undersample, 1e-4, ReLU output, no symmetry images,
    ``forward_paper_epochs``) is trained too (``forward_balanced``), with a CVAE of the same
    protocol on the balanced cells (``cvae_paper``), and reported beside them.
    The size-agnostic fields stay None (:func:`pipeline_models` fills
    them).
    """
    P = preset(scale)
    ds = unit_cell_dataset(scale, seed, progress=progress, readout=readout)
    params, o = deepdram_params(P, seed, readout, ds["folder"].name)
    root = artifact_folder(scale, "deepdram", "deepdram", params, _version("deepdram-6"))
    run = {"progress": progress, "device": params["device"]}
    fwd, scaler, finfo = train_forward(ds["all"], root / "forward", o["forward"], **run)
    fwd_bal, scaler_bal, binfo = train_forward(
        ds["balanced"], root / "forward-paper", o["forward_paper"], **run
    )
    binfo["balanced_index"], binfo["scaler"] = ds["balanced_index"], scaler_bal
    cvae, cinfo = train_cvae(ds["all"], fwd, scaler, root / "cvae", o["cvae"], **run)
    # the paper's protocol: the CVAE on the balanced cells with the forward model of the same
    # protocol, at its learning rate, for its epochs, eq. 5's unit weights
    cvae_p, pcinfo = train_cvae(
        ds["balanced"], fwd_bal, scaler_bal, root / "cvae-paper", o["cvae_paper"], **run
    )
    # evaluation targets: balanced cells (the paper's flattened property distribution) whose
    # records are in the CVAE's test split; indices into ds["balanced"]
    cinfo["eval_index"] = np.flatnonzero(np.isin(ds["balanced_index"], cinfo["split"]["test"]))
    return DeepDRAMModels(fwd, scaler, cvae, finfo, cinfo, cells=ds, forward_balanced=fwd_bal,
                          forward_balanced_info=binfo, cvae_paper=cvae_p,
                          cvae_paper_info=pcinfo)  # fmt: skip


def _properties(d: dict) -> np.ndarray:
    return np.column_stack([d[k] for k in PROPERTY_NAMES])


def forward_trainings_record(M: DeepDRAMModels) -> dict:
    """Notebook 08's record of the two forward-model trainings of :func:`deepdram_models`:
    ours on all cells (``"all_cells"``) and the paper's protocol on the balanced undersample
    (``"balanced"``), each with its training count, epochs run, R^2 on its own test split
    (per property (4,), variance-weighted, uniform) and on the cells neither saw in training
    (``"r2_common"``, ``"r2_common_uniform"``: the all-cells test split minus the balanced
    model's training cells, ``"common_cells"`` of them)."""
    full, binfo = M.cells["all"], M.forward_balanced_info
    seen = binfo["balanced_index"][binfo["split"]["train"]]
    common = np.setdiff1d(M.forward_info["split"]["test"], seen)
    truth = _properties(full)[common]
    out: dict = {"common_cells": int(len(common))}
    forwards = (
        ("all_cells", M.forward, M.scaler, M.forward_info),
        ("balanced", M.forward_balanced, binfo["scaler"], binfo),
    )
    for name, model, scaler, info in forwards:
        common_metrics = regression_metrics(truth, predict(model, scaler, full["design"][common]))
        out[name] = {
            "n_train": int(len(info["split"]["train"])),
            "epochs": int(info["metrics"]["epochs_run"]),
            **{k: info["test"][k] for k in ("r2", "r2_overall", "r2_uniform")},
            "r2_common": common_metrics["r2"],
            "r2_common_uniform": common_metrics["r2_uniform"],
        }
    return out


def size_agnostic_record(M: DeepDRAMModels) -> dict:
    """Notebook 09's record of the pipeline's size-agnostic model (:func:`pipeline_models`):
    its test R^2 (per property (4,) and variance-weighted), the R^2 of the training tilings'
    mean on the same test tilings (the trivial model to beat), the count of tilings and the
    training's wall time (s)."""
    info, Y = M.size_info, _properties(M.tilings)
    split = info["split"]
    return {
        "size_agnostic_r2": info["test"]["r2"],
        "size_agnostic_r2_overall": info["test"]["r2_overall"],
        "size_agnostic_r2_baseline": mean_baseline_r2(Y[split["train"]], Y[split["test"]]),
        "n_tilings": int(len(M.tilings["D1"])),
        "size_agnostic_train_seconds": info["metrics"]["wall_seconds"],
    }


def size_agnostic_models(
    scale: str, seed: int = 0, progress: bool = False, readout: str = "paper"
) -> dict:
    """The size-agnostic model of a scale preset, trained once under ``data/<scale>/deepdram/``
    on the preset's tiling samples plus all its unit cells (see :func:`train_size_agnostic`),
    with their symmetry images (D4 for cells, the transpose for tilings), learning rate 1e-3
    for the shorter training (paper: 1e-4, 200 epochs)."""

    P = preset(scale)
    cells = unit_cell_dataset(scale, seed, progress=progress, readout=readout)["all"]
    tl = tiling_sample_dataset(scale, seed, progress=progress, readout=readout)
    options = SizeAgnosticOptions(epochs=P.deepdram_epochs, seed=seed, lr=1e-3, augment=True,
                                  readout=readout)  # fmt: skip
    params = {**options.key(), "device": _device(), "folder": tl["folder"].name}
    root = artifact_folder(scale, "deepdram", "size-agnostic", params, _version("size-agnostic-5"))
    model, scalers, info = train_size_agnostic(
        tl, root, options, cells=cells, progress=progress, device=params["device"]
    )
    return {"model": model, "scalers": scalers, "info": info, "tilings": tl}


#: the paper's training of the size-agnostic model (Results, Fig. S11; Experimental Section):
#: tilings only, Adam at 1e-4, no symmetry images (epochs: the preset's
#: ``forward_paper_epochs``), tested on a random tenth of the tilings
PAPER_SIZE_AGNOSTIC = {"lr": 1e-4, "augment": False}


def size_agnostic_paper_split(
    scale: str,
    seed: int = 0,
    progress: bool = False,
    readout: str = "paper",
    cells: int | None = None,
    flip: str = FLIP,
) -> dict:
    """The size-agnostic model under the paper's split: ``cells`` (default: the preset's
    ``size_split_cells``) balanced cells (a seeded draw) tiled by ``flip`` at every even size
    up to ``tiling_max``, a random tenth of those tilings held out, so the test set holds cells
    seen in training at other sizes (the paper's 81,569 cells x 100 sizes, of which each test
    cell was seen at about 90), trained by
    :data:`PAPER_SIZE_AGNOSTIC` on the tilings alone, cached under ``data/<scale>/deepdram/``.

    Returns ``{"model", "scalers", "info", "tilings"}``; ``info["lookup"]`` holds the metrics of
    :func:`~trussdesign.deepdram.training.nearest_size_lookup` on the same test tilings (the
    same cell at its nearest training size, no learning), the bar this split sets;
    ``info["by_width"]`` where the model's and the look-up's squared errors lie over the
    tilings' widths (:func:`~trussdesign.deepdram.analysis.error_by_width`);
    ``info["within_cell_fraction"]`` the share of each property's variance that is one cell's
    size dependence (:func:`~trussdesign.deepdram.analysis.within_cell_fraction`).
    """
    from ..deepdram.analysis import error_by_width, within_cell_fraction

    P = preset(scale)
    bal = unit_cell_dataset(scale, seed, progress=progress, readout=readout)["balanced"]
    k = min(P.size_split_cells if cells is None else int(cells), len(bal["design"]))
    if k < 1:
        raise ValueError(f"cells must be at least 1, got {cells}")
    pick = np.sort(stream(seed, "size_split").choice(len(bal["design"]), k, replace=False))
    tl = tiling_dataset(scale, bal["design"][pick], progress=progress, readout=readout, flip=flip)
    options = SizeAgnosticOptions(epochs=P.forward_paper_epochs, seed=seed, readout=readout,
                                  **PAPER_SIZE_AGNOSTIC)  # fmt: skip
    params = {**options.key(), "device": _device(), "folder": tl["folder"].name}
    root = artifact_folder(scale, "deepdram", "size-agnostic-paper", params,
                           _version("size-agnostic-paper-2"))  # fmt: skip
    model, scalers, info = train_size_agnostic(
        tl, root, options, progress=progress, device=params["device"]
    )
    sp = info["split"]
    true = np.column_stack([tl[name][sp["test"]] for name in PROPERTY_NAMES])
    look = nearest_size_lookup(tl, sp["train"], sp["test"])
    ok = np.isfinite(look).all(1)  # a cell with every tiling held out has nothing to look up
    info["lookup"] = {**regression_metrics(true[ok], look[ok]), "n": int(ok.sum())}
    pred = predict_sizes(model, scalers, tl["design"][sp["test"]], tl["D1"][sp["test"]],
                         tl["D2"][sp["test"]])  # fmt: skip
    D1, D2 = tl["D1"][sp["test"]], tl["D2"][sp["test"]]
    info["by_width"] = {"model": error_by_width(true, pred, D1, D2),
                        "lookup": error_by_width(true[ok], look[ok], D1[ok], D2[ok])}  # fmt: skip
    info["within_cell_fraction"] = within_cell_fraction(tl)
    info["cells"], info["sizes"], info["flip"] = k, len(even_sizes(P.tiling_max)), flip
    return {"model": model, "scalers": scalers, "info": info, "tilings": tl}


def paper_split_record(ps: dict) -> dict:
    """Notebook 09's record of :func:`size_agnostic_paper_split`'s result ``ps``: the split's
    counts, epochs and learning rate, the model's and the look-up's R^2 (per property,
    variance-weighted and uniform), where the model's error lies by width, the share of each
    property's variance that is one cell's sizes, and the training's wall time (s)."""
    info, tl = ps["info"], ps["tilings"]
    keys = ("r2", "r2_overall", "r2_uniform")
    return {
        "cells": info["cells"],
        "sizes": info["sizes"],
        "tilings": int(len(tl["D1"])),
        "epochs": info["metrics"]["epochs_run"],
        "lr": PAPER_SIZE_AGNOSTIC["lr"],
        **{k: info["test"][k] for k in keys},
        "lookup": {k: info["lookup"][k] for k in keys},
        "by_width": info["by_width"]["model"],
        "within_cell_fraction": info["within_cell_fraction"],
        "train_seconds": info["metrics"]["wall_seconds"],
    }


def pipeline_models(
    scale: str, seed: int = 0, progress: bool = False, readout: str = "paper"
) -> DeepDRAMModels:
    """The CVAE, forward model and size-agnostic model of a scale preset (trained once, then
    loaded from ``data/<scale>/deepdram/``), as used by
    :func:`~trussdesign.deepdram.design.design_tiling` and
    :func:`~trussdesign.deepdram.design.sweep`."""
    M = deepdram_models(scale, seed, progress=progress, readout=readout)
    S = size_agnostic_models(scale, seed, progress=progress, readout=readout)
    M.size_model, M.size_scalers = S["model"], S["scalers"]
    M.size_info, M.tilings = S["info"], S["tilings"]
    return M


def _scored(model, scaler, X, Y, predict_fn) -> dict:
    """Regression metrics of ``model`` on designs ``X`` against ``Y`` (raw units), with the
    flattened R^2 on MinMax-scaled targets (``scaler``'s, the paper's scaled units) beside the
    variance-weighted and uniform ones."""
    pred = predict_fn(model, scaler, X)
    return regression_metrics(Y, pred, scale=(scaler.data_min_, scaler.data_range_))


def protocol_study(
    scale: str = "paper",
    seed: int = 0,
    progress: bool = False,
    readout: str = "paper",
    cvae: bool = True,
    natural: int = 20_000,
    longer: int = 2,
) -> dict:
    """Deep-DRAM's unit-cell models trained by the paper's protocol at the preset's size, beside
    our recipe on the same cells (``python -m trussdesign.studies protocol``).

    On the preset's balanced undersample (``paper``: 81,569 of 6 million cells, as the paper):
    the forward model by :data:`PAPER_FORWARD` for ``forward_paper_epochs`` and by our recipe
    (:func:`_regression_options`: 1e-3, symmetry images, linear output) for as many epochs,
    each scored on its own test split (the paper's measure), on its training split (does it
    fit?) and on ``natural`` cells of the pool outside the balanced set (the natural
    distribution); with ``cvae`` the CVAE of the paper's protocol (the balanced cells, 1e-4,
    eq. 5's unit weights, paired with the paper-protocol forward model) scored by
    :func:`~trussdesign.deepdram.design.evaluate_cvae` on ``cvae_eval_targets`` balanced test
    cells, and the same CVAE paired with our recipe's forward model (``cvae_ours_forward``).
    Our recipe is also trained ``longer`` times as many epochs (``forward["ours-long"]``;
    the learning rate is constant, so it continues the shorter run exactly,
    :func:`_continue_run`). Trainings are cached under ``data/<scale>/deepdram-protocol/``
    (resumable).

    Returns ``{"pool", "balanced", "forward": {name: row}, "cvae": row | None,
    "cvae_ours_forward": row | None}``, rows of plain
    values (``r2`` per property (E11, E22, nu12, nu21), ``r2_overall`` variance-weighted,
    ``r2_uniform``, ``r2_flattened`` on MinMax-scaled targets, ``train_r2``, ``natural_r2``,
    ``n_train``, ``epochs``, ``best_epoch``, ``seconds``).
    """
    import time

    from ..deepdram.design import evaluate_cvae
    from ..deepdram.training import predict

    P = preset(scale)
    ds = unit_cell_dataset(scale, seed, progress=progress, readout=readout)
    bal = ds["balanced"]
    Y = np.column_stack([bal[k] for k in PROPERTY_NAMES])
    n_pool = len(ds["all"]["design"])
    outside = np.setdiff1d(np.arange(n_pool), ds["balanced_index"])
    nat = np.sort(stream(seed, "protocol_natural").choice(outside, min(natural, len(outside)),
                                                          replace=False))  # fmt: skip
    Xn = ds["all"]["design"][nat]
    Yn = np.column_stack([ds["all"][k][nat] for k in PROPERTY_NAMES])
    ours = _regression_options(seed, readout).replace(epochs=P.forward_paper_epochs)
    recipes = {"paper": ours.replace(**PAPER_FORWARD), "ours": ours}
    cvae_options = CVAEOptions(epochs=P.forward_paper_epochs, seed=seed, lr=PAPER_FORWARD["lr"])
    params = {"folder": ds["folder"].name, "device": _device(), "cvae": cvae_options.key(),
              "recipes": {k: r.key() for k, r in recipes.items()}}  # fmt: skip
    run = {"progress": progress, "device": params["device"]}
    root = artifact_folder(scale, "deepdram-protocol", "protocol", params, _version("protocol-2"))
    out = {"pool": int(n_pool), "balanced": int(len(Y)), "natural_cells": int(len(nat)),
           "forward": {}, "cvae": None, "cvae_ours_forward": None}  # fmt: skip
    models = {}
    runs = {name: (name, options) for name, options in recipes.items()}
    if longer > 1:
        runs["ours-long"] = ("ours", ours.replace(epochs=longer * ours.epochs))
        _continue_run(root / "forward-ours-long", root / "forward-ours")
    for name, (recipe, options) in runs.items():
        t0 = time.perf_counter()
        model, scaler, info = train_forward(bal, root / f"forward-{name}", options, **run)
        models[name] = (model, scaler, info)
        sp, X = info["split"], bal["design"]
        test = _scored(model, scaler, X[sp["test"]], Y[sp["test"]], predict)
        train = _scored(model, scaler, X[sp["train"]], Y[sp["train"]], predict)
        natural_m = _scored(model, scaler, Xn, Yn, predict)
        m = info["metrics"]
        out["forward"][name] = {
            **{k: test[k] for k in ("r2", "r2_overall", "r2_uniform", "r2_flattened", "mse")},
            "train_r2": train["r2"], "natural_r2": natural_m["r2"],
            "natural_r2_overall": natural_m["r2_overall"],
            "n_train": int(len(sp["train"])), "epochs": int(m["epochs_run"]),
            "best_epoch": int(m["best_epoch"]), "train_seconds": round(m["wall_seconds"], 1),
            "recipe": recipe,
            "options": options.key(),
            "seconds": round(time.perf_counter() - t0, 1),
        }  # fmt: skip
    for key, (fwd_name, folder) in {
        "cvae": ("paper", "cvae-paper"),
        "cvae_ours_forward": ("ours", "cvae-ours-forward"),
    }.items():
        if not cvae:
            break
        t0 = time.perf_counter()
        fwd, scaler, _ = models[fwd_name]
        model, cinfo = train_cvae(bal, fwd, scaler, root / folder, cvae_options, **run)
        targets = Y[cinfo["split"]["test"][: P.cvae_eval_targets]]
        ev = evaluate_cvae(model, fwd, scaler, targets, seed, f1=cinfo["reconstruction_f1"])
        row = {k: v for k, v in ev.items() if k not in ("best", "fe", "ok")}
        row.update(forward=fwd_name, epochs=int(cinfo["metrics"]["epochs_run"]),
                   train_seconds=round(cinfo["metrics"]["wall_seconds"], 1),
                   n_train=int(len(cinfo["split"]["train"])),
                   seconds=round(time.perf_counter() - t0, 1))  # fmt: skip
        out[key] = row
    return out


#: the readings of eq. 5 that :func:`cvae_loss_study` trains: (reduction, property weight);
#: the first is the package's (:class:`~trussdesign.deepdram.training.CVAEOptions`' defaults)
CVAE_LOSS_VARIANTS = (("sum", 1.0), ("mean", 1.0), ("sum", 10.0), ("sum", 100.0))


def cvae_loss_study(scale: str = "default", seed: int = 0, variants=CVAE_LOSS_VARIANTS,
                    progress: bool = False, readout: str = "paper") -> dict:  # fmt: skip
    """The CVAE of the paper's protocol under readings of its loss (paper eq. 5, ``python -m
    trussdesign.studies cvaeloss``): for each (reduction, property weight) of ``variants``
    (:data:`~trussdesign.deepdram.training.CVAE_REDUCTIONS`; the paper's text gives unit
    weights and no reduction), the CVAE trained on the preset's balanced cells at 1e-4 for
    ``forward_paper_epochs`` with the forward model of the paper's protocol
    (:data:`PAPER_FORWARD`, trained once), scored by
    :func:`~trussdesign.deepdram.design.evaluate_cvae` on ``cvae_eval_targets`` balanced test
    cells as notebook 08 scores it. Cached under ``data/<scale>/deepdram-cvae-loss/``.

    Returns ``{"balanced", "forward": {"r2", "epochs"}, "rows": [...]}``, a row per variant:
    ``reduction``, ``lambda_prop``, the evaluation's plain values, the last epoch's validation
    ``recon``, ``kl`` and ``property`` terms (as the variant reduces them), ``epochs``,
    ``n_train``, ``train_seconds``.
    """
    import time

    from ..deepdram.design import evaluate_cvae

    P = preset(scale)
    ds = unit_cell_dataset(scale, seed, progress=progress, readout=readout)
    bal = ds["balanced"]
    Y = np.column_stack([bal[k] for k in PROPERTY_NAMES])
    fo = _regression_options(seed, readout).replace(epochs=P.forward_paper_epochs, **PAPER_FORWARD)
    base = CVAEOptions(epochs=P.forward_paper_epochs, seed=seed, lr=PAPER_FORWARD["lr"])
    options = [base.replace(reduction=r, lambda_prop=float(w)) for r, w in variants]
    params = {"folder": ds["folder"].name, "device": _device(), "forward": fo.key()}
    run = {"progress": progress, "device": params["device"]}
    root = artifact_folder(
        scale, "deepdram-cvae-loss", "cvae-loss", params, _version("cvae-loss-1")
    )
    fwd, scaler, finfo = train_forward(bal, root / "forward-paper", fo, **run)
    out = {
        "balanced": int(len(Y)),
        "rows": [],
        "forward": {"r2": finfo["test"]["r2"], "epochs": int(finfo["metrics"]["epochs_run"])},
    }
    for o in options:
        t0 = time.perf_counter()
        name = f"cvae-{o.reduction}-{o.lambda_prop:g}"
        model, cinfo = train_cvae(bal, fwd, scaler, root / name, o, **run)
        targets = Y[cinfo["split"]["test"][: P.cvae_eval_targets]]
        ev = evaluate_cvae(model, fwd, scaler, targets, seed, f1=cinfo["reconstruction_f1"])
        last = cinfo["history"][-1]
        row = {"reduction": o.reduction, "lambda_prop": o.lambda_prop,
               **{k: v for k, v in ev.items() if k not in ("best", "fe", "ok")},
               **{k: last[f"val_{k}"] for k in ("recon", "kl", "property")},
               "epochs": int(cinfo["metrics"]["epochs_run"]),
               "n_train": int(len(cinfo["split"]["train"])),
               "train_seconds": round(cinfo["metrics"]["wall_seconds"], 1),
               "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
        out["rows"].append(row)
    return out


#: training-set sizes of :func:`cell_count_study`, as multiples of the balanced training split
CELL_COUNT_FACTORS = (0.125, 0.25, 0.5, 1, 2, 4, 8, 16)


def _cell_count_sets(ds: dict, P, seed: int, factors) -> tuple[dict, dict, np.ndarray]:
    """The training sets of :func:`cell_count_study` as pool indices: ``{factor: (M,) int}``,
    the balanced split's ``val`` and ``test`` pool indices, and the pool indices inside no
    training set (the largest undersample excluded). A factor above 1 is the paper's
    undersampling of the pool at ``factor`` times its target, with the balanced set's own bins
    and random ranks, so each contains the smaller ones and the balanced set itself; its
    training set leaves out the balanced split's validation and test cells."""
    bal_index = ds["balanced_index"]
    sp = split(len(bal_index), seed)
    held = {k: bal_index[sp[k]] for k in ("val", "test")}
    out = np.concatenate(list(held.values()))
    props = np.column_stack([ds["all"][k] for k in PROPERTY_NAMES])
    train = bal_index[sp["train"]]
    sets, largest = {}, bal_index
    for f in sorted(factors):
        if not f > 0:
            raise ValueError(f"training-set factors must be positive, got {f!r}")
        if f <= 1:
            sets[f] = nested_subset(train, max(1, int(round(f * len(train)))), [seed, 13])
            continue
        bigger = balanced_undersample(props, int(round(f * P.randomnet_balanced)),
                                      stream(seed, "balanced"))  # fmt: skip
        if not np.isin(bal_index, bigger).all():
            raise RuntimeError("a larger undersample must contain the balanced set")
        sets[f], largest = np.setdiff1d(bigger, out), bigger
    outside = np.setdiff1d(np.arange(len(props)), largest)
    return sets, held, outside


def cell_count_study(scale: str = "paper", seed: int = 0, factors=CELL_COUNT_FACTORS,
                     progress: bool = False, readout: str = "paper",
                     natural: int = 20_000, full_epochs=()) -> dict:  # fmt: skip
    """How our forward model's test R^2 grows with the cells it trains on (``python -m
    trussdesign.studies cells``): is the gap to the paper's Poisson R^2 the count of cells?

    Our recipe (:func:`_regression_options`) trains on training sets of ``factors`` times the
    balanced training split (:func:`_cell_count_sets`): below 1 nested subsets of it for the
    preset's ``forward_paper_epochs``, above 1 the paper's undersampling of the same pool at a
    larger target for as many optimizer steps as the balanced training split gets (fewer
    epochs), so that a larger set is more cells, not more training. Every training is scored
    on the balanced split's test cells (the paper's measure; validation on its validation
    cells) and on ``natural`` pool cells that no training set holds. Factor 1 is the protocol
    study's "ours" row. The error ``1 - R^2`` of each property is fitted by a power law in the
    training-set size (:func:`~trussdesign.ml.scaling.fit_power_law`) and read at the paper's
    values (the cells our recipe would need). ``full_epochs``: factors above 1 (of
    ``factors``) also trained for the paper's epochs, continued from their same-steps run
    (:func:`_continue_run`; exact, the learning rate is constant), to tell the count of cells
    from the count of optimizer steps; these rows stay out of the fits. Cached under
    ``data/<scale>/deepdram-cells/``.

    Returns ``{"pool", "balanced", "natural_cells", "rows": [...], "fits": {property: {...}}}``:
    a row per factor and budget (``factor``, ``budget``: ``"epochs"`` the paper's epochs or
    ``"steps"`` the balanced split's optimizer steps, ``n_train``, ``epochs``, ``best_epoch``,
    ``r2`` (E11, E22, nu12, nu21), ``r2_overall``, ``r2_uniform``, ``natural_r2``,
    ``train_seconds``: of the whole training, a continued one included); a fit per
    property (the power law, ``paper`` its value, ``n_for_paper`` the cells it predicts for it
    and ``decades`` beyond the largest set).
    """
    import time

    from ..ml.scaling import epochs_for_steps, fit_power_law

    P = preset(scale)
    full = sorted({float(f) for f in full_epochs})
    if any(f <= 1 or f not in {float(g) for g in factors} for f in full):
        raise ValueError(f"full_epochs must be factors above 1 of {tuple(factors)}, got "
                         f"{tuple(full_epochs)}")  # fmt: skip
    ds = unit_cell_dataset(scale, seed, progress=progress, readout=readout)
    sets, held, outside = _cell_count_sets(ds, P, seed, factors)
    nat = np.sort(stream(seed, "cells_natural").choice(outside, min(natural, len(outside)),
                                                       replace=False))  # fmt: skip
    pool = ds["all"]
    Y = np.column_stack([pool[k] for k in PROPERTY_NAMES])
    ours = _regression_options(seed, readout).replace(epochs=P.forward_paper_epochs)
    n_base = len(sets[1]) if 1 in sets else len(split(len(ds["balanced_index"]), seed)["train"])
    steps = P.forward_paper_epochs * int(np.ceil(n_base / ours.batch_size))
    params = {"folder": ds["folder"].name, "device": _device(), "options": ours.key(),
              "readout": readout}  # fmt: skip
    root = artifact_folder(scale, "deepdram-cells", "cells", params, _version("cells-1"))
    out = {"pool": int(len(Y)), "balanced": int(len(ds["balanced_index"])),
           "natural_cells": int(len(nat)), "rows": [], "fits": {}}  # fmt: skip
    runs = [(f, "epochs" if f <= 1 else "steps") for f in sets]
    runs += [(f, "epochs") for f in sets if float(f) in full]
    for f, budget in runs:
        t0, train = time.perf_counter(), sets[f]
        folder = root / f"forward-x{f:g}"
        if budget == "steps":
            epochs = epochs_for_steps(steps, len(train), ours.batch_size)
        elif f <= 1:
            epochs = ours.epochs
        else:
            epochs, shorter = ours.epochs, folder
            folder = root / f"forward-x{f:g}-epochs"
            _continue_run(folder, shorter)
        rec = np.concatenate([train, held["val"], held["test"]])
        data = {"design": pool["design"][rec], **{k: pool[k][rec] for k in PROPERTY_NAMES}}
        n, nv = len(train), len(held["val"])
        sp = {"train": np.arange(n), "val": np.arange(n, n + nv),
              "test": np.arange(n + nv, len(rec))}  # fmt: skip
        model, scaler, info = train_forward(
            data, folder, ours.replace(epochs=epochs), split_index=sp,
            progress=progress, device=params["device"],
        )  # fmt: skip
        test = _scored(model, scaler, data["design"][sp["test"]], Y[held["test"]], predict)
        nat_m = _scored(model, scaler, pool["design"][nat], Y[nat], predict)
        m = info["metrics"]
        out["rows"].append({
            "factor": float(f), "budget": budget, "n_train": int(n),
            "epochs": int(m["epochs_run"]),
            "best_epoch": int(m["best_epoch"]),
            **{k: test[k] for k in ("r2", "r2_overall", "r2_uniform", "mse")},
            "natural_r2": nat_m["r2"], "train_seconds": round(m["wall_seconds"], 1),
            "seconds": round(time.perf_counter() - t0, 1),
        })  # fmt: skip
    rows = out["rows"][: len(sets)]  # the fits: one row per factor, full-epoch rows left out
    if len(rows) >= 2:
        x = [r["n_train"] for r in rows]
        for j, name in enumerate(PROPERTY_NAMES):
            fit = fit_power_law(x, [1.0 - r["r2"][j] for r in rows])
            paper = CELL_COUNT_PAPER_R2[name]
            need = fit.x_for(paper)
            beyond = None if need is None else fit.extrapolation(need)
            out["fits"][name] = {**fit.to_dict(), "paper": paper, "n_for_paper": need,
                                 "decades": beyond}  # fmt: skip
    return out


#: the paper's unit-cell forward model R^2 per property (Table S6, from the ledger), which
#: :func:`cell_count_study` reads its fits at
CELL_COUNT_PAPER_R2 = {
    name: PAPER[f"pahlavani2023.forward_r2_{'moduli' if name.startswith('E') else 'poisson'}"].value
    for name in PROPERTY_NAMES
}


def _continue_run(longer, shorter) -> None:
    """Start the run folder ``longer`` from the finished run ``shorter`` of the same options
    but fewer epochs (its last state, best weights and metrics log), so that ``fit`` continues
    it: with a constant learning rate that equals training the longer run from scratch. A
    ``longer`` run already started, or a ``shorter`` one not finished, is left alone."""
    import shutil
    from pathlib import Path

    longer, shorter = Path(longer), Path(shorter)
    if (longer / "last.pt").is_file() or not (shorter / "model.json").is_file():
        return
    longer.mkdir(parents=True, exist_ok=True)
    for name in ("best.pt", "metrics.jsonl", "last.pt"):  # last.pt last: it marks the start
        shutil.copyfile(shorter / name, longer / name)
