"""The Deep-DRAM size-agnostic inverse design (Pahlavani et al. 2023, section 2.5, Fig. 5a).

Given target properties ``y* = (E11/E_b, E22/E_b, nu12, nu21)`` of a ``D1 x D2`` tiling:

1. the CVAE generates ``n`` candidate unit cells conditioned on ``y*`` (``z ~ N(0, I)``,
   decoded, thresholded at 0.5); invalid networks are dropped and duplicates merged;
2. the size-agnostic model predicts the properties of each candidate's ``D1 x D2`` tiling;
3. candidates are ranked by the mean squared error to the target over the four properties,
   in their natural units (moduli as ``E/E_b``), paper eq. 1;
4. the best are checked by the specimen FE (:func:`fe_check`).

**MSE convention.** The paper does not say whether its MSE (and the acceptance threshold 0.1 of
Fig. 5b) is computed on scaled or raw properties; we use raw units, where the threshold means a
root-mean-square error of 0.32 over the four properties. With moduli of order 0.03 the MSE is
then governed by the Poisson's ratios, as in the paper's heat maps, which vary with
``(nu12, nu21)`` only.

:func:`sweep` runs many targets at many sizes: candidates are generated per block of targets,
deduplicated across the block (the CVAE repeats itself a lot), predicted once per size and
scattered back to the targets, so the cost is set by the number of distinct designs.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..networks.network import (
    N_EDGES,
    Z_GROUPS,
    in_design_space,
    random_designs,
    strut_count_in_space,
    validity,
)
from ..networks.specimen import PROPERTY_NAMES
from ..networks.tiling_solver import specimen_properties
from .training import generate, predict_sizes

__all__ = [
    "DeepDRAMModels",
    "TilingDesign",
    "Sweep",
    "WindowSearch",
    "MSE_THRESHOLD",
    "TOLERANCES",
    "within_tolerance",
    "pack",
    "unpack",
    "heatmap_targets",
    "candidates",
    "random_candidates",
    "evaluate_cvae",
    "tiling_mse",
    "design_tiling",
    "sweep",
    "fe_check",
    "window_designs",
    "window_distance",
    "refine_window",
    "heatmap_sizes",
]


@dataclass
class DeepDRAMModels:
    """The trained Deep-DRAM models (:func:`trussdesign.pipelines.pipeline_models`).

    Attributes
    ----------
    forward : the unit-cell forward model; ``scaler`` its MinMax target scaler (also the
        CVAE's condition scaler)
    cvae : the conditional VAE
    forward_info, cvae_info : their training records (split, metrics, test scores)
    cells : the unit-cell dataset (``all``, ``balanced``, ``balanced_index``, ``folder``)
    size_model, size_scalers, size_info, tilings : the size-agnostic model, its (input,
        target) scalers, training record and tiling data; None for the unit-cell models alone
    forward_balanced, forward_balanced_info : the forward model trained as in the paper, on
        the balanced undersample (its own split; its target scaler is
        ``forward_balanced_info["scaler"]``), for comparison
    cvae_paper, cvae_paper_info : the CVAE trained by the paper's protocol on the balanced
        cells with ``forward_balanced`` (its split indexes the balanced cells)
    """

    forward: object
    scaler: object
    cvae: object
    forward_info: dict = field(default_factory=dict)
    cvae_info: dict = field(default_factory=dict)
    cells: dict | None = None
    size_model: object = None
    size_scalers: tuple | None = None
    size_info: dict | None = None
    tilings: dict | None = None
    forward_balanced: object = None
    forward_balanced_info: dict | None = None
    cvae_paper: object = None
    cvae_paper_info: dict | None = None


@dataclass
class TilingDesign:
    """One Deep-DRAM request at one size (:func:`design_tiling`).

    Attributes
    ----------
    designs : (U, 42) the distinct valid candidates, sorted by ``mse``
    predicted : (U, 4) their tilings' properties by the size-agnostic model
    mse : (U,) raw-unit MSE to the target (paper eq. 1)
    generated, valid, outside, distinct : candidate counts (``outside``: connected but outside
        the design space, dropped)
    seconds : wall times of ``generate`` and ``predict``
    """

    designs: np.ndarray
    predicted: np.ndarray
    mse: np.ndarray
    generated: int
    valid: int
    outside: int
    distinct: int
    seconds: dict


@dataclass
class Sweep:
    """The best design of every target at every size (:func:`sweep`, Fig. 5b).

    Attributes
    ----------
    sizes : (S, 2) the sizes; per (size, target): ``mse`` (S, T) best MSE (inf where no valid
    candidate), ``design`` (S, T, 42), ``predicted`` (S, T, 4), ``n_below`` (S, T) candidates
    with MSE < :data:`MSE_THRESHOLD`; with ``keep``: ``top_designs`` (S, T, keep, 42) and
    ``top_mse`` (S, T, keep), inf-padded; counts ``generated``, ``valid``, ``distinct``,
    ``predictions`` (model evaluations); ``seconds``
    """

    sizes: np.ndarray
    mse: np.ndarray
    design: np.ndarray
    predicted: np.ndarray
    n_below: np.ndarray
    generated: int = 0
    valid: int = 0
    outside: int = 0
    distinct: int = 0
    predictions: int = 0
    seconds: float = 0.0
    top_designs: np.ndarray | None = None
    top_mse: np.ndarray | None = None


@dataclass
class WindowSearch:
    """Designs FE-confirmed inside a property window (:func:`window_designs`).

    Attributes
    ----------
    designs : (M, 42) confirmed designs, ``fe`` (M, 4) their FE properties
    checked_designs : (C, 42) every FE-checked candidate, ``checked_fe`` (C, 4)
    candidates : distinct valid candidates; ``predicted_inside`` of them inside the window by
        the model; ``checked`` FE checks run
    """

    designs: np.ndarray
    fe: np.ndarray
    checked_designs: np.ndarray
    checked_fe: np.ndarray
    candidates: int
    predicted_inside: int
    checked: int


#: acceptance threshold of Fig. 5b (raw-unit MSE over the four properties)
MSE_THRESHOLD = 0.1
#: per-property acceptance tolerances beside the MSE (our addition; the paper accepts by MSE
#: alone, which in raw units accepts nu = (0, 0) for a target (-0.4, -0.4)): |E/E_b - E*| <=
#: 0.01/0.6 and |nu - nu*| <= 0.1, the half-widths of the paper's own Fig. 7 window
TOLERANCES = np.array([0.01 / 0.6, 0.01 / 0.6, 0.1, 0.1])
_WEIGHTS = 1 << np.arange(N_EDGES, dtype=np.int64)


def within_tolerance(props, target, tolerances=TOLERANCES) -> np.ndarray:
    """(B,) True where every one of the four properties ``props`` (B, 4) lies within
    ``tolerances`` of ``target`` (4,) or (B, 4)."""
    diff = np.abs(np.atleast_2d(props) - np.asarray(target, float))
    return (diff <= np.asarray(tolerances)).all(axis=-1)


def pack(designs) -> np.ndarray:
    """42-bit designs (B, 42) -> int64 codes (B,)."""
    return np.asarray(designs, np.int64).reshape(-1, N_EDGES) @ _WEIGHTS


def unpack(codes) -> np.ndarray:
    """int64 codes (B,) -> designs (B, 42) uint8."""
    codes = np.asarray(codes, np.int64).reshape(-1, 1)
    return ((codes >> np.arange(N_EDGES, dtype=np.int64)) & 1).astype(np.uint8)


def heatmap_targets(
    E: float = 0.03, lo: float = -1.0, hi: float = 1.6, step: float = 0.2
) -> tuple[np.ndarray, np.ndarray]:
    """The 14 x 14 targets of Fig. 5b: ``E11 = E22 = E`` and ``(nu12, nu21)`` on the grid
    ``lo, lo + step, ..., hi``.

    Returns
    -------
    nu : (K,) array, the grid values
    targets : (K*K, 4) array, row ``i * K + j`` has ``nu12 = nu[i]``, ``nu21 = nu[j]``
    """
    nu = np.round(np.arange(lo, hi + step / 2, step), 10)
    n12, n21 = np.meshgrid(nu, nu, indexing="ij")
    T = np.column_stack([np.full(n12.size, E), np.full(n12.size, E), n12.ravel(), n21.ravel()])
    return nu, T


def candidates(cvae, scaler, targets, n: int, seed: int = 0) -> tuple[np.ndarray, list, dict]:
    """Distinct valid CVAE designs for each target.

    Returns
    -------
    codes : (U,) int64, the distinct designs of all targets together (see :func:`unpack`)
    members : list of T int arrays, the indices into ``codes`` of each target's designs
    stats : dict with ``generated``, ``valid`` (connected and inside the design space),
        ``outside`` (connected, but with a strut count between or beyond the Z_g groups: dropped)
        and ``distinct`` counts (summed over targets)
    """
    designs, valid = generate(cvae, scaler, np.atleast_2d(targets), n, seed=seed)
    T = len(designs)
    per = [np.unique(pack(designs[t][valid[t]])) for t in range(T)]
    allc = np.concatenate(per) if per else np.zeros(0, np.int64)
    codes, inv = np.unique(allc, return_inverse=True)
    bounds = np.cumsum([0] + [len(p) for p in per])
    members = [inv[bounds[t] : bounds[t + 1]] for t in range(T)]
    # connected but dropped: only designs with a count outside the space need the BFS again
    flat = designs.reshape(-1, N_EDGES)
    wrong_count = ~strut_count_in_space(flat)
    outside = int(validity(flat[wrong_count]).sum()) if wrong_count.any() else 0
    stats = {
        "generated": int(T * n),
        "valid": int(valid.sum()),
        "outside": outside,
        "distinct": int(sum(len(p) for p in per)),
    }
    return codes, members, stats


def random_candidates(
    count: int, per_target: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The trivial generator the CVAE must beat: ``per_target`` random valid designs per
    target, each from a Z_g group drawn uniformly (:data:`~trussdesign.networks.Z_GROUPS`),
    uniform over the connected networks of its strut count. Same shapes as
    :func:`~trussdesign.deepdram.training.generate`: designs (count, per_target, 42) uint8 and
    valid (count, per_target) bool (all True)."""
    struts = np.asarray(list(Z_GROUPS.values()))[rng.integers(0, len(Z_GROUPS), count * per_target)]
    out = np.empty((count * per_target, N_EDGES), np.uint8)
    for e in np.unique(struts):
        rows = np.flatnonzero(struts == e)
        out[rows] = random_designs(rng, int(e), len(rows))
    return out.reshape(count, per_target, N_EDGES), np.ones((count, per_target), bool)


def evaluate_cvae(cvae, forward, scaler, targets, seed: int = 0, per_target: int = 100,
                  f1: float | None = None) -> dict:  # fmt: skip
    """The CVAE scored as the paper scores it (Results, Figs. S9c/d, S10), beside the trivial
    generator and the FE: for each target property vector, ``per_target`` generated designs
    (:func:`~trussdesign.deepdram.training.generate`), one of them (one-shot) and the best of
    all by the forward model (``best_of``); the same selection from as many random valid
    designs (:func:`random_candidates`); the best designs through the unit-cell FE.

    Returns plain values: ``valid_fraction``, ``distinct_per_target`` (median distinct valid
    designs among the ``per_target``), ``outside_design_space_fraction``,
    ``strut_count_range``, ``r2_one_shot`` and ``r2_best_of_100`` (forward-model prediction
    against the target, variance-weighted overall; None without a valid design), their
    ``_uniform`` means, ``r2_best_of_100_random``, ``r2_forward_vs_fe`` (per property),
    ``r2_target_vs_fe`` (overall), ``targets``, ``reconstruction_f1`` (``f1``, as given), and
    the arrays ``best``, ``fe`` and ``ok`` (targets with a valid design) for figures."""
    from ..ml.metrics import regression_metrics
    from ..networks.specimen import unit_cell_properties
    from .training import best_of

    targets = np.atleast_2d(np.asarray(targets, float))
    designs, valid = generate(cvae, scaler, targets, per_target, seed=seed)
    best, pred_best, mse = best_of(forward, scaler, targets, designs, valid)
    _, pred_one, mse_one = best_of(forward, scaler, targets, designs[:, :1], valid[:, :1])
    ok, ok1 = np.isfinite(mse), np.isfinite(mse_one)
    rand = random_candidates(len(targets), per_target, np.random.default_rng([seed, 8]))
    _, pred_random, _ = best_of(forward, scaler, targets, *rand)
    fe = unit_cell_properties(best[ok]) if ok.any() else {k: np.empty(0) for k in PROPERTY_NAMES}
    fe = np.column_stack([fe[k] for k in PROPERTY_NAMES])
    n_bits = designs.reshape(-1, N_EDGES).sum(1)
    distinct = [len({d.tobytes() for d, v in zip(ds, vs, strict=True) if v})
                for ds, vs in zip(designs, valid, strict=True)]  # fmt: skip

    def r2(truth, pred, key="r2_overall"):
        return regression_metrics(truth, pred)[key] if len(truth) > 1 else None

    return {
        "valid_fraction": float(valid.mean()),
        "distinct_per_target": float(np.median(distinct)),
        "outside_design_space_fraction": float(
            (validity(designs.reshape(-1, N_EDGES)) & ~valid.ravel()).mean()
        ),
        "strut_count_range": [int(n_bits.min()), int(n_bits.max())],
        "reconstruction_f1": f1,
        "r2_one_shot": r2(targets[ok1], pred_one[ok1]),
        "r2_one_shot_uniform": r2(targets[ok1], pred_one[ok1], "r2_uniform"),
        "r2_best_of_100": r2(targets[ok], pred_best[ok]),
        "r2_best_of_100_uniform": r2(targets[ok], pred_best[ok], "r2_uniform"),
        "r2_best_of_100_random": r2(targets, pred_random),
        "r2_forward_vs_fe": r2(fe, pred_best[ok], "r2"),
        "r2_target_vs_fe": r2(targets[ok], fe),
        "targets": int(len(targets)),
        "best": best,
        "fe": fe,
        "ok": ok,
    }


def tiling_mse(pred, target) -> np.ndarray:
    """Raw-unit MSE over the four properties: (B, 4), (4,) -> (B,)."""
    return ((np.asarray(pred) - np.asarray(target)) ** 2).mean(-1)


def design_tiling(
    models: DeepDRAMModels, target, D1: int, D2: int, n: int = 100_000, seed: int = 0
) -> TilingDesign:
    """Deep-DRAM inverse design of one ``D1 x D2`` tiling for ``target`` (4,).

    Parameters
    ----------
    models : DeepDRAMModels
        With the size-agnostic model (:func:`trussdesign.pipelines.pipeline_models`).
    n : int
        CVAE candidates (paper: 10^5).

    Returns
    -------
    TilingDesign
    """
    target = np.asarray(target, float).reshape(4)
    t0 = time.perf_counter()
    codes, _, stats = candidates(models.cvae, models.scaler, target[None], n, seed)
    t1 = time.perf_counter()
    if len(codes) == 0:
        raise ValueError(f"the CVAE produced no valid design for target {target.tolist()}")
    designs = unpack(codes)
    pred = predict_sizes(models.size_model, models.size_scalers, designs, D1, D2)
    mse = tiling_mse(pred, target)
    order = np.argsort(mse, kind="stable")
    t2 = time.perf_counter()
    seconds = {"generate": t1 - t0, "predict": t2 - t1}
    return TilingDesign(designs[order], pred[order], mse[order], **stats, seconds=seconds)


def sweep(
    models: DeepDRAMModels,
    targets,
    sizes,
    n: int = 100_000,
    seed: int = 0,
    block: int = 14,
    keep: int = 0,
    progress: bool = False,
) -> Sweep:
    """Best Deep-DRAM design of every target at every size (Fig. 5b).

    Parameters
    ----------
    targets : (T, 4) array
    sizes : sequence of (D1, D2)
    n : int
        CVAE candidates per target.
    block : int
        Targets generated and deduplicated together (memory ~ ``block * n`` designs).
    keep : int
        Also keep, per (size, target), the ``keep`` best designs and their MSE.

    Returns
    -------
    Sweep
    """
    targets = np.atleast_2d(np.asarray(targets, float))
    sizes = [tuple(map(int, s)) for s in sizes]
    S, T = len(sizes), len(targets)
    out = Sweep(
        sizes=np.array(sizes),
        mse=np.full((S, T), np.inf),
        design=np.zeros((S, T, N_EDGES), np.uint8),
        predicted=np.full((S, T, 4), np.nan),
        n_below=np.zeros((S, T), int),
    )
    if keep:
        out.top_designs = np.zeros((S, T, keep, N_EDGES), np.uint8)
        out.top_mse = np.full((S, T, keep), np.inf)
    t0 = time.perf_counter()
    blocks = range(0, T, block)
    if progress:
        from tqdm.auto import tqdm

        blocks = tqdm(blocks, desc="Deep-DRAM sweep", unit="block")
    for b0 in blocks:
        tb = targets[b0 : b0 + block]
        codes, members, st = candidates(models.cvae, models.scaler, tb, n, seed + b0)
        out.generated += st["generated"]
        out.valid += st["valid"]
        out.outside += st["outside"]
        out.distinct += st["distinct"]
        if len(codes) == 0:
            continue
        designs = unpack(codes)
        for si, (D1, D2) in enumerate(sizes):
            pred = predict_sizes(models.size_model, models.size_scalers, designs, D1, D2)
            out.predictions += len(designs)
            for j, mem in enumerate(members):
                if len(mem) == 0:
                    continue
                t = b0 + j
                mse = tiling_mse(pred[mem], targets[t])
                best = int(np.argmin(mse))
                out.mse[si, t] = mse[best]
                out.design[si, t] = designs[mem[best]]
                out.predicted[si, t] = pred[mem[best]]
                out.n_below[si, t] = int((mse < MSE_THRESHOLD).sum())
                if keep:
                    k = min(keep, len(mse))
                    top = np.argsort(mse, kind="stable")[:k]
                    out.top_designs[si, t, :k] = designs[mem[top]]
                    out.top_mse[si, t, :k] = mse[top]
    out.seconds = time.perf_counter() - t0
    return out


def fe_check(designs, D1: int, D2: int) -> np.ndarray:
    """FE properties of the ``D1 x D2`` tilings of ``designs`` (B, 42): (B, 4) in the order of
    :data:`~trussdesign.networks.specimen.PROPERTY_NAMES`."""
    designs = np.atleast_2d(np.asarray(designs))
    if len(designs) == 0:
        return np.zeros((0, 4))
    r = specimen_properties(designs, D1, D2)
    return np.column_stack([r[k] for k in PROPERTY_NAMES])


def heatmap_sizes(max_size: int = 20) -> dict:
    """The two size groups of Fig. 5b: ``"square"`` D1 = D2 in {2, 4, ..., max} and
    ``"slender"`` D2 = 2 with D1 in {2, 4, ..., max}."""
    r = range(2, max_size + 1, 2)
    return {"square": [(d, d) for d in r], "slender": [(d, 2) for d in r]}


def window_designs(
    models: DeepDRAMModels,
    requests,
    D1: int,
    D2: int,
    lower,
    upper,
    n: int = 100_000,
    want: int = 250,
    max_checks: int = 2000,
    seed: int = 0,
    chunk: int = 100,
) -> WindowSearch:
    """Deep-DRAM designs whose ``D1 x D2`` tilings lie in a property window *by FE*.

    The CVAE generates ``n`` candidates for each of ``requests`` (R, 4); the distinct valid
    ones are ranked by the size-agnostic model's distance to the window (zero inside it, then
    the squared distance to the window centre), and FE-checked in that order, ``chunk`` at a
    time, until ``want`` are confirmed inside ``[lower, upper]`` or ``max_checks`` were run.

    Returns
    -------
    WindowSearch
    """
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    codes, _, _ = candidates(models.cvae, models.scaler, requests, n, seed)
    none_d, none_fe = np.zeros((0, N_EDGES), np.uint8), np.zeros((0, 4))
    out = WindowSearch(none_d, none_fe, none_d, none_fe, int(len(codes)), 0, 0)
    if len(codes) == 0:
        return out
    pool = unpack(codes)
    pred = predict_sizes(models.size_model, models.size_scalers, pool, D1, D2)
    outside = (np.clip(lower - pred, 0, None) ** 2 + np.clip(pred - upper, 0, None) ** 2).sum(1)
    centre = ((pred - (lower + upper) / 2) ** 2).sum(1)
    order = np.lexsort((centre, outside))
    out.predicted_inside = int((outside == 0).sum())
    keep_d, keep_fe, all_d, all_fe = [], [], [], []
    for start in range(0, min(len(order), max_checks), chunk):
        sel = order[start : min(start + chunk, max_checks)]
        fe = fe_check(pool[sel], D1, D2)
        out.checked += len(sel)
        ok = np.all((fe >= lower) & (fe <= upper), axis=1)
        all_d.append(pool[sel])
        all_fe.append(fe)
        keep_d.append(pool[sel][ok])
        keep_fe.append(fe[ok])
        if sum(len(k) for k in keep_d) >= want:
            break
    out.designs = np.concatenate(keep_d)[:want]
    out.fe = np.concatenate(keep_fe)[:want]
    out.checked_designs, out.checked_fe = np.concatenate(all_d), np.concatenate(all_fe)
    return out


def window_distance(fe, lower, upper) -> np.ndarray:
    """(B,) how far FE properties ``fe`` (B, 4) lie outside the window ``[lower, upper]``: the
    squared excess over each bound in units of the window's half-width, summed (0 inside)."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    half = (upper - lower) / 2
    out = np.clip(lower - fe, 0, None) + np.clip(fe - upper, 0, None)
    return ((out / half) ** 2).sum(1)


def refine_window(starts, D1: int, D2: int, lower, upper, want: int = 250,
                  max_evals: int = 40_000, walkers: int = 32, moves: int = 24,
                  seed: int = 0) -> WindowSearch:  # fmt: skip
    """FE-guided search for designs whose ``D1 x D2`` tilings lie in a window, from ``starts``.

    Where the CVAE's candidates miss a narrow window (Fig. 7's double-auxetic one), walkers
    start from the ``walkers`` starting designs nearest the window by FE and move through the
    design space one strut at a time: each step tries ``moves`` neighbours (half add or remove
    a strut, half move one; only networks in the design space, :func:`in_design_space`, and
    never one already evaluated), all by FE. A walker outside the window takes its best
    neighbour when it is nearer (:func:`window_distance`); inside, a random neighbour that is
    inside too, so the confirmed designs spread; a walker stuck for three steps restarts from
    a random confirmed design (or starting design). Every neighbour found inside the window is
    kept, until ``want`` are or ``max_evals`` FE runs were spent.

    Returns
    -------
    WindowSearch
        ``designs``/``fe`` the confirmed designs in the order found; ``checked_designs`` /
        ``checked_fe`` every FE-evaluated design (starts included); ``candidates`` the
        starting designs, ``checked`` the FE runs of the search (starts not counted).
    """
    rng = np.random.default_rng(seed)
    starts = np.unique(np.atleast_2d(np.asarray(starts, np.uint8)), axis=0)
    starts = starts[in_design_space(starts)]
    if len(starts) == 0:
        raise ValueError("no starting design lies in the design space")
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    start_fe = fe_check(starts, D1, D2)
    seen = {d.tobytes(): f for d, f in zip(starts, start_fe, strict=True)}
    inside = {k: f for k, f in seen.items() if window_distance(f[None], lower, upper)[0] == 0}
    order = np.argsort(window_distance(start_fe, lower, upper), kind="stable")[:walkers]
    cur, cur_fe = starts[order].copy(), start_fe[order].copy()
    stuck = np.zeros(len(cur), int)
    evals = 0
    while len(inside) < want and evals < max_evals:
        kids, parent = _neighbours(cur, moves, rng)
        fresh = np.array([k.tobytes() not in seen for k in kids], bool)
        kids, parent = kids[fresh], parent[fresh]
        kids, first = np.unique(kids, axis=0, return_index=True)
        parent = parent[first]
        if len(kids) == 0:
            break
        kids, parent = kids[: max_evals - evals], parent[: max_evals - evals]
        fe = fe_check(kids, D1, D2)
        evals += len(kids)
        dist = window_distance(fe, lower, upper)
        for k, f in zip(kids, fe, strict=True):
            seen[k.tobytes()] = f
        for k, f in zip(kids[dist == 0], fe[dist == 0], strict=True):
            inside.setdefault(k.tobytes(), f)
        here = window_distance(cur_fe, lower, upper)
        for w in range(len(cur)):
            mine = np.flatnonzero(parent == w)
            if here[w] > 0 and len(mine) and dist[mine].min() < here[w]:
                j = mine[np.argmin(dist[mine])]
            elif here[w] == 0 and (mine_in := mine[dist[mine] == 0]).size:
                j = rng.choice(mine_in)
            else:
                stuck[w] += 1
                if stuck[w] >= 3:
                    pool = list(inside) if inside else [d.tobytes() for d in starts]
                    key = pool[rng.integers(len(pool))]
                    cur[w] = np.frombuffer(key, np.uint8)
                    cur_fe[w], stuck[w] = seen[key], 0
                continue
            cur[w], cur_fe[w], stuck[w] = kids[j], fe[j], 0
    keys = list(inside)[:want]
    designs = np.array([np.frombuffer(k, np.uint8) for k in keys]).reshape(-1, N_EDGES)
    fe_in = np.array([inside[k] for k in keys]).reshape(-1, 4)
    all_keys = list(seen)
    checked = np.array([np.frombuffer(k, np.uint8) for k in all_keys]).reshape(-1, N_EDGES)
    checked_fe = np.array([seen[k] for k in all_keys]).reshape(-1, 4)
    return WindowSearch(designs, fe_in, checked, checked_fe, int(len(starts)), 0, int(evals))


def _neighbours(designs, moves: int, rng: np.random.Generator):
    """Up to ``moves`` neighbours per design (half one strut added or removed, half one strut
    moved), in the design space; (K, 42) and the index of each one's design."""
    kids, parent = [], []
    flips = moves // 2
    for w, d in enumerate(designs):
        k = np.repeat(d[None], flips + (moves - flips), axis=0)
        k[np.arange(flips), rng.choice(N_EDGES, flips, replace=False)] ^= 1
        on, off = np.flatnonzero(d), np.flatnonzero(d == 0)
        if len(on) and len(off):
            rows = np.arange(flips, moves)
            k[rows, rng.choice(on, moves - flips)] = 0
            k[rows, rng.choice(off, moves - flips)] = 1
        kids.append(k)
        parent.append(np.full(len(k), w))
    kids, parent = np.concatenate(kids), np.concatenate(parent)
    ok = in_design_space(kids)
    return kids[ok].astype(np.uint8), parent[ok]
