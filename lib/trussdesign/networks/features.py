"""The analyses of Pahlavani et al. (2023) Figs. 6 and 7 on FE-checked designs: two designs of
similar error with low and high peak stresses, stiffness zones, per-strut probability maps and
the dominant structure of each zone, beside its most representative design.

Choices where the paper is loose (documented, tested): "similar MSE" is the middle third of a
group's designs by MSE and the "difference" between the low and the high peak is relative to
the low one (both kept beside other readings: :data:`PEAK_READINGS`); the zones are the
terciles of the mean modulus ``(E11 + E22) / 2``; the dominant structure of a zone takes its
most probable struts up to the zone's mean strut count (the paper's thresholding), which need
not be a connected network nor lie in the window; the representative design of a zone (Fig.
7e's "representative examples") is the zone's member most probable under the zone's strut
probabilities, so it is one of the confirmed designs.
"""

from __future__ import annotations

import numpy as np

from .network import N_EDGES, tile, validity
from .specimen import specimen_test

__all__ = [
    "PEAK_READINGS",
    "peak_stress_extremes",
    "peak_stress_difference",
    "peak_stress_readings",
    "stiffness_zones",
    "strut_probability",
    "dominant_structure",
    "representative_design",
    "dominant_structures",
    "zone_summaries",
]


#: readings of the paper's "X% difference between the maximum and minimum values of the von
#: Mises stresses" of two designs of "almost the same MSE" (Fig. 6): name -> (band, measure)
#: of :func:`peak_stress_difference`. The first is the package's reading: the measure as a
#: ratio, which lies about twice nearer the paper's three numbers than the relative
#: difference does (measured on notebook 10's ``default`` record:
#: :func:`trussdesign.report.peak_reading_distances`, generated into docs/deepdram.md), and
#: the band of "almost the same MSE" that the text asks for (the two bands lie about equally
#: near, so the text decides).
PEAK_READINGS = {
    "ratio, middle third": (1 / 3, "ratio"),
    "ratio, all accepted": (1.0, "ratio"),
    "relative, middle third": (1 / 3, "relative"),
    "relative, all accepted": (1.0, "relative"),
}
_MEASURES = ("relative", "ratio")


def peak_stress_extremes(mse, peaks, band: float = 1 / 3) -> tuple[int, int]:
    """Two designs of about the same error with the lowest and the highest peak stresses.

    Parameters
    ----------
    mse : (n,) error of each design (e.g. the model's MSE to the request)
    peaks : (n, 2) peak von Mises stress of each design under the two load cases
    band : float in (0, 1]
        The share of the designs, centred on the median MSE, that count as "about the same
        error" (between the ``(1 - band) / 2`` and ``(1 + band) / 2`` quantiles; 1: all of
        them). With at most three designs all of them count.

    Returns
    -------
    (low, high) indices: among those designs, the ones with the smallest and the largest
    Euclidean norm of the peak-stress pair (the paper's distance from the origin of Fig. 6b)
    """
    m = np.asarray(mse, float)
    peaks = np.asarray(peaks, float).reshape(len(m), 2)
    if len(m) == 0:
        raise ValueError("no designs to compare")
    if not 0.0 < band <= 1.0:
        raise ValueError(f"band must be a share of the designs in (0, 1], got {band}")
    if not (np.isfinite(m).all() and np.isfinite(peaks).all()):
        raise ValueError("mse and peaks must be finite")
    if len(m) > 3:
        q = (1.0 - band) / 2.0
        lo, hi = np.quantile(m, [1 / 3, 2 / 3] if band == 1 / 3 else [q, 1.0 - q])
    else:
        lo, hi = m.min(), m.max()
    idx = np.flatnonzero((m >= lo) & (m <= hi))
    dist = np.linalg.norm(peaks[idx], axis=1)
    return int(idx[np.argmin(dist)]), int(idx[np.argmax(dist)])


def peak_stress_difference(mse, peaks, band: float = 1 / 3, measure: str = "ratio") -> float:
    """The paper's peak-stress "difference" (%) of the two designs of
    :func:`peak_stress_extremes`, with norms ``s_lo <= s_hi`` of their peak pairs.

    ``measure="ratio"`` (the package's reading, :data:`PEAK_READINGS`): ``100 s_hi / s_lo``;
    ``"relative"``: ``100 (s_hi - s_lo) / s_lo`` (the two readings differ by exactly 100).
    """
    if measure not in _MEASURES:
        raise ValueError(f"measure must be one of {_MEASURES}, got {measure!r}")
    a, b = peak_stress_extremes(mse, peaks, band)
    p = np.asarray(peaks, float).reshape(len(np.asarray(mse)), 2)
    lo, hi = np.linalg.norm(p[a]), np.linalg.norm(p[b])
    if lo <= 0:
        raise ValueError("the lowest peak stress is zero: no relative difference")
    return float(100.0 * (hi / lo - (1.0 if measure == "relative" else 0.0)))


