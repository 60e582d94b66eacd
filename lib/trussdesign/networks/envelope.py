"""Property envelopes of Deep-DRAM cells and tilings under each Poisson's-ratio read-out,
against the paper's published ranges (Pahlavani et al. 2023, Figs. 1b and 3b).

Readings compared (:data:`READINGS`): the FE's three read-outs
(:data:`~trussdesign.networks.specimen.READOUTS`): ``"paper"``, the Methods formula over all
nodes of one edge (corners counted), ``"paper-free"``, the same over its free nodes, and
``"two-edge"``.

Other places where the paper is loose (:data:`LOOSE_PLACES`, :func:`loose_places`): whether
the coinciding boundary struts of mirrored neighbours are one strut or two, and whether the
two crossing diagonals of a grid square are joined where they cross. Each is measured by
re-testing the same specimens under the other reading.

Extremes grow with the number of specimens, and the paper's sets are far larger than ours
(6 million cells, 8,156,900 tilings), so :func:`envelope_growth` measures how the range grows
over random subsets of increasing size (median and 10-90% band over repeats): a smaller set
is judged by where its curve heads, not by its last point alone.
"""

from __future__ import annotations

import numpy as np

from ..ledger import PAPER
from .network import from_design, join_crossings, tile
from .specimen import READOUTS, RESULT_FIELDS, specimen_test

__all__ = [
    "PAPER_ENVELOPES",
    "READINGS",
    "LOOSE_PLACES",
    "nu_fields",
    "nu_values",
    "envelope",
    "envelope_growth",
    "extrapolated_range",
    "QUADRANTS",
    "quadrant_shape",
    "loose_places",
    "loose_place_effects",
]

#: the readings :func:`envelope` compares
READINGS = READOUTS

#: the paper's published ranges: E/E_b and nu over both directions, and the set sizes (from
#: the results ledger, :data:`trussdesign.ledger.PAPER`)
PAPER_ENVELOPES = {
    kind: {
        "E": PAPER[f"pahlavani2023.{kind}_E"].value,
        "nu": PAPER[f"pahlavani2023.{kind}_nu"].value,
        "n": PAPER[f"pahlavani2023.{kind}"].value,
    }
    for kind in ("cells", "tilings")
}


def nu_fields(readout: str) -> tuple[str, str]:
    """The record fields of ``nu12``, ``nu21`` under ``readout``."""
    if readout not in READOUTS:
        raise ValueError(f"readout must be one of {READOUTS}, got {readout!r}")
    suffix = readout.replace("-", "_")
    return f"nu12_{suffix}", f"nu21_{suffix}"


def nu_values(records: dict, reading: str, index=None) -> tuple[np.ndarray, np.ndarray]:
    """``nu12``, ``nu21`` (N,) of the records under a reading of :data:`READINGS`."""
    idx = np.arange(len(records["E11_rel"])) if index is None else np.asarray(index)
    a, b = nu_fields(reading)
    return records[a][idx], records[b][idx]


def envelope(records: dict, readout: str = "paper", index=None) -> dict:
    """Ranges and rarities of a set of specimens under one read-out.

    Parameters
    ----------
    records : dict of (N,) arrays with ``E11_rel``, ``E22_rel`` and the read-outs' fields
    readout : a reading of :data:`READINGS`
    index : optional subset of the records

    Returns
    -------
    dict with ``n``, ``E`` and ``nu`` (min, max over both directions), ``double_auxetic``
    (fraction with both ratios negative), ``strongly_double_auxetic`` (both below -0.3)
    """
    idx = np.arange(len(records["E11_rel"])) if index is None else np.asarray(index)
    E = np.concatenate([records["E11_rel"][idx], records["E22_rel"][idx]])
    n12, n21 = nu_values(records, readout, idx)
    nu = np.concatenate([n12, n21])
    return {
        "n": int(len(idx)),
        "E": [float(E.min()), float(E.max())],
        "nu": [float(nu.min()), float(nu.max())],
        "double_auxetic": float(((n12 < 0) & (n21 < 0)).mean()),
        "strongly_double_auxetic": float(((n12 < -0.3) & (n21 < -0.3)).mean()),
    }


