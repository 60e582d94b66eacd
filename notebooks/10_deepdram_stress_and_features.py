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
# # 10 · Deep-DRAM: peak-stress filtering and the recurring features of double-auxetic designs
# (Pahlavani et al. 2023, sections 2.6-2.7, Figs. 6 and 7)
#
# Deep-DRAM returns many designs for one request, so a second criterion can choose among them.
# **Fig. 6:** for three requests ($E_{11} = E_{22} = 0.03\,E_b$; $4 \times 4$ with
# $\nu = (-0.2, 0.2)$, $10 \times 4$ with $(0.5, 0.5)$, $10 \times 10$ with $(-0.2, -0.2)$) the
# accepted designs (MSE < 0.1) are analysed by FE under 5% strain in each direction and their
# peak von Mises stresses compared; designs of similar MSE can differ severalfold in peak stress.
# **Fig. 7:** 250 double-auxetic designs ($\nu_{12} = \nu_{21} = -0.4 \pm 0.1$,
# $E/E_b \in (0, 1/30)$) at $4 \times 4$ and $10 \times 10$, split into three stiffness zones;
# per zone, the probability of each strut, and the "dominant" structure made of the most
# probable struts up to the zone's mean strut count.
#
# **Choices:** peak stresses are normalized by $E_b \varepsilon = 0.03$ MPa (the paper does not
# say by what); "the first 1000" accepted designs are a seeded random sample of them (the best
# by MSE where fewer are accepted, recorded as `accepted`); the double-auxetic designs are those
# whose tilings satisfy the request *by our FE* (the model proposes, the FE decides; the
# tolerance is widened where too few exist, see below); the zones are the terciles of
# $(E_{11} + E_{22})/2$. Sizes above the preset's largest trained size are capped at it
# (`scale="ci"`).

# %% tags=["parameters"]
scale = "default"
seed = 0
figures_dir = None
results_path = None

# %%
import matplotlib.pyplot as plt
import numpy as np

from trussdesign.deepdram.analysis import double_auxetic_designs, similar_designs, stress_study
from trussdesign.networks import (
    EDGES,
    MATERIAL,
    node_positions,
    specimen_test,
    tile,
)
from trussdesign.networks.export import network_stl
from trussdesign.networks.features import dominant_structures, zone_summaries
from trussdesign.notebooks import setup
from trussdesign.paths import build_dir
from trussdesign.pipelines import pipeline_models
from trussdesign.plot import charts, savefig

scale, rec, P = setup(scale, results_path, "10_deepdram_stress_and_features", render3d=False)
rng = np.random.default_rng(seed)
models = pipeline_models(scale, seed)
SIGMA0 = MATERIAL["E"] * MATERIAL["strain"]  # MPa, the stress scale of the normalization


def cap(D):
    return min(D, P.tiling_max)


# %% [markdown]
# ## Peak-stress filtering (Fig. 6)
# Per request, `stress_designs` of the accepted designs (`deepdram.analysis.stress_study`),
# their tilings through the FE; marked: two designs of similar model MSE (the middle third of
# the group's range) with the lowest and the highest peak stresses
# (`networks.features.peak_stress_extremes`). The paper's "difference" is loose; the record keeps
# its readings side by side (`networks.features.PEAK_READINGS`: relative to the low peak or as a
# ratio, among the middle third of the designs by MSE or among all accepted ones). The package
# reads the ratio among the middle third: the ratio lies nearest the paper's numbers, and the
# text asks for designs of almost the same MSE (docs/deepdram.md ranks the readings).

# %%
groups = [((4, 4), (-0.2, 0.2)), ((10, 4), (0.5, 0.5)), ((10, 10), (-0.2, -0.2))]
kw = dict(n=P.deepdram_candidates, seed=seed, stress_scale=SIGMA0, max_n=P.stress_candidates)
study = [
    stress_study(models, [0.03, 0.03, *nu], cap(D1), cap(D2), P.stress_designs, rng, **kw)
    for (D1, D2), nu in groups
]
pairs = [g.extremes() for g in study]
vmax_mse = max(0.1, max(float(g.mse.max()) for g in study))
fig, axes = plt.subplots(1, 3, figsize=(10, 3.4), layout="constrained")
for ax, g, pair in zip(axes, study, pairs, strict=True):
    (D1, D2), (n12, n21) = g.size, g.target[2:]
    title = f"{D1} x {D2}, nu = ({n12}, {n21}): {len(g.mse):,} designs"
    charts.peak_stresses(g.peaks, g.mse, pair, ax=ax, title=title, vmax=vmax_mse, colorbar=False)
