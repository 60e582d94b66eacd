"""The results ledger: the papers' published numbers and the floors our runs must clear.

Two tables, in one place:

:data:`PAPER`
    ``key -> Value(value, unit, where)``: every number of the two papers that a notebook
    reproduces, with where in the paper it is stated. Keys are ``"zheng2023.<name>"`` and
    ``"pahlavani2023.<name>"``. The README's results tables (:mod:`trussdesign.report`) take
    the paper's column from here; nothing else in the package types a paper's number.
:data:`FLOORS`
    ``Floor(notebook, key, op, ref, scales, paper, why)``: a check on a notebook's recorded
    numbers (its ``NN_topic.json``; :class:`trussdesign.notebooks.Recorder`). ``ref`` is a
    number or the path of a baseline recorded in the same run (a mean predictor, the all-absent
    adjacency, random designs, the starting point), so a floor at ``ci`` compares the method
    with what a trivial method gets on the same data. Floors with ``scales=("default",
    "paper")`` are the stated floors of the ``default`` runs: ``make figures`` fails when one
    is not met (``python -m trussdesign.report --floors``), and the notebook tests check the
    ``ci`` ones.

Record paths are dotted (``"test_metrics.r2_stiffness"``); ``*`` takes every value of a mapping
or list (``"traversals.*.valid_fraction"``). A floor holds when ``op`` holds for every element
of the value against the reference (element-wise when both are lists).

Only plain Python here (no numpy): the ledger sits below every other module.
"""

# ruff: noqa: E501  (one entry per line: the ledger reads as a table)
from __future__ import annotations

import operator
from dataclasses import dataclass

__all__ = ["Value", "Floor", "PAPER", "FLOORS", "paper", "floors_for", "resolve", "check"]


@dataclass(frozen=True)
class Value:
    """A number the paper states.

    value : float, or a tuple (a range, or one value per component)
    unit : str ("" for a ratio)
    where : str, where in the paper (section, figure, table)
    """

    value: float | tuple
    unit: str
    where: str


Z, P = "Zheng, Kumar & Kochmann 2023", "Pahlavani et al. 2023"