#: the quadrants of the (nu12, nu21) plane: name -> (sign of nu12, sign of nu21)
QUADRANTS = {"I": (1, 1), "II": (-1, 1), "III": (-1, -1), "IV": (1, -1)}


def quadrant_shape(nu12, nu21, min_points: int = 20) -> dict:
    """How the (nu12, nu21) cloud is bounded in each quadrant (Fig. 3b's two hyperbolas).

    The paper reads its tilings' cloud as bounded by two hyperbolas, ``nu12 nu21 = c`` opening
    into the first and third quadrants and ``nu12 nu21 = -c'`` into the second and fourth: a
    cloud with arms along the axes whose edge curves inwards between them. Per quadrant, with
    ``R12``, ``R21`` the largest ``|nu12|``, ``|nu21|`` there (the arms) and ``d`` the largest
    ``min(|nu12|, |nu21|)`` (how far the cloud reaches along the diagonal): a convex cloud
    that holds both arms' tips holds the chord between them, which crosses the diagonal at
    ``R12 R21 / (R12 + R21)``, so ``inward = d (R12 + R21) / (R12 R21)`` is at least 1 for a
    convex cloud and below 1 for one whose edge curves inwards (a hyperbola's: about
    ``2 sqrt(c) / R`` for arms of length ``R``).

    Parameters
    ----------
    nu12, nu21 : (N,) arrays (one read-out)
    min_points : a quadrant with fewer points gets ``None`` for its shape

    Returns
    -------
    dict: ``product`` (min, max of ``nu12 nu21``: the two hyperbolas through the extreme
    points are ``nu12 nu21 = max`` and ``= min``) and per quadrant (:data:`QUADRANTS`) ``n``,
    ``arm_12``, ``arm_21``, ``diagonal``, ``inward`` and ``product`` (largest ``|nu12 nu21|``).
    """
    x, y = np.asarray(nu12, float).ravel(), np.asarray(nu21, float).ravel()
    if x.shape != y.shape or not len(x):
        raise ValueError(f"nu12 and nu21 must be equal, non-empty (N,) arrays; got {x.shape} "
                         f"and {y.shape}")  # fmt: skip
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError("nu12 and nu21 must be finite (a specimen without a defined ratio?)")
    p = x * y
    out = {"product": [float(p.min()), float(p.max())]}
    for name, (sx, sy) in QUADRANTS.items():
        m = (sx * x > 0) & (sy * y > 0)
        row = {"n": int(m.sum())}
        if m.sum() >= min_points:
            ax, ay = np.abs(x[m]), np.abs(y[m])
            r12, r21, d = float(ax.max()), float(ay.max()), float(np.minimum(ax, ay).max())
            row.update(arm_12=r12, arm_21=r21, diagonal=d, inward=d * (r12 + r21) / (r12 * r21),
                       product=float((ax * ay).max()))  # fmt: skip
        else:
            row.update(arm_12=None, arm_21=None, diagonal=None, inward=None, product=None)
        out[name] = row
    return out


def envelope_growth(records: dict, readout: str, sizes, rng: np.random.Generator,
                    repeats: int = 20) -> dict:  # fmt: skip
    """The nu range of random subsets of each size in ``sizes`` (drawn without replacement).

    Returns
    -------
    dict with ``sizes`` (K,) and, for ``nu_min`` and ``nu_max``, (K, 3) arrays of the 10%,
    50% and 90% quantiles over ``repeats`` subsets
    """
    n = len(records["E11_rel"])
    sizes = np.asarray([s for s in sizes if s <= n], int)
    lo, hi = np.empty((len(sizes), repeats)), np.empty((len(sizes), repeats))
    for i, s in enumerate(sizes):
        for r in range(repeats):
            e = envelope(records, readout, rng.choice(n, size=s, replace=False))
            lo[i, r], hi[i, r] = e["nu"]
    q = (10, 50, 90)
    return {"sizes": sizes, "nu_min": np.percentile(lo, q, axis=1).T,
            "nu_max": np.percentile(hi, q, axis=1).T}  # fmt: skip


