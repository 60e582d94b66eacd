"""Execute every notebook at scale="ci" and assert the key numbers it records."""

import io
import json
import operator
import shutil
import subprocess

import pytest

from trussdesign import ledger
from trussdesign.notebooks import (
    NotebookError,
    _run_parallel,
    critical_paths,
    list_notebooks,
    run_notebook,
)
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


def _toy(folder, name, body):
    src = folder / f"{name}.py"
    src.write_text('# %% tags=["parameters"]\nscale = "ci"\nseed = 0\nfigures_dir = None\n'
                   "results_path = None\n\n# %%\nimport os, pathlib, time\n"
                   "from trussdesign.notebooks import Recorder\nrec = Recorder(results_path)\n"
                   'rec["omp"] = os.environ.get("OMP_NUM_THREADS")\n' + body + "\n")  # fmt: skip
    return src


def test_critical_paths_put_the_longest_chain_first():
    needs = {"b": ("a",), "c": ("b",), "d": ("a",)}
    cp = critical_paths(["a", "b", "c", "d", "e"], {"a": 1, "b": 10, "c": 5, "d": 2}, needs)
    assert cp == {"a": 16, "b": 15, "c": 5, "d": 2, "e": 1}  # e: unknown time counts 1


def test_notebooks_run_two_at_a_time_after_what_they_need(tmp_path):
    """``run --jobs 2``: each notebook in its own one-thread process, one that needs another
    only after it finished; a failure is named, and what needs the failed one never starts."""
    marker = tmp_path / "a-done"
    a = _toy(tmp_path, "90_a", f"time.sleep(2)\npathlib.Path({str(marker)!r}).write_text('x')")
    b = _toy(tmp_path, "91_b", f"assert pathlib.Path({str(marker)!r}).is_file(), 'ran before a'")
    c = _toy(tmp_path, "92_c", "x = 1")
    runs, out = [], io.StringIO()
    _run_parallel([a, b, c], "ci", None, out, 60.0, 2, False, runs, {"91_b": ("90_a",)})
    rec = {r.name: r.results for r in runs}
    assert set(rec) == {"90_a", "91_b", "92_c"}
    assert all(r["omp"] == "1" and r["_run"]["jobs"] == 2 and r["_run"]["threads"] == "1"
               for r in rec.values())  # fmt: skip
    assert rec["91_b"]["_run"]["started"] >= rec["90_a"]["_run"]["finished"] - 0.2
    assert rec["92_c"]["_run"]["started"] < rec["90_a"]["_run"]["finished"]  # beside a
    bad = _toy(tmp_path, "93_bad", "raise ValueError('deliberate failure')")
    after = _toy(tmp_path, "94_after", "x = 2")
    with pytest.raises(NotebookError, match="93_bad failed"):
        _run_parallel([bad, after], "ci", None, out, 60.0, 2, False, [], {"94_after": ("93_bad",)})
    assert "93_bad FAILED" in out.getvalue() and "94_after" not in out.getvalue()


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


def _paper_number_forms(value) -> set[str]:
    """How a paper's result value is typed in prose: 0.068, -1.897, 82.3% (integers, such as
    sizes and counts, are settings rather than results and are not collected)."""
    forms = set()
    for x in value if isinstance(value, tuple) else (value,):
        x = float(x)
        if x.is_integer():
            continue
        forms |= {f"{x:g}", f"{x:.3f}".rstrip("0")}
        if 0 < abs(x) < 1:
            forms.add(f"{100 * x:g}%")
    return {f for f in forms if len(f.strip("-0.%")) >= 2}  # not 0.3 or 0.5 alone


def test_notebooks_type_no_paper_result_in_their_markdown():
    """The papers' results reach a notebook only through the ledger (its comparison table),
    never typed in its markdown, where they would drift from the ledger."""
    import re

    import jupytext

    from trussdesign.report import STATUS

    keys = {c.paper for c in STATUS} | {k for k in ledger.PAPER if ".table" in k}
    forms = {}
    for k in keys:
        for f in _paper_number_forms(ledger.paper(k).value):
            forms.setdefault(f, k)
    assert {"0.068", "-1.897", "82.3%", "0.999"} <= set(forms)  # the check is not vacuous
    typed = []
    for path in list_notebooks():
        for cell in jupytext.read(path).cells:
            if cell.cell_type != "markdown":
                continue
            for tok in re.findall(r"(?<![\w.])-?\d[\d,]*(?:\.\d+)?%?", cell.source):
                if tok in forms:
                    typed.append(f"{path.stem}: {tok} ({forms[tok]})")
    assert not typed, typed


def test_every_notebook_ends_with_its_comparison_table():
    import jupytext

    for path in list_notebooks():
        last = jupytext.read(path).cells[-1]
        assert last.cell_type == "code" and f'comparison_table("{path.stem}"' in last.source, (
            f"{path.stem}: the last cell shows its paper-vs-ours table"
        )


def test_an_interactive_session_chooses_its_scale_without_editing_a_notebook(monkeypatch):
    """``make lab SCALE=ci`` sets ``$TRUSSDESIGN_SCALE``: it replaces the parameters cell's
    ``"default"`` in an interactive session only; a scale given to papermill or the runner
    (batch) wins, and a wrong name is named."""
    from trussdesign.notebooks import SCALE_VARIABLE, session_scale

    monkeypatch.delenv("TRUSSDESIGN_BATCH", raising=False)
    monkeypatch.delenv(SCALE_VARIABLE, raising=False)
    assert session_scale("default") == "default"
    monkeypatch.setenv(SCALE_VARIABLE, "ci")
    assert session_scale("default") == "ci"
    assert session_scale("paper") == "paper"  # given explicitly
    monkeypatch.setenv("TRUSSDESIGN_BATCH", "1")
    assert session_scale("default") == "default"  # the runner's scale is the one it injected
    monkeypatch.delenv("TRUSSDESIGN_BATCH")
    monkeypatch.setenv(SCALE_VARIABLE, "huge")
    with pytest.raises(ValueError, match="TRUSSDESIGN_SCALE='huge' is no scale"):
        session_scale("default")
