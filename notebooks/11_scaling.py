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

from trussdesign.deepdram.training import predict
from trussdesign.deepdram.training import split as forward_split
from trussdesign.ledger import PAPER
from trussdesign.ml.metrics import regression_metrics
from trussdesign.ml.scaling import fit_power_law
from trussdesign.networks import PROPERTY_NAMES
from trussdesign.notebooks import setup
from trussdesign.pipelines import (
    cvae_point,
    deepdram_root,
    forward_point,
    truss_dataset,
    unit_cell_dataset,
    vae_point,
)
from trussdesign.plot import charts, savefig
from trussdesign.vae.training import dataset_split

scale, rec, P = setup(scale, results_path, "11_scaling", render3d=False)


def curve(rows, x, metrics, paper_x):
    """Fit each metric's error against ``x`` (the rows where it is defined) and evaluate the
    fit at ``paper_x``; a trend whose error does not fall (exponent <= 0) predicts no gain
    (None), since carrying a growing error on would leave the metric's range."""
    out = {}
    for name in metrics:
        have = [r for r in rows if r[name] is not None]
        fit = fit_power_law([r[x] for r in have], [1.0 - r[name] for r in have])
        at_paper = float(fit.metric(paper_x)) if fit.b > 0 else None
        out[name] = {"fit": fit, "at_paper": at_paper,
                     "decades": fit.extrapolation(paper_x)}  # fmt: skip
    return out


def fmt(value):
    return "no gain" if value is None else f"{value:.3f}"


# %% [markdown]
# ## Truss VAE: test metrics against training-set size and optimizer steps
# The paper's training set: 965,736 trusses less our test and validation sets (2,000 each);
# its optimizer steps: 200 epochs at batch 512 (Supp. Fig. 3, Supp. Table 1). Our presets
# train with their own batch and learning rate (notebook 03).

# %%
data = truss_dataset(scale, seed, progress=True)
split = dataset_split(data["folder"], len(data["stiffness"]), seed)
n_full = len(split["train"])
# a size beyond the training split is the whole split: the same model as the steps curve's
# point at the same steps, so it is trained once
sizes = sorted({min(n, n_full) for n in P.scaling_vae_sizes})
by_size = [vae_point(data, n, P.scaling_vae_steps, scale, seed) for n in sizes]
by_steps = [vae_point(data, n_full, s, scale, seed) for s in P.scaling_vae_step_list]
paper_n = PAPER["zheng2023.dataset_size"].value - 2 * 2000
paper_steps = PAPER["zheng2023.epochs"].value * math.ceil(
    paper_n / PAPER["zheng2023.batch_size"].value
)
VAE_METRICS = {
    "r2_stiffness_min": ("stiffness $R^2$ (smallest of 9)", "zheng2023.r2_stiffness_min"),
    "link_accuracy": ("link accuracy (strut pairs)", None),
    "r2_offsets": ("free-offset $R^2$", None),
    "validity_connected": ("prior validity (one component)", "zheng2023.validity"),
    "validity_raw": ("prior validity (every constraint)", None),
}
vae_size = curve(by_size, "n_train", VAE_METRICS, paper_n)
vae_steps = curve(by_steps, "steps", VAE_METRICS, paper_steps)
rec["vae"] = {"by_size": by_size, "by_steps": by_steps, "paper_n_train": paper_n,
              "paper_steps": paper_steps, "fixed_steps": P.scaling_vae_steps}  # fmt: skip
for name, (label, key) in VAE_METRICS.items():
    rec["vae"][name] = {
        "exponent_size": vae_size[name]["fit"].b,
        "exponent_steps": vae_steps[name]["fit"].b,
        "at_paper_size": vae_size[name]["at_paper"],
        "at_paper_steps": vae_steps[name]["at_paper"],
        "measured_best": max(r[name] for r in by_size + by_steps),
        "paper": PAPER[key].value if key else None,
    }
    v = rec["vae"][name]
    print(
        f"{label:30s} best {v['measured_best']:.3f}; fit at the paper's size "
        f"{fmt(v['at_paper_size'])} (error ~ x^{-v['exponent_size']:.2f}), at its steps "
        f"{fmt(v['at_paper_steps'])} (x^{-v['exponent_steps']:.2f}); "
        + ("not in the paper" if v["paper"] is None else f"paper {v['paper']}")
    )

