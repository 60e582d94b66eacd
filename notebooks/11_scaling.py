# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.7
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 11 · Does the gap close with scale? Learning curves of both papers' models
# (beyond both papers)
#
# At `default` our models sit below the papers' numbers: the truss VAE's stiffness $R^2$,
# link accuracy and prior validity (notebook 03), the Deep-DRAM forward model's Poisson's
# ratios and the CVAE (notebook 08). The papers train on more data and for more optimizer
# steps. Here each is varied alone, on this machine's budget:
#
# * **Truss VAE**: the preset's model (width, batch, learning rate, loss) on nested random
#   subsets of the training split at a fixed number of optimizer steps, and on the whole
#   training split for growing numbers of steps; every model on the same 2,000 test trusses.
# * **Deep-DRAM**: the forward model on nested subsets of the unit cells' training split at
#   fixed epochs, and on the largest for growing epochs (one training continued); the CVAE per
#   size with the forward model of that size, judged on held-out balanced cells.
#
# Each metric's error ($1 - R^2$, $1 -$ accuracy, $1 -$ validity) is fitted by a power law
# $a\,x^{-b}$ (`trussdesign.ml.scaling.fit_power_law`) and evaluated at the paper's size or
# steps. A power law has no floor, so its prediction is the *best* the trend allows: where it
# falls short of the paper's number, scale alone does not close the gap.
# (`trussdesign.pipelines.scaling`; the sizes are preset fields `scaling_*`.)

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import math

import matplotlib.pyplot as plt
import numpy as np

from trussdesign.ledger import PAPER
from trussdesign.ml.scaling import closes_with_scale, curve_summary, describe_curve, fit_curves
from trussdesign.notebooks import setup
from trussdesign.pipelines import (
    CVAE_METRICS,
    FORWARD_METRICS,
    VAE_METRICS,
    balanced_test_r2,
    cvae_point,
    deepdram_root,
    forward_curves,
    train_seconds_total,
    truss_dataset,
    unit_cell_dataset,
    vae_curves,
)
from trussdesign.plot import charts, savefig

scale, rec, P = setup(scale, results_path, "11_scaling", render3d=False)

# %% [markdown]
# ## Truss VAE: test metrics against training-set size and optimizer steps
# The paper's training set: 965,736 trusses less our test and validation sets (2,000 each);
# its optimizer steps: 200 epochs at batch 512 (Supp. Fig. 3, Supp. Table 1). Our presets
# train with their own batch and learning rate (notebook 03).

# %%
data = truss_dataset(scale, seed, progress=True)
by_size, by_steps, augmented, n_full = vae_curves(data, scale, seed)
paper_n = PAPER["zheng2023.dataset_size"].value - 2 * 2000
paper_steps = PAPER["zheng2023.epochs"].value * math.ceil(
    paper_n / PAPER["zheng2023.batch_size"].value
)
vae_fits = {
    "size": fit_curves(by_size, "n_train", VAE_METRICS, paper_n),
    "steps": fit_curves(by_steps, "steps", VAE_METRICS, paper_steps),
}
rec["vae"] = {"by_size": by_size, "by_steps": by_steps, "paper_n_train": paper_n,
              "paper_steps": paper_steps, "fixed_steps": P.scaling_vae_steps}  # fmt: skip
for name, (label, key) in VAE_METRICS.items():
    rec["vae"][name] = curve_summary(
        {axis: fits[name] for axis, fits in vae_fits.items()},
        [r[name] for r in by_size + by_steps], PAPER[key].value if key else None,
    )  # fmt: skip
    print(describe_curve(label, rec["vae"][name]))

# %%
fig, axes = plt.subplots(2, len(VAE_METRICS), figsize=(2.6 * len(VAE_METRICS) + 1.6, 5.4))
for col, (name, (label, key)) in enumerate(VAE_METRICS.items()):
    paper_value = PAPER[key].value if key else None
    for row, (rows, x, fits, px, xlabel) in enumerate((
        (by_size, "n_train", vae_fits["size"], paper_n, "training trusses"),
        (by_steps, "steps", vae_fits["steps"], paper_steps, "optimizer steps"),
    )):  # fmt: skip
        charts.learning_curve(
            [r[x] for r in rows], [r[name] for r in rows], fits[name]["fit"],
            (px, paper_value) if paper_value is not None else None, ax=axes[row, col],
            label=label, xlabel=xlabel,
        )  # fmt: skip
