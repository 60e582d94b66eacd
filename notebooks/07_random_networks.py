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
# # 07 · Random-network unit cells and finite specimens (Deep-DRAM)
#
# Pahlavani et al. (2023) build 2D metamaterials from random networks on a 4x4 grid
# (spacing 7.5 mm): 42 candidate struts join 8-neighbours, designs are grouped by their average
# connectivity $Z_g = 2E/N$, and a design is valid when all 16 nodes form one network. Each
# specimen is tested by beam FE under 5% strain: clamped at one edge, displaced at the
# opposite edge. D1 x D2 specimens are tiled by "repeat flipping", which the paper does not
# define further: of the four readings built (`networks.FLIPS`), the package tiles by the one
# that reproduces the paper's tiling envelope and Fig. 3b's shape at the paper's sizes
# (`networks.FLIP`: every other cell turned by 180 degrees, a checkerboard; the table below).
#
# **Readings we chose** (documented in `trussdesign.networks.specimen`): $E_{11}$ is the
# total reaction force on the displaced edge over its cross-section (the paper says "mean
# nodal force", but only the total gives its range $E/E_b \in (0, 0.25)$); Poisson's ratios
# follow the paper's Methods formula read literally: the mean transverse displacement of ALL
# $n_T$ nodes of one edge (the top edge for $\nu_{12}$, the right edge for $\nu_{21}$), the two
# gripped corners included, over the specimen's size (`readout="paper"`; the measurement
# below shows that only this reading reproduces the paper's cell envelope); struts are exact
# two-node Timoshenko beams ($k = 5/6$) rather than three-node quadratic elements.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

from trussdesign.bench import bench_specimen
from trussdesign.networks import (
    EDGES,
    PROPERTY_LABELS,
    PROPERTY_NAMES,
    Z_GROUPS,
    design_count,
    from_design,
    node_positions,
    random_designs,
    specimen_test,
    tile,
    validity,
)
from trussdesign.networks.datasets import large_size_limit, size_grid
from trussdesign.networks.envelope import (
    PAPER_ENVELOPES,
    READINGS,
    envelope,
    envelope_growth,
    extrapolated_range,
    loose_place_effects,
    loose_places,
    quadrant_shape,
)
from trussdesign.notebooks import setup
from trussdesign.pipelines import tiling_dataset, tiling_sample_dataset, unit_cell_dataset
from trussdesign.plot import charts, savefig

scale, rec, P = setup(scale, results_path, "07_random_networks", render3d=False)
rng = np.random.default_rng(seed)
LABELS = PROPERTY_LABELS

# %% [markdown]
# ## The design space (Fig. 1a)
# The 42 candidate struts and one random valid cell per connectivity group. All
# $\sum_E \binom{42}{E}$ combinations over the five groups number about $9.22 \times 10^{11}$;
# the fraction that is valid grows with $Z_g$.

# %%
print(f"designs over the five groups: {design_count():.4g}")
frac = {}
for z, e in Z_GROUPS.items():
    frac[z] = float(validity(random_designs(rng, e, 4000, valid_only=False)).mean())
rec["design_count"] = design_count()
rec["valid_fraction"] = {str(k): v for k, v in frac.items()}
fig, axes = plt.subplots(1, 6, figsize=(12, 2.3))
charts.plot_network(node_positions(), EDGES, ax=axes[0], lw=1.0)
axes[0].set_title("42 candidate struts")
for ax, (z, e) in zip(axes[1:], Z_GROUPS.items(), strict=True):
    net = from_design(random_designs(rng, e, 1)[0])
    charts.plot_network(net.nodes, net.edges, ax=ax, lw=2.0)
    ax.set_title(f"$Z_g$ = {z} ({e} struts)\nvalid: {100 * frac[z]:.0f}% of draws")
savefig(fig, "pahlavani2023_fig1a_design_space", figures_dir, scale)

# %% [markdown]
# ## The unit-cell dataset and its balanced undersample (Fig. 1b)
# Random valid cells in every group, labelled by our FE, then undersampled so that the 4D
# property distribution is flatter: each property is cut into 8 equal bins and every cell of
# the resulting grid keeps at most the same number of designs (`balanced_undersample`).

