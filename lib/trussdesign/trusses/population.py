"""What a truss dataset contains: population statistics, extremes and how they grow with N.

Compute functions for comparing generators (notebook 02) against the numbers Zheng et al.
(2023) state for their dataset (:data:`PAPER_POPULATION`, each with where it is stated).
Conventions: ``data`` is a loaded dataset (:func:`trussdesign.trusses.dataset.load_dataset`);
Poisson's ratios in the order of :data:`trussdesign.core.elasticity.POISSON_PAIRS`
(:data:`NU21` is the column of nu21).
"""

from __future__ import annotations

import numpy as np

from ..core.elasticity import POISSON_PAIRS, is_auxetic
from ..ledger import PAPER
from .octant import MAX_STRUT_LENGTH, Truss

__all__ = [
    "PAPER_POPULATION",
    "EXTREMES",
    "NU21",
    "extremes",
    "population_summary",
    "extremes_growth",
    "SUMMARY_ROWS",
    "summary_rows",
]

#: column of nu21 in the dataset's ``nu``
NU21 = list(POISSON_PAIRS).index("nu21")

#: the paper's stated numbers about its dataset: value, and where in the paper (from the
#: results ledger, :data:`trussdesign.ledger.PAPER`, where every paper's number lives)
PAPER_POPULATION = {
    name: (PAPER[f"zheng2023.{key}"].value, PAPER[f"zheng2023.{key}"].where)
    for name, key in (("size", "dataset_size"), ("max_E22", "max_E22"), ("min_nu21", "min_nu21"),
                      ("max_KV_over_GV", "max_KV_over_GV"), ("E_min", "E_min"),
                      ("E_max", "E_max"), ("max_E33_over_sc", "max_E33_over_sc"))
}  # fmt: skip

#: the extremes the inverse design of Fig. 4 is measured against: name -> (field, column,
#: "max" or "min"); column None for the K_V/G_V ratio
EXTREMES = {
    "max_E22": ("E", 1, "max"),
    "min_nu21": ("nu", NU21, "min"),
    "max_KV_over_GV": ("KV/GV", None, "max"),
}


def _values(data: dict, name: str) -> np.ndarray:
    field, col, _ = EXTREMES[name]
    if field == "KV/GV":
        return np.asarray(data["K_V"]) / np.asarray(data["G_V"])
    return np.asarray(data[field])[:, col]


def extremes(data: dict, index=None) -> dict:
    """``{name: value}`` of :data:`EXTREMES` over the records (all, or those at ``index``)."""
    out = {}
    for name, (_, _, kind) in EXTREMES.items():
        v = _values(data, name)
        v = v if index is None else v[index]
        out[name] = float(v.max() if kind == "max" else v.min())
    return out


def population_summary(data: dict, rng: np.random.Generator, geometry_sample: int = 2000) -> dict:
    """Statistics of a dataset (the table of notebook 02 and of issue #15).

    ``geometry_sample`` records (drawn with ``rng``) are checked for struts longer than
    sqrt(3)/2 and for crossing struts (a pairwise test per truss, so a sample); with
    ``geometry_sample=0`` or without ``adjacency`` in ``data`` those two keys are left out.

    Returns
    -------
    dict of floats: ``n``, ``struts_median``, ``struts_p01``, ``struts_p99``, ``G12_median``
    (units of E_s), ``auxetic_fraction`` (any nu_ij < 0 beyond round-off,
    :func:`~trussdesign.core.elasticity.is_auxetic`), ``nu21_below_-0.2`` / ``-0.4`` /
    ``-0.6`` (counts), ``KV_over_GV_p99``, the :func:`extremes`, ``E_min`` and ``E_max`` (over
    E11, E22, E33), ``long_strut_fraction`` and ``crossing_fraction`` (of the sample).
    """
    n = len(data["stiffness"])
    s = np.asarray(data["n_struts"])
    nu = np.asarray(data["nu"])
    kg = np.asarray(data["K_V"]) / np.asarray(data["G_V"])
    E = np.asarray(data["E"])
    out = {
        "n": int(n),
        "struts_median": float(np.median(s)),
        "struts_p01": float(np.percentile(s, 1)),
        "struts_p99": float(np.percentile(s, 99)),
        "G12_median": float(np.median(np.asarray(data["G"])[:, 2])),
        "auxetic_fraction": float(is_auxetic(nu).any(axis=1).mean()),
        **{f"nu21_below_{t}": int((nu[:, NU21] < t).sum()) for t in (-0.2, -0.4, -0.6)},
        "KV_over_GV_p99": float(np.percentile(kg, 99)),
        **extremes(data),
        "E_min": float(E.min()),
        "E_max": float(E.max()),
    }
    if geometry_sample <= 0 or "adjacency" not in data:
        return out
    pick = rng.choice(n, size=min(geometry_sample, n), replace=False)
    long = cross = 0
    for k in pick:
        t = Truss(data["adjacency"][k], data["offsets"][k])
        long += bool((t.strut_lengths > MAX_STRUT_LENGTH + 1e-9).any())
        cross += bool(len(t.crossing_pairs()))
    out["long_strut_fraction"] = long / len(pick)
    out["crossing_fraction"] = cross / len(pick)
    return out


