"""Benchmarks (speed is measured here, never asserted in unit tests).

``python -m trussdesign.bench dataset [--count N] [--generator paper|authors]``
    Truss generation and generation + FE labelling, trusses per second in one process.

``python -m trussdesign.bench specimen [--cells N]``
    Deep-DRAM unit cells per second (batched) and 20 x 20 tilings per second (sparse).

``python -m trussdesign.bench deepdram [--scale S] [--candidates N] [--size D1 D2]``
    The Deep-DRAM pipeline with the scale's trained models: 10^5 CVAE candidates for one
    target (paper: 5.7 s) and the paper's 196-target sweep at one size (1.96e7 candidates;
    paper: 38 min on an 18-core workstation).

``python -m trussdesign.bench design [--scale S] [--target T] [--n-init N] [--steps K]``
    Latent-space inverse design with the scale's VAE: the gradient search of ``N`` initial
    guesses (paper: 100 guesses in 5 min on 30 cores), the FE check of every recorded path
    point, and FE-guided refinement per 1,000 FE checks.

``python -m trussdesign.bench training [--steps N] [--threads T ...] [--adam IMPL ...]``
    Truss-VAE training throughput (samples per second of forward, backward and Adam step), for
    our recipe at the ``default`` preset's width and batch and for both recipes at the paper's
    (width 1, batch 512), and of the Deep-DRAM models, quiet and with one core busy; per torch
    thread count and per Adam implementation (:func:`trussdesign.ml.train.adam`; default the
    one the trainings use, ``fused``), interleaved so that every ratio comes from one run.

``python -m trussdesign.bench all [--quick] [--json PATH]``
    Every rate below in one table, on a quiet machine and with one core busy (a bounded
    numeric load the benchmark starts and stops itself), next to the papers' figures; the
    JSON goes to ``build/bench/all.json`` and, for a full (not ``--quick``) run without
    ``--json``, to ``results/bench/all.json`` (tracked: the README's benchmark table is
    generated from it by :mod:`trussdesign.report`).

``python -m trussdesign.bench homogenize [--count N] [--seed S]``
    Times the batched octant homogenization on a fixed, seeded set of random octant trusses
    with 10-60 struts, and the general sparse path on a subset, and prints trusses per second
    and per core next to the paper's ae108 runs (965,736 trusses in 20 h on 30 cores).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from .io.parallel import default_workers
from .ledger import PAPER

__all__ = [
    "bench_all",
    "all_rows",
    "GOALS",
    "BUSY_GOAL",
    "busy_core",
    "bench_cli",
    "bench_flops",
    "bench_tilings",
    "bench_dataset_build",
    "bench_dataset_scaling",
    "bench_tiling_set",
    "bench_homogenize",
    "bench_specimen",
    "bench_dataset",
    "bench_deepdram",
    "bench_design",
    "bench_training",
    "TRAINING_CASES",
    "DEEPDRAM_TRAINING_CASES",
    "main",
    "PAPER_TRUSSES_PER_CORE_SECOND",
]

#: Zheng et al.: 965,736 trusses, 20 h, 30 cores
PAPER_TRUSSES_PER_CORE_SECOND = 1 / PAPER["zheng2023.fe_seconds_per_truss_core"].value


def bench_homogenize(count: int = 2000, seed: int = 0, general: int = 50, repeats: int = 3) -> dict:
    """Time ``homogenize`` on ``count`` seeded random trusses (best of ``repeats``).

    Returns
    -------
    dict
        ``trusses_per_s``, ``per_core``, ``speedup_per_core_vs_paper``,
        ``general_trusses_per_s`` (sparse path on the mirrored cells), ``cores``, ``count``,
        ``mean_struts``.
    """
    import numpy as np

    from .core.homogenize import homogenize
    from .trusses.generate import random_trusses

    trusses = random_trusses(seed=seed, count=count, n_struts=(10, 60))
    homogenize(trusses[:8])  # warm-up: imports, allocator
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        homogenize(trusses)
        best = min(best, time.perf_counter() - t0)
    sub = trusses[: min(general, count)]
    lattices = [t.to_lattice() for t in sub]
    t0 = time.perf_counter()
    for lat in lattices:
        homogenize(lat)
    t_general = time.perf_counter() - t0
    cores = default_workers()
    rate = count / best
    return {
        "count": count,
        "cores": cores,
        "mean_struts": float(np.mean([t.n_struts for t in trusses])),
        "seconds": best,
        "trusses_per_s": rate,
        "per_core": rate / cores,
        "speedup_per_core_vs_paper": rate / cores / PAPER_TRUSSES_PER_CORE_SECOND,
        "general_trusses_per_s": len(sub) / t_general,
    }


def bench_specimen(cells: int = 20_000, tilings: int = 5, seed: int = 0) -> dict:
    """Unit cells per second (batched dense path) and 20 x 20 tilings per second (sparse)."""
    import numpy as np

    from .networks.network import Z_GROUPS, random_designs
    from .networks.specimen import unit_cell_properties
    from .networks.tiling_solver import specimen_properties

    rng = np.random.default_rng(seed)
    per = max(1, cells // len(Z_GROUPS))
    designs = np.concatenate([random_designs(rng, e, per) for e in Z_GROUPS.values()])
    unit_cell_properties(designs[:16])
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        unit_cell_properties(designs)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    specimen_properties(designs[:tilings], 20, 20)
    t_tile = time.perf_counter() - t0
    return {
        "cells": len(designs),
        "cells_per_s": len(designs) / best,
        "paper_cells_per_s": PAPER["pahlavani2023.fe_cells_per_s"].value,
        "tilings_20x20_per_s": tilings / t_tile,
        "cores": default_workers(),
    }


def bench_dataset(count: int = 2000, seed: int = 0, chains: int | None = None,
                  generator: str = "paper") -> dict:  # fmt: skip
    """Truss generation alone and generation + FE labelling, one process (trusses/s), for
    either generator (:mod:`trussdesign.trusses.generators`; library: 100 chains for
    ``"paper"``, 2,000 re-wiring draws for ``"authors"``, unless ``chains`` is given)."""
    from collections import Counter

    import numpy as np

    from .trusses.dataset import label
    from .trusses.generators import build_library, generate

    chains = chains or (100 if generator == "paper" else 2000)
    t0 = time.perf_counter()
    adj, off = build_library(generator, np.random.default_rng([seed, 0]), chains)
    t_lib = time.perf_counter() - t0
    t0 = time.perf_counter()
    trusses, _ = generate(generator, np.random.default_rng([seed, 1]), adj, off, count, Counter())
    t_gen = time.perf_counter() - t0
    t0 = time.perf_counter()
    label(trusses)
    t_lab = time.perf_counter() - t0
    return {
        "generator": generator,
        "count": len(trusses),
        "library": len(adj),
        "library_seconds": t_lib,
        "generate_per_s": len(trusses) / t_gen,
        "label_per_s": len(trusses) / t_lab,
        "generate_and_label_per_s": len(trusses) / (t_gen + t_lab),
    }


def bench_dataset_build(size: int = 8000, workers: int = 2, seed: int = 0,
                        generator: str = "paper", library_streams: str = "shared",
                        out=None) -> dict:  # fmt: skip
    """``trussdesign dataset build`` as a user runs it: ``size`` trusses in shards of 1,000 on
    ``workers`` processes (the default library size for ``size``), into a temporary folder or
    ``out`` (a finished build there is not rebuilt: its recorded times are read back, so a
    long build can be timed once and published). Returns the rate of the shard stage
    (generation + FE labels, trusses/s over the wall time, all workers together), the library
    stage's seconds and the whole build's."""
    import tempfile

    from .trusses.dataset import build_dataset

    with tempfile.TemporaryDirectory() as tmp:
        store = build_dataset(out or tmp, size, seed=seed, workers=workers,
                              progress=out is not None, generator=generator,
                              library_streams=library_streams)  # fmt: skip
        info = store.manifest["info"]
    shards = info["build_seconds"] - info["library_seconds"]
    return {"size": size, "workers": workers, "generator": generator,
            "library_streams": library_streams, "library_seconds": info["library_seconds"],
            "shard_seconds": shards, "build_seconds": info["build_seconds"],
            "unique": info.get("unique"), "trusses_per_s": size / shards}  # fmt: skip


def bench_deepdram(
    scale: str = "default", candidates: int = 100_000, size=(4, 4), seed: int = 0
) -> dict:
    """Seconds for ``candidates`` CVAE cells for one target, and for the 196-target sweep of
    Fig. 5b at one size with ``candidates`` per target (models trained once per scale)."""
    import numpy as np

    from .deepdram.design import heatmap_targets, sweep
    from .deepdram.training import generate
    from .pipelines import pipeline_models

    models = pipeline_models(scale, seed)
    generate(models.cvae, models.scaler, np.array([[0.03, 0.03, 0.0, 0.0]]), 1000, seed)
    t0 = time.perf_counter()
    generate(models.cvae, models.scaler, np.array([[0.03, 0.03, 0.2, 0.2]]), candidates)
    t_gen = time.perf_counter() - t0
    _, targets = heatmap_targets()
    sw = sweep(models, targets, [tuple(size)], n=candidates, seed=seed, progress=True)
    return {
        "scale": scale,
        "candidates": candidates,
        "generate_seconds": t_gen,
        "sweep_seconds": sw.seconds,
        "sweep_candidates": sw.generated,
        "sweep_distinct": sw.distinct,
        "paper_generate_seconds": PAPER["pahlavani2023.generate_1e5_seconds"].value,
        "paper_sweep_seconds": PAPER["pahlavani2023.sweep_seconds"].value,
        "cores": default_workers(),
    }


def bench_design(scale: str = "default", target: str = "maximize-E22", n_init: int = 100,
                 steps: int = 200, seed: int = 0, refine_rounds: int = 2) -> dict:  # fmt: skip
    """Seconds of one inverse design (:func:`trussdesign.vae.inverse.inverse_design`: the
    gradient search, the FE check of its 21 recorded points per path, and ``refine_rounds``
    rounds of FE-guided refinement per radius) with the scale's VAE (trained once per
    scale)."""
    from .pipelines import preset_vae
    from .vae.inverse import inverse_design

    data, model, scaler, info = preset_vae(scale, seed)
    r = inverse_design(model, scaler, data, target, info["split"]["train"], n_init=n_init,
                       steps=steps, refine_rounds=refine_rounds, seed=seed)  # fmt: skip
    evaluated = r.refinement.evaluated if r.refinement is not None else 0
    return {
        "scale": scale,
        "target": target,
        "n_init": n_init,
        "steps": steps,
        "gradient_seconds": r.seconds["gradient"],
        "path_points": int(r.search.path_fe.size),
        "fe_check_seconds": r.seconds["fe_check"],
        "refine_evaluated": evaluated,
        "refine_seconds_per_1000": 1000 * r.seconds.get("refine", 0.0) / max(evaluated, 1),
        "paper_seconds": PAPER["zheng2023.design_seconds"].value,
        "paper_cores": 30,
        "cores": default_workers(),
    }


_BUSY_SCRIPT = """
import os, sys, time
import numpy as np
from threadpoolctl import threadpool_limits
stop = time.time() + float(sys.argv[1])
a = np.random.default_rng(0).standard_normal((256, 256))
with threadpool_limits(limits=int(sys.argv[2])):
    while time.time() < stop and os.getppid() != 1:
        a = np.tanh(a @ a)
