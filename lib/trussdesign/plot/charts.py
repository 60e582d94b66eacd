"""Matplotlib charts. Each takes ``ax=None`` (a new figure when None) and returns the figure."""

from __future__ import annotations

import matplotlib as mpl
import matplotlib.pyplot as plt
import numpy as np

__all__ = [
    "mse_heatmap_grid",
    "node_type_legend",
    "graph_representation",
    "learning_curve",
    "training_curves",
    "inverse_design_column",
    "image_grid",
    "loglog_scaling",
    "plot_network",
    "plot_specimen",
    "parity",
    "mse_heatmap",
    "hyperbolas",
    "strut_probability",
    "peak_stresses",
]


def _figure_axes(ax, figsize):
    """``(figure, axes)``: a new figure of ``figsize`` (inches) when ``ax`` is None."""
    if ax is None:
        return plt.subplots(figsize=figsize)
    return ax.figure, ax


def image_grid(images, titles=None, ncols=None, panel_size=2.2, suptitle=None):
    """Lay out RGB images (e.g. :func:`~trussdesign.plot.render.snapshot`) in a grid."""
    n = len(images)
    ncols = ncols or n
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(panel_size * ncols, panel_size * nrows), squeeze=False
    )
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
    fig, ax = _figure_axes(ax, (3.6, 3.2))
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


def plot_network(
    nodes,
    edges,
    ax=None,
    displacement=None,
    scale=1.0,
    values=None,
    cmap="magma",
    vmin=None,
    vmax=None,
    lw=1.5,
    color="0.2",
    undeformed=True,
    colorbar: str | None = None,
):
    """A planar strut network, optionally deformed and coloured per strut (with a colour bar
    labelled ``colorbar`` when given).

    Parameters
    ----------
    nodes : (n, 2) array (mm)
    edges : (m, 2) int array
    displacement : (n, 2 or 3) array, optional
        Nodal displacements (mm); drawn magnified by ``scale``.
    values : (m,) array, optional
        Per-strut values (e.g. von Mises stress) for the colour map.
    """
    from matplotlib.collections import LineCollection

    fig, ax = _figure_axes(ax, (3, 3))
    nodes = np.asarray(nodes, float)
    edges = np.asarray(edges, int)
    if displacement is not None and undeformed:
        ax.add_collection(LineCollection(nodes[edges], colors="0.85", linewidths=lw * 0.7))
    pos = nodes if displacement is None else nodes + scale * np.asarray(displacement)[:, :2]
    lc = LineCollection(pos[edges], linewidths=lw, capstyle="round")
    if values is not None:
        lc.set_array(np.asarray(values))
        lc.set_cmap(cmap)
        lc.set_clim(vmin, vmax)
    else:
        lc.set_color(color)
    ax.add_collection(lc)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_axis_off()
    if colorbar and values is not None:
        ax.figure.colorbar(lc, ax=ax, label=colorbar, shrink=0.7, pad=0.02)
    return fig


def plot_specimen(
    result,
    load_case: int = 0,
    ax=None,
    stress_scale: float = 1.0,
    vmin=None,
    vmax=None,
    lw: float = 1.5,
    undeformed: bool = True,
    cmap="magma",
    colorbar: bool | str = True,
):
    """A tested Deep-DRAM specimen, deformed under one load case and coloured by the von Mises
    stress of each strut, with its colour bar (``colorbar``: True for the default label, a
    label, or False when the caller draws one shared bar).

    Parameters
    ----------
    result : :class:`~trussdesign.networks.specimen.SpecimenResult`
    load_case : 0 (strain along 1) or 1 (strain along 2)
    stress_scale : the stresses (MPa) are divided by it (e.g. ``E_b * strain``)
    vmin, vmax : colour limits in the scaled stress (default: the specimen's range)
    """
    if result.displacement[load_case] is None:
        raise ValueError(f"load case {load_case + 1} of this specimen is undefined: "
                         f"{result.errors.get(load_case + 1)}")  # fmt: skip
    label = colorbar if isinstance(colorbar, str) else None
    if colorbar is True:
        label = (
            r"$\sigma_{vM}$ (MPa)" if stress_scale == 1.0 else r"$\sigma_{vM} / (E_b \varepsilon)$"
        )
    return plot_network(
        result.network.nodes,
        result.network.edges,
        ax=ax,
        displacement=result.displacement[load_case],
        values=result.von_mises[load_case] / stress_scale,
        cmap=cmap,
        vmin=vmin,
        vmax=vmax,
        lw=lw,
        undeformed=undeformed,
        colorbar=label,
    )