# %%
t0 = time.perf_counter()
ds = unit_cell_dataset(scale, seed, progress=True)
rec["unit_cell_dataset_seconds"] = time.perf_counter() - t0
full, bal = ds["all"], ds["balanced"]
rec["n_unit_cells"] = len(full["design"])
rec["n_balanced"] = len(bal["design"])
ranges = {k: [float(full[k].min()), float(full[k].max())] for k in PROPERTY_NAMES}
rec["property_ranges"] = ranges
for k, (lo, hi) in ranges.items():
    print(f"{k:8s} [{lo:7.3f}, {hi:7.3f}]")

fig, axes = plt.subplots(1, 2, figsize=(8, 3.6), layout="constrained")
for ax, (a, b) in zip(axes, (("E11_rel", "E22_rel"), ("nu12", "nu21")), strict=True):
    ax.scatter(full[a], full[b], s=1, c="0.85", label=f"all ({len(full[a]):,})", rasterized=True)
    sc = ax.scatter(bal[a], bal[b], s=1.5, c=bal["z_group"], cmap="viridis", rasterized=True,
                    label=f"balanced ({len(bal[a]):,})")  # fmt: skip
    ax.set_xlabel(LABELS[a])
    ax.set_ylabel(LABELS[b])
    ax.legend(markerscale=5, frameon=False, fontsize=7, ncols=2, loc="lower left",
              bbox_to_anchor=(0.0, 1.0))  # fmt: skip
fig.colorbar(sc, ax=axes, label="$Z_g$")
savefig(fig, "pahlavani2023_fig1b_property_cloud", figures_dir, scale)

# %% [markdown]
# ## Cells with extreme properties, deformed under 5% strain (Fig. 1c)
# Deformations drawn to scale (5% strain), struts coloured by their peak von Mises stress
# (MPa); left: load case 1 (stretch along x), right: load case 2 (along y).

# %%
picks = {
    "max E11": np.argmax(bal["E11_rel"]),
    "max E22": np.argmax(bal["E22_rel"]),
    "min nu12": np.argmin(bal["nu12"]),
    "max nu12": np.argmax(bal["nu12"]),
    "min nu21": np.argmin(bal["nu21"]),
    "max nu21": np.argmax(bal["nu21"]),
}
fig, axes = plt.subplots(2, 6, figsize=(12, 4.4))
vmax = max(float(bal["max_von_mises_1"].max()), float(bal["max_von_mises_2"].max()))
for col, (name, k) in enumerate(picks.items()):
    r = specimen_test(from_design(bal["design"][k]))
    for row in range(2):
        charts.plot_specimen(r, row, ax=axes[row, col], vmin=0, vmax=vmax, lw=2.2,
                             colorbar=False)  # one shared bar below  # fmt: skip
    axes[0, col].set_title(
        f"{name}\nE11={r.E11_rel:.3f} E22={r.E22_rel:.3f}\nnu12={r.nu12:.2f} nu21={r.nu21:.2f}",
        fontsize=7,
    )
for row, case in enumerate(("load case 1:\nstrain along 1", "load case 2:\nstrain along 2")):
    axes[row, 0].text(-0.12, 0.5, case, rotation=90, ha="right", va="center", fontsize=8,
                      transform=axes[row, 0].transAxes)  # fmt: skip
sm = plt.cm.ScalarMappable(cmap="magma", norm=plt.Normalize(0, vmax))
fig.colorbar(sm, ax=axes, label="von Mises (MPa)", shrink=0.8)
savefig(fig, "pahlavani2023_fig1c_extreme_cells_deformed", figures_dir, scale)

