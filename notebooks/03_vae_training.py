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
# # 03 · The generative model: VAE with overlapping latent embedding (Supp. Notes 3.1-3.3)
#
# Two encoders read the adjacency upper triangle (378 values) and the 27 node features; their
# means and log-sigmas overlap in `shared` latent dimensions (main-text eq. 3), giving a latent
# of `topo + shared + geom` dimensions (8 + 32 + 8 = 48). Two decoders rebuild the adjacency
# (sigmoid, thresholded at 0.5) and the node features; a predictor maps the latent mean to the
# nine stiffness components. Loss: eq. 4 with a cyclical KL weight (Supp. Fig. 3) after a
# warm-up at zero KL weight for the first quarter of the epochs (our reading of "a linear
# function after 50 epochs" of 200); Adam, learning rate 5e-4, batch 512 at `scale="paper"`
# (smaller scales, with 10x to 3,000x fewer trusses: batch 128 at 1e-3, four times the
# optimizer steps per epoch).
#
# **Choices** (`trussdesign.vae.training`): adjacency reconstruction as binary cross-entropy (the
# Bernoulli likelihood of 0/1 data) instead of the squared error the paper writes; stiffness
# standardized per component (they span orders of magnitude and can be negative, so no log);
# hidden widths scaled by the preset's `vae_width` (1.0 = Supplementary Table 1). Node features
# of nodes without struts are undefined, so the encoder sees them zeroed and the loss ignores
# them. The node-feature squared error is weighted by `LAMBDA_X` = 300, a Gaussian decoder of
# the offsets with standard deviation 0.041: at the unit weight eq. 4 writes (a decoder standard
# deviation of 0.71, wider than the offsets' own spread of 0.15) the KL-optimal model ignores
# the geometry altogether.
#
# **Ablations that chose them** (measured once while developing, not re-run here): on 20,000
# trusses at the paper's batch and learning rate, the free-offset $R^2$ was 0.00 at unit
# weight and 0.52 with `LAMBDA_X`, link accuracy and raw validity unchanged; the zero-KL
# warm-up (20,000 trusses, 40 epochs, batch 128) took strut-pair accuracy from 69.9 to 71.1%
# and raw validity from 23 to 29%; batch 128 at 1e-3 instead of 512 at 5e-4 (20,000 trusses,
# 40 epochs) from 63 to 70%; 120 epochs on 20,000 trusses overfit the property predictor
# (training property loss 0.44 against 1.58 on validation).

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import time

import numpy as np

from trussdesign.core.elasticity import ORTHOTROPIC_COMPONENTS
from trussdesign.notebooks import setup
from trussdesign.pipelines import preset_vae
from trussdesign.plot import charts, render, savefig
from trussdesign.trusses import Truss
from trussdesign.trusses.dataset import trusses_of
from trussdesign.trusses.octant import NODES
from trussdesign.vae.decode import check_trusses, data_conventions, design_problems, repair
from trussdesign.vae.evaluate import evaluate_vae

scale, rec, P = setup(scale, results_path, "03_vae_training")

# %% [markdown]
# ## Training (8 / 32 / 8)

# %%
t0 = time.perf_counter()
data, model, scaler, info = preset_vae(scale, seed, progress=True)
conv = data_conventions(data)  # decoded designs are judged by the data's rules and FE
print(f"{len(data['stiffness'])} trusses; preset: {P.vae_epochs} epochs, width x{P.vae_width}, "
      f"batch {P.vae_batch_size}, learning rate {P.vae_lr}")  # fmt: skip
rec["train_seconds"] = info["metrics"]["wall_seconds"]
rec["samples_per_s"] = info["metrics"]["samples_per_s"]
hist = info["history"]
ep = [h["epoch"] for h in hist]
TERMS = {"recon_a": ("adjacency reconstruction", "binary cross-entropy"),
         "recon_x": ("node-offset reconstruction", "weighted squared error"),
         "property": ("stiffness prediction", "squared error (scaled)"),
         "kl": ("KL divergence", "nats per truss")}  # fmt: skip
fig = charts.training_curves_row(
    [{"history": hist, "key": k, "title": t, "ylabel": u} for k, (t, u) in TERMS.items()],
    figsize=(12, 2.8),
)
ax2 = fig.axes[3].twinx()
ax2.plot(ep, [h["train_beta"] for h in hist], "k:", lw=0.8)
ax2.set_ylabel(r"KL weight $\beta$")
fig.tight_layout()
savefig(fig, "zheng2023_supfig3_training_curves", figures_dir, scale)
print(f"trained in {rec['train_seconds']:.0f} s at {rec['samples_per_s']:.0f} samples/s")