fig.colorbar(axes[0].collections[0], ax=axes, label="MSE (model)", shrink=0.8)
savefig(fig, "pahlavani2023_fig6b_peak_stresses", figures_dir, scale)
rec["stress"] = [g.summary() for g in study]
for s in rec["stress"]:
    print(
        f"{s['size']}: {s['analysed']} of {s['accepted']} accepted designs analysed; "
        f"peak-stress difference {s['difference_percent']:.0f}% at similar MSE ("
        + ", ".join(f"{k}: {v:.0f}%" for k, v in s["readings"].items())
        + "); "
        f"{s['fe_within_tolerance']} within the per-property tolerances by FE"
    )

# %% [markdown]
# Stress maps of the low- and high-peak designs of each group (Fig. 6c,d), deformed under 5%
# strain along direction 1; one colour scale per group. The low-peak design of the first group
# is exported as a 2.5D STL (depth 10 mm) for printing.

# %%
fig, axes = plt.subplots(2, 3, figsize=(10, 6.4), squeeze=False)
for col, (g, pair) in enumerate(zip(study, pairs, strict=True)):
    res = [specimen_test(tile(g.designs[k], *g.size)) for k in pair]
    vmax = max(float(r.von_mises[0].max()) for r in res) / SIGMA0
    for row, (k, r) in enumerate(zip(pair, res, strict=True)):
        charts.plot_specimen(r, 0, ax=axes[row, col], stress_scale=SIGMA0, vmin=0, vmax=vmax,
                             lw=1.0, colorbar=False)  # fmt: skip
        axes[row, col].set_title(
            f"specimen {2 * col + row + 1}: peak {g.peaks[k, 0]:.1f}, MSE {g.mse[k]:.3f}",
            fontsize=8,
        )
    # one colour bar per group (its two specimens share the scale)
    fig.colorbar(axes[1, col].collections[-1], ax=axes[:, col], shrink=0.6,
                 label=r"$\sigma_{vM} / (E_b \varepsilon)$")  # fmt: skip
savefig(fig, "pahlavani2023_fig6cd_stress_maps", figures_dir, scale)
out = build_dir() / "designs"
out.mkdir(parents=True, exist_ok=True)
low = study[0].designs[pairs[0][0]]
stl = network_stl(tile(low, *study[0].size), out / "deepdram_low_peak_stress.stl")
rec["stl_bytes"] = stl.stat().st_size

# %% [markdown]
# ## Similar rare properties at different sizes (Fig. 4b)
# The paper shows four designs with a negative $\nu_{12}$ and $E_{11}/E_b = (0.01 \pm
# 0.01)/0.6$ at $4 \times 4$, $2 \times 6$, $4 \times 10$ and $10 \times 10$ (capped at the
# preset's largest size). Per size, Deep-DRAM candidates for a few such requests are ranked by
# the size-agnostic model and FE-checked until one lies in that window by FE
# (`deepdram.analysis.similar_designs`), a cell not shown at another size, so the four are four
# designs; drawn strained along 1 (the paper's load case for this figure).

# %%
E_win = 0.02 / 0.6
req4b = np.array([[0.017, e22, -0.3, n21] for e22 in (0.017, 0.05) for n21 in (-0.3, 0.3)])
lo4b, hi4b = [0.0, 0.0, -5.0, -5.0], [E_win, 1.0, 0.0, 5.0]
sizes4b = [(cap(D1), cap(D2)) for D1, D2 in ((4, 4), (2, 6), (4, 10), (10, 10))]
picks = similar_designs(models, req4b, sizes4b, lo4b, hi4b, n=P.deepdram_candidates,
                        max_checks=2 * P.feature_designs, seed=seed)  # fmt: skip
rec["fig4b"] = {"{}x{}".format(*p.size): p.record() for p in picks}
rec["fig4b_distinct_designs"] = sum(p.design is not None for p in picks)
fig = charts.similar_designs_row(picks)
savefig(fig, "pahlavani2023_fig4b_similar_properties", figures_dir, scale)
print(rec["fig4b"])

