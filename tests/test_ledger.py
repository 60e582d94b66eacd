"""The results ledger and the README's generated tables: floors that can fail, and do when the
method is broken on purpose."""

import json
import re

import numpy as np
import pytest

from trussdesign import ledger, report
from trussdesign.notebooks import list_notebooks
from trussdesign.paths import source_root


def _floor(notebook, key, ref=None):
    (f,) = [f for f in ledger.FLOORS if (f.notebook, f.key) == (notebook, key)
            and (ref is None or f.ref == ref)]  # fmt: skip
    return f


def test_resolve_and_check_on_closed_values():
    rec = {"a": {"x": [0.5, 0.7], "base": [0.0, 0.1]}, "d": {"p": {"g": 2}, "q": {"g": None}}}
    assert ledger.resolve(rec, "a.x") == [0.5, 0.7]
    assert ledger.resolve(rec, "d.*.g") == [2, None]
    assert ledger.resolve(rec, "a.x.1") == 0.7
    with pytest.raises(KeyError, match="'y'"):
        ledger.resolve(rec, "a.y")
    F = ledger.Floor
    assert ledger.check(F("nb", "a.x", ">", "a.base"), rec) is None  # element-wise
    msg = ledger.check(F("nb", "a.x", ">", 0.6, why="too low"), rec)
    assert msg.startswith("nb: a.x = [0.5, 0.7] fails > 0.6") and "too low" in msg
    assert "fails > [0.6, 0.8]" in ledger.check(F("nb", "a.x", ">", [0.6, 0.8]), rec)
    shifted = {"a": {"x": [0.5, 0.7], "base": [0.6, 0.1]}}  # one element below its baseline
    assert "fails > a.base = [0.6, 0.1]" in ledger.check(F("nb", "a.x", ">", "a.base"), shifted)
    assert ledger.check(F("nb", "a.x", "<=", (0.5, 0.7)), rec) is None
    # a missing design fails, unless the floor skips missing values; all missing still fails
    assert ledger.check(F("nb", "d.*.g", ">", 1), rec) is not None
    assert ledger.check(F("nb", "d.*.g", ">", 1, skip_missing=True), rec) is None
    assert ledger.check(F("nb", "d.q.g", ">", 1, skip_missing=True), rec) is not None
    assert "not recorded" in ledger.check(F("nb", "zz", ">", 0), rec)


def test_every_floor_names_a_notebook_a_paper_value_and_its_scales():
    stems = {p.stem for p in list_notebooks()}
    for f in ledger.FLOORS:
        assert f.notebook in stems or f.notebook.startswith("study:"), f
        assert f.op in (">", ">=", "<", "<="), f
        assert set(f.scales) <= {"ci", "default", "paper"} and f.scales, f
        if f.paper is not None:
            assert ledger.paper(f.paper).where, f
    for key, v in ledger.PAPER.items():
        assert key.split(".")[0] in ("zheng2023", "pahlavani2023") and v.where, key
    # every notebook with a trained model or an FE-checked search has a floor at ci
    at_ci = {f.notebook for f in ledger.floors_for(scale="ci")}
    assert {"03_vae_training", "06_inverse_design", "08_deepdram_generative",
            "09_deepdram_heatmaps", "10_deepdram_stress_and_features"} <= at_ci  # fmt: skip
    with pytest.raises(KeyError, match="no paper value"):
        ledger.paper("zheng2023.nothing")