"""


class busy_core:
    """A bounded numeric load on the machine while the block runs: a separate process doing
    dense matrix products with ``threads`` BLAS threads (default 2: another user's numeric
    job, the load that made the FE collapse), for at most ``seconds``; stopped on exit.

    >>> with busy_core():          # doctest: +SKIP
    ...     bench_homogenize()
    """

    def __init__(self, seconds: float = 600.0, threads: int = 2):
        self.seconds, self.threads, self.proc = seconds, threads, None

    def __enter__(self):
        import subprocess
        import sys

        self.proc = subprocess.Popen(
            [sys.executable, "-c", _BUSY_SCRIPT, str(self.seconds), str(self.threads)]
        )
        time.sleep(0.5)  # let it start
        return self

    def __exit__(self, *exc):
        self.proc.terminate()
        self.proc.wait(timeout=10)
        return False


def bench_cli(count: int = 3000, seed: int = 1) -> dict:
    """``trussdesign homogenize`` end to end on ``count`` random octant trusses (a subprocess:
    start-up, parsing, checks, FE, JSON out) and on one truss (the start-up alone)."""
    import json
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from .trusses.generate import random_trusses

    items = [t.to_dict() for t in random_trusses(seed=seed, count=count, n_struts=(10, 60))]
    with tempfile.TemporaryDirectory() as tmp:
        out = {}
        for name, batch in (("one", items[:1]), ("many", items)):
            src = Path(tmp) / f"{name}.json"
            src.write_text(json.dumps(batch))
            cmd = [sys.executable, "-m", "trussdesign.cli", "homogenize", str(src), "-o",
                   str(Path(tmp) / "out.json")]  # fmt: skip
            best = np.inf
            for _ in range(2):
                t0 = time.perf_counter()
                subprocess.run(cmd, check=True, capture_output=True)
                best = min(best, time.perf_counter() - t0)
            out[name] = best
    return {"count": count, "startup_seconds": out["one"], "seconds": out["many"],
            "trusses_per_s": count / out["many"]}  # fmt: skip


def bench_flops(count: int = 1000, seed: int = 0) -> dict:
    """How close the octant solver gets to its FLOP bound: the Cholesky factorizations and
    solves of the 4 reduced systems per truss (``n^3/3 + 2 n^2 k`` flops for ``n`` free DOFs
    and ``k`` strain columns, counted from the trusses' actual free DOFs) at the machine's
    measured dense-matrix rate (a 1,000 x 1,000 DGEMM on all cores)."""
    import numpy as np

    from .core.homogenize import homogenize
    from .trusses.fem import _CASES, _fixed_dofs
    from .trusses.generate import random_trusses

    trusses = random_trusses(seed=seed, count=count, n_struts=(10, 60))
    flops = 0.0
    for t in trusses:
        on = (np.abs(t.positions) < 1e-12) | (np.abs(t.positions - 1) < 1e-12)
        for parity, strain in _CASES:
            n = int((~_fixed_dofs(on, parity) & t.used[:, None]).sum())
            flops += n**3 / 3 + 2 * n**2 * len(strain)
    a = np.random.default_rng(0).standard_normal((1000, 1000))
    a @ a
    t0 = time.perf_counter()
    for _ in range(5):
        a @ a
    gemm = 5 * 2e9 / (time.perf_counter() - t0)
    homogenize(trusses[:8])
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        homogenize(trusses)
        best = min(best, time.perf_counter() - t0)
    bound = gemm / (flops / count)
    rate = count / best
    return {"flops_per_truss": flops / count, "gemm_flops_per_s": gemm, "trusses_per_s": rate,
            "bound_trusses_per_s": bound, "fraction": rate / bound}  # fmt: skip


def bench_tilings(size: int = 20, count: int = 32, full: int = 4, seed: int = 0,
                  flip: str | None = None) -> dict:  # fmt: skip
    """``size`` x ``size`` tilings (convention ``flip``) per second, in one run: the batched
    strip solver
    (:class:`~trussdesign.networks.tiling_solver.TilingSolver`, what ``specimen_properties``
    and the tiling datasets use; ``count`` tilings after the size's one-off setup, timed
    apart), the same batch on the sparse kernel (``method="sparse"``), one ``specimen_test``
    per tiled network with its mirror reduction (the previous path), and the full sparse
    solve (``symmetry=False``: the path issue 20 measured, on ``full`` tilings)."""
    import numpy as np

    from .networks.network import FLIP, random_designs, tile
    from .networks.specimen import specimen_test
    from .networks.tiling_solver import TilingSolver

    flip = flip or FLIP

    rng = np.random.default_rng(seed)
    designs = random_designs(rng, 28, count)
    out = {}
    for method in ("strips", "sparse"):
        t0 = time.perf_counter()
        solver = TilingSolver(size, size, method, flip=flip)
        out[f"setup_{method}"] = time.perf_counter() - t0
        solver.properties(designs[:2])
        t0 = time.perf_counter()
        solver.properties(designs)
        out[method] = count / (time.perf_counter() - t0)
    nets = [tile(d, size, size, flip=flip) for d in designs[:full]]
    for name, sym in (("symmetric", True), ("full", False)):
        specimen_test(nets[0], symmetry=sym)
        t0 = time.perf_counter()
        for net in nets:
            specimen_test(net, symmetry=sym)
        out[name] = len(nets) / (time.perf_counter() - t0)
    return {"size": size, "flip": flip, "tilings_per_s": out["strips"],
            "sparse_kernel_per_s": out["sparse"],
            "specimen_test_per_s": out["symmetric"], "full_solve_per_s": out["full"],
            "setup_seconds": out["setup_strips"],
            "speedup": out["strips"] / out["full"]}  # fmt: skip


def bench_tiling_set(samples: int = 100, seed: int = 0, flip: str | None = None) -> dict:
    """The time of the paper's full tiling set (8,156,900 = 81,569 balanced cells x the 100
    sizes D1, D2 in {2, 4, ..., 20}; tiled by the convention ``flip``), estimated by
    sampling: ``samples`` random (cell, D1, D2)
    triples, each size equally likely as in the full set, solved as a dataset build does
    (grouped by size through ``specimen_properties``) in one process. The per-size setup of
    the solver (once per size and process, whatever the number of tilings) is timed apart and
    added once per size and core. Returns the mean seconds per tiling with its standard error
    (over sizes, weighting each sampled tiling equally), and the estimates on this machine's
    cores and per 100 cluster cores (at this machine's per-core rate; the FE runs one thread
    per process, so the estimate scales with cores)."""
    import numpy as np

    from .networks.datasets import even_sizes
    from .networks.network import FLIP, random_designs
    from .networks.tiling_solver import tiling_solver

    flip = flip or FLIP

    rng = np.random.default_rng(seed)
    sizes = even_sizes(20)
    pick = rng.integers(0, len(sizes), samples)
    designs = random_designs(rng, 28, samples)
    setup = 0.0
    seconds = np.empty(samples)
    for i in np.unique(pick):
        t0 = time.perf_counter()
        solver = tiling_solver(*sizes[i], flip=flip)
        setup += time.perf_counter() - t0
        rows = np.flatnonzero(pick == i)
        solver.properties(designs[rows[:1]])  # warm caches
        t0 = time.perf_counter()
        solver.properties(designs[rows])
        seconds[rows] = (time.perf_counter() - t0) / len(rows)
    setup_all = setup / len(np.unique(pick)) * len(sizes)  # every size once
    per_tiling = float(seconds.mean())
    total = PAPER["pahlavani2023.tilings"].value * per_tiling
    cores = default_workers()
    return {"samples": samples, "flip": flip, "seconds_per_tiling": per_tiling,
            "standard_error": float(seconds.std(ddof=1) / np.sqrt(samples)),
            "setup_seconds_all_sizes": setup_all,
            "paper_tilings": PAPER["pahlavani2023.tilings"].value, "cores": cores,
            "hours_this_machine": (total / cores + setup_all) / 3600,
            "hours_per_100_cores": (total / 100 + setup_all) / 3600}  # fmt: skip


def bench_dataset_scaling(shard: int = 1000, sizes=(10_000, 100_000, 1_000_000),
                          seed: int = 0) -> dict:  # fmt: skip
    """Cost per truss of one dataset shard (generation + FE labels) when the library has the
    size that a dataset of ``N`` trusses builds (about ``N / 5`` entries: ``N / 50`` chains
    of ~10), for each ``N`` in ``sizes``; the library is a small one repeated to that size
    (a shard's cost depends on the library's size, not its content). Also the library stage's
    rate (chains per second)."""
    import numpy as np

    from .trusses.dataset import _shard_task
    from .trusses.design_space import build_library

    t0 = time.perf_counter()
    lib = build_library(np.random.default_rng([seed, 0]), 100)
    chains_per_s = 100 / (time.perf_counter() - t0)
    adj = np.stack([t.adjacency for t in lib])
    off = np.stack([t.offsets for t in lib])
    rows = []
    for N in sizes:
        L = max(len(lib), N // 5)
        reps = -(-L // len(lib))
        A, O = np.tile(adj, (reps, 1, 1))[:L], np.tile(off, (reps, 1, 1))[:L]
        t0 = time.perf_counter()
        arrays, _ = _shard_task(0, A, O, seed, shard, N)
        dt = time.perf_counter() - t0
        rows.append({"N": N, "library": L, "ms_per_truss": 1e3 * dt / len(arrays["radius"])})
    return {"shard": shard, "library_chains_per_s": chains_per_s, "rows": rows,
            "estimate_965736_minutes_2_workers": 965_736 * rows[-1]["ms_per_truss"] / 1e3
            / min(2, default_workers()) / 60}  # fmt: skip


#: the trainings :func:`bench_training` times: label -> (recipe, width, batch)
TRAINING_CASES = {
    "VAE, ours, default width x0.5, batch 128": ("ours", 0.5, 128),
    "VAE, ours, paper width x1, batch 512": ("ours", 1.0, 512),
    "VAE, authors', paper width x1, batch 512": ("authors", 1.0, 512),
}


#: the Deep-DRAM trainings timed by :func:`bench_training`: label -> (model, batch size)
DEEPDRAM_TRAINING_CASES = {
    "Deep-DRAM forward model, batch 256": ("forward", 256),
    "Deep-DRAM CVAE (frozen forward model in the loss), batch 256": ("cvae", 256),
    "Deep-DRAM size-agnostic model, batch 256": ("size", 256),
}


def _deepdram_step(kind: str, batch: int, g, dev, implementation: str = "fused"):
    """One optimizer step's closure for a Deep-DRAM model on a synthetic batch."""
    import torch

    from .deepdram.models import CVAE, forward_model, size_agnostic_model
    from .ml.nn import kl_divergence
    from .ml.train import adam

    x = (torch.rand(batch, 42, generator=g) < 0.5).float().to(dev)
    y = torch.rand(batch, 4, generator=g).to(dev)
    if kind == "forward":
        model = forward_model().to(dev)

        def loss():
            return ((model(x) - y) ** 2).mean()
    elif kind == "size":
        model = size_agnostic_model().to(dev)
        xs = torch.cat([x, torch.rand(batch, 2, generator=g).to(dev)], dim=1)

        def loss():
            return ((model(xs) - y) ** 2).mean()
    else:
        fwd = forward_model().to(dev).requires_grad_(False)
        model = CVAE().to(dev)

        def loss():
            out = model(x, y)
            rec = torch.nn.functional.binary_cross_entropy_with_logits(out["logits"], x)
            kl = kl_divergence(out["mu"], out["logvar"]).mean()
            return rec * 42 + kl + ((fwd(torch.sigmoid(out["logits"])) - y) ** 2).sum(-1).mean()

    opt = adam(model.parameters(), 1e-4, implementation)

    def step():
        value = loss()
        opt.zero_grad()
        value.backward()
        opt.step()

    return step


