"""The Deep-DRAM studies of Figs. 5b-7 (Pahlavani et al. 2023) as library functions: the FE
check of the heat maps, the peak-stress study of the accepted designs, and the search for
FE-confirmed double-auxetic designs behind the probability maps.

Choices (documented, tested): where fewer designs are accepted (MSE < threshold) than asked
for, the study takes the best ones by MSE; the accepted designs analysed are a seeded random
sample of the accepted ones; where the double-auxetic window holds too few FE-confirmed
designs, an FE-guided search from the CVAE's checked candidates fills it
(:func:`~trussdesign.deepdram.design.refine_window`, when given a budget), and only if that
falls short too the maps are made from the FE-checked designs with the most negative
``max(nu12, nu21)`` and moduli in the window; the selection is recorded as such.

Where a size-agnostic model errs: :func:`error_by_width` splits its squared error over the
tilings' widths, :func:`within_cell_fraction` measures how much of a tiling set's variance is
the size of one cell's tiling rather than the cell.

What the paper's "overall R^2" is: :func:`metric_readings` tests every reading of R^2 and of
the MSE's units against the pairs of overall R^2 and MSE the paper states for one set of test
targets (:data:`PAPER_METRIC_PAIRS`), on targets distributed as the paper's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import ledger
from ..ml.metrics import MSE_UNITS, R2_READINGS, mse_r2_ratio_bounds, reading_admits
from ..networks.features import peak_stress_difference, peak_stress_extremes, peak_stress_readings
from ..networks.network import tile
from ..networks.specimen import PROPERTY_NAMES, specimen_test
from ..networks.tiling_solver import specimen_properties
from .design import (
    MSE_THRESHOLD,
    DeepDRAMModels,
    Sweep,
    design_tiling,
    fe_check,
    refine_window,
    tiling_mse,
    window_designs,
    within_tolerance,
)

__all__ = [
    "WIDTH_CLASSES",
    "error_by_width",
    "within_cell_fraction",
    "StressStudy",
    "stress_study",
    "FeatureDesigns",
    "double_auxetic_designs",
    "SizeDesign",
    "similar_designs",
    "heatmap_fe_check",
    "fe_check_summary",
    "fe_mse_maps",
    "request_errors",
    "describe_by_width",
    "PAPER_METRIC_PAIRS",
    "stated_interval",
    "stated_ratio",
    "metric_readings",
]


@dataclass
class StressStudy:
    """Accepted designs of one request, analysed by FE (Fig. 6).

    Attributes
    ----------
    size : (D1, D2); target : (4,) the request
    designs : (n, 42) the analysed designs, ``mse`` (n,) their model MSE
    peaks : (n, 2) peak von Mises stress per load case divided by ``stress_scale``
    fe : (n, 4) the analysed designs' FE properties; ``within`` (n,) of them within the
        per-property tolerances of the target (:data:`~trussdesign.deepdram.design.TOLERANCES`);
        :attr:`fe_accepted` counts those FE puts below the acceptance MSE
    accepted : designs with model MSE below the threshold (before sampling)
    candidates : CVAE candidates drawn for the request
    """

    size: tuple
    target: np.ndarray
    designs: np.ndarray
    mse: np.ndarray
    peaks: np.ndarray
    accepted: int
    fe: np.ndarray | None = None
    within: np.ndarray | None = None
    candidates: int = 0

    @property
    def fe_accepted(self) -> int:
        """Analysed designs that FE accepts by the paper's criterion (raw-unit MSE to the
        target below :data:`~trussdesign.deepdram.design.MSE_THRESHOLD`)."""
        return int((tiling_mse(self.fe, self.target) < MSE_THRESHOLD).sum())

    def extremes(self) -> tuple[int, int]:
        """(low, high): the designs of similar MSE with the lowest and the highest peak
        stresses (:func:`~trussdesign.networks.features.peak_stress_extremes`)."""
        return peak_stress_extremes(self.mse, self.peaks)

    def summary(self) -> dict:
        """The record of the group: sizes and counts, the two designs of :meth:`extremes`
        (their peak-pair norms and MSE), the package's ``difference_percent`` and every
        ``readings`` of :data:`~trussdesign.networks.features.PEAK_READINGS`."""
        a, b = self.extremes()
        return {
            "size": [int(x) for x in self.size],
            "accepted": int(self.accepted),
            "analysed": int(len(self.mse)),
            "candidates": int(self.candidates),
            "peak_norm_low": float(np.linalg.norm(self.peaks[a])),
            "peak_norm_high": float(np.linalg.norm(self.peaks[b])),
            "difference_percent": peak_stress_difference(self.mse, self.peaks),
            "readings": peak_stress_readings(self.mse, self.peaks),
            "mse_low": float(self.mse[a]),
            "mse_high": float(self.mse[b]),
            "fe_within_tolerance": int(self.within.sum()),
            # designs FE accepts by the paper's criterion (MSE < 0.1 in raw units)
            "fe_accepted": self.fe_accepted,
        }


def stress_study(
    models: DeepDRAMModels,
    target,
    D1: int,
    D2: int,
    count: int,
    rng: np.random.Generator,
    n: int = 100_000,
    seed: int = 0,
    stress_scale: float = 1.0,
    threshold: float = MSE_THRESHOLD,
    max_n: int | None = None,
) -> StressStudy:
    """Generate for ``target`` at ``D1 x D2`` (``n`` candidates,
    :func:`~trussdesign.deepdram.design.design_tiling`), take ``count`` of the accepted
    designs (a sample drawn with ``rng``; the best ``count`` by MSE when fewer are accepted)
    and FE-analyse their tilings.

    With ``max_n`` above ``n``, a request that accepts fewer than ``count`` designs of ``n``
    candidates is generated again with more candidates (in proportion to the shortfall, at
    most ``max_n``), as the paper takes the first 1,000 designs with MSE below 0.1.
    """
    target = np.asarray(target, float)
    r = design_tiling(models, target, D1, D2, n=n, seed=seed)
    ok = np.flatnonzero(r.mse < threshold)
    if max_n is not None and max_n > n and len(ok) < count:
        n = int(min(max_n, np.ceil(1.25 * n * count / max(len(ok), 1))))
        r = design_tiling(models, target, D1, D2, n=n, seed=seed)
        ok = np.flatnonzero(r.mse < threshold)
    pool = ok if len(ok) >= count else np.arange(min(count, len(r.mse)))
    pick = np.sort(rng.choice(pool, size=min(count, len(pool)), replace=False))
    fe = specimen_properties(r.designs[pick], D1, D2)
    peaks = np.column_stack([fe["max_von_mises_1"], fe["max_von_mises_2"]]) / stress_scale
    props = np.column_stack([fe[k] for k in PROPERTY_NAMES])
    return StressStudy((D1, D2), target, r.designs[pick], r.mse[pick], peaks, len(ok), props,
                       within_tolerance(props, target), n)  # fmt: skip


@dataclass
class FeatureDesigns:
    """FE-checked designs of a property window (Fig. 7).

    Attributes
    ----------
    designs : (m, 42), fe : (m, 4) their FE properties
    selection : ``"window"`` (confirmed inside the window by the CVAE's candidates alone),
        ``"window (CVAE + FE-guided search)"`` or ``"most double-auxetic found"``
    candidates, predicted_inside, checked, confirmed : the counts of the search (``checked``
        the FE checks of the CVAE's candidates, ``confirmed`` all designs inside the window)
    confirmed_by_cvae : of the confirmed designs, those that were CVAE candidates
    refine_checks : FE runs of the guided search (0 when it did not run)
    """

    designs: np.ndarray
    fe: np.ndarray
    selection: str
    candidates: int
    predicted_inside: int
    checked: int
    confirmed: int
    confirmed_by_cvae: int = 0
    refine_checks: int = 0

    def summary(self) -> dict:
        """The record of the search: its counts, the ``selection``, the designs ``used`` and,
        over them, the range of ``max(nu12, nu21)`` (``max_nu_range``, None without designs)
        and how many are double-auxetic by FE (``double_auxetic_used``)."""
        nu_hi = self.fe[:, 2:].max(1) if len(self.fe) else np.zeros(0)
        return {
            "candidates": self.candidates,
            "predicted_inside": self.predicted_inside,
            "checked": self.checked,
            "confirmed_in_window": self.confirmed,
            "confirmed_by_cvae": self.confirmed_by_cvae,
            "refine_checks": self.refine_checks,
            "selection": self.selection,
            "used": int(len(self.designs)),
            "max_nu_range": [float(nu_hi.min()), float(nu_hi.max())] if len(nu_hi) else None,
            "double_auxetic_used": int((nu_hi < 0).sum()),
        }


def double_auxetic_designs(models: DeepDRAMModels, requests, D1: int, D2: int, lower, upper,
                           want: int, n: int = 100_000, max_checks: int | None = None,
                           seed: int = 0, min_confirmed: int = 30,
                           refine_evals: int = 0) -> FeatureDesigns:  # fmt: skip
    """Designs whose ``D1 x D2`` tilings lie in the window ``[lower, upper]`` by FE
    (:func:`~trussdesign.deepdram.design.window_designs`, at most ``max_checks`` FE checks,
    default ``8 * want``). When fewer than ``want`` are confirmed and ``refine_evals`` > 0,
    an FE-guided search (:func:`~trussdesign.deepdram.design.refine_window`, at most
    ``refine_evals`` FE runs) starts from the CVAE's FE-checked candidates nearest the window
    and adds the designs it confirms. When fewer than ``min(min_confirmed, want)`` are
    confirmed after that, the ``want`` FE-checked designs with moduli inside the window and
    the most negative ``max(nu12, nu21)`` instead."""
    max_checks = 8 * want if max_checks is None else max_checks
    w = window_designs(models, requests, D1, D2, lower, upper, n=n, want=want,
                       max_checks=max_checks, seed=seed)  # fmt: skip
    counts = dict(candidates=w.candidates, predicted_inside=w.predicted_inside,
                  checked=w.checked, confirmed=int(len(w.designs)),
                  confirmed_by_cvae=int(len(w.designs)))  # fmt: skip
    if len(w.designs) >= want or (refine_evals <= 0 and len(w.designs) >= min(min_confirmed, want)):
        return FeatureDesigns(w.designs, w.fe, "window", **counts)
    if refine_evals > 0 and len(w.checked_designs):
        # as many walkers (at most 32) as leave each about 20 steps of 24 moves in the budget:
        # a small budget spread over 32 walkers ends before any has walked far
        walkers = int(np.clip(refine_evals // (24 * 20), 4, 32))
        r = refine_window(w.checked_designs, D1, D2, lower, upper, want=want,
                          max_evals=refine_evals, walkers=walkers, seed=seed)  # fmt: skip
        designs = np.concatenate([w.designs, r.designs])
        fe_all = np.concatenate([w.fe, r.fe])
        _, first = np.unique(designs, axis=0, return_index=True)
        first = np.sort(first)[:want]
        counts.update(confirmed=int(len(first)), refine_checks=r.checked)
        if len(first) >= min(min_confirmed, want):
            return FeatureDesigns(designs[first], fe_all[first],
                                  "window (CVAE + FE-guided search)", **counts)  # fmt: skip
        w.checked_designs = np.concatenate([w.checked_designs, r.checked_designs])
        w.checked_fe = np.concatenate([w.checked_fe, r.checked_fe])
    fe = w.checked_fe
    lo, hi = np.asarray(lower, float), np.asarray(upper, float)
    soft = np.flatnonzero((fe[:, :2] > lo[:2]).all(1) & (fe[:, :2] < hi[:2]).all(1))
    best = soft[np.argsort(fe[soft, 2:].max(1), kind="stable")[:want]]
    return FeatureDesigns(w.checked_designs[best], fe[best], "most double-auxetic found",
                          **counts)  # fmt: skip


def fe_mse_maps(sweep: Sweep, targets, progress: bool = False) -> np.ndarray:
    """The FE counterpart of the heat maps (Fig. 5b): the best design of every target at
    every size of a :func:`~trussdesign.deepdram.design.sweep` tiled and homogenized by FE,
    and its MSE against the target in the same raw units as the model's.

    Returns
    -------
    (S, T) array, FE MSE of ``sweep.design[s, t]`` against ``targets[t]``; inf where the
    sweep has no valid candidate. The region accepted by FE is ``<= MSE_THRESHOLD``.
    """
    from tqdm.auto import tqdm

    targets = np.atleast_2d(np.asarray(targets, float))
    out = np.full(sweep.mse.shape, np.inf)
    for si, (D1, D2) in enumerate(tqdm(sweep.sizes, desc="FE of the heat maps",
                                       disable=not progress)):  # fmt: skip
        ok = np.flatnonzero(np.isfinite(sweep.mse[si]))
        out[si, ok] = tiling_mse(fe_check(sweep.design[si, ok], int(D1), int(D2)), targets[ok])
    return out


@dataclass
class SizeDesign:
    """One design of :func:`similar_designs` (Fig. 4b): at ``size`` (D1, D2), ``design`` (42,)
    the first FE-confirmed design not shown at an earlier size, ``result`` its tested
    ``D1 x D2`` specimen (:class:`~trussdesign.networks.specimen.SpecimenResult`), both None
    when ``checked`` FE checks found none."""

    size: tuple[int, int]
    design: np.ndarray | None
    result: object | None
    checked: int

    def record(self) -> dict:
        """The entry notebook 10 records: FE checks, whether a design was found, and its
        specimen's properties."""
        out = {"checked": int(self.checked), "found": self.design is not None}
        if self.result is not None:
            out.update({k: float(getattr(self.result, k)) for k in PROPERTY_NAMES})
        return out


def similar_designs(models: DeepDRAMModels, requests, sizes, lower, upper, n: int = 100_000,
                    max_checks: int = 2000, seed: int = 0) -> list[SizeDesign]:  # fmt: skip
    """Different designs with similar properties at different sizes (Fig. 4b): per size of
    ``sizes`` in order, Deep-DRAM candidates for ``requests`` (R, 4) ranked by the
    size-agnostic model and FE-checked (:func:`~trussdesign.deepdram.design.window_designs`,
    at most ``max_checks``) until the window ``[lower, upper]`` holds, by FE, a design not
    shown at an earlier size; that design's specimen is tested.

    Returns
    -------
    list of SizeDesign, one per size
    """
    out, shown = [], set()
    for D1, D2 in sizes:
        w = window_designs(models, requests, D1, D2, lower, upper, n=n, want=len(shown) + 1,
                           max_checks=max_checks, seed=seed)  # fmt: skip
        new = [d for d in w.designs if d.tobytes() not in shown]
        design = new[0] if new else None
        result = None
        if design is not None:
            shown.add(design.tobytes())
            result = specimen_test(tile(design, D1, D2))
        out.append(SizeDesign((int(D1), int(D2)), design, result, int(w.checked)))
    return out


def heatmap_fe_check(sweep: Sweep, targets, per_size: int, rng: np.random.Generator,
                     threshold: float = MSE_THRESHOLD) -> np.ndarray:  # fmt: skip
    """FE check of the accepted cells of a :func:`~trussdesign.deepdram.design.sweep`: at every
    size, up to ``per_size`` accepted targets (model MSE <= ``threshold``, drawn with ``rng``)
    have their best design's tiling homogenized by FE.

    Returns
    -------
    (K, 6) array of rows ``(D1, D2, target index, model MSE, FE MSE, FE within the
    per-property tolerances (1/0))``
    """
    targets = np.atleast_2d(np.asarray(targets, float))
    rows = []
    for si, (D1, D2) in enumerate(sweep.sizes):
        ok = np.flatnonzero(sweep.mse[si] <= threshold)
        if not len(ok):
            continue
        pick = rng.choice(ok, size=min(per_size, len(ok)), replace=False)
        fe = fe_check(sweep.design[si, pick], int(D1), int(D2))
        ok = within_tolerance(fe, targets[pick])
        for j, t in enumerate(pick):
            mse_fe = float(tiling_mse(fe[j], targets[t]))
            rows.append((D1, D2, t, sweep.mse[si, t], mse_fe, float(ok[j])))
    return np.array(rows, float).reshape(-1, 6)


def fe_check_summary(rows, threshold: float = MSE_THRESHOLD) -> dict:
    """The record of :func:`heatmap_fe_check`'s rows: ``n`` checked, the median model and FE
    MSE, the fraction FE accepts (FE MSE <= ``threshold``) and the fraction within the
    per-property tolerances (all None without rows)."""
    rows = np.asarray(rows, float).reshape(-1, 6)
    have = len(rows) > 0
    return {
        "n": int(len(rows)),
        "median_mse_model": float(np.median(rows[:, 3])) if have else None,
        "median_mse_fe": float(np.median(rows[:, 4])) if have else None,
        "fe_accepted_fraction": float((rows[:, 4] <= threshold).mean()) if have else None,
        "fe_within_tolerance_fraction": float(rows[:, 5].mean()) if have else None,
    }


#: the classes of a tiling's width min(D1, D2) that :func:`error_by_width` reports, as
#: (label, smallest, largest) in cells
WIDTH_CLASSES = (("2", 2, 2), ("4", 4, 4), ("6-8", 6, 8), ("10+", 10, np.inf))


def error_by_width(y, yhat, D1, D2, classes=WIDTH_CLASSES) -> list[dict]:
    """Where a tiling predictor's error lies across the tilings' widths ``min(D1, D2)``.

    Parameters
    ----------
    y, yhat : (n, k) arrays
        True and predicted properties (any units; shares are per column).
    D1, D2 : (n,) ints
        The tilings' sizes in cells.
    classes : sequence of (label, smallest, largest)
        Width classes (closed intervals); :data:`WIDTH_CLASSES` by default.

    Returns
    -------
    list of dict
        Per class: ``width`` (its label), ``n``, ``fraction`` (of the n tilings),
        ``sse_share`` (k,) (its share of each column's summed squared error; the shares of
        classes covering every tiling sum to 1) and ``rms`` (k,) (root mean squared error
        within the class; None where the class is empty).
    """
    y, yhat = np.atleast_2d(np.asarray(y, float)), np.atleast_2d(np.asarray(yhat, float))
    if y.shape != yhat.shape:
        raise ValueError(f"y and yhat differ in shape: {y.shape} vs {yhat.shape}")
    w = np.minimum(np.asarray(D1), np.asarray(D2))
    if w.shape != (len(y),):
        raise ValueError(f"D1 and D2 must hold one size per row of y ({len(y)}), got {w.shape}")
    e = (y - yhat) ** 2
    total = e.sum(0)
    out = []
    for label, lo, hi in classes:
        m = (w >= lo) & (w <= hi)
        n = int(m.sum())
        share = np.divide(e[m].sum(0), total, out=np.zeros_like(total), where=total > 0)
        out.append({"width": label, "n": n, "fraction": n / len(y), "sse_share": share.tolist(),
                    "rms": np.sqrt(e[m].mean(0)).tolist() if n else None})  # fmt: skip
    return out


def within_cell_fraction(tilings: dict) -> list[float]:
    """The share of each property's variance over ``tilings`` that lies between the sizes of
    one cell rather than between cells: sum over tilings of (y - the mean of its cell's
    tilings)^2 over sum of (y - the mean of all)^2, one per property (E11, E22, nu12, nu21).
    0: a cell's tilings all alike (its size does not matter); 1: every cell averages alike.
    A cell is its 42 bits."""
    Y = np.column_stack([tilings[k] for k in PROPERTY_NAMES])
    keys = np.packbits(np.asarray(tilings["design"], np.uint8), axis=1)
    _, cell = np.unique(keys, axis=0, return_inverse=True)
    cell = cell.ravel()
    count = np.bincount(cell)
    out = []
    for y in Y.T:
        mean = np.bincount(cell, y) / count
        total = ((y - y.mean()) ** 2).sum()
        if total == 0:
            raise ValueError("the tilings' property does not vary: its variance has no parts")
        out.append(float(((y - mean[cell]) ** 2).sum() / total))
    return out


def request_errors(designs, requests, results) -> list[dict]:
    """Table S10: per generated cell, the request, its FE properties and the error between
    them, ``100 mean_i |got_i - want_i| / |want_i|`` (%, over E11, E22, nu12, nu21), and its
    strut count.

    Parameters
    ----------
    designs : (n, 42) bits; requests : (n, 4) the requested properties
    results : n :class:`~trussdesign.networks.specimen.SpecimenResult` of the cells
    """
    rows = []
    for design, want, r in zip(designs, requests, results, strict=True):
        want = np.asarray(want, float)
        got = np.array([getattr(r, k) for k in PROPERTY_NAMES])
        err = float(100 * np.mean(np.abs(got - want) / np.abs(want)))
        rows.append({"requested": want.tolist(), "fe": got.tolist(), "error_percent": err,
                     "struts": int(np.asarray(design).sum())})  # fmt: skip
    return rows


def describe_by_width(rows) -> list[str]:
    """One line per width class of :func:`error_by_width` that holds test tilings: its share
    of them, its share of the nu12 / nu21 squared error and its rms error."""
    lines = []
    for b in rows:
        if b["n"]:
            (s12, s21), (r12, r21) = b["sse_share"][2:], b["rms"][2:]
            lines.append(f"  width {b['width']:>4}: {b['fraction']:.0%} of the test tilings, "
                         f"{s12:.0%} / {s21:.0%} of the nu12 / nu21 squared error, rms "
                         f"{r12:.3f} / {r21:.3f}")  # fmt: skip
    return lines


#: the paper's pairs of an overall R^2 and an overall MSE of one set of predictions of the unit
#: cells' test properties: (name, ledger key of the R^2, of the MSE, of the per-column R^2
#: stated beside them (k,) or None)
PAPER_METRIC_PAIRS = (
    ("forward model", "pahlavani2023.forward_r2_overall", "pahlavani2023.forward_mse_overall",
     ("pahlavani2023.forward_r2_moduli",) * 2 + ("pahlavani2023.forward_r2_poisson",) * 2),
    ("CVAE, one design per target", "pahlavani2023.cvae_r2_one_shot",
     "pahlavani2023.cvae_mse_one_shot", None),
    ("CVAE, best of 100", "pahlavani2023.cvae_r2_best_of_100",
     "pahlavani2023.cvae_mse_best_of_100", None),
)  # fmt: skip


def stated_interval(value: float, decimals: int | None = None, digits: int | None = None):
    """The interval a stated number stands for once read as rounded: to ``decimals`` decimals
    (an R^2 of 0.997: +-0.0005) or to ``digits`` significant digits (an MSE of 6.0e-5:
    +-0.05e-5)."""
    if (decimals is None) == (digits is None):
        raise ValueError("give decimals or digits")
    if digits is not None:
        if value <= 0:
            raise ValueError(f"significant digits of a positive number, got {value}")
        decimals = digits - 1 - math.floor(math.log10(value))
    h = 0.5 * 10.0**-decimals
    return value - h, value + h


def stated_ratio(r2: float, mse: float, r2_decimals: int = 3, mse_digits: int = 2) -> tuple:
    """The range of MSE / (1 - R^2) that a stated pair allows once both are read as rounded
    (:func:`stated_interval`)."""
    (r_lo, r_hi), (m_lo, m_hi) = (
        stated_interval(r2, r2_decimals),
        stated_interval(mse, None, mse_digits),
    )
    if not r_hi < 1:
        raise ValueError(f"an R^2 of {r2} leaves no error to compare an MSE with")
    return m_lo / (1 - r_lo), m_hi / (1 - r_hi)


def metric_readings(y, scale, pairs=PAPER_METRIC_PAIRS, r2_decimals: int = 3,
                    mse_digits: int = 2) -> dict:  # fmt: skip
    """Which readings of "overall R^2" and of the MSE's units agree with the stated pairs.

    For each reading (:data:`~trussdesign.ml.metrics.R2_READINGS` x
    :data:`~trussdesign.ml.metrics.MSE_UNITS`) and each pair: whether any split of the squared
    error among the four properties gives the stated R^2 and MSE, each read as rounded
    (:func:`stated_interval`: R^2 to ``r2_decimals`` decimals, the MSE to ``mse_digits``
    significant digits), with every property's R^2 at least the per-property value stated
    beside it, read likewise (:func:`~trussdesign.ml.metrics.reading_admits`), and the range
    of MSE / (1 - R^2) on ``y`` beside the pair's (the intuition: a pair outside that range
    cannot come from the reading). Every pair is on the same test targets, so the paper's
    reading must admit all of them.

    Parameters
    ----------
    y : (n, 4) targets in raw units (E11, E22, nu12, nu21), distributed as the paper's
    scale : (data_min, data_range), (4,) each: the MinMax scaler of the training targets
    pairs : (name, R^2 key, MSE key, per-property R^2 keys or None) of
        :data:`trussdesign.ledger.PAPER`

    Returns
    -------
    dict: ``n``, ``variance`` and ``variance_scaled`` (4,), ``rows`` (one per reading: ``r2``,
    ``mse``, ``bounds`` (2,), ``pairs`` (per pair: ``name``, ``r2``, ``mse``, ``ratio`` (2,),
    ``consistent``), ``consistent``), ``consistent`` (the readings admitting every pair, as
    "R^2 reading; MSE units")
    """
    y = np.asarray(y, float)
    stated = []
    for name, kr, km, kcols in pairs:
        r2, mse = ledger.paper(kr).value, ledger.paper(km).value
        cols = None if kcols is None else [stated_interval(ledger.paper(c).value, r2_decimals)[0]
                                           for c in kcols]  # fmt: skip
        stated.append((name, r2, mse, cols))
    rows = []
    for reading in R2_READINGS:
        for units in MSE_UNITS:
            lo, hi = mse_r2_ratio_bounds(y, scale, reading, units)
            checks = []
            for name, r2, mse, cols in stated:
                ok = reading_admits(y, scale, reading, units, stated_interval(r2, r2_decimals),
                                    stated_interval(mse, None, mse_digits), cols)  # fmt: skip
                checks.append(
                    {
                        "name": name,
                        "r2": r2,
                        "mse": mse,
                        "consistent": ok,
                        "ratio": list(stated_ratio(r2, mse, r2_decimals, mse_digits)),
                    }
                )
            rows.append({"r2": reading, "mse": units, "bounds": [lo, hi], "pairs": checks,
                         "consistent": all(c["consistent"] for c in checks)})  # fmt: skip
    var = y.var(axis=0)
    return {
        "n": int(len(y)),
        "variance": var.tolist(),
        "variance_scaled": (var / np.asarray(scale[1], float) ** 2).tolist(),
        "rows": rows,
        "consistent": [f"{r['r2']}; {r['mse']}" for r in rows if r["consistent"]],
    }
