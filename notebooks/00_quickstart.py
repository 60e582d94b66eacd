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
# # 00 · Quickstart: how this project is organised
#
# Every notebook in `notebooks/` is a thin script over the `trussdesign` library
# (`lib/trussdesign/`). It starts with a **parameters** cell that papermill overrides:
# `scale` picks the sizes of everything (see the preset table below), `seed` makes the run
# repeatable, `figures_dir` says where figures go and `results_path` where the notebook
# records its key numbers (the tests read them back).
#
# Run one notebook from the shell with
# `python -m trussdesign.notebooks run 00 --scale ci`, or open this `.py` file in Jupyter
# (jupytext opens it as a notebook).

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import matplotlib.pyplot as plt
import numpy as np

import trussdesign as td
from trussdesign.notebooks import setup
from trussdesign.plot import savefig

scale, rec, P = setup(scale, results_path, "00_quickstart")
print(f"trussdesign {td.__version__}, scale={scale!r}, repository root {td.paths.repo_root()}")

# %% [markdown]
# ## Scale presets
# All sizes come from `trussdesign.presets`; `ci` runs in seconds, `default` in about an hour
# for all notebooks on two cores, `paper` at the papers' full sizes.

# %%
rows = td.preset_table()
width = max(len(r["field"]) for r in rows)
print(f"{'field':<{width}} {'ci':>10} {'default':>10} {'paper':>10}")
for r in rows:
    print(f"{r['field']:<{width}} {r['ci']!s:>10} {r['default']!s:>10} {r['paper']!s:>10}")
rec["n_preset_fields"] = len(rows)

# %% [markdown]
# ## One figure through the helper
# `savefig` writes PNG (200 dpi) and PDF under the run's figures folder, resolved from the
# repository root. Here: the Voigt-order convention used everywhere, as a small diagram of
# which index pairs each Voigt component couples.

# %%
rng = np.random.default_rng(seed)
labels = ["11", "22", "33", "23", "31", "12"]
pairs = [(0, 0), (1, 1), (2, 2), (1, 2), (2, 0), (0, 1)]
fig, ax = plt.subplots(figsize=(3.2, 3.0))
grid = np.full((3, 3), np.nan)
for k, (i, j) in enumerate(pairs):
    grid[i, j] = grid[j, i] = k + 1
im = ax.imshow(grid, cmap="viridis")
for (i, j), k in np.ndenumerate(grid):
    ax.text(j, i, f"{int(k)}", ha="center", va="center", color="w")
ax.set_xticks(range(3), ["1", "2", "3"])
ax.set_yticks(range(3), ["1", "2", "3"])
ax.set_xlabel("tensor index j")
ax.set_ylabel("tensor index i")
fig.colorbar(im, ax=ax, label="Voigt index", ticks=range(1, 7), shrink=0.8)
ax.set_title("Voigt index of tensor component ij\n(order " + ", ".join(labels) + ")")
files = savefig(fig, "quickstart_voigt_order", figures_dir, scale)
rec["figures"] = [f.name for f in files]
print("\n".join(str(f) for f in files))

# %% [markdown]
# ## A lattice in 3D
# `render.show` puts a pyvista scene in the notebook: opened in JupyterLab with the `jupyter`
# extra (`make lab`), a live view that the mouse rotates (pyvista's trame backend, rendered by
# this kernel); in a batch run (papermill, the tests), a still image. Here the octet lattice:
# the unit cell mirrored from its octant truss, struts at 15% relative density.

# %%
from trussdesign.plot import render
from trussdesign.trusses import elementary

backend = render.show(render.plot_truss(elementary("octet"), window_size=(360, 360)))

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("00_quickstart", rec, scale))