def bench_training(steps: int = 30, seed: int = 0, device=None, cases=None,
                   deepdram=None, implementation: str = "fused") -> dict:  # fmt: skip
    """Training samples per second per case: the truss VAE (``cases``, default
    :data:`TRAINING_CASES`) and the Deep-DRAM models (``deepdram``, default
    :data:`DEEPDRAM_TRAINING_CASES`): ``steps`` optimizer steps (after 3 warm-up steps) on
    synthetic batches of the model's shapes (the throughput does not depend on the values),
    with the recipe's own loss (the VAE) or the training's (Deep-DRAM), and Adam's
    ``implementation`` (:func:`~trussdesign.ml.train.adam`)."""
    import torch

    from .ml.train import adam, pick_device
    from .vae.model import build_vae
    from .vae.training import VAELoss, VAEOptions, authors_loss

    dev = pick_device(device)
    g = torch.Generator().manual_seed(seed)
    out = {"device": str(dev), "steps": steps, "adam": implementation, "rows": {}}

    def timed(step, n_steps):
        for _ in range(3):
            step()
        if dev.type == "cuda":
            torch.cuda.synchronize()
        t0 = time.perf_counter()
        for _ in range(n_steps):
            step()
        if dev.type == "cuda":
            torch.cuda.synchronize()
        return time.perf_counter() - t0

    dd = DEEPDRAM_TRAINING_CASES if deepdram is None else deepdram
    for label, (kind, batch) in dd.items():
        torch.manual_seed(seed)
        dt = timed(_deepdram_step(kind, batch, g, dev, implementation), steps)
        out["rows"][label] = {"samples_per_s": steps * batch / dt, "model": kind, "batch": batch}
    for label, (recipe, width, batch) in (cases or TRAINING_CASES).items():
        opts = VAEOptions(width=width, batch_size=batch, recipe=recipe, epochs=10)
        torch.manual_seed(seed)
        model = build_vae(opts.config()).to(dev).train()
        loss = (
            VAELoss(10, seed, loss=authors_loss)
            if recipe == "authors"
            else VAELoss(10, seed, epochs=10)
        )
        opt = adam(model.parameters(), opts.lr, implementation)
        data = {"a": (torch.rand(batch, 378, generator=g) < 0.07).float(),
                "x": torch.rand(batch, 27, generator=g) - 0.5,
                "s": torch.randn(batch, 9, generator=g)}  # fmt: skip
        data = {k: v.to(dev) for k, v in data.items()}

        def step(model=model, loss=loss, opt=opt, data=data):
            value, _ = loss(model, data, 5)
            opt.zero_grad()
            value.backward()
            opt.step()

        dt = timed(step, steps)
        out["rows"][label] = {"samples_per_s": steps * batch / dt, "recipe": recipe,
                              "width": width, "batch": batch}  # fmt: skip
    return out


