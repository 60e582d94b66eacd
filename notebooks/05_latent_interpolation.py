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
# # 05 · Latent traversals and interpolation (Fig. 3, Supp. Fig. 11, Supp. Note 3.4.2)
#
# From an encoded truss we step along one latent axis of each kind (topology-specific, shared,
# geometry-specific), and we interpolate between trusses with extreme properties, spherically
# (slerp, main-text eq. 6) and linearly (lerp). Every decoded structure is repaired (largest
# component, no dangling struts) and homogenized by **our FE**; the elastic surfaces shown are
# FE results. A point that is still no valid design (not spanning the cell, or a mechanism)
# gets the paper's "light post-processing step": it is decoded again at a lower adjacency
# threshold, adding the decoder's next most likely struts, until it is valid
# (`POST_PROCESS_THRESHOLDS`); such points are marked in orange with their threshold, and the
# records keep the validity before it. A roughness measure (total variation / net change of
# the property along the path; 1 = monotone) compares lerp and slerp.
#
# The model is the one of notebook 03 (cached or trained here); at small scales its latent
# space uses few dimensions (notebook 04), which limits what the paths show.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import numpy as np
import torch

from trussdesign.core import elasticity as el
from trussdesign.notebooks import setup
from trussdesign.pipelines import preset_vae
from trussdesign.plot import render, savefig, widgets
from trussdesign.vae.decode import POST_PROCESS_THRESHOLDS, data_conventions, decode_and_homogenize
from trussdesign.vae.latent import axis_groups, lerp, slerp, traverse
from trussdesign.vae.training import tensors

scale, rec, P = setup(scale, results_path, "05_latent_interpolation")
data, model, scaler, info = preset_vae(scale, seed, progress=True)  # trained here if needed
conv = data_conventions(data)  # decoded designs are judged by the data's rules and FE
test = info["split"]["test"]
with torch.no_grad():
    t = tensors(data, test, scaler)
    mu = model.encode(t["a"], t["x"])[0].numpy()
n = P.path_points


def checked(z):
    """The decoded path, post-processed where a point is no valid design."""
    return decode_and_homogenize(model, z, thresholds=POST_PROCESS_THRESHOLDS, **conv)


# %% [markdown]
# ## Traversals along one axis of each kind (Fig. 3a)
# In each group we pick the axis along which the test set's latent means spread most, and
# step by one standard deviation of that spread in both directions.

# %%
groups = axis_groups(model.config)
z0 = mu[0]
trav = {}
for g, idx in groups.items():
    ax = int(idx[np.argmax(mu[:, idx].std(0))])
    step = float(mu[:, ax].std()) or 0.5
    res = checked(traverse(z0, ax, step, (n - 1) // 2))
    trav[g] = {
        "axis": ax,
        **res.validity_record(),
        "E11": [None if np.isnan(v) else float(v) for v in res.C[:, 0, 0]],
    }
    fig = render.path_strip(res, f"{g} axis {ax}:", res.C[:, 0, 0], "$C_{1111}$",
                            P.surface_resolution)  # fmt: skip
    savefig(fig, f"zheng2023_fig3a_traversal_{g}", figures_dir, scale)
rec["traversals"] = trav

# %% [markdown]
# ## Interpolating between extremes: slerp (Fig. 3b) and lerp (Supp. Fig. 11)
# Between the test trusses with the largest and smallest $E_{11}$, and with the largest and
# smallest universal anisotropy $A^U$.

# %%
E11 = data["E"][test, 0]
AU = data["A_U"][test]
rough = {}
for key, vals, prop in (
    ("E11", E11, lambda C: el.engineering_constants(C)["E"][:, 0]),
    ("A_U", AU, el.universal_anisotropy),
):
    i, j = int(np.argmax(vals)), int(np.argmin(vals))
    for method, fn in (("slerp", slerp), ("lerp", lerp)):
        res = checked(fn(mu[i], mu[j], n))
        p = res.values(prop)
        rough[f"{key}_{method}"] = res.path_record(p)
        name = "zheng2023_fig3b_slerp" if method == "slerp" else "zheng2023_supfig11_lerp"
        label = {"E11": "$E_{11}$", "A_U": "$A^U$"}[key]
        fig = render.path_strip(res, f"{method} {key}:", p, label, P.surface_resolution)
        savefig(fig, f"{name}_{key.lower()}", figures_dir, scale)
rec["interpolation"] = rough
for k, v in rough.items():
    print(
        f"{k:12s} roughness {v['roughness']:.3g} ({v['valid']}/{n} valid, "
        f"{v['post_processed']} more post-processed)"
    )

# %% [markdown]
# **Choose the ends.** In JupyterLab (`make lab`) this form interpolates between any two test
# trusses (their index in the test set), by slerp or lerp, and draws the decoded path with FE
# elastic surfaces on one scale. Batch runs show no form.


# %%
def interpolate(start, end, method, points):
    fn = slerp if method == "slerp" else lerp
    res = checked(fn(mu[start], mu[end], points))
    p = res.values(lambda C: el.engineering_constants(C)["E"][:, 0])
    fig = render.path_strip(res, f"{method} {start} -> {end}:", p, "$E_{11}$",
                            P.surface_resolution)  # fmt: skip
    widgets.show(fig)


widgets.controls(interpolate, start=(0, len(test) - 1, 1), end=(0, len(test) - 1, 1),
                 method=["slerp", "lerp"], points=(3, 11, 2),
                 values={"end": min(1, len(test) - 1), "points": n})  # fmt: skip

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("05_latent_interpolation", rec, scale))