def test_the_readme_results_are_generated_from_the_tracked_default_records():
    """Every table of the README equals what ``python -m trussdesign.report`` generates from
    ``results/default`` (the records of the last published run), and the default floors hold
    there."""
    folder = source_root() / "results" / "default"
    records = report.load_records(folder)
    assert records, f"no records in {folder}: run `make figures` (it publishes them)"
    assert {r["_run"]["scale"] for r in records.values()} == {"default"}
    bench = source_root() / "results" / "bench" / "all.json"
    bench = json.loads(bench.read_text()) if bench.is_file() else None
    ci = report.load_ci_timings(source_root() / "results" / "ci" / "timings.json")
    assert ci, "no results/ci/timings.json: run `python -m trussdesign.notebooks run --scale ci`"
    build = source_root() / "results" / "bench" / "dataset_build.json"
    build = json.loads(build.read_text()) if build.is_file() else None
    studies = report.load_studies(source_root() / "results" / "studies")
    for page in [source_root() / "README.md", *(source_root() / "docs").glob("*.md")]:
        text = page.read_text()
        assert report.render(text, records, bench, ci, build, studies) == text, (
            f"{page.name} differs from the records: run `python -m trussdesign.report`"
        )
    assert report.check_floors({**records, **report.study_records(studies)}) == []


def test_load_records_names_a_malformed_file(tmp_path):
    (tmp_path / "03_vae_training.json").write_text("{not json")
    with pytest.raises(ValueError, match="03_vae_training.json: not valid JSON"):
        report.load_records(tmp_path)


def test_a_broken_loss_fails_the_forward_model_floor(tmp_path):
    """The floor of notebook 08 (forward R^2 above the training mean on the same test split),
    on a small model trained right and trained on shuffled labels (a broken loss: the targets
    no longer belong to the inputs)."""
    from trussdesign.deepdram.training import train_forward
    from trussdesign.ml.metrics import mean_baseline_r2
    from trussdesign.networks import PROPERTY_NAMES, Z_GROUPS, random_designs, unit_cell_properties

    rng = np.random.default_rng(3)
    d = np.concatenate([random_designs(rng, e, 300) for e in Z_GROUPS.values()])
    cells = {"design": d, **unit_cell_properties(d)}
    shuffled = {**cells, **{k: rng.permutation(cells[k]) for k in PROPERTY_NAMES}}
    floor = _floor("08_deepdram_generative", "forward_r2", "forward_r2_baseline")
    results = {}
    for name, data in (("right", cells), ("broken", shuffled)):
        _, _, info = train_forward(data, tmp_path / name, epochs=30, lr=1e-3, augment=True)
        Y = np.column_stack([data[k] for k in PROPERTY_NAMES])
        base = mean_baseline_r2(Y[info["split"]["train"]], Y[info["split"]["test"]])
        results[name] = ledger.check(floor, {"forward_r2": info["test"]["r2"],
                                             "forward_r2_baseline": base})  # fmt: skip
    assert results["right"] is None
    assert results["broken"] is not None and "forward_r2" in results["broken"]


def test_report_tables_from_records(tmp_path):
    """The generated tables take the paper's column from the ledger and ours from the record."""
    r06 = {"designs": {"maximize-E22": {
        "n_training": 1000, "training_extreme": 0.05, "start_fe": 0.05,
        "final_step_best_fe": 0.055, "final_step_best_improvement_percent": 10.0,
        "gradient_best_fe": 0.06, "gradient_best_improvement_percent": 20.0,
        "refined_best_fe": None, "refined_best_improvement_percent": None}}}  # fmt: skip
    table = report.design_table(r06)
    assert "0.055 (+10.0%)" in table and "no valid design" in table
    assert "0.068 -> 0.103 (+51.5%)" in table  # the ledger's paper values
    block = (
        "| notebook | reproduces | figures | default |\n|---|---|---|---|\n| `03_x` | a | `f` | |"
    )
    one_run = {"seconds": 754.0, "commit": "abc", "from_scratch": True}
    out = report.notebook_runtimes(block, {"03_x": {"_run": one_run}},
                                   {"03_x": {"seconds": 41.3}})  # fmt: skip
    assert "| `03_x` | a | `f` | 41 s | 13 min |" in out
    assert "| total | | | 41 s | 13 min (754 s) |" in out
    again = report.notebook_runtimes(out, {"03_x": {"_run": one_run}})
    assert "| `03_x` | a | `f` |  | 13 min |" in again  # the new layout reads back
    # two notebooks at a time: the total row adds the run's wall time, first start to last end
    two = {
        "03_x": {"_run": {**one_run, "jobs": 2, "started": 100.0, "finished": 854.0}},
        "04_y": {"_run": {**one_run, "jobs": 2, "started": 110.0, "finished": 700.0}},
    }
    assert (
        report.run_wall(two) == (754.0, 2) and report.run_wall({"03_x": {"_run": one_run}}) is None
    )
    block2 = block + "\n| `04_y` | b | `g` | |"
    assert "25 min (1,508 s); wall 13 min, 2 notebooks at a time |" in report.notebook_runtimes(
        block2, two
    )
    # the times of mixed commits, of uncommitted code or of a cached rerun are not published
    for bad, why in (({"commit": "def"}, "2 commits"), ({"commit": "abc+modified"}, "uncommitted"),
                     ({"from_scratch": False}, "empty data cache")):  # fmt: skip
        first = {**one_run, "commit": bad.get("commit", "abc").replace("def", "abc")}
        records = {"03_x": {"_run": first}, "04_y": {"_run": {**one_run, **bad}}}
        out = report.notebook_runtimes(block, records)
        assert "13 min" not in out and why in out, out


