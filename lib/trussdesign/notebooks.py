"""Run the notebooks: jupytext sources -> papermill -> ``build/notebooks/<scale>/``.

Command line::

    python -m trussdesign.notebooks list
    python -m trussdesign.notebooks run [NN ...] --scale ci|default|paper [--seed S] [--jobs J]

Each notebook ``notebooks/NN_topic.py`` (jupytext py:percent) has a cell tagged ``parameters``
declaring at least ``scale`` and ``seed``, plus ``figures_dir`` and ``results_path``, which the
runner injects. The executed notebook is written to ``build/notebooks/<scale>/NN_topic.ipynb``
and its recorded key numbers (see :class:`Recorder`) to ``NN_topic.json`` beside it, with a
``_run`` entry (seconds, scale, seed, the commit of the sources). A run that publishes its
figures (``default`` and ``paper``, no ``fig_dir`` given) also publishes that JSON to
``results/<scale>/`` (tracked for ``default``: the README's results tables and the floors of
:mod:`trussdesign.report` read it); a ``ci`` run from this command line publishes its times to
``results/ci/timings.json`` (the README's ``ci`` column). The run stops at the first failing
notebook and names it with the failing cell.

``--jobs J`` runs up to ``J`` notebooks at once, each in its own process with one thread per
numeric library and per training (``OMP_NUM_THREADS=1``, ``TRUSSDESIGN_TRAIN_THREADS=1``), a
notebook only after those whose cache it reads (:data:`NEEDS`), the longest remaining chain
first (:func:`critical_paths`, from the published runtimes). On this project's 2-core machine
a one-thread VAE training runs at about 0.9 of a two-thread one, so two notebooks at a time do
nearly twice the training per second, and an FE stage of one overlaps the other's training.
A training's rounding depends on its thread count, so a record says which it ran with
(``_run.jobs``, ``_run.threads``); to repeat a published number exactly, run its notebook with
the same ``TRUSSDESIGN_TRAIN_THREADS`` and ``OMP_NUM_THREADS``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from .io.cache import atomic_write_json
from .paths import (
    build_dir,
    data_dir,
    figures_dir,
    notebooks_dir,
    repo_root,
    results_dir,
    source_root,
)
from .presets import SCALES

__all__ = [
    "NEEDS",
    "critical_paths",
    "running_stage",
    "expected_seconds",
    "NotebookError",
    "NotebookRun",
    "Recorder",
    "list_notebooks",
    "run_notebook",
    "run_all",
    "source_commit",
    "results_path_for",
    "setup",
]


#: the notebooks that build what a notebook loads from the data cache first: with ``--jobs``
#: it starts only after them (so that no two notebooks build or train the same thing at once)
NEEDS = {
    "03_vae_training": ("02_design_space",),  # the truss dataset
    "04_latent_space": ("03_vae_training",),  # the preset's VAE
    "05_latent_interpolation": ("03_vae_training",),
    "06_inverse_design": ("03_vae_training",),
    "08_deepdram_generative": ("07_random_networks",),  # unit cells and tilings
    "09_deepdram_heatmaps": ("08_deepdram_generative",),  # forward model and CVAE
    "10_deepdram_stress_and_features": ("09_deepdram_heatmaps",),  # the size-agnostic model
    "11_scaling": ("02_design_space", "07_random_networks"),
}

#: the environment of a notebook run with ``--jobs`` above 1: one thread per library
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
              "TRUSSDESIGN_TRAIN_THREADS": "1"}  # fmt: skip


def critical_paths(names, seconds: dict, needs: dict = NEEDS) -> dict:
    """Per notebook, its expected seconds plus the longest chain of selected notebooks that
    need it (``seconds``: name -> expected seconds, missing ones count 1), the priority of
    :func:`run_all` with ``jobs > 1``: the longest remaining chain starts first."""
    names = list(names)
    below = {n: [m for m in names if n in needs.get(m, ())] for n in names}
    out: dict = {}

    def path(n):
        if n not in out:
            out[n] = (seconds.get(n) or 1.0) + max((path(m) for m in below[n]), default=0.0)
        return out[n]

    for n in names:
        path(n)
    return out


class NotebookError(RuntimeError):
    """A notebook failed; the message names the notebook and the failing cell."""


@dataclass
class NotebookRun:
    name: str
    scale: str
    seconds: float
    output: Path
    results: dict = field(default_factory=dict)


class Recorder:
    """Record a notebook's key numbers to JSON, so tests can assert them.

    ``rec = Recorder(results_path, "08_deepdram_generative"); rec["forward_r2"] = [...]``
    writes the JSON file atomically after every assignment (a crash keeps what was recorded).
    With ``results_path=None`` (an interactive session) the numbers are only kept in memory.
    With a ``notebook`` name, a key its schema (:data:`trussdesign.records.RECORDS`) does not
    define raises :class:`~trussdesign.records.RecordKeyError` where it is written.
    """

    def __init__(self, results_path: str | os.PathLike | None = None,
                 notebook: str | None = None):  # fmt: skip
        from .records import fields

        self.path = Path(results_path) if results_path else None
        self.notebook = notebook
        if notebook is not None:
            fields(notebook)  # a clear error for a notebook without a schema
        self.data: dict = {}
        if self.path is not None and self.path.is_file():
            self.path.unlink()

    def __setitem__(self, key: str, value) -> None:
        if self.notebook is not None:
            from .records import check_key

            check_key(self.notebook, key)
        self.data[key] = _jsonable(value)
        if self.path is not None:
            atomic_write_json(self.path, self.data)

    def __getitem__(self, key: str):
        return self.data[key]

    def update(self, mapping: dict) -> None:
        for k, v in mapping.items():
            self[k] = v

    def __repr__(self) -> str:
        return "Recorder(" + json.dumps(self.data, indent=1) + ")"


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_jsonable(x) for x in v]
    if hasattr(v, "tolist"):
        return v.tolist()
    return v


#: the environment variable that sets the scale of an interactive session
#: (``make lab SCALE=ci``), so choosing one edits no tracked notebook
SCALE_VARIABLE = "TRUSSDESIGN_SCALE"


def session_scale(scale: str) -> str:
    """The scale a notebook runs at: its ``scale`` parameter, or ``$TRUSSDESIGN_SCALE`` where
    that is set and the parameter is still the notebooks' own ``"default"`` outside a batch
    run (``make lab SCALE=ci``). A scale given to papermill or the runner always wins: the
    runner runs in batch, and any other value than ``"default"`` is taken as given."""
    from .plot.figures import is_batch
    from .presets import SCALES

    chosen = os.environ.get(SCALE_VARIABLE)
    if chosen and scale == "default" and not is_batch():
        if chosen not in SCALES:
            raise ValueError(f"${SCALE_VARIABLE}={chosen!r} is no scale; expected one of "
                             f"{tuple(SCALES)}")  # fmt: skip
        return chosen
    return scale


def setup(scale: str, results_path=None, notebook: str | None = None, render3d: bool = True
          ) -> tuple:  # fmt: skip
    """The common first lines of every notebook: house style, the 3D backend (trame when
    interactive, static in batch runs), the scale in effect (:func:`session_scale`), the
    recorder of key numbers (checked against ``notebook``'s record schema,
    :mod:`trussdesign.records`) and the scale's preset.

    Returns
    -------
    (scale, Recorder, Preset)
    """
    from .plot import use_style
    from .presets import preset

    use_style()
    if render3d:
        from .plot import render

        render.setup_notebook()
    scale = session_scale(scale)
    return scale, Recorder(results_path, notebook), preset(scale)


def list_notebooks(selection: list[str] | None = None) -> list[Path]:
    """The notebook sources ``notebooks/NN_*.py`` in order, optionally only those whose
    number or stem is in ``selection``."""
    paths = sorted(p for p in notebooks_dir().glob("[0-9][0-9]_*.py"))
    if not selection:
        return paths
    chosen = []
    for sel in selection:
        hits = [p for p in paths if p.stem == sel or p.stem.split("_", 1)[0] == sel.zfill(2)]
        if not hits:
            raise SystemExit(f"no notebook matches {sel!r} in {notebooks_dir()}")
        chosen.extend(h for h in hits if h not in chosen)
    return chosen


def results_path_for(name: str, scale: str, out_dir: Path | None = None) -> Path:
    return (out_dir or build_dir() / "notebooks" / scale) / f"{name}.json"


def run_notebook(
    source: str | os.PathLike,
    scale: str = "ci",
    seed: int | None = None,
    out_dir: str | os.PathLike | None = None,
    fig_dir: str | os.PathLike | None = None,
    timeout: float | None = None,
    from_scratch: bool | None = None,
    jobs: int = 1,
) -> NotebookRun:
    """Execute one jupytext notebook with papermill.

    Parameters
    ----------
    source : path
        ``notebooks/NN_topic.py``.
    scale : {"ci", "default", "paper"}
    seed : int, optional
        Injected as the ``seed`` parameter when given (else the notebook's default).
    out_dir : path, optional
        Folder for the executed ``.ipynb`` and results JSON (``build/notebooks/<scale>``).
    fig_dir : path, optional
        Injected as ``figures_dir`` (default :func:`trussdesign.paths.figures_dir` with
        ``publish=True``: a batch run at ``default`` or ``paper`` writes ``figures/``).
    timeout : float, optional
        Per-cell timeout in seconds.
    from_scratch : bool, optional
        Recorded in ``_run``: whether the batch run this notebook belongs to started from an
        empty data cache (:func:`run_all` sets it; None: a notebook run on its own).
    jobs : int
        Recorded in ``_run``: how many notebooks the batch ran at once (:func:`run_all`).

    Raises
    ------
    NotebookError
        On the first failing cell, naming the notebook, the cell and the error.
    """
    import jupytext
    import nbformat
    import papermill as pm
    from papermill.exceptions import PapermillExecutionError

    if scale not in SCALES:
        raise ValueError(f"unknown scale {scale!r}; expected one of {SCALES}")
    source = Path(source)
    name = source.stem
    out_dir = Path(out_dir) if out_dir else build_dir() / "notebooks" / scale
    out_dir.mkdir(parents=True, exist_ok=True)
    src_nb = out_dir / f".{name}.source.ipynb"
    executed = out_dir / f"{name}.ipynb"
    results = results_path_for(name, scale, out_dir)

    nb = jupytext.read(source)
    if not any("parameters" in c.get("metadata", {}).get("tags", []) for c in nb.cells):
        raise NotebookError(f"{name}: no cell tagged 'parameters'")
    nbformat.write(nb, src_nb)

    params = {
        "scale": scale,
        "figures_dir": str(fig_dir or figures_dir(scale, publish=True)),
        "results_path": str(results),
    }
    if seed is not None:
        params["seed"] = int(seed)
    env_before = dict(os.environ)
    os.environ.update({"TRUSSDESIGN_BATCH": "1", "MPLBACKEND": "Agg", "PYVISTA_OFF_SCREEN": "true"})
    os.environ.setdefault("TRUSSDESIGN_ROOT", str(repo_root()))
    t0, started = time.perf_counter(), time.time()
    try:
        pm.execute_notebook(
            str(src_nb),
            str(executed),
            parameters=params,
            kernel_name="python3",
            language="python",
            cwd=str(out_dir),
            progress_bar=False,
            execution_timeout=timeout,
        )
    except PapermillExecutionError as err:
        src = (err.source or "").strip()
        raise NotebookError(
            f"notebook {name} failed at cell {err.exec_count} ({err.ename}: {err.evalue})\n"
            f"--- failing cell ---\n{src}\n--- output: {executed} ---"
        ) from None
    except Exception as err:  # kernel death, timeout, ...
        raise NotebookError(f"notebook {name} failed: {type(err).__name__}: {err}") from err
    finally:
        os.environ.clear()
        os.environ.update(env_before)
        src_nb.unlink(missing_ok=True)
    seconds = time.perf_counter() - t0
    data = json.loads(results.read_text()) if results.is_file() else {}
    data["_run"] = {"seconds": round(seconds, 1), "scale": scale, "seed": seed,
                    "commit": source_commit(), "from_scratch": from_scratch, "jobs": int(jobs),
                    "threads": os.environ.get("TRUSSDESIGN_TRAIN_THREADS") or None,
                    "started": round(started, 1), "finished": round(time.time(), 1)}  # fmt: skip
    atomic_write_json(results, data)
    if fig_dir is None and scale != "ci":  # published figures: publish the numbers beside them
        atomic_write_json(results_dir(scale) / results.name, data)
    return NotebookRun(name=name, scale=scale, seconds=seconds, output=executed, results=data)


def source_commit() -> str | None:
    """The commit of the sources (12 hex digits, ``+modified`` when ``lib/`` or ``notebooks/``
    differ from it), or None outside a git checkout."""
    import subprocess

    def git(*args):
        return subprocess.run(["git", *args], cwd=source_root(), capture_output=True, text=True,
                              timeout=30)  # fmt: skip

    try:
        head = git("rev-parse", "--short=12", "HEAD")
        if head.returncode:
            return None
        clean = git("diff", "--quiet", "HEAD", "--", "lib", "notebooks").returncode == 0
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("" if clean else "+modified")


def running_stage(executed: str | os.PathLike) -> tuple[int, int, str] | None:
    """Where a papermill run stands, read from the notebook it saves after every cell:
    ``(code cells finished, code cells in all, the heading of the section being run)``, or
    None while the file is not (yet) readable."""
    try:
        nb = json.loads(Path(executed).read_text())
    except (OSError, ValueError):
        return None
    code = [c for c in nb.get("cells", []) if c.get("cell_type") == "code"]
    done = sum(c.get("metadata", {}).get("papermill", {}).get("status") == "completed"
               for c in code)  # fmt: skip
    heading = ""
    for c in nb.get("cells", []):
        status = c.get("metadata", {}).get("papermill", {}).get("status")
        if c.get("cell_type") == "markdown":
            text = "".join(c.get("source", ""))
            lines = [ln.lstrip("#").strip() for ln in text.splitlines() if ln.startswith("#")]
            heading = lines[0] if lines else heading
        elif status != "completed":
            break
    return done, len(code), heading


def expected_seconds(name: str, scale: str) -> float | None:
    """The published runtime of notebook ``name`` at ``scale`` (its record's ``_run.seconds``
    in ``results/<scale>/``; for ``ci``, ``results/ci/timings.json``), or None."""
    folder = results_dir(scale)
    try:
        if scale == "ci":
            return json.loads((folder / "timings.json").read_text())[name]["seconds"]
        return json.loads((folder / f"{name}.json").read_text())["_run"]["seconds"]
    except (OSError, ValueError, KeyError, TypeError):
        return None


def _clock(seconds: float) -> str:
    return f"{int(seconds // 60)}:{int(seconds % 60):02d}"


class _Progress(threading.Thread):
    """Prints ``[scale] notebook  stage  elapsed / expected`` every ``every`` seconds while one
    notebook runs (the stage read by :func:`running_stage`)."""

    def __init__(self, name, scale, executed, expected, stream, every=60.0):
        super().__init__(daemon=True)
        self.args = name, scale, Path(executed), expected, stream
        self.every, self.t0, self.stop = every, time.perf_counter(), threading.Event()

    def run(self):
        name, scale, executed, expected, stream = self.args
        while not self.stop.wait(self.every):
            stage = running_stage(executed)
            where = "" if stage is None else f"cell {stage[0] + 1}/{stage[1]} {stage[2]!r}  "
            exp = "" if expected is None else f" / ~{_clock(expected)} expected"
            print(f"[{scale}] {name}  {where}{_clock(time.perf_counter() - self.t0)}{exp}",
                  file=stream, flush=True)  # fmt: skip


def _cache_empty(scale: str) -> bool:
    folder = data_dir(scale)
    return not folder.is_dir() or not any(folder.iterdir())


def run_all(selection=None, scale="ci", seed=None, stream=sys.stdout,
            every: float = 60.0, jobs: int = 1) -> list[NotebookRun]:  # fmt: skip
    """Run the selected notebooks; stop at the first failure; print a progress line every
    ``every`` seconds (notebook, stage, elapsed, the published time as expected) and a timing
    table. Each record's ``_run`` says whether this run started from an empty data cache
    (``from_scratch``): only such a run's times are published as runtimes
    (:func:`trussdesign.report.notebook_runtimes`). ``jobs > 1``: that many at once, each in
    its own process with one thread per library (module docstring); after a failure the
    running ones finish and nothing new starts."""
    if int(jobs) < 1:
        raise ValueError(f"jobs must be at least 1, got {jobs!r}")
    runs: list[NotebookRun] = []
    from_scratch = _cache_empty(scale)
    paths = list_notebooks(selection)
    try:
        if jobs == 1:
            for k, path in enumerate(paths, 1):
                beat = _start(path, k, len(paths), scale, stream, every)
                try:
                    runs.append(run_notebook(path, scale=scale, seed=seed,
                                             from_scratch=from_scratch))  # fmt: skip
                finally:
                    beat.stop.set()
                print(f"[{scale}] {path.stem} done in {_clock(runs[-1].seconds)}", file=stream,
                      flush=True)  # fmt: skip
        else:
            _run_parallel(paths, scale, seed, stream, every, int(jobs), from_scratch, runs)
    finally:
        if runs:
            print(_table(runs), file=stream)
            timing = build_dir() / "notebooks" / scale / "timings.json"
            atomic_write_json(timing, {r.name: round(r.seconds, 1) for r in runs})
            if scale == "ci":  # the README's ci column: the latest time of each notebook
                _publish_ci_timings(runs)
    return runs


def _start(path, k, n, scale, stream, every) -> _Progress:
    expected = expected_seconds(path.stem, scale)
    exp = "" if expected is None else f", ~{_clock(expected)} expected"
    print(f"[{scale}] {path.stem} ({k}/{n}{exp}) ...", file=stream, flush=True)
    executed = build_dir() / "notebooks" / scale / f"{path.stem}.ipynb"
    Path(executed).unlink(missing_ok=True)
    beat = _Progress(path.stem, scale, executed, expected, stream, every)
    beat.start()
    return beat


def _run_parallel(paths, scale, seed, stream, every, jobs, from_scratch, runs,
                  needs: dict = NEEDS) -> None:  # fmt: skip
    """:func:`run_all` with up to ``jobs`` notebook processes (``python -m
    trussdesign.notebooks run-one``), each after the notebooks it ``needs``; appends to
    ``runs`` as they finish."""
    import subprocess

    names = {p.stem: p for p in paths}
    todo = list(names)
    priority = critical_paths(todo, {n: expected_seconds(n, scale) for n in todo}, needs)
    env = {**os.environ, **ONE_THREAD}
    running: dict = {}  # name -> (process, progress thread, log path)
    done: set = set()
    failed: list = []
    count = 0
    log_dir = build_dir() / "notebooks" / scale
    log_dir.mkdir(parents=True, exist_ok=True)
    try:
        while todo or running:
            ready = [n for n in todo if all(d in done or d not in names
                                            for d in needs.get(n, ()))]  # fmt: skip
            while ready and len(running) < jobs and not failed:
                name = max(ready, key=lambda n: priority[n])
                ready.remove(name)
                todo.remove(name)
                count += 1
                beat = _start(names[name], count, len(names), scale, stream, every)
                log = log_dir / f"{name}.log"
                cmd = [sys.executable, "-m", "trussdesign.notebooks", "run-one",
                       str(names[name]), "--scale", scale, "--jobs", str(jobs),
                       "--from-scratch", "yes" if from_scratch else "no"]  # fmt: skip
                if seed is not None:
                    cmd += ["--seed", str(seed)]
                with open(log, "w") as f:
                    proc = subprocess.Popen(cmd, env=env, stdout=f, stderr=subprocess.STDOUT)
                running[name] = (proc, beat, log)
            if failed and not running:
                break
            if not running:  # nothing runnable: a selected notebook needs a failed one
                break
            time.sleep(0.5)
            for name, (proc, beat, log) in list(running.items()):
                if proc.poll() is None:
                    continue
                beat.stop.set()
                del running[name]
                if proc.returncode != 0:
                    failed.append((name, log))
                    print(f"[{scale}] {name} FAILED (log: {log})", file=stream, flush=True)
                    continue
                done.add(name)
                record = json.loads(results_path_for(name, scale).read_text())
                run = NotebookRun(name=name, scale=scale, seconds=record["_run"]["seconds"],
                                  output=log_dir / f"{name}.ipynb", results=record)  # fmt: skip
                runs.append(run)
                print(f"[{scale}] {name} done in {_clock(run.seconds)}", file=stream, flush=True)
    finally:
        for proc, beat, _ in running.values():  # interrupted: stop the children
            beat.stop.set()
            proc.terminate()
    if failed:
        name, log = failed[0]
        tail = log.read_text()[-3000:] if log.is_file() else ""
        raise NotebookError(f"notebook {name} failed (log: {log})\n{tail}")
    if todo:
        raise NotebookError(f"not run: {', '.join(todo)} (they need a notebook not run)")


def _publish_ci_timings(runs: list[NotebookRun]) -> None:
    """Merge the runs' seconds into ``results/ci/timings.json`` (``{stem: {"seconds": s,
    "commit": c}}``; tracked, read by :func:`trussdesign.report.notebook_runtimes`)."""
    path = results_dir("ci") / "timings.json"
    data = json.loads(path.read_text()) if path.is_file() else {}
    for r in runs:
        data[r.name] = {"seconds": round(r.seconds, 1), "commit": r.results["_run"]["commit"]}
    atomic_write_json(path, dict(sorted(data.items())))


def _table(runs: list[NotebookRun]) -> str:
    width = max(len(r.name) for r in runs)
    lines = [f"{'notebook':<{width}}  scale    seconds", "-" * (width + 20)]
    lines += [f"{r.name:<{width}}  {r.scale:<7} {r.seconds:8.1f}" for r in runs]
    lines.append(f"{'total':<{width}}  {'':<7} {sum(r.seconds for r in runs):8.1f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trussdesign.notebooks", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list", help="list the notebooks")
    run = sub.add_parser("run", help="execute notebooks with papermill")
    run.add_argument("notebooks", nargs="*", help="numbers (01) or stems; default: all")
    run.add_argument("--scale", default="default", choices=SCALES)
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--jobs", type=int, default=1,
                     help="notebooks at once, one thread each (default 1)")  # fmt: skip
    one = sub.add_parser("run-one", help=argparse.SUPPRESS)  # a child of run --jobs
    one.add_argument("source")
    one.add_argument("--scale", default="default", choices=SCALES)
    one.add_argument("--seed", type=int, default=None)
    one.add_argument("--jobs", type=int, default=1)
    one.add_argument("--from-scratch", choices=("yes", "no"), default="no")
    args = ap.parse_args(argv)
    if args.cmd == "list":
        for p in list_notebooks():
            print(p.relative_to(source_root()))
        return 0
    try:
        if args.cmd == "run-one":
            run_notebook(args.source, scale=args.scale, seed=args.seed, jobs=args.jobs,
                         from_scratch=args.from_scratch == "yes")  # fmt: skip
        else:
            run_all(args.notebooks, scale=args.scale, seed=args.seed, jobs=args.jobs)
    except NotebookError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
