"""Execute every notebook at scale="ci" and assert the key numbers it records."""

import operator

import pytest

from trussdesign.notebooks import NotebookError, list_notebooks, run_notebook

from .notebook_expectations import EXPECTATIONS

NOTEBOOKS = list_notebooks()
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


def test_failing_cell_fails_and_names_the_notebook(tmp_path):
    src = tmp_path / "99_broken.py"
    src.write_text(
        '# %% tags=["parameters"]\nscale = "ci"\nseed = 0\nfigures_dir = None\n'
        "results_path = None\n\n# %%\nx = 1\n\n# %%\nraise ValueError('deliberate failure')\n"
    )
    with pytest.raises(NotebookError, match=r"99_broken.*ValueError: deliberate failure"):
        run_notebook(src, scale="ci", out_dir=tmp_path / "out")