def extrapolated_range(growth: dict, n: float, min_size: int = 1000) -> tuple[float, float]:
    """The nu range at ``n`` specimens, extrapolated from :func:`envelope_growth`: the median
    ``nu_min`` and ``nu_max`` fitted linearly in ``log10(size)`` over the subset sizes
    ``>= min_size`` (all sizes when fewer than two qualify), evaluated at ``log10(n)``.

    Extremes of a light-tailed distribution grow about linearly in ``log N``; the fit is a
    guide to where a smaller set is heading, not a prediction of the paper's extremes.

    Raises ``ValueError`` when ``growth`` has fewer than two distinct sizes (no line to fit).
    """
    sizes = np.asarray(growth["sizes"], float)
    if len(np.unique(sizes)) < 2:
        raise ValueError(f"extrapolating the nu range needs subsets of at least two sizes, got "
                         f"{sizes.astype(int).tolist()}")  # fmt: skip
    use = sizes >= min_size
    if use.sum() < 2:
        use = np.ones(len(sizes), bool)
    x = np.log10(sizes[use])
    out = []
    for key in ("nu_min", "nu_max"):
        y = np.asarray(growth[key], float)[use, 1]
        slope, icpt = np.polyfit(x, y, 1)
        out.append(float(slope * np.log10(n) + icpt))
    return out[0], out[1]


#: the readings of the paper's loose places compared by :func:`loose_places`:
#: ``tile`` keyword and whether crossing diagonals are joined
LOOSE_PLACES = {
    "as built": {"shared": "merge", "joints": False},
    "shared struts doubled": {"shared": "double", "joints": False},
    "crossings joined": {"shared": "merge", "joints": True},
}


def loose_places(designs, D1, D2, readout: str = "paper", progress: bool = False) -> dict:
    """The same specimens under each reading of :data:`LOOSE_PLACES` (sparse FE each).

    Parameters
    ----------
    designs : (N, 42) array of 0/1
    D1, D2 : (N,) int arrays of tiling sizes (1 for a unit cell)
    readout : the Poisson read-out of ``nu12``, ``nu21``

    Returns
    -------
    dict: variant -> {field: (N,) array} with :data:`RESULT_FIELDS`, ``D1`` and ``D2``
    """
    designs = np.atleast_2d(np.asarray(designs))
    D1, D2 = np.broadcast_to(D1, len(designs)), np.broadcast_to(D2, len(designs))
    out = {}
    for name, opts in LOOSE_PLACES.items():
        rec = {k: np.empty(len(designs)) for k in RESULT_FIELDS}
        it = range(len(designs))
        if progress:
            from tqdm.auto import tqdm

            it = tqdm(it, desc=name, unit="spec")
        for i in it:
            a, b = int(D1[i]), int(D2[i])
            net = tile(designs[i], a, b, shared=opts["shared"]) if (a, b) != (1, 1) else (
                from_design(designs[i]))  # fmt: skip
            if opts["joints"]:
                net = join_crossings(net)
            r = specimen_test(net, readout=readout)
            for k in RESULT_FIELDS:
                rec[k][i] = np.nan if getattr(r, k) is None else getattr(r, k)
        out[name] = {**rec, "D1": np.asarray(D1), "D2": np.asarray(D2)}
    return out


def loose_place_effects(results: dict, readout: str = "paper") -> dict:
    """Per variant of :func:`loose_places`: its :func:`envelope` and how far it moves each
    specimen from ``"as built"``: ``E_change`` (median of |dE|/E over both moduli),
    ``nu_change`` and ``nu_change_max`` (median and largest |d nu| over both ratios)."""
    base = results["as built"]
    E0 = np.concatenate([base["E11_rel"], base["E22_rel"]])
    n0 = np.concatenate(nu_values(base, readout))
    out = {}
    for name, r in results.items():
        E = np.concatenate([r["E11_rel"], r["E22_rel"]])
        dn = np.abs(np.concatenate(nu_values(r, readout)) - n0)
        out[name] = {
            **envelope(r, readout),
            "E_change": float(np.median(np.abs(E - E0) / E0)),
            "nu_change": float(np.median(dn)),
            "nu_change_max": float(dn.max()),
        }
    return out