# %% [markdown]
# ## Reconstruction and prediction on the test set (Supp. Figs. 6 and 7)
# Topology accuracy is reported over all candidate pairs (dominated by true zeros) and over the
# pairs that are a strut in the truth or the reconstruction. Beside each number, the trivial
# baseline on the same test trusses (`baseline_*`: no strut anywhere, the training mean), which
# the floors of `trussdesign.ledger` require the model to beat. Node-position $R^2$ is the paper's
# metric; since whole positions are dominated by the fixed nominal coordinates it is high even
# for a poor model, so we also report the $R^2$ of the free offsets alone (`r2_offsets`).

# %%
test = info["split"]["test"]
train = info["split"]["train"]
rec["n_trusses"], rec["n_test"] = int(len(data["stiffness"])), int(len(test))
ev = evaluate_vae(model, scaler, data, test, n_prior=P.vae_prior_samples, seed=seed,
                  train_index=train)  # fmt: skip
metrics = {k: v for k, v in ev.items() if not isinstance(v, np.ndarray)}
rec["test_metrics"] = metrics
for k, v in metrics.items():
    print(f"{k:32s} {v if isinstance(v, str) else np.round(v, 4)}")

used = data["adjacency"][test].any(axis=2)
pos_true = (NODES[None] + data["offsets"][test])[used]
pos_hat = (NODES[None] + ev["reconstructed_offsets"])[used]
fig = charts.parity_grid(pos_true, pos_hat, "xyz", ev["r2_positions"], figsize=(8, 2.8))
savefig(fig, "zheng2023_supfig6_node_reconstruction", figures_dir, scale)

fig = charts.parity_grid(data["stiffness"][test], ev["predicted_stiffness"],
                         ORTHOTROPIC_COMPONENTS, ev["r2_stiffness"], (2, 5), (12, 5))  # fmt: skip
savefig(fig, "zheng2023_supfig7_stiffness_prediction", figures_dir, scale)

# %% [markdown]
# ## Reconstructed versus true trusses
# Four test trusses (top) and their reconstructions through the latent mean (bottom).

# %%
pick = np.arange(4)
true = trusses_of(data, test[pick])
images = [render.snapshot(render.plot_truss(t)) for t in true]
for i in pick:
    t = Truss.from_triangle(ev["reconstructed_adjacency"][i], ev["reconstructed_offsets"][i])
    images.append(render.snapshot(render.plot_truss(t, color="#dd8452")) if t.n_struts else
                  np.full_like(images[0], 255))  # fmt: skip
fig = charts.image_grid(images, [f"test {i}" for i in pick] + ["reconstructed"] * 4, ncols=4)
savefig(fig, "zheng2023_supfig6b_reconstructed_trusses", figures_dir, scale)

# %% [markdown]
# ## Latent splits (Supplementary Table 2)
# The same model with other topology / shared / geometry splits, trained for the preset's
# `vae_ablation_epochs` (at `default` fewer than the main model's, to keep the main job within
# its hour), each against the 8/32/8 split trained exactly as long (the main model itself where
# the two lengths agree). The paper's values are in the comparison table below.

# %%
AE = P.vae_ablation_epochs
rec["ablation_epochs"] = AE


def scalars(e):
    return {k: v for k, v in e.items() if not isinstance(v, np.ndarray)}


def ablation(**changes):
    _, m, sc, inf = preset_vae(scale, seed, data=data, epochs=AE, **changes)
    return evaluate_vae(m, sc, data, test, n_prior=P.vae_prior_samples // 5, seed=seed,
                        train_index=inf["split"]["train"])  # fmt: skip


ev_ref = ev if AE == P.vae_epochs else ablation()
table = {"8/32/8": scalars(ev_ref)}
for split in ((20, 8, 20), (16, 16, 16), (4, 40, 4)):
    table["/".join(map(str, split))] = scalars(ablation(latent=split))
print(f"{AE} epochs each")
print(f"{'split':8s} {'acc(A)':>7s} {'R2 off':>7s} " + " ".join(f"{c[1:]:>6s}" for c in
                                                           ORTHOTROPIC_COMPONENTS))  # fmt: skip
for name, m in table.items():
    row = " ".join(f"{v:6.3f}" for v in m["r2_stiffness"])
    acc, r2x = m["adjacency_accuracy_all_pairs"], np.mean(m["r2_offsets"])
    print(f"{name:8s} {acc:7.4f} {r2x:7.3f} {row}")
