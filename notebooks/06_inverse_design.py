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
# # 06 · Gradient-based inverse design in latent space, verified by FE (Fig. 4, Supp. Note 3.5)
#
# The paper's procedure: take the 100 training structures best for a target (by their FE
# labels), encode them, and move their latent vectors with Adam through the loop
# decode -> re-encode -> predict, so that the predictor always sees the code of a decodable
# truss. Every recorded point of the 100 paths is then decoded, repaired, validated and
# homogenized by our FE; the result is the best **by FE**, compared with the training set's
# extreme. Targets: maximize $E_{22}$, minimize $\nu_{21}$, maximize $K_V/G_V$; the paper's
# results are in the comparison table at the end.
#
# **Past the paper: FE-guided refinement.** The predictor is least accurate exactly where
# inverse design goes, at the edges of the training data. `inverse.refine` therefore continues
# from the FE-checked path with a small elitist evolution strategy in the latent space whose
# oracle is the FE itself: the best points so far spawn neighbourhood samples
# $z + \beta\varepsilon$ (Supplementary eq. 11, $\beta$ = 0.5, 0.3, 0.15, 0.05), which are
# decoded and homogenized. Both results are reported: the gradient search alone (the paper's
# method) and after refinement. The refinement is a local search whose result depends on its
# seed and its radius schedule. Measured once on the `default` model while choosing the
# schedule (not re-run here; the same 12,000 FE checks each): with the default 0.5/0.3/0.15/0.05
# x 15 rounds every target left the training data for each of seeds 0-4 (K_V/G_V 7.03-10.87);
# with 0.3/0.15/0.05 x 20 K_V/G_V ended at 6.32-8.48, below the extreme for 2 of the 5 seeds;
# with 0.15/0.05 x 30 at 6.18-8.34, 4 of 5 below.
#
# The model is the one of notebook 03 (loaded from the cache, or trained here). Its quality at
# the preset's scale bounds what the gradient search can find: read the numbers with notebook
# 03's.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import matplotlib.pyplot as plt
import numpy as np

from trussdesign.core.elasticity import from_orthotropic_components
from trussdesign.core.homogenize import DEFAULT_OPTIONS
from trussdesign.notebooks import setup
from trussdesign.paths import build_dir
from trussdesign.pipelines import preset_vae
from trussdesign.plot import charts, render, savefig, widgets
from trussdesign.vae.decode import data_conventions, decode_and_homogenize
from trussdesign.vae.inverse import fe_property, inverse_design, to_property
from trussdesign.vae.latent import neighbourhood

scale, rec, P = setup(scale, results_path, "06_inverse_design")
data, model, scaler, info = preset_vae(scale, seed, progress=True)  # trained here if needed
conv = data_conventions(data)  # decoded designs are judged by the data's rules and FE
train = info["split"]["train"]
C_train = from_orthotropic_components(data["stiffness"][train])  # FE labels, (n, 6, 6)
# each target and the second property of the plane its path is drawn in
TARGETS = {"maximize-E22": "E11", "minimize-nu21": "nu12", "maximize-KV/GV": "GV"}
LABELS = {"E22": "$E_{22}$", "E11": "$E_{11}$", "nu21": r"$\nu_{21}$", "nu12": r"$\nu_{12}$",
          "KV/GV": "$K_V/G_V$", "GV": "$G_V$"}  # fmt: skip

# %% [markdown]
# ## Optimize, check every point of the paths by FE, refine (Fig. 4a-c)
# Top: the target property along the path that ends best (the paper's reading of the result):
# predictor (line) and FE of the decoded truss at the recorded steps (dots); the best decoded
# truss on any of the 100 paths (diamond), the best after FE-guided refinement (star) and the
# training extreme (dashed). Middle: that path in a property plane over the training cloud
# (FE labels), with the two optima. Bottom: the starting structure of that path, the best on
# any path, the refined optimum and the elastic surface of the better of the two. The overall
# best is exported to STL and to the JSON format of `trussdesign homogenize`
# (`build/designs/`).