def test_the_peak_stress_readings_are_ranked_by_their_distance_to_the_paper():
    """mean |ln(ours / paper)| over the paper's three Fig. 6 groups, nearest first; the
    stress table names the ranking and both orders of the groups"""
    paper = report._v("pahlavani2023.peak_stress_difference_percent")
    groups = []
    for k, p in enumerate(paper):
        readings = {"ratio, middle third": p, "ratio, all accepted": 2 * p,
                    "relative, middle third": p / 2, "relative, all accepted": p / 2}  # fmt: skip
        if k == 0:
            readings["relative, all accepted"] = p  # one group exact
        groups.append({"size": [4 + k, 4], "readings": readings, "analysed": 10, "accepted": 10,
                       "difference_percent": readings["ratio, middle third"],
                       "fe_within_tolerance": 0})  # fmt: skip
    d = report.peak_reading_distances({"stress": groups})
    assert list(d)[0] == "ratio, middle third" and d["ratio, middle third"] == 0.0
    assert d["ratio, all accepted"] == pytest.approx(np.log(2))
    assert d["relative, all accepted"] == pytest.approx(2 / 3 * np.log(2))
    table = report.stress_table({"stress": groups, "features": {}})
    assert "ratio, middle third: 0.00; relative, all accepted: 0.46" in table
    with pytest.raises(ValueError, match="3 Fig. 6 groups"):
        report.peak_reading_distances({"stress": groups[:2]})


