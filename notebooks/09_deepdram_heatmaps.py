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
# # 09 · Deep-DRAM: size-agnostic model and the MSE heat maps of achievable tilings
# (Pahlavani et al. 2023, sections 2.4-2.5, Figs. 5 and S11-S12)
#
# The size-agnostic model (MLP 512-428-343-258-174-89) predicts the four properties of a
# $D_1 \times D_2$ tiling from the 42-bit cell and $(D_1, D_2)$. Deep-DRAM chains it to the CVAE:
# for a target $(E_{11}, E_{22}, \nu_{12}, \nu_{21})$ and a size, the CVAE proposes candidate
# cells, the size-agnostic model predicts their tilings, and the candidates are ranked by MSE to
# the target. Fig. 5b sweeps $E_{11} = E_{22} = 0.03\,E_b$ and $(\nu_{12}, \nu_{21})$ on the
# 14 x 14 grid $-1.0, -0.8, \dots, 1.6$ at two size groups; grey cells have no design with
# MSE $\le 0.1$.
#
# **Choices** (docstrings of `trussdesign.deepdram.design` and `.training`): the MSE is taken
# over the four properties in their own units (moduli as $E/E_b$), so the 0.1 threshold is an
# RMS error of 0.32; the size-agnostic model is trained on the preset's random (cell, size)
# tilings *plus* all unit cells as the $1 \times 1$ member of the family (the paper tiles all
# 81,569 cells at all 100 sizes, 8.2 million FE runs, which `scale="paper"` does), and it is
# tested on tilings only.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

from trussdesign.deepdram.analysis import (
    describe_by_width,
    fe_check_summary,
    fe_mse_maps,
    heatmap_fe_check,
)
from trussdesign.deepdram.design import (
    MSE_THRESHOLD,
    design_tiling,
    fe_check,
    heatmap_sizes,
    heatmap_targets,
    sweep,
    tiling_mse,
    within_tolerance,
)
from trussdesign.deepdram.training import generate, predict_sizes, seen_cells
from trussdesign.ml.metrics import regression_metrics
from trussdesign.networks import PROPERTY_LABELS, PROPERTY_NAMES
from trussdesign.networks.network import tile
from trussdesign.notebooks import setup
from trussdesign.pipelines import pipeline_models
from trussdesign.pipelines.deepdram import (
    paper_split_record,
    size_agnostic_paper_split,
    size_agnostic_record,
)
from trussdesign.plot import charts, savefig, widgets

scale, rec, P = setup(scale, results_path, "09_deepdram_heatmaps", render3d=False)
rng = np.random.default_rng(seed)
t0 = time.perf_counter()
models = pipeline_models(scale, seed)
rec["models_seconds"] = time.perf_counter() - t0
LABELS = [PROPERTY_LABELS[k] for k in PROPERTY_NAMES]

# %% [markdown]
# ## The size-agnostic model (Figs. S11-S12)
# Test set: 10% of the tilings, never seen in training (the paper's overall $R^2$: the
# comparison table at the end). Beside
# it, the $R^2$ of the training tilings' mean on the same test set (the floor to beat).

# %%
info, tl = models.size_info, models.tilings
test = info["split"]["test"]
pred = predict_sizes(
    models.size_model,
    models.size_scalers,
    tl["design"][test],
    tl["D1"][test],
    tl["D2"][test],
)
true = np.column_stack([tl[k][test] for k in PROPERTY_NAMES])
rec.update(size_agnostic_record(models))  # with the training mean's R^2, the floor to beat
fig = charts.parity_grid(true, pred, LABELS, info["test"]["r2"], figsize=(11, 2.8))
savefig(fig, "pahlavani2023_figs12_size_agnostic_model", figures_dir, scale)
fig = charts.training_curves(info["history"], title="size-agnostic model (Fig. S11)",
                             ylabel="MSE (scaled properties)")  # fmt: skip
savefig(fig, "pahlavani2023_figs11_training_curves", figures_dir, scale)
print(
    "size-agnostic R^2:",
    np.round(info["test"]["r2"], 4),
    "overall",
    round(info["test"]["r2_overall"], 4),
    f"({len(tl['D1'])} tilings)",
)

# %% [markdown]
# ### Which cells the test set holds, and the paper's split
# The test tilings above are a random tenth of the preset's (cell, size) samples, about one
# size per cell, so most test cells were never seen at any size: a strict test. The paper
# tiles every cell at all 100 sizes and holds out a random tenth of the tilings, so its test
# cells were seen at about 90 other sizes. Below, our model's test R^2 on seen and unseen
# cells, then the model trained as the paper trains it (`PAPER_SIZE_AGNOSTIC`: tilings only,
# learning rate 1e-4) on `size_split_cells` cells at every size, scored on its held-out
# sizes, beside the no-learning look-up of the same cell at its nearest training size (the
# bar this split sets), and where its Poisson error lies over the tilings' widths
# min(D1, D2) (`deepdram.analysis.error_by_width`; the study `sizesplit` in docs/deepdram.md
# compares the tiling conventions and counts of cells).