# %%
summary, runs, found = {}, {}, {}
for name, xprop in TARGETS.items():
    res = inverse_design(
        model, scaler, data, name, train, n_init=P.design_init, steps=P.design_steps,
        refine_rounds=P.design_refine_rounds, seed=seed,
    )  # fmt: skip
    entry = res.summary()
    entry["seconds"] = entry.pop("total_seconds")
    fd = res.figure_data(model, scaler, C_train, xprop)
    if fd is not None:
        entry.update(res.path_checks(model, scaler))
        entry["improvement_percent"] = entry["best_improvement_percent"]
        runs[name] = {"res": res, "predicted": fd["predicted_path"]}
        files = res.export(build_dir() / "designs" / scale / name.replace("/", "_"), n=2)
        entry.update(stl=str(files["stl"]), json=str(files["json"]))
    summary[name], found[name] = entry, (res, fd)
    print(res.describe())

# %% [markdown]
# Fig. 4a-c per target: the path that ends best (the paper's reading), the best point on any
# path (diamond) and the refined optimum (star) marked; below, the start, the best on a path
# and the refined design, with the elastic surface of the better.

# %%
fig, axes = plt.subplots(3, 3, figsize=(13, 12.5), gridspec_kw={"height_ratios": (1, 1, 1.1)})
rho = DEFAULT_OPTIONS["relative_density"]  # E_Voigt = E_s rho (E_s = 1): the E22 ceiling
for col, (name, (res, fd)) in enumerate(found.items()):
    if fd is None:
        charts.blank_column(axes[:, col], "no decoded truss is valid")
    else:
        voigt, xlabel = (rho if res.property == "E22" else None), LABELS[TARGETS[name]]
        charts.inverse_design_column(axes[:2, col], fd, LABELS[res.property], xlabel, voigt,
                                     r"Voigt bound $E_s \rho$")  # fmt: skip
        refined = res.refinement.best if res.refinement is not None else None
        render.design_quad(
            axes[2, col], (fd["start"], res.search.best.truss, refined and refined.truss),
            res.best.C, P.surface_resolution,
            title=f"start | best on a path ({summary[name]['gradient_best_fe']:.3g})\n"
            f"refined ({summary[name]['refined_best_fe']:.3g}) | elastic surface of the better",
        )  # fmt: skip
    axes[0, col].set_title(name)
fig.tight_layout()
savefig(fig, "zheng2023_fig4_inverse_design", figures_dir, scale)

# %% [markdown]
# The best design of the first target (by FE, gradient or refined) in 3D: in JupyterLab a
# live view to turn with the mouse, in batch runs a still image.

# %%
first = next((run["res"].best for run in runs.values() if run["res"].best is not None), None)
if first is not None:
    backend = render.show(render.plot_truss(first.truss, color="#c44e52"))

# %% [markdown]
# ## Predictor vs FE along the paths
# Every recorded point of the 100 paths: the predictor's property of the decoded truss
# (through decode -> re-encode -> predict) against its FE value; dotted lines are the training
# extreme. Where the two disagree, the gradient follows the predictor and the FE check decides.

# %%
fig, axes = plt.subplots(1, len(runs), figsize=(3.6 * max(len(runs), 1), 3.4), squeeze=False)
for ax, (name, run) in zip(axes[0], runs.items(), strict=True):
    prop = run["res"].property
    fe_v = to_property(name, run["res"].search.path_fe)
    pr_v = to_property(name, run["predicted"])
    ok = np.isfinite(fe_v)
    charts.parity(fe_v[ok], pr_v[ok], ax=ax, s=3)
    ax.set_title(f"{LABELS[prop]}: r = {summary[name]['predictor_fe_correlation']:.2f}")
    ax.axvline(summary[name]["training_extreme"], ls=":", c="C3", lw=0.8)
    ax.axhline(summary[name]["training_extreme"], ls=":", c="C3", lw=0.8)
    ax.set_xlabel("FE")
    ax.set_ylabel("predictor")
