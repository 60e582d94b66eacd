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
# # 02 · The truss design space and its dataset (Fig. 1c/d, Supp. Note 1)
#
# Zheng, Kumar & Kochmann (2023) grow a design space from elementary lattices: random
# perturbation chains (insert/remove nodes and struts, re-draw node offsets
# $\lambda \sim \mathcal U(-0.5, 0.5)$) form a preliminary library, and superposing two random
# library trusses gives the dataset. Every truss must be one connected component, have no
# strut longer than $\sqrt3/2$ and no dangling node; crossing struts are split by a node.
#
# **Two generators** (`trussdesign.trusses.generators`): `"paper"` follows that text;
# `"authors"` re-implements the authors' public scripts (four starting lattices, one re-wiring
# step, 20 independent geometries per superposed pair, only the connectivity and six-face
# filters). Both are built here and compared with the paper's stated numbers. The presets
# train on `"authors"`, labelled with the struts of the mirror planes counted once per mirror
# image (`mirror_struts="doubled"`): of the four data x recipe combinations that notebook 03
# compares, it comes closest to the paper (docs/vae_recipes.md).
#
# **Choices made in `"paper"`** (`trussdesign.trusses.design_space`): a node used by both
# parents takes the mean of their offsets; a crossing is split by the free candidate node of
# the matching type, otherwise the truss is rejected (and counted); and a truss must touch all
# six octant faces, since otherwise its mirrored lattice has zero stiffness in some mode (a
# mechanism) that no label could describe. Labels: FE homogenization at $\rho = 0.15$,
# $E_s = 1$, $\nu_s = 0.3$, Timoshenko beams.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

from trussdesign.core.elasticity import from_orthotropic_components
from trussdesign.notebooks import setup
from trussdesign.pipelines import cached_dataset, truss_dataset
from trussdesign.plot import charts, render, savefig
from trussdesign.trusses import population
from trussdesign.trusses.dataset import dataset_info, trusses_of
from trussdesign.trusses.design_space import REJECTION_LABELS

scale, rec, P = setup(scale, results_path, "02_design_space")
rng = np.random.default_rng(seed)
G_S = 1.0 / (2 * 1.3)  # shear modulus of the base material
RHO = 0.15

# %% [markdown]
# ## Build (or load) the dataset
# Shards run on all local cores (or a Dask cluster: `trussdesign dataset build --scheduler`);
# a second run loads from `data/<scale>/`.

# %%
t0 = time.perf_counter()
data = truss_dataset(scale, seed, progress=True)
seconds = time.perf_counter() - t0
info = dataset_info(data["folder"])
stats = info["info"]["stats"]
n = len(data["stiffness"])
rec["n_trusses"] = n
rec["build_or_load_seconds"] = seconds
rec["counts"] = {**stats, "cross_shard_duplicates": info["info"]["cross_shard_duplicates"]}
rec["library"] = info["info"]["library"]["library"]
print(f"{n} unique trusses in {seconds:.1f} s (library of {rec['library']} trusses)")
for k, v in sorted(stats.items()):
    print(f"  {k:40s} {v}")

# %% [markdown]
# ## Dataset statistics
# Struts and used nodes per octant truss, and why candidates were rejected.

# %%
fig, axes = plt.subplots(1, 3, figsize=(12, 3.0))
axes[0].hist(data["n_struts"], bins=np.arange(0, data["n_struts"].max() + 2) - 0.5, color="C0")
axes[0].set_xlabel("struts per octant")
axes[1].hist(data["n_nodes"], bins=np.arange(0, 29) - 0.5, color="C1")
axes[1].set_xlabel("used nodes per octant")
for ax in axes[:2]:
    ax.set_ylabel("trusses")
reasons = {k.removeprefix("rejected_"): v for k, v in stats.items() if k.startswith("rejected_")}
reasons["duplicates"] = stats.get("duplicates", 0) + info["info"]["cross_shard_duplicates"]
labels = [REJECTION_LABELS.get(k, k.replace("_", " ")) for k in reasons]
axes[2].barh(labels, list(reasons.values()), color="C2")
axes[2].set_xscale("log")
axes[2].set_ylabel("rejection rule")
axes[2].set_xlabel(f"candidates rejected (of {stats['generated']:,} generated)")
fig.tight_layout()
savefig(fig, "zheng2023_supnote1_dataset_statistics", figures_dir, scale)
rec["struts_mean"] = float(data["n_struts"].mean())

