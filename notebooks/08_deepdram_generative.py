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
# # 08 · Deep-DRAM: forward model and generative inverse design of unit cells
# (Pahlavani et al. 2023, sections 2.1-2.3, Fig. 2, Figs. S7 and S9)
#
# A forward model (MLP 500-376-252-128) predicts $(E_{11}, E_{22}, \nu_{12}, \nu_{21})$ of a
# 42-bit unit cell. A CVAE (recognition and reconstruction networks 512-260, latent size 8)
# generates designs for requested properties; its loss adds the MSE between the requested
# properties and the frozen forward model's prediction on the reconstruction (eqs. 3-5).
# Every design reported here is checked by our FE.
#
# **Choices** (docstrings of `trussdesign.deepdram.training` and `trussdesign.deepdram.models`):
# linear output layers where the paper lists ReLU; the forward model trains on all unit cells
# of the preset (our balanced undersample is about 10x smaller than the paper's 81,569) with
# learning rate 1e-3 for its shorter training, on the 8 mirror/rotation images of every cell
# (the FE properties are exactly invariant under them); the CVAE also trains on all cells
# and is evaluated on held-out *balanced* cells, whose flattened distribution matches the
# paper's test set.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import matplotlib.pyplot as plt
import numpy as np
import torch
from sklearn.manifold import TSNE
from sklearn.metrics import confusion_matrix

from trussdesign.deepdram.analysis import request_errors
from trussdesign.deepdram.design import evaluate_cvae
from trussdesign.deepdram.training import best_of, generate, predict
from trussdesign.ml.metrics import mean_baseline_r2
from trussdesign.networks import (
    PROPERTY_LABELS,
    PROPERTY_NAMES,
    from_design,
    specimen_test,
    unit_cell_properties,
)
from trussdesign.notebooks import setup
from trussdesign.pipelines import deepdram_models
from trussdesign.pipelines.deepdram import forward_trainings_record
from trussdesign.plot import charts, savefig

scale, rec, P = setup(scale, results_path, "08_deepdram_generative", render3d=False)
rng = np.random.default_rng(seed)
M = deepdram_models(scale, seed)
fwd, scaler, cvae = M.forward, M.scaler, M.cvae
bal = M.cells["balanced"]
LABELS = [PROPERTY_LABELS[k] for k in PROPERTY_NAMES]


def props(d):
    return np.column_stack([d[k] for k in PROPERTY_NAMES])


# %% [markdown]
# ## The unit-cell elastic properties model (Fig. S7)
# Test set: 10% of all cells, never seen in training; the paper's $R^2$ for the moduli and
# the Poisson's ratios are in the comparison table at the end.

# %%
t = M.forward_info["test"]
rec["forward_r2"] = t["r2"]
rec["forward_r2_overall"] = t["r2_overall"]
rec["forward_mae"] = t["mae"]
rec["forward_mse"] = t["mse"]
full = M.cells["all"]
test = M.forward_info["split"]["test"]
# the trivial model on the same split: the training mean of each property
rec["forward_r2_baseline"] = mean_baseline_r2(props(full)[M.forward_info["split"]["train"]],
                                              props(full)[test])  # fmt: skip
pred = predict(fwd, scaler, full["design"][test].astype(np.float32))
fig = charts.parity_grid(props(full)[test], pred, LABELS, t["r2"], figsize=(11, 2.8), s=1)
savefig(fig, "pahlavani2023_figs7_forward_model", figures_dir, scale)
print("forward model R^2:", np.round(t["r2"], 4), "overall", round(t["r2_overall"], 4))

# %% [markdown]
# **The paper's protocol.** The paper trains this model on the balanced undersample for 200
# epochs at learning rate 1e-4 with a ReLU output on MinMax-scaled targets
# (`pipelines.deepdram.PAPER_FORWARD`, the preset's `forward_paper_epochs`); ours trains on
# all cells, since our undersample is a preset size, at 1e-3 for the preset's
# `deepdram_epochs` on the symmetry images, with a linear output. Both trainings, each on its
# own test split (the paper's measure: a random 10% of its training set), and both on the
# cells that neither has seen in training (the all-cells test split minus the balanced
# model's training cells). Training curves (Fig. S6): the mean squared error of the scaled
# properties per epoch.

# %%
rec["forward_trainings"] = forward_trainings_record(M)
for k in ("all_cells", "balanced"):
    v = rec["forward_trainings"][k]
    print(f"{k:10s} n_train {v['n_train']:6d}, {v['epochs']} epochs: R^2 own test "
          f"{np.round(v['r2'], 3)}, common {np.round(v['r2_common'], 3)}")  # fmt: skip
fig = charts.training_curves_row(
    [{"history": M.forward_info["history"], "title": "forward model, ours, all cells",
      "ylabel": "MSE (scaled properties)"},
     {"history": M.forward_balanced_info["history"],
      "title": "forward model, the paper's protocol"}],
    sharey=True,
)  # fmt: skip
savefig(fig, "pahlavani2023_figs6_training_curves", figures_dir, scale)

