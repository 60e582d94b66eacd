"""Execute every notebook at scale="ci" and assert the key numbers it records."""

import json
import operator
import shutil
import subprocess

import pytest

from trussdesign import ledger
from trussdesign.notebooks import NotebookError, list_notebooks, run_notebook
from trussdesign.paths import source_root

from .notebook_expectations import EXPECTATIONS

NOTEBOOKS = list_notebooks()


def _git_status():
    if shutil.which("git") is None or not (source_root() / ".git").exists():
        return None
    out = subprocess.run(["git", "status", "--porcelain", "--ignored=no"], cwd=source_root(),
                         capture_output=True, text=True, check=True)  # fmt: skip
    return out.stdout


STATUS_BEFORE = _git_status()  # at collection, before any notebook ran
OPS = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le, "==": operator.eq}


def test_every_notebook_has_expectations():
    assert NOTEBOOKS, "no notebooks found"
    assert {p.stem for p in NOTEBOOKS} == set(EXPECTATIONS)


@pytest.mark.notebook
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_at_ci_scale(path, tmp_path):
    run = run_notebook(path, scale="ci", out_dir=tmp_path, timeout=900)
    for key, op, value in EXPECTATIONS[path.stem]:
        assert key in run.results, f"{path.stem} did not record {key!r}"
        got = run.results[key]
        if callable(op):
            assert op(got), f"{path.stem}: {key} = {got!r} fails {op.__doc__ or op}"
        else:
            assert OPS[op](got, value), f"{path.stem}: {key} = {got!r}, expected {op} {value!r}"
    # the ledger's floors at ci: the method against the trivial baselines of the same run
    failed = [m for f in ledger.floors_for(path.stem, "ci") if (m := ledger.check(f, run.results))]
    assert not failed, "\n".join(failed)


def test_failing_cell_fails_and_names_the_notebook(tmp_path):
    src = tmp_path / "99_broken.py"
    src.write_text(
        '# %% tags=["parameters"]\nscale = "ci"\nseed = 0\nfigures_dir = None\n'
        "results_path = None\n\n# %%\nx = 1\n\n# %%\nraise ValueError('deliberate failure')\n"
    )
    with pytest.raises(NotebookError, match=r"99_broken.*ValueError: deliberate failure"):
        run_notebook(src, scale="ci", out_dir=tmp_path / "out")


def test_notebook_runs_leave_the_checkout_unchanged():
    """Runs after the notebook runs above (file order): nothing tracked or untracked changed
    in the checkout (ignored folders aside); data, build output and figures went under the
    suite's temporary TRUSSDESIGN_ROOT."""
    if STATUS_BEFORE is None:
        pytest.skip("not a git checkout")
    assert _git_status() == STATUS_BEFORE


def test_running_stage_reads_where_a_papermill_run_stands(tmp_path):
    from trussdesign.notebooks import running_stage

    def cell(kind, source, status):
        return {"cell_type": kind, "source": source, "metadata": {"papermill": {"status": status}}}

    nb = {"cells": [cell("markdown", "# 03 · title", "completed"),
                    cell("code", "x = 1", "completed"),
                    cell("markdown", "## Latent splits\ntext", "completed"),
                    cell("code", "train()", "running"),
                    cell("markdown", "## Later", "pending"),
                    cell("code", "plot()", "pending")]}  # fmt: skip
    path = tmp_path / "nb.ipynb"
    assert running_stage(path) is None  # not written yet
    path.write_text(json.dumps(nb))
    assert running_stage(path) == (1, 3, "Latent splits")