axes[0, 0].set_title(f"at {P.scaling_vae_steps:,} steps", loc="left", fontsize=8)
axes[1, 0].set_title(f"on {n_full:,} trusses", loc="left", fontsize=8)
fig.suptitle("truss VAE: test error against data (top) and optimizer steps (bottom)")
fig.tight_layout()
savefig(fig, "beyond_scaling_truss_vae", figures_dir, scale)

# %% [markdown]
# ## The axis permutations as data, at equal cost
# The mirrored octant cell's FE labels are exactly invariant under the six permutations of the
# axes: nodes relabelled, offsets and stiffness components permuted
# (`trussdesign.trusses.symmetry`, tested against the FE). Trained on a random permutation of
# each record per batch (`augment=True`; the stiffness scaler fitted on all six images), at the
# same optimizer steps as the curve above, so at the same cost, and evaluated on the same
# (unpermuted) test trusses.

# %%
plain = {r["n_train"]: r for r in by_size}
rec["augmentation"] = [
    {"n_train": r["n_train"], **{f"{m}_plain": plain[r["n_train"]][m] for m in VAE_METRICS},
     **{f"{m}_augmented": r[m] for m in VAE_METRICS}}
    for r in augmented
]  # fmt: skip
fig, axes = plt.subplots(1, len(VAE_METRICS), figsize=(12, 2.6))
for ax, (name, (label, _)) in zip(axes, VAE_METRICS.items(), strict=True):
    charts.paired_bars(
        [f"{r['n_train']:,}" for r in augmented], [plain[r["n_train"]][name] for r in augmented],
        [r[name] for r in augmented], ("plain", "6 axis permutations"), ax=ax,
        xlabel="training trusses", ylabel=label,
    )  # fmt: skip
handles, labels = axes[0].get_legend_handles_labels()
fig.legend(handles, labels, loc="upper right", ncol=2, frameon=False, fontsize=8)
fig.suptitle(f"truss VAE at {P.scaling_vae_steps:,} steps: plain against augmented", x=0.4)
fig.tight_layout()
savefig(fig, "beyond_scaling_truss_vae_symmetry", figures_dir, scale)
for r in rec["augmentation"]:
    change = [f"{m} {r[m + '_plain']:.3f} -> {r[m + '_augmented']:.3f}" for m in VAE_METRICS]
    print(f"{r['n_train']:>7,} trusses: " + "; ".join(change))

# %% [markdown]
# ## Deep-DRAM: the forward model and the CVAE against training cells and epochs
# The paper trains the forward model on its 81,569 balanced cells for 200 epochs (its training
# share is not stated; 80% of them, 65,255, is our split's share). Our curve draws from all
# the preset's cells (notebook 08 says why) and evaluates on the test split of all cells, as
# notebook 08 does; the CVAE's targets are the balanced cells in that test split.

# %%
cells = unit_cell_dataset(scale, seed, progress=True)
root = deepdram_root(scale, cells, seed)
fwd = forward_curves(cells, root, scale, seed)
cvae_rows = [
    cvae_point(cells, *fwd.models[n], n, P.scaling_cvae_epochs, root, scale, seed)
    for n in P.scaling_cvae_sizes
]
paper_cells = round(0.8 * PAPER["pahlavani2023.balanced_cells"].value)
paper_epochs = PAPER["pahlavani2023.epochs"].value
fwd_size = fit_curves(fwd.by_size, "n_train", FORWARD_METRICS, paper_cells)
fwd_epochs = fit_curves(fwd.by_epochs, "epochs", FORWARD_METRICS, paper_epochs)
cvae_size = fit_curves(cvae_rows, "n_train", CVAE_METRICS, paper_cells)
rec["deepdram"] = {"forward_by_size": fwd.by_size, "forward_by_epochs": fwd.by_epochs,
                   "cvae_by_size": cvae_rows, "paper_cells": paper_cells,
                   "paper_epochs": paper_epochs}  # fmt: skip