def extremes_growth(data: dict, sizes, repeats: int, rng: np.random.Generator) -> dict:
    """How the :func:`extremes` grow with the dataset size: for each size, ``repeats`` random
    subsets (without replacement, drawn with ``rng``), so that a smaller set is compared with
    the paper's at equal N.

    Returns
    -------
    dict: ``sizes`` (K,) and, per extreme name, ``{"median", "p10", "p90"}`` arrays (K,)
    over the subsets (a subset equal to the whole set has no spread).
    """
    n = len(data["stiffness"])
    sizes = np.array([int(m) for m in sizes if m <= n], dtype=np.int64)
    vals = {name: _values(data, name) for name in EXTREMES}
    out: dict = {"sizes": sizes}
    for name, (_, _, kind) in EXTREMES.items():
        f = np.max if kind == "max" else np.min
        draws = np.array(
            [
                [f(vals[name][rng.choice(n, size=m, replace=False)]) for _ in range(repeats)]
                for m in sizes
            ]  # fmt: skip
        ).reshape(len(sizes), repeats)
        out[name] = {
            "median": np.median(draws, axis=1),
            "p10": np.percentile(draws, 10, axis=1),
            "p90": np.percentile(draws, 90, axis=1),
        }
    return out


#: the rows of the generator comparison: (label, keys of :func:`population_summary`, keys of
#: :data:`PAPER_POPULATION` or None)
SUMMARY_ROWS = (
    ("trusses", ("n",), ("size",)),
    ("struts per truss, median", ("struts_median",), None),
    ("struts per truss, 1% / 99%", ("struts_p01", "struts_p99"), None),
    ("G12 / E_s, median", ("G12_median",), None),
    ("auxetic (any nu_ij < -1e-9)", ("auxetic_fraction",), None),
    (
        "nu21 < -0.2 / -0.4 / -0.6 (counts)",
        ("nu21_below_-0.2", "nu21_below_-0.4", "nu21_below_-0.6"),
        None,
    ),  # fmt: skip
    ("K_V/G_V, 99% quantile", ("KV_over_GV_p99",), None),
    ("max E22 / E_s", ("max_E22",), ("max_E22",)),
    ("min nu21", ("min_nu21",), ("min_nu21",)),
    ("max K_V/G_V", ("max_KV_over_GV",), ("max_KV_over_GV",)),
    ("E_ii / E_s range", ("E_min", "E_max"), ("E_min", "E_max")),
    ("struts longer than sqrt(3)/2 (sample)", ("long_strut_fraction",), None),
    ("crossing struts (sample)", ("crossing_fraction",), None),
)


def _fmt(v) -> str:
    if isinstance(v, int) or (isinstance(v, float) and v.is_integer() and abs(v) >= 100):
        return f"{int(v):,}"
    return f"{v:.4g}"


def summary_rows(pops: dict) -> list[tuple[str, list[str], str]]:
    """:data:`SUMMARY_ROWS` filled in: ``(label, [cell per population], paper's cell)``; a key
    a population lacks (``geometry_sample=0``) gives an empty cell."""
    out = []
    for label, keys, ref in SUMMARY_ROWS:
        cells = [
            " / ".join(_fmt(p[k]) for k in keys) if all(k in p for k in keys) else ""
            for p in pops.values()
        ]
        paper = "" if ref is None else " / ".join(_fmt(PAPER_POPULATION[k][0]) for k in ref)
        out.append((label, cells, paper))
    return out