rec["latent_splits"] = table

# %% [markdown]
# ## The reconstruction weight (Supplementary Fig. 8, Supplementary Table 3)
# The two test trusses whose reconstructed node positions are farthest from the truth (largest
# position error over their used nodes), true against reconstructed, with the elastic surfaces
# of both by FE (Supp. Fig. 8a); then the same model trained with the reconstruction loss
# weighted by $\lambda_{recon} = 5$ (Supplementary eq. 10), as long as the ablations above and
# against the same reference: positions against stiffness accuracy (Supp. Table 3), and its
# position parity plot (Supp. Fig. 8b).

# %%
err = np.linalg.norm(data["offsets"][test] - ev["reconstructed_offsets"], axis=2)
err = np.where(data["adjacency"][test].any(axis=2), err, 0.0).max(axis=1)
worst = np.argsort(err)[-2:][::-1]
shown, titles, values = [], [], []
for i in worst:
    recon = Truss.from_triangle(ev["reconstructed_adjacency"][i], ev["reconstructed_offsets"][i])
    for label, t in zip(("true", "reconstructed"), (trusses_of(data, test[[i]])[0], recon),
                        strict=True):  # fmt: skip
        if t.n_struts and design_problems(t, conv["rules"]):  # repaired, as decodes are
            t, label = repair(t, conv["rules"]), f"{label}, repaired"
        shown.append(t)
        titles.append(f"test {test[i]}: {label}")
        values.append(err[i] if label == "true" else np.nan)
checked = check_trusses(shown, **conv)  # valid as decoded designs are: spans, no mechanism
fig = render.design_strip(
    checked.trusses, checked.C, titles, resolution=P.surface_resolution, values=values,
    value_label="max position error",
    title="Supp. Fig. 8a: the two largest node-position errors, true and reconstructed (FE)",
)  # fmt: skip
savefig(fig, "zheng2023_supfig8a_outliers", figures_dir, scale)

# %%
e5 = ablation(lambda_recon=5.0)
rec["supp_table3"] = {
    str(w): {"r2_positions": e["r2_positions"], "r2_stiffness": e["r2_stiffness"],
             "r2_offsets": e["r2_offsets"]}
    for w, e in ((1, ev_ref), (5, e5))
}  # fmt: skip
pos_hat5 = (NODES[None] + e5["reconstructed_offsets"])[used]
title = r"Supp. Fig. 8b: node positions with $\lambda_{recon} = 5$"
fig = charts.parity_grid(pos_true, pos_hat5, "xyz", e5["r2_positions"], figsize=(8, 2.8),
                         title=title)  # fmt: skip
savefig(fig, "zheng2023_supfig8b_node_reconstruction_recon5", figures_dir, scale)
for w, t3 in rec["supp_table3"].items():
    print(
        f"lambda_recon = {w}: positions R^2 {np.round(t3['r2_positions'], 3)}, free offsets "
        f"{np.round(t3['r2_offsets'], 3)}, stiffness R^2 {np.round(t3['r2_stiffness'], 3)}"
    )

# %% [markdown]
# ## The authors' recipe and data
# The authors' public code trains the model differently from ours (`recipe="authors"`: their
# architecture, reparameterization, summed squared errors on raw stiffness with their
# per-component weights, KL weight 1, step-decayed learning rate; `docs/vae_recipes.md` lists
# every difference), and their FE most likely counted the struts on the mirror planes once
# per mirror image (`mirror_struts="doubled"`). Four combinations of data and recipe, scored
# with the paper's metrics; the validity is the paper's measure (the decoded struts form one
# connected component) beside our stricter two. At `default` the study is `make studies`'s
# (its record in `results/studies/`), at the other scales it trains here.

# %%
from IPython.display import Markdown, display

from trussdesign.pipelines.vae import recipe_study
from trussdesign.report import adopted_recipe, load_studies, recipe_table

if P.vae_recipe_study:
    rows = recipe_study(scale, seed, data=data, n_prior=P.vae_prior_samples // 5)
    study = {"rows": rows}
    adopted = [r for r in rows if (r["data"], r["recipe"]) == adopted_recipe(scale)]
    rec["recipe_study"] = {"rows": rows, "adopted": adopted[0]}
else:
    study = load_studies().get(f"recipe-{scale}")
if study is None:
    print(f"no published recipe study at scale {scale!r}: run `make studies`")
else:
    display(Markdown(recipe_table(study, adopted_recipe(scale))))

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("03_vae_training", rec, scale))
