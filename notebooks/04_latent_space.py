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
# # 04 · The latent space: distributions, prior samples, PCA/t-SNE, neighbourhoods
# (Supp. Note 3.4.1, Supp. Figs. 5 and 9)
#
# The model of notebook 03 (trained here, or loaded from the cache when 03 ran first). We look
# at the distribution of latent means and standard deviations, decode samples of the prior
# $z \sim \mathcal N(0, I)$ and count how many are valid trusses: the paper's *validity score*
# (the decoded struts form one connected component, as the authors' code counts it) and our
# stricter ones (every rule of the training data's design space as decoded, and after a light
# repair that drops struts longer than those rules allow, keeps the largest connected
# component and drops dangling struts; the authors' scheme sets no length limit and allows
# crossing struts, the paper's text forbids both),
# project the latent means of the test set with PCA and t-SNE, and sample the neighbourhood
# $z = z_0 + \beta\varepsilon$ of one truss (Supp. eq. 11). Neighbourhood samples are checked by
# our FE, not by the predictor.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import matplotlib.pyplot as plt
import numpy as np
import torch
from sklearn.decomposition import PCA
from sklearn.manifold import TSNE

from trussdesign.notebooks import setup
from trussdesign.pipelines import preset_vae
from trussdesign.plot import charts, render, savefig
from trussdesign.vae.decode import data_conventions, decode_and_homogenize
from trussdesign.vae.evaluate import prior_samples
from trussdesign.vae.latent import neighbourhood
from trussdesign.vae.training import tensors

scale, rec, P = setup(scale, results_path, "04_latent_space")
rng = np.random.default_rng(seed)
data, model, scaler, info = preset_vae(scale, seed, progress=True)  # trained here if needed
conv = data_conventions(data)  # decoded designs are judged by the data's rules and FE
test = info["split"]["test"]
with torch.no_grad():
    t = tensors(data, test, scaler)
    mu, logvar = (v.numpy() for v in model.encode(t["a"], t["x"]))
sigma = np.exp(0.5 * logvar)
c = model.config

# %% [markdown]
# ## Latent means and standard deviations per dimension (Supp. Fig. 5a/b)
# Dimensions 1-8 are topology-specific, 9-40 shared, 41-48 geometry-specific.

# %%
fig, axes = plt.subplots(2, 1, figsize=(11, 4.6), sharex=True)
axes[0].boxplot(mu, showfliers=False)
axes[0].set_ylabel(r"$\mu_j$")
axes[1].boxplot(sigma, showfliers=False)
axes[1].set_ylabel(r"$\sigma_j$")
for ax in axes:
    ax.axvspan(0.5, c.topo + 0.5, color="C0", alpha=0.08)
    ax.axvspan(c.topo + c.shared + 0.5, c.d + 0.5, color="C2", alpha=0.08)
axes[1].set_xticks(range(1, c.d + 1, 4), range(1, c.d + 1, 4))
axes[1].set_xlabel("latent dimension (blue: topology-specific, green: geometry-specific)")
savefig(fig, "zheng2023_supfig5ab_latent_distributions", figures_dir, scale)
rec["active_dims"] = int((sigma.mean(0) < 0.5).sum())  # dimensions the model uses
print(f"{rec['active_dims']} of {c.d} dimensions have mean sigma < 0.5")

# %% [markdown]
# ## Decoding the prior (Supp. Fig. 5c) and the validity score

# %%
prior = prior_samples(model, P.vae_prior_samples, seed, conv["rules"])
valid, valid_rep, repaired = prior["valid"], prior["valid_repaired"], prior["repaired"]
rec["validity_connected"] = float(prior["connected"].mean())
rec["validity_raw"] = float(valid.mean())
rec["validity_repaired"] = float(valid_rep.mean())
print(f"validity score, the paper's measure (one connected component): "
      f"{100 * rec['validity_connected']:.1f}%; every constraint as decoded: "
      f"{100 * valid.mean():.1f}%, after repair {100 * valid_rep.mean():.1f}%")  # fmt: skip
