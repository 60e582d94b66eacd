"""Learning curves: nested training subsets, optimizer-step budgets and power-law fits of the
test error against the training-set size or the optimizer steps.

The error of a metric that is 1 at perfection (an R^2, an accuracy, a validity fraction) is
``1 - metric``; :func:`fit_power_law` fits ``error = a x^-b`` by least squares in log-log
space, the standard empirical form of a learning curve. A two-parameter power law has no
irreducible floor, so what it predicts beyond the measured range is an optimistic bound: the
error cannot fall faster than the fitted slope unless the method changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "nested_subset",
    "epochs_for_steps",
    "PowerLaw",
    "fit_power_law",
    "fit_curves",
    "curve_summary",
    "closes_with_scale",
    "describe_curve",
]


def nested_subset(index, n: int, seed) -> np.ndarray:
    """``n`` records of ``index`` (sorted), the first ``n`` of one seeded permutation, so that
    for one ``seed`` the subsets of growing ``n`` are nested (each contains the smaller ones).

    Parameters
    ----------
    index : (N,) int array
        The pool (e.g. a training split).
    n : int
        How many to take, ``1 <= n <= N``.
    seed : int or sequence of int
        Entropy of the permutation.
    """
    index = np.asarray(index)
    if not 1 <= n <= len(index):
        raise ValueError(f"cannot take {n} records from a pool of {len(index)}")
    return np.sort(np.random.default_rng(seed).permutation(index)[:n])


def epochs_for_steps(steps: int, n: int, batch_size: int) -> int:
    """The fewest epochs over ``n`` records in batches of ``batch_size`` that make at least
    ``steps`` optimizer steps (the last batch of an epoch may be short)."""
    if steps < 1 or n < 1 or batch_size < 1:
        raise ValueError(f"steps, n and batch size must be positive: {steps}, {n}, {batch_size}")
    return math.ceil(steps / math.ceil(n / batch_size))


@dataclass(frozen=True)
class PowerLaw:
    """``error(x) = a x^-b`` fitted on ``x`` in ``[x_min, x_max]``; ``r2_log`` is the fit's
    R^2 in log-log space (1 for two points)."""

    a: float
    b: float
    x_min: float
    x_max: float
    r2_log: float

    def __call__(self, x) -> np.ndarray:
        return self.a * np.asarray(x, float) ** (-self.b)

    def metric(self, x) -> np.ndarray:
        """The metric ``1 - error`` the fit predicts at ``x``."""
        return 1.0 - self(x)

    def x_for(self, metric: float) -> float | None:
        """The ``x`` at which the fit predicts ``metric`` (``1 - a x^-b = metric``); None when
        the error does not fall (``b <= 0``) or ``metric`` is 1 or more."""
        if self.b <= 0 or not metric < 1:
            return None
        return float((self.a / (1.0 - metric)) ** (1.0 / self.b))

    def extrapolation(self, x) -> float:
        """How far ``x`` lies beyond the fitted range, in decades (0 inside it)."""
        x = float(x)
        if x > self.x_max:
            return math.log10(x / self.x_max)
        if x < self.x_min:
            return math.log10(self.x_min / x)
        return 0.0

    def to_dict(self) -> dict:
        return {"a": self.a, "b": self.b, "x_min": self.x_min, "x_max": self.x_max,
                "r2_log": self.r2_log}  # fmt: skip


def fit_power_law(x, error) -> PowerLaw:
    """Least-squares fit of ``log error = log a - b log x``.

    Parameters
    ----------
    x : (K,) array of positive numbers (training-set sizes, optimizer steps)
    error : (K,) array, ``1 - metric``; must be positive (a metric at or above 1 has no error
        to fit, a clear sign of a mislabelled metric) and finite

    Raises
    ------
    ValueError
        fewer than two distinct ``x``, or an error that is not positive and finite.
    """
    x, error = np.asarray(x, float), np.asarray(error, float)
    if x.shape != error.shape or x.ndim != 1:
        raise ValueError(f"x and error must be 1-D of one length, got {x.shape}, {error.shape}")
    if len(np.unique(x)) < 2 or (x <= 0).any():
        raise ValueError(f"need at least two distinct positive x, got {x.tolist()}")
    if not np.isfinite(error).all() or (error <= 0).any():
        raise ValueError(f"errors must be positive and finite, got {error.tolist()}")
    lx, le = np.log(x), np.log(error)
    slope, intercept = np.polyfit(lx, le, 1)
    fit = intercept + slope * lx
    ss = float(((le - le.mean()) ** 2).sum())
    r2 = 1.0 - float(((le - fit) ** 2).sum()) / ss if ss > 0 else 1.0
    return PowerLaw(float(np.exp(intercept)), float(-slope), float(x.min()), float(x.max()), r2)


def fit_curves(rows, x: str, metrics, paper_x: float) -> dict:
    """Each metric's learning curve against ``x``: the power law of its error
    (:func:`fit_power_law`, on the rows where the metric is defined) and the metric it
    predicts at the paper's ``paper_x``.

    Parameters
    ----------
    rows : list of dict
        One per trained model, each holding ``x`` and every metric (a metric may be None:
        undefined at that point).
    x : str
        The key of the abscissa (``"n_train"``, ``"steps"``, ``"epochs"``).
    metrics : iterable of str
        The metrics' keys; each is 1 at perfection.
    paper_x : float
        The paper's training-set size or optimizer budget.

    Returns
    -------
    dict
        Per metric: ``fit`` (:class:`PowerLaw`), ``at_paper`` (the metric predicted at
        ``paper_x``; None when the error does not fall, exponent <= 0, since carrying a
        growing error on would leave the metric's range: no gain is predicted) and
        ``decades`` (how far ``paper_x`` lies beyond the fitted range).
    """
    out = {}
    for name in metrics:
        have = [r for r in rows if r[name] is not None]
        fit = fit_power_law([r[x] for r in have], [1.0 - r[name] for r in have])
        at_paper = float(fit.metric(paper_x)) if fit.b > 0 else None
        out[name] = {"fit": fit, "at_paper": at_paper, "decades": fit.extrapolation(paper_x)}
    return out


def curve_summary(fits: dict, measured, paper=None) -> dict:
    """One metric's learning curves in a record: for each axis ``k`` of ``fits`` (a name such
    as ``"size"`` or ``"steps"`` mapped to that metric's entry of :func:`fit_curves`),
    ``at_paper_<k>`` and ``exponent_<k>`` (the fitted ``b``); ``measured_best``, the largest
    defined value of ``measured``; ``paper``, the paper's value (None: not in the paper)."""
    values = [float(v) for v in measured if v is not None]
    if not values:
        raise ValueError("no defined measurement of the metric to summarize")
    return {
        **{f"at_paper_{k}": f["at_paper"] for k, f in fits.items()},
        **{f"exponent_{k}": f["fit"].b for k, f in fits.items()},
        "measured_best": max(values),
        "paper": paper,
    }


def closes_with_scale(groups: dict) -> dict:
    """Whether scale alone closes each gap: ``"<group>.<metric>"`` -> True when any of the
    metric's ``at_paper_*`` predictions (:func:`curve_summary`) reaches the paper's value;
    False when none does or none predicts a gain. Entries of a group that are not summaries
    with a paper value (the rows, the paper's sizes) are passed over.

    Parameters
    ----------
    groups : dict of str -> dict of str -> summary
    """
    out = {}
    for group, table in groups.items():
        for name, v in table.items():
            if not isinstance(v, dict) or v.get("paper") is None:
                continue
            predicted = [v[k] for k in v if k.startswith("at_paper") and v[k] is not None]
            out[f"{group}.{name}"] = bool(predicted) and max(predicted) >= v["paper"]
    return out


def describe_curve(label: str, summary: dict) -> str:
    """One line on a :func:`curve_summary`: the best measured value, each axis's prediction
    at the paper's size (with the error's exponent) and the paper's value."""
    parts = [f"{label}: best {summary['measured_best']:.3f}"]
    for key, at in summary.items():
        if key.startswith("at_paper_"):
            axis = key.removeprefix("at_paper_")
            b = summary[f"exponent_{axis}"]
            shown = "no gain" if at is None else f"{at:.3f}"
            parts.append(f"at the paper's {axis} {shown} (error ~ x^{-b:.2f})")
    paper = summary.get("paper")
    parts.append("not in the paper" if paper is None else f"paper {paper}")
    return "; ".join(parts)
