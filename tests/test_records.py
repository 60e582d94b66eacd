"""The record schema (trussdesign.records) is the one definition that the recorder, the report,
the floors and the notebook tests share."""

import json

import pytest

from trussdesign import ledger, records, report
from trussdesign.notebooks import Recorder
from trussdesign.paths import source_root

from .notebook_expectations import EXPECTATIONS

NOTEBOOKS = sorted(p.stem for p in (source_root() / "notebooks").glob("[0-9][0-9]_*.py"))


def test_every_notebook_has_a_schema_and_declares_it():
    assert list(records.RECORDS) == NOTEBOOKS
    for name in NOTEBOOKS:
        src = (source_root() / "notebooks" / f"{name}.py").read_text()
        assert f'setup(scale, results_path, "{name}"' in src, name
        for key, f in records.RECORDS[name].items():
            assert f.doc and not key.startswith("_"), (name, key)


def test_the_floors_and_the_test_expectations_name_schema_keys():
    for f in ledger.FLOORS:
        if f.notebook in records.RECORDS:
            records.check_key(f.notebook, f.key)
            if isinstance(f.ref, str):  # a baseline recorded in the same run
                records.check_key(f.notebook, f.ref)
    for name, rows in EXPECTATIONS.items():
        for key, _, _ in rows:
            records.check_key(name, key)


def test_the_published_records_fit_their_schemas_exactly():
    folder = source_root() / "results" / "default"
    for name in NOTEBOOKS:
        rec = json.loads((folder / f"{name}.json").read_text())
        assert records.problems(name, rec) == [], name


def test_the_recorder_refuses_a_key_its_notebook_does_not_define(tmp_path):
    rec = Recorder(tmp_path / "07_random_networks.json", "07_random_networks")
    rec["n_unit_cells"] = 10
    with pytest.raises(records.RecordKeyError, match="07_random_networks records no key "
                       "'n_unit_cell'"):  # fmt: skip
        rec["n_unit_cell"] = 10
    assert json.loads((tmp_path / "07_random_networks.json").read_text()) == {"n_unit_cells": 10}
    with pytest.raises(records.RecordKeyError, match="no record schema for notebook '99_x'"):
        Recorder(None, "99_x")
    free = Recorder(None)  # no notebook named: any key (scratch use)
    free["anything"] = 1


def test_problems_name_unknown_and_missing_keys_and_the_report_refuses_unknown(tmp_path):
    got = records.problems("06_inverse_design", {"design": {}, "_run": {}})
    assert got == ["06_inverse_design: unknown key 'design'",
                   "06_inverse_design: missing key 'designs'"]  # fmt: skip
    assert records.problems("03_vae_training", {k: 0 for k in records.RECORDS[
        "03_vae_training"] if k != "recipe_study"}) == []  # optional  # fmt: skip
    (tmp_path / "06_inverse_design.json").write_text(json.dumps({"design": {}}))
    with pytest.raises(ValueError, match="06_inverse_design.json: not a record of its "
                       "notebook's schema: 06_inverse_design: unknown key 'design'"):  # fmt: skip
        report.load_records(tmp_path)


def test_the_docs_list_every_key():
    text = (source_root() / "docs" / "records.md").read_text()
    for name, keys in records.RECORDS.items():
        for key in keys:
            assert f"| {name} | `{key}` |" in text, (name, key)
