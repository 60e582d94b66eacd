"""Benchmarks (speed is measured here, never asserted in unit tests).

``python -m trussdesign.bench dataset [--count N]``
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

``python -m trussdesign.bench homogenize [--count N] [--seed S]``
    Times the batched octant homogenization on a fixed, seeded set of random octant trusses
    with 10-60 struts, and the general sparse path on a subset, and prints trusses per second
    and per core next to the paper's ae108 runs (965,736 trusses in 20 h on 30 cores).
"""

from __future__ import annotations

import argparse
import time

from .io.parallel import default_workers

__all__ = [
    "bench_homogenize",
    "bench_specimen",
    "bench_dataset",
    "bench_deepdram",
    "bench_design",
    "main",
    "PAPER_TRUSSES_PER_CORE_SECOND",
]

#: Zheng et al.: 965,736 trusses, 20 h, 30 cores
PAPER_TRUSSES_PER_CORE_SECOND = 965_736 / (20 * 3600 * 30)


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
    from .networks.specimen import specimen_properties, unit_cell_properties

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
        "paper_cells_per_s": 1 / 5.42e-4,
        "tilings_20x20_per_s": tilings / t_tile,
        "cores": default_workers(),
    }


def bench_dataset(count: int = 2000, seed: int = 0, chains: int = 100) -> dict:
    """Truss generation alone and generation + FE labelling, one process (trusses/s)."""
    from collections import Counter

    import numpy as np

    from .trusses.dataset import label
    from .trusses.design_space import build_library, generate

    t0 = time.perf_counter()
    library = build_library(np.random.default_rng([seed, 0]), chains)
    t_lib = time.perf_counter() - t0
    t0 = time.perf_counter()
    trusses, _ = generate(np.random.default_rng([seed, 1]), library, count, Counter())
    t_gen = time.perf_counter() - t0
    t0 = time.perf_counter()
    label(trusses)
    t_lab = time.perf_counter() - t0
    return {
        "count": len(trusses),
        "library": len(library),
        "library_seconds": t_lib,
        "generate_per_s": len(trusses) / t_gen,
        "label_per_s": len(trusses) / t_lab,
        "generate_and_label_per_s": len(trusses) / (t_gen + t_lab),
    }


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
        "paper_generate_seconds": 5.7,
        "paper_sweep_seconds": 38 * 60,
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
        "paper_seconds": 5 * 60,
        "paper_cores": 30,
        "cores": default_workers(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m trussdesign.bench", description=__doc__)
    sub = ap.add_subparsers(dest="what", required=True)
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
    dd = sub.add_parser("deepdram", help="Deep-DRAM candidate generation and 196-target sweep")
    dd.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    dd.add_argument("--candidates", type=int, default=100_000)
    dd.add_argument("--size", type=int, nargs=2, default=(4, 4))
    dd.add_argument("--seed", type=int, default=0)
    de = sub.add_parser("design", help="latent-space inverse design of trusses with FE checks")
    de.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    de.add_argument("--target", default="maximize-E22")
    de.add_argument("--n-init", type=int, default=100)
    de.add_argument("--steps", type=int, default=200)
    de.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.what == "design":
        r = bench_design(args.scale, args.target, args.n_init, args.steps, args.seed)
        print(
            f"{r['target']}, {r['n_init']} initial guesses, {r['steps']} Adam steps ({r['scale']})"
        )
        print(f"gradient search     : {r['gradient_seconds']:7.1f} s on {r['cores']} cores "
              f"(paper: {r['paper_seconds']} s on {r['paper_cores']} cores)")  # fmt: skip
        print(
            f"FE check of the path: {r['fe_check_seconds']:7.1f} s for {r['path_points']:,} points"
        )
        print(f"FE-guided refinement: {r['refine_seconds_per_1000']:7.1f} s per 1,000 FE checks")
    if args.what == "deepdram":
        r = bench_deepdram(args.scale, args.candidates, args.size, args.seed)
        print(f"{r['candidates']:,} CVAE candidates : {r['generate_seconds']:7.1f} s (paper 5.7 s)")
        print(
            f"196-target sweep at {args.size[0]}x{args.size[1]}: {r['sweep_seconds']:7.1f} s for "
            f"{r['sweep_candidates']:,} candidates ({r['sweep_distinct']:,} distinct valid) on "
            f"{r['cores']} cores (paper 38 min on 18 cores)"
        )
    if args.what == "dataset":
        r = bench_dataset(args.count, args.seed)
        print(f"library of {r['library']} trusses in {r['library_seconds']:.1f} s")
        print(f"generation           : {r['generate_per_s']:8.0f} trusses/s (one process)")
        print(f"FE labelling         : {r['label_per_s']:8.0f} trusses/s (one process)")
        print(
            f"generation + labels  : {r['generate_and_label_per_s']:8.0f} trusses/s (one process)"
        )
    if args.what == "specimen":
        r = bench_specimen(args.cells, args.tilings, args.seed)
        print(f"unit cells (batched) : {r['cells_per_s']:10.0f} cells/s on {r['cores']} cores")
        print(f"paper (MATLAB)       : {r['paper_cells_per_s']:10.0f} cells/s")
        print(f"20 x 20 tilings      : {r['tilings_20x20_per_s']:10.2f} tilings/s")
    if args.what == "homogenize":
        r = bench_homogenize(args.count, args.seed)
        print(f"{r['count']} random octant trusses (10-60 struts, mean {r['mean_struts']:.1f})")
        print(f"batched octant path : {r['trusses_per_s']:9.1f} trusses/s on {r['cores']} cores")
        print(f"                      {r['per_core']:9.1f} trusses/s per core")
        print(f"general sparse path : {r['general_trusses_per_s']:9.1f} trusses/s")
        print(f"paper (ae108)       : {PAPER_TRUSSES_PER_CORE_SECOND:9.3f} trusses/s per core")
        print(f"speed-up per core   : {r['speedup_per_core_vs_paper']:9.0f}x")
        hours = 965_736 / r["trusses_per_s"] / 3600
        print(f"965,736 trusses     : {hours:9.2f} h on this machine")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
