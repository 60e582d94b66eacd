"""Plotting: :mod:`.figures` (savefig, style), :mod:`.charts` (matplotlib), :mod:`.render`
(pyvista tubes and elastic surfaces). Plot functions take ``ax=None`` (or a plotter) and return
the figure; they never compute physics."""

from .figures import is_batch, resolve_figures_dir, savefig, use_style

__all__ = ["savefig", "resolve_figures_dir", "use_style", "is_batch"]
