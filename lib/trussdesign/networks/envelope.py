"""Property envelopes of Deep-DRAM cells and tilings under each Poisson's-ratio read-out,
against the paper's published ranges (Pahlavani et al. 2023, Figs. 1b and 3b).

Readings compared (:data:`READINGS`): the FE's two read-outs (``"paper"``: one edge, its free
nodes; ``"two-edge"``) and ``"paper-corners"``, the paper's formula with the edge's corner
nodes counted in ``n_T`` (``n_R``) too. The corners belong to the gripped edges, whose
transverse displacement is zero, so counting them scales the one-edge value by ``n_free /
(n_free + 2)``: 1/2 for a 4 x 4 cell (2 free of 4 top nodes), ``(3 D - 1) / (3 D + 1)`` for a
tiling edge of D cells; it is derived here from the stored one-edge value, not a third FE.

Extremes grow with the number of specimens, and the paper's sets are far larger than ours
(6 million cells, 8,156,900 tilings), so :func:`envelope_growth` measures how the range grows
over random subsets of increasing size (median and 10-90% band over repeats): a smaller set
is judged by where its curve heads, not by its last point alone.
"""

from __future__ import annotations

import numpy as np

from .specimen import READOUTS

__all__ = ["PAPER_ENVELOPES", "READINGS", "nu_fields", "nu_values", "envelope", "envelope_growth"]

#: the readings :func:`envelope` compares
READINGS = ("paper", "paper-corners", "two-edge")

#: the paper's published ranges: E/E_b and nu over both directions, and the set sizes
PAPER_ENVELOPES = {
    "cells": {"E": (0.0, 0.25), "nu": (-1.5, 1.2), "n": 6_000_000},
    "tilings": {"E": (0.0, 0.3), "nu": (-2.0, 3.0), "n": 8_156_900},
}


def nu_fields(readout: str) -> tuple[str, str]:
    """The record fields of ``nu12``, ``nu21`` under ``readout``."""
    if readout not in READOUTS:
        raise ValueError(f"readout must be one of {READOUTS}, got {readout!r}")
    suffix = "paper" if readout == "paper" else "two_edge"
    return f"nu12_{suffix}", f"nu21_{suffix}"


def nu_values(records: dict, reading: str, index=None) -> tuple[np.ndarray, np.ndarray]:
    """``nu12``, ``nu21`` (N,) of the records under a reading of :data:`READINGS`."""
    idx = np.arange(len(records["E11_rel"])) if index is None else np.asarray(index)
    if reading != "paper-corners":
        a, b = nu_fields(reading)
        return records[a][idx], records[b][idx]
    a, b = nu_fields("paper")
    # edge nodes per cell side: 4 for a unit cell, 3 D + 1 for a tiling of D cells
    D1 = records["D1"][idx] if "D1" in records else np.ones(len(idx))
    D2 = records["D2"][idx] if "D2" in records else np.ones(len(idx))
    f12, f21 = (3 * D1 - 1) / (3 * D1 + 1), (3 * D2 - 1) / (3 * D2 + 1)
    return records[a][idx] * f12, records[b][idx] * f21


def envelope(records: dict, readout: str = "paper", index=None) -> dict:
    """Ranges and rarities of a set of specimens under one read-out.

    Parameters
    ----------
    records : dict of (N,) arrays with ``E11_rel``, ``E22_rel`` and both read-outs (and
        ``D1``, ``D2`` for tilings)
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
