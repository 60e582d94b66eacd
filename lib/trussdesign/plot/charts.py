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
    "training_curves_row",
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
    "paired_bars",
    "zone_histogram",
    "zone_column",
    "property_cloud",
    "extremes_growth",
    "mse_parity",
    "parity_grid",
    "neighbourhood_pca",
    "envelope_growth",
    "size_dependence",
    "blank_column",
    "generated_cells",
    "similar_designs_row",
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


def training_curves_row(panels, figsize=None, sharey: bool = False):
    """One row of :func:`training_curves` panels, the legend in the first.

    Parameters
    ----------
    panels : sequence of dicts, one per panel: ``history`` (per-epoch dicts), and optionally
        ``key`` (the loss term, default ``"mse"``), ``title`` and ``ylabel``
    figsize : (width, height) in inches; default 3.75 wide per panel, 2.8 high
    sharey : one y axis for all panels (then give ``ylabel`` on the first only)

    Returns
    -------
    matplotlib.figure.Figure
    """
    panels = list(panels)
    if not panels:
        raise ValueError("training_curves_row needs at least one panel")
    fig, axes = plt.subplots(1, len(panels), figsize=figsize or (3.75 * len(panels), 2.8),
                             sharey=sharey, squeeze=False)  # fmt: skip
    for k, (ax, p) in enumerate(zip(axes[0], panels, strict=True)):
        training_curves(p["history"], p.get("key", "mse"), ax=ax, title=p.get("title"),
                        ylabel=p.get("ylabel"), legend=k == 0)  # fmt: skip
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


def paired_bars(categories, first, second, labels=("first", "second"), ax=None, xlabel=None,
                ylabel=None, width=0.38):  # fmt: skip
    """Two bars per category side by side (e.g. a metric without and with augmentation).

    Parameters
    ----------
    categories : (K,) tick labels
    first, second : (K,) the two values per category
    labels : the two series' legend labels
    """
    fig, ax = _figure_axes(ax, (2.6, 2.4))
    if not len(categories) == len(first) == len(second):
        raise ValueError(f"need one pair per category: {len(categories)} categories, "
                         f"{len(first)} and {len(second)} values")  # fmt: skip
    pos = np.arange(len(categories))
    ax.bar(pos - width / 2, first, width, label=labels[0])
    ax.bar(pos + width / 2, second, width, label=labels[1])
    ax.set_xticks(list(pos), [str(c) for c in categories])
    if xlabel:
        ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    return fig


def zone_histogram(E_mean, ax=None, label=None, bins=20):
    """Fig. 7c: a histogram of the designs' mean modulus ``(E11 + E22) / 2`` (relative to
    :math:`E_b`) with the zone boundaries (its terciles) dashed in the bars' colour."""
    fig, ax = _figure_axes(ax, (3.6, 3.0))
    E_mean = np.asarray(E_mean, float)
    _, _, bars = ax.hist(E_mean, bins=bins, alpha=0.6, label=label)
    for edge in np.quantile(E_mean, [1 / 3, 2 / 3]):
        ax.axvline(edge, color=bars[0].get_facecolor(), lw=1.0, ls="--")
    ax.set_xlabel(r"$(E_{11} + E_{22}) / (2 E_b)$ (FE)")
    ax.set_ylabel("designs")
    ax.yaxis.get_major_locator().set_params(integer=True)
    return fig


def zone_column(entry, representative, nodes, edges, axes, title=None):
    """Fig. 7b,d-f for one zone in a column of three axes: the zone's strut probabilities,
    its representative design's tiling and its dominant structure (its tiling when it is a
    connected network, else its struts).

    Parameters
    ----------
    entry : one zone of :func:`~trussdesign.networks.features.dominant_structures`
    representative : the representative's tiled :class:`~trussdesign.networks.specimen.
        SpecimenResult` (None for an empty zone: the column stays blank)
    nodes, edges : the unit cell's node positions and candidate struts
    axes : three matplotlib axes, top to bottom
    """
    top, middle, bottom = axes
    if representative is None:
        return top.figure
    strut_probability(nodes, edges, entry["probability"], ax=top, title=title)
    plot_specimen(representative, 0, ax=middle, lw=0.8)
    e11, _, n12, n21 = entry["representative_fe"]
    middle.set_title(f"representative: nu12={n12:.2f} nu21={n21:.2f}\nE11={e11:.4f}", fontsize=7)
    if entry["valid"]:
        plot_specimen(entry["result"], 0, ax=bottom, lw=0.8)
        where = "in the window" if entry.get("in_window") else "outside the window"
        bottom.set_title(f"dominant: nu12={entry['nu12']:.2f} nu21={entry['nu21']:.2f}\n"
                         f"E11={entry['E11_rel']:.4f} ({where})", fontsize=7)  # fmt: skip
    else:
        plot_network(nodes, np.asarray(edges)[entry["dominant"].astype(bool)], ax=bottom)
        bottom.set_title("dominant: not a connected network", fontsize=7)
    return top.figure


