"""The one place that knows where figures go, and the house style.

Figures are named after the paper figure they reproduce, e.g.
``zheng2023_fig1d_property_cloud``; :func:`savefig` writes ``<name>.png`` (200 dpi) and
``<name>.pdf`` under the run's figures folder (see :func:`trussdesign.paths.figures_dir`).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import matplotlib

from ..io.cache import atomic_path
from ..paths import figures_dir as _figures_dir

__all__ = ["savefig", "resolve_figures_dir", "use_style", "is_batch"]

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


def savefig(
    fig, name: str, figures_dir=None, scale: str = "default", formats=("png", "pdf")
) -> list[Path]:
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
    list of Path
        The files written.
    """
    if not _NAME.match(name):
        raise ValueError(f"figure name {name!r} must be lower-case letters, digits and '_'")
    out = resolve_figures_dir(figures_dir, scale)
    out.mkdir(parents=True, exist_ok=True)
    written = []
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
