"""What each notebook must record at scale="ci": (key, op, value) or (key, callable, None)."""

import os

import numpy as np

from trussdesign.presets import preset


def _slopes_ok(s):
    """stretch-dominated slopes ~1, bending-dominated ~2"""
    bending = {"sc_C44", "bcc_E1"}
    return all(abs(v - (2.0 if k in bending else 1.0)) < 0.03 for k, v in s.items())


def _increasing(d):
    """valid fraction grows with Z_g"""
    v = [d[k] for k in sorted(d, key=float)]
    return all(a < b for a, b in zip(v, v[1:], strict=False)) and v[-1] > 0.95


def _paper_ranges(r):
    """moduli in (0, 0.25) as in the paper; auxetic and positive Poisson's ratios present
    (paper's read-out: (-1.5, 1.2) over 6 million cells; about (-0.5, 0.7) over ci's 2,500)"""
    return all(0 < r[k][0] < r[k][1] < 0.25 for k in ("E11_rel", "E22_rel")) and all(
        r[k][0] < -0.35 and r[k][1] > 0.5 for k in ("nu12", "nu21")
    )


def _generators_measured(g):
    """the paper's filters leave no long or crossing strut; the authors' scripts keep both
    (most of their trusses have a strut longer than sqrt(3)/2) and superpose two re-wired
    lattices, so their trusses carry more struts (issue #15: medians 29 against 23)"""
    p, a = g["paper"], g["authors"]
    return (
        p["long_strut_fraction"] == 0 == p["crossing_fraction"]
        and a["long_strut_fraction"] > 0.5
        and a["crossing_fraction"] > 0.05
        and 20 <= a["struts_median"] <= 40
        and a["struts_median"] > p["struts_median"]
        and p["n"] >= 280
        and a["n"] >= 280
    )


def _in_design_space(rows):
    """shown designs have 20-36 struts (Z_g 2.5-4.5) and a finite error"""
    return len(rows) > 0 and all(
        20 <= r["struts"] <= 36 and np.isfinite(r["error_percent"]) for r in rows
    )


def _vae_curves_as_asked(v):
    """the ci sizes and steps of the preset, at least the asked steps made, metrics defined"""
    size, steps = v["by_size"], v["by_steps"]
    return (
        [r["n_train"] for r in size] == [60, 120, 240]
        and [r["n_train"] for r in steps] == [240, 240]
        and all(r["steps"] >= 60 for r in size)
        and [r["steps"] >= s for r, s in zip(steps, (20, 60), strict=True)] == [True, True]
        and all(
            0 <= r["validity_raw"] <= 1 and np.isfinite(r["r2_stiffness_min"]) for r in size + steps
        )  # fmt: skip
    )


def _deepdram_curves_consistent(d):
    """more cells give a better forward model (moduli R^2 up by 0.1 from 250 to 2,000 cells:
    0.47 to 0.84 when written); the size curve's largest model is the epoch chain's model at
    the same epochs (one training, continued); the CVAE's FE check ran"""
    size, epochs = d["forward_by_size"], d["forward_by_epochs"]
    return (
        size[-1]["r2_moduli"] > size[0]["r2_moduli"] + 0.1
        and epochs[-1] == size[-1]
        and [r["epochs"] for r in epochs] == [3, 10]
        and all(r["r2_best_of_100_fe"] is not None for r in d["cvae_by_size"])
    )


def _verdicts(v):
    """a yes or no for each metric with a paper value (2 VAE, 3 forward, 2 CVAE)"""
    return len(v) == 7 and all(isinstance(b, bool) for b in v.values())


def _fig4b_in_window(d):
    """every design shown for Fig. 4b has nu12 < 0 and 0 < E11/E_b < 0.02/0.6 by FE"""
    return len(d) == 4 and all(
        not e["found"] or (e["nu12"] < 0 and 0 < e["E11_rel"] < 0.02 / 0.6) for e in d.values()
    )


def _readouts_differ(t):
    """the read-outs give the same moduli but different Poisson's ratios; for cells (2 free of
    4 top nodes) the paper's corner-counting reading is exactly half the free-node one"""
    return all(
        t[k]["paper"]["E"] == t[k][o]["E"]
        and t[k]["paper"]["nu"] != t[k][o]["nu"]
        and t[k]["paper"]["n"] > 0
        for k in ("cells", "tilings")
        for o in ("paper-free", "two-edge")
    ) and np.allclose(t["cells"]["paper"]["nu"], 0.5 * np.array(t["cells"]["paper-free"]["nu"]))


