"""The package's architecture, checked: imports run one way between the layers, there are no
import cycles (module-level or inside functions), and the FE core runs on numpy and scipy
alone."""

import ast
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import trussdesign

PACKAGE = Path(trussdesign.__file__).parent

#: layer of each top-level module or subpackage; a module may import its own subpackage and
#: lower layers only (the README's layout section draws the same tree)
LAYERS = {
    "paths": 0,
    "presets": 0,
    "threads": 0,
    "core": 1,
    "io": 1,
    "trusses": 2,
    "networks": 2,
    "ml": 3,
    "plot": 3,
    "vae": 4,
    "deepdram": 4,
    "pipelines": 5,
    "cli": 6,
    "bench": 6,
    "notebooks": 6,
    "lab": 6,  # JupyterLab's contents manager for the notebooks (make lab)
    "ledger": 0,  # the papers' numbers and the floors: plain data, below everything
    "records": 0,  # the record schema: plain data, below everything
    "report": 7,  # reports on the records and the benchmarks: above them
    "studies": 8,  # runs the studies and prints their report tables
}

#: third-party packages the FE core may import (threadpoolctl: the thread policy, a base
#: dependency of scikit-learn's makers); torch only as the optional solver backend
CORE_DEPENDENCIES = {"numpy", "scipy", "threadpoolctl"}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path) -> list[tuple[str, int]]:
    """Every module ``name`` imports, anywhere in its source (absolute names, with lines)."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.append((mod, node.lineno))
            # "from . import x" / "from .pkg import sub" may name submodules
            found += [(f"{mod}.{a.name}", node.lineno) for a in node.names]
    return found


MODULES = _modules()


def _graph() -> dict[str, set[str]]:
    g = {}
    for name, path in MODULES.items():
        g[name] = {m for m, _ in _imports(name, path) if m in MODULES and m != name}
    return g


def _layer(module: str) -> tuple[str, int | None]:
    parts = module.split(".")
    if len(parts) == 1:
        return "trussdesign", None
    return parts[1], LAYERS.get(parts[1])


def test_every_module_has_a_layer():
    missing = sorted({_layer(m)[0] for m in MODULES} - set(LAYERS) - {"trussdesign"})
    assert not missing, f"add {missing} to LAYERS (and to the README's layout)"


def test_imports_point_down_the_layers():
    bad = []
    for name, path in MODULES.items():
        top, level = _layer(name)
        for mod, line in _imports(name, path):
            if not mod.startswith("trussdesign.") or mod not in MODULES:
                continue
            other, other_level = _layer(mod)
            if top == "trussdesign" or other in (top, "trussdesign"):
                continue
            if other_level is None or level is None or other_level >= level:
                bad.append(f"{path.relative_to(PACKAGE)}:{line} imports {mod} ({top} -> {other})")
    assert not bad, "imports against the layering:\n" + "\n".join(bad)


def test_no_import_cycles():
    g = _graph()
    # the package root imports paths/presets only; every submodule imports its package root
    # implicitly, so the root is left out of the cycle search
    g = {k: {m for m in v if m != "trussdesign"} for k, v in g.items() if k != "trussdesign"}
    state, stack, cycles = {}, [], []

    def visit(n):
        state[n] = 1
        stack.append(n)
        for m in sorted(g.get(n, ())):
            # a package's __init__ importing its own submodules is how packages re-export
            if n == m.rpartition(".")[0]:
                continue
            if state.get(m) == 1:
                cycles.append(stack[stack.index(m) :] + [m])
            elif m not in state:
                visit(m)
        stack.pop()
        state[n] = 2

    for n in sorted(g):
        if n not in state:
            visit(n)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


def test_the_fe_core_needs_only_numpy_scipy_and_threadpoolctl():
    """The core and the layers below it (paths, presets, threads)."""
    bad = []
    for name, path in MODULES.items():
        if _layer(name)[0] != "core" and LAYERS.get(_layer(name)[0], 99) >= LAYERS["core"]:
            continue
        for mod, line in _imports(name, path):
            root = mod.split(".")[0]
            if root in sys.stdlib_module_names or root in CORE_DEPENDENCIES or root == "":
                continue
            if mod.startswith("trussdesign.core") or mod in ("trussdesign", "__future__"):
                continue
            below = LAYERS.get(mod.split(".")[1], 99) < LAYERS["core"] if "." in mod else False
            if mod.startswith("trussdesign.") and below:
                continue  # a layer below the core (threads): walked and checked itself
            if root == "torch" and name == "trussdesign.core.linalg":
                continue  # optional backend, imported lazily and only when installed
            bad.append(f"{path.relative_to(PACKAGE)}:{line} imports {mod}")
    assert not bad, "\n".join(bad)


def test_the_layering_test_catches_a_wrong_import(tmp_path, monkeypatch):
    """The check above is not vacuous: a core module importing the VAE is reported."""
    fake = tmp_path / "trussdesign" / "core"
    fake.mkdir(parents=True)
    (fake / "oops.py").write_text("def f():\n    from ..vae import model\n")
    found = _imports("trussdesign.core.oops", fake / "oops.py")
    assert ("trussdesign.vae", 2) in found and _layer("trussdesign.vae")[1] > LAYERS["core"]


BLOCKED = ("torch", "sklearn", "matplotlib", "pyvista", "papermill", "dask", "distributed")


@pytest.mark.parametrize("command", ["homogenize", "specimen"])
def test_fe_commands_run_without_the_ml_and_plotting_stack(command, tmp_path):
    """The base install: with torch, scikit-learn, matplotlib and pyvista made unimportable,
    ``trussdesign homogenize`` and ``specimen`` still run (they never import torch),
    and agree with the default backend to 1e-12."""
    from trussdesign.cli import main
    from trussdesign.networks import random_designs
    from trussdesign.trusses import random_trusses

    if command == "homogenize":
        items = [t.to_dict() for t in random_trusses(seed=3, count=20)]
        keys = ("C",)
    else:
        rng = np.random.default_rng(0)
        items = [{"design": d.tolist()} for d in random_designs(rng, 28, 10)]
        items.append({"design": items[0]["design"], "tiling": [2, 2]})
        keys = ("E11_rel", "nu12", "nu21", "max_von_mises_1")
    src = tmp_path / "in.json"
    src.write_text(json.dumps(items))
    ref_out = tmp_path / "ref.json"
    assert main([command, str(src), "-o", str(ref_out)]) == 0
    out = tmp_path / "out.json"
    code = textwrap.dedent(
        f"""
        import importlib.abc, sys
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in {BLOCKED!r}:
                    raise ImportError(f"{{name}} is blocked in this test")
        sys.meta_path.insert(0, Block())
        from trussdesign.cli import main
        assert main([{command!r}, {str(src)!r}, "-o", {str(out)!r}]) == 0
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in {BLOCKED!r})
        assert not loaded, loaded
        """
    )
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    got, ref = json.loads(out.read_text()), json.loads(ref_out.read_text())
    for g, r in zip(got, ref, strict=True):
        for k in keys:
            np.testing.assert_allclose(g[k], r[k], rtol=1e-12, atol=1e-15)