fig.tight_layout()
savefig(fig, "zheng2023_fig4_predictor_vs_fe", figures_dir, scale)

# %% [markdown]
# ## Along the path and around the optimum (Supp. Fig. 12, minimize $\nu_{21}$)
# (a) Structures and FE elastic surfaces at five recorded steps of the path of Fig. 4b (the
# one that ends best). (b) Neighbourhood samples $z^* + 0.05\,\varepsilon$ of the overall optimum
# (Supplementary eq. 11), each homogenized by FE. The paper finds similar structures with
# similar properties, some better; how many of ours keep the property measures how sharp the
# optimum is (an optimum found by FE-guided search can sit where the property changes fast).
# The neighbourhoods of all three optima are recorded.

# %%
for name, run in runs.items():
    res = run["res"]
    near = decode_and_homogenize(
        model, neighbourhood(res.best.z, 0.05, 6, np.random.default_rng(seed)), **conv
    )
    vals = fe_property(res.property, near.C)
    summary[name]["neighbourhood_fe"] = [None if np.isnan(v) else float(v) for v in vals]
    if name == "minimize-nu21":
        r = res.search
        k = (r.final_best or r.best).candidate  # the path of Fig. 4b
        rows = np.unique(np.linspace(0, len(r.steps) - 1, 5).round().astype(int))
        along_t, along_C = [r.path_trusses(i)[k] for i in rows], r.path_C[rows, k]
        nu = fe_property("nu21", along_C)
        titles = [f"iteration {r.steps[i]}" for i in rows]
        fig = render.design_strip(along_t, along_C, titles, P.surface_resolution, values=nu,
                                  value_label=r"$\nu_{21}$",
                                  title=r"(a) along the path, $\nu_{21}$ by FE")  # fmt: skip
        savefig(fig, "zheng2023_suppfig12a_nu21_path", figures_dir, scale)
        titles = [f"sample {k + 1}" for k in range(len(vals))]
        fig = render.design_strip(
            near.trusses, near.C, titles, P.surface_resolution, values=vals,
            value_label=r"$\nu_{21}$", title=r"(b) neighbourhood of the optimum ($\beta$ = 0.05)",
        )  # fmt: skip
        savefig(fig, "zheng2023_suppfig12b_nu21_neighbourhood", figures_dir, scale)
rec["designs"] = summary

# %% [markdown]
# **Pick a target.** In JupyterLab (`make lab`) this form runs the inverse design for one
# target with fewer starts and steps than above (seconds to a minute), and draws the best
# structure by FE with its elastic surface. Batch runs show no form.


# %%
def design(target, starts, steps, refine):
    res = inverse_design(model, scaler, data, target, train, n_init=starts, steps=steps,
                         refine_rounds=refine, seed=seed)  # fmt: skip
    best = res.refinement.best if res.refinement is not None else res.search.best
    if best is None:
        print("no valid design found")
        return
    print(f"{target}: {res.property} = {res.value(best):.4g} by FE (training extreme "
          f"{res.training_extreme:.4g})")  # fmt: skip
    fig = render.design_strip([best.truss], best.C[None], [target], P.surface_resolution,
                              values=[res.value(best)], value_label=res.property)  # fmt: skip
    widgets.show(fig)


widgets.controls(design, target=list(TARGETS), starts=(2, P.design_init, 2),
                 steps=(10, P.design_steps, 10), refine=(0, P.design_refine_rounds, 1),
                 values={"target": "maximize-KV/GV", "starts": min(8, P.design_init),
                         "steps": min(50, P.design_steps),
                         "refine": min(2, P.design_refine_rounds)})  # fmt: skip

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("06_inverse_design", rec, scale))
