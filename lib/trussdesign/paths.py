"""Where things live, resolved from the repository root (never from the working directory).

The root is found by walking up from this file to the folder holding ``pyproject.toml``
(the package is installed editable from ``lib/``). ``TRUSSDESIGN_ROOT`` overrides it, which
lets a user keep data and figures elsewhere.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["repo_root", "figures_dir", "data_dir", "build_dir", "notebooks_dir", "shared_dir"]


def repo_root() -> Path:
    """The repository root: ``$TRUSSDESIGN_ROOT`` or the first parent with ``pyproject.toml``."""
    env = os.environ.get("TRUSSDESIGN_ROOT")
    if env:
        return Path(env).resolve()
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "pyproject.toml").is_file() and (parent / "lib" / "trussdesign").is_dir():
            return parent
    raise RuntimeError(
        "cannot find the trussdesign repository root above "
        f"{here}; set TRUSSDESIGN_ROOT to the checkout"
    )


def build_dir() -> Path:
    """``build/``: executed notebooks, ci-scale figures, benchmark output (gitignored)."""
    return repo_root() / "build"


def figures_dir(scale: str = "default") -> Path:
    """Where figures of a run at ``scale`` go.

    ``default`` and ``paper`` write to ``figures/`` (tracked: the README shows them);
    ``ci`` writes to ``build/figures/ci`` so tests never touch the tracked figures.
    """
    if scale == "ci":
        return build_dir() / "figures" / "ci"
    return repo_root() / "figures"


def data_dir(scale: str = "default") -> Path:
    """The artifact cache of ``scale``: ``data/<scale>/`` (gitignored)."""
    return repo_root() / "data" / scale


def notebooks_dir() -> Path:
    return repo_root() / "notebooks"


def shared_dir() -> Path:
    """The read-only ``shared/`` folder beside the checkout (papers, reference data).

    Looked up as ``<root>/shared`` first, then ``<root>/../shared``; ``TRUSSDESIGN_SHARED``
    overrides both.
    """
    env = os.environ.get("TRUSSDESIGN_SHARED")
    if env:
        return Path(env).resolve()
    root = repo_root()
    for cand in (root / "shared", root.parent / "shared"):
        if cand.is_dir():
            return cand
    raise FileNotFoundError("no shared/ folder next to the repository; set TRUSSDESIGN_SHARED")
