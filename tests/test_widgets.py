"""The notebooks' controls: built for a person, absent in batch runs."""

import pytest

from trussdesign.plot import widgets

ipywidgets = pytest.importorskip("ipywidgets")


def test_controls_call_the_function_with_the_form_values(monkeypatch):
    monkeypatch.delenv("TRUSSDESIGN_BATCH", raising=False)
    calls = []

    def f(target, steps, radius):
        calls.append((target, steps, radius))
        return target

    form = widgets.controls(f, target=["a", "b"], steps=(10, 200, 10), radius=(0.1, 0.5, 0.05),
                            values={"steps": 50})  # fmt: skip
    assert isinstance(form, ipywidgets.interactive) and not calls  # nothing runs until clicked
    by_name = {w.description: w for w in form.children if hasattr(w, "value")}
    assert isinstance(by_name["steps"], ipywidgets.IntSlider) and by_name["steps"].value == 50
    assert isinstance(by_name["radius"], ipywidgets.FloatSlider)
    by_name["target"].value = "b"
    by_name["radius"].value = 0.3
    form.update()  # what the button does
    assert calls == [("b", 50, pytest.approx(0.3))] and form.result == "b"
    with pytest.raises(ValueError, match="not a control"):
        widgets.controls(f, values={"nope": 1}, target=["a"])
    with pytest.raises(ValueError, match="min, max, step"):
        widgets.controls(f, target=(1, 2))


def test_controls_are_absent_in_batch_runs_and_checked_once_under_the_suite(monkeypatch):
    monkeypatch.setenv("TRUSSDESIGN_BATCH", "1")
    calls = []
    monkeypatch.setenv("TRUSSDESIGN_CHECK_CONTROLS", "0")
    assert widgets.controls(lambda x, y: calls.append((x, y)), x=(0, 1, 1), y=["u", "v"]) is None
    assert calls == []
    monkeypatch.setenv("TRUSSDESIGN_CHECK_CONTROLS", "1")  # what tests/conftest.py sets
    form = widgets.controls(lambda x, y: calls.append((x, y)), x=(0, 1, 1), y=["u", "v"],
                            values={"x": 1})  # fmt: skip
    assert form is None and calls == [(1, "u")]


def test_live_views_do_not_fetch_vtk_wasm_that_is_not_installed():
    """the trame backend's server would download VTK's WebAssembly (never used by the views,
    which render on the kernel) at the first 3D view; where it is not cached, the module that
    fetches it is blocked and trame_pyvista still imports (run apart: it edits sys.modules)"""
    import subprocess
    import sys

    pytest.importorskip("trame_vtklocal")
    code = (
        "import sys\n"
        "from trussdesign.plot.render import _skip_vtk_wasm\n"
        "blocked = _skip_vtk_wasm()\n"
        "from trame_vtklocal.module import wasm_serve_path\n"
        "from trame_vtklocal.module.wasm import get_wasm_info, has_required_files\n"
        "from pathlib import Path\n"
        "v = get_wasm_info('wasm32')[0]\n"
        "cached = has_required_files(Path(wasm_serve_path) / 'wasm32' / v, v)\n"
        "try:\n"
        "    from trame.widgets import vtklocal  # noqa: F401\n"
        "    imported = True\n"
        "except ImportError:\n"
        "    imported = False\n"
        "import trame_pyvista.jupyter  # noqa: F401  (vtklocal is optional to it)\n"
        "assert blocked == (not imported), (blocked, imported)\n"
        "assert blocked or cached\n"
        "assert _skip_vtk_wasm() is False  # once decided, left alone\n"
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    assert run.returncode == 0, run.stderr