# %% [markdown]
# ## Combinatorial designs: D1 x D2 tilings (Fig. 3b)
# The tiling samples the size-agnostic model trains on: (cell, $D_1$, $D_2$) drawn without
# replacement from the balanced cells and the 100 even sizes up to the preset's maximum
# (`pipelines.tiling_sample_dataset`; all 8,156,900 at `scale="paper"`). Flipping neighbours
# and sharing their boundary struts changes the properties. The paper reads the
# $(\nu_{12}, \nu_{21})$ cloud as bounded by two hyperbolas, $\nu_{12}\nu_{21} = c > 0$ and
# $= -c'$: arms along the axes and an edge that curves inwards between them. Per quadrant,
# `networks.envelope.quadrant_shape` compares how far the cloud reaches along the diagonal with
# the chord between its arms' tips: `inward` below 1 means the edge curves inwards (a convex
# cloud gives at least 1); the dashed curves are the hyperbolas through the extreme products.

# %%
t0 = time.perf_counter()
samples = tiling_sample_dataset(scale, seed, progress=True)
rec["tiling_samples_seconds"] = time.perf_counter() - t0
rec["n_tiling_samples"] = len(samples["D1"])
fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.4), layout="constrained")
for ax, (a, b) in zip(axes, (("E11_rel", "E22_rel"), ("nu12", "nu21")), strict=True):
    ax.scatter(bal[a], bal[b], s=1, c="0.8", label="unit cells", rasterized=True)
    sc = ax.scatter(samples[a], samples[b], s=3, c=samples["D1"] * samples["D2"], cmap="plasma",
                    norm="log", label="tilings", rasterized=True)  # fmt: skip
    ax.set_xlabel(LABELS[a])
    ax.set_ylabel(LABELS[b])
# the paper's two hyperbolas, here through the tilings' extreme products nu12 nu21
rec["hyperbolas"] = {"cells": quadrant_shape(full["nu12"], full["nu21"]),
                     "tilings": quadrant_shape(samples["nu12"], samples["nu21"])}  # fmt: skip
charts.hyperbolas(rec["hyperbolas"]["tilings"]["product"], ax=axes[1])
for ax in axes:
    ax.legend(markerscale=4, frameon=False, fontsize=7)
fig.colorbar(sc, ax=axes, label="$D_1 D_2$")
savefig(fig, "pahlavani2023_fig3b_combinatorial_envelope", figures_dir, scale)
for kind, q in rec["hyperbolas"].items():
    print(kind, {k: (v["n"], v["inward"] and round(v["inward"], 2)) for k, v in q.items()
                 if k != "product"})  # fmt: skip

# %% [markdown]
# ## Which Poisson's-ratio read-out reproduces the paper? (Figs. 1b, 3b)
# The paper's Methods read the transverse strain from ONE edge (the top nodes for $\nu_{12}$,
# the right nodes for $\nu_{21}$): $\varepsilon_{22} = \sum_{i \le n_T} \delta y_i / (L\, n_T)$.
# Two things are loose. Whether the $n_T$ top nodes include the two corners: they sit on the
# gripped edges with zero transverse displacement, so counting them (`paper`, the literal
# formula and our default) scales the free-node value (`paper-free`) by
# $n_{free}/(n_{free}+2)$: 1/2 for a cell, $(3D-1)/(3D+1)$ for a tiling edge of $D$ cells. And
# whether one edge or both (`two-edge`: top minus bottom over the height, the free nodes;
# `two-edge-all`: the same over all nodes of each edge, corners counted). Both grips fix the
# transverse displacement, so the one-edge value is not a rigid shift away from the two-edge
# one: for a specimen symmetric about its mid-plane the free-node value is exactly half.
# The one-edge value is also not invariant under mirroring the specimen (a y-mirror moves the
# top edge to the bottom), so our models learn from the identity and the transpose only under
# it (`deepdram.training.cell_symmetries`). The FE computes all four for every specimen; the
# table sets them against the paper's published ranges, and the growth of the range with the
# set size shows where our smaller sets are heading (the paper: 6 million cells, 8.2 million
# tilings).

# %%
table = {}
for kind, recs in (("cells", full), ("tilings", samples)):
    table[kind] = {ro: envelope(recs, ro) for ro in READINGS}
    table[kind]["published"] = PAPER_ENVELOPES[kind]