def bench_all(quick: bool = False) -> dict:
    """Every rate of this module, quiet and with one core busy (:class:`busy_core`)."""
    n = 600 if quick else 2000
    runs = {
        "homogenize": lambda: bench_homogenize(count=n, general=10, repeats=2),
        "cli": lambda: bench_cli(count=1000 if quick else 3000),
        "specimen": lambda: bench_specimen(cells=5000 if quick else 20_000, tilings=2),
        "tilings": lambda: bench_tilings(count=8 if quick else 32, full=2 if quick else 4),
        "dataset": lambda: bench_dataset(count=500 if quick else 2000),
        "dataset_build": lambda: bench_dataset_build(size=2000 if quick else 8000),
        "dataset_authors": lambda: bench_dataset(
            count=500 if quick else 2000, generator="authors"
        ),  # fmt: skip
        "training": lambda: bench_training(steps=5 if quick else 30, device="cpu"),
    }
    out = {"cores": default_workers(), "quiet": {}, "busy": {}}
    for name, fn in runs.items():
        out["quiet"][name] = fn()
    with busy_core():
        for name, fn in runs.items():
            out["busy"][name] = fn()
    out["flops"] = bench_flops(count=300 if quick else 1000)
    out["tiling_set"] = bench_tiling_set(samples=20 if quick else 100)
    out["dataset_scaling"] = bench_dataset_scaling(
        sizes=(10_000, 100_000) if quick else (10_000, 100_000, 1_000_000),
        shard=300 if quick else 1000,
    )
    return out