def _loose_places_measured(d):
    """doubling shared struts leaves cells alone (they share none) and stiffens tilings;
    joining crossings stiffens cells; the "as built" sparse re-test moves nothing and
    reproduces the stored batched labels"""
    c, t = d["effects"]["cells"], d["effects"]["tilings"]
    same = all(
        np.allclose(d["effects"][k]["as built"][q], d["stored"][k][q], rtol=1e-8, atol=1e-10)
        for k in ("cells", "tilings")
        for q in ("E", "nu")
    )
    return same and (
        c["as built"]["E_change"] == 0 == t["as built"]["nu_change_max"]
        and c["shared struts doubled"]["nu_change_max"] == 0
        and t["shared struts doubled"]["E_change"] > 0.01
        and c["crossings joined"]["E_change"] > 0
    )


def _design_consistent(name, v):
    """refinement starts from the FE-checked path, so it is never worse; the reported best is
    the better of the two; its neighbourhood was sampled, its STL written, and its exported
    JSON homogenizes (through the ``homogenize`` CLI's code) to the reported property"""
    from trussdesign.cli import homogenize_records
    from trussdesign.trusses.structures import load_structures
    from trussdesign.vae.inverse import fe_property, split_objective

    sign = 1.0 if name.startswith("maximize") else -1.0
    g, r = v["gradient_best_fe"], v["refined_best_fe"]
    (rec,) = homogenize_records(load_structures(v["json"]))
    again = fe_property(split_objective(name)[0], np.array(rec["C"])[None])[0]
    return (
        sign * (r - g) >= -1e-6 * abs(g)
        and v["best_fe"] == (r if sign * (r - g) > 0 else g)
        and abs(again - v["best_fe"]) <= 1e-9 * abs(v["best_fe"])
        and not rec["mechanism"]
        and 0 < v["best_eigenvalue_ratio"] < 1
        and len(v["neighbourhood_fe"]) == 6
        and v["refine_evaluated"] > 0
        and os.path.getsize(v["stl"]) > 0
    )


def _quadrants_measured(h):
    """Fig. 3b's shape measured for cells and tilings: products bracket every quadrant's, the
    first quadrant (most specimens) has a finite positive inward measure"""
    return all(
        q["product"][0] <= 0 <= q["product"][1] or q["II"]["n"] + q["IV"]["n"] == 0
        for q in h.values()
    ) and all(0 < q["I"]["inward"] < 5 for q in h.values())


