"""3D views with pyvista: truss tubes, candidate nodes, elastic surfaces.

Compute and draw stay apart: meshes come from :mod:`trussdesign.io.mesh` (also used for STL
export), strut radii from the truss itself; ``plot_*`` functions draw into a
``pyvista.Plotter`` (a new off-screen one when ``plotter`` is None) and return it.
:func:`snapshot` turns a scene into an RGB array, so figures can be laid out with matplotlib
and written by :func:`trussdesign.plot.savefig`.

Interactive Jupyter sessions get pyvista's trame backend when the ``jupyter`` extra is
installed (:func:`setup_notebook`); batch runs render off-screen (EGL/OSMesa, no X server).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..core.homogenize import DEFAULT_OPTIONS
from ..io.mesh import tube_mesh

__all__ = [
    "setup_notebook",
    "plot_truss",
    "plot_candidate_nodes",
    "plot_elastic_surface",
    "snapshot",
    "show",
    "design_strip",
    "path_strip",
    "design_quad",
    "NODE_TYPE_COLORS",
]

NODE_TYPE_COLORS = {"vertex": "#d62728", "edge": "#1f77b4", "face": "#2ca02c", "body": "#9467bd"}


def _pv():
    """pyvista, rendering off screen; without an X or Wayland display VTK is told to use its
    EGL window (Mesa's EGL on a headless machine) instead of trying X first (VTK's "bad X
    server connection" warning). ``VTK_DEFAULT_OPENGL_WINDOW`` set by the user wins."""
    os.environ.setdefault("PYVISTA_OFF_SCREEN", "true")
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    import pyvista as pv

    return pv


def setup_notebook() -> str:
    """Pick pyvista's Jupyter backend: ``trame`` (rotatable 3D views) in an interactive session
    with the ``jupyter`` extra installed (``make lab``), else ``static`` images (batch runs:
    papermill, the tests). Returns the backend chosen; an interactive session that cannot get
    ``trame`` is told why (a warning naming the error), not silently given static images."""
    import warnings

    pv = _pv()
    from .figures import is_batch

    if is_batch():
        backend = "static"
    else:
        try:
            import trame  # noqa: F401

            backend = "trame"
        except ImportError as err:
            warnings.warn(f"3D views are static images: {err} (install the jupyter extra: "
                          "make lab)", stacklevel=2)  # fmt: skip
            backend = "static"
    try:
        pv.set_jupyter_backend(backend)
    except Exception as err:  # no IPython, or the backend's packages are incomplete
        if backend != "static":
            warnings.warn(f"pyvista's {backend} backend failed ({type(err).__name__}: {err}); "
                          "3D views are static images", stacklevel=2)  # fmt: skip
        backend = "static"
        try:
            pv.set_jupyter_backend(backend)
        except Exception:  # outside IPython pyvista has no backend to set: images still work
            pass
    if backend == "trame":
        _use_server_proxy(pv)
        _skip_vtk_wasm()
    pv.OFF_SCREEN = backend == "static"
    return backend


def _skip_vtk_wasm() -> bool:
    """Keep trame's server from fetching VTK's WebAssembly where it is not installed.

    The live views render on the kernel (pyvista's ``trame`` mode) and never use
    trame-vtklocal, which pyvista's trame server loads when it can; where VTK's WebAssembly is
    not in its cache, loading it downloads tens of MB from gitlab.kitware.com at the first 3D
    view, and without a network it prints a traceback into the notebook. So the module is
    blocked (``sys.modules[name] = None`` makes its import fail, which trame_pyvista expects
    of an optional module) unless the files are already there. pyvista's ``wasm`` views need
    them: fetch them once with ``trame_vtklocal.module.wasm.download_wasm``. Returns whether
    the module was blocked."""
    import sys

    name = "trame.widgets.vtklocal"
    if name in sys.modules:  # loaded already: too late, and someone wants it
        return False
    try:
        from trame_vtklocal.module import wasm_serve_path
        from trame_vtklocal.module.wasm import get_wasm_info, has_required_files
    except ImportError:
        return False
    versions = {bits: get_wasm_info(bits)[0] for bits in ("wasm32", "wasm64")}
    cached = all(has_required_files(Path(wasm_serve_path) / bits / v, v)
                 for bits, v in versions.items())  # fmt: skip
    if not cached:
        sys.modules[name] = None
    return not cached


def _use_server_proxy(pv) -> bool:
    """Serve live views through JupyterLab's own port (jupyter-server-proxy's
    ``/proxy/<port>/``, the ``jupyter`` extra) instead of a port of their own, so they work
    wherever JupyterLab does: behind an SSH tunnel to its port alone, or on JupyterHub
    (``$JUPYTERHUB_SERVICE_PREFIX``). ``$PYVISTA_TRAME_SERVER_PROXY_PREFIX`` overrides the
    prefix; without jupyter-server-proxy the views keep their own port. Returns whether the
    proxy is used."""
    import os

    try:
        import jupyter_server_proxy  # noqa: F401
    except ImportError:
        return False
    prefix = os.environ.get("PYVISTA_TRAME_SERVER_PROXY_PREFIX") or (
        os.environ.get("JUPYTERHUB_SERVICE_PREFIX", "/").rstrip("/") + "/proxy/"
    )
    pv.global_theme.trame.server_proxy_enabled = True
    pv.global_theme.trame.server_proxy_prefix = prefix
    return True


def _view(pl, zoom=1.0):
    """Isometric view turned a little off the body diagonal, so depth reads."""
    pl.camera_position = "iso"
    pl.camera.azimuth = 18
    pl.camera.elevation = -8
    pl.reset_camera()
    if zoom != 1.0:
        pl.camera.zoom(zoom)


def _new_plotter(plotter, window_size=(420, 420)):
    pv = _pv()
    if plotter is None:
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.set_background("white")
    return plotter


def plot_truss(
    truss,
    plotter=None,
    radius=None,
    color="#4c72b0",
    mirrored=True,
    show_cell=True,
    relative_density=DEFAULT_OPTIONS["relative_density"],
    window_size=(420, 420),
):
    """Draw a :class:`~trussdesign.trusses.Truss` (its mirrored unit cell by default) as tubes.

    ``radius`` defaults to the strut radius at ``relative_density`` (octant units,
    :meth:`~trussdesign.trusses.Truss.radius_for_density`).
    """
    pl = _new_plotter(plotter, window_size)
    if mirrored:
        nodes, edges = truss.mirrored()
        bounds = (-1, 1, -1, 1, -1, 1)
    else:
        nodes, edges = truss.positions, truss.edges
        bounds = (0, 1, 0, 1, 0, 1)
    if radius is None:
        radius = truss.radius_for_density(relative_density)
    pl.add_mesh(tube_mesh(nodes, edges, radius), color=color, smooth_shading=True)
    if show_cell:
        pv = _pv()
        pl.add_mesh(pv.Box(bounds).extract_all_edges(), color="grey", line_width=1)
    _view(pl, 1.1)
    return pl


def plot_candidate_nodes(plotter=None, truss=None, window_size=(420, 420), point_size=0.045):
    """The octant with its 27 candidate nodes coloured by type (vertex/edge/face/body), the
    free directions drawn as short arrows, and optionally a truss inside it."""
    pv = _pv()
    from ..trusses.octant import FREE, NODE_TYPE, NODES

    pl = _new_plotter(plotter, window_size)
    pl.add_mesh(pv.Box((0, 1, 0, 1, 0, 1)).extract_all_edges(), color="grey", line_width=1)
    for kind, color in NODE_TYPE_COLORS.items():
        idx = [k for k, t in enumerate(NODE_TYPE) if t == kind]
        for k in idx:
            pl.add_mesh(pv.Sphere(radius=point_size, center=NODES[k]), color=color)
            for ax in np.flatnonzero(FREE[k]):
                d = np.zeros(3)
                d[ax] = 0.18
                pl.add_mesh(pv.Line(NODES[k] - d, NODES[k] + d), color=color, line_width=3)
    if truss is not None:
        pl.add_mesh(tube_mesh(truss.positions, truss.edges, 0.02, joints=False), color="#555555")
    _view(pl)
    return pl


def plot_elastic_surface(
    C,
    plotter=None,
    resolution: int = 48,
    cmap="viridis",
    window_size=(420, 420),
    clim=None,
    scalar_bar=False,
    extent=None,
):
    """The elastic surface ``E(d) d`` of a stiffness ``C``, coloured by ``E(d)``.

    ``clim`` fixes the colour range and ``extent`` (units of ``C``) the camera to the cube
    ``[-extent, extent]^3``, so surfaces drawn with the same two values share one scale (size
    and colour); by default each surface fills its view."""
    pv = _pv()
    from ..core.elasticity import elastic_surface

    xyz, E = elastic_surface(C, resolution)
    grid = pv.StructuredGrid(xyz[..., 0], xyz[..., 1], xyz[..., 2])
    grid["E(d)"] = E.ravel(order="F")
    pl = _new_plotter(plotter, window_size)
    pl.add_mesh(
        grid, scalars="E(d)", cmap=cmap, clim=clim, smooth_shading=True, show_scalar_bar=scalar_bar
    )
    _view(pl)
    if extent is not None:  # the cube's corners lie beyond any surface: zoom in a little
        pl.reset_camera(bounds=[-extent, extent] * 3)
        pl.camera.zoom(1.3)
    return pl


def snapshot(plotter, close: bool = True) -> np.ndarray:
    """RGB image ``(h, w, 3)`` of an off-screen plotter."""
    img = plotter.screenshot(return_img=True)
    if close:
        plotter.close()
    return np.asarray(img)


def show(plotter) -> str:
    """Display a scene in a notebook with the backend :func:`setup_notebook` chose: a live view
    that the mouse rotates (pyvista's trame backend, rendered by the kernel) in an interactive
    JupyterLab session, a still image in batch runs (papermill, the tests). Returns the
    backend used."""
    pv = _pv()
    backend = pv.global_theme.jupyter_backend or "static"
    plotter.show(jupyter_backend=backend)
    return backend


def path_strip(decoded, title: str, values=None, value_label: str | None = None,
               resolution: int = 48):  # fmt: skip
    """:func:`design_strip` of decoded latent points (a
    :class:`~trussdesign.vae.decode.Decoded`): columns titled ``"<title> k"``, and each
    post-processed point marked with its adjacency threshold (the figure's title says what
    the orange marks mean when there are any)."""
    titles = [f"{title} {k}" for k in range(len(decoded))]
    marks = [f"t = {t:.2g}" if pp else ""
             for t, pp in zip(decoded.threshold, decoded.post_processed, strict=True)]  # fmt: skip
    note = "orange: post-processed at adjacency threshold t" if any(marks) else None
    return design_strip(decoded.trusses, decoded.C, titles, resolution, values=values,
                        value_label=value_label, marks=marks, title=note)  # fmt: skip


def design_strip(trusses, C, titles=None, resolution: int = 48, panel_size: float = 1.8,
                 values=None, value_label: str | None = None, cmap="viridis",
                 title: str | None = None, marks=None):  # fmt: skip
    """Designs side by side: structures (top row) and their elastic surfaces (bottom row), on
    one scale.

    Every surface is drawn with the same colour range and camera extent (the largest ``E(d)``
    of the strip), with one colour bar, so the change of stiffness along a path can be read;
    an invalid design's panels say "invalid" and the title gives the valid count.

    Parameters
    ----------
    trusses : list of n trusses, None for an invalid design
    C : (n, 6, 6) their stiffness (FE, units of E_s), NaN rows for invalid designs
    titles : n titles of the columns
    values : n property values written under the surfaces (None or NaN: not shown)
    value_label : the property's name for those values (e.g. ``"$E_{11}$"``)
    title : the figure's title (the count of valid designs is added when one is invalid)
    marks : n short notes (None or "": no note), drawn in orange under a column's title and
        counted in the figure's title, e.g. the adjacency threshold of a post-processed design

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import Normalize
    from matplotlib.ticker import FormatStrFormatter, MaxNLocator

    from ..core.elasticity import elastic_surface

    C = np.asarray(C, float)
    ok = [tr is not None and np.isfinite(Ci).all() for tr, Ci in zip(trusses, C, strict=True)]
    E = [elastic_surface(Ci, resolution)[1] for Ci, k in zip(C, ok, strict=True) if k]
    lo = min((float(e.min()) for e in E), default=0.0)
    hi = max((float(e.max()) for e in E), default=1.0)
    n = len(ok)
    fig, axes = plt.subplots(2, n, figsize=(panel_size * n, 2 * panel_size + 0.7), squeeze=False)
    titles = list(titles) if titles is not None else [""] * n
    for k in range(n):
        top, bot = axes[0, k], axes[1, k]
        for ax in (top, bot):
            ax.set_axis_off()
        top.set_title(titles[k], fontsize=8)
        if marks is not None and marks[k]:
            top.text(0.5, 0.98, marks[k], ha="center", va="top", fontsize=7, color="C1",
                     transform=top.transAxes)  # fmt: skip
        if not ok[k]:
            for ax in (top, bot):
                ax.text(0.5, 0.5, "invalid", ha="center", va="center", color="0.5",
                        transform=ax.transAxes)  # fmt: skip
            continue
        top.imshow(snapshot(plot_truss(trusses[k])))
        bot.imshow(snapshot(plot_elastic_surface(C[k], resolution=resolution, cmap=cmap,
                                                 clim=(lo, hi), extent=hi)))  # fmt: skip
        v = None if values is None else values[k]
        if v is not None and np.isfinite(v):
            label = f"{value_label} = " if value_label else ""
            bot.text(0.5, -0.06, f"{label}{v:.3g}", ha="center", va="top", fontsize=8,
                     transform=bot.transAxes)  # fmt: skip
    valid = sum(ok)
    note = f"{valid} of {n} decoded designs valid" if valid < n else ""
    marked = sum(bool(m) for m in marks) if marks is not None else 0
    mark_note = f"{marked} marked (orange)" if marked else ""
    fig.suptitle(", ".join(t for t in (title, note, mark_note) if t), fontsize=9)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    cax = fig.add_axes((0.3, 0.05, 0.4, 0.025))
    sm = plt.cm.ScalarMappable(norm=Normalize(lo, hi), cmap=cmap)
    cb = fig.colorbar(sm, cax=cax, orientation="horizontal", label=r"$E(\mathbf{d}) / E_s$")
    cb.locator = MaxNLocator(nbins=4)  # legible ticks on a short bar (not "0.00500.0075")
    cb.formatter = FormatStrFormatter("%.2g")
    cb.update_ticks()
    return fig


def design_quad(ax, trusses, C, resolution: int = 48, title: str | None = None,
                colors=(None, "#dd8452", "#c44e52")):  # fmt: skip
    """Three structures and one elastic surface as a 2 x 2 image on one matplotlib axes (the
    bottom row of Fig. 4: a path's start, the best point on a path, the refined optimum and
    the better one's surface); a None structure leaves its place blank.

    Parameters
    ----------
    ax : matplotlib axes
    trusses : three trusses (or None), drawn in ``colors``
    C : (6, 6) the stiffness (units of E_s) whose elastic surface fills the fourth place

    Returns
    -------
    matplotlib.figure.Figure
    """
    shots = [plot_truss(t, color=c) if c else plot_truss(t)
             for t, c in zip(trusses, colors, strict=True) if t is not None]  # fmt: skip
    shots.append(plot_elastic_surface(np.asarray(C, float), resolution=resolution))
    imgs = [snapshot(s) for s in shots]
    imgs = [np.full_like(imgs[0], 255)] * (4 - len(imgs)) + imgs  # missing structures: blank
    ax.imshow(np.concatenate([np.concatenate(imgs[:2], axis=1),
                              np.concatenate(imgs[2:], axis=1)], axis=0))  # fmt: skip
    ax.set_axis_off()
    if title:
        ax.set_title(title, fontsize=8)
    return ax.figure
