"""The studies of ``make studies`` at ``ci`` size: each runs, writes its record under build/
(never results/ without --publish) and prints the table the docs are generated with."""

import json

import numpy as np
import pytest

from trussdesign import studies
from trussdesign.networks.specimen import READOUTS


def test_extremes_study_relabels_the_same_trusses(capsys):
    assert studies.main(["extremes", "--scale", "ci", "--seeds", "0", "--workers", "1"]) == 0
    path = studies.study_path("extremes", "ci")
    rec = json.loads(path.read_text())
    assert not studies.study_path("extremes", "ci", published=True).is_file()
    assert [(r["mirror_struts"], r["seed"]) for r in rec["rows"]] == [("merged", 0), ("doubled", 0)]
    merged, doubled = (r["summary"] for r in rec["rows"])
    assert merged["n"] == doubled["n"] and merged["struts_median"] == doubled["struts_median"]
    assert merged["max_E22"] != doubled["max_E22"]  # the labels differ, not the trusses
    assert "| paper | doubled | 0 |" in capsys.readouterr().out


def test_publishing_one_generator_keeps_the_other_generators_rows():
    def rec(generator, seeds, commit):
        rows = [{"generator": generator, "mirror_struts": m, "seed": s, "commit": commit,
                 "summary": {"n": 1}} for s in seeds for m in ("merged", "doubled")]  # fmt: skip
        return {"rows": rows, "_run": {"scale": "paper", "seeds": seeds, "commit": commit}}

    old = rec("paper", [0, 5], "aaa")
    for r in old["rows"]:
        del r["commit"]  # records published before rows carried their commit
    merged = studies.merge_rows(old, rec("authors", [0], "bbb"))
    keys = [(r["generator"], r["mirror_struts"], r["seed"], r["commit"]) for r in merged["rows"]]
    assert keys[:4] == [("paper", m, s, "aaa") for s in (0, 5) for m in ("merged", "doubled")]
    assert keys[4:] == [("authors", "merged", 0, "bbb"), ("authors", "doubled", 0, "bbb")]
    assert merged["_run"]["seeds"] == [0, 5] and merged["_run"]["commits"] == ["aaa", "bbb"]
    again = studies.merge_rows(merged, rec("paper", [5], "ccc"))  # a rerun replaces its rows
    assert [(r["seed"], r["commit"]) for r in again["rows"] if r["generator"] == "paper"] == [
        (0, "aaa"), (0, "aaa"), (5, "ccc"), (5, "ccc")]  # fmt: skip
    assert len(again["rows"]) == 6
    with pytest.raises(ValueError, match="cannot merge"):
        studies.merge_rows(old, {**rec("authors", [0], "b"), "_run": {"scale": "ci"}})


def test_readout_study_reads_every_readout_of_the_same_fe(capsys):
    args = ["readout", "--scale", "ci", "--tilings", "60", "--workers", "1"]
    assert studies.main([*args, "--flips", "mirror", "translate", "--flip-tilings", "20"]) == 0
    rec = json.loads(studies.study_path("readout", "ci").read_text())
    flips = rec["tilings_by_flip"]
    assert set(flips) == {"mirror", "translate"} and flips["translate"]["paper"]["n"] == 20
    # the subset is drawn from every size, not the first (smallest) sizes of the sorted sample
    # (the first 20 of the 60 span 3 of the 9 ci sizes)
    assert rec["flip_sizes"] > 4
    # an even mirrored tiling is halved by the free one-edge reading, a translated one is not
    m, t = flips["mirror"], flips["translate"]
    np.testing.assert_allclose(m["paper-free"]["nu"], np.multiply(0.5, m["two-edge"]["nu"]))
    assert not np.allclose(t["paper-free"]["nu"], np.multiply(0.5, t["two-edge"]["nu"]))
    assert set(rec["cells"]) == set(rec["tilings"]) == set(READOUTS)
    assert rec["tilings"]["paper"]["n"] == 60 and rec["_run"]["tilings"] == 60
    cells = rec["cells"]
    # a cell edge has 2 free of 4 nodes: the corner-counted two-edge range is half the two-edge
    np.testing.assert_allclose(
        cells["two-edge-all"]["nu"], np.multiply(0.5, cells["two-edge"]["nu"])
    )
    assert all(v["window_count"] >= 0 for v in rec["tilings"].values())
    out = capsys.readouterr().out
    assert "tilings in the Fig. 7 window" in out and "tilings, translate: nu range at 20" in out