def property_cloud(panels, colour, size, images=(), titles=(), fig=None,
                   colour_label="$K_V/E_s$"):  # fmt: skip
    """Fig. 1d: per row, a 3D scatter of three moduli and its three pairwise projections,
    coloured by ``colour`` and sized by ``size``; in each projection the largest value along
    each of the row's three axes is ringed and numbered (row by row, 1 to ``3 R``); below,
    ``images`` (the numbered structures rendered) with ``titles``.

    Parameters
    ----------
    panels : list of ``(values (m, 3), labels (3,))``, one row each (e.g. E and G)
    colour, size : (m,) marker colours and areas (points^2)
    images, titles : the rendered extremes and their titles, in the numbering's order
    fig : a figure to draw in (default: a new 15 x 10.5 inch figure)
    """
    if fig is None:
        fig = plt.figure(figsize=(15, 10.5), layout="constrained")
    rows = len(panels)
    # a narrow empty column keeps the 3D panel's z label apart from the next panel's y label
    gs = fig.add_gridspec(rows + 1, 5, height_ratios=[1] * rows + [0.75],
                          width_ratios=[1.35, 0.15, 1, 1, 1])  # fmt: skip
    for row, (vals, labels) in enumerate(panels):
        vals = np.asarray(vals, float)
        top = 1.08 * vals.max()
        ax = fig.add_subplot(gs[row, 0], projection="3d")
        sc = ax.scatter(*vals.T, s=size, c=colour, cmap="viridis", depthshade=False)
        for setter, label in zip((ax.set_xlabel, ax.set_ylabel, ax.set_zlabel), labels,
                                 strict=True):  # fmt: skip
            setter(label, labelpad=6)
        ax.locator_params(nbins=4)
        ax.set_box_aspect(None, zoom=0.8)  # keeps the z label inside its cell
        best = [int(np.argmax(vals[:, i])) for i in range(3)]
        for col, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
            ax2 = fig.add_subplot(gs[row, 2 + col])
            ax2.scatter(vals[:, i], vals[:, j], s=size, c=colour, cmap="viridis")
            for k, b in enumerate(best):
                ax2.scatter(vals[b, i], vals[b, j], s=90, facecolors="none", edgecolors="r",
                            lw=1.2)  # fmt: skip
                ax2.annotate(str(3 * row + k + 1), (vals[b, i], vals[b, j]), xytext=(4, 4),
                             textcoords="offset points", color="r", fontsize=8)  # fmt: skip
            ax2.set_xlim(0, top)
            ax2.set_ylim(0, top)
            ax2.set_xlabel(labels[i])
            ax2.set_ylabel(labels[j])
            ax2.set_aspect("equal")
    fig.colorbar(sc, ax=fig.axes, shrink=0.5, label=colour_label)
    if len(images):
        sub = gs[rows, :].subgridspec(1, len(images))
        for k, (image, title) in enumerate(zip(images, titles, strict=True)):
            ax = fig.add_subplot(sub[0, k])
            ax.imshow(image)
            ax.set_title(title, fontsize=8)
            ax.set_axis_off()
    return fig


#: labels of the :data:`~trussdesign.trusses.population.EXTREMES` on a chart's axes
EXTREME_LABELS = {"max_E22": "max $E_{22}/E_s$", "min_nu21": r"min $\nu_{21}$",
                  "max_KV_over_GV": "max $K_V/G_V$"}  # fmt: skip