#: The goals per row of :data:`_ALL_ROWS` (by its result key): ``(text, met(r))``,
#: ``met`` taking the quiet results of a :func:`bench_all` run. Every row also has the
#: busy-machine goal :data:`BUSY_GOAL`.
GOALS = {
    "cli": (">= 1,000/s (aim 2,000/s)", lambda q: q["cli"]["trusses_per_s"] >= 1000),
    "startup": ("< 1 s", lambda q: q["cli"]["startup_seconds"] < 1.0),
    "tilings": (
        ">= 5x the full solve",
        lambda q: q["tilings"]["tilings_per_s"] >= 5 * q["tilings"]["full_solve_per_s"],
    ),
    "dataset_build": (
        ">= 2,000/s on 2 cores",
        lambda q: q["dataset_build"]["trusses_per_s"] >= 2000,
    ),
    "dataset_authors": (
        ">= 2,000/s (one process)",
        lambda q: q["dataset_authors"]["generate_and_label_per_s"] >= 2000,
    ),
}
#: throughput beside a busy core, as a fraction of the quiet throughput
BUSY_GOAL = 0.4

#: (label, result path, unit, the papers' figure, goal key) of the table printed by
#: ``bench all``
_ALL_ROWS = (
    (
        "octant homogenization (batched)",
        ("homogenize", "trusses_per_s"),
        "trusses/s",
        f"{PAPER_TRUSSES_PER_CORE_SECOND * 30:.1f}/s on 30 cores (ae108)",
        None,
    ),
    ("trussdesign homogenize, 3,000 end to end", ("cli", "trusses_per_s"), "trusses/s", "", "cli"),
    ("  of which start-up (one truss)", ("cli", "startup_seconds"), "s", "", "startup"),
    (
        "Deep-DRAM unit cells (batched)",
        ("specimen", "cells_per_s"),
        "cells/s",
        f"{PAPER['pahlavani2023.fe_cells_per_s'].value:.0f}/s (MATLAB)",
        None,
    ),
    (
        "20 x 20 tilings (batched strip solver)",
        ("tilings", "tilings_per_s"),
        "tilings/s",
        "",
        "tilings",
    ),
    (
        "  the same batch, sparse kernel",
        ("tilings", "sparse_kernel_per_s"),
        "tilings/s",
        "",
        None,
    ),
    (
        "  one specimen_test each (mirror reduction)",
        ("tilings", "specimen_test_per_s"),
        "tilings/s",
        "",
        None,
    ),
    (
        "  full solve (no symmetry, one sparse LU per load case)",
        ("tilings", "full_solve_per_s"),
        "tilings/s",
        "",
        None,
    ),
    (
        "dataset build, 8,000 trusses on 2 workers (paper's text)",
        ("dataset_build", "trusses_per_s"),
        "trusses/s",
        "",
        "dataset_build",
    ),  # fmt: skip
    (
        "  generation + FE labels, one process (paper's text)",
        ("dataset", "generate_and_label_per_s"),
        "trusses/s",
        "",
        None,
    ),  # fmt: skip
    (
        "  generation + FE labels, one process (authors' scripts)",
        ("dataset_authors", "generate_and_label_per_s"),
        "trusses/s",
        "",
        "dataset_authors",
    ),  # fmt: skip
    *(
        (
            f"training: {label} (CPU)",
            ("training", "rows", label, "samples_per_s"),
            "samples/s",
            "",
            None,
        )
        for label in (*TRAINING_CASES, *DEEPDRAM_TRAINING_CASES)
    ),  # fmt: skip
)


