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
# # 06 · Gradient-based inverse design in latent space, verified by FE (Fig. 4, Supp. Note 3.5)
#
# The paper's procedure: take the 100 training structures best for a target (by their FE
# labels), encode them, and move their latent vectors with Adam through the loop
# decode -> re-encode -> predict, so that the predictor always sees the code of a decodable
# truss. Afterwards every candidate is decoded, repaired, validated and homogenized by our FE;
# the result is the best **by FE**, compared with the training set's extreme. Targets: maximize
# $E_{22}$, minimize $\nu_{21}$, maximize $K_V/G_V$. Paper: +51.5% over the training max of
# $E_{22}$, $\nu_{21} = -2.711$ (42.9% beyond the training min), $K_V/G_V$ +28.6% over 14.
#
# The model is the one of notebook 03 (loaded from the cache, or trained here). Its quality at
# the preset's scale bounds what this search can find: read the numbers with notebook 03's.

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

from trussdesign.export import truss_stl
from trussdesign.generative import neighbourhood, preset_vae
from trussdesign.inverse import fe_objective, optimize, path_objective
from trussdesign.latent import decode_and_homogenize
from trussdesign.notebooks import setup
from trussdesign.paths import build_dir
from trussdesign.plot import render, savefig

rec, P = setup(scale, results_path)
data, model, scaler, info = preset_vae(scale, seed)
train = info["split"]["train"]
TARGETS = {
    "maximize-E22": ("E22", lambda d: d["E"][:, 1], ("E11", lambda d: d["E"][:, 0])),
    "minimize-nu21": ("nu21", lambda d: d["nu"][:, 3], ("nu12", lambda d: d["nu"][:, 0])),
    "maximize-KV/GV": ("K_V/G_V", lambda d: d["K_V"] / d["G_V"], ("G_V", lambda d: d["G_V"])),
}


def value(name, obj):
    """Objective (minimized) -> the property itself."""
    return -obj if name.startswith("maximize") else obj


def constants(C):
    from trussdesign import elasticity as el

    ok = np.isfinite(C).all(axis=(1, 2))
    out = {
        "E": np.full((len(C), 3), np.nan),
        "nu": np.full((len(C), 6), np.nan),
        "K_V": np.full(len(C), np.nan),
        "G_V": np.full(len(C), np.nan),
    }
    if ok.any():
        ec = el.engineering_constants(C[ok])
        out["E"][ok], out["nu"][ok] = ec["E"], ec["nu"]
        out["K_V"][ok], out["G_V"][ok] = el.voigt_moduli(C[ok])
    return out


# %% [markdown]
# ## Optimize, then check every candidate by FE (Fig. 4a-c)
# Top: the property of the best candidate along the optimization (predictor: line; FE of the
# decoded truss at recorded steps: dots) and the training extreme (dashed). Middle: the path in
# a property plane over the training cloud. Bottom: the starting structure, the optimum and its
# elastic surface. The optimum is exported to STL (`build/designs/`).

# %%
summary = {}
fig, axes = plt.subplots(3, 3, figsize=(12, 10.5))
for col, (name, (label, prop, (xlabel, xprop))) in enumerate(TARGETS.items()):
    t0 = time.perf_counter()
    r = optimize(
        model,
        scaler,
        data,
        name,
        n_init=P.design_init,
        steps=P.design_steps,
        lr=0.05,
        train_index=train,
        record_every=max(1, P.design_steps // 20),
    )
    seconds = time.perf_counter() - t0
    train_vals = prop(data)[train]
    extreme = float(np.nanmax(train_vals) if name.startswith("maximize") else np.nanmin(train_vals))
    b = r["best"]
    entry = {
        "seconds": seconds,
        "training_extreme": extreme,
        "valid_candidates": int(np.isfinite(r["fe"]).sum()),
        "candidates": len(r["fe"]),
    }
    if b is not None:
        best_val = float(value(name, r["fe"][b]))
        entry["best_fe"] = best_val
        better = best_val - extreme if name.startswith("maximize") else extreme - best_val
        entry["improvement_percent"] = 100 * better / abs(extreme)  # > 0: beyond the extreme
        entry["predicted_vs_fe"] = [
            [float(value(name, p)), None if np.isnan(f) else float(value(name, f))]
            for p, f in zip(r["predicted"], r["fe"], strict=True)
        ]
        along = value(name, path_objective(model, scaler, name, r["path"]))[:, b]
        steps = np.arange(len(along)) * max(1, P.design_steps // 20)
        on_path = decode_and_homogenize(model, r["path"][:, b])
        fe_path = value(name, fe_objective(name, on_path["C"]))
        ax = axes[0, col]
        ax.plot(steps, along, label="predictor")
        ax.plot(steps, fe_path, "o", ms=3, label="FE")
        ax.axhline(extreme, ls="--", c="k", lw=0.8, label="training extreme")
        ax.set_xlabel("iteration")
        ax.set_ylabel(label)
        ax.legend(frameon=False, fontsize=7)
        cons = constants(on_path["C"])
        ax = axes[1, col]
        ax.scatter(xprop(data)[train], prop(data)[train], s=1, c="0.85")
        ax.plot(xprop(cons), prop(cons), "o-", ms=3, c="C3")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(label)
        start = (
            render.snapshot(render.plot_truss(on_path["trusses"][0]))
            if on_path["valid"][0]
            else None
        )
        best_t = r["result"]["trusses"][b]
        end = render.snapshot(render.plot_truss(best_t, color="#dd8452"))
        surf = render.snapshot(
            render.plot_elastic_surface(r["result"]["C"][b], resolution=P.surface_resolution)
        )
        strip = np.concatenate([im for im in (start, end, surf) if im is not None], axis=1)
        axes[2, col].imshow(strip)
        axes[2, col].set_axis_off()
        axes[2, col].set_title(f"start | optimum ({label} = {best_val:.3g}) | E(d)", fontsize=8)
        out = build_dir() / "designs" / scale
        out.mkdir(parents=True, exist_ok=True)
        entry["stl"] = str(truss_stl(best_t, out / f"{name.replace('/', '_')}.stl", n=2))
        # Supp. Fig. 12b: neighbourhood of the optimum, by FE
        near = decode_and_homogenize(
            model, neighbourhood(r["path"][-1, b], 0.05, 6, np.random.default_rng(seed))
        )
        entry["neighbourhood_fe"] = [
            None if np.isnan(v) else float(v) for v in value(name, fe_objective(name, near["C"]))
        ]
    axes[0, col].set_title(name)
    summary[name] = entry
    print(
        f"{name}: {entry.get('best_fe')} vs training extreme {extreme:.4g} "
        f"({entry.get('improvement_percent', float('nan')):+.1f}%), {seconds:.1f} s"
    )
fig.tight_layout()
savefig(fig, "zheng2023_fig4_inverse_design", figures_dir, scale)
rec["designs"] = summary
