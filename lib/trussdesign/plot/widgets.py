"""Controls for a person in JupyterLab: a few sliders over what a notebook computes.

:func:`controls` puts ipywidgets (the ``jupyter`` extra, ``make lab``) in front of a function:
a slider per number, a dropdown per list of choices, and a button, since the computations
behind them (an inverse design, a decoded path, a CVAE request) take seconds, so nothing runs
while a slider moves. The function prints and draws as a notebook cell would; its output
appears under the form. In batch runs (the notebook runner, papermill, the tests:
:func:`~trussdesign.plot.figures.is_batch`) a form would wait for a click that never comes, so
:func:`controls` returns None and shows nothing, and a notebook runs the same everywhere; a
person without ipywidgets is told how to get it. With ``TRUSSDESIGN_CHECK_CONTROLS=1`` (the test
suite sets it) a batch run calls the function once with the form's initial values, so every
notebook's controls are exercised at ``scale="ci"``.
"""

from __future__ import annotations

import os
import warnings

from .figures import is_batch

__all__ = ["controls", "show"]


def _kind(name: str, spec) -> str:
    """``"widget"`` (anything with a value), ``"dropdown"`` (a list or tuple of strings),
    ``"slider"`` (``(min, max, step)``); anything else is an error naming the control."""
    if hasattr(spec, "value"):
        return "widget"
    if isinstance(spec, (list, tuple)) and spec and all(isinstance(v, str) for v in spec):
        return "dropdown"
    if isinstance(spec, tuple) and len(spec) == 3:
        return "slider"
    raise ValueError(f"control {name!r}: need a widget, (min, max, step) or a list of "
                     f"strings, got {spec!r}")  # fmt: skip


def _widget(name: str, spec, widgets):
    """An ipywidgets control from a spec (:func:`_kind`); a slider is an integer one when
    all three of its numbers are integers."""
    kind = _kind(name, spec)
    if kind == "widget":
        return spec
    if kind == "dropdown":
        return widgets.Dropdown(options=list(spec), description=name)
    lo, hi, step = spec
    if all(isinstance(v, int) for v in spec):
        return widgets.IntSlider(min=lo, max=hi, step=step, value=lo, description=name)
    return widgets.FloatSlider(min=lo, max=hi, step=step, value=lo, description=name,
                               readout_format=".3g")  # fmt: skip


def _initial(specs: dict, values: dict) -> dict:
    """The form's initial values without ipywidgets: a widget's value, a dropdown's first
    choice, a slider's minimum, then ``values``."""
    out = {}
    for name, spec in specs.items():
        kind = _kind(name, spec)
        out[name] = spec.value if kind == "widget" else spec[0]
    for name, value in values.items():
        if name not in out:
            raise ValueError(f"initial value for {name!r}, which is not a control")
        out[name] = value
    return out


def controls(function, button: str = "run", values: dict | None = None, **specs):
    """``function(**values)`` behind a form with a ``button``.

    Parameters
    ----------
    function : callable taking the controls' names as keyword arguments
    button : the button's label
    values : initial values by name (default: each slider's minimum, a dropdown's first)
    **specs : per argument of ``function``, a widget, ``(min, max, step)`` (a slider; an
        integer slider when all three are integers) or a list of strings (a dropdown)

    Returns
    -------
    ipywidgets.interactive or None
        The form (display it, or leave it as a cell's last value); None in batch runs and
        without ipywidgets.
    """
    if is_batch():
        if os.environ.get("TRUSSDESIGN_CHECK_CONTROLS") == "1":
            function(**_initial(specs, values or {}))
        return None
    try:
        import ipywidgets as widgets
    except ImportError as err:
        warnings.warn(f"no controls: {err} (install the jupyter extra: make lab)", stacklevel=2)
        return None
    made = {name: _widget(name, spec, widgets) for name, spec in specs.items()}
    for name, value in (values or {}).items():
        if name not in made:
            raise ValueError(f"initial value for {name!r}, which is not a control")
        made[name].value = value
    return widgets.interactive(function, {"manual": True, "manual_name": button}, **made)


def show(fig) -> None:
    """Display a matplotlib figure from inside a control's function (in the form's output, or
    in the cell's output in a batch check) and close it, so it is not shown twice."""
    import matplotlib.pyplot as plt

    try:
        from IPython.display import display
    except ImportError:  # outside IPython there is nowhere to show it
        plt.close(fig)
        return
    display(fig)
    plt.close(fig)