def _at(d: dict, path: tuple):
    """``d[path[0]][path[1]]...``, or None where a key is absent."""
    for k in path:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def all_rows(r: dict):
    """``(label, quiet, busy, busy / quiet as a rate, unit, paper, goal)`` per row of
    :data:`_ALL_ROWS` of a :func:`bench_all` result (for seconds, the ratio of the rates,
    quiet / busy). ``goal`` is ``""`` or the goal's text followed by "met" / "not met"; a row
    whose busy ratio is under :data:`BUSY_GOAL` says so there too."""
    for label, path, unit, paper, key in _ALL_ROWS:
        q, z = _at(r["quiet"], path), _at(r["busy"], path)
        if q is None or z is None:  # a result file written before the row was added
            continue
        ratio = z / q if unit != "s" else q / z
        goal = ""
        if key is not None:
            text, met = GOALS[key]
            goal = f"{text}: {'met' if met(r['quiet']) else 'not met'}"
        if ratio < BUSY_GOAL:
            goal = f"{goal}; busy / quiet under {BUSY_GOAL}".lstrip("; ")
        yield label, q, z, ratio, unit, paper, goal


def _print_all(r: dict) -> None:
    print(f"{'what':44s} {'quiet':>10s} {'busy core':>10s} {'ratio':>6s}  unit / paper / goal")
    for label, q, z, ratio, unit, paper, goal in all_rows(r):
        print(f"{label:44s} {q:10.1f} {z:10.1f} {ratio:6.2f}  {unit}  {paper}  {goal}")
    f = r["flops"]
    print(f"octant FLOP bound: {f['bound_trusses_per_s']:,.0f} trusses/s at "
          f"{f['gemm_flops_per_s'] / 1e9:.1f} GFLOP/s DGEMM ({f['flops_per_truss'] / 1e6:.2f} "
          f"MFLOP per truss); reached {100 * f['fraction']:.1f}%")  # fmt: skip
    if "tiling_set" in r:
        t = r["tiling_set"]
        print(f"paper's tiling set ({t['paper_tilings']:,}): {1e3 * t['seconds_per_tiling']:.1f} "
              f"+- {1e3 * t['standard_error']:.1f} ms per tiling (sampled over the 100 sizes): "
              f"{t['hours_this_machine']:.1f} h on {t['cores']} cores, "
              f"{t['hours_per_100_cores']:.2f} h per 100 cores")  # fmt: skip
    d = r["dataset_scaling"]
    for row in d["rows"]:
        print(f"dataset shard at N = {row['N']:>9,}: library {row['library']:>7,}, "
              f"{row['ms_per_truss']:.2f} ms per truss")  # fmt: skip
    print(
        f"library stage: {d['library_chains_per_s']:.1f} chains/s; 965,736 trusses about "
        f"{d['estimate_965736_minutes_2_workers']:.0f} min on 2 workers (shards only)"
    )