def test_presets_adopt_the_published_study_row_closest_to_the_paper():
    """The presets' data x recipe is the one the published recipe study puts closest to the
    paper (``report.closest_recipe``: the data by its training extremes, then its recipe by
    ``report.recipe_distance``), so a new study that moves the answer fails here until the
    presets follow it."""
    from trussdesign.paths import source_root
    from trussdesign.report import adopted_recipe, closest_recipe, load_studies

    study = load_studies(source_root() / "results" / "studies").get("recipe-default")
    assert study is not None, "results/studies/recipe-default.json is published"
    assert adopted_recipe("default") == closest_recipe(study)
    assert adopted_recipe("paper") == adopted_recipe("default")


def test_recipe_distance_is_zero_at_the_paper_and_grows_away_from_it():
    from trussdesign import ledger
    from trussdesign.report import recipe_distance

    p = ledger.paper("zheng2023.table2.8/32/8").value
    v = {k: ledger.paper(f"zheng2023.{k}").value for k in ("max_E22", "min_nu21",
                                                           "max_KV_over_GV")}  # fmt: skip
    row = {"metrics": {"adjacency_accuracy_all_pairs": p[0], "r2_positions": [p[1]] * 3,
                       "r2_stiffness": list(p[2:]),
                       "validity_connected": ledger.paper("zheng2023.validity").value},
           "extremes": v}  # fmt: skip
    assert recipe_distance(row) == 0.0
    row["metrics"]["validity_connected"] *= 0.5  # one of 15 numbers off by half
    assert abs(recipe_distance(row) - 0.5 / 15) < 1e-12
    row["design"] = {"maximize-E22": {"best_fe": None}}  # no valid design scores 1
    assert abs(recipe_distance(row) - 1.5 / 16) < 1e-12
    # several search seeds: a target scores the mean of its searches' deviations
    paper = ledger.paper("zheng2023.design.maximize-E22").value
    row["design_by_seed"] = {"maximize-E22": [paper, None, 0.5 * paper]}
    assert abs(recipe_distance(row) - (0.5 + 0.5) / 16) < 1e-12


def test_designs_study_reads_every_optimum_back(capsys):
    """Fig. 4's inverse design per search seed and refinement budget: each valid optimum
    exported and homogenized again by the CLI's path gives the same property; a larger budget
    runs more FE solves; the table names every target and budget"""
    assert studies.main(["designs", "--scale", "ci", "--seeds", "0",
                         "--refine-rounds", "1", "3"]) == 0  # fmt: skip
    rec = json.loads(studies.study_path("designs", "ci").read_text())
    names = ["maximize-E22", "minimize-nu21", "maximize-KV/GV"]
    assert [r["objective"] for r in rec["rows"]] == names * 2
    assert [r["refine_rounds"] for r in rec["rows"]] == [1] * 3 + [3] * 3
    pairs = [(f["refine_evaluated"], m["refine_evaluated"])
             for f, m in zip(rec["rows"][:3], rec["rows"][3:], strict=True)]  # fmt: skip
    assert all(few <= more for few, more in pairs)  # 0 where no start is valid
    assert any(0 < few < more for few, more in pairs)
    valid = [r for r in rec["rows"] if r["best"] is not None]
    assert valid, "the ci model finds no valid design for any target"
    for r in valid:
        assert abs(r["read_back"] - r["best"]) <= 1e-9 * abs(r["best"])
        assert r["best_eigenvalue_ratio"] > 0
    out = capsys.readouterr().out
    assert "| maximize-KV/GV | 3 (" in out and "read back" in out