#: the papers' numbers, by key
PAPER: dict[str, Value] = {
    # ---- Zheng 2023: the dataset (main text, Fig. 1d, Supp. Note 1)
    "zheng2023.dataset_size": Value(965_736, "trusses", f"{Z}, main text (Dataset), Supp. Note 1"),
    "zheng2023.max_E22": Value(0.068, "E_s", f"{Z}, main text on Fig. 4a: E22,max of the training data"),
    "zheng2023.min_nu21": Value(-1.897, "", f"{Z}, main text on Fig. 4b: nu21,min of the training set"),
    "zheng2023.max_KV_over_GV": Value(14.0, "", f"{Z}, main text on Fig. 4c: K_V/G_V maximum of the training data"),
    "zheng2023.E_min": Value(1e-5, "E_s", f"{Z}, main text on Fig. 1d: Young's moduli from 1e-5"),
    "zheng2023.E_max": Value(1e-2, "E_s", f"{Z}, main text on Fig. 1d: ... to 1e-2"),
    "zheng2023.max_E33_over_sc": Value(1.36, "", f"{Z}, main text on Fig. 1d: E33 36% above simple cubic"),
    "zheng2023.fe_seconds_per_truss_core": Value(20 * 3600 * 30 / 965_736, "s per truss and core", f"{Z}, Methods: 965,736 trusses in 20 h on 30 cores (ae108)"),
    # ---- Zheng 2023: the VAE (main text on Figs. 2-3, Supp. Figs. 6-7, Supp. Table 2)
    "zheng2023.adjacency_accuracy": Value(0.999, "", f"{Z}, main text: 99.9% accuracy of the adjacency matrix"),
    "zheng2023.r2_positions": Value(0.999, "", f"{Z}, main text and Supp. Fig. 6: R^2 >= 99.9% for x, y, z"),
    "zheng2023.r2_stiffness_min": Value(0.982, "", f"{Z}, Supp. Table 2, 8/32/8: the smallest of the nine"),
    "zheng2023.epochs": Value(200, "epochs", f"{Z}, Supp. Fig. 3: the axis of the cyclical KL schedule (the text states no count)"),
    "zheng2023.batch_size": Value(512, "", f"{Z}, Supp. Table 1"),
    "zheng2023.validity": Value(0.823, "", f"{Z}, main text: 82.3% of 1,000 random prior samples valid; valid = the decoded struts form one connected component (Supp. Note 3.4.1 and constraint (1) of Supp. Note 1; the authors' invOpt/invOpt.py counts components)"),
    # Supp. Table 2: (A, (x, y, z), C1111, C1122, C1133, C2222, C2233, C3333, C2323, C3131, C1212)
    "zheng2023.table2.8/32/8": Value((0.999, 0.999, 0.995, 0.987, 0.989, 0.995, 0.990, 0.995, 0.983, 0.983, 0.982), "", f"{Z}, Supp. Table 2"),
    "zheng2023.table2.20/8/20": Value((0.990, 0.995, 0.985, 0.957, 0.974, 0.976, 0.967, 0.982, 0.970, 0.974, 0.968), "", f"{Z}, Supp. Table 2"),
    "zheng2023.table2.16/16/16": Value((0.990, 0.996, 0.972, 0.969, 0.962, 0.989, 0.978, 0.932, 0.991, 0.971, 0.955), "", f"{Z}, Supp. Table 2"),
    "zheng2023.table2.4/40/4": Value((0.989, 0.994, 0.965, 0.990, 0.958, 0.977, 0.983, 0.954, 0.969, 0.958, 0.973), "", f"{Z}, Supp. Table 2"),
    # ---- Zheng 2023: inverse design (main text on Fig. 4)
    "zheng2023.table3.1": Value((0.999, 0.999, 0.999, 0.995, 0.987, 0.989, 0.995, 0.990, 0.995, 0.983, 0.983, 0.982), "", f"{Z}, Supp. Table 3: positions x, y, z, then the nine stiffness components, lambda_recon = 1"),
    "zheng2023.table3.5": Value((0.999, 0.999, 0.999, 0.982, 0.961, 0.966, 0.981, 0.965, 0.979, 0.980, 0.981, 0.976), "", f"{Z}, Supp. Table 3: the same at lambda_recon = 5"),
    "zheng2023.design.maximize-E22": Value(0.068 * 1.515, "E_s", f"{Z}, main text on Fig. 4a: 51.5% above E22,max = 0.068"),
    "zheng2023.design.minimize-nu21": Value(-2.711, "", f"{Z}, main text on Fig. 4b: nu21 = -2.711, 42.9% beyond -1.897"),
    "zheng2023.design.maximize-KV/GV": Value(14.0 * 1.286, "", f"{Z}, main text on Fig. 4c: 28.6% above the training maximum 14"),
    "zheng2023.design_beyond.maximize-E22": Value(51.5, "%", f"{Z}, main text on Fig. 4a: 51.5% above the training maximum"),
    "zheng2023.design_beyond.minimize-nu21": Value(42.9, "%", f"{Z}, main text on Fig. 4b: 42.9% beyond the training minimum"),
    "zheng2023.design_beyond.maximize-KV/GV": Value(28.6, "%", f"{Z}, main text on Fig. 4c: 28.6% above the training maximum"),
    "zheng2023.design_seconds": Value(5 * 60, "s", f"{Z}, Methods: 100 initial guesses in about 5 min on 30 cores"),
    # ---- Pahlavani 2023: the design space and FE (Figs. 1b, 3b)
    "pahlavani2023.cells": Value(6_000_000, "cells", f"{P}, Fig. 1b: about 6 million unit cells"),
    "pahlavani2023.cells_E": Value((0.0, 0.25), "E_b", f"{P}, Fig. 1b: E11, E22 range of the unit cells"),
    "pahlavani2023.cells_nu": Value((-1.5, 1.2), "", f"{P}, Fig. 1b: nu12, nu21 range of the unit cells"),
    "pahlavani2023.tilings": Value(8_156_900, "tilings", f"{P}, Fig. 3b: combinatorial designs of the 81,569 balanced cells"),
    "pahlavani2023.tilings_E": Value((0.0, 0.3), "E_b", f"{P}, Fig. 3b: moduli of the tilings"),
    "pahlavani2023.tilings_nu": Value((-2.0, 3.0), "", f"{P}, Fig. 3b: Poisson's ratios of the tilings"),
    "pahlavani2023.balanced_cells": Value(81_569, "cells", f"{P}, Results: the undersampled set that trains the forward model"),
    "pahlavani2023.fe_cells_per_s": Value(1 / 5.42e-4, "cells/s", f"{P}, Experimental Section: FE time per unit cell (MATLAB)"),
    # ---- Pahlavani 2023: the models (Tables S6, S8, S9, Figs. S7, S10, S12)
    "pahlavani2023.epochs": Value(200, "epochs", f"{P}, Results, Figs. S6 and S11: the forward and the size-agnostic models train within 200 epochs"),
    "pahlavani2023.forward_r2_moduli": Value(0.999, "", f"{P}, Results and Table S6: R^2 > 0.999 for the moduli"),
    "pahlavani2023.forward_r2_poisson": Value(0.993, "", f"{P}, Results and Table S6: R^2 > 0.993 for the Poisson's ratios"),
    "pahlavani2023.forward_r2_overall": Value(0.997, "", f"{P}, Results and Table S6: overall R^2"),
    "pahlavani2023.forward_mse_overall": Value(6.0e-5, "", f"{P}, Results and Table S6: overall MSE of the forward model on its test set"),
    "pahlavani2023.cvae_r2_one_shot": Value(0.865, "", f"{P}, Results, Fig. S9c, Table S8: one design per target"),
    "pahlavani2023.cvae_mse_one_shot": Value(8.5e-3, "", f"{P}, Results and Table S8: MSE, one design per target"),
    "pahlavani2023.cvae_mse_best_of_100": Value(3.0e-4, "", f"{P}, Results and Table S9: MSE, best of 100"),
    "pahlavani2023.cvae_r2_best_of_100": Value(0.977, "", f"{P}, Results, Fig. S9d, Table S9: best of 100"),
    "pahlavani2023.forward_vs_fe_r2": Value((0.99, 0.99, 0.98, 0.98), "", f"{P}, Fig. S10: E11, E22, nu12, nu21 of generated cells"),
    "pahlavani2023.size_agnostic_r2_overall": Value(0.995, "", f"{P}, Results and Fig. S12: overall R^2 of the size-agnostic model"),
    "pahlavani2023.generate_1e5_seconds": Value(5.7, "s", f"{P}, Results: 10^5 cells generated in 5.7 +- 0.1 s"),
    "pahlavani2023.sweep_seconds": Value(38 * 60, "s", f"{P}, Results on Fig. 5b: 196 targets x 10^5 candidates at 4 x 4 (1.96e7 designs) in about 38 min on its workstation"),
    # ---- Pahlavani 2023: Figs. 6 and 7
    "pahlavani2023.peak_stress_difference_percent": Value((310.0, 250.0, 270.0), "%", f"{P}, Results on Fig. 6: max/min von Mises difference at similar MSE"),
    "pahlavani2023.feature_designs": Value(250, "designs per size", f"{P}, Fig. 7: 250 designs at nu12 = nu21 = -0.4 +- 0.1"),
}  # fmt: skip