EXPECTATIONS = {
    "00_quickstart": [
        ("n_preset_fields", ">=", 8),
        ("figures", "==", ["quickstart_voigt_order.png", "quickstart_voigt_order.pdf"]),
    ],
    "01_homogenization": [
        ("slopes", _slopes_ok, None),
        ("sc_C11_over_rho", lambda v: abs(v - 1 / 3) < 1e-12, None),
        ("octet_affine_rel_error", "<", 1e-3),
        ("octant_vs_general_max_rel_diff", "<", 1e-10),
        # a correctness floor, not a speed claim (speed is reported by the benchmark)
        ("bench", lambda b: b["trusses_per_s"] > 0 and b["count"] >= 100, None),
        ("fig1b_struts", "==", 16),
    ],
    "02_design_space": [
        ("fig1d_extremes", lambda e: len(e) == 6 and all("max" in t for t in e), None),
        ("n_trusses", lambda n: 280 <= n <= 300, None),
        ("counts", lambda c: c["kept"] == 300 and c["generated"] > 300, None),
        ("library", ">", 20),
        ("struts_mean", lambda v: 10 < v < 60, None),
        # stiffness at rho = 0.15 stays below the Voigt bound and reaches a few percent of E_s
        ("ranges", lambda r: 0.02 < r["max_E22"] < 0.15 and r["max_KV_over_GV"] > 1, None),
        ("generators", _generators_measured, None),
        ("authors_counts", lambda c: c["kept"] >= 280 and c["generated"] >= c["kept"], None),
    ],
    # ci trains on ~240 trusses: beside these checks of shape, the ledger's ci floors
    # (trussdesign.ledger, checked by test_notebooks) hold the model above trivial baselines;
    # the default-scale numbers and floors are in the README (generated from results/default)
    "03_vae_training": [
        ("train_seconds", ">", 0),
        (
            "test_metrics",
            lambda m: (
                0 <= m["adjacency_accuracy_all_pairs"] <= 1
                and len(m["r2_stiffness"]) == 9
                and len(m["r2_offsets"]) == 3
            ),
            None,
        ),
        ("latent_splits", lambda t: set(t) == {"8/32/8", "20/8/20", "16/16/16", "4/40/4"}, None),
        (
            "recipe_study",
            lambda r: (
                {(x["data"], x["recipe"]) for x in r["rows"]}
                == {
                    (d, k)
                    for d in ("paper-text, merged", "authors, doubled")
                    for k in ("ours", "authors")
                }
                and all(0 <= x["metrics"]["validity_connected"] <= 1 for x in r["rows"])
            ),
            None,
        ),
        (
            "supp_table3",
            lambda t: set(t) == {"1", "5"} and all(len(v["r2_stiffness"]) == 9 for v in t.values()),
            None,
        ),
    ],
    "04_latent_space": [
        ("validity_connected", lambda v: 0 <= v <= 1, None),
        ("validity_raw", lambda v: 0 <= v <= 1, None),
        ("validity_repaired", lambda v: 0 <= v <= 1, None),
        ("pca_explained", lambda p: len(p) == 2 and 0 < sum(p) <= 1, None),
        ("active_dims", lambda n: 0 <= n <= 48, None),
    ],
    "08_deepdram_generative": [
        ("forward_r2", lambda r: len(r) == 4 and all(v <= 1 for v in r), None),
        (
            "cvae",
            lambda c: (
                c["targets"] == 20
                and 0 <= c["valid_fraction"] <= 1
                and 0 <= c["reconstruction_f1"] <= 1
            ),
            None,
        ),
        # the CVAE of the paper's protocol: its epochs, scored the same way
        (
            "cvae_paper_protocol",
            lambda c: (
                c["epochs"] == preset("ci").forward_paper_epochs
                and 0 < c["targets"] <= 20
                and 0 <= c["valid_fraction"] <= 1
                and 0 <= c["distinct_per_target"] <= 100  # at ci it may generate none valid
            ),
            None,
        ),
        ("double_auxetic_fraction_fe", lambda v: 0 <= v <= 1, None),
        # the paper's training (balanced cells) and ours (all cells) both ran and were scored
        (
            "forward_trainings",
            lambda f: (
                f["balanced"]["n_train"] < f["all_cells"]["n_train"]
                and f["common_cells"] > 0
                and all(len(f[k]["r2_common"]) == 4 for k in ("balanced", "all_cells"))
                # the paper's protocol: its own epochs (the preset's forward_paper_epochs)
                and f["balanced"]["epochs"] == preset("ci").forward_paper_epochs
            ),
            None,
        ),
        # every design shown lies in the design space (20-36 struts) and they are distinct
        ("table_s10", _in_design_space, None),
        ("fig2c_distinct", "==", True),
        ("confusion_matrix", lambda m: np.shape(m) == (3, 3) and np.sum(m) > 0, None),
    ],
    "09_deepdram_heatmaps": [
        ("size_agnostic_r2", lambda r: len(r) == 4 and all(v <= 1 for v in r), None),
        ("n_tilings", "==", 1000),
        # the paper's split: 12 cells at every one of the 9 even sizes up to 6 x 6
        (
            "size_agnostic_paper_split",
            lambda s: (
                s["cells"] == 12
                and s["sizes"] == 9
                and s["tilings"] == 108
                and len(s["r2"]) == len(s["lookup"]["r2"]) == 4
            ),
            None,
        ),
        ("size_agnostic_seen_cells_fraction", lambda f: 0 <= f <= 1, None),
        (
            "sweep",
            lambda s: (
                s["targets"] == 196
                and s["sizes"] == 5  # {2,4,6}^2 squares and D2 = 2 slenders, 2x2 shared
                and s["generated"] == 196 * 500
                and s["distinct"] <= s["valid"] <= s["generated"]
                and s["predictions"] <= s["distinct"] * s["sizes"]
            ),
            None,
        ),
        ("accepted_fraction", lambda a: set(a) == {"2x2", "4x4", "6x6", "4x2", "6x2"}, None),
        (
            "fe_accepted_fraction",
            lambda a: (
                set(a) == {"2x2", "4x4", "6x6", "4x2", "6x2"}
                and all(0 <= v <= 1 for v in a.values())
            ),
            None,
        ),  # fmt: skip
        ("fe_confirms_model", lambda f: 0 <= f <= 1, None),
        ("mirror_agreement", lambda m: all(0 <= v <= 1 for v in m.values()), None),
        ("generate_1e5_seconds", ">", 0),
        # FE within the per-property tolerances implies FE MSE < 0.1 (their MSE is at most
        # 0.005): the two computations must agree
        (
            "fe_check",
            lambda c: (
                c["n"] == 0
                or 0 <= c["fe_within_tolerance_fraction"] <= c["fe_accepted_fraction"] <= 1
            ),
            None,
        ),
    ],
    "10_deepdram_stress_and_features": [
        (
            "stress",
            lambda s: (
                [g["size"] for g in s] == [[4, 4], [6, 4], [6, 6]]  # capped at tiling_max 6
                and all(g["analysed"] == 12 and g["difference_percent"] >= 0 for g in s)
                and all(g["peak_norm_high"] >= g["peak_norm_low"] > 0 for g in s)
                and all(
                    g["readings"]["ratio, middle third"] == g["difference_percent"] >= 100
                    and g["readings"]["ratio, all accepted"] >= g["difference_percent"]
                    and abs(g["readings"]["relative, middle third"] + 100 - g["difference_percent"])
                    < 1e-9
                    and g["candidates"] >= g["analysed"]
                    for g in s
                )
                and all(0 <= g["fe_within_tolerance"] <= g["analysed"] for g in s)
            ),
            None,
        ),
        ("stl_bytes", ">", 10_000),
        ("fig4b_distinct_designs", "==", 4),  # Fig. 4b: four different designs
        ("features", lambda f: set(f) == {"4x4", "6x6"}, None),
        ("fig4b", _fig4b_in_window, None),
    ],
    "11_scaling": [
        ("vae", _vae_curves_as_asked, None),
        ("deepdram", _deepdram_curves_consistent, None),
        ("closes_with_scale", _verdicts, None),
        ("augmentation", lambda a: [r["n_train"] for r in a] == [60, 240], None),
    ],
    "05_latent_interpolation": [
        (
            "traversals",
            lambda t: (
                set(t) == {"topology", "shared", "geometry"}
                and all(len(v["E11"]) == 3 for v in t.values())
            ),
            None,
        ),
        (
            "interpolation",
            lambda d: (
                set(d) == {"E11_slerp", "E11_lerp", "A_U_slerp", "A_U_lerp"}
                and all(len(v["values"]) == 3 for v in d.values())
            ),
            None,
        ),
    ],
    "06_inverse_design": [
        (
            "designs",
            lambda d: (
                set(d) == {"maximize-E22", "minimize-nu21", "maximize-KV/GV"}
                and all(
                    v["candidates"] == 8 and 0 <= v["valid_candidates"] <= 8 for v in d.values()
                )
                and all(np.isfinite(v["training_extreme"]) for v in d.values())
                and any(v["best_fe"] is not None for v in d.values())  # FE checks, plots ran
                and all(_design_consistent(k, v) for k, v in d.items() if v["best_fe"] is not None)
            ),
            None,
        ),
    ],
    "07_random_networks": [
        ("design_count", "==", 921_825_646_309),
        ("valid_fraction", _increasing, None),
        ("n_unit_cells", "==", 2500),
        ("n_balanced", lambda n: 500 <= n <= 1000, None),
        ("property_ranges", _paper_ranges, None),
        ("n_tilings", "==", 3 * 9),
        ("n_tiling_samples", "==", 1000),
        ("envelopes", _readouts_differ, None),
        ("loose_places", _loose_places_measured, None),
        ("large_size_limits", lambda d: 0 < d["E11_rel"] < 0.25, None),
        ("hyperbolas", _quadrants_measured, None),
    ],
}