rec["envelopes"] = table
print(f"{'':8s} {'reading':13s} {'N':>8s}  {'E/E_b range':>16s}  {'nu range':>16s}  double-aux.")
for kind, rows in table.items():
    for ro, e in rows.items():
        if ro == "published":
            print(f"{kind:8s} {'published':13s} {e['n']:8d}  {e['E']!s:>16s}  {e['nu']!s:>16s}")
            continue
        print(
            f"{kind:8s} {ro:13s} {e['n']:8d}  [{e['E'][0]:.3f}, {e['E'][1]:.3f}]"
            f"  [{e['nu'][0]:6.2f}, {e['nu'][1]:5.2f}]  {100 * e['double_auxetic']:.2f}%"
        )

# %% [markdown]
# How the cells' $\nu$ range grows with their number: the 10%, 50% and 90% quantiles over ten
# random subsets of each size, and the median range fitted linearly in $\log N$ and read at
# the paper's number of cells (a guide to where a smaller set is heading, not a prediction of
# the paper's extremes).

# %%
grow_rng = np.random.default_rng([seed, 2])
n_cells = len(full["E11_rel"])
sizes = np.unique(np.geomspace(min(100, n_cells), n_cells, 6).astype(int))
growth = {ro: envelope_growth(full, ro, sizes, grow_rng, repeats=10) for ro in READINGS}
rec["envelope_growth"] = {ro: {k: np.asarray(v).tolist() for k, v in g.items()}
                          for ro, g in growth.items()}  # fmt: skip
# the median range fitted in log N, at the paper's 6e6 cells
rec["envelope_extrapolated"] = {ro: extrapolated_range(g, PAPER_ENVELOPES["cells"]["n"])
                                for ro, g in growth.items()}  # fmt: skip
fig = charts.envelope_growth(growth, PAPER_ENVELOPES["cells"]["n"], PAPER_ENVELOPES["cells"]["nu"])
savefig(fig, "pahlavani2023_fig1b_envelope_growth", figures_dir, scale)

# %% [markdown]
# ## Every read-out and tiling convention at the paper's sizes
# The same comparison on the `paper` preset's 6 million cells and 100,000 tilings of its
# balanced cells under each convention of the paper's "repeat flipping"
# (`tile(..., flip=...)`: the mirror, the flips swapped between the directions, a 180-degree
# turn of alternate cells, plain translation), from `make studies`
# (`python -m trussdesign.studies readout`, its record in `results/studies/`).

# %%
from IPython.display import Markdown, display  # noqa: E402

from trussdesign.report import load_studies, readout_study_table  # noqa: E402

study = load_studies().get("readout-paper")
if study is None:
    print("no published read-out study at the paper's sizes: run `make studies`")
else:
    display(Markdown(readout_study_table(study)))

# %% [markdown]
# ## The paper's other loose places, measured
# How mirrored neighbours share their boundary struts is not written down: we keep coinciding
# struts once (two struts of thickness $t$ on one line print as one); keeping both doubles
# the stiffness of every shared boundary. And the two diagonals of a grid square cross at its
# centre without a node in the beam model, while a printed specimen fuses them there. The same
# cells and tiling samples are re-tested under each other reading
# (`networks.envelope.loose_places`): how far each moves the properties, and whether either
# widens the envelope towards the paper's tiling range $\nu \in (-2, 3)$.

# %%
n_loose = P.loose_place_specimens
cell_idx = rng.choice(len(full["design"]), size=min(n_loose, len(full["design"])), replace=False)
tile_idx = rng.choice(len(samples["D1"]), size=min(n_loose, len(samples["D1"])), replace=False)
t0 = time.perf_counter()
loose = {
    "cells": loose_place_effects(loose_places(full["design"][cell_idx], 1, 1)),
    "tilings": loose_place_effects(
        loose_places(samples["design"][tile_idx], samples["D1"][tile_idx], samples["D2"][tile_idx])
    ),
}
rec["loose_places_seconds"] = time.perf_counter() - t0
# the sparse re-test "as built" must be the stored labels (a check of both FE codes)
stored = {
    "cells": envelope(full, "paper", cell_idx),
    "tilings": envelope(samples, "paper", tile_idx),
}
rec["loose_places"] = {"effects": loose, "stored": stored}
print(f"{'':8s} {'reading':22s} {'N':>5s}  {'E range':>15s}  {'nu range':>15s}  "
      f"{'|dE|/E':>7s}  {'|dnu| med/max':>14s}")  # fmt: skip