def paper(key: str) -> Value:
    """The paper's value of ``key`` (a KeyError names the unknown key)."""
    try:
        return PAPER[key]
    except KeyError:
        raise KeyError(f"the ledger has no paper value {key!r}") from None


ALL = ("ci", "default", "paper")
BIG = ("default", "paper")


@dataclass(frozen=True)
class Floor:
    """A check of one recorded number.

    notebook : the notebook stem (``"03_vae_training"``)
    key : dotted path of the value in the notebook's record
    op : ``">"``, ``">="``, ``"<"`` or ``"<="``
    ref : a number, or the dotted path of a baseline in the same record
    scales : the scales it applies at
    paper : the ledger key of the paper's value it stands beside (or None)
    why : what a failure means
    skip_missing : None values (a target without a valid design) are skipped, not failed;
        at least one value must be there
    """

    notebook: str
    key: str
    op: str
    ref: float | str
    scales: tuple = ALL
    paper: str | None = None
    why: str = ""
    skip_missing: bool = False


#: every floor, in notebook order
FLOORS: tuple[Floor, ...] = (
    # 03: against trivial baselines on the same test split, then the default's stated floors
    Floor("03_vae_training", "test_metrics.adjacency_accuracy_all_pairs", ">",
          "test_metrics.baseline_adjacency_accuracy_all_pairs", ALL, "zheng2023.adjacency_accuracy",
          "links: better than predicting no strut anywhere"),
    Floor("03_vae_training", "test_metrics.r2_stiffness", ">",
          "test_metrics.baseline_r2_stiffness", ALL, "zheng2023.r2_stiffness_min",
          "stiffness predictor: better than the training mean, every component"),
    Floor("03_vae_training", "test_metrics.r2_offsets", ">", "test_metrics.baseline_r2_offsets",
          ALL, None, "geometry: decoded offsets better than the training mean"),
    Floor("03_vae_training", "test_metrics.adjacency_accuracy_strut_pairs", ">=", 0.60, BIG,
          None, "links right over the pairs that are a strut in the truth or the reconstruction "
          "(the adopted combination at default: 0.631 in the recipe study)"),
    Floor("03_vae_training", "test_metrics.r2_positions", ">=", 0.98, BIG,
          "zheng2023.r2_positions"),
    Floor("03_vae_training", "test_metrics.r2_offsets", ">=", 0.70, BIG),
    Floor("03_vae_training", "test_metrics.r2_stiffness", ">=", 0.62, BIG,
          "zheng2023.r2_stiffness_min", "the adopted combination at default: 0.680 (smallest "
          "of 9, C2233) in the recipe study; margin 0.06"),
    Floor("03_vae_training", "latent_splits.*.r2_stiffness", ">=", 0.40, BIG, None,
          "the ablations, trained 4 epochs at default: smallest 0.47 measured"),
    # 03 (ci) and the recipe study (default, make studies): the adopted data x recipe
    Floor("03_vae_training", "recipe_study.adopted.metrics.r2_stiffness", ">",
          "recipe_study.adopted.metrics.baseline_r2_stiffness", ("ci",), "zheng2023.r2_stiffness_min",
          "the adopted combination's predictor beats the training mean"),
    Floor("03_vae_training", "recipe_study.adopted.metrics.validity_connected", ">=", 0.5, ("ci",),
          "zheng2023.validity", "the adopted combination's prior samples decode to connected trusses"),
    Floor("study:recipe", "adopted.metrics.r2_stiffness", ">=", 0.62, BIG,
          "zheng2023.r2_stiffness_min", "measured 0.680 (smallest of 9) at default: margin 0.06"),
    Floor("study:recipe", "adopted.metrics.validity_connected", ">=", 0.60, BIG,
          "zheng2023.validity", "measured 0.675 at default (the paper's measure): margin 0.075"),
    # 04: prior samples
    Floor("04_latent_space", "validity_repaired", ">=", 0.5, ALL, None,
          "most prior samples decode to a valid truss after the light repair"),
    Floor("04_latent_space", "validity_repaired", ">=", 0.90, BIG, None,
          "prior samples that are a valid truss after the light repair"),
    Floor("04_latent_space", "validity_connected", ">=", 0.5, ("ci",), "zheng2023.validity",
          "most prior samples decode to one connected truss (the paper's validity score; at "
          "default the recipe study's floor below)"),
    Floor("04_latent_space", "active_dims", ">=", 4, BIG, None,
          "the model uses its latent space (no posterior collapse)"),
    # 05: paths through the latent space decode mostly to valid trusses
    Floor("05_latent_interpolation", "traversals.*.valid_fraction", ">=", 0.5, ALL, None,
          "steps along a latent axis from a test truss decode to valid trusses"),
    Floor("05_latent_interpolation", "interpolation.*.valid_fraction", ">=", 0.5, BIG),
    Floor("05_latent_interpolation", "interpolation.*.valid_fraction_post_processed", ">=", 1.0,
          BIG, None, "every point of every interpolation path is a valid design after the "
          "paper's light post-processing (lower adjacency thresholds), judged by the rules of "
          "the data the model learnt from"),
    # 06: the design improves on its starting point by FE, and (default) leaves the data
    Floor("06_inverse_design", "designs.*.gain_over_decoded_start", ">", 0.0, ALL, None,
          "the search improves by FE on its decoded starting points (targets with a valid "
          "design; the ci model decodes few)", skip_missing=True),
    Floor("06_inverse_design", "designs.*.gain_over_start", ">", 0.0, BIG, None,
          "the best design is better by FE than the best training truss it started from"),
    Floor("06_inverse_design", "designs.*.best_improvement_percent", ">", 0.0, BIG, None,
          "the best design lies beyond the training extreme"),
    # the designs study (make studies): the inverse design's best over three search seeds at
    # its largest FE-guided budget (60 rounds per radius, 48,000 FE solves a search)
    Floor("study:designs", "best_at_largest_budget.maximize-E22", ">=", 0.085, BIG,
          "zheng2023.design.maximize-E22", "0.0900 measured (the same at 15 rounds)"),
    Floor("study:designs", "best_at_largest_budget.minimize-nu21", "<=", -3.5, BIG,
          "zheng2023.design.minimize-nu21", "-4.11 measured: beyond the paper's -2.711"),
    Floor("study:designs", "best_at_largest_budget.maximize-KV/GV", ">=", 25.0, BIG,
          "zheng2023.design.maximize-KV/GV", "31.0 measured: beyond the paper's 18"),
    # 07: the shape of Fig. 3b's cloud
    Floor("07_random_networks", "hyperbolas.tilings.I.inward", "<", 1.0, BIG, None,
          "Fig. 3b: between its arms the tilings' cloud curves inwards, as the paper's "
          "hyperbola (a convex cloud gives >= 1; 0.56 measured at default)"),
    # 08: forward model and CVAE against a mean predictor and random designs
    Floor("08_deepdram_generative", "forward_r2", ">", "forward_r2_baseline", ALL,
          "pahlavani2023.forward_r2_overall", "forward model: better than the training mean"),
    Floor("08_deepdram_generative", "cvae.r2_best_of_100", ">", "cvae.r2_best_of_100_random",
          ALL, "pahlavani2023.cvae_r2_best_of_100",
          "CVAE: its best of 100 beats the best of 100 random valid designs"),
    Floor("08_deepdram_generative", "forward_r2", ">=", (0.98, 0.98, 0.80, 0.80), BIG,
          "pahlavani2023.forward_r2_overall"),
    Floor("08_deepdram_generative", "cvae.r2_best_of_100", ">=", 0.70, BIG,
          "pahlavani2023.cvae_r2_best_of_100"),
    Floor("08_deepdram_generative", "cvae.r2_forward_vs_fe", ">=", 0.90, BIG,
          "pahlavani2023.forward_vs_fe_r2"),
    Floor("08_deepdram_generative", "double_auxetic_fraction_fe", ">=", 0.5, BIG),
    # 08: the paper's protocol (balanced cells, 1e-4, ReLU output, 200 epochs at default)
    Floor("08_deepdram_generative", "forward_trainings.balanced.r2", ">=",
          (0.94, 0.94, 0.57, 0.58), BIG, "pahlavani2023.forward_r2_poisson",
          "the paper's protocol on its own test split: 0.962 / 0.961 / 0.613 / 0.626 measured "
          "at default (7,999 training cells)"),
    Floor("08_deepdram_generative", "cvae_paper_protocol.r2_best_of_100", ">=", 0.82, BIG,
          "pahlavani2023.cvae_r2_best_of_100", "the paper's protocol: 0.866 measured at default"),
    # the protocol study (make studies, at the paper's size: 81,286 balanced of 6 million cells)
    Floor("study:protocol", "forward.paper.r2", ">=", (0.985, 0.985, 0.87, 0.87), BIG,
          "pahlavani2023.forward_r2_poisson", "the paper's protocol at the paper's size: "
          "0.990 / 0.990 / 0.892 / 0.885 measured"),
    Floor("study:protocol", "forward.ours.r2", ">=", (0.995, 0.995, 0.955, 0.96), BIG,
          "pahlavani2023.forward_r2_poisson", "our recipe on the same balanced cells: 0.998 / "
          "0.998 / 0.967 / 0.971 measured"),
    Floor("study:protocol", "forward.ours.r2", ">", "forward.paper.r2", BIG, None,
          "our recipe beats the paper's protocol on the same cells, every property"),
    Floor("study:protocol", "forward.ours-long.r2", ">=", (0.995, 0.995, 0.955, 0.96), BIG,
          "pahlavani2023.forward_r2_poisson", "twice the epochs: 0.998 / 0.998 / 0.967 / 0.971"),
    Floor("study:protocol", "cvae.r2_best_of_100", ">=", 0.91, BIG,
          "pahlavani2023.cvae_r2_best_of_100", "the paper's protocol at its size: 0.929"),
    Floor("study:protocol", "cvae.r2_target_vs_fe", ">=", 0.84, BIG, None,
          "its best of 100 by FE: 0.868 measured"),
    Floor("study:protocol", "cvae_ours_forward.r2_best_of_100", ">=", 0.91, BIG,
          "pahlavani2023.cvae_r2_best_of_100", "paired with our forward model: 0.930"),
    Floor("study:protocol", "cvae_ours_forward.r2_target_vs_fe", ">=", 0.88, BIG, None,
          "paired with our forward model, by FE: 0.904 measured"),
    # the cells study (make studies, at the paper's size: up to 16 x the balanced training split)
    Floor("study:cells", "largest_full.r2", ">=", (0.995, 0.995, 0.98, 0.98), BIG,
          "pahlavani2023.forward_r2_poisson", "our recipe on 4 x the balanced cells for the "
          "paper's epochs: 0.999 / 0.999 / 0.989 / 0.989 measured"),
    Floor("study:cells", "largest_full.r2", ">", "smallest.r2", BIG, None,
          "more cells give a better forward model, every property"),
    # 09: size-agnostic model against the mean; the heat maps' designs confirmed by FE
    Floor("09_deepdram_heatmaps", "size_agnostic_r2", ">", "size_agnostic_r2_baseline", ALL,
          "pahlavani2023.size_agnostic_r2_overall", "better than the training mean"),
    Floor("09_deepdram_heatmaps", "size_agnostic_r2", ">=", (0.95, 0.95, 0.45, 0.45), BIG,
          "pahlavani2023.size_agnostic_r2_overall",
          "tilings of turned cells (networks.FLIP), mostly unseen cells: measured 0.969 / "
          "0.964 / 0.490 / 0.507 at default (mirrored tilings gave 0.98 / 0.98 / 0.69 / 0.71)"),
    Floor("09_deepdram_heatmaps", "size_agnostic_paper_split.r2", ">=",
          (0.997, 0.997, 0.97, 0.975), BIG, "pahlavani2023.size_agnostic_r2_overall",
          "the paper's split (seen cells, unseen sizes), measured 0.9990 / 0.9991 / 0.977 / "
          "0.980 at default on tilings of turned cells; margin about 0.002 on the moduli and "
          "0.006 on the Poisson ratios"),
    Floor("09_deepdram_heatmaps", "size_agnostic_paper_split.r2_overall", ">",
          "size_agnostic_paper_split.lookup.r2_overall", BIG, None,
          "under the paper's split the model beats looking the cell up at its nearest "
          "training size"),
    Floor("09_deepdram_heatmaps", "fe_check.fe_accepted_fraction", ">=", 0.6, BIG, None,
          "accepted best designs that FE puts below MSE 0.1"),
    Floor("09_deepdram_heatmaps", "fe_confirms_model", ">=", 0.75, BIG, None,
          "of the targets the model accepts on Fig. 5b's maps, the FE accepts at least three "
          "quarters (the maps' FE rows; every target's best design at every size)"),
    Floor("09_deepdram_heatmaps", "fe_confirms_model", ">=", 0.5, ALL, None,
          "the FE rows of Fig. 5b confirm most of the model's accepted targets"),
    # 10: the Fig. 6 groups and the Fig. 7 designs confirmed by FE
    Floor("10_deepdram_stress_and_features", "stress.*.fe_accepted", ">=", 1, ALL, None,
          "each Fig. 6 group has analysed designs that FE accepts (MSE < 0.1)"),
    Floor("10_deepdram_stress_and_features", "features.*.double_auxetic_used", ">=", 1, BIG,
          "pahlavani2023.feature_designs", "Fig. 7 maps drawn from FE-confirmed double-auxetic designs"),
    Floor("10_deepdram_stress_and_features", "features.*.confirmed_in_window", ">=", 1, ALL,
          "pahlavani2023.feature_designs", "Fig. 7's window holds FE-confirmed designs at both "
          "sizes (the CVAE's candidates and the FE-guided search from them)"),
    Floor("10_deepdram_stress_and_features", "features.*.confirmed_in_window", ">=", 250, BIG,
          "pahlavani2023.feature_designs", "the paper's 250 FE-confirmed designs per size"),
    # 11: the learning curves fall: more data or more steps give a smaller test error
    Floor("11_scaling", "vae.r2_stiffness_min.exponent_size", ">", 0, BIG, None,
          "more training trusses give a better stiffness predictor"),
    Floor("11_scaling", "vae.r2_stiffness_min.exponent_steps", ">", 0, BIG, None,
          "more optimizer steps give a better stiffness predictor"),
    Floor("11_scaling", "deepdram.r2_poisson.exponent_cells", ">", 0, ALL, None,
          "more training cells give better Poisson's ratios"),
    Floor("11_scaling", "deepdram.r2_poisson.exponent_epochs", ">", 0, BIG, None,
          "more epochs give better Poisson's ratios"),
    Floor("11_scaling", "deepdram.r2_best_of_100_fe.exponent_cells", ">", 0, BIG, None,
          "a CVAE trained on more cells generates designs closer to their targets by FE"),
)  # fmt: skip


