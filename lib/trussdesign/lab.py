"""JupyterLab for the notebooks (``make lab``): a contents manager under which a notebook
opens unmodified.

JupyterLab marks a notebook as changed the moment it opens when the notebook's metadata has
no ``language_info``: it inserts an empty one at once and the kernel's as the kernel starts.
The py:percent sources do not store it (jupytext leaves it out of the header, and the Python
version in it would change the tracked file on every other machine). :class:`ContentsManager`
is jupytext's contents manager that supplies it when a Python notebook is read, exactly as
the server's own interpreter (the venv's ``python3`` kernel) will report it; jupytext drops it
again on saving, so opening and saving leaves the file as it was. ``make lab`` and the
browser test start JupyterLab with
``--ServerApp.contents_manager_class=trussdesign.lab.ContentsManager``.
"""

from __future__ import annotations

import copy

from jupytext import AsyncTextFileContentsManager

__all__ = ["ContentsManager", "kernel_language_info"]


def kernel_language_info() -> dict:
    """The ``language_info`` that ipykernel reports for this interpreter."""
    from ipykernel.ipkernel import IPythonKernel

    return copy.deepcopy(IPythonKernel.language_info)


class ContentsManager(AsyncTextFileContentsManager):
    """jupytext's contents manager, adding the kernel's ``language_info`` to a Python
    notebook that lacks it when it is read (see the module docstring)."""

    async def get(self, path, content=True, type=None, format=None, **kwargs):
        model = await super().get(path, content=content, type=type, format=format, **kwargs)
        nb = model.get("content") if model.get("type") == "notebook" else None
        if nb is not None:
            meta = nb["metadata"]
            if "language_info" not in meta and meta.get("kernelspec", {}).get("language") == (
                "python"
            ):
                meta["language_info"] = kernel_language_info()
        return model