# %%
seen = seen_cells(tl["design"], info["split"]["train"], test)
rec["size_agnostic_seen_cells_fraction"] = float(seen.mean())
rec["size_agnostic_r2_by_cell"] = {
    name: regression_metrics(true[m], pred[m])["r2"] if m.sum() > 1 else None
    for name, m in (("seen", seen), ("unseen", ~seen))
}
ps = size_agnostic_paper_split(scale, seed)
pinfo, ptl = ps["info"], ps["tilings"]
rec["size_agnostic_paper_split"] = paper_split_record(ps)
ptest = pinfo["split"]["test"]
ppred = predict_sizes(ps["model"], ps["scalers"], ptl["design"][ptest], ptl["D1"][ptest],
                      ptl["D2"][ptest])  # fmt: skip
ptrue = np.column_stack([ptl[k][ptest] for k in PROPERTY_NAMES])
title = (f"the paper's split: {pinfo['cells']} cells x {pinfo['sizes']} sizes, a tenth of "
         "the tilings held out")  # fmt: skip
fig = charts.parity_grid(ptrue, ppred, LABELS, pinfo["test"]["r2"], figsize=(11, 2.8),
                         title=title, title_size=9)  # fmt: skip
savefig(fig, "pahlavani2023_figs12_size_agnostic_model_paper_split", figures_dir, scale)
print(f"ours: {seen.mean():.0%} of the test tilings' cells seen in training;",
      "R^2 seen", np.round(rec["size_agnostic_r2_by_cell"]["seen"], 3),
      "unseen", np.round(rec["size_agnostic_r2_by_cell"]["unseen"] or [], 3))  # fmt: skip
print("the paper's split: R^2", np.round(pinfo["test"]["r2"], 4), "overall",
      round(pinfo["test"]["r2_overall"], 4), "| look-up", np.round(pinfo["lookup"]["r2"], 4),
      "overall", round(pinfo["lookup"]["r2_overall"], 4))  # fmt: skip
print("\n".join(describe_by_width(pinfo["by_width"]["model"])))  # where its error lies

# %% [markdown]
# ## One inverse design and the cost of generation
# The paper times its CVAE generating $10^5$ cells on a workstation (the comparison table at
# the end); here the same count on this machine's CPU. Then one request at $4 \times 4$, its best
# candidates checked by FE.

# %%
t = time.perf_counter()
generate(models.cvae, models.scaler, np.array([[0.03, 0.03, 0.2, 0.2]]), 100_000, seed)
rec["generate_1e5_seconds"] = time.perf_counter() - t
target = np.array([0.03, 0.03, -0.2, 0.2])
one = design_tiling(models, target, 4, 4, n=P.deepdram_candidates, seed=seed)
fe_one = fe_check(one.designs[:5], 4, 4)
rec["single_design"] = {
    "candidates": one.generated,
    "valid": one.valid,
    "distinct": one.distinct,
    "seconds": one.seconds,
    "mse_model": one.mse[:5].tolist(),
    "mse_fe": tiling_mse(fe_one, target).tolist(),
}
print(
    f"10^5 candidates in {rec['generate_1e5_seconds']:.2f} s;",
    f"{one.distinct} distinct valid of {one.generated} for {target.tolist()}",
)
print(
    "best 5: model MSE",
    np.round(one.mse[:5], 4),
    "FE MSE",
    np.round(tiling_mse(fe_one, target), 4),
)

# %% [markdown]
# ## The sweep of Fig. 5b
# 196 targets at the square sizes $D_1 = D_2$ and the slender sizes $D_2 = 2$ (up to the
# preset's largest trained size), `deepdram_candidates` CVAE cells per target.

# %%
nu, targets = heatmap_targets()
groups = heatmap_sizes(P.tiling_max)
sizes = list(dict.fromkeys(groups["square"] + groups["slender"]))
sw = sweep(models, targets, sizes, n=P.deepdram_candidates, seed=seed, progress=True)
K = len(nu)
rec["sweep"] = {
    "seconds": sw.seconds,
    "targets": len(targets),
    "sizes": len(sizes),
    "generated": sw.generated,
    "valid": sw.valid,
    "distinct": sw.distinct,
    "predictions": sw.predictions,
    "designs_ranked": int(sw.distinct * len(sizes)),
}
accepted = (sw.mse <= MSE_THRESHOLD).mean(1)
rec["accepted_fraction"] = {f"{a}x{b}": float(f) for (a, b), f in zip(sizes, accepted, strict=True)}
print(
    f"sweep: {len(targets)} targets x {len(sizes)} sizes, {sw.generated:,} candidates,"
    f" {sw.distinct:,} distinct valid, {sw.seconds:.0f} s"
)

# %% [markdown]
# Beside each model map, the same targets' best designs tiled and homogenized by our FE
# (lower row of each pair): the region the FE accepts. The paper draws the model's maps; where
# the two differ, the model's acceptance is not yet a design.