def floors_for(notebook: str | None = None, scale: str | None = None) -> list[Floor]:
    """The floors of ``notebook`` (a stem; all when None) that apply at ``scale`` (all when
    None)."""
    return [f for f in FLOORS if notebook in (None, f.notebook) and scale in (None, *f.scales)]


def resolve(record: dict, path: str):
    """The value at dotted ``path`` of ``record``; ``*`` maps over a mapping's values or a
    list (the result is then a list). A KeyError names the missing part."""
    head, _, rest = path.partition(".")
    if head == "*":
        items = record.values() if isinstance(record, dict) else record
        return [resolve(v, rest) if rest else v for v in items]
    if isinstance(record, list):
        value = record[int(head)]
    elif isinstance(record, dict) and head in record:
        value = record[head]
    else:
        raise KeyError(f"no {head!r} in the record (path {path!r})")
    return resolve(value, rest) if rest else value


_OPS = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}


def _flat(v) -> list:
    if isinstance(v, (list, tuple)):
        return [x for item in v for x in _flat(item)]
    return [v]


def check(floor: Floor, record: dict) -> str | None:
    """None when ``floor`` holds for ``record``, else a message naming the notebook, the number,
    its value and what it had to clear."""
    try:
        got = resolve(record, floor.key)
        ref = resolve(record, floor.ref) if isinstance(floor.ref, str) else floor.ref
    except (KeyError, IndexError, ValueError) as err:
        return f"{floor.notebook}: {floor.key}: not recorded ({err})"
    vals, refs = _flat(got), _flat(ref)
    if len(refs) == 1:
        refs = refs * len(vals)
    if floor.skip_missing and len(refs) == len(vals):
        kept = [(v, r) for v, r in zip(vals, refs) if v is not None]  # noqa: B905
        vals, refs = [v for v, _ in kept], [r for _, r in kept]
    label = floor.ref if isinstance(floor.ref, str) else ref
    if not vals or len(refs) != len(vals):
        return f"{floor.notebook}: {floor.key} = {got!r} cannot be compared with {label!r}"
    bad = [(v, r) for v, r in zip(vals, refs) if v is None or not _OPS[floor.op](v, r)]  # noqa: B905
    if not bad:
        return None
    why = f" ({floor.why})" if floor.why else ""
    return (f"{floor.notebook}: {floor.key} = {_short(got)} fails {floor.op} {label}"
            f"{'' if label == ref else f' = {_short(ref)}'}{why}")  # fmt: skip


def _short(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    return repr(v)
