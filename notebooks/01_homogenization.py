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
# # 01 · Periodic beam homogenization of truss lattices
#
# Zheng, Kumar & Kochmann (2023) label every truss of their design space with the effective
# stiffness from periodic FE homogenization, each strut a Timoshenko beam with a circular
# section, the radius set so the relative density is $\rho = 0.15$ ($E_s = 1$, $\nu_s = 0.3$).
# This notebook shows our engine (`trussdesign.core.homogenize`, with the batched octant
# solver of `trussdesign.trusses.fem`) and validates it.
#
# **Choices made where the paper is silent** (also in the docstrings of
# `trussdesign.core.homogenize` and `trussdesign.core.beams`): Cowper's shear coefficient
# $k = 6(1+\nu)/(7+6\nu)$ for a circle;
# node overlaps are ignored in the density (as in the paper); a strut shared by neighbouring
# cells counts once; the octant problem is solved exactly with symmetric/antisymmetric mirror
# conditions per load parity, and checked against a general periodic solver on the full cell.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import matplotlib.pyplot as plt
import numpy as np

from trussdesign.bench import PAPER_TRUSSES_PER_CORE_SECOND, bench_homogenize
from trussdesign.core import elasticity as el
from trussdesign.core.homogenize import homogenize
from trussdesign.core.validation import affine_stiffness, density_scaling
from trussdesign.notebooks import setup
from trussdesign.plot import charts, render, savefig
from trussdesign.trusses import ELEMENTARY_LATTICES, elementary, random_trusses

scale, rec, P = setup(scale, results_path, "01_homogenization")

# %% [markdown]
# ## The octant and its 27 candidate nodes; the elementary lattices (Fig. 1a/b, Supp. Fig. 2)
# Vertex nodes (red) are fixed, edge nodes (blue) move along their edge, face nodes (green)
# in their face, the body node (purple) anywhere. Mirroring about $x, y, z = 0$ turns an octant
# truss into the unit cell $[-1, 1]^3$; `1x1x1` and `2x2x2` are one and eight cubic cells in it.

# %%
names = list(ELEMENTARY_LATTICES)
images = [render.snapshot(render.plot_candidate_nodes(truss=elementary("octet")))]
images += [render.snapshot(render.plot_truss(elementary(n))) for n in names]
fig = charts.image_grid(images, ["octant, 27 nodes"] + names, ncols=4)
charts.node_type_legend(fig)
savefig(fig, "zheng2023_fig1ab_octant_and_elementary_lattices", figures_dir, scale)

# %% [markdown]
# **The graph representation (Fig. 1b).** What the VAE reads of a truss: the 27 x 27 adjacency
# matrix (the upper triangle with its diagonal, 378 entries, is the connectivity encoder's
# input) and the 27 node features, the offsets along each node's free directions (vertex nodes
# have none, edge nodes one, face nodes two, the body node three). A random octant truss of
# 16 struts:

# %%
example = random_trusses(seed=seed, count=1, n_struts=(16, 16))[0]  # a readable size
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), width_ratios=[1, 1, 1.7])
axes[0].imshow(render.snapshot(render.plot_truss(example)))
axes[0].set_axis_off()
axes[0].set_title("octant truss")
charts.graph_representation(example, axes[1:])
charts.node_type_legend(fig, loc="lower left", ncol=2)
fig.tight_layout()
savefig(fig, "zheng2023_fig1b_graph_representation", figures_dir, scale)
rec["fig1b_struts"] = int(example.adjacency.sum() // 2)

# %% [markdown]
# ## Validation against closed forms: stiffness versus relative density
# Stretch-dominated lattices scale linearly with $\rho$ and approach the affine limit
# $C_{ijkl} = \frac{1}{V}\sum E_s A L\, n_i n_j n_k n_l$ (dashed); bending-dominated moduli
# scale as $\rho^2$. Simple cubic: $C_{11} = \rho E_s/3$ exactly, $C_{44}$ by bending.
# BCC: $C_{11}$ and $C_{44}$ stretch its diagonal struts, but its Young's modulus $E_1$ is
# carried by bending. Octet: stretch-dominated in every mode.

# %%
rho = np.logspace(-3, np.log10(0.3), P.fem_density_points)
series, slopes = density_scaling({n: elementary(n).to_lattice() for n in ("sc", "bcc", "octet")},
                                 rho, fit_below=0.01)  # fmt: skip

fig, axes = plt.subplots(1, 3, figsize=(10, 3.2))
for ax, key, lab in zip(axes, series, ("$C_{11}/E_s$", "$C_{44}/E_s$", "$E_1/E_s$"), strict=True):
    charts.loglog_scaling(rho, series[key], ax=ax, ylabel=lab, title=f"{lab}, slopes at rho<0.01")
fig.tight_layout()
savefig(fig, "fem_validation_density_scaling", figures_dir, scale)
for k, v in slopes.items():
    print(f"{k:10s} slope {v:5.2f}")
rec["slopes"] = slopes

# %% [markdown]
# Closed-form checks recorded for the tests: SC's $C_{11}/\rho$ must be $1/3$; the octet's
# stiffness at $\rho = 10^{-4}$ must be within a fraction of a percent of the affine limit.

# %%
sc = homogenize(elementary("sc"), relative_density=0.15).C
rec["sc_C11_over_rho"] = sc[0, 0] / 0.15
oc = homogenize(elementary("octet"), relative_density=1e-4).C
aff = affine_stiffness(elementary("octet").to_lattice(), 1e-4)
rec["octet_affine_rel_error"] = float(np.abs(oc - aff).max() / np.abs(aff).max())
print(rec)

# %% [markdown]
# ## The stiffness of the elementary lattices at $\rho = 0.15$
# Timoshenko (the paper's model) and Euler-Bernoulli beams; the nine orthotropic components
# of the paper, in units of $E_s$.

# %%
labels = list(el.ORTHOTROPIC_COMPONENTS)
print(f"{'lattice':12s} {'beam':16s} " + " ".join(f"{c:>8s}" for c in labels) + "    A^U")
table = {}
for name in ("sc", "bcc", "octet"):
    for beam in ("timoshenko", "euler-bernoulli"):
        C = homogenize(elementary(name), beam=beam).C
        s9 = el.orthotropic_components(C)
        table[f"{name}/{beam}"] = s9
        vals = " ".join(f"{v:8.5f}" for v in s9)
        print(f"{name:12s} {beam:16s} {vals}  {el.universal_anisotropy(C):6.3f}")
rec["stiffness_table"] = table

# %% [markdown]
# ## Elastic surfaces $E(\mathbf d)$ (Supp. eq. 1)
# Each surface is drawn at its own scale, coloured by $E(\mathbf d)$: SC is stiff along the
# axes, BCC along the body diagonals, the octet is nearly isotropic.

# %%
images, titles = [], []
for name in ("sc", "bcc", "octet"):
    C = homogenize(elementary(name)).C
    images.append(render.snapshot(render.plot_elastic_surface(C, resolution=P.surface_resolution)))
    E = el.directional_modulus(C, np.array([[1, 0, 0], [1, 1, 1]]))
    titles.append(f"{name}: E[100]={E[0]:.4f}, E[111]={E[1]:.4f}")
fig = charts.image_grid(images, titles, panel_size=3.0)
savefig(fig, "zheng2023_supfig_elastic_surfaces_elementary", figures_dir, scale)

# %% [markdown]
# ## Two solvers, one answer
# The octant solver (mirror conditions, batched) and the general sparse periodic solver on
# the full mirrored cell must agree on irregular random trusses, not only on cubic ones.

# %%
trusses = random_trusses(seed=seed, count=20)
batch = homogenize(trusses)
diff = max(
    np.abs(batch.C[k] - homogenize(t.to_lattice()).C).max() / np.abs(batch.C[k]).max()
    for k, t in enumerate(trusses)
)
rec["octant_vs_general_max_rel_diff"] = diff
print(f"max relative difference over {len(trusses)} random trusses: {diff:.2e}")

# %% [markdown]
# ## Throughput
# The benchmark (`python -m trussdesign.bench homogenize`) on seeded random trusses of 10-60
# struts. The paper's ae108 runs took 20 h on 30 cores for 965,736 trusses
# (0.45 trusses per core-second).

# %%
b = bench_homogenize(count=P.bench_trusses, seed=seed, repeats=2)
print(
    f"{b['trusses_per_s']:.0f} trusses/s on {b['cores']} cores = {b['per_core']:.0f} per core, "
    f"{b['speedup_per_core_vs_paper']:.0f}x the paper's {PAPER_TRUSSES_PER_CORE_SECOND:.2f}"
)
rec["bench"] = b

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("01_homogenization", rec, scale))
