"""Studies: comparisons too long for ``make figures``, run by ``make studies`` and published
under ``results/studies/`` (tracked; :mod:`trussdesign.report` generates the docs' tables from
them, as from the notebooks' records).

``python -m trussdesign.studies recipe [--scale S] [--seed N] [--publish]``
    The truss VAE's data x recipe study (:func:`trussdesign.pipelines.vae.recipe_study`): our
    paper-text generator with the merged strut count and the authors' scheme with the doubled
    count, each trained with our recipe and with the authors' (cached under ``data/<scale>/``,
    so a rerun only evaluates), scored with the paper's metrics and by the inverse design of
    Fig. 4 (the preset's settings; checked by FE; one search per ``--design-seeds``, default
    0 1 2). Writes
    ``build/studies/recipe-<scale>.json``; with ``--publish`` also
    ``results/studies/recipe-<scale>.json``.

``python -m trussdesign.studies extremes [--scale paper] [--seeds 0 5] [--generators paper]
[--workers W] [--publish]``
    The dataset's population and extremes under both strut counts (``mirror_struts`` merged
    and doubled): the preset's dataset (at ``paper``: 965,736 trusses, about 8 min per build
    on 2 workers) for each seed and generator, built under ``data/<scale>/`` (cached) and
    summarized (:func:`trussdesign.trusses.population.population_summary`). Writes
    ``build/studies/extremes-<scale>.json``; with ``--publish`` also ``results/studies/``,
    keeping the published rows of the generators and seeds not run again
    (:func:`merge_rows`).

``python -m trussdesign.studies readout [--scale paper] [--tilings N] [--publish]``
    Deep-DRAM's Poisson read-outs at the paper's sizes: the ``paper`` preset's unit cells
    (6 million, drawn as the paper draws them) and ``N`` (default 100,000) tilings of its
    balanced cells at the 100 even sizes, every read-out
    (:data:`~trussdesign.networks.specimen.READOUTS`) from the same FE: ranges, double-auxetic
    fractions, the Fig. 7 window (both ratios in -0.4 +- 0.1) and the tiling range
    extrapolated to the paper's 8,156,900. Tilings: the mirrored tiling of this package.
    Writes ``build/studies/readout-<scale>.json``; with ``--publish`` also
    ``results/studies/``.

``python -m trussdesign.studies designs [--scale default] [--seeds 0 1 2] [--refine-rounds R
...] [--publish]``
    The inverse design of Fig. 4 (notebook 06's settings) on the preset's model for several
    search seeds and FE-guided refinement budgets (rounds per radius; default the preset's):
    each target's best design by FE, how far beyond the training extreme, the conditioning of
    its stiffness (smallest over largest eigenvalue: no mechanism), and the
    same property read back from its exported JSON through ``trussdesign homogenize``.
    Writes ``build/studies/designs-<scale>.json``; with ``--publish`` also
    ``results/studies/``.

``python -m trussdesign.studies columns [--scale default] [--publish]``
    Can the preset's truss VAE reach the stiffest designs of its space? The stiffest column
    trusses along y (:func:`trussdesign.trusses.columns.stiffest_columns`, under the data's
    strut count) and, for reference, the training set's stiffest trusses by E22, each encoded
    and decoded by the preset's (seed 0) model
    (:func:`trussdesign.vae.evaluate.reconstruct_trusses`): wrong links, whether the decoded
    truss is valid and its E22 by FE. Writes ``build/studies/columns-<scale>.json``; with
    ``--publish`` also ``results/studies/``.

``python -m trussdesign.studies protocol [--scale paper] [--no-cvae] [--publish]``
    Deep-DRAM's unit-cell forward model and CVAE trained by the paper's protocol at the
    preset's size (at ``paper``: 81,569 balanced cells of 6 million, 200 epochs at 1e-4), the
    forward model also by our recipe on the same cells
    (:func:`trussdesign.pipelines.deepdram.protocol_study`; cached under ``data/<scale>/``).
    Writes ``build/studies/protocol-<scale>.json``; with ``--publish`` also
    ``results/studies/``.

``python -m trussdesign.studies sizesplit [--scale default] [--cells 120 480] [--flips rotate
mirror] [--publish]``
    Deep-DRAM's size-agnostic model under the paper's split
    (:func:`trussdesign.pipelines.deepdram.size_agnostic_paper_split`) for each tiling
    convention and count of cells: its R^2 beside the nearest-size look-up's, where the squared
    error lies over the tilings' widths, and how much of each property's variance is one cell's
    size dependence. Writes ``build/studies/sizesplit-<scale>.json``; with ``--publish`` also
    ``results/studies/``.

``python -m trussdesign.studies cvaeloss [--scale default] [--variants sum:1 mean:1 ...]
[--publish]``
    Deep-DRAM's CVAE by the paper's protocol under readings of its loss (eq. 5): each term
    summed or averaged over its entries, the property term weighted 1, 10 or 100
    (:func:`trussdesign.pipelines.deepdram.cvae_loss_study`; cached under ``data/<scale>/``).
    Writes ``build/studies/cvaeloss-<scale>.json``; with ``--publish`` also
    ``results/studies/``.

``python -m trussdesign.studies metrics [--scale paper] [--publish]``
    What Deep-DRAM's "overall R^2" and MSE are: every reading of R^2 and of the MSE's units
    tested against the pairs of overall R^2 and MSE the paper states for its unit-cell models
    (:func:`trussdesign.deepdram.analysis.metric_readings`), on the preset's balanced cells
    (at ``paper``: 81,286 of 6 million, as the paper draws them; about 2.5 min to build, then
    cached). Writes ``build/studies/metrics-<scale>.json``; with ``--publish`` also
    ``results/studies/``.

``python -m trussdesign.studies cells [--scale paper] [--factors F ...] [--full-epochs F ...]``
    Deep-DRAM's unit-cell forward model (our recipe) against the count of cells it trains on
    (:func:`trussdesign.pipelines.deepdram.cell_count_study`): subsets of the balanced
    training split and the paper's undersampling of the same pool at larger targets, all
    scored on the balanced test split; the power law of each property's error and the cells
    it predicts for the paper's R^2; ``--full-epochs`` factors above 1 also trained for the
    paper's epochs instead of the balanced split's optimizer steps. Writes
    ``build/studies/cells-<scale>.json``; with ``--publish`` also ``results/studies/``.

Each record carries ``_run``: scale, seed, the commit of the sources, the wall time of the
call and, per row, the wall time of its training (a cached training keeps the time it took
when it ran).
"""

