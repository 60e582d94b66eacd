"""Matplotlib charts. Each takes ``ax=None`` (a new figure when None) and returns the figure."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

__all__ = ["image_grid", "loglog_scaling"]


def image_grid(images, titles=None, ncols=None, panel_size=2.2, suptitle=None):
    """Lay out RGB images (e.g. :func:`~trussdesign.plot.render.snapshot`) in a grid."""
    n = len(images)
    ncols = ncols or n
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(panel_size * ncols, panel_size * nrows),
                             squeeze=False)  # fmt: skip
    for k, ax in enumerate(axes.flat):
        ax.set_axis_off()
        if k < n:
            ax.imshow(images[k])
            if titles is not None:
                ax.set_title(titles[k])
    if suptitle:
        fig.suptitle(suptitle)
    fig.tight_layout()
    return fig


def loglog_scaling(rho, series, ax=None, title=None, ylabel="stiffness / $E_s$"):
    """Log-log plot of stiffness against relative density.

    Parameters
    ----------
    rho : (n,) array
    series : list of dict
        Each ``{"y": (n,) array, "label": str, "style": dict}`` plus optionally
        ``"reference": (n,) array`` (drawn dashed, e.g. the affine stretch limit) and
        ``"slope": float`` (added to the label).
    """
    if ax is None:
        fig, ax = plt.subplots(figsize=(3.6, 3.2))
    else:
        fig = ax.figure
    for s in series:
        label = s["label"] + (f" (slope {s['slope']:.2f})" if "slope" in s else "")
        (line,) = ax.loglog(rho, s["y"], marker="o", ms=3, label=label, **s.get("style", {}))
        if s.get("reference") is not None:
            ax.loglog(rho, s["reference"], ls="--", lw=0.8, color=line.get_color())
    ax.set_xlabel(r"relative density $\rho$")
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.legend(frameon=False, fontsize=6.5)
    return fig