# %%
fe_maps = fe_mse_maps(sw, targets, progress=True)
model_ok, fe_ok = sw.mse <= MSE_THRESHOLD, fe_maps <= MSE_THRESHOLD
rec["fe_accepted_fraction"] = {f"{a}x{b}": float(f)
                               for (a, b), f in zip(sizes, fe_ok.mean(1), strict=True)}  # fmt: skip
rec["fe_confirms_model"] = float((fe_ok & model_ok).sum() / max(1, model_ok.sum()))
print(f"FE accepts {100 * rec['fe_confirms_model']:.1f}% of the targets the model accepts")
fig = charts.mse_heatmap_grid(nu, {name: [sw.mse[sizes.index(s)] for s in groups[name]]
                                   for name in ("square", "slender")},
                              {name: [fe_maps[sizes.index(s)] for s in groups[name]]
                               for name in ("square", "slender")},
                              {name: groups[name] for name in ("square", "slender")})  # fmt: skip
savefig(fig, "pahlavani2023_fig5b_mse_heatmaps", figures_dir, scale)

# %% [markdown]
# The paper notes that for large square tilings the accepted region becomes symmetric about
# $\nu_{12} = \nu_{21}$ (isotropy of large square tilings), while $D_2 = 2$ stays anisotropic.
# Measured here as the fraction of targets whose acceptance agrees with their mirror target
# (the target with $\nu_{12}$ and $\nu_{21}$ exchanged).


# %%
def mirror_agreement(s):
    ok = (sw.mse[sizes.index(s)] <= MSE_THRESHOLD).reshape(K, K)
    return float((ok == ok.T).mean())


big = max(groups["square"])
rec["mirror_agreement"] = {
    "square_largest": mirror_agreement(big),
    "slender_largest": mirror_agreement(max(groups["slender"])),
}
print(rec["mirror_agreement"])

# %% [markdown]
# ## FE check of the heat maps
# For a sample of accepted targets at every size, the best design's tiling through our FE:
# the FE MSE beside the model's. **Acceptance that means what it says:** an MSE of 0.1 in raw
# units admits $\nu = (0, 0)$ for a target $(-0.4, -0.4)$, so an accepted auxetic corner of the
# maps need not hold an auxetic design. Beside the paper's MSE criterion we count the accepted
# designs whose FE properties lie within per-property tolerances of their target
# (`deepdram.design.TOLERANCES`: $\pm 0.01/0.6$ in $E/E_b$, $\pm 0.1$ in $\nu$, the paper's
# own Fig. 7 window).

# %%
rows = heatmap_fe_check(sw, targets, P.heatmap_fe_checks, rng)  # (D1, D2, t, model, FE, within)
rec["fe_check"] = fe_check_summary(rows)
best_within = within_tolerance(sw.predicted.reshape(-1, 4), np.tile(targets, (len(sizes), 1)))
rec["model_within_tolerance_fraction"] = {
    f"{a}x{b}": float(f)
    for (a, b), f in zip(sizes, best_within.reshape(len(sizes), -1).mean(1), strict=True)
}
fig, ax = plt.subplots(figsize=(3.4, 3.2))
charts.mse_parity(rows[:, 3], rows[:, 4], rows[:, 0] * rows[:, 1], MSE_THRESHOLD, ax=ax)
savefig(fig, "pahlavani2023_fig5b_fe_check", figures_dir, scale)
print(rec["fe_check"])

# %% [markdown]
# **Ask for a tiling.** In JupyterLab (`make lab`) this form sends any target and size through
# the pipeline: CVAE candidates, the size-agnostic model's ranking, and the FE check of the
# best five; the best tiling is drawn. Batch runs show no form.


# %%
def request(E11, E22, nu12, nu21, D1, D2):
    target = np.array([E11, E22, nu12, nu21])
    r = design_tiling(models, target, D1, D2, n=P.deepdram_candidates, seed=seed)
    fe = fe_check(r.designs[:5], D1, D2)
    for k, (m, f) in enumerate(zip(r.mse[:5], tiling_mse(fe, target), strict=True)):
        print(f"#{k + 1}: model MSE {m:.4f}, FE MSE {f:.4f}, FE {np.round(fe[k], 3)}")
    net = tile(r.designs[0], D1, D2)
    fig = charts.plot_network(net.nodes, net.edges)
    fig.axes[0].set_title(f"best {D1} x {D2} tiling, FE MSE {tiling_mse(fe[:1], target)[0]:.3f}")
    widgets.show(fig)


sizes_max = P.tiling_max
widgets.controls(request, E11=(0.0, 0.1, 0.005), E22=(0.0, 0.1, 0.005), nu12=(-1.0, 1.6, 0.1),
                 nu21=(-1.0, 1.6, 0.1), D1=(2, sizes_max, 2), D2=(2, sizes_max, 2),
                 values={"E11": 0.03, "E22": 0.03, "nu12": -0.2, "nu21": 0.2, "D1": 4,
                         "D2": 4})  # fmt: skip

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("09_deepdram_heatmaps", rec, scale))