for kind, rows in loose.items():
    for name, e in rows.items():
        print(f"{kind:8s} {name:22s} {e['n']:5d}  [{e['E'][0]:.3f}, {e['E'][1]:.3f}]  "
              f"[{e['nu'][0]:6.2f}, {e['nu'][1]:5.2f}]  {100 * e['E_change']:6.1f}%  "
              f"{e['nu_change']:6.3f}/{e['nu_change_max']:5.2f}")  # fmt: skip

# %% [markdown]
# ## One cell at all sizes (Fig. 4a)
# A seeded sample of the balanced cells is tiled at every size up to the preset's maximum
# (`pipelines.tiling_dataset`). The four properties of the first as functions of $D_1$ and
# $D_2$ (paper's read-out). Along $D_1 = D_2 = D$ the
# properties converge; we estimate the large-size limit by fitting $p(D) = p_\infty + c/D$ to
# the sizes $D \ge 6$ (boundary effects decay with the perimeter-to-area ratio $\propto 1/D$).

# %%
cells = rng.choice(len(bal["design"]), size=min(P.tiling_cells, len(bal["design"])), replace=False)
t0 = time.perf_counter()
tl = tiling_dataset(scale, bal["design"][cells], progress=True)
rec["tiling_dataset_seconds"] = time.perf_counter() - t0
rec["n_tilings"] = len(tl["D1"])
sizes, grids = size_grid(tl, tl["cell"][0], PROPERTY_NAMES)
limits = {k: large_size_limit(sizes, np.diag(g), min_size=6) for k, g in grids.items()}
fig = charts.size_dependence(sizes, grids, limits, LABELS)
savefig(fig, "pahlavani2023_fig4a_size_dependence", figures_dir, scale)
rec["large_size_limits"] = limits

# %% [markdown]
# ## One cell deformed at 4x4, 4x10 and 10x10 (Fig. 4a, right)
# The cell of the maps above, tiled at the paper's three sizes and strained along 2 (the
# paper's load case for this figure: $\varepsilon_{22}$), coloured by the von Mises stress; the
# displacements are drawn at the linear solution's scale, so the pattern, not its magnitude,
# is what compares with the paper's 5%, 3.4% and 5%.

# %%
design = bal["design"][cells[0]]
fig, axes = plt.subplots(1, 3, figsize=(11, 4.4), layout="constrained")
for ax, (d1, d2) in zip(axes, ((4, 4), (4, 10), (10, 10)), strict=True):
    r = specimen_test(tile(design, d1, d2))
    charts.plot_specimen(r, 1, ax=ax, lw=0.8, undeformed=False)
    ax.set_title(f"{d1} x {d2}, strain along 2\n$E_{{11}}/E_b$ = {r.E11_rel:.4f}, "
                 f"$E_{{22}}/E_b$ = {r.E22_rel:.4f}\n$\\nu_{{12}}$ = {r.nu12:.3f}, "
                 f"$\\nu_{{21}}$ = {r.nu21:.3f}", fontsize=8)  # fmt: skip
savefig(fig, "pahlavani2023_fig4a_deformed_tilings", figures_dir, scale)

# %% [markdown]
# ## Throughput
# `python -m trussdesign.bench specimen`; the paper's MATLAB code took 5.42e-4 s per design.

# %%
b = bench_specimen(cells=min(20_000, 40 * P.randomnet_per_group), tilings=2, seed=seed)
print(f"{b['cells_per_s']:.0f} unit cells/s, {b['tilings_20x20_per_s']:.2f} 20x20 tilings/s")
rec["bench"] = b

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("07_random_networks", rec, scale))
