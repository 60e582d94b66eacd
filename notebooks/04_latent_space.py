# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 04 · The latent space: distributions, prior samples, PCA/t-SNE, neighbourhoods
# (Supp. Note 3.4.1, Supp. Figs. 5 and 9)
#
# The model of notebook 03 (trained here, or loaded from the cache when 03 ran first). We look
# at the distribution of latent means and standard deviations, decode samples of the prior
# $z \sim \mathcal N(0, I)$ and count how many are valid trusses (the *validity score*, raw and
# after a light repair that drops struts longer than the design space allows, keeps the largest
# connected component and drops dangling struts),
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
from trussdesign.vae.decode import decode_and_homogenize
from trussdesign.vae.evaluate import prior_samples
from trussdesign.vae.latent import neighbourhood
from trussdesign.vae.training import tensors

rec, P = setup(scale, results_path)
rng = np.random.default_rng(seed)
data, model, scaler, info = preset_vae(scale, seed)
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
prior = prior_samples(model, P.vae_prior_samples, seed)
valid, valid_rep, repaired = prior["valid"], prior["valid_repaired"], prior["repaired"]
rec["validity_raw"] = float(valid.mean())
rec["validity_repaired"] = float(valid_rep.mean())
print(f"validity score: raw {100 * valid.mean():.1f}%, after repair {100 * valid_rep.mean():.1f}%"
      " (paper: 82.3%)")  # fmt: skip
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
for ax, pts, name in ((axes[0], xy, "PCA"), (axes[1], emb, "t-SNE")):
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=r, s=3, cmap="viridis")
    ax.set_title(name)
    ax.set_xticks([])
    ax.set_yticks([])
fig.colorbar(sc, ax=axes, label="strut radius")
savefig(fig, "zheng2023_supfig9a_latent_pca_tsne", figures_dir, scale)
rec["pca_explained"] = pca.explained_variance_ratio_.tolist()

# %% [markdown]
# ## A neighbourhood in latent space (Supp. Fig. 9b/c), checked by FE
# Samples $z = z_0 + 0.05\,\varepsilon$ around one test truss, drawn in the PCA plane; the
# decoded (repaired) structures are homogenized by our FE and shown with their elastic
# surfaces.

# %%
z0 = mu[0]
zs = neighbourhood(z0, 0.05, 6, rng)
near = decode_and_homogenize(model, zs)
ok = [t for t in near.trusses if t is not None]
rec["neighbourhood_valid"] = len(ok)
fig = plt.figure(figsize=(12, 5))
ax = fig.add_subplot(1, 4, 1)
ax.scatter(xy[:, 0], xy[:, 1], s=2, c="0.8")
p = pca.transform(zs)
ax.scatter(p[:, 0], p[:, 1], s=12, c="C0")
ax.scatter(*pca.transform(z0[None])[0], s=30, c="C3")
ax.set_title(r"$z_0$ (red) and samples, $\beta = 0.05$")
if ok:
    C_ok = near.C[near.valid]
    imgs = [render.snapshot(render.plot_truss(t)) for t in ok[:3]]
    imgs += [render.snapshot(render.plot_elastic_surface(C, resolution=P.surface_resolution))
             for C in C_ok[:3]]  # fmt: skip
    for k, img in enumerate(imgs):
        a = fig.add_subplot(2, 4, 2 + k + (k // 3) * 1)
        a.imshow(img)
        a.set_axis_off()
    rec["neighbourhood_E1"] = C_ok[:, 0, 0].tolist()
savefig(fig, "zheng2023_supfig9bc_neighbourhood", figures_dir, scale)