def test_protocol_study_trains_both_recipes_on_the_same_balanced_cells(capsys):
    """Deep-DRAM's paper protocol beside our recipe: one balanced set, one split, both scored
    on it, on their training split and on natural cells; the CVAE of the protocol scored as
    notebook 08 scores it; the table names the paper's row"""
    from trussdesign.presets import preset

    assert studies.main(["protocol", "--scale", "ci"]) == 0
    rec = json.loads(studies.study_path("protocol", "ci").read_text())
    P = preset("ci")
    assert rec["balanced"] <= P.randomnet_balanced < rec["pool"]
    assert rec["natural_cells"] == min(20_000, rec["pool"] - rec["balanced"])
    paper, ours = rec["forward"]["paper"], rec["forward"]["ours"]
    assert paper["n_train"] == ours["n_train"] < rec["balanced"]
    assert paper["epochs"] == ours["epochs"] == P.forward_paper_epochs
    assert paper["options"]["lr"] == 1e-4 and paper["options"]["output"] == "relu"
    assert ours["options"]["augment"] and not paper["options"]["augment"]
    assert min(ours["r2"][:2]) > 0.2  # even 10 epochs learn the moduli with our recipe
    # the longer run continues the shorter one: same split, twice the epochs, fitting better
    long = rec["forward"]["ours-long"]
    assert long["recipe"] == "ours" and long["epochs"] == 2 * ours["epochs"]
    assert long["n_train"] == ours["n_train"] and sum(long["train_r2"]) > sum(ours["train_r2"])
    for key, fwd in (("cvae", "paper"), ("cvae_ours_forward", "ours")):
        cv = rec[key]
        assert cv["forward"] == fwd and cv["targets"] == P.cvae_eval_targets
        assert 0 <= cv["valid_fraction"] <= 1
    out = capsys.readouterr().out
    assert "| paper | 81,569 balanced cells, 200 epochs |" in out and "CVAE by the paper" in out
    assert "| our recipe (1e-3, linear output, symmetry images), continued |" in out


def test_sizesplit_study_splits_the_error_by_width_for_each_convention(capsys):
    """the size-agnostic model's paper split per tiling convention and count of cells: the
    error shares over the widths cover every test tiling, the conventions' data differ"""
    assert studies.main(["sizesplit", "--scale", "ci", "--cells", "6", "12",
                         "--flips", "rotate", "mirror"]) == 0  # fmt: skip
    rec = json.loads(studies.study_path("sizesplit", "ci").read_text())
    assert [(r["flip"], r["cells"]) for r in rec["rows"]] == [
        ("rotate", 6), ("rotate", 12), ("mirror", 6), ("mirror", 12)]  # fmt: skip
    for r in rec["rows"]:
        for which in ("model", "lookup"):
            shares = np.array([b["sse_share"] for b in r["by_width"][which]])
            np.testing.assert_allclose(shares.sum(0), 1.0)
        assert sum(r["tilings"]) == r["cells"] * r["sizes"]  # train, validation, test
        assert all(0 <= f <= 1 for f in r["within_cell_fraction"])
    rot, mir = rec["rows"][1], rec["rows"][3]
    assert rot["within_cell_fraction"] != mir["within_cell_fraction"]
    assert "| rotate | 12 x " in capsys.readouterr().out


