"""The ``trussdesign`` command line.

``trussdesign specimen IN.json [-o OUT.json]``
    Deep-DRAM specimen tests: ``{"design": [42 bits]}`` or ``{"grid": [nx, ny], "edges": ...}``,
    optional ``"tiling": [D1, D2]``, ``strain``, ``E``, ``nu``, ``t``, ``T``, ``beam``,
    ``readout`` (``"paper"``, the default, ``"paper-free"``, ``"two-edge"`` or
    ``"two-edge-all"``). OUT.json: ``E11_rel, E22_rel, nu12, nu21`` (the read-out chosen),
    ``max_von_mises_1, max_von_mises_2``, every read-out ``nu12_paper, nu21_paper,
    nu12_paper_free, nu21_paper_free, nu12_two_edge, nu21_two_edge, nu12_two_edge_all,
    nu21_two_edge_all`` and ``readout`` (null with ``error`` where a load case is undefined).

``trussdesign dataset build --size N --seed S --out DIR [--generator G]
[--scheduler tcp://host:port]``
    Generate and label the truss dataset (resumable; Dask cluster with ``--scheduler``).
``trussdesign dataset info DIR``
    Counts, rejections and parameters of a dataset folder.

``trussdesign train vae --scale S [--latent 8 32 8] [--epochs N] [--recipe R] [--device D]``
    Train (or resume, or load) the truss VAE on the scale's dataset; prints test metrics.

``trussdesign design --target maximize-E22 [--scale S] [--refine R] [--stl best.stl]``
    Latent-space inverse design (100 initial guesses, Adam), every point of the path checked by
    FE, then FE-guided refinement (``--refine 0``: the paper's gradient search only);
    ``--target match --stiffness C1111 ... C1212`` for a given stiffness vector.

``trussdesign homogenize IN.json [-o OUT.json] [--workers W] [--mirror-struts doubled]``
    Effective stiffness of the structures in IN.json (format:
    :mod:`trussdesign.trusses.structures`); inputs of 2,000 or more are split over the
    available cores (``--workers 1``: one process).
    OUT.json is a list, one entry per structure: ``C`` (6x6), ``radius``, ``E`` [E1, E2, E3],
    ``G`` [G23, G31, G12], ``nu`` [nu12, nu13, nu23, nu21, nu31, nu32], ``K_V``, ``G_V``,
    ``A_U``, ``mechanism``. Engineering constants are ``null`` for a mechanism (singular C).
    Bad input exits with status 2 and a one-line message naming the structure.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

import numpy as np

__all__ = ["main", "parser", "homogenize_records"]


def _emit(records, output) -> None:
    """Write JSON records to ``output`` atomically (one record per line), or to stdout.

    One ``json.dumps`` per record without indentation: the indenting encoder is pure Python
    and took 0.8 ms per structure (2.3 s of 3,000)."""
    text = "[\n" + ",\n".join(json.dumps(r) for r in records) + "\n]"
    if output:
        from .io.cache import atomic_write_text

        atomic_write_text(output, text + "\n")
    else:
        print(text)


#: structures per worker below which ``homogenize_records`` stays in one process
PARALLEL_MIN = 1000


def _homogenize_part(geometries, options):
    from .core.homogenize import MechanismWarning, homogenize

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MechanismWarning)
        res = homogenize(geometries, **options)
    return res.C, np.asarray(res.radius), np.asarray(res.mechanism, bool)


def _homogenize_group(geometries, options, workers):
    """``C, radius, mechanism`` of one option group: in ``workers`` forked processes (each
    one FE thread, the policy of :func:`trussdesign.core.linalg.fe_threads`) when the group
    has at least :data:`PARALLEL_MIN` structures per worker, else in this process."""
    from .io.parallel import default_workers

    workers = min(workers or default_workers(), len(geometries) // PARALLEL_MIN)
    if workers < 2:
        return _homogenize_part(geometries, options)
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    parts = np.array_split(np.arange(len(geometries)), workers)
    ctx = multiprocessing.get_context("fork")  # the children start with the modules loaded
    with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        futures = [pool.submit(_homogenize_part, [geometries[i] for i in p], options)
                   for p in parts]  # fmt: skip
        results = [f.result() for f in futures]
    return tuple(np.concatenate([r[k] for r in results]) for k in range(3))


def homogenize_records(structures, workers: int | None = None) -> list[dict]:
    """Homogenize parsed structures (grouped by options into batched calls) into JSON records;
    the engineering constants are computed for each group at once. Large groups are split
    over ``workers`` processes (default: the available cores; 1: never); the results agree
    with one process to about 1e-14 relative (each structure's solve is independent; only the
    chunks' padding, and so the summation order, changes)."""
    from .core.elasticity import engineering_constants, universal_anisotropy, voigt_moduli

    groups: dict[tuple, list[int]] = {}
    for k, s in enumerate(structures):
        groups.setdefault(tuple(sorted(s.options.items())), []).append(k)
    out: list[dict | None] = [None] * len(structures)
    for opts, idx in groups.items():
        o = dict(opts)
        options = {k: o[k] for k in ("relative_density", "E", "nu", "beam", "mirror_struts")
                   if k in o}  # fmt: skip
        C, radius, mech = _homogenize_group([structures[k].geometry for k in idx], options,
                                            workers)  # fmt: skip
        # the constants of mechanisms are reported as null: compute them on a stand-in
        Cs = np.where(mech[:, None, None], np.eye(6), C)
        ec = engineering_constants(Cs)
        A_U = universal_anisotropy(Cs)
        KV, GV = voigt_moduli(C)
        Cl, rl = C.tolist(), radius.tolist()
        El, Gl, nul = ec["E"].tolist(), ec["G"].tolist(), ec["nu"].tolist()
        AUl, KVl, GVl = A_U.tolist(), KV.tolist(), GV.tolist()
        for pos, k in enumerate(idx):
            rec = {"C": Cl[pos], "radius": rl[pos]}
            if structures[k].name is not None:
                rec = {"name": structures[k].name, **rec}
            if mech[pos]:
                rec.update(E=None, G=None, nu=None, A_U=None)
            else:
                rec.update(E=El[pos], G=Gl[pos], nu=nul[pos], A_U=AUl[pos])
            rec.update(K_V=KVl[pos], G_V=GVl[pos], mechanism=bool(mech[pos]))
            out[k] = rec
    return out


def _cmd_homogenize(args) -> int:
    from .core.lattice import LatticeError
    from .trusses.octant import Truss, TrussError
    from .trusses.structures import StructureError, load_structures

    try:
        structures = load_structures(args.input)
        if args.mirror_struts is not None:
            for s in structures:
                if s.options["mirror_struts"] != args.mirror_struts and not isinstance(
                    s.geometry, Truss
                ):
                    raise StructureError(f"--mirror-struts {args.mirror_struts} is for octant "
                                         "trusses; the input has an explicit cell")  # fmt: skip
                s.options["mirror_struts"] = args.mirror_struts
        records = homogenize_records(structures, workers=args.workers)
    except (StructureError, TrussError, LatticeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    _emit(records, args.output)
    n_mech = sum(r["mechanism"] for r in records)
    if n_mech:
        print(f"warning: {n_mech} structure(s) are mechanisms", file=sys.stderr)
    return 0


_SPECIMEN_PARAMS = ("strain", "E", "nu", "t", "T", "beam", "readout")
_SPECIMEN_KEYS = {"design", "grid", "edges", "tiling", "name", *_SPECIMEN_PARAMS}


def parse_specimen(obj, index: int = 0) -> tuple:
    """One ``trussdesign specimen`` input -> ``(Network, params, name)``; errors name it."""
    from .networks.network import SPACING, Network, design_from_edges, from_design, tile

    where = f"structure {index}"
    if not isinstance(obj, dict):
        raise ValueError(f"{where}: expected an object, got {type(obj).__name__}")
    unknown = set(obj) - _SPECIMEN_KEYS
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {sorted(unknown)}")
    params = {k: obj[k] for k in _SPECIMEN_PARAMS if k in obj}
    for k, v in params.items():
        if k not in ("beam", "readout") and (
            not isinstance(v, int | float) or isinstance(v, bool) or v <= -1
        ):
            raise ValueError(f"{where}: {k} must be a number, got {v!r}")
    tiling = obj.get("tiling", [1, 1])
    if (
        not isinstance(tiling, list)
        or len(tiling) != 2
        or not all(isinstance(v, int) and v >= 1 for v in tiling)
    ):
        raise ValueError(f"{where}: tiling must be [D1, D2] with positive integers")
    try:
        if "design" in obj:
            if {"grid", "edges"} & set(obj):
                raise ValueError("give either 'design' or 'grid'/'edges', not both")
            bits = obj["design"]
            if not isinstance(bits, list) or len(bits) != 42 or any(b not in (0, 1) for b in bits):
                raise ValueError("design must be a list of 42 bits (0/1)")
            net = tile(bits, *tiling) if tiling != [1, 1] else from_design(bits)
        elif {"grid", "edges"} <= set(obj):
            nx, ny = obj["grid"]
            edges = obj["edges"]
            if tiling != [1, 1]:
                if [nx, ny] != [4, 4]:
                    raise ValueError("tiling needs a 4x4 grid (a unit cell)")
                net = tile(design_from_edges(edges), *tiling)
            else:
                from .networks.network import node_positions

                net = Network(node_positions(nx, ny, SPACING), edges, grid=(nx, ny))
        else:
            raise ValueError("need 'design' or 'grid' and 'edges'")
    except (ValueError, TypeError) as err:
        raise ValueError(f"{where}: {err}") from None
    return net, params, obj.get("name")


def _cmd_specimen(args) -> int:
    from .networks.specimen import specimen_test

    try:
        data = json.loads(Path(args.input).read_text())
    except FileNotFoundError:
        print(f"error: {args.input}: no such file", file=sys.stderr)
        return 2
    except json.JSONDecodeError as err:
        print(f"error: {args.input}: malformed JSON ({err})", file=sys.stderr)
        return 2
    items = data if isinstance(data, list) else [data]
    records = []
    try:
        parsed = [parse_specimen(obj, k) for k, obj in enumerate(items)]
        for k, (net, params, name) in enumerate(parsed):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    rec = specimen_test(net, **params).to_record()
                except ValueError as err:  # SpecimenError, or a bad option
                    raise ValueError(f"structure {k}: {err}") from None
            records.append({"name": name, **rec} if name is not None else rec)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    _emit(records, args.output)
    return 0


def _cmd_dataset(args) -> int:
    from .io.store import StoreError
    from .trusses.dataset import build_dataset, dataset_info

    try:
        if args.action == "build":
            if args.size < 1:
                raise ValueError("--size must be positive")
            store = build_dataset(
                args.out,
                args.size,
                seed=args.seed,
                chains=args.chains,
                shard_size=args.shard_size,
                scheduler=args.scheduler,
                workers=args.workers,
                generator=args.generator,
                starting=args.starting,
                library_streams=args.library_streams,
            )
            info = store.summary()
        else:
            info = dataset_info(args.dir)
    except (StoreError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(json.dumps(info, indent=1))
    return 0


def _cmd_train(args) -> int:
    from .pipelines import cached_vae, preset_vae_options, truss_dataset
    from .presets import preset

    P = preset(args.scale)
    changes = {k: v for k, v in (("epochs", args.epochs), ("width", args.width),
               ("lambda_recon", args.lambda_recon), ("lambda_x", args.lambda_x),
               ("patience", args.patience)) if v is not None}  # fmt: skip
    try:
        options = preset_vae_options(args.scale, args.seed, latent=tuple(args.latent),
                                     recipe=args.recipe, **changes)  # fmt: skip
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    from .vae.evaluate import evaluate_vae

    data = truss_dataset(args.scale, args.seed)
    model, scaler, info = cached_vae(data, options, args.scale, device=args.device)
    ev = evaluate_vae(model, scaler, data, info["split"]["test"], n_prior=P.vae_prior_samples)
    out = {
        "run": str(info["run"]),
        "metrics": info["metrics"],
        "test": {k: v for k, v in ev.items() if not hasattr(v, "shape")},
    }
    print(json.dumps(out, indent=1))
    return 0


def _cmd_design(args) -> int:
    from .pipelines import preset_vae
    from .presets import preset
    from .trusses.export import truss_json
    from .vae.inverse import DEFAULT_LR, inverse_design, objective

    stiffness = args.stiffness
    try:
        objective(args.target, stiffness)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    data, model, scaler, info = preset_vae(args.scale, args.seed, progress=True)
    rounds = preset(args.scale).design_refine_rounds if args.refine is None else args.refine
    res = inverse_design(
        model, scaler, data, args.target, info["split"]["train"], n_init=args.n_init,
        steps=args.steps, lr=DEFAULT_LR if args.lr is None else args.lr,
        refine_rounds=rounds, seed=args.seed, target=stiffness, progress=True,
    )  # fmt: skip
    s = res.search
    summary = res.summary()
    out = {
        "target": args.target,
        "initial_best_fe": summary["initial_best_fe"],
        "training_extreme": res.training_extreme,
        "candidates": [
            {"predicted": float(p), "fe": None if np.isnan(f) else float(f)}
            for p, f in zip(s.predicted, s.fe, strict=True)
        ],
    }
    if s.best is not None:
        out["gradient_best"] = {"fe": s.best.fe, "iteration": summary["gradient_best_iteration"]}
        if res.refinement is not None:
            out["refined"] = {"fe": res.refinement.best.fe, "evaluated": res.refinement.evaluated}
        out["best"] = {"fe": res.best.fe, "structure": truss_json(res.best.truss)}
        if args.target != "match":  # the property itself (fe is the objective, maximize: -P)
            out["best"]["property"] = res.value(res.best)
            out["best"]["beyond_training_percent"] = res.beyond_percent(res.best)
        if args.stl:
            paths = res.export(Path(args.stl).with_suffix(""), n=args.tessellate)
            out["best"]["stl"] = str(paths["stl"])
    print(json.dumps(out, indent=1))
    return 0


def _cmd_deepdram(args) -> int:
    from .deepdram.design import design_tiling, fe_check, tiling_mse
    from .networks.export import network_stl
    from .networks.network import tile
    from .networks.specimen import PROPERTY_NAMES
    from .pipelines import pipeline_models

    D1, D2 = args.size
    if D1 < 1 or D2 < 1:
        print(f"error: tiling sizes must be >= 1, got {D1} x {D2}", file=sys.stderr)
        return 2
    models = pipeline_models(args.scale, args.seed, progress=True)
    try:
        r = design_tiling(models, args.target, D1, D2, n=args.candidates, seed=args.seed)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    k = min(args.fe, len(r.mse))
    fe = fe_check(r.designs[:k], D1, D2)
    out = {
        "target": dict(zip(PROPERTY_NAMES, args.target, strict=True)),
        "size": [D1, D2],
        "generated": r.generated,
        "valid": r.valid,
        "distinct": r.distinct,
        "seconds": r.seconds,
        "best": [
            {
                "design": r.designs[i].astype(int).tolist(),
                "predicted": dict(zip(PROPERTY_NAMES, r.predicted[i].tolist(), strict=True)),
                "mse_predicted": float(r.mse[i]),
                "fe": dict(zip(PROPERTY_NAMES, fe[i].tolist(), strict=True)),
                "mse_fe": float(tiling_mse(fe[i], args.target)),
            }
            for i in range(k)
        ],
    }
    if args.stl and k:
        best = int(np.argmin(tiling_mse(fe, args.target)))
        network_stl(tile(r.designs[best], D1, D2), args.stl)
        out["stl"] = {"path": args.stl, "design_rank": best}
    print(json.dumps(out, indent=1))
    return 0


def _add_homogenize(sub) -> None:
    """``trussdesign homogenize``: the effective stiffness of lattices."""
    h = sub.add_parser("homogenize", help="effective stiffness of lattices in a JSON file")
    h.add_argument("input", help="JSON file: one structure or a list")
    h.add_argument("-o", "--output", help="write JSON here instead of stdout")
    h.add_argument("--workers", type=int, default=None,
                   help="processes for large inputs (default: all cores; 1: one)")  # fmt: skip
    h.add_argument("--mirror-struts", choices=("merged", "doubled"), default=None,
                   help="octant trusses: struts in mirror planes as one beam (merged, "
                        "the default) or one per mirror image (doubled); overrides the "
                        "file's")  # fmt: skip
    h.set_defaults(func=_cmd_homogenize)


def _add_specimen(sub) -> None:
    """``trussdesign specimen``: 2D specimen tests of random networks."""
    s = sub.add_parser("specimen", help="2D specimen tests of random-network designs (Deep-DRAM)")
    s.add_argument("input", help='JSON: one or a list of {"design": [42 bits]} or grid+edges')
    s.add_argument("-o", "--output", help="write JSON here instead of stdout")
    s.set_defaults(func=_cmd_specimen)


def _add_dataset(sub) -> None:
    """``trussdesign dataset``: the truss dataset: build, info."""
    d = sub.add_parser("dataset", help="the truss design-space dataset (Zheng et al. 2023)")
    dsub = d.add_subparsers(dest="action", required=True)
    b = dsub.add_parser("build", help="generate and label trusses (resumable)")
    b.add_argument("--size", type=int, required=True, help="trusses to generate")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--out", required=True, help="dataset folder (created or resumed)")
    b.add_argument(
        "--generator",
        choices=("paper", "authors", "authors-scripts"),
        default="paper",
        help="the paper's text (default), the authors' public scripts, or those with the "
        "scripts' neighbour pick (trussdesign.trusses.generators)",
    )
    b.add_argument(
        "--starting",
        nargs="+",
        default=None,
        metavar="LATTICE",
        help="starting lattices (default: the generator's own set)",
    )
    b.add_argument(
        "--chains",
        type=int,
        default=None,
        help="library size: perturbation chains (paper) or re-wiring draws (authors)",
    )
    b.add_argument("--shard-size", type=int, default=1000)
    b.add_argument(
        "--library-streams",
        choices=("shared", "per-chain"),
        default="shared",
        help="per-chain: one random stream per perturbation chain, so the library stage runs "
        "in parallel too (a different library from the same seed; paper generator only)",
    )
    b.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    b.add_argument(
        "--scheduler",
        default=None,
        help="dask scheduler address tcp://host:port (or DASK_SCHEDULER_ADDRESS)",
    )
    i = dsub.add_parser("info", help="summary of a dataset folder")
    i.add_argument("dir")
    d.set_defaults(func=_cmd_dataset)


def _add_train(sub) -> None:
    """``trussdesign train``: training a model."""
    tr = sub.add_parser("train", help="train a model")
    tsub = tr.add_subparsers(dest="model", required=True)
    v = tsub.add_parser("vae", help="the truss VAE on the scale's dataset (cached, resumable)")
    v.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    v.add_argument("--seed", type=int, default=0)
    v.add_argument(
        "--latent", type=int, nargs=3, default=[8, 32, 8], metavar=("TOPO", "SHARED", "GEOM")
    )
    v.add_argument("--epochs", type=int, default=None, help="default: the preset's")
    v.add_argument("--width", type=float, default=None, help="default: the preset's")
    v.add_argument("--lambda-recon", type=float, default=None, help="default 1 (recipe ours)")
    v.add_argument(
        "--lambda-x",
        type=float,
        default=None,
        help="weight of the node-offset squared error (default: vae.training.LAMBDA_X)",
    )
    v.add_argument("--patience", type=int, default=None, help="early stopping (epochs)")
    v.add_argument(
        "--recipe",
        default="ours",
        choices=("ours", "authors"),
        help="ours, or the authors' public code (architecture, loss, schedule)",
    )
    v.add_argument("--device", default=None, help="cpu, cuda, ... (default: cuda if available)")
    tr.set_defaults(func=_cmd_train)


def _add_design(sub) -> None:
    """``trussdesign design``: latent-space inverse design of trusses."""
    de = sub.add_parser("design", help="latent-space inverse design of trusses, FE-verified")
    de.add_argument(
        "--target",
        required=True,
        help="maximize-E11|E22|E33, minimize-/maximize-nu12 ..., maximize-KV/GV, or match "
        "(with --stiffness)",
    )
    de.add_argument(
        "--stiffness",
        type=float,
        nargs=9,
        default=None,
        metavar="C",
        help="the 9 orthotropic components C1111 C1122 C1133 C2222 C2233 C3333 C2323 C3131 "
        "C1212 to match (units of E_s)",
    )
    de.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    de.add_argument("--seed", type=int, default=0)
    de.add_argument("--n-init", type=int, default=100)
    de.add_argument("--steps", type=int, default=200)
    de.add_argument("--lr", type=float, default=None, help="Adam step (default: DEFAULT_LR)")
    de.add_argument(
        "--refine",
        type=int,
        default=None,
        help="rounds of FE-guided refinement per radius (0: the paper's gradient search only; "
        "default: the preset's)",
    )
    de.add_argument("--stl", default=None, help="write the best design as STL here")
    de.add_argument("--tessellate", type=int, default=1, help="n x n x n unit cells in the STL")
    de.set_defaults(func=_cmd_design)


def _add_deepdram(sub) -> None:
    """``trussdesign deepdram``: Deep-DRAM inverse design of tilings."""
    dd = sub.add_parser(
        "deepdram", help="size-agnostic inverse design of random-network tilings, FE-checked"
    )
    dd.add_argument(
        "--target",
        type=float,
        nargs=4,
        required=True,
        metavar=("E11", "E22", "NU12", "NU21"),
        help="target tiling properties, moduli as E/E_b",
    )
    dd.add_argument("--size", type=int, nargs=2, default=(4, 4), metavar=("D1", "D2"))
    dd.add_argument("--scale", default="default", choices=("ci", "default", "paper"))
    dd.add_argument("--seed", type=int, default=0)
    dd.add_argument("--candidates", type=int, default=100_000, help="CVAE candidates")
    dd.add_argument("--fe", type=int, default=5, help="best candidates checked by FE")
    dd.add_argument("--stl", default=None, help="write the FE-best tiling as a 2.5D STL here")
    dd.set_defaults(func=_cmd_deepdram)


def parser() -> argparse.ArgumentParser:
    """The ``trussdesign`` command line: one sub-command per task."""
    ap = argparse.ArgumentParser(prog="trussdesign", description="Truss metamaterial design tools")
    sub = ap.add_subparsers(dest="command", required=True)
    _add_homogenize(sub)
    _add_specimen(sub)
    _add_dataset(sub)
    _add_train(sub)
    _add_design(sub)
    _add_deepdram(sub)
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        with np.errstate(all="raise"):  # a silent NaN in a command is a bug; no global change
            return args.func(args)
    except BrokenPipeError:  # the reader went away (`trussdesign ... | head`): end quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python's exit flush must not raise again
        return 0


if __name__ == "__main__":
    raise SystemExit(main())