from __future__ import annotations

import argparse
import json
import time

from .io.cache import atomic_write_text
from .paths import build_dir, results_dir

__all__ = [
    "run_recipe_study",
    "merge_rows",
    "run_extremes_study",
    "run_readout_study",
    "run_designs_study",
    "run_columns_study",
    "run_protocol_study",
    "run_sizesplit_study",
    "run_metrics_study",
    "run_cvae_loss_study",
    "run_cell_count_study",
    "study_path",
    "main",
]


def study_path(name: str, scale: str, published: bool = False):
    """Where a study's record lives: ``results/studies/`` (published) or ``build/studies/``."""
    folder = results_dir("studies") if published else build_dir() / "studies"
    return folder / f"{name}-{scale}.json"


def run_recipe_study(scale: str = "default", seed: int = 0, progress: bool = True,
                     design_seeds=(0, 1, 2)) -> dict:  # fmt: skip
    """The record of :func:`~trussdesign.pipelines.vae.recipe_study`: ``rows``, ``adopted``
    (the row of the combination the preset trains, :func:`~trussdesign.report.adopted_recipe`;
    the ledger's floors read it) and ``_run``."""
    from .notebooks import source_commit
    from .pipelines.vae import recipe_study
    from .report import adopted_recipe

    t0, commit = time.perf_counter(), source_commit()  # the code that runs, not the end's
    rows = recipe_study(scale, seed, progress=progress, design=True, design_seeds=design_seeds)
    run = {"scale": scale, "seed": seed, "commit": commit,
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    (adopted,) = [r for r in rows if (r["data"], r["recipe"]) == adopted_recipe(scale)]
    return {"rows": rows, "adopted": adopted, "_run": run}


def run_extremes_study(scale: str = "paper", seeds=(0, 5), generators=("paper",), workers=None,
                       progress: bool = True, geometry_sample: int = 2000) -> dict:  # fmt: skip
    """Population summaries of the preset's dataset per generator, strut count and seed:
    ``{"rows": [{generator, mirror_struts, seed, summary, build_seconds}], "_run": ...}``."""
    import numpy as np

    from .notebooks import source_commit
    from .pipelines.trusses import dataset_folder, truss_dataset
    from .trusses.dataset import dataset_info
    from .trusses.population import population_summary

    t0, commit = time.perf_counter(), source_commit()
    rows = []
    for generator in generators:
        for seed in seeds:
            for mirror_struts in ("merged", "doubled"):
                data = truss_dataset(scale, seed, progress, generator, mirror_struts,
                                     workers=workers)  # fmt: skip
                folder = dataset_folder(scale, seed, generator, mirror_struts)
                info = dataset_info(folder)["info"]
                rng = np.random.default_rng([seed, 29])
                summary = population_summary(data, rng, geometry_sample)
                rows.append({"generator": generator, "mirror_struts": mirror_struts,
                             "seed": seed, "summary": summary, "commit": commit,
                             "build_seconds": info.get("build_seconds")})  # fmt: skip
                del data
    run = {"scale": scale, "seeds": list(seeds), "commit": commit,
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return {"rows": rows, "_run": run}


def run_readout_study(scale: str = "paper", tilings: int = 100_000, seed: int = 0,
                      progress: bool = True, window=(-0.4, 0.1), flips=("mirror",),
                      flip_tilings: int = 10_000, workers=None) -> dict:  # fmt: skip
    """Every read-out's envelope over the preset's unit cells and ``tilings`` tilings of its
    balanced cells (``{"cells": {readout: ...}, "tilings": {readout: ...}, "_run": ...}``,
    each with :func:`~trussdesign.networks.envelope.envelope`'s numbers, the count in the
    Fig. 7 window and, for the tilings, the range extrapolated to the paper's set).

    Tilings are mirrored (:func:`~trussdesign.networks.network.tile`); with other ``flips``
    (:data:`~trussdesign.networks.network.FLIPS`), ``flip_tilings`` of the same tilings (a
    random subset, so at every size in proportion; all of them when ``flip_tilings`` covers
    the sample) are also built under each convention and measured the same way, the mirror's
    own subset beside them (``"tilings_by_flip"``)."""
    import hashlib

    import numpy as np

    from .networks.datasets import (
        TILING_SAMPLES_VERSION,
        build_tiling_samples,
        even_sizes,
        sample_tilings,
        stream,
    )
    from .networks.envelope import (
        PAPER_ENVELOPES,
        envelope,
        envelope_growth,
        extrapolated_range,
        nu_values,
        quadrant_shape,
    )
    from .networks.specimen import READOUTS
    from .notebooks import source_commit
    from .pipelines.artifacts import artifact_folder
    from .pipelines.deepdram import unit_cell_dataset
    from .presets import preset

    t0, commit = time.perf_counter(), source_commit()
    P = preset(scale)
    cells = unit_cell_dataset(scale, seed, progress=progress)
    designs = cells["balanced"]["design"]
    sizes = even_sizes(P.tiling_max)
    triples = sample_tilings(len(designs), sizes, tilings, stream(seed, "readout_study"))
    params = {
        "designs": hashlib.sha256(designs.tobytes()).hexdigest(),
        "triples": hashlib.sha256(triples.tobytes()).hexdigest(),
        "readout": "paper",
    }
    folder = artifact_folder(scale, "randomnet-tilings", "r", params, TILING_SAMPLES_VERSION)
    samples = build_tiling_samples(folder, designs, triples, sizes, progress=progress,
                                   workers=workers, flip="mirror").read()  # fmt: skip
    centre, half = window
    out = {"window": list(window), "balanced": int(len(designs)), "sizes": int(len(sizes))}

    def measure(recs, n_paper):
        n = len(recs["E11_rel"])
        grow = np.unique(np.geomspace(min(1000, n), n, 6).astype(int))
        res = {}
        for ro in READOUTS:
            e = envelope(recs, ro)
            n12, n21 = nu_values(recs, ro)
            inside = (np.abs(n12 - centre) <= half) & (np.abs(n21 - centre) <= half)
            g = envelope_growth(recs, ro, grow, np.random.default_rng([seed, 31]), repeats=10)
            ext = list(extrapolated_range(g, n_paper)) if len(grow) > 1 else None  # too few
            res[ro] = {**e, "window_count": int(inside.sum()), "extrapolated": ext,
                       "quadrants": quadrant_shape(n12, n21)}  # fmt: skip
        return res

    out["cells"] = measure(cells["all"], PAPER_ENVELOPES["cells"]["n"])
    out["tilings"] = measure(samples, PAPER_ENVELOPES["tilings"]["n"])
    others = [f for f in flips if f != "mirror"]
    if others:
        m = min(int(flip_tilings), len(triples))
        # the subset at random (the triples are sorted by size: their first ones would be the
        # smallest sizes only), kept in the sorted order
        sub = np.sort(stream(seed, "readout_flips").choice(len(triples), m, replace=False))
        out["flip_tilings"] = m
        out["flip_sizes"] = int(len(np.unique(triples[sub, 1:], axis=0)))
        out["tilings_by_flip"] = {
            "mirror": measure({k: v[sub] for k, v in samples.items()},
                              PAPER_ENVELOPES["tilings"]["n"])}  # fmt: skip
        for flip in others:
            f_folder = artifact_folder(scale, "randomnet-tilings", "r",
                                       {**params, "flip": flip, "n": m, "subset": "random"},
                                       TILING_SAMPLES_VERSION)  # fmt: skip
            recs = build_tiling_samples(f_folder, designs, triples[sub], sizes,
                                        progress=progress, flip=flip,
                                        workers=workers).read()  # fmt: skip
            out["tilings_by_flip"][flip] = measure(recs, PAPER_ENVELOPES["tilings"]["n"])
    out["_run"] = {"scale": scale, "seed": seed, "commit": commit, "tilings": int(tilings),
                   "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return out


def run_designs_study(scale: str = "default", seeds=(0, 1, 2), progress: bool = True,
                      refine_rounds=None) -> dict:  # fmt: skip
    """Fig. 4's inverse design for each search seed on the preset's (seed 0) model, for each
    FE-guided refinement budget of ``refine_rounds`` (rounds per neighbourhood radius,
    default the preset's ``design_refine_rounds``):
    ``{"rows": [{objective, seed, refine_rounds, refine_evaluated, best, training_extreme,
    beyond_percent, best_eigenvalue_ratio, read_back, seconds}], "_run": ...}`` (property
    units; ``read_back`` the property of the exported JSON homogenized again by the CLI's
    path)."""
    import numpy as np

    from .cli import homogenize_records
    from .notebooks import source_commit
    from .pipelines import preset_vae
    from .presets import preset
    from .trusses.structures import load_structures
    from .vae.inverse import fe_property, inverse_design

    t0, commit = time.perf_counter(), source_commit()
    P = preset(scale)
    data, model, scaler, info = preset_vae(scale, 0, progress=progress)
    train = info["split"]["train"]
    out_dir = build_dir() / "studies" / f"designs-{scale}"
    rows = []
    budgets = [P.design_refine_rounds] if refine_rounds is None else list(refine_rounds)
    for rounds, seed in ((r, s) for r in budgets for s in seeds):
        for name in ("maximize-E22", "minimize-nu21", "maximize-KV/GV"):
            res = inverse_design(model, scaler, data, name, train, n_init=P.design_init,
                                 steps=P.design_steps, refine_rounds=rounds,
                                 seed=seed)  # fmt: skip
            evaluated = 0 if res.refinement is None else res.refinement.evaluated
            row = {"objective": name, "seed": seed, "refine_rounds": int(rounds),
                   "refine_evaluated": int(evaluated), "best": res.value(res.best),
                   "training_extreme": res.training_extreme,
                   "beyond_percent": res.beyond_percent(res.best),
                   "seconds": round(res.seconds.get("total", 0.0), 1)}  # fmt: skip
            if res.best is not None:
                row.update(best_eigenvalue_ratio=res.path_checks(model, scaler)
                           ["best_eigenvalue_ratio"])  # fmt: skip
                stem = f"seed{seed}_rounds{rounds}_{name.replace('/', '_')}"
                files = res.export(out_dir / stem)
                (back,) = homogenize_records(load_structures(files["json"]))
                row["read_back"] = float(fe_property(res.property, np.array(back["C"])[None])[0])
            rows.append(row)
            if progress:
                print(res.describe(), flush=True)
    run = {"scale": scale, "seeds": list(seeds), "refine_rounds": budgets, "commit": commit,
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return {"rows": rows, "_run": run}


def run_columns_study(scale: str = "default", reference: int = 10,
                      progress: bool = True) -> dict:  # fmt: skip
    """The stiffest column trusses along y and the ``reference`` training trusses of largest
    E22, encoded and decoded by the preset's (seed 0) model:
    ``{"columns": [{columns, share, layer, E22, struts, wrong_links, decoded_valid,
    decoded_E22}], "training": [{index, E22, ...the same}], "conventions", "_run"}``
    (E22 in units of E_s; ``decoded_E22`` None where the decoded truss is not a valid
    design)."""
    import numpy as np

    from .core.elasticity import from_orthotropic_components
    from .core.homogenize import homogenize
    from .notebooks import source_commit
    from .pipelines import preset_vae
    from .trusses.columns import stiffest_columns
    from .trusses.dataset import trusses_of
    from .vae.decode import data_conventions
    from .vae.evaluate import reconstruct_trusses

    t0, commit = time.perf_counter(), source_commit()
    data, model, _, info = preset_vae(scale, 0, progress=progress)
    conv = data_conventions(data)

    def E22(C):
        return 1.0 / np.linalg.inv(C)[:, 1, 1]

    def rows(trusses, extra):
        rec = reconstruct_trusses(model, trusses, **conv)
        dec = np.full(len(trusses), np.nan)
        dec[rec["valid"]] = E22(rec["C"][rec["valid"]])
        return [{**e, "struts": int(s), "wrong_links": int(w), "decoded_valid": bool(v),
                 "decoded_E22": None if not v else float(d)}
                for e, s, w, v, d in zip(extra, rec["struts"], rec["wrong_links"],
                                         rec["valid"], dec, strict=True)]  # fmt: skip

    cols = stiffest_columns(axis=1, mirror_struts=conv["mirror_struts"])
    ts = [c["truss"] for c in cols]
    fe = E22(homogenize(ts, mirror_struts=conv["mirror_struts"], on_mechanism="raise").C)
    columns = rows(ts, [{"columns": c["columns"], "share": c["share"], "layer": c["layer"],
                         "E22": float(e)} for c, e in zip(cols, fe, strict=True)])  # fmt: skip
    train = np.asarray(info["split"]["train"])
    e_train = E22(from_orthotropic_components(data["stiffness"][train]))
    top = train[np.argsort(-e_train)[:reference]]
    training = rows(trusses_of(data, top), [{"index": int(i), "E22": float(e)} for i, e in
                                            zip(top, np.sort(e_train)[::-1][:reference],
                                                strict=True)])  # fmt: skip
    run = {"scale": scale, "seed": 0, "commit": commit,
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return {"columns": columns, "training": training, "conventions": conv, "_run": run}


def run_protocol_study(
    scale: str = "paper", seed: int = 0, cvae: bool = True, progress: bool = True
) -> dict:
    """The record of :func:`~trussdesign.pipelines.deepdram.protocol_study` with ``_run``."""
    from .notebooks import source_commit
    from .pipelines.deepdram import protocol_study

    t0, commit = time.perf_counter(), source_commit()
    out = protocol_study(scale, seed, progress=progress, cvae=cvae)
    out["_run"] = {"scale": scale, "seed": seed, "commit": commit,
                   "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return out


def run_sizesplit_study(scale: str = "default", cells=(120, 480), flips=("rotate", "mirror"),
                        seed: int = 0, progress: bool = True) -> dict:  # fmt: skip
    """Rows of :func:`~trussdesign.pipelines.deepdram.size_agnostic_paper_split` per tiling
    convention (``flips``) and count of ``cells``: ``flip``, ``cells``, ``sizes``, ``tilings``
    (train / validation / test), ``r2`` and ``r2_overall`` of the model and of the look-up,
    ``by_width``, ``within_cell_fraction``, ``train_seconds``; with ``_run``."""
    from .notebooks import source_commit
    from .pipelines.deepdram import size_agnostic_paper_split

    t0, commit = time.perf_counter(), source_commit()
    rows = []
    for flip in flips:
        for k in cells:
            info = size_agnostic_paper_split(scale, seed, progress=progress, cells=k,
                                             flip=flip)["info"]  # fmt: skip
            sp = info["split"]
            rows.append({
                "flip": flip, "cells": info["cells"], "sizes": info["sizes"],
                "tilings": [int(len(sp[k])) for k in ("train", "val", "test")],
                "r2": info["test"]["r2"], "r2_overall": info["test"]["r2_overall"],
                "lookup": {k2: info["lookup"][k2] for k2 in ("r2", "r2_overall")},
                "by_width": info["by_width"], "within_cell_fraction": info["within_cell_fraction"],
                "train_seconds": float(info["metrics"]["wall_seconds"]),
            })  # fmt: skip
            if progress:
                print(f"{flip} x {k} cells: R^2 {rows[-1]['r2_overall']:.3f} (look-up "
                      f"{rows[-1]['lookup']['r2_overall']:.3f})", flush=True)  # fmt: skip
    run = {"scale": scale, "seed": seed, "commit": commit,
           "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return {"rows": rows, "_run": run}


#: the fields that name an extremes-study row (:func:`merge_rows`)
EXTREMES_KEY = ("generator", "mirror_struts", "seed")


def run_metrics_study(scale: str = "paper", seed: int = 0, progress: bool = True) -> dict:
    """:func:`~trussdesign.deepdram.analysis.metric_readings` on the preset's balanced unit
    cells (the paper's test targets are a tenth of its balanced cells), scaled as the paper's
    training scales them (MinMax over the balanced cells), with the pool's and the balanced
    set's sizes, the scaler's ``data_min`` and ``data_range`` (4,) and ``_run``."""
    import numpy as np
    from sklearn.preprocessing import MinMaxScaler

    from .deepdram.analysis import metric_readings
    from .networks.specimen import PROPERTY_NAMES
    from .notebooks import source_commit
    from .pipelines.deepdram import unit_cell_dataset

    t0, commit = time.perf_counter(), source_commit()
    ds = unit_cell_dataset(scale, seed, progress=progress)
    y = np.column_stack([ds["balanced"][k] for k in PROPERTY_NAMES])
    scaler = MinMaxScaler().fit(y)
    out = metric_readings(y, (scaler.data_min_, scaler.data_range_))
    out.update(pool=int(len(ds["all"]["design"])), data_min=scaler.data_min_.tolist(),
               data_range=scaler.data_range_.tolist())  # fmt: skip
    out["_run"] = {"scale": scale, "seed": seed, "commit": commit,
                   "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return out


def run_cvae_loss_study(scale: str = "default", seed: int = 0, variants=None,
                        progress: bool = True) -> dict:  # fmt: skip
    """The record of :func:`~trussdesign.pipelines.deepdram.cvae_loss_study` with ``_run``;
    ``variants`` (reduction, weight) pairs, default
    :data:`~trussdesign.pipelines.deepdram.CVAE_LOSS_VARIANTS`."""
    from .notebooks import source_commit
    from .pipelines.deepdram import CVAE_LOSS_VARIANTS, cvae_loss_study

    t0, commit = time.perf_counter(), source_commit()
    out = cvae_loss_study(scale, seed, variants or CVAE_LOSS_VARIANTS, progress=progress)
    out["_run"] = {"scale": scale, "seed": seed, "commit": commit,
                   "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return out


def run_cell_count_study(scale: str = "paper", seed: int = 0, factors=None,
                         progress: bool = True, full_epochs=()) -> dict:  # fmt: skip
    """The record of :func:`~trussdesign.pipelines.deepdram.cell_count_study` with ``_run``;
    ``factors`` default :data:`~trussdesign.pipelines.deepdram.CELL_COUNT_FACTORS`;
    ``full_epochs`` the factors above 1 also trained for the paper's epochs."""
    from .notebooks import source_commit
    from .pipelines.deepdram import CELL_COUNT_FACTORS, cell_count_study

    t0, commit = time.perf_counter(), source_commit()
    out = cell_count_study(scale, seed, factors or CELL_COUNT_FACTORS, progress=progress,
                           full_epochs=full_epochs)  # fmt: skip
    out["_run"] = {"scale": scale, "seed": seed, "commit": commit,
                   "seconds": round(time.perf_counter() - t0, 1)}  # fmt: skip
    return out


def _variant(text: str) -> tuple:
    """``"sum:10"`` -> ("sum", 10.0): one CVAE loss variant of the command line."""
    reduction, _, weight = text.partition(":")
    try:
        return reduction, float(weight or 1.0)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a variant is REDUCTION:WEIGHT, got {text!r}") from None


def merge_rows(old: dict | None, new: dict, key=EXTREMES_KEY) -> dict:
    """``new`` with the rows of ``old`` (a record of the same study) that ``new`` did not
    measure again (same ``key`` fields), so that publishing one generator or seed keeps the
    others'. Each row keeps the ``commit`` it was measured at; ``_run`` lists every row's
    commit and the seeds of all rows."""
    if not old:
        return new
    if old.get("_run", {}).get("scale") != new["_run"]["scale"]:
        raise ValueError(f"cannot merge a {old['_run'].get('scale')!r} record into a "
                         f"{new['_run']['scale']!r} one")  # fmt: skip
    fresh = {tuple(r[k] for k in key) for r in new["rows"]}
    kept = [dict(r, commit=r.get("commit", old["_run"].get("commit"))) for r in old["rows"]
            if tuple(r[k] for k in key) not in fresh]  # fmt: skip
    rows = kept + new["rows"]
    run = dict(new["_run"], seeds=sorted({r["seed"] for r in rows}),
               commits=sorted({r["commit"] for r in rows}))  # fmt: skip
    return {**new, "rows": rows, "_run": run}


def _write(record: dict, name: str, scale: str, publish: bool) -> list:
    text = json.dumps(record, indent=1, default=float) + "\n"
    paths = [study_path(name, scale)] + ([study_path(name, scale, True)] if publish else [])
    for p in paths:
        p.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(p, text)
    return paths


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trussdesign.studies", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    sub = ap.add_subparsers(dest="study", required=True)
    r = sub.add_parser("recipe", help="the truss VAE: data x recipe (ours, the authors')")
    r.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--design-seeds", type=int, nargs="+", default=[0, 1, 2],
                   help="search seeds of each model's inverse design")  # fmt: skip
    r.add_argument("--publish", action="store_true", help="also write results/studies/")
    e = sub.add_parser("extremes", help="the dataset's extremes under both strut counts")
    e.add_argument("--scale", default="paper", choices=("ci", "default", "paper"))
    e.add_argument("--seeds", type=int, nargs="+", default=[0, 5])
    e.add_argument("--generators", nargs="+", default=["paper"],
                   choices=("paper", "authors", "authors-scripts"))  # fmt: skip
    e.add_argument("--workers", type=int, default=None, help="default: all cores")
    e.add_argument("--publish", action="store_true", help="also write results/studies/")
    o = sub.add_parser("readout", help="Deep-DRAM: every Poisson read-out at the paper's sizes")
    o.add_argument("--scale", default="paper", choices=("ci", "default", "paper"))
    o.add_argument("--tilings", type=int, default=100_000)
    o.add_argument("--flips", nargs="+", default=["mirror"],
                   choices=("mirror", "swapped", "rotate", "translate"),
                   help="tiling conventions (networks.FLIPS); others than the mirror on "
                        "--flip-tilings of the tilings, drawn at random")  # fmt: skip
    o.add_argument("--flip-tilings", type=int, default=10_000)
    o.add_argument("--workers", type=int, default=None, help="default: all cores")
    o.add_argument("--publish", action="store_true", help="also write results/studies/")
    d = sub.add_parser("designs", help="the truss VAE: Fig. 4's inverse design over seeds")
    d.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    d.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    d.add_argument("--refine-rounds", type=int, nargs="+", default=None,
                   help="FE-guided rounds per radius (default: the preset's)")  # fmt: skip
    d.add_argument("--publish", action="store_true", help="also write results/studies/")
    k = sub.add_parser("columns", help="the truss VAE: can it decode the stiffest column trusses")
    k.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    k.add_argument("--publish", action="store_true", help="also write results/studies/")
    q = sub.add_parser("protocol", help="Deep-DRAM: the paper's protocol at the paper's size")
    q.add_argument("--scale", default="paper", choices=("ci", "default", "paper"))
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--no-cvae", action="store_true", help="the forward models only")
    q.add_argument("--publish", action="store_true", help="also write results/studies/")
    z = sub.add_parser("sizesplit", help="Deep-DRAM: the size-agnostic model's paper split by "
                       "tiling convention and count of cells")  # fmt: skip
    z.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    z.add_argument("--seed", type=int, default=0)
    z.add_argument("--cells", type=int, nargs="+", default=[120, 480])
    z.add_argument("--flips", nargs="+", default=["rotate", "mirror"],
                   choices=("mirror", "swapped", "rotate", "translate"))  # fmt: skip
    z.add_argument("--publish", action="store_true", help="also write results/studies/")
    c = sub.add_parser("cvaeloss", help="Deep-DRAM: the CVAE under readings of its loss (eq. 5)")
    c.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    c.add_argument("--seed", type=int, default=0)
    c.add_argument(
        "--variants",
        type=_variant,
        nargs="+",
        default=None,
        help="REDUCTION:WEIGHT pairs (sum or mean; the property term's weight)",
    )
    c.add_argument("--publish", action="store_true", help="also write results/studies/")
    m = sub.add_parser("metrics", help="Deep-DRAM: which overall R^2 and MSE the paper states")
    m.add_argument("--scale", default="paper", choices=("ci", "default", "paper"))
    m.add_argument("--seed", type=int, default=0)
    m.add_argument("--publish", action="store_true", help="also write results/studies/")
    n = sub.add_parser("cells", help="Deep-DRAM: the forward model against its count of cells")
    n.add_argument("--scale", default="paper", choices=("ci", "default", "paper"))
    n.add_argument("--seed", type=int, default=0)
    n.add_argument("--factors", type=float, nargs="+", default=None,
                   help="training-set sizes, times the balanced training split")  # fmt: skip
    n.add_argument("--full-epochs", type=float, nargs="+", default=(),
                   help="factors above 1 also trained for the paper's epochs")  # fmt: skip
    n.add_argument("--publish", action="store_true", help="also write results/studies/")
    args = ap.parse_args(argv)
    from . import report

    if args.study == "recipe":
        record = run_recipe_study(args.scale, args.seed, design_seeds=args.design_seeds)
        table = report.recipe_table
    elif args.study == "designs":
        record = run_designs_study(args.scale, args.seeds, refine_rounds=args.refine_rounds)
        table = report.designs_study_table
    elif args.study == "columns":
        record, table = run_columns_study(args.scale), report.columns_study_table
    elif args.study == "protocol":
        record = run_protocol_study(args.scale, args.seed, cvae=not args.no_cvae)
        table = report.protocol_study_table
    elif args.study == "cvaeloss":
        record = run_cvae_loss_study(args.scale, args.seed, args.variants)
        table = report.cvae_loss_study_table
    elif args.study == "cells":
        record = run_cell_count_study(args.scale, args.seed, args.factors,
                                      full_epochs=args.full_epochs)  # fmt: skip
        table = report.cell_count_study_table
    elif args.study == "metrics":
        record, table = run_metrics_study(args.scale, args.seed), report.metrics_study_table
    elif args.study == "sizesplit":
        record = run_sizesplit_study(args.scale, args.cells, args.flips, args.seed)
        table = report.sizesplit_study_table
    elif args.study == "extremes":
        record = run_extremes_study(args.scale, args.seeds, args.generators, args.workers)
        published = study_path("extremes", args.scale, True)
        if args.publish and published.is_file():  # keep the other generators' and seeds' rows
            record = merge_rows(json.loads(published.read_text()), record)
        table = report.extremes_table
    else:
        record = run_readout_study(args.scale, args.tilings, flips=args.flips,
                                   flip_tilings=args.flip_tilings,
                                   workers=args.workers)  # fmt: skip
        table = report.readout_study_table
    for p in _write(record, args.study, args.scale, args.publish):
        print(f"wrote {p}")
    print(table(record))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