def node_type_legend(ax_or_fig, loc="lower center", ncol=4):
    """A legend of the four octant node types in the colours of
    :data:`~trussdesign.plot.render.NODE_TYPE_COLORS` (vertex nodes fixed, edge nodes free
    along their edge, face nodes in their face, the body node anywhere)."""
    from matplotlib.patches import Patch

    from .render import NODE_TYPE_COLORS

    what = {"vertex": "vertex (fixed)", "edge": "edge (1 free direction)",
            "face": "face (2 free directions)", "body": "body (3 free directions)"}  # fmt: skip
    handles = [Patch(color=c, label=what[k]) for k, c in NODE_TYPE_COLORS.items()]
    return ax_or_fig.legend(handles=handles, loc=loc, ncol=ncol, frameon=False, fontsize=8)


def graph_representation(truss, axes=None):
    """The VAE's view of an octant truss (Zheng et al., Fig. 1b): its 27 x 27 adjacency matrix
    (black: a strut; node-type colour bands along both edges) and its node-feature vector (the
    27 free-direction offsets, natural coordinates, coloured by node type; nodes without a
    strut have none and are zero). ``axes``: two axes, or None for a new figure."""
    from ..trusses.octant import FEATURE_INDEX, NODE_TYPE
    from .render import NODE_TYPE_COLORS

    if axes is None:
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), width_ratios=[1, 1.6])
    ax_a, ax_x = axes
    fig = ax_a.figure
    A = np.asarray(truss.adjacency, bool)
    rgb = np.where(A[..., None], 0.0, 1.0) * np.ones(3)
    band = np.array([mpl.colors.to_rgb(NODE_TYPE_COLORS[t]) for t in NODE_TYPE])
    img = np.ones((29, 29, 3))
    img[2:, 2:] = rgb
    img[0, 2:] = img[2:, 0] = band
    ax_a.imshow(img, extent=(-2.5, 26.5, 26.5, -2.5), interpolation="nearest")
    ax_a.set_xlim(-2.5, 26.5)
    ax_a.set_ylim(26.5, -2.5)
    ax_a.set_xticks(range(0, 27, 5))
    ax_a.set_yticks(range(0, 27, 5))
    ax_a.set_xlabel("node j")
    ax_a.set_ylabel("node i")
    ax_a.set_title(f"adjacency ({int(A.sum()) // 2} struts)")
    feats = np.asarray(truss.offsets)[FEATURE_INDEX[:, 0], FEATURE_INDEX[:, 1]]
    colors = [NODE_TYPE_COLORS[NODE_TYPE[k]] for k in FEATURE_INDEX[:, 0]]
    ax_x.bar(np.arange(len(feats)), feats, color=colors)
    ax_x.axhline(0, color="k", lw=0.6)
    ax_x.set_xticks(range(len(feats)))
    ax_x.set_xticklabels([f"{k}{'xyz'[c]}" for k, c in FEATURE_INDEX], rotation=90, fontsize=7)
    ax_x.set_xlabel("node and free direction")
    ax_x.set_ylabel("offset (natural coordinates)")
    ax_x.set_title("node features (27 free directions)")
    return fig


