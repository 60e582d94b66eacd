"""Where things live, resolved from the repository root (never from the working directory).

Two roots: :func:`source_root`, the checkout (found by walking up from this file to the folder
holding ``pyproject.toml``; the package is installed editable from ``lib/``), which holds the
notebooks, the README and the tracked ``figures/``; and :func:`repo_root`, where runs write
(``data/``, ``build/``, ``figures/``): the checkout, or ``$TRUSSDESIGN_ROOT``, which lets a
user keep data and figures elsewhere and the test suite run against a temporary folder.

Figures of ``default`` and ``paper`` runs go to ``figures/`` only when asked to: under the
notebook runner (``make figures``, ``python -m trussdesign.notebooks run``) or with
``TRUSSDESIGN_PUBLISH_FIGURES=1``; an interactive session writes them to
``build/figures/<scale>/`` and leaves the tracked figures alone. The same runs publish their
recorded numbers to ``results/<scale>/`` (:func:`results_dir`).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = [
    "source_root",
    "repo_root",
    "figures_dir",
    "results_dir",
    "data_dir",
    "build_dir",
    "notebooks_dir",
    "shared_dir",
]


def repo_root() -> Path:
    """Where runs write: ``$TRUSSDESIGN_ROOT``, else the checkout (:func:`source_root`)."""
    env = os.environ.get("TRUSSDESIGN_ROOT")
    if env:
        return Path(env).resolve()
    return source_root()


def source_root() -> Path:
    """The checkout: the first parent of this file with ``pyproject.toml`` and
    ``lib/trussdesign`` (notebooks, README, tracked figures)."""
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


def figures_dir(scale: str = "default", publish: bool | None = None) -> Path:
    """Where figures of a run at ``scale`` go.

    ``ci`` writes to ``build/figures/ci`` so tests never touch the tracked figures;
    ``default`` and ``paper`` write to ``figures/`` (tracked: the README shows them) when
    ``publish`` (default: under the notebook runner, ``TRUSSDESIGN_BATCH=1``, or with
    ``TRUSSDESIGN_PUBLISH_FIGURES=1``), else to ``build/figures/<scale>``.
    """
    if scale == "ci":
        return build_dir() / "figures" / "ci"
    if publish is None:
        publish = "1" in (os.environ.get("TRUSSDESIGN_BATCH"),
                          os.environ.get("TRUSSDESIGN_PUBLISH_FIGURES"))  # fmt: skip
    return repo_root() / "figures" if publish else build_dir() / "figures" / scale


def results_dir(scale: str = "default") -> Path:
    """``results/<scale>/``: the recorded numbers (``NN_topic.json``) of the latest published
    run at ``scale``, tracked beside ``figures/`` (the README's results tables are generated
    from ``results/default``; :mod:`trussdesign.report`). Written by the notebook runner when
    it publishes figures."""
    return repo_root() / "results" / scale


def data_dir(scale: str = "default") -> Path:
    """The artifact cache of ``scale``: ``data/<scale>/`` (gitignored)."""
    return repo_root() / "data" / scale


def notebooks_dir() -> Path:
    return source_root() / "notebooks"


def shared_dir() -> Path:
    """The read-only ``shared/`` folder beside the checkout (papers, reference data).

    Looked up as ``<root>/shared`` first, then ``<root>/../shared``; ``TRUSSDESIGN_SHARED``
    overrides both.
    """
    env = os.environ.get("TRUSSDESIGN_SHARED")
    if env:
        return Path(env).resolve()
    root = source_root()
    for cand in (root / "shared", root.parent / "shared"):
        if cand.is_dir():
            return cand
    raise FileNotFoundError("no shared/ folder next to the repository; set TRUSSDESIGN_SHARED")