# %% [markdown]
# ## The CVAE on held-out property vectors
# For each test property vector: one generated design, and the best of 100 as judged by the
# forward model (the paper's $R^2$: the comparison table at the end), against the best of 100
# random valid designs chosen the same way (the trivial generator,
# `deepdram.design.random_candidates`); then the best designs through our FE (forward model
# against FE, as the paper's Fig. S10). Also the F1 score of reconstructing test designs, the
# fraction of generated designs that are valid networks and how many of the 100 are distinct
# (`deepdram.design.evaluate_cvae`). Ours (all cells, the preset's `cvae_epochs`) beside the
# paper's protocol (the balanced cells, `forward_paper_epochs` at 1e-4, paired with the
# forward model of that protocol).

# %%
ctest = M.cvae_info["eval_index"][: P.cvae_eval_targets]
targets = props(bal)[ctest]
ev = evaluate_cvae(cvae, fwd, scaler, targets, seed, f1=M.cvae_info["reconstruction_f1"])
best, fe, ok = ev.pop("best"), ev.pop("fe"), ev.pop("ok")
rec["cvae"] = ev
# the paper's protocol: the CVAE trained on the balanced cells for the paper's epochs at 1e-4
# with eq. 5's unit weights, paired with the forward model of the same protocol, scored on
# the balanced cells of its own test split
pinfo = M.cvae_paper_info
ptargets = props(bal)[pinfo["split"]["test"][: P.cvae_eval_targets]]
pev = evaluate_cvae(M.cvae_paper, M.forward_balanced, M.forward_balanced_info["scaler"],
                    ptargets, seed, f1=pinfo["reconstruction_f1"])  # fmt: skip
rec["cvae_paper_protocol"] = {k: v for k, v in pev.items() if k not in ("best", "fe", "ok")}
rec["cvae_paper_protocol"]["epochs"] = int(pinfo["metrics"]["epochs_run"])
print(f"{'':30s} {'ours':>24s} {'paper protocol':>24s}")
for k, v in rec["cvae"].items():
    cells = ["none" if x is None else str(np.round(x, 3)) for x in (v, pev[k])]
    print(f"{k:30s} {cells[0]:>24s} {cells[1]:>24s}")

# %% [markdown]
# **Classes (Fig. S9).** Each test target and the FE of its best generated cell are classed as
# auxetic (one ratio negative), conventional (none) or double-auxetic (both), the paper's three
# classes; the confusion matrix counts how often the generated cell lands in the requested
# class (rows: requested, columns: FE of the generated cell).


# %%
def classes(p):
    neg = (p[:, 2] < 0).astype(int) + (p[:, 3] < 0).astype(int)
    return np.choose(neg, [1, 0, 2])  # 0 auxetic, 1 conventional, 2 double-auxetic


NAMES = ("auxetic", "conventional", "double-auxetic")
cm = confusion_matrix(classes(targets[ok]), classes(fe), labels=[0, 1, 2])
rec["confusion_matrix"] = cm.tolist()
rec["class_accuracy"] = float(np.trace(cm) / max(cm.sum(), 1))
fig, ax = plt.subplots(figsize=(3.6, 3.2))
im = ax.imshow(cm, cmap="Blues")
for (i, j), v in np.ndenumerate(cm):
    ax.text(j, i, str(v), ha="center", va="center", fontsize=8)
ax.set_xticks(range(3), NAMES, rotation=30, fontsize=7)
ax.set_yticks(range(3), NAMES, fontsize=7)
ax.set_xlabel("FE of the generated cell")
ax.set_ylabel("requested")
fig.colorbar(im, ax=ax, label="targets", shrink=0.8)
savefig(fig, "pahlavani2023_figs9_confusion_matrix", figures_dir, scale)
print("class accuracy", round(rec["class_accuracy"], 3))

# %% [markdown]
# ## Double-auxetic requests (Fig. 2b)
# Targets with $\nu_{12}, \nu_{21} \in (-1, -0.1)$ and $E_{11} = E_{22} \in (0, 0.25)$; best of
# 100 candidates each, then our FE. Grey: the training cells.