def learning_curve(x, metric, fit=None, paper=None, ax=None, label=None, xlabel="training records",
                   color="C0"):  # fmt: skip
    """A learning curve on log-log axes of the *error* ``1 - metric`` against ``x``, with its
    power-law fit (a :class:`~trussdesign.ml.scaling.PowerLaw`) extended to the paper's ``x``
    and the paper's value there as a star.

    Parameters
    ----------
    x : (K,) training-set sizes or optimizer steps
    metric : (K,) a metric that is 1 at perfection (R^2, accuracy, validity)
    fit : PowerLaw or None
    paper : ``(x, metric)`` of the paper, or None
    """
    fig, ax = _figure_axes(ax, (2.8, 2.4))
    x, err = np.asarray(x, float), 1.0 - np.asarray(metric, float)
    ax.loglog(x, np.clip(err, 1e-6, None), "o", color=color, ms=4, label="measured")
    if fit is not None:
        hi = max(x.max(), paper[0]) if paper is not None else x.max()
        xs = np.geomspace(x.min(), hi, 50)
        ax.loglog(xs, fit(xs), "-", color=color, lw=1,
                  label=f"fit $\\propto x^{{{-fit.b:.2f}}}$")  # fmt: skip
    if paper is not None:
        ax.loglog([paper[0]], [max(1.0 - paper[1], 1e-6)], "*", color="k", ms=9, label="paper")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"1 - {label}" if label else "error")
    for axis in (ax.xaxis, ax.yaxis):  # labels at 1, 2 and 5 per decade, no crowded minor ones
        axis.set_major_locator(mpl.ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(mpl.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(mpl.ticker.NullFormatter())
    ax.legend(frameon=False, fontsize=7)
    return fig


def training_curves(history, key: str = "mse", ax=None, title=None, ylabel=None,
                    legend: bool = True):  # fmt: skip
    """Training and validation curves of one loss term against the epoch, log scale.

    Parameters
    ----------
    history : list of per-epoch dicts (``metrics.jsonl`` of a training run) with ``epoch``,
        ``train_<key>`` and ``val_<key>``
    key : the term (``"mse"`` for the regression models, ``"kl"``, ``"recon_a"``, ... for a VAE)

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _figure_axes(ax, (3.8, 2.8))
    epochs = [h["epoch"] for h in history]
    ax.plot(epochs, [h[f"train_{key}"] for h in history], label="training")
    ax.plot(epochs, [h[f"val_{key}"] for h in history], label="validation")
    ax.set_yscale("log")
    ax.set_xlabel("epoch")
    if ylabel:
        ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(frameon=False)
    return fig


def inverse_design_column(axes, data: dict, label: str, x_label: str, bound=None,
                          bound_label: str | None = None):  # fmt: skip
    """Two panels of one inverse-design target (Fig. 4a-c): the property along the path that
    ends best, predictor (line) and FE (dots), the best point on any path (diamond), the
    FE-guided refinement (star, right of the paths) and the training extreme (dashed); below,
    that path in a property plane over the reference cloud, with the two optima.

    Parameters
    ----------
    axes : two matplotlib axes (top, bottom)
    data : the arrays of :meth:`trussdesign.vae.inverse.InverseDesign.figure_data`
    label, x_label : the property's and the plane's x property's labels
    bound : a horizontal bound drawn on both panels (e.g. the Voigt bound of E22), optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    top, bottom = axes
    steps = data["steps"]
    top.plot(steps, data["predicted"], label="predictor")
    top.plot(steps, data["fe"], "o", ms=3, label="FE")
    if data["fe_best_path"] is not None:  # the best point lies on another path: its FE too
        top.plot(steps, data["fe_best_path"], "o", ms=2, c="C1", alpha=0.5,
                 label="FE, path of the best point")  # fmt: skip
    top.plot(data["best_step"], data["best"], "D", ms=6, c="C1", mec="k", label="best on any path")
    # the refinement is not a gradient step: drawn to the right of the paths
    x_ref = steps[-1] * 1.12 + 1
    top.axvline(steps[-1] * 1.06 + 0.5, c="0.6", lw=0.6, ls=":")
    if data["refined"] is not None:
        top.plot(x_ref, data["refined"], "*", ms=12, c="C3", label="FE-guided refinement")
    ticks = np.linspace(0, steps[-1], 5)
    top.set_xticks([*ticks, x_ref], [*(f"{t:.0f}" for t in ticks), "refined"])
    if data["extreme"] is not None:
        top.axhline(data["extreme"], ls="--", c="k", lw=0.8, label="training extreme")
    if bound is not None:
        top.axhline(bound, ls="-.", c="0.4", lw=0.8, label=bound_label)
    top.set_xlabel("iteration")
    top.set_ylabel(label)
    top.legend(frameon=False, fontsize=7)
    bottom.scatter(*data["cloud"], s=1, c="0.85", rasterized=True)
    bottom.plot(*data["path"], "o-", ms=3)
    for (x, y), mk, c in zip(data["optima"], ("D", "*"), ("C1", "C3"), strict=False):
        bottom.plot(x, y, mk, ms=10, c=c, mec="k" if mk == "D" else None)
    if bound is not None:
        bottom.axhline(bound, ls="-.", c="0.4", lw=0.8)
    bottom.set_xlabel(x_label)
    bottom.set_ylabel(label)
    return top.figure


def parity(y, yhat, ax=None, label=None, r2=None, s=2, color="C0"):
    """Predicted-versus-true scatter with the identity line and R^2 in the title."""
    fig, ax = _figure_axes(ax, (2.6, 2.6))
    y, yhat = np.asarray(y), np.asarray(yhat)
    ax.scatter(y, yhat, s=s, color=color, alpha=0.5, rasterized=True)
    lo, hi = float(min(y.min(), yhat.min())), float(max(y.max(), yhat.max()))
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
    title = label or ""
    if r2 is not None:
        title += f"  $R^2$={r2:.3f}"
    ax.set_title(title)
    ax.set_xlabel("true")
    ax.set_ylabel("predicted")
    return fig


def hyperbolas(product, ax=None, color="0.3", lw=0.8, label=True):
    """The two hyperbolas ``nu12 nu21 = product[1]`` (first and third quadrants) and
    ``nu12 nu21 = product[0]`` (second and fourth) over the axes' current limits: the bounds
    of Fig. 3b's (nu12, nu21) cloud through its extreme products
    (:func:`~trussdesign.networks.envelope.quadrant_shape`'s ``product``). Returns the figure."""
    fig, ax = _figure_axes(ax, (3.0, 3.0))
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    for c in product:
        if c == 0:
            continue
        first = True
        for side in (1, -1):  # the branch at positive, then negative nu12
            a, b = (max(x0, 0.0), x1) if side > 0 else (max(-x1, 0.0), -x0)  # |nu12| there
            if b <= 0:
                continue
            x = side * np.geomspace(max(a, 1e-3 * b), b, 200)
            y = c / x
            keep = (y >= y0) & (y <= y1)
            name = rf"$\nu_{{12}}\nu_{{21}}$ = {c:.2g}" if label and first else None
            ax.plot(x[keep], y[keep], ls="--", color=color, lw=lw, label=name)
            first = False
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    return fig


def mse_heatmap(nu, mse, ax=None, threshold=0.1, title=None, colorbar=False):
    """Deep-DRAM MSE heat map over the (nu12, nu21) target grid (Fig. 5b); grey where the MSE
    exceeds ``threshold`` or no design exists.

    Parameters
    ----------
    nu : (K,) array, grid values (both axes)
    mse : (K, K) array, ``mse[i, j]`` for ``nu12 = nu[i]``, ``nu21 = nu[j]``
    """
    import matplotlib as mpl

    fig, ax = _figure_axes(ax, (2.6, 2.4))
    nu = np.asarray(nu, float)
    data = np.ma.masked_where(~(np.asarray(mse) <= threshold), mse)
    cmap = mpl.colormaps["viridis"].copy()
    cmap.set_bad("0.75")
    h = (nu[1] - nu[0]) / 2 if len(nu) > 1 else 0.5
    im = ax.imshow(
        data.T,
        origin="lower",
        extent=(nu[0] - h, nu[-1] + h, nu[0] - h, nu[-1] + h),
        cmap=cmap,
        vmin=0,
        vmax=threshold,
        interpolation="nearest",
    )
    ax.set_xlabel(r"$\nu_{12}$")
    ax.set_ylabel(r"$\nu_{21}$")
    if title:
        ax.set_title(title)
    if colorbar:
        fig.colorbar(im, ax=ax, label="MSE", shrink=0.8)
    return fig


def mse_heatmap_grid(nu, model: dict, fe: dict, sizes: dict, threshold=0.1):
    """Fig. 5b with its FE check: for each size group (``"square"``, ``"slender"``), a row of
    the model's MSE heat maps (:func:`mse_heatmap`) over a row of the same targets' best
    designs by FE, one column per size, one colour bar.

    Parameters
    ----------
    nu : (K,) grid values of both Poisson's ratios
    model, fe : group -> list of (K * K,) MSE arrays (raw units; inf: no design), one per size
    sizes : group -> list of (D1, D2), the column titles
    """
    import matplotlib.pyplot as plt

    K = len(nu)
    groups = list(model)
    ncol = max(len(sizes[g]) for g in groups)
    fig, axes = plt.subplots(2 * len(groups), ncol, figsize=(1.45 * ncol + 1.3,
                             1.45 * 2 * len(groups) + 0.5), squeeze=False, sharex=True,
                             sharey=True, layout="constrained")  # fmt: skip
    for gi, g in enumerate(groups):
        for ri, (label, maps) in enumerate((("model", model[g]), ("FE", fe[g]))):
            row = 2 * gi + ri
            for col in range(ncol):
                ax = axes[row, col]
                if col >= len(maps):
                    ax.set_axis_off()
                    continue
                D1, D2 = sizes[g][col]
                mse_heatmap(nu, np.asarray(maps[col]).reshape(K, K), ax=ax,
                            threshold=threshold)  # fmt: skip
                ax.set_title(f"{D1} x {D2}" if ri == 0 else "", fontsize=8)
                ax.set_xlabel(r"$\nu_{12}$" if row == 2 * len(groups) - 1 else "")
                ax.set_ylabel(f"{label}\n" + r"$\nu_{21}$" if col == 0 else "", fontsize=8)
                ax.tick_params(labelsize=7)
    fig.colorbar(axes[0, 0].images[0], ax=axes, label=f"best MSE (grey: > {threshold:g})",
                 shrink=0.6)  # fmt: skip
    return fig


def strut_probability(nodes, edges, probability, ax=None, cmap="Reds", lw=3.0, title=None,
                      colorbar: bool = True):  # fmt: skip
    """Candidate struts of a unit cell drawn with colour and width by their probability of
    occurrence (Fig. 7 probability maps), with a colour bar unless ``colorbar=False``."""
    from matplotlib.collections import LineCollection

    fig, ax = _figure_axes(ax, (2.4, 2.4))
    nodes = np.asarray(nodes, float)
    p = np.asarray(probability, float)
    order = np.argsort(p)  # likely struts on top
    lc = LineCollection(
        nodes[np.asarray(edges)[order]], linewidths=0.4 + lw * p[order], capstyle="round"
    )
    lc.set_array(p[order])
    lc.set_cmap(cmap)
    lc.set_clim(0, 1)
    ax.add_collection(lc)
    ax.scatter(nodes[:, 0], nodes[:, 1], s=4, c="k", zorder=3)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=8)
    if colorbar:
        fig.colorbar(lc, ax=ax, label="probability", shrink=0.7, pad=0.02)
    return fig


def peak_stresses(peaks, mse, pair=None, ax=None, title=None, vmax=0.1, colorbar=True):
    """Fig. 6b: each design's peak von Mises stresses under strain along 1 and along 2,
    coloured by its MSE to the request, with the two designs of ``pair`` (low, high) marked
    "1" and "2".

    Parameters
    ----------
    peaks : (n, 2) peak stresses, normalized (here by :math:`E_b \\varepsilon`)
    mse : (n,) the designs' MSE (colour scale 0 .. ``vmax``)
    """
    fig, ax = _figure_axes(ax, (3.4, 3.0))
    peaks = np.asarray(peaks, float)
    sc = ax.scatter(peaks[:, 0], peaks[:, 1], c=mse, s=8, cmap="viridis", vmin=0, vmax=vmax)
    for k, lab in zip(pair or (), ("1", "2"), strict=False):
        ax.annotate(lab, peaks[k], fontsize=9, color="C3", weight="bold")
    ax.set_xlabel(r"peak $\sigma_{vM} / (E_b \varepsilon)$, strain along 1")
    ax.set_ylabel(r"peak $\sigma_{vM} / (E_b \varepsilon)$, strain along 2")
    if title:
        ax.set_title(title, fontsize=8)
    if colorbar:
        fig.colorbar(sc, ax=ax, label="MSE (model)", shrink=0.8)
    return fig