def test_closest_recipe_chooses_the_data_by_its_extremes_then_the_recipe():
    """a row that wins the single distance by its model scores on data further from the
    paper's does not choose the data; on the chosen data, the recipe of least distance wins"""
    from trussdesign import ledger
    from trussdesign.report import closest_recipe, data_distance, least_distance_recipe

    p = ledger.paper("zheng2023.table2.8/32/8").value
    good = {"adjacency_accuracy_all_pairs": p[0], "r2_positions": [p[1]] * 3,
            "r2_stiffness": list(p[2:]), "validity_connected": 0.823}  # fmt: skip
    poor = dict(good, r2_stiffness=[0.5] * 9)
    paper_x = {k: ledger.paper(f"zheng2023.{k}").value
               for k in ("max_E22", "min_nu21", "max_KV_over_GV")}  # fmt: skip
    near = dict(paper_x, min_nu21=0.9 * paper_x["min_nu21"])  # one extreme 10% off
    far = dict(paper_x, min_nu21=0.5 * paper_x["min_nu21"])  # 50% off
    rows = [{"data": "far", "recipe": "a", "metrics": good, "extremes": far},
            {"data": "near", "recipe": "a", "metrics": poor, "extremes": near},
            {"data": "near", "recipe": "b", "metrics": dict(poor, r2_stiffness=[0.6] * 9),
             "extremes": near}]  # fmt: skip
    assert abs(data_distance(rows[1]) - 0.1 / 3) < 1e-12
    assert least_distance_recipe({"rows": rows}) == ("far", "a")
    assert closest_recipe({"rows": rows}) == ("near", "b")


def test_metrics_study_tests_every_reading_on_the_balanced_cells(capsys):
    """the metrics study at ci: every reading of R^2 x MSE units against the paper's three
    pairs, on the preset's balanced cells; its table names the paper's pairs. The published
    study (the paper's size) admits the reading the ledger compares the paper's overall R^2
    with (variance-weighted, raw units), and no reading with the MSE in raw units."""
    from trussdesign.ml.metrics import MSE_UNITS, R2_READINGS
    from trussdesign.presets import preset

    assert studies.main(["metrics", "--scale", "ci"]) == 0
    rec = json.loads(studies.study_path("metrics", "ci").read_text())
    assert rec["n"] <= preset("ci").randomnet_balanced < rec["pool"]
    assert len(rec["rows"]) == len(R2_READINGS) * len(MSE_UNITS)
    assert all(len(r["pairs"]) == 3 for r in rec["rows"])
    out = capsys.readouterr().out
    assert "forward model (paper: R^2 0.997, MSE 6.0e-05; per property > 0.999 / > 0.993)" in out
    from trussdesign.paths import source_root

    pub = json.loads((source_root() / "results" / "studies" / "metrics-paper.json").read_text())
    from trussdesign.ledger import paper

    assert pub["_run"]["scale"] == "paper" and pub["pool"] == paper("pahlavani2023.cells").value
    assert "variance-weighted; scaled" in pub["consistent"]
    assert not any(c.endswith("; raw") for c in pub["consistent"])


def test_cvae_loss_study_trains_each_reading_of_eq5_on_one_forward_model(capsys):
    """the cvaeloss study at ci: one CVAE per (reduction, weight), all on the same balanced
    cells and forward model; the averaged terms are the summed ones over their entries (the
    reconstruction of 42 bits about 42 times smaller); the table names the paper's row"""
    assert studies.main(["cvaeloss", "--scale", "ci", "--variants", "sum:1", "mean:1"]) == 0
    rec = json.loads(studies.study_path("cvaeloss", "ci").read_text())
    summed, averaged = rec["rows"]
    assert (summed["reduction"], averaged["reduction"]) == ("sum", "mean")
    assert summed["n_train"] == averaged["n_train"] < rec["balanced"]
    assert 10 < summed["recon"] / averaged["recon"] < 100
    assert 0 <= averaged["valid_fraction"] <= 1
    out = capsys.readouterr().out
    assert (
        "| paper (eq. 5: unit weights) | 1 | 0.865 / 0.977 |" in out and "| averaged | 1 |" in out
    )
    with pytest.raises(SystemExit):
        studies.main(["cvaeloss", "--scale", "ci", "--variants", "sum:heavy"])