show = [r for r, v in zip(repaired, valid_rep, strict=True) if v][:6]
if show:
    fig = charts.image_grid([render.snapshot(render.plot_truss(t)) for t in show],
                            [f"prior sample {k}" for k in range(len(show))])  # fmt: skip
else:
    fig, ax = plt.subplots(figsize=(4, 1))
    ax.text(0.5, 0.5, "no valid prior sample at this scale", ha="center")
    ax.set_axis_off()
savefig(fig, "zheng2023_supfig5c_prior_samples", figures_dir, scale)

# %% [markdown]
# ## PCA and t-SNE of the latent means (Supp. Fig. 9a)
# Coloured by strut radius (at fixed density, thin struts mean many or long struts).

# %%
pca = PCA(n_components=2, random_state=seed).fit(mu)
xy = pca.transform(mu)
emb = TSNE(n_components=2, random_state=seed, init="pca",
           perplexity=min(30, max(5, len(mu) // 4))).fit_transform(mu)  # fmt: skip
r = data["radius"][test]
fig, axes = plt.subplots(1, 2, figsize=(8, 3.4))
ev = pca.explained_variance_ratio_
for ax, pts, name, (lx, ly) in (
    (axes[0], xy, "PCA", (f"PC 1 ({100 * ev[0]:.0f}% of variance)", f"PC 2 ({100 * ev[1]:.0f}%)")),
    (axes[1], emb, "t-SNE", ("t-SNE 1", "t-SNE 2")),
):
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=r, s=3, cmap="viridis")
    ax.set_title(f"{name} of the test set's latent means")
    ax.set_xlabel(lx)
    ax.set_ylabel(ly)
    ax.set_xticks([])
    ax.set_yticks([])
fig.colorbar(sc, ax=axes, label="strut radius")
savefig(fig, "zheng2023_supfig9a_latent_pca_tsne", figures_dir, scale)
rec["pca_explained"] = pca.explained_variance_ratio_.tolist()

# %% [markdown]
# ## A neighbourhood in latent space (Supp. Fig. 9b/c), checked by FE
# Samples $z = z_0 + 0.05\,\varepsilon$ around one test truss (b: in the PCA plane, with a
# zoom on the neighbourhood, which is small on the scale of the test set); the decoded
# (repaired) structures are homogenized by our FE (c: the distinct ones, with their elastic
# surfaces on one scale). How many of the samples decode to distinct trusses measures how
# fast the decoder changes around $z_0$.

# %%
z0 = mu[0]
zs = neighbourhood(z0, 0.05, 6, rng)
near = decode_and_homogenize(model, zs, **conv)
ok = [t for t in near.trusses if t is not None]
rec["neighbourhood_valid"] = len(ok)
distinct = near.distinct()  # the same struts and offsets to 1e-3: one design
rec["neighbourhood_distinct"] = len(distinct)
p, p0 = pca.transform(zs), pca.transform(z0[None])[0]
fig = charts.neighbourhood_pca(xy, p0, p, ev, title=r"(b) samples around $z_0$, $\beta$ = 0.05")
savefig(fig, "zheng2023_supfig9b_neighbourhood_pca", figures_dir, scale)
if ok:
    C_near = near.C[distinct]
    fig = render.design_strip(
        [near.trusses[k] for k in distinct], C_near, [f"sample {k + 1}" for k in distinct],
        P.surface_resolution, values=[float(c) for c in C_near[:, 0, 0]],
        value_label="$C_{1111}$",
        title=f"(c) {len(distinct)} distinct trusses among {len(zs)} samples ({len(ok)} valid)",
    )  # fmt: skip
    savefig(fig, "zheng2023_supfig9c_neighbourhood_designs", figures_dir, scale)
    rec["neighbourhood_E1"] = near.C[near.valid][:, 0, 0].tolist()

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("04_latent_space", rec, scale))