# %%
fig, axes = plt.subplots(2, len(VAE_METRICS), figsize=(2.6 * len(VAE_METRICS) + 1.6, 5.4))
for col, (name, (label, key)) in enumerate(VAE_METRICS.items()):
    paper_value = PAPER[key].value if key else None
    for row, (rows, x, fits, px, xlabel) in enumerate((
        (by_size, "n_train", vae_size, paper_n, "training trusses"),
        (by_steps, "steps", vae_steps, paper_steps, "optimizer steps"),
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
augmented = [
    vae_point(data, n, P.scaling_vae_steps, scale, seed, augment=True)
    for n in sorted({min(n, n_full) for n in P.scaling_vae_augment_sizes})
]
rec["augmentation"] = [
    {"n_train": r["n_train"], **{f"{m}_plain": plain[r["n_train"]][m] for m in VAE_METRICS},
     **{f"{m}_augmented": r[m] for m in VAE_METRICS}}
    for r in augmented
]  # fmt: skip
fig, axes = plt.subplots(1, len(VAE_METRICS), figsize=(12, 2.6))
width = 0.38
for ax, (name, (label, _)) in zip(axes, VAE_METRICS.items(), strict=True):
    pos = range(len(augmented))
    ax.bar([p - width / 2 for p in pos], [plain[r["n_train"]][name] for r in augmented], width,
           label="plain")  # fmt: skip
    ax.bar([p + width / 2 for p in pos], [r[name] for r in augmented], width,
           label="6 axis permutations")  # fmt: skip
    ax.set_xticks(list(pos), [f"{r['n_train']:,}" for r in augmented])
    ax.set_xlabel("training trusses")
    ax.set_ylabel(label)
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
n_max = max(P.scaling_cells)
# one training of the largest size, continued through the epoch counts in ascending order
chain = sorted({*P.scaling_epoch_list, P.scaling_forward_epochs})
at_epochs = {e: forward_point(cells, n_max, e, root, seed) for e in chain}
fwd_by_epochs = [at_epochs[e][0] for e in P.scaling_epoch_list]
fwd_by_size, forwards = [], {}
for n in P.scaling_cells:
    if n == n_max:
        row, *model = at_epochs[P.scaling_forward_epochs]
    else:
        row, *model = forward_point(cells, n, P.scaling_forward_epochs, root, seed)
    fwd_by_size.append(row)
    forwards[n] = model  # (model, scaler) of that size at the size curve's epochs
cvae_rows = [
    cvae_point(cells, *forwards[n], n, P.scaling_cvae_epochs, root, scale, seed)
    for n in P.scaling_cvae_sizes
]
paper_cells = round(0.8 * PAPER["pahlavani2023.balanced_cells"].value)
paper_epochs = PAPER["pahlavani2023.epochs"].value
FWD_METRICS = {
    "r2_moduli": ("forward $R^2$, moduli", "pahlavani2023.forward_r2_moduli"),
    "r2_poisson": ("forward $R^2$, Poisson's ratios", "pahlavani2023.forward_r2_poisson"),
    "r2_overall": ("forward $R^2$, overall", "pahlavani2023.forward_r2_overall"),
}
CVAE_METRICS = {
    "r2_best_of_100": ("CVAE best of 100 $R^2$", "pahlavani2023.cvae_r2_best_of_100"),
    "r2_best_of_100_fe": ("CVAE best of 100, by FE", "pahlavani2023.cvae_r2_best_of_100"),
}
fwd_size = curve(fwd_by_size, "n_train", FWD_METRICS, paper_cells)
fwd_epochs = curve(fwd_by_epochs, "epochs", FWD_METRICS, paper_epochs)
cvae_size = curve(cvae_rows, "n_train", CVAE_METRICS, paper_cells)
# the same test split, on the balanced cells in it only (the paper's test set is drawn from its
# balanced, flattened distribution): does the test distribution account for the gap?
last = max(P.scaling_epoch_list)
_, model, model_scaler = at_epochs[last]
split_test = forward_split(len(cells["all"]["design"]), seed)["test"]
balanced_test = cells["balanced_index"][np.isin(cells["balanced_index"], split_test)]
truth = np.column_stack([cells["all"][k][balanced_test] for k in PROPERTY_NAMES])
pred = predict(model, model_scaler, cells["all"]["design"][balanced_test])
r2_balanced = regression_metrics(truth, pred)["r2"]
rec["forward_balanced_test"] = {"epochs": last, "n_train": n_max, "cells": int(len(balanced_test)),
                                "r2": [float(v) for v in r2_balanced],
                                "r2_all_cells": at_epochs[last][0]["r2"]}  # fmt: skip
print(f"forward model, {last} epochs on {n_max:,} cells: R^2 on all test cells "
      f"{np.round(at_epochs[last][0]['r2'], 3)}, on the {len(balanced_test):,} balanced test cells "
      f"{np.round(r2_balanced, 3)}")  # fmt: skip
rec["deepdram"] = {"forward_by_size": fwd_by_size, "forward_by_epochs": fwd_by_epochs,
                   "cvae_by_size": cvae_rows, "paper_cells": paper_cells,
                   "paper_epochs": paper_epochs}  # fmt: skip
for name, (label, key) in {**FWD_METRICS, **CVAE_METRICS}.items():
    fits = {"at_paper_cells": (fwd_size if name in FWD_METRICS else cvae_size)[name]}
    if name in FWD_METRICS:
        fits["at_paper_epochs"] = fwd_epochs[name]
    rows = fwd_by_size + fwd_by_epochs if name in FWD_METRICS else cvae_rows
    rec["deepdram"][name] = {
        **{k: v["at_paper"] for k, v in fits.items()},
        **{k.replace("at_paper", "exponent"): v["fit"].b for k, v in fits.items()},
        "measured_best": max(r[name] for r in rows if r[name] is not None),
        "paper": PAPER[key].value,
    }
    v = rec["deepdram"][name]
    print(f"{label:34s} best measured {v['measured_best']:.3f}; fit at the paper's cells "
          f"{fmt(v['at_paper_cells'])}" + (f", at its epochs {fmt(v['at_paper_epochs'])}"
          if "at_paper_epochs" in v else "") + f"; paper {v['paper']}")  # fmt: skip

# %%
fig, axes = plt.subplots(1, 5, figsize=(14, 2.9))
panels = [
    (fwd_by_size, "n_train", fwd_size, "r2_poisson", paper_cells, "training cells"),
    (fwd_by_size, "n_train", fwd_size, "r2_moduli", paper_cells, "training cells"),
    (fwd_by_epochs, "epochs", fwd_epochs, "r2_poisson", paper_epochs, "epochs"),
    (cvae_rows, "n_train", cvae_size, "r2_best_of_100", paper_cells, "training cells"),
    (cvae_rows, "n_train", cvae_size, "r2_best_of_100_fe", paper_cells, "training cells"),
]
for ax, (rows, x, fits, name, px, xlabel) in zip(axes, panels, strict=True):
    label, key = {**FWD_METRICS, **CVAE_METRICS}[name]
    rows = [r for r in rows if r[name] is not None]
    charts.learning_curve([r[x] for r in rows], [r[name] for r in rows], fits[name]["fit"],
                          (px, PAPER[key].value), ax=ax, label=label, xlabel=xlabel)  # fmt: skip
axes[0].set_title(f"forward, {P.scaling_forward_epochs} epochs", loc="left", fontsize=8)
axes[2].set_title(f"forward, {n_max:,} cells", loc="left", fontsize=8)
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
verdicts = {}
for group, table in (("vae", rec["vae"]), ("deepdram", rec["deepdram"])):
    for name, v in table.items():
        if not isinstance(v, dict) or "paper" not in v or v["paper"] is None:
            continue
        predicted = [v[k] for k in v if k.startswith("at_paper") and v[k] is not None]
        verdicts[f"{group}.{name}"] = bool(predicted) and max(predicted) >= v["paper"]
        print(f"{group}.{name:20s} best {v['measured_best']:.3f}  predicted "
              f"{', '.join(f'{p:.3f}' for p in predicted) or 'no gain'}  paper {v['paper']}  "
              f"{'closes' if verdicts[f'{group}.{name}'] else 'does not close'}")  # fmt: skip
rec["closes_with_scale"] = verdicts
# what the curves cost to train (each point's own wall time, kept with it): a rerun loads them
vae_runs = {(r["n_train"], r["steps"], r["augment"]): r for r in by_size + by_steps + augmented}
points = [*vae_runs.values(), *[r for r in fwd_by_size if r["n_train"] != n_max], *cvae_rows]
# the largest forward model's chain: its wall time accumulates over the continued training
rec["train_seconds_total"] = float(sum(r["train_seconds"] for r in points)
                                   + at_epochs[max(chain)][0]["train_seconds"])  # fmt: skip

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("11_scaling", rec, scale))