for name, (label, key) in {**FORWARD_METRICS, **CVAE_METRICS}.items():
    forward = name in FORWARD_METRICS
    fits = {"cells": fwd_size[name], "epochs": fwd_epochs[name]} if forward else {
        "cells": cvae_size[name]}  # fmt: skip
    rows = fwd.by_size + fwd.by_epochs if forward else cvae_rows
    rec["deepdram"][name] = curve_summary(fits, [r[name] for r in rows], PAPER[key].value)
    print(describe_curve(label, rec["deepdram"][name]))

# %% [markdown]
# The same test split, on the balanced cells in it only: the paper's test set is drawn from
# its balanced, flattened distribution. Does the test distribution account for the gap?

# %%
last = max(P.scaling_epoch_list)
row, model, model_scaler = fwd.at_epochs[last]
r2_balanced, n_balanced = balanced_test_r2(cells, model, model_scaler, seed)
rec["forward_balanced_test"] = {"epochs": last, "n_train": fwd.n_max, "cells": n_balanced,
                                "r2": [float(v) for v in r2_balanced],
                                "r2_all_cells": row["r2"]}  # fmt: skip
print(f"forward model, {last} epochs on {fwd.n_max:,} cells: R^2 on all test cells "
      f"{np.round(row['r2'], 3)}, on the {n_balanced:,} balanced test cells "
      f"{np.round(r2_balanced, 3)}")  # fmt: skip

# %%
fig, axes = plt.subplots(1, 5, figsize=(14, 2.9))
panels = [
    (fwd.by_size, "n_train", fwd_size, "r2_poisson", paper_cells, "training cells"),
    (fwd.by_size, "n_train", fwd_size, "r2_moduli", paper_cells, "training cells"),
    (fwd.by_epochs, "epochs", fwd_epochs, "r2_poisson", paper_epochs, "epochs"),
    (cvae_rows, "n_train", cvae_size, "r2_best_of_100", paper_cells, "training cells"),
    (cvae_rows, "n_train", cvae_size, "r2_best_of_100_fe", paper_cells, "training cells"),
]
for ax, (rows, x, fits, name, px, xlabel) in zip(axes, panels, strict=True):
    label, key = {**FORWARD_METRICS, **CVAE_METRICS}[name]
    rows = [r for r in rows if r[name] is not None]
    charts.learning_curve([r[x] for r in rows], [r[name] for r in rows], fits[name]["fit"],
                          (px, PAPER[key].value), ax=ax, label=label, xlabel=xlabel)  # fmt: skip
axes[0].set_title(f"forward, {P.scaling_forward_epochs} epochs", loc="left", fontsize=8)
axes[2].set_title(f"forward, {fwd.n_max:,} cells", loc="left", fontsize=8)
axes[3].set_title(f"CVAE, {P.scaling_cvae_epochs} epochs", loc="left", fontsize=8)
fig.tight_layout()
savefig(fig, "beyond_scaling_deepdram", figures_dir, scale)

# %% [markdown]
# ## What the trends say
# Per metric: the best measured value, what the fitted trend gives at the paper's size (at our
# fixed steps or epochs) and at the paper's steps or epochs (on our largest set), and the
# paper's number. "closes" when either prediction reaches the paper's value. A trend fitted on
# a decade or two and carried one or two decades further is an estimate, and the two axes are
# fitted apart (their effects need not add).

# %%
rec["closes_with_scale"] = closes_with_scale({"vae": rec["vae"], "deepdram": rec["deepdram"]})
for name, closes in rec["closes_with_scale"].items():
    print(f"{name:30s} {'closes' if closes else 'does not close'}")
# what the curves cost to train (each point's own wall time, kept with it): a rerun loads them
rec["train_seconds_total"] = train_seconds_total(by_size + by_steps + augmented, fwd, cvae_rows)

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("11_scaling", rec, scale))