# %%
n_req = max(20, P.cvae_eval_targets // 2)
E = rng.uniform(0.005, 0.25, n_req)
nu = rng.uniform(-1.0, -0.1, (n_req, 2))
req = np.column_stack([E, E, nu])
d2, v2 = generate(cvae, scaler, req, 100, seed=seed + 1)
b2, p2, m2 = best_of(fwd, scaler, req, d2, v2)
ok2 = np.isfinite(m2)
fe2 = unit_cell_properties(b2[ok2])
fe2 = np.column_stack([fe2[k] for k in PROPERTY_NAMES])
double = (fe2[:, 2] < 0) & (fe2[:, 3] < 0)
rec["double_auxetic_fraction_fe"] = float(double.mean()) if len(double) else 0.0
fig, axes = plt.subplots(1, 2, figsize=(8, 3.6))
for ax, (a, b) in zip(axes, ((0, 1), (2, 3)), strict=True):
    ax.scatter(props(bal)[:, a], props(bal)[:, b], s=1, c="0.85", label="training cells")
    ax.scatter(req[:, a], req[:, b], s=6, marker="x", c="C0", alpha=0.5, label="requested")
    ax.scatter(fe2[:, a], fe2[:, b], s=8, c="C3", label="generated (FE)")
    ax.set_xlabel(LABELS[a])
    ax.set_ylabel(LABELS[b])
axes[0].legend(frameon=False, fontsize=7, markerscale=2)
savefig(fig, "pahlavani2023_fig2b_double_auxetic", figures_dir, scale)
print(
    f"{100 * rec['double_auxetic_fraction_fe']:.0f}% of the best designs are double-auxetic by FE"
)

# %% [markdown]
# ## Generated cells, deformed (Fig. 2c, Table S10)
# Left: three distinct generated cells (inside the design space) whose FE properties lie
# farthest from every training cell (in the scaled property space). Right: three different
# designs generated for one request, with similar properties; each titled with its numeral,
# the requested and the FE Poisson's ratios. 5% strain along 1 (top) and 2 (bottom), coloured
# by von Mises stress on one shared scale. Table S10's error: the relative FE error averaged
# over the four properties, $\frac{1}{4}\sum_k |p_k - p^*_k| / |p^*_k|$.

# %%
train_scaled = scaler.transform(props(bal))
gen_scaled = scaler.transform(fe2) if len(fe2) else np.zeros((0, 4))
dist = np.array([np.min(((train_scaled - g) ** 2).sum(1)) for g in gen_scaled])
order = np.argsort(dist)[::-1]
_, first = np.unique(b2[ok2][order], axis=0, return_index=True)  # distinct designs only
far = order[np.sort(first)][:3]
novel = list(b2[ok2][far])
k0 = int(np.argmin(np.where(ok2, m2, np.inf)))
cands = np.unique(d2[k0][v2[k0]], axis=0)
seen = {tuple(d.tolist()) for d in novel}  # the right-hand three differ from the left too
cands = [d for d in cands if tuple(d.tolist()) not in seen][:3]
picked = novel + list(cands)
requests = [req[ok2][i] for i in far] + [req[k0]] * len(cands)
tested = [specimen_test(from_design(design)) for design in picked]
table_s10 = request_errors(picked, requests, tested)
fig = charts.generated_cells(tested, table_s10)
savefig(fig, "pahlavani2023_fig2c_generated_cells", figures_dir, scale)
rec["table_s10"] = table_s10
rec["fig2c_distinct"] = len({tuple(d.tolist()) for d in picked}) == len(picked)
for row in table_s10:
    print(f"{row['struts']} struts, error {row['error_percent']:.1f}%")
rec["novel_distance"] = float(np.sort(dist)[-1]) if len(dist) else 0.0

# %% [markdown]
# ## The CVAE latent space (Fig. S9a)
# t-SNE of the latent means of test cells, coloured by class: conventional (both Poisson's
# ratios positive), auxetic (one negative), double-auxetic (both negative).

# %%
with torch.no_grad():
    ys = torch.as_tensor(scaler.transform(props(bal)[ctest]), dtype=torch.float32)
    mu, _ = cvae.encode(torch.as_tensor(bal["design"][ctest], dtype=torch.float32), ys)
cls = (props(bal)[ctest, 2] < 0).astype(int) + (props(bal)[ctest, 3] < 0).astype(int)
emb = TSNE(
    n_components=2, random_state=seed, init="pca", perplexity=min(30, max(5, len(mu) // 4))
).fit_transform(mu.numpy())
fig, ax = plt.subplots(figsize=(4, 3.6))
for c, name in enumerate(("conventional", "auxetic", "double-auxetic")):
    ax.scatter(emb[cls == c, 0], emb[cls == c, 1], s=4, label=name)
ax.legend(
    frameon=False,
    fontsize=7,
    ncols=3,
    loc="lower center",
    bbox_to_anchor=(0.5, 1.0),
    markerscale=2,
    handletextpad=0.2,
    columnspacing=0.8,
)
ax.set_xticks([])
ax.set_yticks([])
ax.set_xlabel("t-SNE 1")
ax.set_ylabel("t-SNE 2")
savefig(fig, "pahlavani2023_figs9a_cvae_latent_tsne", figures_dir, scale)

# %% [markdown]
# ## The paper's protocol at the paper's size
# The forward model and the CVAE above train at this scale's size. At the paper's own size
# (the `paper` preset's pool, balanced cells and epochs) they are the study of `make studies`
# (`python -m trussdesign.studies protocol --scale paper`, too long for this notebook; its
# record in `results/studies/`), shown here as published: the paper's protocol and our recipe
# on the same balanced cells, each on its own test split, its training split and cells of the
# natural distribution, and the CVAE of the paper's protocol paired with either forward model.

# %%
from IPython.display import Markdown, display  # noqa: E402

from trussdesign.report import comparison_table, load_studies, protocol_study_table  # noqa: E402

study = load_studies().get("protocol-paper")
if study is None:
    print("no published protocol study: run `make studies`")
else:
    display(Markdown(protocol_study_table(study)))
    display(Markdown(comparison_table("study:protocol", study, "paper")))

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
Markdown(comparison_table("08_deepdram_generative", rec, scale))