def parser() -> argparse.ArgumentParser:
    """The benchmark command line: one sub-command per rate measured."""
    ap = argparse.ArgumentParser(prog="python -m trussdesign.bench", description=__doc__)
    sub = ap.add_subparsers(dest="what", required=True)
    al = sub.add_parser("all", help="every rate, quiet and with a busy core (JSON too)")
    al.add_argument("--quick", action="store_true", help="smaller counts (a smoke test)")
    al.add_argument("--json", default=None, help="default: build/bench/all.json")
    h = sub.add_parser("homogenize", help="batched 3D truss homogenization")
    h.add_argument("--count", type=int, default=2000)
    h.add_argument("--seed", type=int, default=0)
    s = sub.add_parser("specimen", help="Deep-DRAM 2D specimen tests")
    s.add_argument("--cells", type=int, default=20_000)
    s.add_argument("--tilings", type=int, default=5)
    s.add_argument("--seed", type=int, default=0)
    d = sub.add_parser("dataset", help="truss generation and labelling (one process)")
    d.add_argument("--count", type=int, default=2000)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--generator", choices=("paper", "authors", "authors-scripts"), default="paper")
    db = sub.add_parser("dataset-build", help="a whole dataset build (published with --publish)")
    db.add_argument("--size", type=int, default=8000)
    db.add_argument("--workers", type=int, default=2)
    db.add_argument("--library-streams", choices=("shared", "per-chain"), default="shared")
    db.add_argument("--out", default=None, help="build folder (default: a temporary one)")
    db.add_argument(
        "--publish",
        action="store_true",
        help="write results/bench/dataset_build.json (the README's paper table)",
    )
    dd = sub.add_parser("deepdram", help="Deep-DRAM candidate generation and 196-target sweep")
    dd.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    dd.add_argument("--candidates", type=int, default=100_000)
    dd.add_argument("--size", type=int, nargs=2, default=(4, 4))
    dd.add_argument("--seed", type=int, default=0)
    tr = sub.add_parser("training", help="training throughput (truss VAE, Deep-DRAM), quiet "
                        "and busy")  # fmt: skip
    tr.add_argument("--steps", type=int, default=30)
    tr.add_argument("--threads", type=int, nargs="+", default=None,
                    help="torch threads to time each case at (default: torch's own)")  # fmt: skip
    tr.add_argument("--device", default=None, help="cpu, cuda, ... (default: cuda if available)")
    tr.add_argument("--adam", nargs="+", default=["fused"],
                    help="Adam implementations to time: fused (the trainings'), foreach, "
                         "for-loop (trussdesign.ml.train.adam)")  # fmt: skip
    ti = sub.add_parser("tilings", help="Deep-DRAM tilings per second under each convention, "
                        "and the paper's tiling set's time")  # fmt: skip
    ti.add_argument(
        "--flip",
        nargs="+",
        default=None,
        help="tiling conventions (trussdesign.networks.FLIPS; default: the package's FLIP)",
    )
    ti.add_argument("--size", type=int, default=20)
    ti.add_argument("--count", type=int, default=16)
    ti.add_argument("--samples", type=int, default=100, help="(cell, size) triples of the set")
    ti.add_argument("--seed", type=int, default=0)
    de = sub.add_parser("design", help="latent-space inverse design of trusses with FE checks")
    de.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    de.add_argument("--target", default="maximize-E22")
    de.add_argument("--n-init", type=int, default=100)
    de.add_argument("--steps", type=int, default=200)
    de.add_argument("--seed", type=int, default=0)
    return ap


def _run_all(args) -> None:
    import json
    from pathlib import Path

    from .io.cache import atomic_write_text
    from .paths import build_dir, results_dir

    r = bench_all(quick=args.quick)
    path = Path(args.json) if args.json else build_dir() / "bench" / "all.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(r, indent=1, default=float) + "\n")
    if not (args.json or args.quick):  # publish a full run beside the notebooks' records
        published = results_dir("bench") / "all.json"
        published.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(published, json.dumps(r, indent=1, default=float) + "\n")
    _print_all(r)
    print(f"JSON: {path}")


def _run_training(args) -> None:
    import torch

    before = torch.get_num_threads()
    for threads in args.threads or [before]:
        torch.set_num_threads(threads)
        try:
            quiet = {a: bench_training(args.steps, device=args.device, implementation=a)
                     for a in args.adam}  # fmt: skip
            with busy_core():
                busy = {a: bench_training(args.steps, device=args.device, implementation=a)
                        for a in args.adam}  # fmt: skip
        finally:
            torch.set_num_threads(before)
        first = args.adam[0]
        print(f"training on {quiet[first]['device']}, {threads} torch threads "
              f"({args.steps} steps each)")  # fmt: skip
        for label in quiet[first]["rows"]:
            for a in args.adam:
                q, b = (r[a]["rows"][label]["samples_per_s"] for r in (quiet, busy))
                ratio = q / quiet[first]["rows"][label]["samples_per_s"]
                vs = f"; {ratio:.2f}x {first}" if a != first else ""
                print(f"  {label:60s} Adam {a:8s} {q:9,.0f} samples/s quiet, {b:9,.0f} busy "
                      f"({b / q:.2f}){vs}")  # fmt: skip


