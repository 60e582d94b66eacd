"""The one place that knows where figures go, and the house style.

Figures are named after the paper figure they reproduce, e.g.
``zheng2023_fig1d_property_cloud``; :func:`savefig` writes ``<name>.png`` (200 dpi) and
``<name>.pdf`` under the run's figures folder (see :func:`trussdesign.paths.figures_dir`).
With ``TRUSSDESIGN_FIGURE_CHECK=raise`` (the test suite) it refuses a figure with a problem
:func:`figure_problems` finds; with a file path there it appends them to that file.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import matplotlib
import numpy as np

from ..io.cache import atomic_path
from ..paths import figures_dir as _figures_dir

__all__ = [
    "savefig",
    "SavedFiles",
    "figure_problems",
    "resolve_figures_dir",
    "use_style",
    "is_batch",
]

_NAME = re.compile(r"^[a-z0-9][a-z0-9_]*$")


def is_batch() -> bool:
    """True when running under the notebook runner / tests (no interactive display)."""
    return os.environ.get("TRUSSDESIGN_BATCH") == "1"


def resolve_figures_dir(
    figures_dir: str | os.PathLike | None = None, scale: str = "default"
) -> Path:
    """``figures_dir`` if given (relative paths are taken from the repository root), else the
    scale's default."""
    from ..paths import repo_root

    if figures_dir is None:
        return _figures_dir(scale)
    p = Path(figures_dir)
    return p if p.is_absolute() else repo_root() / p


def _has_data(ax) -> bool:
    return bool(ax.lines or ax.collections or ax.images or ax.patches or ax.containers)


def _label(ax, k: int) -> str:
    return repr(ax.get_title()) if ax.get_title() else f"axes {k}"


def figure_problems(fig) -> list[str]:
    """What a referee would mark without looking: axes drawn with their frame but nothing in
    them, data axes without an x or y label (an axis label of any axes sharing that axis
    counts), and colour-mapped data (``imshow`` of a scalar field, ``scatter(c=...)``,
    ``pcolormesh``) without a colour bar of the same colour map and range. Axes switched off
    (image panels) are not checked for labels. Returns one message per problem (none: [])."""
    axes = [ax for ax in fig.axes if ax.get_visible()]
    bars = [ax._colorbar for ax in axes if getattr(ax, "_colorbar", None) is not None]
    keyed = {(cb.mappable.get_cmap().name, *cb.mappable.get_clim()) for cb in bars}
    problems = []
    for k, ax in enumerate(axes):
        if getattr(ax, "_colorbar", None) is not None:
            continue
        name = _label(ax, k)
        if ax.axison and not _has_data(ax) and not ax.texts:
            problems.append(f"{name}: blank axes")
            continue
        if ax.axison and _has_data(ax):
            for axis, get, siblings in (
                ("x", "get_xlabel", ax.get_shared_x_axes().get_siblings(ax)),
                ("y", "get_ylabel", ax.get_shared_y_axes().get_siblings(ax)),
            ):
                if not any(getattr(a, get)() for a in siblings):
                    problems.append(f"{name}: no {axis} label")
        for m in [*ax.images, *ax.collections]:
            arr = m.get_array()
            if arr is None or np.ndim(arr) > 2 or getattr(m, "colorbar", None) is not None:
                continue  # no colour data, an RGB(A) image, or it has its own colour bar
            if (m.get_cmap().name, *m.get_clim()) not in keyed:
                problems.append(f"{name}: colour-mapped data without a colour bar")
                break
    return problems


class SavedFiles(list):
    """The files :func:`savefig` wrote: a list of paths that a notebook does not echo as the
    value of a cell's last line (its figure is the cell's output)."""

    def _ipython_display_(self) -> None:
        pass


def savefig(
    fig, name: str, figures_dir=None, scale: str = "default", formats=("png", "pdf")
) -> SavedFiles:
    """Write ``fig`` (matplotlib figure) as ``<figures_dir>/<name>.{png,pdf}``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    name : str
        Lower-case paper-figure name such as ``"zheng2023_fig1d_property_cloud"``.
    figures_dir : path, optional
        Overrides the scale's folder; relative paths are resolved from the repository root.
    scale : str
        The run's scale (``ci`` figures go under ``build/``).

    Returns
    -------
    SavedFiles
        The files written (a list of Path, not echoed in a notebook).
    """
    if not _NAME.match(name):
        raise ValueError(f"figure name {name!r} must be lower-case letters, digits and '_'")
    check = os.environ.get("TRUSSDESIGN_FIGURE_CHECK")
    if check and (problems := figure_problems(fig)):
        if check == "raise":  # the test suite: a figure a referee would mark fails its notebook
            raise ValueError(f"figure {name}: " + "; ".join(problems))
        with open(check, "a") as log:  # else a file collecting them
            log.write(json.dumps({"figure": name, "problems": problems}) + "\n")
    out = resolve_figures_dir(figures_dir, scale)
    out.mkdir(parents=True, exist_ok=True)
    written = SavedFiles()
    for fmt in formats:
        target = out / f"{name}.{fmt}"
        with atomic_path(target) as tmp:
            fig.savefig(tmp, format=fmt, dpi=200, bbox_inches="tight")
        written.append(target)
    return written


def use_style() -> None:
    """A compact, print-friendly matplotlib style used by every notebook."""
    matplotlib.rcParams.update(
        {
            "figure.dpi": 100,
            "font.size": 9,
            "axes.titlesize": 9,
            "axes.labelsize": 9,
            "legend.fontsize": 8,
            "xtick.labelsize": 8,
            "ytick.labelsize": 8,
            "axes.spines.top": False,
            "axes.spines.right": False,
            "savefig.dpi": 200,
        }
    )