def test_cell_count_study_grows_nested_training_sets_on_one_test_split(capsys):
    """the cells study at ci: below the balanced training split nested subsets of it, above it
    the paper's undersampling at a larger target (containing the balanced set, less its
    validation and test cells) for the same optimizer steps; every training is tested on the
    same balanced test cells; the power law reads the cells for the paper's R^2"""
    from trussdesign.pipelines.deepdram import _cell_count_sets, cell_count_study, unit_cell_dataset
    from trussdesign.presets import preset

    assert studies.main(["cells", "--scale", "ci", "--factors", "0.5", "1", "1.4",
                         "--full-epochs", "1.4"]) == 0  # fmt: skip
    rec = json.loads(studies.study_path("cells", "ci").read_text())
    P = preset("ci")
    half, one, more, more_long = rec["rows"]
    assert [r["factor"] for r in rec["rows"]] == [0.5, 1.0, 1.4, 1.4]
    assert [r["budget"] for r in rec["rows"]] == ["epochs", "epochs", "steps", "epochs"]
    assert half["n_train"] < one["n_train"] < more["n_train"] == more_long["n_train"]
    assert half["epochs"] == one["epochs"] == P.forward_paper_epochs > more["epochs"]
    assert more_long["epochs"] == P.forward_paper_epochs  # continued from the same-steps run
    assert more_long["train_seconds"] >= more["train_seconds"]
    assert set(rec["fits"]) == {"E11_rel", "E22_rel", "nu12", "nu21"}
    ds = unit_cell_dataset("ci", 0, progress=False)
    sets, held, outside = _cell_count_sets(ds, P, 0, (0.5, 1, 1.4))
    test = set(held["test"].tolist())
    assert set(sets[0.5]) <= set(sets[1]) <= set(sets[1.4])  # nested
    assert not (set(sets[1.4]) & (test | set(held["val"].tolist())))  # never trained on
    assert not (set(outside.tolist()) & set(sets[1.4].tolist()))
    assert len(sets[1]) == one["n_train"] and len(held["test"]) > 0
    out = capsys.readouterr().out
    assert "| paper: 81,569 balanced cells | 200 epochs |" in out and "(x1.4)" in out
    assert "target, for the paper's epochs (x1.4)" in out
    with pytest.raises(ValueError, match="positive"):
        _cell_count_sets(ds, P, 0, (0, 1))
    with pytest.raises(ValueError, match="full_epochs must be factors above 1"):
        cell_count_study("ci", 0, (0.5, 1), full_epochs=(1,))


def test_columns_study_decodes_the_stiffest_column_trusses(capsys):
    """the stiffest column trusses and the stiffest training trusses, encoded and decoded by
    the ci model: one row per column count, E22 by FE equal to rho times the aligned share,
    wrong links counted, decoded E22 only for valid decodings; the table names both parts"""
    assert studies.main(["columns", "--scale", "ci"]) == 0
    rec = json.loads(studies.study_path("columns", "ci").read_text())
    assert [r["columns"] for r in rec["columns"]] == list(range(1, 10))
    for r in rec["columns"]:
        assert abs(r["E22"] - 0.15 * r["share"]) < 1e-9
    for r in rec["columns"] + rec["training"]:
        assert 0 <= r["wrong_links"] <= 351
        assert (r["decoded_E22"] is None) == (not r["decoded_valid"])
    assert len(rec["training"]) == 10
    assert rec["conventions"]["mirror_struts"] in ("merged", "doubled")
    e = [r["E22"] for r in rec["training"]]
    assert e == sorted(e, reverse=True)
    out = capsys.readouterr().out
    assert "| 5 columns |" in out and "stiffest training trusses" in out
    from trussdesign.vae.evaluate import reconstruct_trusses

    with pytest.raises(ValueError, match="at least one truss"):
        reconstruct_trusses(None, [])