def test_study_tables_and_floors_from_a_study_record():
    """The recipe and extremes studies' tables take the paper's row from the ledger and ours
    from the record; a study's floors are checked like a notebook's (and fail when the number
    is below)."""
    metrics = {"adjacency_accuracy_all_pairs": 0.98, "r2_positions": [0.99, 0.99, 0.99],
               "r2_stiffness": [0.9] * 9, "validity_connected": 0.95, "validity_raw": 0.3,
               "validity_repaired": 0.99}  # fmt: skip
    extremes = {"max_E22": 0.07, "min_nu21": -1.2, "max_KV_over_GV": 6.0}
    rows = [{"data": d, "recipe": r, "n_train": 96_000, "metrics": metrics, "extremes": extremes,
             "train_seconds": 600.0} for d in ("paper-text, merged", "authors, doubled")
            for r in ("ours", "authors")]  # fmt: skip
    study = {"rows": rows, "adopted": rows[0], "_run": {"scale": "default", "seed": 0,
                                                        "commit": "abc"}}  # fmt: skip
    table = report.recipe_table(study, ("authors, doubled", "ours"))
    assert table.count("(adopted)") == 1 and "authors, doubled (adopted)" in table
    assert "| paper (965,736 trusses) | theirs | 0.999 | 0.999 | 0.982 to 0.995 | 82.3%" in table
    assert "95.0% / 30.0% / 99.0%" in table and "0.070 / -1.200 / 6.0" in table
    summary = {
        "n": 965_000,
        "max_E22": 0.065,
        "min_nu21": -1.5,
        "nu21_below_-0.4": 12,
        "max_KV_over_GV": 11.1,
        "E_min": 8e-5,
        "E_max": 0.09,
        "crossing_fraction": 0.0,
    }
    ext = {"rows": [{"generator": "paper", "mirror_struts": "doubled", "seed": 5,
                     "summary": summary, "build_seconds": 480.0}],
           "_run": {"scale": "paper", "commit": "abc"}}  # fmt: skip
    t = report.extremes_table(ext)
    assert "| 965,736 | 0.068 | -1.897 |" in t
    assert "| paper | doubled | 5 | 965,000 | 0.065 | -1.50 | 12 | 11.1 |" in t
    recs = report.study_records({"recipe-default": study, "recipe-ci": study})
    assert set(recs) == {"study:recipe"}
    for f in ledger.floors_for("study:recipe", "default"):
        assert ledger.check(f, recs["study:recipe"]) is None, f
        low = {**study, "adopted": {**rows[0], "metrics": {
            **metrics, "validity_connected": 0.0, "r2_stiffness": [0.0] * 9}}}  # fmt: skip
        assert ledger.check(f, low) is not None, f
    assert ledger.floors_for("study:recipe", "default")


def test_readme_and_docs_link_only_to_files_that_exist():
    """Every relative markdown link of the README and of docs/*.md names a file of the
    checkout (figures included), so a moved page or a renamed figure fails here."""
    pages = [source_root() / "README.md", *sorted((source_root() / "docs").glob("*.md"))]
    assert len(pages) > 3
    broken = []
    for page in pages:
        for target in re.findall(r"\]\(([^)\s]+)\)", page.read_text()):
            if target.startswith(("http://", "https://", "#", "mailto:")):
                continue
            path = (page.parent / target.split("#", 1)[0]).resolve()
            if not path.exists():
                broken.append(f"{page.name}: {target}")
    assert not broken, broken


def test_paper_preset_training_estimates_come_from_the_benchmark_rates():
    from trussdesign.bench import DEEPDRAM_TRAINING_CASES, TRAINING_CASES

    trained = {k: {"samples_per_s": 1000.0} for k in (*TRAINING_CASES, *DEEPDRAM_TRAINING_CASES)}
    rows = report._training_estimates(trained, {"paper_n_train": 3_600_000},
                                      {"paper_epochs": 200, "paper_cells": 72_000})  # fmt: skip
    assert len(rows) == 4
    # 3.6e6 trusses x 200 epochs at 1,000 samples/s: 200 h
    assert rows[0].startswith("| truss VAE (ours), 200 epochs") and "| 200.0 h |" in rows[0]
    assert "| 4.0 h |" in rows[1]  # 72,000 cells x 200 epochs / 1,000 per s


def test_the_paper_size_extremes_claims_read_the_paper_presets_own_dataset():
    """The status table's paper-size training-data rows read the extremes study's row of the
    ``paper`` preset's generator and strut count at seed 0, also when a ``default`` study of
    the same name exists."""
    from trussdesign.presets import preset

    P = preset("paper")

    def row(generator, mirror, seed, e22):
        return {"generator": generator, "mirror_struts": mirror, "seed": seed,
                "summary": {"max_E22": e22, "min_nu21": -1.0, "max_KV_over_GV": 5.0}}  # fmt: skip

    paper = {"rows": [row("paper", "merged", 0, 0.09), row(P.dataset_generator, "merged", 0, 0.01),
                      row(P.dataset_generator, P.dataset_mirror_struts, 5, 0.02),
                      row(P.dataset_generator, P.dataset_mirror_struts, 0, 0.0654)],
             "_run": {"scale": "paper"}}  # fmt: skip
    recs = report.study_records({"extremes-paper": paper, "extremes-default": {"rows": []}})
    table = report.status_table(recs)
    line = [ln for ln in table.splitlines() if "at the paper's size (965,736" in ln]
    assert line and "| 0.0654 |" in line[0] and "study `extremes` at `paper`" in line[0]