def extremes_growth(growth, stated, full=None, axes=None, labels=None):
    """Supplementary Note 1: how each dataset extreme grows with the number of trusses N,
    per generator (median of random subsets and its 10-90% band; a square at the whole
    set of ``full``), with the paper's stated extreme at its N (star).

    Parameters
    ----------
    growth : generator -> :func:`~trussdesign.trusses.population.extremes_growth` result
    stated : the paper's values: ``size`` and each extreme by name
    full : generator -> summary of a paper-size set (``n`` and each extreme), optional
    axes : one axis per extreme (default: a new 1 x 3 figure)
    labels : generator -> legend name (default: the generator's name)
    """
    names = list(EXTREME_LABELS)
    if axes is None:
        _, axes = plt.subplots(1, len(names), figsize=(13, 3.4), layout="constrained")
    full, labels = full or {}, labels or {}
    for ax, name in zip(axes, names, strict=True):
        for c, (g, gr) in enumerate(growth.items()):
            q = gr[name]
            ax.fill_between(gr["sizes"], q["p10"], q["p90"], color=f"C{c}", alpha=0.25, lw=0)
            label = labels.get(g, g)
            ax.plot(gr["sizes"], q["median"], "o-", color=f"C{c}", ms=3,
                    label=f"{label} generator: subsets")  # fmt: skip
            if g in full:
                ax.plot(full[g]["n"], full[g][name], "s", color=f"C{c}", ms=7,
                        label=f"{label} generator: all {full[g]['n']:,}")  # fmt: skip
        ax.plot(stated["size"], stated[name], "*", color="k", ms=12, label="the paper's dataset")
        ax.set_xscale("log")
        ax.set_xlabel("trusses N")
        ax.set_ylabel(EXTREME_LABELS[name])
    axes[0].legend(fontsize=7)
    return axes[0].figure