# %% [markdown]
# ## From well-known to unconventional (Fig. 1c)
# Trusses spread over the universal anisotropy index $A^U$ (0 = isotropic), with their mirrored
# unit cells and their elastic surfaces $E(\mathbf d)$.

# %%
order = np.argsort(data["A_U"])
picks = order[np.linspace(0, n - 1, 6).astype(int)]
trusses = trusses_of(data, picks)
cells = [render.snapshot(render.plot_truss(t)) for t in trusses]
surfaces = [
    render.snapshot(
        render.plot_elastic_surface(
            from_orthotropic_components(data["stiffness"][k]), resolution=P.surface_resolution
        )
    )
    for k in picks
]
titles = [f"A^U={data['A_U'][k]:.2f}, {data['n_struts'][k]} struts" for k in picks]
fig = charts.image_grid(cells + surfaces, titles + [""] * len(picks), ncols=len(picks))
savefig(fig, "zheng2023_fig1c_gallery", figures_dir, scale)

# %% [markdown]
# ## The property cloud (Fig. 1d)
# Directional Young's moduli and shear moduli of randomly drawn structures (normalized by
# $E_s$ and $G_s$), with their projections; marker size $\propto$ strut radius, colour = Voigt
# bulk modulus. The axes end at the data (the Voigt bound $\rho$ of each modulus, all material
# aligned with the load, lies beyond them and is given in the title); the structures with the
# largest modulus along each axis are ringed, numbered and drawn below (the paper's extreme
# examples).

# %%
m = min(P.property_cloud, n)
sel = rng.choice(n, size=m, replace=False)
size = 30 * (data["radius"][sel] / data["radius"].max()) ** 2
panels, extremes = [], []
for key, norm, names in (("E", 1.0, ("11", "22", "33")), ("G", G_S, ("23", "31", "12"))):
    vals = data[key][sel] / norm
    labels = [f"${key}_{{{c}}}/{key}_s$" for c in names]
    panels.append((vals, labels))
    for i in range(3):
        b = int(np.argmax(vals[:, i]))
        extremes.append((sel[b], f"{len(extremes) + 1}: max {labels[i]} = {vals[b, i]:.3f}"))
images = [render.snapshot(render.plot_truss(trusses_of(data, [k])[0])) for k, _ in extremes]
titles = [title for _, title in extremes]
fig = charts.property_cloud(panels, data["K_V"][sel], size, images, titles)
fig.suptitle(f"{m} random structures at relative density {RHO} (Voigt bound: {RHO} for each "
             "modulus, beyond the axes); 1-6: the extremes, drawn below")  # fmt: skip
savefig(fig, "zheng2023_fig1d_property_cloud", figures_dir, scale)
rec["fig1d_extremes"] = titles

# %% [markdown]
# ## Two generators side by side
# The same size, seed and FE labels (the preset's strut count,
# `P.dataset_mirror_struts`); `"authors"` is the scheme of the authors' public scripts
# (`trussdesign.trusses.authors`). Strut lengths and crossings are counted on a sample of
# 2,000 trusses each (the paper's text forbids both; the scripts do not check them).

# %%
t0 = time.perf_counter()
other_generator = "paper" if P.dataset_generator == "authors" else "authors"
other = truss_dataset(scale, seed, progress=True, generator=other_generator)
rec["other_build_or_load_seconds"] = time.perf_counter() - t0
sets = {g: data if g == P.dataset_generator else other for g in ("paper", "authors")}
pops = {g: population.population_summary(d, np.random.default_rng(seed)) for g, d in sets.items()}
stated = {k: v for k, (v, _) in population.PAPER_POPULATION.items()}
rec["generators"] = pops
infos = {g: dataset_info(d["folder"])["info"] for g, d in sets.items()}
rec["authors_counts"] = infos["authors"]["stats"]
# wall time of each build as its manifest recorded it (None for a set built before that)
rec["build_seconds"] = {g: i.get("build_seconds") for g, i in infos.items()}
print(f"{'':38s} {'paper text':>20s} {'authors scripts':>20s} {'paper states':>16s}")
for label, cells, paper in population.summary_rows(pops):
    print(f"{label:38s} {cells[0]:>20s} {cells[1]:>20s} {paper:>16s}")

# %% [markdown]
# Population histograms of the two generators (same N).