# %% [markdown]
# ## Recurring features of double-auxetic designs (Fig. 7)
# Requests over the double-auxetic quadrant at three moduli in $(0, 1/30)$; the candidates are
# ranked by the size-agnostic model's distance to the window $\nu_{12}, \nu_{21} \in
# -0.4 \pm 0.1$, $E_{11}, E_{22} \in (0, 1/30)$ and FE-checked until `feature_designs` are
# confirmed (at most 8x that many checks; `deepdram.analysis.double_auxetic_designs`).
#
# **Filling a window the CVAE misses.** Double-auxetic *tilings* are rare in our design space
# (notebook 07 and `docs/deepdram.md` count them among random tilings), and cells that are
# double-auxetic alone mostly lose it when flipped into a tiling, so the CVAE's candidates,
# trained on cells, seldom land in the window. Where they fall short, an FE-guided search
# (`deepdram.design.refine_window`, at most `window_refine_evals` FE runs) starts from the
# candidates nearest the window by FE and moves one strut at a time, keeping every design
# it confirms; the record says how many came from the CVAE directly. Only if both fall short
# the maps are made from the FE-checked designs with the most negative
# $\max(\nu_{12}, \nu_{21})$ and moduli in the window, and the selection says so.

# %%
E_max = 0.02 / 0.6  # (0.01 +- 0.01) / 0.6
req = np.array(
    [
        [e, e, a, b]
        for e in (0.006, 0.017, 0.028)
        for a in (-0.8, -0.4, -0.1)
        for b in (-0.8, -0.4, -0.1)
    ]
)
win_lo, win_hi = [0.0, 0.0, -0.5, -0.5], [E_max, E_max, -0.3, -0.3]
features, summary = {}, {}
for D in (4, 10):
    D = cap(D)
    f = double_auxetic_designs(models, req, D, D, win_lo, win_hi, want=P.feature_designs,
                               n=P.deepdram_candidates, seed=seed,
                               refine_evals=P.window_refine_evals)  # fmt: skip
    features[D] = f
    summary[f"{D}x{D}"] = f.summary()
    print(f"{D}x{D}:", summary[f"{D}x{D}"])
rec["features"] = summary

# %% [markdown]
# Zones by modulus (Fig. 7c: the terciles of $(E_{11} + E_{22})/2$), the probability maps per
# zone (Fig. 7b,d), each zone's representative design (Fig. 7e: the member most probable under
# the zone's map, so a confirmed design) and its dominant structure (Fig. 7f: the most
# probable struts up to the zone's mean count, the paper's thresholding), with their FE
# properties (`networks.features.dominant_structures`).

# %%
nodes = node_positions()
fig_h, ax_h = plt.subplots(figsize=(3.6, 3.0))
fig, axes = plt.subplots(3 * len(features), 3, figsize=(7.2, 7.2 * len(features)), squeeze=False)
dominants = {}
for i, (D, f) in enumerate(features.items()):
    if len(f.designs) < 3:
        continue
    charts.zone_histogram(f.fe[:, :2].mean(1), ax=ax_h, label=f"{D}x{D}")
    zones = dominant_structures(f.designs, f.fe, D, D, lower=win_lo, upper=win_hi)
    for z, entry in enumerate(zones):
        rep = specimen_test(tile(entry["representative"], D, D)) if entry["designs"] else None
        title = f"{D}x{D} zone {z + 1} ({entry['designs']} designs)"
        charts.zone_column(entry, rep, nodes, EDGES, axes[3 * i : 3 * i + 3, z], title=title)
    dominants[f"{D}x{D}"] = zone_summaries(zones)
ax_h.axvline(E_max, color="0.5", lw=0.8)
ax_h.set_title("zones 1-3 between the dashed lines", fontsize=8)
ax_h.legend(frameon=False)
savefig(fig_h, "pahlavani2023_fig7c_moduli", figures_dir, scale)
savefig(fig, "pahlavani2023_fig7_probability_maps", figures_dir, scale)
rec["dominant"] = dominants
for D, dom in dominants.items():
    for z, e in enumerate(dom):
        print(D, f"zone {z + 1}:", {k: (round(v, 3) if isinstance(v, float) else v)
                                    for k, v in e.items() if k != "representative"})  # fmt: skip

# %% [markdown]
# ## Paper vs ours
# The numbers of the papers that this notebook measures, from the ledger
# (`trussdesign.ledger`: value and place in the paper), against this run's record, with a
# verdict by each claim's stated tolerance (`trussdesign.report.STATUS`).

# %%
from IPython.display import Markdown  # noqa: E402

from trussdesign.report import comparison_table  # noqa: E402

Markdown(comparison_table("10_deepdram_stress_and_features", rec, scale))
