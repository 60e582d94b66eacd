"""The project's shape: packaging, environment files, presets, cache, figure helper."""

import json
import re
import subprocess
import tomllib

import pytest

import trussdesign as td
from trussdesign.io.cache import ArtifactCache, atomic_write_json, content_key
from trussdesign.paths import build_dir, figures_dir, repo_root, source_root

ROOT = source_root()  # the checkout (the suite writes under a temporary repo_root())


def _pyproject():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _name(req: str) -> str:
    return re.split(r"[<>=!~\[ ;]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def _installed_requirements(proj) -> list[str]:
    """What `make test` installs: the base dependencies, the `all` extra (expanded) and
    `test`."""
    extras = proj["optional-dependencies"]
    todo, seen, reqs = ["all", "test"], set(), list(proj["dependencies"])
    while todo:
        extra = todo.pop()
        if extra in seen:
            continue
        seen.add(extra)
        for r in extras[extra]:
            if r.startswith("trussdesign["):
                todo += r.split("[", 1)[1].rstrip("]").split(",")
            else:
                reqs.append(r)
    return reqs


def test_extras_follow_the_layers():
    """The base install is the FE core (no torch, no plotting); `all` holds every layer."""
    proj = _pyproject()["project"]
    base = {_name(r) for r in proj["dependencies"]}
    assert {"numpy", "scipy"} <= base and not base & {"torch", "matplotlib", "pyvista"}
    extras = proj["optional-dependencies"]
    assert {"torch", "scikit-learn"} <= {_name(r) for r in extras["ml"]}
    assert {"matplotlib", "pyvista"} <= {_name(r) for r in extras["plot"]}
    assert "ml" in extras["all"][0] and "cluster" in extras["all"][0]


def test_environment_yml_names_the_same_packages_as_pyproject():
    proj = _pyproject()["project"]
    wanted = {_name(r) for r in _installed_requirements(proj)}
    text = (ROOT / "environment.yml").read_text()
    names = set()
    deps = text.split("dependencies:", 1)[1]
    for line in deps.splitlines():
        m = re.match(r"^\s*-\s+([A-Za-z0-9_.\-]+)", line)
        if m and m.group(1) not in ("pip", "-e", "python"):
            names.add(_name(m.group(1)))
    assert "python=3.11" in text
    assert names == wanted


def test_constraints_pin_every_dependency_exactly():
    pins = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            name, _, version = line.partition("==")
            pins[_name(name)] = version
    proj = _pyproject()["project"]
    for req in _installed_requirements(proj):
        assert _name(req) in pins, f"{req} not pinned in constraints.txt"
    assert pins["torch"] == "2.13.0"


def test_package_is_tracked_and_no_notebook_outputs_are():
    files = subprocess.run(
        ["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True
    ).stdout.split()
    if not files:
        pytest.skip("not a git checkout with commits")
    assert "lib/trussdesign/__init__.py" in files
    assert not [f for f in files if f.endswith(".ipynb")]
    assert not [f for f in files if f.startswith(("data/", "build/"))]


def test_presets_cover_every_scale_and_grow():
    for s in td.SCALES:
        assert td.preset(s).scale == s
    with pytest.raises(ValueError, match="unknown scale"):
        td.preset("huge")
    ci, default, paper = (td.preset(s) for s in td.SCALES)
    assert ci.dataset_size < default.dataset_size < paper.dataset_size
    assert paper.dataset_size == 965_736 and paper.vae_epochs == 200
    # the cached ci and default datasets were built with one library stream; the paper-size
    # library runs in parallel blocks (per-chain streams), and its folder key says so
    assert (ci.library_streams, default.library_streams, paper.library_streams) == (
        "shared", "shared", "per-chain")  # fmt: skip
    from trussdesign.pipelines.artifacts import artifact_folder
    from trussdesign.pipelines.trusses import dataset_folder
    from trussdesign.trusses.dataset import dataset_version

    def shared_key(p, generator="paper", **more):  # a shared-stream dataset's key
        params = {"size": p.dataset_size, "seed": 0, "generator": generator, **more}
        return artifact_folder(p.scale, "zheng2023-trusses", "d", params,
                               dataset_version(generator))  # fmt: skip

    # ci: the paper-text data; default and paper: the authors' scheme with doubled struts
    # (one library stream kind, so no streams entry); the paper-text set keeps its key
    assert dataset_folder("ci") == shared_key(ci)
    for p in (default, paper):
        assert (p.dataset_generator, p.dataset_mirror_struts) == ("authors", "doubled")
        assert dataset_folder(p.scale) == shared_key(p, "authors", mirror_struts="doubled")
    assert dataset_folder("default", generator="paper", mirror_struts="merged") == shared_key(
        default)  # fmt: skip
    assert dataset_folder("paper", generator="paper", mirror_struts="merged") != shared_key(paper)
    for p in (ci, default, paper):  # the learning curves of notebook 11
        for sizes in (p.scaling_vae_sizes, p.scaling_vae_step_list, p.scaling_cells,
                      p.scaling_epoch_list, p.scaling_cvae_sizes,
                      p.scaling_vae_augment_sizes):  # fmt: skip
            assert list(sizes) == sorted(set(sizes)) and len(sizes) >= 2, (p.scale, sizes)
        assert set(p.scaling_cvae_sizes) <= set(p.scaling_cells), p.scale
        assert set(p.scaling_vae_augment_sizes) <= set(p.scaling_vae_sizes), p.scale
        assert max(p.scaling_cells) <= 0.8 * 5 * p.randomnet_per_group, p.scale  # training split


def test_content_key_is_stable_and_sensitive():
    k = content_key("ds", {"n": 3, "seed": 1}, "v1")
    assert k == content_key("ds", {"seed": 1, "n": 3}, "v1")
    assert k != content_key("ds", {"n": 4, "seed": 1}, "v1")
    assert k != content_key("ds", {"n": 3, "seed": 1}, "v2")


def test_cache_builds_once_and_interrupted_build_leaves_nothing(tmp_path):
    cache = ArtifactCache(tmp_path)
    calls = []

    def build(out):
        calls.append(1)
        (out / "x.txt").write_text("ok")
        return {"n": 1}

    a = cache.get_or_build("demo", {"n": 1}, "v1", build)
    b = cache.get_or_build("demo", {"n": 1}, "v1", build)
    assert a == b and len(calls) == 1 and (a / "x.txt").read_text() == "ok"
    assert cache.meta(a)["info"] == {"n": 1}

    def broken(out):
        (out / "partial.txt").write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cache.get_or_build("demo", {"n": 2}, "v1", broken)
    assert not cache.exists("demo", {"n": 2}, "v1")
    assert [p.name for p in (tmp_path / "demo").iterdir()] == [a.name]


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    target = tmp_path / "r.json"
    atomic_write_json(target, {"a": 1})

    class Boom:
        pass

    with pytest.raises(TypeError):
        atomic_write_json(target, {"a": Boom()})
    assert json.loads(target.read_text()) == {"a": 1}
    assert list(tmp_path.iterdir()) == [target]


def test_savefig_writes_png_and_pdf_under_root_not_cwd(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    from trussdesign.plot import savefig

    monkeypatch.chdir(tmp_path)
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    # the suite refuses a figure a referee would mark (conftest: TRUSSDESIGN_FIGURE_CHECK)
    with pytest.raises(ValueError, match="test_fig: axes 0: no x label; axes 0: no y label"):
        savefig(fig, "test_fig", scale="ci")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    files = savefig(fig, "test_fig", scale="ci")
    assert [f.suffix for f in files] == [".png", ".pdf"]
    assert all(f.is_file() and str(f).startswith(str(build_dir())) for f in files)
    # a notebook cell ending in savefig shows its figure, not the list of paths
    from IPython.core.interactiveshell import InteractiveShell

    shown = InteractiveShell.instance().display_formatter.format(files)
    assert shown == ({}, {}), shown
    with pytest.raises(ValueError, match="lower-case"):
        savefig(fig, "Bad Name", scale="ci")
    plt.close(fig)


def test_the_suite_runs_outside_the_checkout_and_default_figures_need_asking(monkeypatch):
    assert repo_root() != source_root()  # conftest: a temporary root for everything written
    monkeypatch.delenv("TRUSSDESIGN_BATCH", raising=False)
    monkeypatch.delenv("TRUSSDESIGN_PUBLISH_FIGURES", raising=False)
    assert figures_dir("default") == build_dir() / "figures" / "default"  # interactive
    assert figures_dir("default", publish=True) == repo_root() / "figures"
    monkeypatch.setenv("TRUSSDESIGN_PUBLISH_FIGURES", "1")
    assert figures_dir("paper") == repo_root() / "figures"
    assert figures_dir("ci") == build_dir() / "figures" / "ci"


def _readme_rows():
    text = (ROOT / "README.md").read_text()
    block = text.split("<!-- notebook-table:start -->", 1)[1]
    block = block.split("<!-- notebook-table:end -->", 1)[0]
    rows = {}
    for line in block.strip().splitlines()[2:]:
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if cells[0] != "total":
            rows[cells[0].strip("`")] = cells
    return rows


def test_readme_table_matches_notebooks_and_figures():
    from trussdesign.notebooks import list_notebooks

    rows = _readme_rows()
    assert set(rows) == {p.stem for p in list_notebooks()}
    for name, cells in rows.items():
        figures = re.findall(r"`([a-z0-9_]+)`", cells[2])
        assert figures, f"README row of {name} lists no figure"
        links = re.findall(r"\[`([a-z0-9_]+)`\]\(figures/([a-z0-9_]+)\.png\)", cells[2])
        assert [a for a, b in links if a == b] == figures, f"{name}: every figure linked"
        for fig in figures:
            assert (ROOT / "figures" / f"{fig}.png").is_file(), f"figures/{fig}.png missing"
        # the ci and default runtimes, generated from results/ci/timings.json and the
        # record's _run.seconds (trussdesign.report)
        assert re.fullmatch(r"\d+ s", cells[3]), f"{name}: ci runtime {cells[3]!r}"
        assert re.fullmatch(r"\d+ (s|min)", cells[4]), f"{name}: runtime {cells[4]!r}"


def test_notebooks_open_and_save_unchanged_in_jupyterlab():
    """JupyterLab saves a ``notebooks/*.py`` through jupytext (``jupytext.writes``) with the
    pinned jupytext version and the venv's ipykernel kernelspec: the files in git are already
    that text, so opening and saving one leaves ``git status`` clean; and the project's
    JupyterLab settings open them as notebooks on double-click."""
    import json

    import jupytext

    from trussdesign.notebooks import list_notebooks

    pinned = re.search(r"^jupytext==(\S+)$", (ROOT / "constraints.txt").read_text(), re.M)
    assert pinned and pinned.group(1) == jupytext.__version__
    for path in list_notebooks():
        text = path.read_text()
        nb = jupytext.read(path)
        assert jupytext.writes(nb, fmt="py:percent") == text, f"{path.name} changes on save"
        assert f"jupytext_version: {jupytext.__version__}" in text, path.name
        kernel = {"display_name": "Python 3 (ipykernel)", "language": "python", "name": "python3"}
        assert nb.metadata["kernelspec"] == kernel, path.name
    settings = json.loads((ROOT / "jupyter" / "overrides.json").read_text())
    viewers = settings["@jupyterlab/docmanager-extension:plugin"]["defaultViewers"]
    assert viewers["python"] == "Jupytext Notebook"
    assert "overrides.json" in (ROOT / "Makefile").read_text()


def test_figure_problems_finds_what_a_referee_marks():
    import matplotlib.pyplot as plt
    import numpy as np

    from trussdesign.plot.figures import figure_problems

    fig, (a, b, c) = plt.subplots(1, 3)
    a.plot([0, 1], [0, 1])
    a.set_xlabel("x")
    sc = b.scatter([0, 1], [0, 1], c=[0.0, 1.0])
    b.set_xlabel("x")
    b.set_ylabel("y")
    problems = figure_problems(fig)
    assert problems == ["axes 0: no y label", "axes 1: colour-mapped data without a colour bar",
                        "axes 2: blank axes"]  # fmt: skip
    a.set_ylabel("y")
    fig.colorbar(sc, ax=b)
    c.set_axis_off()
    assert figure_problems(fig) == []
    # a shared colour bar covers every mappable of its colour map and range; shared axes
    # need their label once; image panels (axes off, RGB) need none
    fig, axes = plt.subplots(2, 2, sharex=True, sharey=True)
    for ax in axes.flat:
        m = ax.imshow(np.eye(3), vmin=0, vmax=1)
    axes[1, 0].set_xlabel("x")
    axes[1, 0].set_ylabel("y")
    fig.colorbar(m, ax=axes)
    assert figure_problems(fig) == []
    fig, ax = plt.subplots()
    ax.imshow(np.zeros((4, 4, 3)))
    ax.set_axis_off()
    assert figure_problems(fig) == []
    plt.close("all")


def test_ci_entry_point_is_valid_bash_and_runs_make_test():
    """`.ci/run` must parse (a broken edit once made CI fail before any test ran) and end in
    exactly the README's test command."""
    script = ROOT / ".ci" / "run"
    subprocess.run(["bash", "-n", str(script)], check=True, capture_output=True)
    lines = [ln.strip() for ln in script.read_text().splitlines()]
    code = [ln for ln in lines if ln and not ln.startswith("#")]
    assert code[-1] == "make test"
    assert "make test" in (ROOT / "README.md").read_text()