def mse_parity(model_mse, fe_mse, colour, threshold, ax=None, colour_label=r"$D_1 D_2$"):
    """Fig. 5b's FE check: each checked design's FE MSE against the model's, on log axes
    (the MSEs span decades), coloured by ``colour`` (log scale), with the parity line and the
    acceptance threshold."""
    from matplotlib.colors import LogNorm

    fig, ax = _figure_axes(ax, (3.4, 3.2))
    pairs = np.column_stack([np.asarray(model_mse, float), np.asarray(fe_mse, float)])
    sc = ax.scatter(pairs[:, 0], pairs[:, 1], c=colour, s=12, cmap="plasma", norm=LogNorm())
    pos = pairs[(pairs > 0).all(1)]
    lo = float(pos.min()) / 2 if len(pos) else 1e-4
    hi = max(threshold, float(pos.max()) * 2 if len(pos) else threshold)
    ax.plot([lo, hi], [lo, hi], "k--", lw=0.8, label="model = FE")
    ax.axhline(threshold, color="0.6", lw=0.8, label=f"acceptance, MSE {threshold:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.legend(frameon=False, fontsize=7, loc="upper left")
    ax.set_xlabel("MSE (size-agnostic model)")
    ax.set_ylabel("MSE (FE)")
    fig.colorbar(sc, ax=ax, label=colour_label)
    return fig


def parity_grid(true, pred, labels, r2=None, shape=None, figsize=None, s=2, title=None,
                title_size=None):  # fmt: skip
    """One :func:`parity` panel per column of ``true`` / ``pred`` in a new figure (spare
    panels of the grid switched off), laid out tight.

    Parameters
    ----------
    true, pred : (m, K) true and predicted values
    labels : K panel labels (any iterable: a string of letters, a dict's keys)
    r2 : K R^2 values for the titles, optional
    shape : (rows, columns) of the grid, default ``(1, K)``
    figsize : inches, default ``(2.75 K, 2.8)`` for a row
    s : marker area
    title, title_size : the figure's title and its font size
    """
    true, pred, labels = np.asarray(true), np.asarray(pred), list(labels)
    K = true.shape[1]
    rows, cols = shape or (1, K)
    fig, axes = plt.subplots(rows, cols, figsize=figsize or (2.75 * K, 2.8), squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= K:
            ax.set_axis_off()
            continue
        parity(true[:, k], pred[:, k], ax=ax, label=labels[k],
               r2=None if r2 is None else r2[k], s=s)  # fmt: skip
    if title:
        fig.suptitle(title, **({} if title_size is None else {"fontsize": title_size}))
    fig.tight_layout()
    return fig


def neighbourhood_pca(background, centre, samples, explained, ax=None, title=None):
    """Supp. Fig. 9b: latent samples around a point on the first two principal components,
    over the test set (grey), with a zoomed inset around the point.

    Parameters
    ----------
    background : (n, 2) the test set's PCA coordinates
    centre : (2,) the point's; samples : (m, 2) the samples'
    explained : the explained-variance ratios of the components (axis labels)
    """
    fig, ax = _figure_axes(ax, (4.6, 3.8))
    background, samples = np.asarray(background), np.asarray(samples)
    axins = ax.inset_axes([0.58, 0.58, 0.4, 0.4])
    for a in (ax, axins):
        a.scatter(background[:, 0], background[:, 1], s=2, c="0.8", label="test set",
                  rasterized=True)  # fmt: skip
        a.scatter(*centre, s=70, facecolors="none", edgecolors="C3", lw=1.5, zorder=3,
                  label="$z_0$")  # fmt: skip
        a.scatter(samples[:, 0], samples[:, 1], s=12, c="C0", zorder=4,
                  label=r"$z_0 + 0.05\,\varepsilon$")  # fmt: skip
    half = 1.5 * max(float(np.abs(samples - centre).max()), 1e-6)
    axins.set_xlim(centre[0] - half, centre[0] + half)
    axins.set_ylim(centre[1] - half, centre[1] + half)
    axins.set_xticks([])
    axins.set_yticks([])
    ax.indicate_inset_zoom(axins, edgecolor="0.3")
    ax.set_xlabel(f"PC 1 ({100 * explained[0]:.0f}% of variance)")
    ax.set_ylabel(f"PC 2 ({100 * explained[1]:.0f}%)")
    ax.legend(frameon=False, fontsize=7, loc="lower left", markerscale=1.5)
    if title:
        ax.set_title(title)
    return fig


def envelope_growth(growth, paper_n, paper_nu, ax=None, colors=("C0", "C2", "C3", "C4")):
    """Fig. 1b's envelope against the number of cells: per read-out, the 10-90% band and the
    median of the smallest and the largest Poisson's ratio over random subsets, with the
    paper's range (dashed) and the paper's count (stars).

    Parameters
    ----------
    growth : read-out -> :func:`~trussdesign.networks.envelope.envelope_growth` result
        (``sizes`` and ``nu_min`` / ``nu_max`` as (K, 3) 10% / median / 90%)
    paper_n : the paper's number of cells; paper_nu : its (min, max) range
    """
    fig, ax = _figure_axes(ax, (4.6, 3.4))
    for (ro, g), c in zip(growth.items(), colors, strict=False):
        for key in ("nu_min", "nu_max"):
            ax.fill_between(g["sizes"], g[key][:, 0], g[key][:, 2], color=c, alpha=0.25, lw=0)
            ax.plot(g["sizes"], g[key][:, 1], "-", c=c,
                    label=f"{ro} read-out" if key == "nu_min" else None)  # fmt: skip
    for v in paper_nu:
        ax.axhline(v, ls="--", c="k", lw=0.8)
    ax.plot([paper_n] * 2, paper_nu, "k*", ms=8, label=f"paper ({paper_n:.0e} cells)"
            .replace("e+0", "e"))  # fmt: skip
    ax.set_xscale("log")
    ax.set_xlabel("cells in the subset")
    ax.set_ylabel(r"range of $\nu_{12}, \nu_{21}$ (10-90% band)")
    ax.legend(frameon=False, fontsize=7)
    return fig


def size_dependence(sizes, grids, limits, labels, fig=None):
    """Fig. 4a: per property, one cell's value over its tiling sizes (top: a ``D2`` x ``D1``
    map) and along the diagonal ``D1 = D2`` and the row ``D2 = 2`` with the fitted large-size
    limit (bottom).

    Parameters
    ----------
    sizes : (K,) the sizes; grids : property -> (K, K) map (row ``D2``, column ``D1``)
    limits : property -> the large-size limit; labels : property -> axis label
    """
    if fig is None:
        fig = plt.figure(figsize=(3 * len(grids), 5.4))
    axes = fig.subplots(2, len(grids), squeeze=False)
    extent = [sizes[0] - 1, sizes[-1] + 1, sizes[0] - 1, sizes[-1] + 1]
    for col, (k, grid) in enumerate(grids.items()):
        top, bottom = axes[0, col], axes[1, col]
        im = top.imshow(grid, origin="lower", cmap="viridis", extent=extent)
        top.set_xlabel("$D_1$")
        top.set_ylabel("$D_2$")
        top.set_title(labels[k])
        fig.colorbar(im, ax=top, shrink=0.8)
        bottom.plot(sizes, np.diag(grid), "o-", ms=3, label="$D_1 = D_2 = D$")
        bottom.plot(sizes, grid[0, :], "s-", ms=3, label="$D_2 = 2$")
        bottom.axhline(limits[k], ls="--", c="k", lw=0.8, label=r"fit $p_\infty$")
        bottom.set_xlabel("D")
        bottom.set_ylabel(f"{labels[k]} of the tiling")
        bottom.legend(frameon=False, fontsize=6)
    fig.tight_layout()
    return fig


def blank_column(axes, message):
    """A column of panels with nothing to show: every axis off, ``message`` in the middle
    one (e.g. an inverse design that found no valid truss)."""
    axes = list(axes)
    for ax in axes:
        ax.set_axis_off()
    mid = axes[len(axes) // 2]
    mid.text(0.5, 0.5, message, ha="center", transform=mid.transAxes)
    return mid.figure


def generated_cells(results, rows, numerals=("I", "II", "III", "IV", "V", "VI"), fig=None):
    """Fig. 2c: generated cells under 5% strain along 1 (top) and along 2 (bottom), von Mises
    stress on one colour scale, each titled with its request, its FE properties and its error
    (``rows``: :func:`~trussdesign.deepdram.analysis.request_errors`)."""
    n = max(1, len(results))
    if fig is None:
        fig = plt.figure(figsize=(2.1 * n, 4.8), layout="constrained")
    axes = fig.subplots(2, n, squeeze=False)
    vmax = max([float(np.max(v)) for r in results for v in r.von_mises if v is not None]
               + [1e-12])  # fmt: skip
    for col, (r, row) in enumerate(zip(results, rows, strict=True)):
        want = row["requested"]
        for load in range(2):
            plot_specimen(r, load, ax=axes[load, col], lw=2, vmin=0, vmax=vmax, colorbar=False)
        axes[0, col].set_title(
            f"{numerals[col]}: asked nu = ({want[2]:.2f}, {want[3]:.2f})\n"
            f"FE: ({r.nu12:.2f}, {r.nu21:.2f}), E11 {r.E11_rel:.3f}\n"
            f"error {row['error_percent']:.0f}%",
            fontsize=7,
        )
    for load, text in enumerate(("5% along 1", "5% along 2")):
        axes[load, 0].text(-0.12, 0.5, text, rotation=90, va="center", ha="right", fontsize=7,
                           transform=axes[load, 0].transAxes)  # fmt: skip
    bar = plt.cm.ScalarMappable(plt.Normalize(0, vmax), "magma")
    fig.colorbar(bar, ax=axes, shrink=0.6, label=r"$\sigma_{vM}$ (MPa)")
    return fig


def similar_designs_row(picks, fig=None, lw: float = 0.8):
    """Fig. 4b: one panel per size, the design found there under strain along 1, titled with
    its size and FE properties, or a note of the FE checks that found none (``picks``:
    :func:`~trussdesign.deepdram.analysis.similar_designs`)."""
    n = max(1, len(picks))
    if fig is None:
        fig = plt.figure(figsize=(3 * n, 3.8), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, p in zip(axes, picks, strict=False):
        D1, D2 = p.size
        r = p.result
        if r is None:
            ax.set_axis_off()
            title = f"{D1} x {D2}: no new design in the window\nin {p.checked} FE checks"
        else:
            plot_specimen(r, 0, ax=ax, lw=lw)
            title = (f"{D1} x {D2}\n"
                     f"$E_{{11}}/E_b$ = {r.E11_rel:.4f}, $\\nu_{{12}}$ = {r.nu12:.3f}\n"
                     f"$E_{{22}}/E_b$ = {r.E22_rel:.4f}, $\\nu_{{21}}$ = {r.nu21:.3f}")  # fmt: skip
        ax.set_title(title, fontsize=8)
    return fig