# %%
fig, axes = plt.subplots(1, 4, figsize=(14, 3.2), layout="constrained")
fields = (
    ("struts per octant truss", lambda d: d["n_struts"], False),
    ("$G_{12}/E_s$", lambda d: d["G"][:, 2], True),
    (r"$\nu_{21}$", lambda d: d["nu"][:, population.NU21], False),
    ("$K_V/G_V$", lambda d: d["K_V"] / d["G_V"], True),
)
for k, (ax, (label, get, log)) in enumerate(zip(axes, fields, strict=True)):
    both = np.concatenate([get(d) for d in sets.values()])
    if k == 0:  # strut counts: one bin per integer
        bins = np.arange(both.min(), both.max() + 2) - 0.5
    elif log:
        bins = np.geomspace(both.min(), both.max(), 50)
    else:
        bins = np.linspace(both.min(), both.max(), 50)
    for g, d in sets.items():
        ax.hist(get(d), bins=bins, histtype="step", lw=1.3, label=f"{g} ({len(d['E']):,})")
    if log:
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(plt.NullFormatter())
    ax.set_yscale("log")
    ax.set_xlabel(label)
    ax.set_ylabel("trusses")
axes[0].legend(title="generator", fontsize=8)
savefig(fig, "zheng2023_supnote1_generator_comparison", figures_dir, scale)

# %% [markdown]
# ## How the extremes grow with N
# The Fig. 4 percentages are measured against the training set's extremes, so a set 10x
# smaller than the paper's is judged against its own N: random subsets of each size (median
# and 10-90% band), with the paper's stated extreme at N = 965,736 (star). Where a 965,736-truss
# build is in the cache (`truss_dataset("paper", generator=...)`, e.g. built with
# `trussdesign dataset build --size 965736 --generator authors`), the subsets are drawn from it
# (so the curves reach the paper's N) and its own extremes are marked.

# %%
full, curves = {}, dict(sets)
for g in sets:
    big = cached_dataset(
        "paper", seed, g, fields=["E", "G", "nu", "K_V", "G_V", "n_struts", "stiffness"]
    )
    if big is not None:  # a finished build of the paper's size: the subsets then reach its N
        full[g] = {
            **population.population_summary(big, rng, geometry_sample=0),
            "build_seconds": big["info"].get("build_seconds"),
            "stats": big["info"]["stats"],
        }
        curves[g] = big
rec["paper_size"] = full
for g, f in full.items():
    print(
        f"{g}: {f['n']:,} trusses built in {f['build_seconds'] or float('nan'):.0f} s: "
        + ", ".join(f"{k} {f[k]:.4g} (paper {stated[k]})" for k in population.EXTREMES)
    )

# %% [markdown]
# The extremes of random subsets of each size, drawn from the largest set at hand:

# %%
growth = {}
for g, d in curves.items():
    sizes = np.unique(np.geomspace(100, len(d["E"]), 10).astype(int))
    growth[g] = population.extremes_growth(d, sizes, 20, np.random.default_rng(seed))
del curves
rec["extremes_growth"] = growth
names = {"paper": "paper's text", "authors": "authors' scripts"}
fig = charts.extremes_growth(growth, stated, full, labels=names)
savefig(fig, "zheng2023_supnote1_extremes_growth", figures_dir, scale)

# %% [markdown]
# **Reading.** At the paper's N the authors' scheme comes within a few percent of the paper's
# max $E_{22}$, while the paper's text overshoots it already at $10^4$ trusses; neither
# reaches the paper's min $\nu_{21}$ or max $K_V/G_V$: both grow far too slowly with N (the
# scripts' $K_V/G_V$ levels off), so that gap is not one of dataset size alone.

# %% [markdown]
# ## Property ranges next to the paper's training data
# The paper reports the max $E_{22}$, min $\nu_{21}$ and max $K_V/G_V$ of its training data
# (`population.PAPER_POPULATION`, the comparison table at the end). Ours come from the
# preset's dataset (its generator and strut count); the growth curves above show where they
# stand at equal N.

# %%
ours = population.extremes(data)
for k in ours:
    print(f"{k:16s} ours {ours[k]:8.4f}   paper {stated[k]:8.3f}")
rec["ranges"] = ours

# %% [markdown]
# ## The extremes at the paper's N under both strut counts
# The same trusses labelled with the struts on the mirror planes merged (one beam) and
# doubled (one beam per mirror image), at the paper's 965,736 trusses and two seeds: the
# study of `make studies` (`python -m trussdesign.studies extremes --scale paper`, too long
# for this notebook; its record in `results/studies/`), shown here as published.

# %%
from IPython.display import Markdown, display  # noqa: E402

from trussdesign.report import extremes_table, load_studies  # noqa: E402

study = load_studies().get("extremes-paper")
if study is None:
    print("no published extremes study: run `make studies`")
else:
    display(Markdown(extremes_table(study)))

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("02_design_space", rec, scale))