def _run_tilings(args) -> None:
    from .networks.network import FLIP

    for flip in args.flip or [FLIP]:
        r = bench_tilings(args.size, args.count, full=2, seed=args.seed, flip=flip)
        t = bench_tiling_set(args.samples, args.seed, flip=flip)
        gain = r["tilings_per_s"] / r["specimen_test_per_s"]
        minutes = 1e5 * t["seconds_per_tiling"] / t["cores"] / 60
        print(f"{flip:9s} {r['size']}x{r['size']}: strips {r['tilings_per_s']:7.2f}/s, sparse "
              f"kernel {r['sparse_kernel_per_s']:6.2f}/s, specimen_test "
              f"{r['specimen_test_per_s']:6.2f}/s ({gain:.1f}x); the paper's sizes: "
              f"{1e3 * t['seconds_per_tiling']:.1f} +- {1e3 * t['standard_error']:.1f} ms per "
              f"tiling, 100,000 tilings {minutes:.0f} min on {t['cores']} cores")  # fmt: skip


def _run_design(args) -> None:
    r = bench_design(args.scale, args.target, args.n_init, args.steps, args.seed)
    print(f"{r['target']}, {r['n_init']} initial guesses, {r['steps']} Adam steps ({r['scale']})")
    print(f"gradient search     : {r['gradient_seconds']:7.1f} s on {r['cores']} cores "
          f"(paper: {r['paper_seconds']} s on {r['paper_cores']} cores)")  # fmt: skip
    print(f"FE check of the path: {r['fe_check_seconds']:7.1f} s for {r['path_points']:,} points")
    print(f"FE-guided refinement: {r['refine_seconds_per_1000']:7.1f} s per 1,000 FE checks")


def _run_deepdram(args) -> None:
    r = bench_deepdram(args.scale, args.candidates, args.size, args.seed)
    print(f"{r['candidates']:,} CVAE candidates : {r['generate_seconds']:7.1f} s (paper 5.7 s)")
    print(
        f"196-target sweep at {args.size[0]}x{args.size[1]}: {r['sweep_seconds']:7.1f} s for "
        f"{r['sweep_candidates']:,} candidates ({r['sweep_distinct']:,} distinct valid) on "
        f"{r['cores']} cores (paper 38 min on 18 cores)"
    )


def _run_dataset(args) -> None:
    r = bench_dataset(args.count, args.seed, generator=args.generator)
    print(f"{r['generator']} generator: library of {r['library']} trusses in "
          f"{r['library_seconds']:.1f} s")  # fmt: skip
    print(f"generation           : {r['generate_per_s']:8.0f} trusses/s (one process)")
    print(f"FE labelling         : {r['label_per_s']:8.0f} trusses/s (one process)")
    print(f"generation + labels  : {r['generate_and_label_per_s']:8.0f} trusses/s (one process)")


def _run_dataset_build(args) -> None:
    r = bench_dataset_build(args.size, args.workers, library_streams=args.library_streams,
                            out=args.out)  # fmt: skip
    print(f"{r['size']:,} trusses on {r['workers']} workers (library "
          f"{r['library_streams']}): library stage {r['library_seconds']:.0f} s, shards "
          f"{r['shard_seconds']:.0f} s ({r['trusses_per_s']:,.0f} trusses/s), build "
          f"{r['build_seconds']:.0f} s")  # fmt: skip
    if args.publish:
        import json

        from .io.cache import atomic_write_text
        from .paths import results_dir

        atomic_write_text(results_dir("bench") / "dataset_build.json",
                          json.dumps(r, indent=1) + "\n")  # fmt: skip


def _run_specimen(args) -> None:
    r = bench_specimen(args.cells, args.tilings, args.seed)
    print(f"unit cells (batched) : {r['cells_per_s']:10.0f} cells/s on {r['cores']} cores")
    print(f"paper (MATLAB)       : {r['paper_cells_per_s']:10.0f} cells/s")
    print(f"20 x 20 tilings      : {r['tilings_20x20_per_s']:10.2f} tilings/s")


def _run_homogenize(args) -> None:
    r = bench_homogenize(args.count, args.seed)
    print(f"{r['count']} random octant trusses (10-60 struts, mean {r['mean_struts']:.1f})")
    print(f"batched octant path : {r['trusses_per_s']:9.1f} trusses/s on {r['cores']} cores")
    print(f"                      {r['per_core']:9.1f} trusses/s per core")
    print(f"general sparse path : {r['general_trusses_per_s']:9.1f} trusses/s")
    print(f"paper (ae108)       : {PAPER_TRUSSES_PER_CORE_SECOND:9.3f} trusses/s per core")
    print(f"speed-up per core   : {r['speedup_per_core_vs_paper']:9.0f}x")
    hours = 965_736 / r["trusses_per_s"] / 3600
    print(f"965,736 trusses     : {hours:9.2f} h on this machine")


#: sub-command -> the function that runs it
_RUN = {
    "all": _run_all,
    "training": _run_training,
    "design": _run_design,
    "tilings": _run_tilings,
    "deepdram": _run_deepdram,
    "dataset": _run_dataset,
    "dataset-build": _run_dataset_build,
    "specimen": _run_specimen,
    "homogenize": _run_homogenize,
}


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    _RUN[args.what](args)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