def test_a_study_run_only_at_the_paper_size_has_its_floors_and_claims():
    """The protocol study is published at ``paper`` size only: it stands in for the default
    study's name, a default study of the same name wins, its floors fail when a number drops
    and its claims reach the status table."""
    rows = {"paper": {"r2": [0.99, 0.99, 0.89, 0.885]}, "ours": {"r2": [0.998] * 2 + [0.97] * 2},
            "ours-long": {"r2": [0.998] * 2 + [0.97] * 2}}  # fmt: skip
    cv = {"r2_best_of_100": 0.93, "r2_target_vs_fe": 0.9, "r2_one_shot": 0.74}
    rec = {"forward": rows, "cvae": cv, "cvae_ours_forward": cv, "_run": {"scale": "paper"}}
    recs = report.study_records({"protocol-paper": rec})
    assert recs == {"study:protocol": rec, "study:protocol@paper": rec}
    assert report.study_records({"protocol-paper": rec, "protocol-default": {}}) == {
        "study:protocol": {}, "study:protocol@paper": rec}  # fmt: skip
    assert ledger.floors_for("study:protocol", "paper")
    assert report.check_floors(recs) == []
    low = {**rec, "forward": {**rows, "ours": {"r2": [0.99, 0.99, 0.8, 0.8]}}}
    failed = report.check_floors({"study:protocol": low})
    assert any("forward.ours.r2" in m for m in failed)
    table = report.status_table(recs)
    assert "study `protocol`" in table and "at the paper's size" in table


def test_two_runs_compare_number_by_number_leaving_times_out():
    """Repeatability (``python -m trussdesign.report --compare A B``): equal numbers counted
    as identical, a changed one named, times and rates and the ``_run`` entry ignored."""
    from trussdesign.report import compare_records

    a = {"_run": {"seconds": 3.0}, "r2": [0.9, 0.8], "fit": {"b": 1.5, "train_seconds": 4.0},
         "ok": True, "name": "x"}  # fmt: skip
    b = {"_run": {"seconds": 9.0}, "r2": [0.9, 0.7], "fit": {"b": 1.5, "train_seconds": 8.0},
         "ok": False, "name": "y", "extra": 1}  # fmt: skip
    c = compare_records(a, b)
    assert (c["compared"], c["identical"], c["differing"]) == (3, 2, ["r2[1]"])
    assert c["only_in_one"] == 1
    assert compare_records(a, a)["identical"] == 3


def test_the_cells_study_reads_its_largest_full_epoch_set_and_its_smallest():
    """The cells study's status rows and floors read its largest training set that ran the
    paper's epochs (not a larger one trained for fewer epochs) and its smallest set."""

    def row(n, budget, r2):
        return {"n_train": n, "budget": budget, "r2": r2}

    rows = [row(100, "epochs", [0.9] * 4), row(400, "steps", [0.999] * 4),
            row(200, "epochs", [0.95] * 4), row(400, "epochs", [0.99] * 4)]  # fmt: skip
    recs = report.study_records({"cells-paper": {"rows": rows, "_run": {"scale": "paper"}}})
    for name in ("study:cells", "study:cells@paper"):
        assert recs[name]["smallest"]["n_train"] == 100
        assert recs[name]["largest_full"] == row(400, "epochs", [0.99] * 4)
    old = [{"n_train": 5, "r2": [0.5] * 4}]  # a record from before rows carried a budget
    assert report.study_records({"cells-paper": {"rows": old}})["study:cells"]["largest_full"]