def peak_stress_readings(mse, peaks) -> dict:
    """Every reading of :data:`PEAK_READINGS` -> :func:`peak_stress_difference` (%)."""
    return {name: peak_stress_difference(mse, peaks, band, measure)
            for name, (band, measure) in PEAK_READINGS.items()}  # fmt: skip


def stiffness_zones(fe, zones: int = 3) -> np.ndarray:
    """(n,) zone 0 .. zones-1 of each design by the quantiles of its mean modulus
    ``(E11 + E22) / 2`` (``fe`` (n, 4) in the order E11, E22, nu12, nu21)."""
    E = np.asarray(fe, float)[:, :2].mean(1)
    return np.digitize(E, np.quantile(E, np.arange(1, zones) / zones))


def strut_probability(designs) -> np.ndarray:
    """(42,) fraction of the designs (n, 42) that contain each candidate strut."""
    d = np.atleast_2d(np.asarray(designs, float))
    if d.shape[1] != N_EDGES:
        raise ValueError(f"designs must have {N_EDGES} bits, got shape {d.shape}")
    return d.mean(0)


def dominant_structure(designs) -> np.ndarray:
    """(42,) uint8: the most probable struts of ``designs`` (n, 42), as many as the designs'
    mean strut count (ties broken by strut index)."""
    d = np.atleast_2d(np.asarray(designs, float))
    prob = strut_probability(d)
    k = int(round(d.sum(1).mean()))
    dom = np.zeros(N_EDGES, np.uint8)
    dom[np.argsort(-prob, kind="stable")[:k]] = 1
    return dom


def representative_design(designs) -> int:
    """Index of the design (n, 42) most probable under the designs' own strut probabilities
    (independent struts: the largest ``sum log p`` over present and ``log(1 - p)`` over absent
    struts; the first on a tie)."""
    d = np.atleast_2d(np.asarray(designs, float))
    p = np.clip(strut_probability(d), 1e-12, 1 - 1e-12)
    return int(np.argmax(d @ np.log(p) + (1 - d) @ np.log(1 - p)))


def dominant_structures(designs, fe, D1: int, D2: int, zones: int = 3, lower=None,
                        upper=None) -> list[dict]:  # fmt: skip
    """Per stiffness zone (:func:`stiffness_zones`): the designs' count, the strut
    probabilities, the dominant structure and, when it is a connected network, its
    ``D1 x D2`` tiling's FE properties, and the zone's representative design
    (:func:`representative_design`) with its FE properties from ``fe``.

    Returns
    -------
    list of ``zones`` dicts with ``designs`` (count), ``probability`` (42,), ``dominant``
    (42,) bits, ``struts``, ``valid`` and, if valid, ``E11_rel``, ``E22_rel``, ``nu12``,
    ``nu21``, ``result`` (the :class:`~trussdesign.networks.specimen.SpecimenResult`) and,
    with a window ``[lower, upper]`` (4,), ``in_window``; ``representative`` (42,) bits and
    ``representative_fe`` (4,)
    """
    designs = np.atleast_2d(np.asarray(designs))
    zone = stiffness_zones(fe, zones)
    out = []
    for z in range(zones):
        sel = designs[zone == z]
        if len(sel) == 0:
            out.append({"designs": 0, "valid": False, "struts": 0})
            continue
        dom = dominant_structure(sel)
        rep = representative_design(sel)
        entry = {
            "representative": sel[rep],
            "representative_fe": np.asarray(fe, float)[zone == z][rep],
            "designs": int(len(sel)),
            "probability": strut_probability(sel),
            "dominant": dom,
            "struts": int(dom.sum()),
            "valid": bool(validity(dom)[0]),
        }
        if lower is not None and upper is not None:
            entry["in_window"] = False
        if entry["valid"]:
            r = specimen_test(tile(dom, D1, D2))
            entry.update(E11_rel=r.E11_rel, E22_rel=r.E22_rel, nu12=r.nu12, nu21=r.nu21, result=r)
            if lower is not None and upper is not None:
                v = np.array([r.E11_rel, r.E22_rel, r.nu12, r.nu21])
                entry["in_window"] = bool(np.all((v >= lower) & (v <= upper)))
        out.append(entry)
    return out


def zone_summaries(zones) -> list[dict]:
    """The record of :func:`dominant_structures`' zones: per zone its ``struts``, ``valid``
    and, where present, ``in_window`` and the dominant structure's FE properties
    (``E11_rel``, ``E22_rel``, ``nu12``, ``nu21``), and the ``representative`` design's FE
    properties by name (an empty zone has none); arrays and FE results are left out."""
    from .specimen import PROPERTY_NAMES

    keys = ("struts", "valid", "in_window", "E11_rel", "E22_rel", "nu12", "nu21")
    out = []
    for e in zones:
        row = {k: e[k] for k in keys if k in e}
        if "representative_fe" in e:
            fe = np.asarray(e["representative_fe"], float).tolist()
            row["representative"] = dict(zip(PROPERTY_NAMES, fe, strict=True))
        out.append(row)
    return out
